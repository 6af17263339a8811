//! The Pioneer Arm model: its description, servo calibration, forward kinematics,
//! Jacobian, closed-form inverse kinematics and tick quantisation.
//!
//! Conventions (the project's contract, `docs/conventions.md`): base frame B with z up
//! along the yaw axis, x forward, y left; SI units and radians inside; ticks only through
//! [`JointCalibration`]. Model angles `q = [q1..q5]` are base yaw, shoulder, elbow, wrist
//! roll and wrist pitch; the zero pose points the whole arm straight up.
//!
//! ```
//! use arm::Arm;
//! use approx::assert_relative_eq;
//! let arm = Arm::nominal();
//! let tool = arm.tool_pose(&[0.0; 5]);
//! // Zero pose: the tool point straight above the shoulder, 0.45246 m up.
//! assert_relative_eq!(tool.translation.vector.z, 0.45246, epsilon = 1e-12);
//! ```

mod answer;
mod calibration;
pub mod chain;
mod description;
mod error;
mod fk;
mod ik;
mod jacobian;
mod joint;
mod quantize;
pub mod ticks;
mod trig;
mod urdf;

pub use answer::{
    Description, FkAnswer, FrameAnswer, IkAnswer, IkBranch, JointAnswer, JointDescription,
};
pub use calibration::{FittedServo, GripperCalibration, JointCalibration, ServoCalibration};
pub use description::{Arm, FitProvenance, Geometry, NOMINAL_TOML};
pub use error::{DescriptionError, DescriptionErrorKind};
pub use fk::ArmFrames;
pub use ik::{
    Branch, Elbow, IkSolution, IkSolutions, IkStatus, LimitViolation, Reach,
    WRIST_SINGULAR_TOL_RAD, WeldCandidate, Wrist, Yaw, gripper_direction, wire_basis,
};
pub use jacobian::ToolJacobian;
pub use joint::{JOINT_COUNT, Joint, JointAngles, SERVO_COUNT, Servo, Ticks};
pub use quantize::Quantized;
