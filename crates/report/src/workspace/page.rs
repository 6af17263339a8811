//! The workspace page: every chart of a map written beside an `index.html` with the
//! headline numbers.

use std::path::{Path, PathBuf};

use arm::Arm;
use planning::workspace::{
    AZIMUTH_SAMPLES, AccuracyLayer, AzimuthReach, LevelReach, Map, VoxelMap,
};

use super::side::{accuracy_view, azimuth_view, side_views};
use super::top::{gripper_down_view, height_mm, top_view};
use crate::error::ReportError;
use crate::heatmap::{Heatmap, render_heatmap};
use crate::html::{HtmlReport, HtmlSection, write_index};

/// Chart size \[px\]: the largest; side views are as tall as their data need.
const SIZE: (u32, u32) = (900, 800);

/// The size for `h`: [`SIZE`]'s width, and for an equal-aspect chart the height that
/// fits its extent at that width (the plot area is about 684 px wide and 133 px shorter
/// than the picture at this width), so that a wide section is not padded with empty
/// heights; at least 400 px.
pub(super) fn size_for(h: &Heatmap) -> (u32, u32) {
    if !h.equal_aspect {
        return SIZE;
    }
    let ((x0, x1), (y0, y1)) = h.extent();
    let aspect = (y1 - y0) / (x1 - x0);
    if !aspect.is_finite() || aspect <= 0.0 {
        return SIZE;
    }
    let height = (133.0 + 684.0 * aspect).clamp(400.0, f64::from(SIZE.1));
    (SIZE.0, height.round() as u32)
}

/// What the workspace page is made from: the map and the library's other answers about it.
pub struct Workspace<'a> {
    /// The arm the map was computed for.
    pub arm: &'a Arm,
    /// The map.
    pub map: &'a Map,
    /// With box obstacles, the exact volume on a 3-D grid.
    pub voxels: Option<&'a VoxelMap>,
    /// With box obstacles, the azimuths at which each ring cell is reached.
    pub azimuths: Option<&'a AzimuthReach>,
    /// The top views' answers, one per height.
    pub levels: &'a [LevelReach],
    /// The programmable-accuracy layer.
    pub accuracy: &'a AccuracyLayer,
    /// How long the map took \[s\].
    pub compute_s: f64,
    /// The page above this one (its link text and path), if any.
    pub up: Option<(String, PathBuf)>,
}

/// The files of a workspace page.
#[derive(Debug, Clone, PartialEq)]
pub struct Files {
    /// The charts' PNGs, relative to the page's directory: the side views, the top views,
    /// the gripper-down views, then programmable accuracy.
    pub charts: Vec<PathBuf>,
    /// The page.
    pub index: PathBuf,
}

/// Every chart of `w`, each with the stem of its file, in the order of [`Files::charts`].
pub fn charts(w: &Workspace<'_>) -> Vec<(String, Heatmap)> {
    let mut charts = side_views(w.arm, w.map);
    if let Some(a) = w.azimuths {
        charts.insert(
            0,
            (
                "azimuths-reached".to_string(),
                azimuth_view(w.arm, w.map, a),
            ),
        );
    }
    for l in w.levels {
        // No dot in the stem: the extension is added to it.
        charts.push((
            format!("top-z{}mm", height_mm(l.level.z_m)),
            top_view(l, w.map.yaw_limits),
        ));
    }
    for l in w.levels {
        charts.push((
            format!("down-z{}mm", height_mm(l.level.z_m)),
            gripper_down_view(l, w.map.spec.obstacles.mounting_plane),
        ));
    }
    charts.push((
        "programmable-accuracy".to_string(),
        accuracy_view(w.arm, w.map, w.accuracy),
    ));
    charts
}

/// Writes every chart of `w` (PNG and SVG) and `index.html` into `dir` (which exists).
pub fn page(w: &Workspace<'_>, dir: &Path) -> Result<Files, ReportError> {
    let mut files = Vec::new();
    for (stem, h) in charts(w) {
        let [png, _svg] = render_heatmap(&h, &dir.join(stem), size_for(&h))?;
        files.push(PathBuf::from(
            png.file_name()
                .map(|n| n.to_os_string())
                .unwrap_or_default(),
        ));
    }
    let index = write_index(&html(w, &files), dir)?;
    Ok(Files {
        charts: files,
        index,
    })
}

