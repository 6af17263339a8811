//! Recognising a chain's structure, and the ideal model its closed-form IK works on.
//!
//! Supported: the pitch–roll 5-DOF arm (SO-101, SO-100, AL5D, PX150): a pan axis along
//! the base frame's z, three parallel pitch axes perpendicular to it, and a roll axis
//! perpendicular to the last pitch axis. Axes count as parallel or perpendicular within
//! [`AXIS_TOL_RAD`] (URDF files round π/2 to 1.5708, 3.7e-6 rad off); the ideal model
//! snaps them and the IK's last Newton step on the exact chain absorbs the difference.
//!
//! The ideal model lives in the arm's plane at zero pan: `f` forward, `w` along the pitch
//! axes (lateral), `z` up; every point is measured from the pan axis.

use std::fmt;

use nalgebra::Vector3;

use super::fk::Compiled;
use super::{CHAIN_JOINTS, ChainJoint, ToolFrame};

/// How far from parallel or perpendicular two axes may be and still count as such \[rad\].
pub const AXIS_TOL_RAD: f64 = 1e-3;

/// Why a chain is not a structure the toolkit supports: the joint (or link) that breaks
/// it, and how.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct StructureError {
    /// `joint `name`` or `tool link `name``.
    pub at: String,
    /// What is wrong, in words.
    pub reason: String,
}

impl StructureError {
    pub(super) fn at_joint(name: &str, reason: String) -> StructureError {
        StructureError {
            at: format!("joint `{name}`"),
            reason,
        }
    }
}

impl fmt::Display for StructureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.reason)
    }
}

/// A point or vector in the arm's plane coordinates (forward, lateral, up) \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Planar {
    pub x: f64,
    pub l: f64,
    pub z: f64,
}

/// A recognised structure with its ideal model (a pitch–roll arm: the only one so far).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Structure {
    /// +1 when the pan joint turns about +z, −1 about −z.
    pub(super) s_pan: f64,
    /// The pan axis' horizontal position \[m\].
    pub(super) pan_xy: [f64; 2],
    /// Forward and lateral unit vectors at zero pan (horizontal).
    pub(super) e_f: Vector3<f64>,
    pub(super) e_l: Vector3<f64>,
    /// Signs of the pitch joints' axes along `e_l`.
    pub(super) s_pitch: [f64; 3],
    /// The shoulder pitch axis' point, in plane coordinates.
    pub(super) shoulder: Planar,
    /// Upper arm and forearm in the plane: length \[m\] and angle at zero \[rad\].
    pub(super) upper: (f64, f64),
    pub(super) forearm: (f64, f64),
    /// `(sin, cos)` of the upper arm's angle, and of the forearm's angle less it.
    pub(super) upper_trig: (f64, f64),
    pub(super) bend_trig: (f64, f64),
    /// The wrist pitch joint's lateral coordinate \[m\].
    pub(super) wrist_lateral: f64,
    /// Wrist pitch joint → roll joint, and roll joint → tool point, at zero \[m\].
    pub(super) wrist_to_roll: Planar,
    pub(super) roll_to_tool: Planar,
    /// The approach (roll axis, outward) at zero, in the plane: (x, z), unit.
    pub(super) approach0: (f64, f64),
    /// +1 when the roll joint's axis points outward, −1 inward.
    pub(super) s_roll: f64,
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The angle of two axes from parallel (either direction) \[rad\].
fn off_parallel(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let t = angle_between(a, b);
    t.min(std::f64::consts::PI - t)
}

/// The angle of two axes from perpendicular \[rad\].
fn off_perpendicular(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (angle_between(a, b) - std::f64::consts::FRAC_PI_2).abs()
}

fn fmt_axis(a: &Vector3<f64>) -> String {
    format!("({:.4}, {:.4}, {:.4})", a.x, a.y, a.z)
}

