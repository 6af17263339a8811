//! Arms described as a serial chain of revolute joints, as a URDF describes them: the
//! SO-101 and SO-100 (LeRobot's arm) and every small 5-DOF arm of the same structure.
//!
//! A [`ChainArm`] holds the URDF's own joint origins (translation and roll-pitch-yaw),
//! axes and tool frame, so its forward kinematics is the URDF's, exactly
//! ([`ChainArm::frames`]). Its model angles are the URDF's joint positions (same zero,
//! same sign). Its servos count ticks per turn ([`TurnServo`]).
//!
//! The structure is recognised when the arm is built ([`Structure`]): a vertical pan
//! axis, three parallel pitch axes across it, then a roll axis across the last pitch axis
//! (a pitch–roll wrist). The closed-form IK of that structure (module `ik`) works on the
//! ideal model derived from the chain (axes exactly parallel or perpendicular) and ends
//! with a Newton step on the exact chain, so every answer is the URDF's to 1e-9 m.

mod answer;
mod description;
mod fk;
mod ik;
mod servo;
mod structure;
mod urdf;

pub use answer::{
    ChainDescription, ChainFkAnswer, ChainFrameAnswer, ChainGeometry, ChainIkAnswer, ChainIkBranch,
    ChainJointAnswer, ChainJointDescription,
};
pub use description::{as_stored_angle, is_chain_description};
pub use fk::{ChainFrames, rpy_matrix};
pub use ik::{
    ApproachTarget, ChainBranch, ChainIkSolution, ChainIkSolutions, ChainIkStatus, ChainViolation,
};
pub use servo::{MAX_TICK, TurnServo};
pub use structure::{Structure, StructureError};
pub use urdf::{DEFAULT_TOOL_LINK, ImportError, import_urdf};

use nalgebra::{Matrix3, Vector3};

/// The number of rotary joints of a chain arm (the gripper aside).
pub const CHAIN_JOINTS: usize = 5;

/// Model angles of a chain arm \[rad\]: the URDF joint positions, in chain order.
pub type ChainAngles = [f64; CHAIN_JOINTS];

/// One revolute joint, as the URDF gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// The URDF joint's name (`shoulder_pan`).
    pub name: String,
    /// The link it hangs from.
    pub parent: String,
    /// The link it moves.
    pub child: String,
    /// The joint frame's origin in the parent link's frame \[m\].
    pub xyz: [f64; 3],
    /// The joint frame's orientation in the parent link's frame: roll, pitch, yaw about
    /// the fixed x, y, z axes \[rad\] (URDF's `rpy`).
    pub rpy: [f64; 3],
    /// The axis in the joint frame (unit).
    pub axis: [f64; 3],
    /// Its servo.
    pub servo: TurnServo,
}

/// The tool frame: fixed to the last joint's link.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolFrame {
    /// The URDF link that is the tool (`gripper_frame_link`).
    pub link: String,
    /// Its origin in the last joint's child link \[m\].
    pub xyz: [f64; 3],
    /// Its orientation there (roll, pitch, yaw \[rad\]).
    pub rpy: [f64; 3],
}

/// A chain arm: joints, tool frame, gripper, and what the URDF was.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainArm {
    /// A human-readable name.
    pub name: String,
    /// The URDF file it was imported from (its file name), if any.
    pub source: Option<String>,
    /// The URDF's root link: the base frame.
    pub base_link: String,
    /// The five revolute joints from the base to the tool.
    pub joints: [ChainJoint; CHAIN_JOINTS],
    /// The tool frame.
    pub tool: ToolFrame,
    /// The gripper's joint (its parent is a link of the chain), if the arm has one.
    pub gripper: Option<ChainJoint>,
    compiled: fk::Compiled,
    structure: Structure,
    limits: [(f64, f64); CHAIN_JOINTS],
}

