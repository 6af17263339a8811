//! A stable fingerprint of an arm description, written into program metadata.

use crate::ProgramArm;

/// FNV-1a (64 bit) of the arm's canonical TOML text, as `fnv1a64:<16 hex digits>`.
/// Two descriptions with the same numbers and name have the same hash on every machine.
pub fn arm_hash<A: ProgramArm + ?Sized>(arm: &A) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in arm.canonical_toml().bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}
