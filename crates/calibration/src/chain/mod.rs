//! Calibration of a chain arm (the SO-101 and its kind) from measured poses.
//!
//! A chain arm's servos count a known number of ticks per turn (4096 for the STS3215), so
//! what differs from one arm to the next is where each servo's zero lies and which way
//! it turns, the lengths of its links as built, and where the user measured from. The
//! parameters, θ (fixed layout, [`CHAIN_PARAMS`]):
//!
//! - θ\[0..5\] the zero offset δ_j of each joint \[rad\]: the model angle of tick t becomes
//!   sign_j·(t − centre_j)·2π/ticks_per_turn + angle_at_centre_j + δ_j;
//! - θ\[5..8\] the change of the upper arm, the forearm and the hand \[m\] (with
//!   `geometry`): each link vector of the URDF (the elbow's origin in the upper arm, the
//!   wrist's origin in the forearm, the tool's offset from the roll joint) lengthened
//!   along itself;
//! - θ\[8..11\] the rotation vector and θ\[11..14\] the translation \[m\] of `base_T_meas`
//!   (with `frame`), p_B = R(ω)·p_M + t.
//!
//! Each pose gives the residual p̂_B(θ) − (R·p_M + t), and with a measured approach also
//! L_a·(â_B(θ) − R·a_M) (the approach is the roll axis). The directions of the servos are
//! discrete: [`fit::fit_chain`] fits every combination of the five signs and says which
//! servo turns the other way where one fits the data far better.

pub mod fit;
pub mod plan;
pub mod synthetic;

use std::cell::{Ref, RefCell};
use std::fmt;

use arm::chain::{CHAIN_JOINTS, ChainArm, StructureError};
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::fit::{APPROACH_WEIGHT_M, PoseModel};
use crate::measurements::Pose;

/// The number of parameters of a chain arm's calibration.
pub const CHAIN_PARAMS: usize = 14;
/// The parameter vector.
pub type ChainTheta = [f64; CHAIN_PARAMS];

/// Index of the first link-length parameter.
const LENGTHS: usize = 5;
/// Index of the first frame parameter (rotation vector, then translation).
const FRAME: usize = 8;

/// The links whose lengths a fit may change.
pub const LINK_NAMES: [&str; 3] = ["upper_arm", "forearm", "hand"];

/// Which groups are free besides the zero offsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChainGroups {
    /// The link lengths.
    pub geometry: bool,
    /// The measurement frame.
    pub frame: bool,
}

impl ChainGroups {
    /// The free indices of θ.
    pub fn free(self) -> Vec<usize> {
        let mut free: Vec<usize> = (0..LENGTHS).collect();
        if self.geometry {
            free.extend(LENGTHS..FRAME);
        }
        if self.frame {
            free.extend(FRAME..CHAIN_PARAMS);
        }
        free
    }
}

/// One parameter of a chain arm's calibration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ChainParam {
    /// A joint's zero offset \[rad\], by the joint's name.
    Zero(String),
    /// A link's change of length \[m\], by [`LINK_NAMES`].
    Length(&'static str),
    /// A component (x, y, z) of the measurement frame's rotation vector \[rad\].
    FrameRotation(usize),
    /// A component (x, y, z) of the measurement frame's translation \[m\].
    FrameTranslation(usize),
}

impl ChainParam {
    /// The parameter at index `k` of θ, named by `arm`'s joints.
    pub fn at(arm: &ChainArm, k: usize) -> ChainParam {
        match k {
            0..LENGTHS => ChainParam::Zero(arm.joints[k].name.clone()),
            LENGTHS..FRAME => ChainParam::Length(LINK_NAMES[k - LENGTHS]),
            FRAME..11 => ChainParam::FrameRotation(k - FRAME),
            _ => ChainParam::FrameTranslation((k - FRAME - 3).min(2)),
        }
    }

    /// Its unit as shown (degrees, millimetres).
    pub fn unit(&self) -> &'static str {
        match self {
            ChainParam::Zero(_) | ChainParam::FrameRotation(_) => "deg",
            ChainParam::Length(_) | ChainParam::FrameTranslation(_) => "mm",
        }
    }

    /// A value in its internal unit (rad, m) in the unit shown.
    pub fn shown(&self, v: f64) -> f64 {
        match self {
            ChainParam::Zero(_) | ChainParam::FrameRotation(_) => v.to_degrees(),
            ChainParam::Length(_) | ChainParam::FrameTranslation(_) => v * 1e3,
        }
    }
}

