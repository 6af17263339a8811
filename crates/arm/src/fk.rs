//! Forward kinematics: joint frames and the tool frame from model angles or ticks.
//!
//! Frames (docs/conventions.md): the base yaw q1 turns about +z; the pitch joints q2,
//! q3 (and q5, after the roll) turn about the arm's right axis r = (sin q1, −cos q1, 0),
//! positive raising elevation; the wrist roll q4 turns about the forearm direction.
//! As rotations: base_R_forearm = Rz(q1)·Ry(−(q2+q3)), base_R_tool = base_R_forearm ·
//! Rz(q4)·Ry(−q5). Links run along each frame's local z.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::description::Arm;
use crate::joint::{JOINT_COUNT, JointAngles};

/// The platform's `sin_cos` (glibc fuses the pair into one `sincos` call, faster here than
/// any inlined polynomial measured).
#[inline(always)]
fn sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// The pose of every joint frame and of the tool frame, all in the base frame B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmFrames {
    /// The yawed base frame at the origin (x = heading, z up).
    pub base_t_yaw: Isometry3<f64>,
    /// Shoulder joint frame (z along the upper arm, −y the pitch axis r).
    pub base_t_shoulder: Isometry3<f64>,
    /// Elbow joint frame (z along the forearm).
    pub base_t_elbow: Isometry3<f64>,
    /// Wrist roll joint frame (before the roll; z along the forearm).
    pub base_t_wrist_roll: Isometry3<f64>,
    /// Wrist pitch joint frame (after the roll; −y the wrist pitch axis).
    pub base_t_wrist_pitch: Isometry3<f64>,
    /// Tool frame T at the tool point (z_T approach, y_T finger closing direction).
    pub base_t_tool: Isometry3<f64>,
}

impl ArmFrames {
    /// The joint axes ω1..ω5 in the base frame (unit vectors, the direction of positive
    /// rotation), and the points they pass through \[m\].
    pub fn joint_axes(&self) -> [(Vector3<f64>, Point3<f64>); JOINT_COUNT] {
        let axis = |iso: &Isometry3<f64>, local: Vector3<f64>| {
            (iso.rotation * local, Point3::from(iso.translation.vector))
        };
        let minus_y = -Vector3::y();
        [
            axis(&self.base_t_yaw, Vector3::z()),
            axis(&self.base_t_shoulder, minus_y),
            axis(&self.base_t_elbow, minus_y),
            axis(&self.base_t_wrist_roll, Vector3::z()),
            axis(&self.base_t_wrist_pitch, minus_y),
        ]
    }
}

/// The rotation whose columns are `x`, `y`, `z` (assumed orthonormal, right-handed).
fn rotation(x: Vector3<f64>, y: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

fn iso(p: Vector3<f64>, r: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(p), r)
}

/// Everything FK computes, as plain vectors (the fast path shared by all FK entry points).
pub(crate) struct Chain {
    pub f: Vector3<f64>,
    pub left: Vector3<f64>,
    pub shoulder: Vector3<f64>,
    pub upper_dir: Vector3<f64>,
    pub elbow: Vector3<f64>,
    pub forearm_x: Vector3<f64>,
    pub forearm_z: Vector3<f64>,
    pub wrist_roll: Vector3<f64>,
    pub wrist_pitch: Vector3<f64>,
    /// Forearm x and y after the roll (y' is the finger closing direction, −y' the pitch axis).
    pub rolled_x: Vector3<f64>,
    pub rolled_y: Vector3<f64>,
    pub tool_x: Vector3<f64>,
    pub tool_z: Vector3<f64>,
    pub tool: Vector3<f64>,
}

impl Arm {
    pub(crate) fn chain(&self, q: &JointAngles) -> Chain {
        self.chain_trig(
            sin_cos(q[0]),
            sin_cos(q[1]),
            sin_cos(q[1] + q[2]),
            sin_cos(q[3]),
            sin_cos(q[4]),
        )
    }

