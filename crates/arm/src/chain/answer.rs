//! A chain arm's FK and IK answers as `fk --json` and `ik --json` give them: plain numbers
//! in the base frame (the URDF's root link), angles in radians, lengths in metres.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::ik::{ChainIkSolution, ChainIkSolutions, ChainIkStatus};
use super::{CHAIN_JOINTS, ChainAngles, ChainArm};

/// One joint of a [`ChainFkAnswer`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainJointAnswer {
    /// The URDF joint's name.
    pub joint: String,
    /// Its model angle (the URDF joint position) \[rad\].
    pub q_rad: f64,
    /// Its tick (as given, or the nearest to the angle).
    pub tick: u16,
    /// Its limits \[rad\].
    pub limits_rad: [f64; 2],
    /// Distance outside the limits \[rad\], 0 inside.
    pub outside_limits_rad: f64,
}

/// One frame of a [`ChainFkAnswer`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainFrameAnswer {
    /// The URDF link's name, or `tool`.
    pub name: String,
    /// The URDF link it is (for `tool`, the tool link).
    pub link: String,
    /// Its origin \[m\].
    pub origin_m: [f64; 3],
    /// Rotation matrix, row by row (columns are the frame's axes in the base frame).
    pub rotation: [[f64; 3]; 3],
}

impl ChainFrameAnswer {
    fn new(name: &str, link: &str, (r, p): &(Matrix3<f64>, Vector3<f64>)) -> ChainFrameAnswer {
        ChainFrameAnswer {
            name: name.to_string(),
            link: link.to_string(),
            origin_m: [p.x, p.y, p.z],
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
        }
    }
}

/// Forward kinematics of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainFkAnswer<'a> {
    /// The arm's name.
    pub arm: &'a str,
    /// The base frame's link.
    pub base_link: &'a str,
    /// Each joint against its limits.
    pub joints: Vec<ChainJointAnswer>,
    /// Each joint's child link frame, then the tool frame (named `tool`).
    pub frames: Vec<ChainFrameAnswer>,
    /// The tool point \[m\].
    pub tool_point_m: [f64; 3],
    /// The approach: the roll axis, pointing out of the wrist.
    pub approach: [f64; 3],
}

/// One branch of a [`ChainIkAnswer`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainIkBranch {
    /// The solution.
    #[serde(flatten)]
    pub solution: ChainIkSolution,
    /// The joint that breaks its limit worst, by name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violated_joint: Option<String>,
    /// Whether it lies inside every limit.
    pub valid: bool,
    /// The nearest ticks (clamped into the servos' ranges).
    pub ticks: [u16; CHAIN_JOINTS],
    /// The tool point's distance at those ticks from the target \[m\].
    pub tick_error_m: f64,
}

/// Inverse kinematics of one target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainIkAnswer<'a> {
    /// The arm's name.
    pub arm: &'a str,
    /// The tool point asked for \[m\].
    pub target_m: [f64; 3],
    /// The approach's angle in the arm's plane asked for \[rad\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch_rad: Option<f64>,
    /// The approach direction asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub approach: Option<[f64; 3]>,
    /// The roll joint's angle asked for \[rad\].
    pub roll_rad: f64,
    /// Solved, blocked by limits, or out of reach.
    #[serde(flatten)]
    pub status: ChainIkStatus,
    /// The branches: the valid ones, or all with `all`.
    pub branches: Vec<ChainIkBranch>,
}

/// One joint of a [`ChainDescription`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainJointDescription {
    /// The URDF joint's name.
    pub joint: String,
    /// Its servo's bus ID.
    pub servo_id: u8,
    /// Its limits \[rad\].
    pub limits_rad: [f64; 2],
    /// One tick \[rad\].
    pub rad_per_tick: f64,
    /// Its home angle \[rad\].
    pub home_rad: f64,
}

/// The structure's figures in the arm's plane (`describe --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainGeometry {
    /// `pitch-roll`.
    pub structure: &'static str,
    /// The shoulder pitch axis forward of the pan axis \[m\].
    pub shoulder_forward_m: f64,
    /// The shoulder pitch axis' height in the base frame \[m\].
    pub shoulder_height_m: f64,
    /// Shoulder → elbow in the arm's plane \[m\], and its angle above forward at zero \[rad\].
    pub upper_arm_m: f64,
    /// See `upper_arm_m`.
    pub upper_arm_angle_rad: f64,
    /// Elbow → wrist pitch joint \[m\], and its angle at zero \[rad\].
    pub forearm_m: f64,
    /// See `forearm_m`.
    pub forearm_angle_rad: f64,
    /// Wrist pitch joint → tool point along the approach and off it, at zero \[m\].
    pub hand_along_m: f64,
    /// See `hand_along_m`.
    pub hand_off_m: f64,
    /// The tool point's sideways offset from the pan axis at zero roll \[m\].
    pub lateral_m: f64,
}

