//! What the animation draws besides the arm: objects carried in pick and place and their
//! place targets, and the welding seam, wire and wire-tip trace; simulated
//! deterministically in time order.
//!
//! Grasping is geometric, not physical: an object is picked up when the gripper *closes*
//! (its gap falls from above to at most the object's width plus [`GRASP_MARGIN_M`]
//! between two consecutive steps; the simulation steps through every keyframe, where the
//! gripper starts and stops, as well as every frame) while the tool point is within [`GRASP_DISTANCE_M`] of
//! the object's centre. From then on the object keeps its pose relative to the tool frame
//! T; it is released when the gap opens beyond that threshold again and then stays where
//! it was let go (there is no gravity).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use program::Program;

use super::posed::AnimatedArm;

/// How much wider than an object the finger gap may be for a grasp \[m\] (the fingers of a
/// planned program close a few millimetres narrower than the object, see the task's
/// `squeeze_m`).
pub const GRASP_MARGIN_M: f64 = 0.002;
/// How far the tool point may be from an object's centre for a grasp \[m\] (covers the
/// quantisation error of a planned grasp point, a few millimetres).
pub const GRASP_DISTANCE_M: f64 = 0.01;

/// A cube that the gripper can carry (pick and place).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarriedObject {
    /// Its edge length \[m\]; also the width the fingers must close to.
    pub size_m: f64,
    /// Its centre at the start, base frame \[m\] (axis-aligned with the base frame).
    pub start: Vector3<f64>,
    /// Where it is to go: its centre at the place point, base frame \[m\], drawn as an
    /// outline cube in its colour (`None` draws no target).
    pub target: Option<Vector3<f64>>,
}

/// What to draw besides the arm. The default draws the arm alone.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Overlay {
    /// Objects to carry (pick and place).
    pub objects: Vec<CarriedObject>,
    /// A weld seam, a polyline in the base frame \[m\], drawn as a line.
    pub seam: Option<Vec<Vector3<f64>>>,
    /// A welding wire held in the fingers along +x_T, sticking out this far from the tool
    /// point \[m\]; its tip leaves a trace.
    pub wire_stick_out_m: Option<f64>,
    /// Fixed boxes of the scene (the robot's deck, fixtures), drawn as solids.
    pub boxes: Vec<collision::Shape>,
    /// The tool point's path over the whole program \[m\] (the descents, lifts and the
    /// transfers between them), drawn as a line.
    pub tool_path: Option<Vec<Vector3<f64>>>,
}

/// The overlay at one frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OverlayState {
    /// The pose of each object (in [`Overlay::objects`] order), base frame.
    pub base_t_objects: Vec<Isometry3<f64>>,
    /// The object in the gripper, if any.
    pub held: Option<usize>,
    /// The wire tip at every step so far (frames and the keyframes between them), this
    /// one included \[m\] (empty without a wire).
    pub wire_trace: Vec<Vector3<f64>>,
}

/// Steps an [`Overlay`] through the frames of an animation, in time order.
#[derive(Debug, Clone)]
pub struct OverlaySim<'a> {
    overlay: &'a Overlay,
    state: OverlayState,
    /// The held object's pose in the tool frame.
    tool_t_held: Isometry3<f64>,
    /// The finger gap at the previous step \[m\].
    previous_gap_m: Option<f64>,
    /// The program time of the last [`OverlaySim::advance_to`] \[s\].
    time_s: Option<f64>,
}

impl<'a> OverlaySim<'a> {
    /// The overlay before the first frame: every object at its start, nothing held.
    pub fn new(overlay: &'a Overlay) -> OverlaySim<'a> {
        let base_t_objects = overlay
            .objects
            .iter()
            .map(|o| Isometry3::from_parts(Translation3::from(o.start), UnitQuaternion::identity()))
            .collect();
        OverlaySim {
            overlay,
            state: OverlayState {
                base_t_objects,
                held: None,
                wire_trace: Vec::new(),
            },
            tool_t_held: Isometry3::identity(),
            previous_gap_m: None,
            time_s: None,
        }
    }

    /// Advances by one step, to servo positions `ticks` \[fractional ticks\]: grasps,
    /// carries or releases objects and extends the wire trace. Returns the new state.
    /// (Frames of a program go through [`OverlaySim::advance_to`].)
    pub fn step<A: AnimatedArm>(&mut self, arm: &A, ticks: &[f64; 6]) -> &OverlayState {
        let base_t_tool = arm.tool_frame(ticks);
        let gap = arm.gap_m(ticks);
        let threshold = |i: usize| self.overlay.objects[i].size_m + GRASP_MARGIN_M;
        match self.state.held {
            Some(i) => {
                self.state.base_t_objects[i] = base_t_tool * self.tool_t_held;
                if gap > threshold(i) {
                    self.state.held = None;
                }
            }
            None => {
                let tool_point = base_t_tool.translation.vector;
                let closing = |i: usize| {
                    self.previous_gap_m
                        .is_some_and(|g| g > threshold(i) && gap <= threshold(i))
                };
                let grasped = (0..self.overlay.objects.len())
                    .filter(|&i| closing(i))
                    .map(|i| {
                        let d =
                            (self.state.base_t_objects[i].translation.vector - tool_point).norm();
                        (i, d)
                    })
                    .filter(|&(_, d)| d <= GRASP_DISTANCE_M)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((i, _)) = grasped {
                    self.state.held = Some(i);
                    self.tool_t_held = base_t_tool.inverse() * self.state.base_t_objects[i];
                }
            }
        }
        if let Some(stick_out) = self.overlay.wire_stick_out_m {
            let tip = base_t_tool.translation.vector + arm.wire_axis(&base_t_tool) * stick_out;
            self.state.wire_trace.push(tip);
        }
        self.previous_gap_m = Some(gap);
        &self.state
    }

    /// Advances to program time `t` \[s\] (not before the previous call's): steps through
    /// every keyframe of `program` after the previous time and before `t`, then `t`
    /// itself. The gripper starts and stops at keyframes, so grasps and releases happen
    /// where the program has them, whatever the frame rate.
    pub fn advance_to<A: AnimatedArm>(
        &mut self,
        arm: &A,
        program: &Program<A::Tick>,
        t: f64,
    ) -> &OverlayState {
        let after = self.time_s.unwrap_or(f64::NEG_INFINITY);
        let k = &program.keyframes;
        let first = k.partition_point(|f| f.time_s <= after + 1e-12);
        for f in k[first..].iter().take_while(|f| f.time_s < t - 1e-12) {
            let ticks = f.ticks.map(program::Tick::to_f64);
            self.step(arm, &ticks);
        }
        self.time_s = Some(t);
        self.step(arm, &program.ticks_at(t))
    }

    /// Forgets the wire trace so far: an animation that starts later than the program
    /// (the seam close-up) traces the wire tip from its first frame, not with one straight
    /// segment from the parked pose.
    pub fn clear_trace(&mut self) {
        self.state.wire_trace.clear();
    }

    /// The current state.
    pub fn state(&self) -> &OverlayState {
        &self.state
    }
}