impl fmt::Display for ChainParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const XYZ: [&str; 3] = ["x", "y", "z"];
        match self {
            ChainParam::Zero(j) => write!(f, "{j}.zero"),
            ChainParam::Length(l) => write!(f, "{l}.length"),
            ChainParam::FrameRotation(i) => write!(f, "frame.rotation.{}", XYZ[*i]),
            ChainParam::FrameTranslation(i) => write!(f, "frame.translation.{}", XYZ[*i]),
        }
    }
}

/// The measurement frame `base_T_meas` of θ.
pub fn frame(theta: &ChainTheta) -> Isometry3<f64> {
    let w = Vector3::new(theta[FRAME], theta[FRAME + 1], theta[FRAME + 2]);
    let t = Vector3::new(theta[FRAME + 3], theta[FRAME + 4], theta[FRAME + 5]);
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(w))
}

/// θ's frame entries for `base_T_meas`.
pub(crate) fn set_frame(theta: &mut ChainTheta, base_t_meas: &Isometry3<f64>) {
    let w = base_t_meas.rotation.scaled_axis();
    let t = base_t_meas.translation.vector;
    theta[FRAME..FRAME + 3].copy_from_slice(w.as_slice());
    theta[FRAME + 3..].copy_from_slice(t.as_slice());
}

/// A vector lengthened along itself by `dl` \[m\] (a zero vector stays zero).
fn lengthen(v: [f64; 3], dl: f64) -> [f64; 3] {
    let n = Vector3::from(v).norm();
    if n == 0.0 {
        return v;
    }
    let s = (n + dl) / n;
    v.map(|c| c * s)
}

/// `start` with the servo directions `signs` and the zero offsets and lengths of θ (the
/// frame is not part of the arm). The error names the joint whose structure broke.
pub fn arm_of(
    start: &ChainArm,
    signs: &[i8; CHAIN_JOINTS],
    theta: &ChainTheta,
) -> Result<ChainArm, StructureError> {
    let mut joints = start.joints.clone();
    for (k, j) in joints.iter_mut().enumerate() {
        let s = &mut j.servo;
        if signs[k] != s.sign {
            // The angle at the centre tick stays; the direction turns.
            s.sign = signs[k];
        }
        // As the description file stores it, so that the arm written is the arm fitted.
        s.angle_at_center = arm::chain::as_stored_angle(s.angle_at_center + theta[k]);
    }
    joints[2].xyz = lengthen(joints[2].xyz, theta[LENGTHS]);
    joints[3].xyz = lengthen(joints[3].xyz, theta[LENGTHS + 1]);
    let mut tool = start.tool.clone();
    tool.xyz = lengthen(tool.xyz, theta[LENGTHS + 2]);
    ChainArm::new(
        start.name.clone(),
        start.source.clone(),
        start.base_link.clone(),
        joints,
        tool,
        start.gripper.clone(),
    )
}

/// The residual rows of a chain arm's poses at θ, for fixed servo directions.
pub(crate) struct ChainModel<'a> {
    /// The description the fit starts from.
    pub start: &'a ChainArm,
    /// The servo directions fitted.
    pub signs: [i8; CHAIN_JOINTS],
    /// The measured poses.
    pub poses: &'a [Pose<u16>],
    /// Rows in all.
    pub rows: usize,
    /// The arm of the last link lengths asked for (zero offsets 0): only the lengths
    /// change the chain, so the other parameters' columns reuse it.
    arm: RefCell<Option<([f64; 3], ChainArm)>>,
}