/// A chain arm's description: its name, the commented TOML, each joint and the structure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainDescription<'a> {
    /// The arm's name.
    pub name: &'a str,
    /// [`ChainArm::to_toml`].
    pub toml: String,
    /// The five joints.
    pub joints: Vec<ChainJointDescription>,
    /// The tool link.
    pub tool_link: &'a str,
    /// The structure's figures.
    pub geometry: ChainGeometry,
}

impl ChainArm {
    /// The description as `describe --json` gives it.
    pub fn description(&self) -> ChainDescription<'_> {
        let s = self.structure();
        let (fwd, up) = s.shoulder_offset_m();
        let (ua, ua_angle) = s.upper_arm();
        let (fa, fa_angle) = s.forearm();
        let (along, off) = s.hand_m();
        let home = self.home_angles();
        ChainDescription {
            name: &self.name,
            toml: self.to_toml(),
            joints: self
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| ChainJointDescription {
                    joint: j.name.clone(),
                    servo_id: j.servo.id,
                    limits_rad: [self.limits()[i].0, self.limits()[i].1],
                    rad_per_tick: j.servo.rad_per_tick(),
                    home_rad: home[i],
                })
                .collect(),
            tool_link: &self.tool.link,
            geometry: ChainGeometry {
                structure: s.kind(),
                shoulder_forward_m: fwd,
                shoulder_height_m: up,
                upper_arm_m: ua,
                upper_arm_angle_rad: ua_angle,
                forearm_m: fa,
                forearm_angle_rad: fa_angle,
                hand_along_m: along,
                hand_off_m: off,
                lateral_m: s.lateral_offset_m(),
            },
        }
    }

    /// The FK answer of angles `q` with their ticks `ticks`.
    pub fn fk_answer(&self, q: &ChainAngles, ticks: &[u16; CHAIN_JOINTS]) -> ChainFkAnswer<'_> {
        let f = self.frames(q);
        let joints = (0..CHAIN_JOINTS)
            .map(|i| {
                let (lo, hi) = self.limits()[i];
                ChainJointAnswer {
                    joint: self.joints[i].name.clone(),
                    q_rad: q[i],
                    tick: ticks[i],
                    limits_rad: [lo, hi],
                    outside_limits_rad: (lo - q[i]).max(q[i] - hi).max(0.0),
                }
            })
            .collect();
        let mut frames: Vec<ChainFrameAnswer> = (0..CHAIN_JOINTS)
            .map(|i| {
                let link = &self.joints[i].child;
                ChainFrameAnswer::new(link, link, &f.links[i])
            })
            .collect();
        frames.push(ChainFrameAnswer::new("tool", &self.tool.link, &f.tool));
        let p = f.tool_point();
        let a = f.approach(self.structure());
        ChainFkAnswer {
            arm: &self.name,
            base_link: &self.base_link,
            joints,
            frames,
            tool_point_m: [p.x, p.y, p.z],
            approach: [a.x, a.y, a.z],
        }
    }

    /// The IK answer of `sols` for the target `p`: the valid branches, or every branch
    /// with `all`, each with its nearest ticks and their error.
    pub fn ik_answer(
        &self,
        p: &Vector3<f64>,
        pitch: Option<f64>,
        approach: Option<&Vector3<f64>>,
        roll: f64,
        sols: &ChainIkSolutions,
        all: bool,
    ) -> ChainIkAnswer<'_> {
        let branches = sols
            .iter()
            .filter(|s| all || s.is_valid())
            .map(|s| {
                let ticks = self.nearest_ticks(&s.q);
                let (t, _) = self.tool_point_and_approach(&self.angles_from_ticks(&ticks));
                ChainIkBranch {
                    solution: *s,
                    violated_joint: s.violation.map(|v| self.joints[v.joint].name.clone()),
                    valid: s.is_valid(),
                    ticks,
                    tick_error_m: (t - p).norm(),
                }
            })
            .collect();
        ChainIkAnswer {
            arm: &self.name,
            target_m: [p.x, p.y, p.z],
            pitch_rad: pitch,
            approach: approach.map(|u| [u.x, u.y, u.z]),
            roll_rad: roll,
            status: sols.status(),
            branches,
        }
    }
}
