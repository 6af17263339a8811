//! 3D animation of a servo program (the paper's Figs. 7 and 9): the arm as boxes arranged
//! in a tree and driven by the six servo inputs, drawn with plotters' 3D chart into an
//! animated GIF and a PNG strip of key frames.
//!
//! The modules each do one thing: [`Scene`] is pure geometry (solids in the base frame
//! from ticks, through FK, the place targets' outlines and the [`HeightGuide`]s: drop
//! lines and shadows on the mounting plane), [`OverlaySim`] steps the carried objects and
//! the wire trace through the frames in time order, the [`Camera`] fixes the view and the
//! axis box once per animation ([`fit_camera`], framed as [`Framing`] says) and scales
//! the box to fill the picture, the clipper cuts the scene at the box's walls, the
//! renderer draws a frame (the shadows, then the painter's algorithm over shaded faces
//! and lines), and the GIF and strip writers put frames into files.

mod backdrop;
mod camera;
mod clip;
mod gif;
mod guides;
mod mesh;
mod overlay;
mod palette;
mod posed;
mod render;
mod scene;
mod strip;

use nalgebra::Vector3;
use program::Program;

pub use self::camera::{CAMERA_PADDING_M, Camera, View};
pub use self::clip::{Crossing, drawn_solids};
pub use self::gif::{AnimationSummary, animate_gif, animate_gif_with_progress};
pub use self::guides::{Caster, HeightGuide, POINT_MARK_M};
pub use self::overlay::{
    CarriedObject, GRASP_DISTANCE_M, GRASP_MARGIN_M, Overlay, OverlaySim, OverlayState,
};
pub use self::posed::AnimatedArm;
pub use self::render::LABEL_PX;
pub use self::scene::{Part, Polyline, Scene, Shape, Solid, TARGET_MARGIN_M, WIRE_RADIUS_M};
pub use self::strip::{MAX_STRIP_FRAMES, STRIP_COLUMNS, StripSummary, key_frame_strip};
pub use collision::{
    BASE_RADIUS_M, FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M, HAND_SECTION_M, Link,
    PALM_SECTION_M, SHOULDER_OFFSET_WIDTH_M, UPPER_ARM_SECTION_M, WRIST_SECTION_M,
};

/// The highest frame rate: GIF frame delays are whole hundredths of a second, and
/// viewers slow delays below 2 cs down to 10 cs.
pub const MAX_FPS: f64 = 50.0;
/// The slowest and the fastest playback speed (program seconds per second of playback).
pub const SPEED_RANGE: (f64, f64) = (0.01, 1000.0);
/// The most frames one animation holds (a 640×480 GIF of this many frames is some
/// hundreds of MB): a longer program needs a higher speed or a lower frame rate.
pub const MAX_FRAMES: usize = 5000;

/// What the camera frames (its box, fixed for the whole animation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Framing {
    /// The work: everything drawn from the end of the program's first move to the start
    /// of its last, the objects, their targets and the seam. The moves out of and back to
    /// the parked pose at the ends (the tall home pose) are left out and may be cut at the
    /// top of the box, and so are the scene's boxes (a deck is cut at the box's walls).
    #[default]
    Work,
    /// Everything drawn at every sample, the parked pose included.
    All,
    /// A close-up of the seam: the seam ± [`SEAM_MARGIN_M`], up to half the wire's length
    /// above it, and the wire and the fingers whole at its keyframes; a
    /// solid that crosses the box's walls (the rest of the arm) is left out, not cut. It
    /// shows the program from the end of its first move to the start of its last (the
    /// moves from and back to the parked pose run outside its box): see [`shown_span`].
    /// Without a seam, the same as [`Framing::Work`] (but for the span shown).
    Seam,
}

impl Framing {
    /// What reads best for `overlay`: a close-up of the seam for a weld, else the work.
    pub fn for_overlay(overlay: &Overlay) -> Framing {
        if overlay.seam.as_ref().is_some_and(|s| !s.is_empty()) {
            Framing::Seam
        } else {
            Framing::Work
        }
    }

