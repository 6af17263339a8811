//! An arm description from the arm's own FLASH values (ARMINFO).

use arm::{Arm, GripperCalibration, JointCalibration, ServoCalibration};

use crate::arcos::{ArmInfo, JointInfo};

/// Why ARMINFO cannot become a description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The arm reported fewer than six joints.
    #[error("the arm reports {0} joints; six are needed")]
    TooFewJoints(usize),
    /// The values do not make a valid description.
    #[error("the arm's values do not make a valid description: {0}")]
    Invalid(String),
}

fn servo(base: &ServoCalibration, j: &JointInfo) -> ServoCalibration {
    ServoCalibration {
        center: j.center,
        ticks_per_90: j.ticks_per_90,
        min: j.min,
        max: j.max,
        home: j.home,
        max_speed_ticks_per_s: base.max_speed_ticks_per_s,
    }
}

/// `base` with the centre, min, max, ticks-per-90° and home of every servo replaced by the
/// arm's own (signs, zero angles, geometry and speeds stay). Checked like a file would be.
pub fn arm_from_info(base: &Arm, info: &ArmInfo) -> Result<Arm, CalibrationError> {
    if info.joints.len() < 6 {
        return Err(CalibrationError::TooFewJoints(info.joints.len()));
    }
    let joints: [JointCalibration; 5] = std::array::from_fn(|i| JointCalibration {
        servo: servo(&base.joints[i].servo, &info.joints[i]),
        // The firmware's integer centre and scale replace any fitted real ones.
        fitted: None,
        ..base.joints[i]
    });
    let gripper = GripperCalibration {
        servo: servo(&base.gripper.servo, &info.joints[5]),
        ..base.gripper
    };
    let name = format!(
        "{} (calibrated from ARMINFO, firmware {})",
        base.name,
        info.version.trim()
    );
    let arm = Arm::new(name, base.geometry, joints, gripper);
    // The same checks as a description file gets (min ≤ center ≤ max, ticks_per_90 ≥ 1…).
    Arm::from_toml_str(&arm.to_toml(), "<ARMINFO>")
        .map_err(|e| CalibrationError::Invalid(e.to_string()))
}
