//! The arm as solids in the base frame: pure geometry from servo ticks, no drawing.
//!
//! The paper animated the arm as boxes arranged in a tree, driven by the six servo inputs
//! (its Figs. 7 and 9). Here each link is a box (or, for the base, a cylinder) laid along
//! the segment between two joint points of the forward kinematics (`arm::Arm::frames`),
//! oriented by the frame of that link, so the solids follow FK exactly: a link's
//! [`Solid::axis_ends`] are the joint points of `arm.joint_points(&q)`, and the fingertips
//! straddle the tool point of `arm.tool_pose(&q)`. The cross-sections are not in the
//! arm description; they are the documented constants below. A chain arm's solids are its
//! links' boxes, from its description ([`AnimatedArm`]).

use collision::Link;
use nalgebra::Vector3;

pub use collision::Shape;

use super::guides::{Caster, HeightGuide};
use super::mesh::cube_edges;
use super::overlay::{Overlay, OverlayState};
use super::posed::AnimatedArm;

/// Radius of the welding wire \[m\].
pub const WIRE_RADIUS_M: f64 = 0.0015;
/// How much larger than its object a place target's outline cube is on each side \[m\]
/// (its bottom stays at the object's: an object set down on its target shows the outline
/// around and above it, and one on the floor has its outline on the floor).
pub const TARGET_MARGIN_M: f64 = 0.002;

/// What a solid or line belongs to (it sets the colour).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// A solid of the arm (the two fingers share one colour).
    Arm(Link),
    /// A body of a chain arm: its index in `ChainArm::bodies`, coloured like the
    /// Pioneer's link in its place (the jaw like the fingers).
    Body {
        /// The body's index.
        index: usize,
        /// The Pioneer's link whose colour it takes.
        like: Link,
    },
    /// A pick-and-place object, by its index in [`Overlay::objects`].
    Object(usize),
    /// The welding wire held in the fingers.
    Wire,
    /// The weld seam (a line).
    Seam,
    /// The path of the wire tip so far (a line).
    WireTrace,
    /// A fixed box of the scene (the robot's deck, a fixture).
    SceneBox,
    /// The tool point's path over the whole program (a line).
    ToolPath,
    /// The place target of an object, by its index in [`Overlay::objects`] (an outline
    /// cube, lines in the object's colour).
    Target(usize),
    /// A drop line from an object or a point to the mounting plane (see [`HeightGuide`]).
    DropLine,
}

/// A coloured shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solid {
    /// What it belongs to.
    pub part: Part,
    /// Its shape and pose.
    pub shape: Shape,
}

impl Solid {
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

/// A polyline in the base frame (drawn as a line, not a solid).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// What it belongs to.
    pub part: Part,
    /// Its vertices \[m\].
    pub points: Vec<Vector3<f64>>,
}

/// Everything drawn in one frame, in the base frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The arm's links, the gripper, the objects and the wire.
    pub solids: Vec<Solid>,
    /// The tool path, the seam, the wire-tip trace and the edges of the place targets.
    pub lines: Vec<Polyline>,
    /// The drop lines and shadows on z = 0: of the objects (in overlay order), then of the
    /// wire tip with a wire, else of the tool point.
    pub guides: Vec<HeightGuide>,
}

impl Scene {
    /// The scene at servo positions `ticks` \[fractional ticks of servos 1–6\], with the
    /// overlay (objects, seam, wire) in the state `state` (see
    /// [`OverlaySim`](super::OverlaySim)).
    ///
    /// Ticks become model angles through the calibration (`arm.joints[i].angle`), the
    /// gripper tick a finger gap through `arm.gripper.gap`. Solids, in this order: the
    /// arm's ([`AnimatedArm::solids_at`]: the Pioneer's base, shoulder offset, upper arm,
    /// forearm, wrist, hand, palm, the two fingers (−y_T then +y_T); a chain arm's bodies
    /// in its description's order), the objects (in overlay order), the wire (with a stick-out), the scene's
    /// boxes; lines: the tool path, the seam, the wire-tip trace, the edges of each
    /// object's place target (12 two-point lines per target, in overlay order); guides:
    /// see [`Scene::guides`].
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use report::{Link, Overlay, OverlaySim, Part, Scene};
    /// let arm = arm::Arm::nominal();
    /// let overlay = Overlay::default();
    /// let centre = [127.0; 6]; // every servo at its centre tick: the arm points straight up
    /// let scene = Scene::at(&arm, &centre, &overlay, OverlaySim::new(&overlay).state());
    /// let upper = scene.solids.iter().find(|s| s.part == Part::Arm(Link::UpperArm)).unwrap();
    /// let [shoulder, elbow] = upper.axis_ends();
    /// assert_relative_eq!(elbow - shoulder, nalgebra::Vector3::z() * 0.16, epsilon = 1e-12);
    /// ```
    pub fn at<A: AnimatedArm>(
        arm: &A,
        ticks: &[f64; 6],
        overlay: &Overlay,
        state: &OverlayState,
    ) -> Scene {
        // The collision checks use these very solids.
        let mut solids = arm.solids_at(ticks);
        let tool = arm.tool_frame(ticks);
        let wire = arm.wire_axis(&tool);
        let tool_point = tool.translation.vector;
        for (i, (o, pose)) in overlay
            .objects
            .iter()
            .zip(&state.base_t_objects)
            .enumerate()
        {
            solids.push(Solid {
                part: Part::Object(i),
                shape: Shape::Box {
                    centre: pose.translation.vector,
                    rotation: pose.rotation,
                    half_extents: Vector3::repeat(o.size_m / 2.0),
                },
            });
        }
        if let Some(stick_out) = overlay.wire_stick_out_m {
            solids.push(Solid {
                part: Part::Wire,
                shape: Shape::Cylinder {
                    start: tool_point,
                    end: tool_point + wire * stick_out,
                    radius: WIRE_RADIUS_M,
                },
            });
        }
        solids.extend(overlay.boxes.iter().map(|&shape| Solid {
            part: Part::SceneBox,
            shape,
        }));
        let mut lines = Vec::new();
        if let Some(path) = &overlay.tool_path {
            lines.push(Polyline {
                part: Part::ToolPath,
                points: path.clone(),
            });
        }
        if let Some(seam) = &overlay.seam {
            lines.push(Polyline {
                part: Part::Seam,
                points: seam.clone(),
            });
        }
        if overlay.wire_stick_out_m.is_some() && !state.wire_trace.is_empty() {
            lines.push(Polyline {
                part: Part::WireTrace,
                points: state.wire_trace.clone(),
            });
        }
        for (i, o) in overlay.objects.iter().enumerate() {
            if let Some(target) = o.target {
                let side = o.size_m + 2.0 * TARGET_MARGIN_M;
                let centre = target + Vector3::z() * TARGET_MARGIN_M;
                lines.extend(cube_edges(centre, side).into_iter().map(|e| Polyline {
                    part: Part::Target(i),
                    points: e.to_vec(),
                }));
            }
        }
        let mut guides: Vec<HeightGuide> = solids
            .iter()
            .filter_map(|s| match s.part {
                Part::Object(i) => Some(HeightGuide::of_shape(Caster::Object(i), &s.shape)),
                _ => None,
            })
            .collect();
        guides.push(match overlay.wire_stick_out_m {
            Some(stick_out) => {
                HeightGuide::of_point(Caster::WireTip, tool_point + wire * stick_out)
            }
            None => HeightGuide::of_point(Caster::ToolPoint, tool_point),
        });
        Scene {
            solids,
            lines,
            guides,
        }
    }
}