    /// The name used on the command line and in captions.
    pub fn name(self) -> &'static str {
        match self {
            Framing::Work => "work",
            Framing::All => "all",
            Framing::Seam => "seam",
        }
    }
}

/// How far the seam close-up reaches beyond the seam \[m\].
pub const SEAM_MARGIN_M: f64 = 0.015;

/// How to animate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimationOptions {
    /// The camera's direction.
    pub view: View,
    /// What the camera frames.
    pub framing: Framing,
    /// Frames per second of playback \[1/s\], in (0, [`MAX_FPS`]]. GIF delays are whole
    /// hundredths of a second, so the delay used is `round(100 / fps)` cs (25 fps: 4 cs).
    pub fps: f64,
    /// Playback speed: program seconds per second of playback (> 0; 4 plays four times
    /// faster than the arm moves).
    pub speed: f64,
    /// Picture size (width, height) \[px\]; for the strip, the size of one tile.
    pub size: (u32, u32),
}

impl Default for AnimationOptions {
    /// Iso view framed on the work, 25 fps, real time, 640×480.
    fn default() -> AnimationOptions {
        AnimationOptions {
            view: View::Iso,
            framing: Framing::Work,
            fps: 25.0,
            speed: 1.0,
            size: (640, 480),
        }
    }
}

impl AnimationOptions {
    /// Why the options cannot be used, if they cannot.
    pub fn check(&self) -> Result<(), String> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= MAX_FPS) {
            return Err(format!("fps must be in (0, {MAX_FPS}], got {:?}", self.fps));
        }
        let (slow, fast) = SPEED_RANGE;
        if !(self.speed >= slow && self.speed <= fast) {
            return Err(format!(
                "speed must be from {slow} to {fast} (program seconds per second of playback), got {:?}",
                self.speed
            ));
        }
        if 100.0 / self.fps > f64::from(u16::MAX) {
            return Err(format!("fps {} gives a frame delay beyond 655 s", self.fps));
        }
        let (w, h) = self.size;
        if !(64..=u32::from(u16::MAX)).contains(&w) || !(64..=u32::from(u16::MAX)).contains(&h) {
            return Err(format!(
                "the size must be 64 to 65535 px per side, got {w}×{h}"
            ));
        }
        Ok(())
    }

    /// Why `program` cannot be animated with these options, if it cannot: more than
    /// [`MAX_FRAMES`] frames (the message says which speed would do).
    pub fn check_program<T: program::Tick>(&self, program: &Program<T>) -> Result<(), String> {
        self.check()?;
        let frames = program.duration_s() / self.frame_step_s() + 1.0;
        if frames > MAX_FRAMES as f64 {
            let speed = self.speed * frames / MAX_FRAMES as f64;
            return Err(format!(
                "{:.0} frames for {:.1} s of program at speed {}: more than the {MAX_FRAMES} an animation may hold; use a speed of at least {:.2}",
                frames.ceil(),
                program.duration_s(),
                self.speed,
                (speed * 100.0).ceil() / 100.0
            ));
        }
        Ok(())
    }

    /// The GIF frame delay actually used \[1/100 s\]: `round(100 / fps)`, at least 2.
    ///
    /// ```
    /// let opts = report::AnimationOptions { fps: 30.0, speed: 2.0, ..Default::default() };
    /// assert_eq!(opts.frame_delay_cs(), 3); // plays at 33.3 fps
    /// assert!((opts.frame_step_s() - 0.06).abs() < 1e-12); // program seconds per frame
    /// ```
    pub fn frame_delay_cs(&self) -> u16 {
        // check() bounds 100 / fps to 2..=65535.
        (100.0 / self.fps).round().clamp(2.0, f64::from(u16::MAX)) as u16
    }

    /// The program time between frames \[s\]: the actual frame delay times the speed, so
    /// that playback runs at `speed` × real time exactly.
    pub fn frame_step_s(&self) -> f64 {
        f64::from(self.frame_delay_cs()) / 100.0 * self.speed
    }
}

