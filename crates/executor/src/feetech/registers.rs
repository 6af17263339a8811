//! The STS3215's control table: the registers this toolkit reads and writes (protocol
//! notes §3), their addresses and widths, and the sign-magnitude encoding of the homing
//! offset.
//!
//! Two-byte values are little-endian. EEPROM registers (below 40) keep their value over a
//! power cycle and are written only while `LOCK` is 0; RAM registers (40 on) are lost.

/// Model number (2 bytes, read only): 777 on an STS3215.
pub const MODEL: u8 = 3;
/// The servo's bus ID (1 byte, EEPROM).
pub const ID: u8 = 5;
/// The lowest goal position the servo accepts (2 bytes, EEPROM) \[ticks\].
pub const MIN_POSITION_LIMIT: u8 = 9;
/// The highest goal position the servo accepts (2 bytes, EEPROM) \[ticks\].
pub const MAX_POSITION_LIMIT: u8 = 11;
/// The homing offset (2 bytes, EEPROM, sign-magnitude with the sign in bit 11):
/// `Present_Position = actual − Homing_Offset`.
pub const HOMING_OFFSET: u8 = 31;
/// Torque enable (1 byte, RAM): 1 holds and drives, 0 lets the joint go.
pub const TORQUE_ENABLE: u8 = 40;
/// Acceleration (1 byte, RAM) \[100 ticks/s² a unit; 0 = as fast as it can\].
pub const ACCELERATION: u8 = 41;
/// Goal position (2 bytes, RAM) \[ticks\].
pub const GOAL_POSITION: u8 = 42;
/// Goal time (2 bytes, RAM) \[ms\]; 0 = the goal velocity decides.
pub const GOAL_TIME: u8 = 44;
/// Goal velocity (2 bytes, RAM): the fastest the servo moves to its goal \[ticks/s\];
/// 0 = its own maximum.
pub const GOAL_VELOCITY: u8 = 46;
/// EEPROM lock (1 byte, RAM): 1 refuses writes to the EEPROM registers.
pub const LOCK: u8 = 55;
/// Present position (2 bytes, read only) \[ticks\].
pub const PRESENT_POSITION: u8 = 56;
/// Present load (2 bytes, read only): 0.1 % of the stall torque a unit, the direction in
/// bit 10.
pub const PRESENT_LOAD: u8 = 60;
/// Moving (1 byte, read only): 1 while the servo is on its way to the goal.
pub const MOVING: u8 = 66;

/// The STS3215's model number.
pub const STS3215_MODEL: u16 = 777;

/// The line speeds an STS3215 can be set to \[baud\] (its Baud_Rate register 0–7).
pub const BAUDS: [u32; 8] = [
    1_000_000, 500_000, 250_000, 128_000, 115_200, 76_800, 57_600, 38_400,
];

/// The default line speed of an STS3215 \[baud\].
pub const DEFAULT_BAUD: u32 = 1_000_000;

/// The bit of a sign-magnitude homing offset that holds its sign.
const OFFSET_SIGN_BIT: u16 = 1 << 11;

/// A homing offset as its register holds it: the magnitude in bits 0–10, bit 11 set for a
/// negative value. `None` beyond ±2047, which the register cannot hold.
///
/// ```
/// use executor::feetech::registers::{homing_offset_from_raw, homing_offset_to_raw};
/// assert_eq!(homing_offset_to_raw(-5), Some(0x0805));
/// assert_eq!(homing_offset_from_raw(0x0805), -5);
/// assert_eq!(homing_offset_to_raw(2047), Some(0x07FF));
/// assert_eq!(homing_offset_to_raw(2048), None);
/// ```
pub fn homing_offset_to_raw(offset: i16) -> Option<u16> {
    let magnitude = offset.unsigned_abs();
    let sign = if offset < 0 { OFFSET_SIGN_BIT } else { 0 };
    (magnitude < OFFSET_SIGN_BIT).then_some(magnitude | sign)
}

/// A homing offset from its register: bit 11 is the sign, bits 0–10 the magnitude (the
/// bits above 11 are ignored).
pub fn homing_offset_from_raw(raw: u16) -> i16 {
    // 11 bits of magnitude fit an i16.
    let magnitude = (raw & (OFFSET_SIGN_BIT - 1)) as i16;
    if raw & OFFSET_SIGN_BIT != 0 {
        -magnitude
    } else {
        magnitude
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_offset_the_register_holds_round_trips() {
        for offset in -2047i16..=2047 {
            let raw = homing_offset_to_raw(offset).unwrap_or_else(|| panic!("{offset}"));
            assert!(raw < 1 << 12, "{offset} → {raw:#x}");
            assert_eq!(homing_offset_from_raw(raw), offset);
        }
        assert_eq!(homing_offset_to_raw(-2048), None);
        assert_eq!(homing_offset_to_raw(i16::MIN), None);
        // Negative zero reads as zero.
        assert_eq!(homing_offset_from_raw(0x0800), 0);
    }
}
