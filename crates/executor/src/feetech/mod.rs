//! A chain arm's bus (the SO-101): Feetech STS3215 servos on a half-duplex serial bus
//! (docs/protocol.md §3).
//!
//! [`registers`] names the control table; [`bus`] is `rustypot`'s protocol handler with
//! each transaction retried, counted and named; [`run`] streams a program with read-back
//! and holds the arm on every way out. The emulated bus is
//! [`crate::emulator::feetech`].
//!
//! `rustypot` carries the packets: its protocol-1 handler frames, checksums and parses
//! them, and flushes stale input before each instruction. What the runner adds is what a
//! run needs on top: retries, the servo and register in every error, the bytes sent, and
//! the hold.
pub mod bus;
pub mod registers;
pub mod run;
