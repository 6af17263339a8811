//! Forward kinematics of a chain arm, exactly as URDF composes it: each joint's child link
//! is `parent · origin(xyz, rpy) · rotation(axis, q)`, the tool fixed to the last link.

use nalgebra::{Matrix3, Vector3};

use super::structure::Structure;
use super::{CHAIN_JOINTS, ChainAngles, ChainJoint, ToolFrame};

/// URDF's rotation of roll-pitch-yaw angles: `Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy_matrix([roll, pitch, yaw]: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The rotation about the unit axis `a` by the angle whose sine and cosine are `s`, `c`
/// (Rodrigues).
#[inline]
fn axis_rotation(a: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    Matrix3::new(
        c + x * x * t,
        x * y * t - z * s,
        x * z * t + y * s,
        y * x * t + z * s,
        c + y * y * t,
        y * z * t - x * s,
        z * x * t - y * s,
        z * y * t + x * s,
        c + z * z * t,
    )
}

/// A joint axis: exactly ±z of the joint frame (URDF's usual axis, and the SO-101's),
/// which turns two columns, or any other direction.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    Z(f64),
    Other(Vector3<f64>),
}

/// The chain's fixed transforms, as matrices (computed once, when the arm is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Compiled {
    origins: [(Matrix3<f64>, Vector3<f64>); CHAIN_JOINTS],
    axes: [Vector3<f64>; CHAIN_JOINTS],
    kinds: [Axis; CHAIN_JOINTS],
    tool: (Matrix3<f64>, Vector3<f64>),
}

impl Compiled {
    pub(super) fn new(joints: &[ChainJoint; CHAIN_JOINTS], tool: &ToolFrame) -> Compiled {
        Compiled {
            origins: joints
                .each_ref()
                .map(|j| (rpy_matrix(j.rpy), Vector3::from(j.xyz))),
            axes: joints.each_ref().map(|j| Vector3::from(j.axis).normalize()),
            kinds: joints.each_ref().map(|j| match j.axis {
                [0.0, 0.0, z] if z.abs() == 1.0 => Axis::Z(z),
                a => Axis::Other(Vector3::from(a).normalize()),
            }),
            tool: (rpy_matrix(tool.rpy), Vector3::from(tool.xyz)),
        }
    }

    /// Every frame at the angles `q`.
    pub(super) fn frames(&self, q: &ChainAngles) -> ChainFrames {
        self.frames_trig(&q.map(f64::sin_cos))
    }

    /// Every frame at the angles whose `(sin, cos)` are `trig` (the IK's Newton step
    /// carries them from one iterate to the next without calling the functions again).
    #[inline(always)]
    pub(super) fn frames_trig(&self, trig: &[(f64, f64); CHAIN_JOINTS]) -> ChainFrames {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        let mut links = [(r, p); CHAIN_JOINTS];
        let mut axes = [Vector3::zeros(); CHAIN_JOINTS];
        for i in 0..CHAIN_JOINTS {
            let (ro, to) = &self.origins[i];
            p += r * to;
            r *= ro;
            match self.kinds[i] {
                Axis::Z(sign) => {
                    // r · Rz(sign·q): the first two columns turn, the third is the axis.
                    let (s, c) = (sign * trig[i].0, trig[i].1);
                    let (c0, c1) = (r.column(0).into_owned(), r.column(1).into_owned());
                    axes[i] = r.column(2) * sign;
                    r.set_column(0, &(c0 * c + c1 * s));
                    r.set_column(1, &(c1 * c - c0 * s));
                }
                Axis::Other(a) => {
                    axes[i] = r * a;
                    r *= axis_rotation(&a, trig[i].0, trig[i].1);
                }
            }
            links[i] = (r, p);
        }
        let (rt, tt) = &self.tool;
        let tool = (r * rt, p + r * tt);
        ChainFrames { links, axes, tool }
    }
}

/// The frames of a chain arm at one configuration, in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainFrames {
    /// Each joint's child link frame (rotation, origin): the origin lies on the joint axis.
    pub links: [(Matrix3<f64>, Vector3<f64>); CHAIN_JOINTS],
    /// Each joint's axis (unit, the direction of positive rotation).
    pub axes: [Vector3<f64>; CHAIN_JOINTS],
    /// The tool frame (rotation, origin).
    pub tool: (Matrix3<f64>, Vector3<f64>),
}

impl ChainFrames {
    /// The tool point \[m\].
    pub fn tool_point(&self) -> Vector3<f64> {
        self.tool.1
    }

    /// The approach: the roll axis, pointing out of the wrist.
    pub fn approach(&self, s: &Structure) -> Vector3<f64> {
        self.axes[CHAIN_JOINTS - 1] * s.roll_outward()
    }

    /// The points the joint axes pass through (each joint's frame origin) \[m\].
    pub fn joint_points(&self) -> [Vector3<f64>; CHAIN_JOINTS] {
        self.links.map(|(_, p)| p)
    }
}

impl super::ChainArm {
    /// Every link frame and the tool frame at the model angles `q`.
    pub fn frames(&self, q: &ChainAngles) -> ChainFrames {
        self.compiled.frames(q)
    }
}