/// The span of program time an animation shows \[s\]: all of it, or, in the seam
/// close-up of a program of more than two keyframes, from the end of its first move to
/// the start of its last.
pub fn shown_span<T: program::Tick>(program: &Program<T>, opts: &AnimationOptions) -> (f64, f64) {
    let k = &program.keyframes;
    match (opts.framing, k.len()) {
        (Framing::Seam, n) if n > 2 => (k[1].time_s, k[n - 2].time_s),
        _ => (0.0, program.duration_s()),
    }
}

/// The program times of the frames \[s\]: the start of [`shown_span`], one frame step
/// later, two, … (see [`AnimationOptions::frame_step_s`]) while before its end, then the
/// end itself (for the whole program: 0, …, its duration).
pub fn frame_times<T: program::Tick>(program: &Program<T>, opts: &AnimationOptions) -> Vec<f64> {
    let (start, end) = shown_span(program, opts);
    let step = opts.frame_step_s();
    let mut times = Vec::new();
    if step.is_finite() && step > 0.0 {
        // At most MAX_FRAMES, whatever the options (check_program refuses more).
        for i in 0..MAX_FRAMES as u32 {
            let t = start + f64::from(i) * step;
            if t >= end - 1e-9 {
                break;
            }
            times.push(t);
        }
    }
    times.push(end);
    times
}

/// The label of the keyframe that ends the move under way at `t` \[s\] (at a keyframe's
/// time, that keyframe's), or "" for an empty program.
pub fn keyframe_label<T: program::Tick>(program: &Program<T>, t: f64) -> &str {
    let k = &program.keyframes;
    let i = k
        .partition_point(|f| f.time_s < t - 1e-9)
        .min(k.len().saturating_sub(1));
    k.get(i).map_or("", |f| f.label.as_str())
}

/// The scenes at `times_s` (non-decreasing, program time \[s\]), stepping the overlay
/// through them in order: the geometry a renderer is handed.
pub fn scenes<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    times_s: &[f64],
) -> Vec<Scene> {
    let mut sim = OverlaySim::new(overlay);
    times_s
        .iter()
        .map(|&t| {
            let state = sim.advance_to(arm, program, t);
            Scene::at(arm, &program.ticks_at(t), overlay, state)
        })
        .collect()
}

/// The tool point's path through `program` \[m\]: every keyframe and, between them, one
/// point per tick of the servo that moves most (what [`Overlay::tool_path`] draws).
pub fn tool_path<A: AnimatedArm>(arm: &A, program: &Program<A::Tick>) -> Vec<Vector3<f64>> {
    let point = |t: &[f64; 6]| arm.tool_point(t);
    let k = &program.keyframes;
    let ticks = |f: &program::Keyframe<A::Tick>| f.ticks.map(program::Tick::to_f64);
    let mut out: Vec<Vector3<f64>> = k.first().map(|f| point(&ticks(f))).into_iter().collect();
    for w in k.windows(2) {
        let (a, b) = (ticks(&w[0]), ticks(&w[1]));
        let n = (0..5)
            .map(|j| (b[j] - a[j]).abs().ceil() as usize)
            .max()
            .unwrap_or(0)
            .max(1);
        for s in 1..=n {
            let f = s as f64 / n as f64;
            out.push(point(&std::array::from_fn(|j| a[j] + (b[j] - a[j]) * f)));
        }
    }
    out
}

/// How far the seam close-up's box reaches beyond the gripper it holds \[m\].
const GRIPPER_PADDING_M: f64 = 0.004;