    /// [`Arm::chain`] from the (sin, cos) of q1, q2, q2 + q3, q4 and q5.
    #[inline(always)]
    pub(crate) fn chain_trig(
        &self,
        (s1, c1): (f64, f64),
        (s2, c2): (f64, f64),
        (s23, c23): (f64, f64),
        (s4, c4): (f64, f64),
        (s5, c5): (f64, f64),
    ) -> Chain {
        let g = &self.geometry;
        let up = Vector3::z();
        let f = Vector3::new(c1, s1, 0.0);
        let left = Vector3::new(-s1, c1, 0.0);
        let shoulder = f * g.r_sk1 + up * g.h_sk1;
        let upper_dir = f * (-s2) + up * c2;
        let elbow = shoulder + upper_dir * g.l_cl1;
        let forearm_x = f * c23 + up * s23;
        let forearm_z = f * (-s23) + up * c23;
        let wrist_roll = elbow + forearm_z * g.l_cl2;
        let wrist_pitch = elbow + forearm_z * g.forearm();
        let rolled_x = forearm_x * c4 + left * s4;
        let rolled_y = left * c4 - forearm_x * s4;
        let tool_x = rolled_x * c5 + forearm_z * s5;
        let tool_z = forearm_z * c5 - rolled_x * s5;
        let tool = wrist_pitch + tool_z * g.hand();
        Chain {
            f,
            left,
            shoulder,
            upper_dir,
            elbow,
            forearm_x,
            forearm_z,
            wrist_roll,
            wrist_pitch,
            rolled_x,
            rolled_y,
            tool_x,
            tool_z,
            tool,
        }
    }

    /// The points of the chain in the base frame \[m\]: shoulder, elbow, wrist roll, wrist
    /// pitch and tool point (the links are the straight segments between them).
    pub fn joint_points(&self, q: &JointAngles) -> [Vector3<f64>; 5] {
        let c = self.chain(q);
        [c.shoulder, c.elbow, c.wrist_roll, c.wrist_pitch, c.tool]
    }

    /// The tool point \[m\] and the approach axis z_T (unit) in the base frame.
    ///
    /// The cheapest FK: what every IK round trip and quantisation search needs.
    pub fn tool_point_and_approach(&self, q: &JointAngles) -> (Vector3<f64>, Vector3<f64>) {
        let c = self.chain(q);
        (c.tool, c.tool_z)
    }

    /// The tool frame T in the base frame, `base_T_tool`.
    pub fn tool_pose(&self, q: &JointAngles) -> Isometry3<f64> {
        let c = self.chain(q);
        iso(c.tool, rotation(c.tool_x, c.rolled_y, c.tool_z))
    }

    /// Every joint frame and the tool frame, in the base frame.
    pub fn frames(&self, q: &JointAngles) -> ArmFrames {
        let c = self.chain(q);
        let up = Vector3::z();
        let yaw = rotation(c.f, c.left, up);
        let upper_x = c.left.cross(&c.upper_dir);
        let shoulder = rotation(upper_x, c.left, c.upper_dir);
        let forearm = rotation(c.forearm_x, c.left, c.forearm_z);
        ArmFrames {
            base_t_yaw: iso(Vector3::zeros(), yaw),
            base_t_shoulder: iso(c.shoulder, shoulder),
            base_t_elbow: iso(c.elbow, forearm),
            base_t_wrist_roll: iso(c.wrist_roll, forearm),
            base_t_wrist_pitch: iso(c.wrist_pitch, rotation(c.rolled_x, c.rolled_y, c.forearm_z)),
            base_t_tool: iso(c.tool, rotation(c.tool_x, c.rolled_y, c.tool_z)),
        }
    }

    /// The tool frame from servo ticks of servos 1–5 (through the calibration).
    pub fn tool_pose_from_ticks(&self, ticks: &[u8; JOINT_COUNT]) -> Isometry3<f64> {
        self.tool_pose(&self.angles_from_ticks(ticks))
    }

    /// Every frame from servo ticks of servos 1–5.
    pub fn frames_from_ticks(&self, ticks: &[u8; JOINT_COUNT]) -> ArmFrames {
        self.frames(&self.angles_from_ticks(ticks))
    }
}