/// The page of `w` linking `charts`.
fn html(w: &Workspace<'_>, charts: &[PathBuf]) -> HtmlReport {
    let (arm, map) = (w.arm, w.map);
    let s = map.summary();
    let spec = &map.spec;
    let mut headline = vec![
        ("arm".to_string(), arm.name.clone()),
        match w.azimuths {
            Some(a) => (
                "reachable volume".to_string(),
                format!(
                    "{:.4} m³ over the azimuths each ring is reached at (tried every {:.0}°); {:.4} m³ reached at every azimuth the base allows (conservative)",
                    a.volume_m3(map),
                    360.0 / AZIMUTH_SAMPLES as f64,
                    s.volume_m3
                ),
            ),
            None => (
                "reachable volume".to_string(),
                format!("{:.4} m³", s.volume_m3),
            ),
        },
        (
            "mean reachability index".to_string(),
            format!("{:.3}", s.mean_index),
        ),
        (
            "maximum reach".to_string(),
            format!("{:.4} m", s.max_reach_m),
        ),
        (
            "cells".to_string(),
            format!(
                "{} × {} of {:.1} mm ({} reachable)",
                map.nr,
                map.nz,
                spec.resolution_m * 1e3,
                s.reachable_cells
            ),
        ),
        (
            "approach directions".to_string(),
            spec.directions.to_string(),
        ),
        (
            "obstacles".to_string(),
            format!(
                "mounting plane: {}; boxes: {}",
                if spec.obstacles.mounting_plane {
                    "yes"
                } else {
                    "no"
                },
                spec.obstacles.boxes.len()
            ),
        ),
        (
            "computed in".to_string(),
            format!(
                "{:.2} s ({} kinematic evaluations)",
                w.compute_s, s.evaluations
            ),
        ),
    ];
    let acc = w.accuracy.summary();
    if acc.cells > 0 {
        headline.push((
            format!(
                "programmable accuracy (gripper down within {:.1}°)",
                w.accuracy.pitch_tolerance_rad.to_degrees()
            ),
            acc.to_string(),
        ));
    }
    if let Some(v) = w.voxels {
        let (vol, mean) = v.volume_and_mean_index();
        headline.push((
            "with the boxes (3-D grid)".to_string(),
            format!(
                "{vol:.4} m³, mean index {mean:.3} ({:.0} mm voxels, {} directions)",
                v.spec.resolution_m * 1e3,
                v.spec.directions
            ),
        ));
    }
    let starts = |p: &PathBuf, prefix: &str| p.to_string_lossy().starts_with(prefix);
    let side: Vec<PathBuf> = charts
        .iter()
        .filter(|p| !starts(p, "top-") && !starts(p, "down-"))
        .cloned()
        .collect();
    let top: Vec<PathBuf> = charts
        .iter()
        .filter(|p| starts(p, "top-"))
        .cloned()
        .collect();
    let down: Vec<PathBuf> = charts
        .iter()
        .filter(|p| starts(p, "down-"))
        .cloned()
        .collect();
    HtmlReport {
        title: format!("Workspace of {}", arm.name),
        intro: "Where the tool point can go, with which approach directions, at what pitch, how well conditioned and how finely quantised. The map lies in the arm's plane over (r, z), r signed (r < 0 behind the yaw axis), and is swept over the base range; the side views draw the arm's base and the mounting plane.".to_string(),
        headline,
        sections: vec![
            HtmlSection { heading: "Side views".to_string(), text: "The reachability index is the fraction of 500 near-uniform approach directions the closed-form 5-D IK reaches inside all joint limits at azimuth 0. Programmable accuracy is the smallest tool-point error integer ticks reach with the gripper pointing down (within the pitch tolerance), the median over 9 azimuths across the base range: where things can be placed precisely.".to_string(), images: side, links: vec![("the map (text; `pioneer-arm reach --map` reads it)".to_string(), PathBuf::from("reach-map.txt"))], ..Default::default() },
            HtmlSection { heading: "Top views".to_string(), text: "The reachable area at chosen heights, the base swept over its range.".to_string(), images: top, links: Vec::new(), ..Default::default() },
            HtmlSection { heading: "Where the gripper can point down".to_string(), text: "For pick and place: at each height, where the tool point is reached with the gripper vertical (within the pitch tolerance), where it is reached only with the gripper tilted, and where not at all.".to_string(), images: down, links: Vec::new(), ..Default::default() },
        ],
        up: w.up.clone(),
    }
}
