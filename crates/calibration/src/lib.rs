//! Kinematic calibration of the Pioneer Arm from measured poses.
//!
//! The user measures the tool point (in a frame of their own: a table corner, a camera)
//! at a set of servo tick vectors; [`fit`] finds the servo centres and ticks per 90° as
//! real numbers, optionally the link lengths, the shoulder offset and height, and the
//! rigid transform of the measurement frame, by robust nonlinear least squares
//! (Levenberg–Marquardt inside IRLS, Jacobians by forward-mode dual numbers). The SVD of
//! the Jacobian names what the data cannot determine ([`identify`]); such parameters are
//! held at their start values. [`plan`] chooses poses that determine the parameters
//! well (greedy D-optimal). The method and file formats: docs/calibration.md.
//!
//! ```
//! use calibration::{measurements::Measurements, fit::{fit, FitOptions}};
//! use arm::Arm;
//! // Twelve poses measured on the nominal arm itself, in its base frame.
//! let arm = Arm::nominal();
//! let mut text = String::from("base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z\n");
//! for k in 0..12u8 {
//!     let t = [60 + 9 * k, 100 + 5 * k, 150 - 4 * k, 80 + 7 * k, 70 + 8 * k];
//!     let q = arm.angles_from_ticks(&t);
//!     let p = arm.tool_pose(&q).translation.vector;
//!     text += &format!("{},{},{},{},{},{:?},{:?},{:?}\n", t[0], t[1], t[2], t[3], t[4], p.x, p.y, p.z);
//! }
//! let data = Measurements::parse(&text, "doc.csv").unwrap();
//! let f = fit(&arm, &data, &FitOptions::default()).unwrap();
//! assert!(f.rms_m < 1e-9);
//! assert!((f.solved.theta[0] - 127.0).abs() < 1e-6); // the base centre stays put
//! ```

pub mod chain;
pub mod crossval;
pub mod dual;
pub mod fit;
pub mod identify;
pub mod measurements;
pub mod model;
pub mod output;
pub mod params;
pub mod plan;
pub mod synthetic;
pub mod verdict;