impl<'a> ChainModel<'a> {
    pub(crate) fn new(
        start: &'a ChainArm,
        signs: [i8; CHAIN_JOINTS],
        poses: &'a [Pose<u16>],
    ) -> ChainModel<'a> {
        ChainModel {
            start,
            signs,
            poses,
            rows: poses
                .iter()
                .map(|p| if p.meas_approach.is_some() { 6 } else { 3 })
                .sum(),
            arm: RefCell::new(None),
        }
    }

    /// The arm of θ's link lengths (its zero offsets 0: they are added to the angles);
    /// `None` where the lengths give no arm of the structure.
    fn arm_at(&self, theta: &ChainTheta) -> Option<Ref<'_, ChainArm>> {
        let lengths = [theta[LENGTHS], theta[LENGTHS + 1], theta[LENGTHS + 2]];
        {
            let mut cached = self.arm.borrow_mut();
            if cached.as_ref().is_none_or(|(l, _)| *l != lengths) {
                let mut only_lengths = [0.0; CHAIN_PARAMS];
                only_lengths[LENGTHS..FRAME].copy_from_slice(&lengths);
                *cached = arm_of(self.start, &self.signs, &only_lengths)
                    .ok()
                    .map(|arm| (lengths, arm));
            }
        }
        Ref::filter_map(self.arm.borrow(), |c| c.as_ref().map(|(_, arm)| arm)).ok()
    }

    /// A pose's model angles at θ on `arm` (from [`ChainModel::arm_at`]).
    fn angles(&self, arm: &ChainArm, theta: &ChainTheta, pose: &Pose<u16>) -> [f64; CHAIN_JOINTS] {
        let mut q = arm.angles_from_ticks(&pose.ticks);
        for (qj, dj) in q.iter_mut().zip(theta) {
            *qj += dj;
        }
        q
    }

    /// Every pose's residual rows at θ; `None` where θ gives no arm.
    fn rows_at(&self, theta: &ChainTheta) -> Option<Vec<Vec<f64>>> {
        let arm = self.arm_at(theta)?;
        let frame = frame(theta);
        Some(
            self.poses
                .iter()
                .map(|pose| {
                    let q = self.angles(&arm, theta, pose);
                    let (p, a) = arm.tool_point_and_approach(&q);
                    let m = frame * nalgebra::Point3::from(pose.meas_p_tool);
                    let mut rows: Vec<f64> = (p - m.coords).iter().copied().collect();
                    if let Some(ma) = pose.meas_approach {
                        let ma = frame.rotation * ma;
                        rows.extend((a - ma).iter().map(|d| d * APPROACH_WEIGHT_M));
                    }
                    rows
                })
                .collect(),
        )
    }
}

