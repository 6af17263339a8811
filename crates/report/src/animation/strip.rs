//! A PNG strip of key frames, for documents: up to [`MAX_STRIP_FRAMES`] program
//! keyframes, evenly spread over the span the animation shows, as tiles in rows of
//! [`STRIP_COLUMNS`] (two: a page shows the strip at most some 1150 px wide, and its
//! tiles' labels stay readable at that size), each with its time and keyframe label.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use program::Program;
use rayon::prelude::*;

use super::backdrop;
use super::gif::draw_into;
use super::palette::BACKGROUND;
use super::render::Caption;
use super::{
    AnimatedArm, AnimationOptions, Overlay, OverlaySim, Scene, fit_camera, frame_times, shown_span,
};
use crate::ReportError;

/// The most key frames in a strip.
pub const MAX_STRIP_FRAMES: usize = 6;
/// Tiles per row.
pub const STRIP_COLUMNS: usize = 2;

/// What [`key_frame_strip`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct StripSummary {
    /// The PNG file.
    pub file: PathBuf,
    /// The keyframes shown (indices into the program's keyframes).
    pub keyframes: Vec<usize>,
    /// Their times \[s\].
    pub times_s: Vec<f64>,
    /// Tiles per row and rows.
    pub grid: (usize, usize),
    /// The size of the whole picture (width, height) \[px\].
    pub size: (u32, u32),
}

impl std::fmt::Display for StripSummary {
    /// `FILE: N key frames (W×H px) at t = T1, T2, … s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let times: Vec<String> = self.times_s.iter().map(|t| format!("{t:.2}")).collect();
        write!(
            f,
            "{}: {} key frames ({}×{} px) at t = {} s",
            self.file.display(),
            self.keyframes.len(),
            self.size.0,
            self.size.1,
            times.join(", "),
        )
    }
}

/// `n` of `count` indices, evenly spread from the first to the last.
fn spread(count: usize, n: usize) -> Vec<usize> {
    match (count, n) {
        (0, _) | (_, 0) => Vec::new(),
        (_, 1) => vec![0],
        _ => (0..n)
            .map(|i| (i * (count - 1) + (n - 1) / 2) / (n - 1))
            .collect(),
    }
}

/// Draws up to [`MAX_STRIP_FRAMES`] keyframes of `program` in the span the animation
/// shows ([`shown_span`](super::shown_span)), evenly chosen, as tiles of
/// `opts.size` into a PNG at `path` (the same camera as [`animate_gif`](super::animate_gif)
/// with these options; the overlay is stepped through the animation's frames up to each
/// keyframe). The file is written only when every tile was drawn.
pub fn key_frame_strip<A: AnimatedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    overlay: &Overlay,
    opts: &AnimationOptions,
    path: &Path,
) -> Result<StripSummary, ReportError> {
    let file = path.display().to_string();
    let failed = |reason: String| ReportError::Draw {
        file: file.clone(),
        reason,
    };
    opts.check().map_err(failed)?;
    crate::render::prepare(path)?;
    // The keyframes inside the span the animation shows.
    let (start, end) = shown_span(program, opts);
    let inside: Vec<usize> = (0..program.keyframes.len())
        .filter(|&i| {
            let t = program.keyframes[i].time_s;
            t >= start - 1e-9 && t <= end + 1e-9
        })
        .collect();
    let keyframes: Vec<usize> = spread(inside.len(), inside.len().min(MAX_STRIP_FRAMES))
        .into_iter()
        .map(|j| inside[j])
        .collect();
    let times_s: Vec<f64> = keyframes
        .iter()
        .map(|&i| program.keyframes[i].time_s)
        .collect();
    // The overlay is stepped through the animation's frames and the key times, in order.
    let mut timeline: Vec<(f64, Option<usize>)> = frame_times(program, opts)
        .into_iter()
        .map(|t| (t, None))
        .chain(times_s.iter().enumerate().map(|(j, &t)| (t, Some(j))))
        .collect();
    timeline.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.is_some().cmp(&b.1.is_some())));
    let mut sim = OverlaySim::new(overlay);
    if let Some(&(first, _)) = timeline.first() {
        sim.advance_to(arm, program, first);
        sim.clear_trace();
    }
    let mut tiles: Vec<Option<Scene>> = vec![None; times_s.len()];
    for (t, key) in timeline {
        let state = sim.advance_to(arm, program, t);
        if let Some(j) = key {
            tiles[j] = Some(Scene::at(arm, &program.ticks_at(t), overlay, state));
        }
    }
    let camera = fit_camera(arm, program, overlay, opts);
    let (w, h) = opts.size;
    let n = tiles.len().max(1);
    let grid = (n.min(STRIP_COLUMNS), n.div_ceil(STRIP_COLUMNS));
    let size = (w * grid.0 as u32, h * grid.1 as u32);
    let (backdrop, _) = backdrop::backdrop(&camera, opts.size, &backdrop::legend_entries(overlay))
        .map_err(failed)?;
    let rendered = tiles
        .par_iter()
        .enumerate()
        .map(|(j, scene)| {
            let mut rgb = backdrop.clone();
            if let Some(scene) = scene {
                let i = keyframes[j];
                let label = format!("keyframe {i}: {}", program.keyframes[i].label);
                let caption = Caption {
                    time_s: times_s[j],
                    label: &label,
                };
                draw_into(&mut rgb, opts.size, &camera, scene, &caption)?;
            }
            Ok(rgb)
        })
        .collect::<Result<Vec<Vec<u8>>, String>>()
        .map_err(failed)?;
    let mut backend = BitMapBackend::new(path, size);
    backend
        .draw_rect((0, 0), (size.0 as i32, size.1 as i32), &BACKGROUND, true)
        .map_err(|e| failed(e.to_string()))?;
    for (j, rgb) in rendered.iter().enumerate() {
        let (col, row) = ((j % STRIP_COLUMNS) as u32, (j / STRIP_COLUMNS) as u32);
        // Tile offsets lie inside the picture, far below i32::MAX.
        let at = ((col * w) as i32, (row * h) as i32);
        backend
            .blit_bitmap(at, (w, h), rgb)
            .map_err(|e| failed(e.to_string()))?;
    }
    backend.present().map_err(|e| failed(e.to_string()))?;
    Ok(StripSummary {
        file: path.to_path_buf(),
        keyframes,
        times_s,
        grid,
        size,
    })
}
