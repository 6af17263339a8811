//! What the animation needs of an arm, the Pioneer's or a chain's: its solids, its tool
//! frame and the gap between its jaws at fractional servo ticks. The solids are the
//! collision crate's ([`collision::arm_solids`], [`collision::chain_solids`]), so the
//! animation draws what the checks use.

use arm::Arm;
use arm::chain::{BodyPlace, CHAIN_JOINTS, ChainArm};
use collision::{Link, arm_solids, chain_solids};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};
use program::ProgramArm;

use super::scene::{Part, Solid};

/// An arm the animation draws.
pub trait AnimatedArm: ProgramArm {
    /// The arm's solids at servo positions `ticks` \[fractional ticks\], with their parts.
    fn solids_at(&self, ticks: &[f64; 6]) -> Vec<Solid>;
    /// The tool frame in the base frame at `ticks`.
    fn tool_frame(&self, ticks: &[f64; 6]) -> Isometry3<f64>;
    /// The gap between the jaws at `ticks` \[m\] (what grasps and releases an object).
    fn gap_m(&self, ticks: &[f64; 6]) -> f64;
    /// The parts of the gripper (a seam close-up holds them whole).
    fn gripper_parts(&self) -> Vec<Part>;
    /// The direction a welding wire held in the gripper runs, grip → tip, in the tool
    /// frame `tool` (the base frame): the Pioneer holds it across its fingers along x_T.
    fn wire_axis(&self, tool: &Isometry3<f64>) -> nalgebra::Vector3<f64> {
        tool.rotation * nalgebra::Vector3::x()
    }
}

impl AnimatedArm for Arm {
    fn solids_at(&self, ticks: &[f64; 6]) -> Vec<Solid> {
        let q: [f64; arm::JOINT_COUNT] = std::array::from_fn(|i| self.joints[i].angle(ticks[i]));
        let (links, _) = arm_solids(self, &q, self.gripper.gap(ticks[5]));
        links
            .iter()
            .map(|l| Solid {
                part: Part::Arm(l.link),
                shape: l.shape,
            })
            .collect()
    }

    fn tool_frame(&self, ticks: &[f64; 6]) -> Isometry3<f64> {
        let q: [f64; arm::JOINT_COUNT] = std::array::from_fn(|i| self.joints[i].angle(ticks[i]));
        self.tool_pose(&q)
    }

    fn gap_m(&self, ticks: &[f64; 6]) -> f64 {
        self.gripper.gap(ticks[5])
    }

    fn gripper_parts(&self) -> Vec<Part> {
        vec![Part::Arm(Link::FingerMinus), Part::Arm(Link::FingerPlus)]
    }
}

fn chain_angles(arm: &ChainArm, ticks: &[f64; 6]) -> [f64; CHAIN_JOINTS] {
    std::array::from_fn(|i| arm.joints[i].servo.angle(ticks[i]))
}

/// The Pioneer's link a chain body is coloured like: by where its link is in the chain.
fn like(place: Option<BodyPlace>) -> Link {
    match place {
        Some(BodyPlace::Base) | None => Link::Base,
        Some(BodyPlace::Joint(0)) => Link::ShoulderOffset,
        Some(BodyPlace::Joint(1)) => Link::UpperArm,
        Some(BodyPlace::Joint(2)) => Link::Forearm,
        Some(BodyPlace::Joint(3)) => Link::Wrist,
        Some(BodyPlace::Joint(_) | BodyPlace::Tool) => Link::Hand,
        Some(BodyPlace::Jaw) => Link::FingerMinus,
    }
}

impl AnimatedArm for ChainArm {
    fn solids_at(&self, ticks: &[f64; 6]) -> Vec<Solid> {
        let q = chain_angles(self, ticks);
        chain_solids(self, &q, self.jaw_angle(ticks[CHAIN_JOINTS]))
            .into_iter()
            .enumerate()
            .map(|(index, s)| Solid {
                part: Part::Body {
                    index,
                    like: like(self.body_place(index)),
                },
                shape: s.shape,
            })
            .collect()
    }

    fn tool_frame(&self, ticks: &[f64; 6]) -> Isometry3<f64> {
        let (r, p) = self.tool_pose(&chain_angles(self, ticks));
        Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        )
    }

    fn gap_m(&self, ticks: &[f64; 6]) -> f64 {
        self.jaw_gap_m(self.jaw_angle(ticks[CHAIN_JOINTS]))
    }

    /// A chain arm holds the wire along its roll axis, out of the wrist (the tool
    /// frame's z on the SO-101: `planning::chain_weld`).
    fn wire_axis(&self, tool: &Isometry3<f64>) -> nalgebra::Vector3<f64> {
        // The roll axis is fixed in the last link, and so in the tool frame: its
        // direction there, from the home pose.
        let q = self.home_angles();
        let (r, _) = self.tool_pose(&q);
        let (_, a) = self.tool_point_and_approach(&q);
        tool.rotation * (r.transpose() * a)
    }

    fn gripper_parts(&self) -> Vec<Part> {
        (0..self.bodies().len())
            .filter_map(|i| {
                let place = self.body_place(i);
                let l = like(place);
                matches!(l, Link::Hand | Link::FingerMinus)
                    .then_some(Part::Body { index: i, like: l })
            })
            .collect()
    }
}
