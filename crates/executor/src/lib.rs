//! Replaying servo programs on the arm over a serial port.
//!
//! Three protocols (docs/protocol.md): [`arcos`], the Pioneer Arm on a Pioneer 3-AT through
//! the robot controller's arm servers; [`ssc`], the standalone Pioneer Arm's generic
//! controller; and [`feetech`], a chain arm's STS3215 bus servos (the SO-101), with
//! read-back. [`emulator`] plays each on a pseudo-terminal.

pub mod arcos;
pub mod calibrate;
pub mod emulator;
pub mod feetech;
pub mod link;
pub mod log;
pub mod run;
pub mod schedule;
pub mod ssc;
pub mod stop;
