//! Gravity on the arm: which way each pitch joint sags, how far its reading droops and how
//! much of its torque the weight takes, from the arm's forward kinematics.

use arm::chain::{CHAIN_JOINTS, ChainArm};
use program::ProgramArm;

/// Gravity's effect on one joint.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Sag {
    /// The direction of ticks that lowers the tool point: −1, +1, or 0 (no lever, or not a
    /// pitch joint).
    pub(super) side: f64,
    /// The lever fraction: the horizontal lever from the joint's axis to the tool point
    /// over the arm's reach, in `[0, 1]`.
    pub(super) fraction: f64,
}

impl Sag {
    /// The reading's offset for a droop of `droop_ticks` at full lever \[ticks\].
    pub(super) fn droop(&self, droop_ticks: f64) -> f64 {
        self.side * droop_ticks * self.fraction
    }

    /// The load fraction, signed: positive when gravity pulls toward higher ticks.
    pub(super) fn load(&self) -> f64 {
        self.side * self.fraction
    }
}

/// The arm's reach from the first pitch axis: the sum of the link lengths from the
/// shoulder-lift joint to the tool point \[m\]. No pitch joint's horizontal lever exceeds it,
/// so a lever fraction lies in `[0, 1]`.
pub(super) fn reach_m(arm: &ChainArm) -> f64 {
    let norm = |v: &[f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    arm.joints.iter().skip(2).map(|j| norm(&j.xyz)).sum::<f64>() + norm(&arm.tool.xyz)
}

/// Gravity on each servo column with the arm at `ticks` (the description's ticks);
/// only the columns in `pitch` sag.
pub(super) fn sags(arm: &ChainArm, ticks: &[f64; 6], pitch: &[bool; 6], reach: f64) -> [Sag; 6] {
    let mut out = [Sag::default(); 6];
    for (col, sag) in out.iter_mut().enumerate().take(CHAIN_JOINTS) {
        if !pitch[col] {
            continue;
        }
        let Some(joint) = arm.joints.get(col) else {
            continue;
        };
        let (mut up, mut down) = (*ticks, *ticks);
        up[col] += 0.5;
        down[col] -= 0.5;
        let dz = arm.tool_point(&up).z - arm.tool_point(&down).z;
        let lever = dz.abs() / joint.servo.rad_per_tick();
        if !(lever.is_finite() && lever > 1e-9 && reach > 0.0) {
            continue;
        }
        *sag = Sag {
            side: -dz.signum(),
            fraction: (lever / reach).min(1.0),
        };
    }
    out
}