impl ChainArm {
    /// Builds an arm, checking that the joints form one chain from `base_link` to the tool
    /// and recognising its structure; the error names the joint that breaks it.
    pub fn new(
        name: String,
        source: Option<String>,
        base_link: String,
        joints: [ChainJoint; CHAIN_JOINTS],
        tool: ToolFrame,
        gripper: Option<ChainJoint>,
    ) -> Result<ChainArm, StructureError> {
        let mut parent = base_link.as_str();
        for j in &joints {
            if j.parent != parent {
                return Err(StructureError::at_joint(
                    &j.name,
                    format!(
                        "its parent link is `{}`, but the chain reaches `{parent}` before it",
                        j.parent
                    ),
                ));
            }
            if Vector3::from(j.axis).norm() < 1e-9 {
                return Err(StructureError::at_joint(&j.name, "its axis is zero".into()));
            }
            parent = &j.child;
        }
        if let Some(g) = &gripper {
            let links: Vec<&str> = std::iter::once(base_link.as_str())
                .chain(joints.iter().map(|j| j.child.as_str()))
                .collect();
            if !links.contains(&g.parent.as_str()) {
                return Err(StructureError::at_joint(
                    &g.name,
                    format!(
                        "the gripper hangs from `{}`, not a link of the arm",
                        g.parent
                    ),
                ));
            }
        }
        let compiled = fk::Compiled::new(&joints, &tool);
        let structure = Structure::recognise(&joints, &tool, &compiled)?;
        let limits = joints.each_ref().map(|j| j.servo.limits());
        Ok(ChainArm {
            name,
            source,
            base_link,
            joints,
            tool,
            gripper,
            compiled,
            structure,
            limits,
        })
    }

    /// The recognised structure and its ideal model.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// Joint limits `(lowest, highest)` \[rad\], from the servos' tick ranges.
    pub fn limits(&self) -> &[(f64, f64); CHAIN_JOINTS] {
        &self.limits
    }

    /// Whether every angle lies inside its limits (with `tol` \[rad\] of slack).
    pub fn within_limits(&self, q: &ChainAngles, tol: f64) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(&a, &(lo, hi))| a >= lo - tol && a <= hi + tol)
    }

    /// Model angles of the joints' ticks.
    pub fn angles_from_ticks(&self, ticks: &[u16; CHAIN_JOINTS]) -> ChainAngles {
        std::array::from_fn(|i| self.joints[i].servo.angle(f64::from(ticks[i])))
    }

    /// The nearest ticks of model angles (clamped into each servo's range).
    pub fn nearest_ticks(&self, q: &ChainAngles) -> [u16; CHAIN_JOINTS] {
        std::array::from_fn(|i| self.joints[i].servo.nearest_tick(q[i]))
    }

    /// The model angles of the servos' home ticks.
    pub fn home_angles(&self) -> ChainAngles {
        std::array::from_fn(|i| {
            let s = &self.joints[i].servo;
            s.angle(f64::from(s.home))
        })
    }

    /// The tool point \[m\] and the approach (the roll axis, pointing out of the wrist).
    pub fn tool_point_and_approach(&self, q: &ChainAngles) -> (Vector3<f64>, Vector3<f64>) {
        let f = self.frames(q);
        (f.tool_point(), f.approach(&self.structure))
    }

    /// The approach's angle above the horizontal in the arm's vertical plane at `q`,
    /// measured from the direction the arm faces \[rad\] (what [`ApproachTarget::Pitch`]
    /// asks for; −π/2 is the gripper pointing down).
    pub fn approach_pitch(&self, q: &ChainAngles) -> f64 {
        let (_, a) = self.tool_point_and_approach(q);
        let s = &self.structure;
        let (st, ct) = (s.s_pan * q[0]).sin_cos();
        let ef = Vector3::new(
            ct * s.e_f.x - st * s.e_f.y,
            st * s.e_f.x + ct * s.e_f.y,
            0.0,
        );
        a.z.atan2(a.dot(&ef))
    }

    /// The accuracy at the servos: the farthest the tool point moves, to first order, when
    /// each of the five servos stands anywhere within half a tick of `q` \[m\]
    /// (Σᵢ |ωᵢ × (p − oᵢ)| · ½ tick, the worst case of the tick grid's rounding).
    pub fn tick_error_bound_m(&self, q: &ChainAngles) -> f64 {
        let f = self.frames(q);
        let p = f.tool_point();
        (0..CHAIN_JOINTS)
            .map(|i| {
                let lever = f.axes[i].cross(&(p - f.links[i].1)).norm();
                lever * 0.5 * self.joints[i].servo.rad_per_tick()
            })
            .sum()
    }

    /// The tool frame's rotation and origin in the base frame.
    pub fn tool_pose(&self, q: &ChainAngles) -> (Matrix3<f64>, Vector3<f64>) {
        let f = self.frames(q);
        f.tool
    }
}

#[cfg(test)]
mod tests;
