//! Replaying servo programs on the Pioneer Arm over a serial port.
//!
//! Two protocols (protocol notes): [`arcos`], the arm on a Pioneer 3-AT through the robot
//! controller's arm servers, and [`ssc`], the standalone arm's generic controller.

pub mod arcos;
pub mod calibrate;
pub mod emulator;
pub mod link;
pub mod log;
pub mod run;
pub mod schedule;
pub mod ssc;
pub mod stop;