/// The seam close-up: a box holding the seam ± [`SEAM_MARGIN_M`], up to half the wire's
/// length above it, and the wire and the fingers whole at every keyframe it
/// shows (from the approach to the retreat); solids that cross its walls are left out
/// (cut there, the gripper would read as flat sheets).
fn seam_camera<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    seam: &[Vector3<f64>],
    view: View,
) -> Camera {
    // High enough for the lower half of the wire standing on the seam.
    let rise = Vector3::z() * overlay.wire_stick_out_m.unwrap_or(0.0) / 2.0;
    let m = SEAM_MARGIN_M - GRIPPER_PADDING_M;
    let pad = [-m, m];
    let around = |p: Vector3<f64>| {
        pad.into_iter().flat_map(move |dx| {
            pad.into_iter()
                .flat_map(move |dy| pad.into_iter().map(move |dz| p + Vector3::new(dx, dy, dz)))
        })
    };
    let seam_box = seam.iter().flat_map(|&p| [p, p + rise]).flat_map(around);
    // Every keyframe the close-up shows: from the approach to the retreat.
    let k = &program.keyframes;
    let shown = if k.len() > 2 {
        &k[1..k.len() - 1]
    } else {
        &k[..]
    };
    let times: Vec<f64> = shown.iter().map(|k| k.time_s).collect();
    // The parts the close-up holds whole where the wire welds.
    let mut welding = arm.gripper_parts();
    welding.push(Part::Wire);
    let gripper: Vec<Vector3<f64>> = scenes(arm, program, overlay, &times)
        .iter()
        .flat_map(|s| {
            s.solids
                .iter()
                .filter(|w| welding.contains(&w.part))
                .flat_map(|w| mesh::faces(&w.shape))
                .flat_map(|f| f.points)
                .collect::<Vec<_>>()
        })
        .collect();
    let mut cam = Camera::fit(view, seam_box.chain(gripper), GRIPPER_PADDING_M);
    cam.crossing = Crossing::LeftOut;
    cam
}

/// Rate of the samples that fit the camera \[Hz\] (besides every keyframe).
const CAMERA_SAMPLE_HZ: f64 = 10.0;

/// The camera of an animation of `program` with these options: a box that holds what
/// `opts.framing` frames, fitted to the scenes at every keyframe and ten times a second
/// of program, independent of the frame rate, so that the GIF and the strip of one
/// program share it.
pub fn fit_camera<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    opts: &AnimationOptions,
) -> Camera {
    let view = opts.view;
    if let (Framing::Seam, Some(seam)) = (opts.framing, &overlay.seam)
        && !seam.is_empty()
    {
        return seam_camera(arm, program, overlay, seam, view);
    }
    let end = program.duration_s();
    let k = &program.keyframes;
    // The work: from the end of the first move to the start of the last.
    let (from, to) = match (opts.framing, k.len()) {
        (Framing::All, _) | (_, 0..=2) => (f64::NEG_INFINITY, f64::INFINITY),
        (_, n) => (k[1].time_s, k[n - 2].time_s),
    };
    let mut times: Vec<f64> = k.iter().map(|k| k.time_s).collect();
    let n = (end * CAMERA_SAMPLE_HZ).floor() as u32;
    times.extend((0..=n).map(|i| f64::from(i) / CAMERA_SAMPLE_HZ));
    times.sort_by(f64::total_cmp);
    let all = scenes(arm, program, overlay, &times);
    let framed = all
        .iter()
        .zip(&times)
        .filter(|&(_, &t)| t >= from - 1e-9 && t <= to + 1e-9)
        .flat_map(|(s, _)| {
            // The scene's boxes (a deck, a wall) are context: cut at the box's walls.
            let solids = s
                .solids
                .iter()
                .filter(|solid| opts.framing == Framing::All || solid.part != Part::SceneBox)
                .flat_map(|solid| mesh::faces(&solid.shape))
                .flat_map(|f| f.points);
            // The tool path and the wire trace run through the parked pose too: they are
            // framed where the fingers and the wire are, at the framed times.
            let lines = s
                .lines
                .iter()
                .filter(|l| {
                    opts.framing == Framing::All
                        || !matches!(l.part, Part::ToolPath | Part::WireTrace)
                })
                .flat_map(|l| l.points.iter().copied());
            solids.chain(lines).collect::<Vec<_>>()
        });
    // The objects where they start and where they go (with the target's outline),
    // whenever the work is.
    let objects = overlay.objects.iter().flat_map(|o| {
        let (h, m) = (o.size_m / 2.0, TARGET_MARGIN_M);
        [Some(o.start), o.target]
            .into_iter()
            .flatten()
            .flat_map(move |c| {
                [
                    c - Vector3::new(h + m, h + m, h),
                    c + Vector3::new(h + m, h + m, h + 2.0 * m),
                ]
            })
    });
    let seam = overlay.seam.iter().flatten().copied();
    Camera::fit(view, framed.chain(objects).chain(seam), CAMERA_PADDING_M)
}
