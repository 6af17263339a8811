//! The arm as solids in the base frame, from forward kinematics: the one model of the
//! arm's body that the animation draws and the collision checks use.
//!
//! Each link is a box (the base a cylinder) laid along the segment between two joint
//! points of the forward kinematics ([`arm::Arm::frames`]), oriented by the frame of that
//! link, so a link's [`LinkSolid::axis_ends`] are the joint points of
//! `arm.joint_points(&q)`, and the fingertips straddle the tool point of
//! `arm.tool_pose(&q)`. The cross-sections are not in the arm description; they are the
//! documented constants below.

use arm::{Arm, JointAngles};
use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::shape::Shape;

/// Radius of the base turret, a cylinder on the yaw axis from the mounting plane up to the
/// shoulder height h_SK1 \[m\].
pub const BASE_RADIUS_M: f64 = 0.04;
/// Side of the square cross-section of the shoulder offset (yaw axis → shoulder) \[m\].
pub const SHOULDER_OFFSET_WIDTH_M: f64 = 0.035;
/// Cross-section of the upper arm ČL1: (in the arm's plane, along the pitch axis) \[m\].
pub const UPPER_ARM_SECTION_M: (f64, f64) = (0.026, 0.04);
/// Cross-section of the forearm ČL2 (elbow → wrist roll) \[m\].
pub const FOREARM_SECTION_M: (f64, f64) = (0.024, 0.034);
/// Cross-section of the wrist ČL3 (wrist roll → wrist pitch; turns with the roll) \[m\].
pub const WRIST_SECTION_M: (f64, f64) = (0.03, 0.03);
/// Cross-section of the hand ČL4 (wrist pitch → gripper base) \[m\].
pub const HAND_SECTION_M: (f64, f64) = (0.022, 0.03);
/// Size of the palm at the gripper base along (x_T, z_T) \[m\]; along the closing direction
/// y_T it spans the fully open fingers.
pub const PALM_SECTION_M: (f64, f64) = (0.02, 0.008);
/// Finger thickness along the closing direction y_T \[m\].
pub const FINGER_THICKNESS_M: f64 = 0.006;
/// Finger width along x_T \[m\].
pub const FINGER_WIDTH_M: f64 = 0.014;

/// A solid of the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Link {
    /// The base turret (servo 1 turns what is above it).
    Base,
    /// The offset from the yaw axis to the shoulder joint (r_SK1).
    ShoulderOffset,
    /// ČL1, shoulder → elbow.
    UpperArm,
    /// ČL2, elbow → wrist roll.
    Forearm,
    /// ČL3, wrist roll → wrist pitch.
    Wrist,
    /// ČL4, wrist pitch → gripper base.
    Hand,
    /// The crossbar at the gripper base that carries the fingers.
    Palm,
    /// The finger on the −y_T side.
    FingerMinus,
    /// The finger on the +y_T side.
    FingerPlus,
    /// A body of a chain arm, by its index in `ChainArm::bodies` (a chain arm's base body
    /// is [`Link::Base`]); `grips`: it is part of the gripper (the moving jaw, or the link
    /// that carries the fixed jaw), and like a finger may touch the block it grips.
    Body {
        /// The body's index.
        index: u16,
        /// Whether it grips.
        grips: bool,
    },
}

impl Link {
    /// Every solid of the Pioneer Arm, in the order [`arm_solids`] returns them.
    pub const ALL: [Link; 9] = [
        Link::Base,
        Link::ShoulderOffset,
        Link::UpperArm,
        Link::Forearm,
        Link::Wrist,
        Link::Hand,
        Link::Palm,
        Link::FingerMinus,
        Link::FingerPlus,
    ];

    /// Its name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Link::Base => "base",
            Link::ShoulderOffset => "shoulder offset",
            Link::UpperArm => "upper arm",
            Link::Forearm => "forearm",
            Link::Wrist => "wrist",
            Link::Hand => "hand",
            Link::Palm => "palm",
            Link::FingerMinus => "finger (−y)",
            Link::FingerPlus => "finger (+y)",
            Link::Body { grips: true, .. } => "gripper body",
            Link::Body { .. } => "link body",
        }
    }

    /// Whether it is one of the two fingers (or a chain arm's gripping body).
    pub fn is_finger(self) -> bool {
        matches!(
            self,
            Link::FingerMinus | Link::FingerPlus | Link::Body { grips: true, .. }
        )
    }
}

/// A solid of the arm with its shape in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSolid {
    /// Which solid.
    pub link: Link,
    /// Its shape and pose.
    pub shape: Shape,
}

impl LinkSolid {
    /// The two end points of the solid's axis \[m\]: a box's local z runs from the first to
    /// the second (the centres of its −z and +z faces), a cylinder's from `start` to `end`.
    /// For the links these are the joint points they connect.
    pub fn axis_ends(&self) -> [Vector3<f64>; 2] {
        match self.shape {
            Shape::Box {
                centre,
                rotation,
                half_extents,
            } => {
                let h = rotation * Vector3::new(0.0, 0.0, half_extents.z);
                [centre - h, centre + h]
            }
            Shape::Cylinder { start, end, .. } => [start, end],
        }
    }
}