impl PoseModel for ChainModel<'_> {
    type Theta = ChainTheta;

    fn pose_count(&self) -> usize {
        self.poses.len()
    }

    fn pose_norms(&self, theta: &ChainTheta) -> (Vec<f64>, Vec<f64>) {
        match self.rows_at(theta) {
            Some(rows) => rows
                .iter()
                .map(|r| {
                    let point = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                    (point, r.iter().map(|v| v * v).sum::<f64>().sqrt())
                })
                .unzip(),
            None => (
                vec![f64::INFINITY; self.poses.len()],
                vec![f64::INFINITY; self.poses.len()],
            ),
        }
    }

    fn residuals(&self, theta: &ChainTheta, weights: &[f64]) -> Vec<f64> {
        match self.rows_at(theta) {
            Some(rows) => rows
                .iter()
                .zip(weights)
                .flat_map(|(r, w)| {
                    let s = w.sqrt();
                    r.iter().map(move |v| v * s)
                })
                .collect(),
            None => vec![f64::NAN; self.rows],
        }
    }

    /// The zero offsets' columns exact from the frames (∂p̂/∂δ_j = ω_j × (p̂ − o_j),
    /// ∂â/∂δ_j = ω_j × â); the frame's by central differences of its transform of the
    /// measurements, and the lengths' by central differences of the FK, steps of 1e-6
    /// (m or rad): the residuals are smooth, so those columns are good to about 1e-10
    /// of their size.
    fn jacobian(&self, theta: &ChainTheta, weights: &[f64], free: &[usize]) -> DMatrix<f64> {
        const H: f64 = 1e-6;
        let mut j = DMatrix::zeros(self.rows, free.len());
        let lengths: Vec<(usize, usize)> = free
            .iter()
            .enumerate()
            .filter(|(_, k)| (LENGTHS..FRAME).contains(*k))
            .map(|(c, &k)| (c, k))
            .collect();
        for &(c, k) in &lengths {
            let (mut plus, mut minus) = (*theta, *theta);
            plus[k] += H;
            minus[k] -= H;
            let (rp, rm) = (
                self.residuals(&plus, weights),
                self.residuals(&minus, weights),
            );
            for (r, (a, b)) in rp.iter().zip(&rm).enumerate() {
                j[(r, c)] = (a - b) / (2.0 * H);
            }
        }
        let Some(arm) = self.arm_at(theta) else {
            j.fill(f64::NAN);
            return j;
        };
        let frames_pm = |k: usize| {
            let (mut plus, mut minus) = (*theta, *theta);
            plus[k] += H;
            minus[k] -= H;
            (frame(&plus), frame(&minus))
        };
        let frame_cols: Vec<(usize, Isometry3<f64>, Isometry3<f64>)> = free
            .iter()
            .enumerate()
            .filter(|(_, k)| **k >= FRAME)
            .map(|(c, &k)| {
                let (p, m) = frames_pm(k);
                (c, p, m)
            })
            .collect();
        let mut row = 0;
        for (pose, w) in self.poses.iter().zip(weights) {
            let s = w.sqrt();
            let q = self.angles(&arm, theta, pose);
            let f = arm.frames(&q);
            let p = f.tool_point();
            let a = f.approach(arm.structure());
            let m = nalgebra::Point3::from(pose.meas_p_tool);
            for (c, &k) in free.iter().enumerate().filter(|(_, k)| **k < LENGTHS) {
                let dp = f.axes[k].cross(&(p - f.links[k].1));
                for i in 0..3 {
                    j[(row + i, c)] = s * dp[i];
                }
                if pose.meas_approach.is_some() {
                    let da = f.axes[k].cross(&a) * APPROACH_WEIGHT_M;
                    for i in 0..3 {
                        j[(row + 3 + i, c)] = s * da[i];
                    }
                }
            }
            for (c, plus, minus) in &frame_cols {
                let d = -((plus * m).coords - (minus * m).coords) / (2.0 * H);
                for i in 0..3 {
                    j[(row + i, *c)] = s * d[i];
                }
                if let Some(ma) = pose.meas_approach {
                    let d =
                        -(plus.rotation * ma - minus.rotation * ma) / (2.0 * H) * APPROACH_WEIGHT_M;
                    for i in 0..3 {
                        j[(row + 3 + i, *c)] = s * d[i];
                    }
                }
            }
            row += if pose.meas_approach.is_some() { 6 } else { 3 };
        }
        j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jacobian_matches_central_differences_of_the_residuals() {
        let text = include_str!("../../../../programs/arms/so101.toml");
        let arm = ChainArm::from_toml_str(text, "so101.toml").expect("the shipped arm");
        let poses: Vec<Pose<u16>> = (0..6u16)
            .map(|i| Pose {
                line: usize::from(i) + 2,
                label: String::new(),
                ticks: [
                    1500 + 200 * i,
                    1800 + 150 * i,
                    2400 - 100 * i,
                    1700 + 120 * i,
                    900 + 300 * i,
                ],
                meas_p_tool: Vector3::new(0.2 + 0.01 * f64::from(i), -0.05, 0.1),
                meas_approach: (i % 2 == 0).then(|| Vector3::new(0.0, 0.6, -0.8)),
            })
            .collect();
        let mut signs = arm.joints.each_ref().map(|j| j.servo.sign);
        signs[3] = -signs[3];
        let model = ChainModel::new(&arm, signs, &poses);
        let mut theta = [0.0; CHAIN_PARAMS];
        for (k, t) in theta.iter_mut().enumerate() {
            *t = 0.01 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
        }
        let weights: Vec<f64> = (0..poses.len()).map(|i| 0.5 + 0.1 * i as f64).collect();
        let free: Vec<usize> = (0..CHAIN_PARAMS).collect();
        let jac = model.jacobian(&theta, &weights, &free);
        let h = 1e-6;
        for (c, &k) in free.iter().enumerate() {
            let (mut plus, mut minus) = (theta, theta);
            plus[k] += h;
            minus[k] -= h;
            let (rp, rm) = (
                model.residuals(&plus, &weights),
                model.residuals(&minus, &weights),
            );
            for r in 0..model.rows {
                let fd = (rp[r] - rm[r]) / (2.0 * h);
                assert!(
                    (jac[(r, c)] - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                    "row {r}, θ[{k}]: {} against {fd}",
                    jac[(r, c)]
                );
            }
        }
    }
}
