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
mod body;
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
pub use body::{
    InertialError, LinkBody, MAX_BODY_EDGE_M, MAX_BODY_MASS_KG, MIN_BODY_DENSITY_KG_M3,
    MIN_BODY_EDGE_M, MIN_BODY_MASS_KG,
};
pub use description::{as_stored_angle, is_chain_description};
pub use fk::{ChainFrames, rpy_matrix};
pub use ik::{
    ApproachTarget, ChainBranch, ChainIkSolution, ChainIkSolutions, ChainIkStatus, ChainViolation,
};
pub use servo::{MAX_TICK, TurnServo};
pub use structure::{Structure, StructureError};
pub use urdf::{
    DEFAULT_TOOL_LINK, ImportError, Imported, LeftOut, import_urdf, import_urdf_report,
};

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

/// A point of a chain arm that can be its lowest ([`ChainArm::lowest_point`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LowestPart {
    /// The tool point.
    ToolPoint,
    /// Joint i's origin.
    Joint(usize),
    /// A corner of body i (of [`ChainArm::bodies`]).
    Body(usize),
}

/// Where a body's link is in the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyPlace {
    /// The base link.
    Base,
    /// The child link of joint i (0-based).
    Joint(usize),
    /// The tool link (fixed to the last joint's child).
    Tool,
    /// The gripper's moving link.
    Jaw,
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
    /// The links' bodies (boxes), set by [`ChainArm::with_bodies`]; none by default.
    bodies: Vec<LinkBody>,
    places: Vec<BodyPlace>,
    /// Per body: whether the desk check measures it (`body_moves_vertically`).
    desk_checked: Vec<bool>,
    /// Per body: its box's rotation and centre in its link's frame (from `bodies`).
    body_frames: Vec<(Matrix3<f64>, Vector3<f64>)>,
    pan_vertical: bool,
    /// The tool point's distance from the gripper joint's axis \[m\] (0 without one).
    jaw_radius_m: f64,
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
        let pan_axis = compiled.frames(&[0.0; CHAIN_JOINTS]).axes[0];
        // Within 1e-4 rad: the URDFs round π to 3.14159, which tilts the SO-101's pan
        // axis by 2.7e-6 rad (a height change under a micrometre on its links).
        let pan_vertical = pan_axis.x.hypot(pan_axis.y) <= 1e-4;
        let structure = Structure::recognise(&joints, &tool, &compiled)?;
        let limits = joints.each_ref().map(|j| j.servo.limits());
        let mut arm = ChainArm {
            name,
            source,
            base_link,
            joints,
            tool,
            gripper,
            bodies: Vec::new(),
            places: Vec::new(),
            desk_checked: Vec::new(),
            body_frames: Vec::new(),
            pan_vertical,
            jaw_radius_m: 0.0,
            compiled,
            structure,
            limits,
        };
        arm.jaw_radius_m = arm.jaw_axis_distance();
        Ok(arm)
    }

    /// The tool point's distance from the gripper joint's axis \[m\] (0 without one).
    fn jaw_axis_distance(&self) -> f64 {
        let Some(g) = &self.gripper else {
            return 0.0;
        };
        let f = self.frames(&[0.0; CHAIN_JOINTS]);
        let (r, p) = self.link_pose(&f, self.place_of(&g.parent).unwrap_or(BodyPlace::Base));
        let o = p + r * Vector3::from(g.xyz);
        let a = (r * fk::rpy_matrix(g.rpy) * Vector3::from(g.axis)).normalize();
        let d = f.tool_point() - o;
        (d - a * d.dot(&a)).norm()
    }

    /// The arm with these bodies (a link may have several boxes). Each body's link must be the
    /// base link, a joint's child, the tool link or the gripper's moving link; the error
    /// names the body that is not.
    pub fn with_bodies(mut self, bodies: Vec<LinkBody>) -> Result<ChainArm, StructureError> {
        let mut places = Vec::with_capacity(bodies.len());
        for b in &bodies {
            places.push(self.place_of(&b.link).ok_or_else(|| {
                StructureError {
                    at: format!("body of `{}`", b.link),
                    reason: "not a link of the arm (the base link, a joint's child, the tool \
                         link or the gripper's moving link)"
                        .into(),
                }
            })?);
        }
        self.body_frames = bodies
            .iter()
            .map(|b| (b.rotation(), Vector3::from(b.xyz)))
            .collect();
        self.bodies = bodies;
        self.places = places;
        self.desk_checked = (0..self.bodies.len())
            .map(|i| self.body_moves_vertically(i))
            .collect();
        Ok(self)
    }

    /// The links' bodies.
    pub fn bodies(&self) -> &[LinkBody] {
        &self.bodies
    }

    /// Where body `i`'s link is in the chain.
    pub fn body_place(&self, i: usize) -> Option<BodyPlace> {
        self.places.get(i).copied()
    }

    /// The gap between the jaws at the tool point with the gripper's joint at `jaw`
    /// \[rad\] \[m\]: the chord the tool point sweeps turning about the jaw's axis from
    /// the URDF's zero (the jaws closed, LeRobot's convention) to `jaw`, opening toward
    /// the side of the zero with the larger range of the joint's limits (the SO-101's
    /// −10°..100°: positive opens); 0 without a gripper or past closed.
    pub fn jaw_gap_m(&self, jaw: f64) -> f64 {
        let Some(g) = &self.gripper else {
            return 0.0;
        };
        let (lo, hi) = g.servo.limits();
        let opening = if hi.abs() >= lo.abs() { jaw } else { -jaw };
        if opening.is_nan() || opening <= 0.0 {
            return 0.0;
        }
        2.0 * self.jaw_radius_m * (opening.min(std::f64::consts::PI) / 2.0).sin()
    }

    fn place_of(&self, link: &str) -> Option<BodyPlace> {
        if link == self.base_link {
            return Some(BodyPlace::Base);
        }
        if let Some(i) = self.joints.iter().position(|j| j.child == link) {
            return Some(BodyPlace::Joint(i));
        }
        if link == self.tool.link {
            return Some(BodyPlace::Tool);
        }
        self.gripper
            .as_ref()
            .filter(|g| g.child == link)
            .map(|_| BodyPlace::Jaw)
    }

    /// The gripper joint's angle \[rad\] at a (fractional) tick of its servo; 0 without a
    /// gripper.
    pub fn jaw_angle(&self, tick: f64) -> f64 {
        self.gripper.as_ref().map_or(0.0, |g| g.servo.angle(tick))
    }

    /// Each body's box in the base frame at the angles `q` with the jaw at `jaw` \[rad\]:
    /// (rotation, centre), in the order of [`ChainArm::bodies`].
    pub fn body_boxes(&self, q: &ChainAngles, jaw: f64) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
        self.body_boxes_in(&self.frames(q), jaw)
    }

    fn body_boxes_in(&self, f: &ChainFrames, jaw: f64) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
        self.boxes_iter(f, jaw).collect()
    }

    /// Each body's box (rotation, centre) in the base frame, from the frames `f` with the
    /// jaw at `jaw` \[rad\], in the order of the bodies (without allocating: the desk
    /// check visits millions of states).
    fn boxes_iter<'a>(
        &'a self,
        f: &'a ChainFrames,
        jaw: f64,
    ) -> impl Iterator<Item = (Matrix3<f64>, Vector3<f64>)> + 'a {
        let jaw_frame = self.gripper.as_ref().map(|g| {
            let (r, p) = self.link_pose(f, self.place_of(&g.parent).unwrap_or(BodyPlace::Base));
            let a = Vector3::from(g.axis).normalize();
            let turn = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(a), jaw);
            (
                r * fk::rpy_matrix(g.rpy) * turn.matrix(),
                p + r * Vector3::from(g.xyz),
            )
        });
        self.places
            .iter()
            .zip(&self.body_frames)
            .map(move |(&place, (rb, pb))| {
                let (r, p) = match place {
                    BodyPlace::Jaw => jaw_frame.unwrap_or((Matrix3::identity(), Vector3::zeros())),
                    other => self.link_pose(f, other),
                };
                (r * rb, p + r * pb)
            })
    }

    /// Whether the height of a body changes as the arm moves: not for the base link's,
    /// nor, when the first joint turns about the vertical (a pan), for its link's.
    pub fn body_moves_vertically(&self, body: usize) -> bool {
        match self.places.get(body) {
            Some(BodyPlace::Base) | None => false,
            Some(BodyPlace::Joint(0)) => !self.pan_is_vertical(),
            Some(_) => true,
        }
    }

    /// Whether the first joint turns about the vertical, within 1e-4 rad (its axis is
    /// fixed in the base frame): then nothing on its link changes height.
    pub fn pan_is_vertical(&self) -> bool {
        self.pan_vertical
    }

    /// The lowest point of the arm at the angles `q` with the jaw at `jaw` \[rad\] among
    /// the points whose height changes as it moves: the tool point, the joint origins
    /// after the first (after the second when the first is a pan about the vertical) and
    /// the corners of every body whose height changes
    /// ([`ChainArm::body_moves_vertically`]); with what it is.
    pub fn lowest_point(&self, q: &ChainAngles, jaw: f64) -> (f64, LowestPart) {
        let f = self.frames(q);
        let mut best = (f.tool_point().z, LowestPart::ToolPoint);
        let fixed_joints = if self.pan_is_vertical() { 2 } else { 1 };
        for (i, p) in f.joint_points().iter().enumerate().skip(fixed_joints) {
            if p.z < best.0 {
                best = (p.z, LowestPart::Joint(i));
            }
        }
        if self.bodies.is_empty() {
            return best;
        }
        for (i, (r, c)) in self.boxes_iter(&f, jaw).enumerate() {
            if !self.desk_checked[i] {
                continue;
            }
            // The lowest corner of a box: its centre less each half edge's drop.
            let h = self.bodies[i].half_extents();
            let z = c.z - (0..3).map(|k| r[(2, k)].abs() * h[k]).sum::<f64>();
            if z < best.0 {
                best = (z, LowestPart::Body(i));
            }
        }
        best
    }

    /// The name of a [`LowestPart`] in messages.
    pub fn part_name(&self, part: LowestPart) -> String {
        match part {
            LowestPart::ToolPoint => "the tool point".into(),
            LowestPart::Joint(i) => format!("the {} joint", self.joints[i].name),
            LowestPart::Body(i) => format!("the {} body", self.bodies[i].link),
        }
    }

    fn link_pose(&self, f: &ChainFrames, place: BodyPlace) -> (Matrix3<f64>, Vector3<f64>) {
        match place {
            BodyPlace::Base | BodyPlace::Jaw => (Matrix3::identity(), Vector3::zeros()),
            BodyPlace::Joint(i) => f.links[i],
            BodyPlace::Tool => f.tool,
        }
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