/// The rotation whose columns are `x`, `y`, `z` (orthonormal, right-handed).
fn rotation(x: Vector3<f64>, y: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// A box along the segment `a → b` (its local z), oriented by `r` (whose z must be along
/// `b − a`), with the cross-section `(along local x, along local y)`.
fn link(
    link: Link,
    a: Vector3<f64>,
    b: Vector3<f64>,
    r: UnitQuaternion<f64>,
    s: (f64, f64),
) -> LinkSolid {
    LinkSolid {
        link,
        shape: Shape::Box {
            centre: (a + b) / 2.0,
            rotation: r,
            half_extents: Vector3::new(s.0 / 2.0, s.1 / 2.0, (b - a).norm() / 2.0),
        },
    }
}

/// The arm's solids at joint angles `q` \[rad\] with the finger gap `gap_m` \[m\], in the
/// order of [`Link::ALL`], and the tool frame `base_T_tool` they were built from.
///
/// ```
/// use approx::assert_relative_eq;
/// use collision::{Link, arm_solids};
/// let arm = arm::Arm::nominal();
/// let (solids, _) = arm_solids(&arm, &[0.0; 5], 0.02); // the arm straight up
/// let upper = solids.iter().find(|s| s.link == Link::UpperArm).unwrap();
/// let [shoulder, elbow] = upper.axis_ends();
/// assert_relative_eq!(elbow - shoulder, nalgebra::Vector3::z() * 0.16, epsilon = 1e-12);
/// ```
pub fn arm_solids(arm: &Arm, q: &JointAngles, gap_m: f64) -> ([LinkSolid; 9], Isometry3<f64>) {
    let g = &arm.geometry;
    let f = arm.frames(q);
    let p = |iso: &Isometry3<f64>| iso.translation.vector;
    let yaw = f.base_t_yaw.rotation;
    let (heading, left, up) = (yaw * Vector3::x(), yaw * Vector3::y(), Vector3::z());
    let tool = f.base_t_tool;
    let (y_t, z_t) = (tool.rotation * Vector3::y(), tool.rotation * Vector3::z());
    let tool_point = p(&tool);
    let gripper_base = p(&f.base_t_wrist_pitch) + z_t * g.l_cl4;
    // The fingers' inner faces are `gap` apart, centred on the tool axis; they run from
    // the gripper base to the tool point, so the tool point is between the fingertips.
    let finger = |l: Link, side: f64| {
        let offset = y_t * (side * (gap_m + FINGER_THICKNESS_M) / 2.0);
        link(
            l,
            gripper_base + offset,
            tool_point + offset,
            tool.rotation,
            (FINGER_WIDTH_M, FINGER_THICKNESS_M),
        )
    };
    let solids = [
        LinkSolid {
            link: Link::Base,
            shape: Shape::Cylinder {
                start: Vector3::zeros(),
                end: up * g.h_sk1,
                radius: BASE_RADIUS_M,
            },
        },
        link(
            Link::ShoulderOffset,
            up * g.h_sk1,
            p(&f.base_t_shoulder),
            rotation(-up, left, heading),
            (SHOULDER_OFFSET_WIDTH_M, SHOULDER_OFFSET_WIDTH_M),
        ),
        link(
            Link::UpperArm,
            p(&f.base_t_shoulder),
            p(&f.base_t_elbow),
            f.base_t_shoulder.rotation,
            UPPER_ARM_SECTION_M,
        ),
        link(
            Link::Forearm,
            p(&f.base_t_elbow),
            p(&f.base_t_wrist_roll),
            f.base_t_elbow.rotation,
            FOREARM_SECTION_M,
        ),
        link(
            Link::Wrist,
            p(&f.base_t_wrist_roll),
            p(&f.base_t_wrist_pitch),
            f.base_t_wrist_pitch.rotation,
            WRIST_SECTION_M,
        ),
        link(
            Link::Hand,
            p(&f.base_t_wrist_pitch),
            gripper_base,
            tool.rotation,
            HAND_SECTION_M,
        ),
        LinkSolid {
            link: Link::Palm,
            shape: Shape::Box {
                centre: gripper_base,
                rotation: tool.rotation,
                half_extents: Vector3::new(
                    PALM_SECTION_M.0 / 2.0,
                    arm.gripper.gap_open_m.max(arm.gripper.gap_closed_m) / 2.0 + FINGER_THICKNESS_M,
                    PALM_SECTION_M.1 / 2.0,
                ),
            },
        },
        finger(Link::FingerMinus, -1.0),
        finger(Link::FingerPlus, 1.0),
    ];
    (solids, tool)
}
