//! The animated GIF: frames rendered in parallel into RGB buffers, mapped to one shared
//! palette, stored as the rectangle that changed since the previous frame, and written in
//! order, so the bytes do not depend on the number of threads.
//!
//! plotters' own GIF backend renders and quantises (NeuQuant, a palette per frame) one
//! frame after the other; this writer renders the static background once, draws only the
//! scene per frame, and shares the work of rendering, quantising and LZW compression out
//! over rayon's threads.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use plotters::backend::RGBPixel;
use plotters::prelude::*;
use program::Program;
use rayon::prelude::*;

use super::backdrop;
use super::camera::Camera;
use super::palette::{Palette, TRANSPARENT_INDEX};
use super::render::{self, Caption};
use super::strip::StripSummary;
use super::{
    AnimatedArm, AnimationOptions, Overlay, OverlaySim, Scene, fit_camera, frame_times,
    keyframe_label,
};
use crate::ReportError;

/// Frames rendered per batch (bounds the memory: a 640×480 frame is 0.9 MB as RGB).
const BATCH: usize = 32;

/// What [`animate_gif`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationSummary {
    /// The GIF file.
    pub file: PathBuf,
    /// The number of frames.
    pub frames: usize,
    /// The delay of every frame \[1/100 s\] (GIF delays are whole hundredths).
    pub frame_delay_cs: u16,
    /// The frame rate that delay plays at \[1/s\] (100 / delay).
    pub playback_fps: f64,
    /// Program seconds per second of playback.
    pub speed: f64,
    /// The picture size (width, height) \[px\].
    pub size: (u32, u32),
    /// The program's duration \[s\].
    pub program_s: f64,
    /// How long one pass of the animation plays \[s\] (frames × delay).
    pub playback_s: f64,
}

impl std::fmt::Display for AnimationSummary {
    /// `FILE: N frames of W×H px, D ms each (F fps), S× speed: P s of program in Q s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} frames of {}×{} px, {} ms each ({:.1} fps), {}× speed: {:.2} s of program in {:.2} s",
            self.file.display(),
            self.frames,
            self.size.0,
            self.size.1,
            u32::from(self.frame_delay_cs) * 10,
            self.playback_fps,
            self.speed,
            self.program_s,
            self.playback_s,
        )
    }
}

impl AnimationSummary {
    /// The animation and its key-frame `strip` as JSON (`animate --json`): the files,
    /// frames, delays, speed, sizes and times.
    pub fn to_json(&self, strip: &StripSummary) -> serde_json::Value {
        serde_json::json!({
            "gif": self.file.display().to_string(),
            "frames": self.frames,
            "frame_delay_cs": self.frame_delay_cs,
            "playback_fps": self.playback_fps,
            "speed": self.speed,
            "size_px": [self.size.0, self.size.1],
            "program_s": self.program_s,
            "playback_s": self.playback_s,
            "strip": strip.file.display().to_string(),
            "strip_keyframes": strip.keyframes,
            "strip_times_s": strip.times_s,
            "strip_size_px": [strip.size.0, strip.size.1],
        })
    }
}

/// Renders `program` on `arm` (with `overlay`) as an animated GIF at `path` and returns
/// what it wrote. The file is written only when every frame was drawn.
pub fn animate_gif<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    opts: &AnimationOptions,
    path: &Path,
) -> Result<AnimationSummary, ReportError> {
    animate_gif_with_progress(arm, program, overlay, opts, path, &|_, _| {})
}

