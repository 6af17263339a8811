//! The answers of one FK or IK call and the arm's description as the toolkit reports them
//! (`fk --json`, `ik --json`, `describe --json`): plain numbers in the base frame, angles
//! in radians, lengths in metres.

use nalgebra::{Isometry3, UnitVector3, Vector3};
use serde::Serialize;

use crate::description::Arm;
use crate::ik::{IkSolution, IkSolutions, IkStatus};
use crate::joint::{JOINT_COUNT, Joint, JointAngles};
use crate::quantize::Quantized;

/// One joint of a [`Description`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointDescription {
    /// The joint.
    pub joint: Joint,
    /// Its limits \[rad\].
    pub limits_rad: [f64; 2],
    /// One tick of its servo \[rad\].
    pub rad_per_tick: f64,
    /// Its home angle \[rad\].
    pub home_rad: f64,
}

/// The arm's description: its name, the commented TOML, and each joint's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Description<'a> {
    /// The arm's name.
    pub name: &'a str,
    /// [`Arm::to_toml`].
    pub toml: String,
    /// Joints 1–5.
    pub joints: Vec<JointDescription>,
}

/// One frame of an [`FkAnswer`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameAnswer {
    /// `shoulder`, `elbow`, `wrist_roll`, `wrist_pitch` or `tool`.
    pub name: &'static str,
    /// The frame's origin \[m\].
    pub origin_m: [f64; 3],
    /// Rotation matrix, row by row (columns are the frame's axes in the base frame).
    pub rotation: [[f64; 3]; 3],
}

impl FrameAnswer {
    fn new(name: &'static str, iso: &Isometry3<f64>) -> FrameAnswer {
        let p = iso.translation.vector;
        let r = iso.rotation.to_rotation_matrix();
        let m = r.matrix();
        FrameAnswer {
            name,
            origin_m: [p.x, p.y, p.z],
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])),
        }
    }
}

/// One joint of an [`FkAnswer`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointAnswer {
    /// The joint.
    pub joint: Joint,
    /// Its model angle \[rad\].
    pub q_rad: f64,
    /// Its tick (as given, or the nearest to the angle).
    pub tick: u8,
    /// Its limits \[rad\].
    pub limits_rad: [f64; 2],
    /// Distance outside the limits \[rad\], 0 inside.
    pub outside_limits_rad: f64,
}

/// Forward kinematics of one configuration: each joint against its limits, the joint
/// frames and the tool frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FkAnswer<'a> {
    /// The arm's name.
    pub arm: &'a str,
    /// Joints 1–5.
    pub joints: Vec<JointAnswer>,
    /// The shoulder, elbow, wrist roll, wrist pitch and tool frames.
    pub frames: Vec<FrameAnswer>,
    /// The tool point \[m\].
    pub tool_point_m: [f64; 3],
    /// The approach direction z_T.
    pub approach: [f64; 3],
    /// The finger closing direction y_T.
    #[serde(skip)]
    pub fingers: [f64; 3],
}

/// The branches an [`IkAnswer`] shows: one with its validity and its best ticks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IkBranch {
    /// The solution.
    #[serde(flatten)]
    pub solution: IkSolution,
    /// Whether it lies inside every limit.
    pub valid: bool,
    /// Its best ticks ([`Arm::quantize_best`]; clamped to the limits when it is not
    /// valid, so not a pose to quote then).
    pub quantized: Quantized,
}

/// Inverse kinematics of one target: the status and the branches shown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkAnswer<'a> {
    /// The arm's name.
    pub arm: &'a str,
    /// The tool point asked for \[m\].
    pub target_m: [f64; 3],
    /// The tool pitch φ0 asked for (wrist roll 0) \[rad\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch_rad: Option<f64>,
    /// The approach direction asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub approach: Option<[f64; 3]>,
    /// The outcome.
    pub status: IkStatus,
    /// The valid branches, or every branch.
    pub branches: Vec<IkBranch>,
}

impl Arm {
    /// The description: the TOML and each joint's limits, tick and home angle.
    pub fn description(&self) -> Description<'_> {
        let home = self.home_angles();
        Description {
            name: &self.name,
            toml: self.to_toml(),
            joints: Joint::ALL
                .iter()
                .map(|&j| {
                    let (lo, hi) = self.limits(j);
                    JointDescription {
                        joint: j,
                        limits_rad: [lo, hi],
                        rad_per_tick: self.joints[j.index()].rad_per_tick(),
                        home_rad: home[j.index()],
                    }
                })
                .collect(),
        }
    }

    /// FK of `q`, whose ticks are `ticks` (given, or [`Arm::nearest_ticks`]).
    pub fn fk_answer(&self, q: &JointAngles, ticks: &[u8; JOINT_COUNT]) -> FkAnswer<'_> {
        let frames = self.frames(q);
        let tool = frames.base_t_tool;
        let (p, z, y) = (
            tool.translation.vector,
            tool.rotation * Vector3::z(),
            tool.rotation * Vector3::y(),
        );
        FkAnswer {
            arm: &self.name,
            joints: Joint::ALL
                .iter()
                .map(|&j| {
                    let (lo, hi) = self.limits(j);
                    let v = q[j.index()];
                    JointAnswer {
                        joint: j,
                        q_rad: v,
                        tick: ticks[j.index()],
                        limits_rad: [lo, hi],
                        outside_limits_rad: (lo - v).max(v - hi).max(0.0),
                    }
                })
                .collect(),
            frames: [
                ("shoulder", &frames.base_t_shoulder),
                ("elbow", &frames.base_t_elbow),
                ("wrist_roll", &frames.base_t_wrist_roll),
                ("wrist_pitch", &frames.base_t_wrist_pitch),
                ("tool", &frames.base_t_tool),
            ]
            .iter()
            .map(|(n, iso)| FrameAnswer::new(n, iso))
            .collect(),
            tool_point_m: [p.x, p.y, p.z],
            approach: [z.x, z.y, z.z],
            fingers: [y.x, y.y, y.z],
        }
    }

    /// The answer of `solutions`, found for `target` at the tool pitch `pitch_rad` or
    /// along `approach`: every branch with `all`, else the valid ones, each with its best
    /// ticks.
    pub fn ik_answer(
        &self,
        target: &Vector3<f64>,
        pitch_rad: Option<f64>,
        approach: Option<&UnitVector3<f64>>,
        solutions: &IkSolutions,
        all: bool,
    ) -> IkAnswer<'_> {
        IkAnswer {
            arm: &self.name,
            target_m: [target.x, target.y, target.z],
            pitch_rad,
            approach: approach.map(|u| [u.x, u.y, u.z]),
            status: solutions.status(),
            branches: solutions
                .iter()
                .filter(|s| all || s.is_valid())
                .map(|s| IkBranch {
                    solution: *s,
                    valid: s.is_valid(),
                    quantized: self.quantize_best(&s.q),
                })
                .collect(),
        }
    }
}