impl Structure {
    /// The structure of the chain at zero, or the first joint that breaks it.
    pub(super) fn recognise(
        joints: &[ChainJoint; CHAIN_JOINTS],
        tool: &ToolFrame,
        compiled: &Compiled,
    ) -> Result<Structure, StructureError> {
        let f0 = compiled.frames(&[0.0; CHAIN_JOINTS]);
        let u = f0.axes;
        let p = f0.joint_points();
        let up = Vector3::z();
        let name = |i: usize| joints[i].name.as_str();
        let deg = |r: f64| r.to_degrees();
        let off = off_parallel(&u[0], &up);
        if off > AXIS_TOL_RAD {
            return Err(StructureError::at_joint(
                name(0),
                format!(
                    "the first joint must turn about the base frame's z (a pan axis); its \
                     axis {} is {:.3} deg from it",
                    fmt_axis(&u[0]),
                    deg(off)
                ),
            ));
        }
        let off = off_perpendicular(&u[1], &u[0]);
        if off > AXIS_TOL_RAD {
            return Err(StructureError::at_joint(
                name(1),
                format!(
                    "the second joint must pitch, its axis perpendicular to `{}`'s; it is \
                     {:.3} deg from perpendicular",
                    name(0),
                    deg(off)
                ),
            ));
        }
        for i in [2, 3] {
            let off = off_parallel(&u[i], &u[1]);
            if off > AXIS_TOL_RAD {
                let reason = if i == 3 && off_perpendicular(&u[3], &u[2]) <= AXIS_TOL_RAD {
                    format!(
                        "a roll before the last pitch joint (a roll–pitch wrist, the Pioneer \
                         Arm's structure) is not supported for URDF arms; its axis is {:.3} \
                         deg from `{}`'s",
                        deg(off),
                        name(1)
                    )
                } else {
                    format!(
                        "a pitch joint's axis must be parallel to `{}`'s; it is {:.3} deg \
                         from it",
                        name(1),
                        deg(off)
                    )
                };
                return Err(StructureError::at_joint(name(i), reason));
            }
        }
        let off = off_perpendicular(&u[4], &u[3]);
        if off > AXIS_TOL_RAD {
            let reason = if off_parallel(&u[4], &u[3]) <= AXIS_TOL_RAD {
                "its axis is parallel to the pitch axes: a fourth pitch joint, not a wrist \
                 roll (a 5-DOF arm needs the roll to aim the gripper)"
                    .to_string()
            } else {
                format!(
                    "the wrist roll's axis must be perpendicular to `{}`'s; it is {:.3} deg \
                     from perpendicular",
                    name(3),
                    deg(off)
                )
            };
            return Err(StructureError::at_joint(name(4), reason));
        }
        // The plane at zero pan: w along the pitch axes (horizontal), f = w × z.
        let w = (u[1] - up * u[1].dot(&up)).normalize();
        let e_f = w.cross(&up);
        let e_l = w;
        let c = p[0];
        let planar = |v: Vector3<f64>| Planar {
            x: v.dot(&e_f),
            l: v.dot(&e_l),
            z: v.dot(&up),
        };
        let at = |v: Vector3<f64>| {
            let mut q = planar(v - c);
            q.z = v.z;
            q
        };
        let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
        let (shoulder, elbow, wrist) = (at(p[1]), at(p[2]), at(p[3]));
        let link = |a: Planar, b: Planar| {
            let (dx, dz) = (b.x - a.x, b.z - a.z);
            (dx.hypot(dz), dz.atan2(dx))
        };
        let upper = link(shoulder, elbow);
        let forearm = link(elbow, wrist);
        for (i, (len, _)) in [(2, upper), (3, forearm)] {
            if len < 1e-6 {
                return Err(StructureError::at_joint(
                    name(i),
                    format!(
                        "it lies on `{}`'s axis (a link of {len:.2e} m in the arm's plane)",
                        name(i - 1)
                    ),
                ));
            }
        }
        // The approach is the roll axis, pointing from the wrist toward the tool.
        let tool_point = f0.tool.1;
        let outward = {
            let lever = p[4] - p[3];
            let along = u[4].dot(&lever);
            if along.abs() > 1e-6 {
                sign(along)
            } else {
                sign(u[4].dot(&(tool_point - p[3])))
            }
        };
        let a = u[4] * outward;
        let a_plane = (a - w * a.dot(&w)).normalize();
        let approach0 = (a_plane.dot(&e_f), a_plane.dot(&up));
        if tool.link.is_empty() {
            return Err(StructureError {
                at: "the tool link".into(),
                reason: "it has no name".into(),
            });
        }
        Ok(Structure {
            s_pan: sign(u[0].dot(&up)),
            pan_xy: [c.x, c.y],
            e_f,
            e_l,
            s_pitch: [sign(u[1].dot(&w)), sign(u[2].dot(&w)), sign(u[3].dot(&w))],
            shoulder,
            upper,
            forearm,
            upper_trig: upper.1.sin_cos(),
            bend_trig: (forearm.1 - upper.1).sin_cos(),
            wrist_lateral: wrist.l,
            wrist_to_roll: planar(p[4] - p[3]),
            roll_to_tool: planar(tool_point - p[4]),
            approach0,
            s_roll: sign(u[4].dot(&a_plane)),
        })
    }

    /// The pan axis' horizontal position in the base frame \[m\].
    pub fn pan_point_m(&self) -> [f64; 2] {
        self.pan_xy
    }

    /// The direction the arm faces at zero pan (horizontal, unit).
    pub fn forward_at_zero(&self) -> Vector3<f64> {
        self.e_f
    }

    /// The structure's name in description files: `pitch-roll`.
    pub fn kind(&self) -> &'static str {
        "pitch-roll"
    }

    /// +1 when the roll joint's axis points out of the wrist, −1 when it points in.
    pub fn roll_outward(&self) -> f64 {
        self.s_roll
    }

    /// The shoulder pitch axis: forward of the pan axis and above the base frame's origin,
    /// at zero \[m\].
    pub fn shoulder_offset_m(&self) -> (f64, f64) {
        (self.shoulder.x, self.shoulder.z)
    }

    /// Shoulder → elbow in the arm's plane: length \[m\] and direction above forward at
    /// zero \[rad\].
    pub fn upper_arm(&self) -> (f64, f64) {
        self.upper
    }

    /// Elbow → wrist pitch joint: length \[m\] and direction at zero \[rad\].
    pub fn forearm(&self) -> (f64, f64) {
        self.forearm
    }

    /// The tool point's sideways offset from the pan axis at zero roll \[m\].
    pub fn lateral_offset_m(&self) -> f64 {
        self.wrist_lateral + self.wrist_to_roll.l + self.roll_to_tool.l
    }

    /// Wrist pitch joint → tool point at zero: along the approach and off it \[m\].
    pub fn hand_m(&self) -> (f64, f64) {
        let (ax, az) = self.approach0;
        let (dx, dz) = (
            self.wrist_to_roll.x + self.roll_to_tool.x,
            self.wrist_to_roll.z + self.roll_to_tool.z,
        );
        (dx * ax + dz * az, (dz * ax - dx * az).abs())
    }
}