/// [`animate_gif`], calling `progress(frames done, frames in all)` as frames are finished
/// (from the calling thread, in order).
pub fn animate_gif_with_progress<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    opts: &AnimationOptions,
    path: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<AnimationSummary, ReportError> {
    let file = path.display().to_string();
    let failed = |reason: String| ReportError::Draw {
        file: file.clone(),
        reason,
    };
    opts.check().map_err(failed)?;
    crate::render::prepare(path)?;
    let times = frame_times(program, opts);
    let camera = fit_camera(arm, program, overlay, opts);
    let (w, h) = opts.size;
    let delay = opts.frame_delay_cs();
    let (background, _) =
        backdrop::backdrop(&camera, opts.size, &backdrop::legend_entries(overlay))
            .map_err(failed)?;
    let palette = Palette::get();
    // check() bounds the size to u16.
    let (w16, h16) = (w as u16, h as u16);
    let gif_error = |e: ::gif::EncodingError| failed(e.to_string());
    let mut encoder = ::gif::Encoder::new(Vec::new(), w16, h16, &palette.rgb).map_err(gif_error)?;
    encoder
        .set_repeat(::gif::Repeat::Infinite)
        .map_err(gif_error)?;
    let mut sim = OverlaySim::new(overlay);
    if let Some(&first) = times.first() {
        sim.advance_to(arm, program, first);
        sim.clear_trace();
    }
    let mut previous: Option<Vec<u8>> = None;
    let mut done = 0;
    progress(0, times.len());
    for batch in times.chunks(BATCH) {
        // The overlay is stepped in time order; the drawing is independent per frame.
        let scenes: Vec<(f64, Scene)> = batch
            .iter()
            .map(|&t| {
                let state = sim.advance_to(arm, program, t);
                (t, Scene::at(arm, &program.ticks_at(t), overlay, state))
            })
            .collect();
        let indexed = scenes
            .par_iter()
            .map(|(t, scene)| {
                let caption = Caption {
                    time_s: *t,
                    label: keyframe_label(program, *t),
                };
                let mut rgb = background.clone();
                draw_into(&mut rgb, opts.size, &camera, scene, &caption)?;
                Ok(palette.quantise(&rgb))
            })
            .collect::<Result<Vec<Vec<u8>>, String>>()
            .map_err(failed)?;
        let frames: Vec<::gif::Frame<'static>> = (0..indexed.len())
            .into_par_iter()
            .map(|i| {
                let before = if i == 0 {
                    previous.as_deref()
                } else {
                    Some(indexed[i - 1].as_slice())
                };
                let mut frame = delta_frame(before, &indexed[i], (w16, h16));
                frame.delay = delay;
                frame.make_lzw_pre_encoded();
                frame
            })
            .collect();
        for frame in &frames {
            encoder
                .write_lzw_pre_encoded_frame(frame)
                .map_err(gif_error)?;
        }
        previous = indexed.into_iter().last();
        done += batch.len();
        progress(done, times.len());
    }
    let bytes = encoder.into_inner().map_err(|source| ReportError::Io {
        file: file.clone(),
        source,
    })?;
    std::fs::write(path, bytes).map_err(|source| ReportError::Io {
        file: file.clone(),
        source,
    })?;
    Ok(AnimationSummary {
        file: path.to_path_buf(),
        frames: times.len(),
        frame_delay_cs: delay,
        playback_fps: 100.0 / f64::from(delay),
        speed: opts.speed,
        size: opts.size,
        program_s: program.duration_s(),
        playback_s: times.len() as f64 * f64::from(delay) / 100.0,
    })
}

/// Draws a scene over the backdrop already in `rgb`.
pub(crate) fn draw_into(
    rgb: &mut [u8],
    size: (u32, u32),
    camera: &Camera,
    scene: &Scene,
    caption: &Caption<'_>,
) -> Result<(), String> {
    let backend =
        BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, size).map_err(|e| e.to_string())?;
    let area = backend.into_drawing_area();
    render::draw_scene(&area, camera, scene, caption)?;
    area.present().map_err(|e| e.to_string())
}

/// The frame that turns `before` into `after` (palette indices, row-major, `size`): the
/// smallest rectangle holding every changed pixel, unchanged pixels in it transparent, to
/// be drawn over the previous frame (disposal "keep"). Without a previous frame, all of
/// `after`; without a change, one transparent pixel (the frame still takes its time).
fn delta_frame(before: Option<&[u8]>, after: &[u8], size: (u16, u16)) -> ::gif::Frame<'static> {
    let (w, h) = (usize::from(size.0), usize::from(size.1));
    let full = || ::gif::Frame {
        width: size.0,
        height: size.1,
        buffer: Cow::Owned(after.to_vec()),
        ..::gif::Frame::default()
    };
    let Some(before) = before else {
        return full();
    };
    let changed = |y: usize| before[y * w..(y + 1) * w] != after[y * w..(y + 1) * w];
    let Some(top) = (0..h).find(|&y| changed(y)) else {
        return ::gif::Frame {
            width: 1,
            height: 1,
            transparent: Some(TRANSPARENT_INDEX),
            buffer: Cow::Owned(vec![TRANSPARENT_INDEX]),
            ..::gif::Frame::default()
        };
    };
    let bottom = (top..h).rev().find(|&y| changed(y)).unwrap_or(top);
    let (mut left, mut right) = (w, 0);
    for y in top..=bottom {
        let (b, a) = (&before[y * w..(y + 1) * w], &after[y * w..(y + 1) * w]);
        if let Some(x) = (0..w).find(|&x| b[x] != a[x]) {
            left = left.min(x);
            right = right.max((x..w).rev().find(|&x| b[x] != a[x]).unwrap_or(x));
        }
    }
    let mut buffer = Vec::with_capacity((bottom - top + 1) * (right - left + 1));
    for y in top..=bottom {
        for x in left..=right {
            let i = y * w + x;
            buffer.push(if before[i] == after[i] {
                TRANSPARENT_INDEX
            } else {
                after[i]
            });
        }
    }
    // The rectangle lies inside the picture, whose sides fit u16.
    ::gif::Frame {
        left: left as u16,
        top: top as u16,
        width: (right - left + 1) as u16,
        height: (bottom - top + 1) as u16,
        transparent: Some(TRANSPARENT_INDEX),
        buffer: Cow::Owned(buffer),
        ..::gif::Frame::default()
    }
}
