//! The charts and the HTML page of a workspace map.

use std::path::{Path, PathBuf};

use arm::Arm;
use nalgebra::Vector3;
use planning::workspace::{AccuracyLayer, Map, Summary, VoxelMap};
use report::{
    BASE_RADIUS_M, Category, Heatmap, HtmlReport, HtmlSection, Palette, Series, SeriesStyle,
    render_heatmap,
};

use crate::error::CliError;

/// Chart size \[px\]: the largest; side views are as tall as their data need.
const SIZE: (u32, u32) = (900, 800);

/// The size for `h`: [`SIZE`]'s width, and for an equal-aspect chart the height that
/// fits its extent at that width (the plot area is about 684 px wide and 133 px shorter
/// than the picture at this width), so that a wide section is not padded with empty
/// heights; at least 400 px.
fn size_for(h: &Heatmap) -> (u32, u32) {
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

/// The r axis of the side views: signed, so that the half-plane behind the yaw axis
/// (where the base is turned back) has its own side.
pub(crate) const R_LABEL: &str = "r: signed distance from the yaw axis [m] (r < 0: behind it)";

/// Colours of the categories of yes/no and three-way maps.
const YES: (u8, u8, u8) = (33, 145, 140);
const NO: (u8, u8, u8) = (225, 225, 225);
const DOWN: (u8, u8, u8) = (253, 231, 37);
/// The palette index of the base's outline (orange: apart from every category colour).
const BASE_COLOR: usize = 1;

/// Points of a circle of `radius` about the origin, closed.
fn circle(radius: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 72.0;
            (radius * a.cos(), radius * a.sin())
        })
        .collect()
}

/// The arm's base (a cylinder about the yaw axis up to the shoulder height, then the
/// shoulder offset) and, when it is an obstacle, the mounting plane at z = 0, as seen in
/// the (r, z) plane, over `r` (the r range shown).
pub(crate) fn side_overlays(arm: &Arm, mounting_plane: bool, r: (f64, f64)) -> Vec<Series> {
    let g = &arm.geometry;
    let b = BASE_RADIUS_M;
    let mut out = vec![Series {
        name: "arm base and shoulder offset".to_string(),
        points: vec![
            (-b, 0.0),
            (-b, g.h_sk1),
            (b, g.h_sk1),
            (b, 0.0),
            (-b, 0.0),
            (-b, g.h_sk1),
            (g.r_sk1, g.h_sk1),
        ],
        style: SeriesStyle::Line,
        color: BASE_COLOR,
    }];
    if mounting_plane {
        out.push(Series {
            name: "mounting plane (z = 0, an obstacle)".to_string(),
            points: vec![(r.0.min(-b), 0.0), (r.1.max(b), 0.0)],
            style: SeriesStyle::Dashed,
            color: 7,
        });
    }
    out
}

/// The base seen from above.
fn top_overlays() -> Vec<Series> {
    vec![Series {
        name: "arm base".to_string(),
        points: circle(BASE_RADIUS_M),
        style: SeriesStyle::Line,
        color: BASE_COLOR,
    }]
}

/// The r range of the map's grid \[m\].
fn r_span(map: &Map) -> (f64, f64) {
    let res = map.spec.resolution_m;
    (map.r0_m - res / 2.0, map.r0_m + (map.nr as f64 - 0.5) * res)
}

/// One side of the yaw axis of a map cell, as a side view draws it: the cell's own
/// numbers in front (r > 0, azimuth 0) or those of [`planning::workspace::Behind`]
/// behind (r < 0, azimuth π).
pub(crate) struct Half {
    /// The cell's place in [`Map::cells`].
    pub cell: usize,
    /// Whether this is the half behind the yaw axis.
    pub behind: bool,
    /// Whether the point on this side is reachable (some orientation, base in its limits).
    pub reached: bool,
    /// The reachability index on this side.
    pub index: f64,
    /// The roll-0 pitch range on this side \[rad\].
    pub pitch_range: Option<(f64, f64)>,
    /// The best manipulability on this side \[m³/rad³\].
    pub manipulability: f64,
    /// The tool-point error of one tick on every joint there \[m\].
    pub tick_error_m: f64,
}

/// Whether the side views of `map` have a half behind the yaw axis: the map holds it and
/// its columns start half a cell from the axis, so that they mirror without overlap.
fn signed(map: &Map) -> bool {
    let res = map.spec.resolution_m;
    map.behind && (map.r0_m - res / 2.0).abs() <= 1e-9 * res
}

/// The halves of the side views' columns, left to right, and the r of the first one's
/// centre \[m\]: with [`signed`], the map's columns mirrored behind the yaw axis, then
/// its own; otherwise its own.
fn side_columns(map: &Map) -> (Vec<(usize, bool)>, f64) {
    let res = map.spec.resolution_m;
    let front = (0..map.nr).map(|ir| (ir, false));
    if signed(map) {
        let behind = (0..map.nr).rev().map(|ir| (ir, true));
        (
            behind.chain(front).collect(),
            -(map.r0_m + (map.nr as f64 - 1.0) * res),
        )
    } else {
        (front.collect(), map.r0_m)
    }
}

/// The half of cell (`ir`, `iz`) on one side of the yaw axis.
fn half(map: &Map, ir: usize, iz: usize, behind: bool) -> Half {
    let i = iz * map.nr + ir;
    let c = &map.cells[i];
    if behind {
        let b = &c.behind;
        Half {
            cell: i,
            behind,
            reached: c.reachable_at(std::f64::consts::PI, map.yaw_limits),
            index: b.index,
            pitch_range: b.pitch_range,
            manipulability: b.manipulability,
            tick_error_m: b.tick_error_m,
        }
    } else {
        Half {
            cell: i,
            behind,
            reached: c.reachable_at(0.0, map.yaw_limits),
            index: c.index,
            pitch_range: c.pitch_range,
            manipulability: c.manipulability,
            tick_error_m: c.tick_error_m,
        }
    }
}

/// A heat map over the map's (r, z) plane of `value(half)`: the section through the
/// base's x–z plane, r signed (behind the yaw axis at r < 0, where the map holds that
/// half), with the base and the mounting plane drawn over it; the colour scale is fitted
/// to the data unless `range`.
fn side_view(
    arm: &Arm,
    map: &Map,
    title: &str,
    label: &str,
    value: impl Fn(&Half) -> Option<f64>,
    range: Option<(f64, f64)>,
) -> Heatmap {
    let (columns, x0) = side_columns(map);
    let values = (0..map.nz)
        .flat_map(|iz| {
            columns
                .iter()
                .map(move |&(ir, behind)| half(map, ir, iz, behind))
        })
        .map(|h| value(&h))
        .collect();
    let mut notes = Vec::new();
    if !map.behind {
        notes.push(
            "The map file (version 1) holds no data behind the yaw axis: only r > 0 is drawn."
                .to_string(),
        );
    }
    let h = Heatmap {
        title: title.to_string(),
        x_label: R_LABEL.to_string(),
        y_label: "z: height above the mounting plane [m]".to_string(),
        x0,
        dx: map.spec.resolution_m,
        nx: columns.len(),
        y0: map.z0_m,
        dy: map.spec.resolution_m,
        ny: map.nz,
        values,
        value_label: label.to_string(),
        range,
        palette: Palette::Sequential,
        equal_aspect: true,
        notes,
        ..Heatmap::default()
    };
    with_base(h, arm, map)
}

/// `h` (a side view of `map`) with the base drawn over it, and the mounting plane under
/// the cells drawn (so that the plane does not widen the frame).
fn with_base(mut h: Heatmap, arm: &Arm, map: &Map) -> Heatmap {
    let res = h.dx;
    let drawn = h
        .values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_some_and(f64::is_finite))
        .map(|(i, _)| h.x0 + (i % h.nx.max(1)) as f64 * res);
    let r = drawn.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
        (lo.min(r - res / 2.0), hi.max(r + res / 2.0))
    });
    let r = if r.0.is_finite() { r } else { r_span(map) };
    h.overlays = side_overlays(arm, map.spec.obstacles.mounting_plane, r);
    h
}

/// The categories of a yes/no map.
fn yes_no(yes: &str, no: &str) -> Vec<Category> {
    vec![
        Category {
            value: 1.0,
            name: yes.to_string(),
            color: YES,
        },
        Category {
            value: 0.0,
            name: no.to_string(),
            color: NO,
        },
    ]
}

/// The reachable area at height `z` from the voxel grid's nearest layer (exact with box
/// obstacles).
fn voxel_top_view(v: &VoxelMap, z: f64) -> Heatmap {
    let res = v.spec.resolution_m;
    let [nx, ny, nz] = v.dims;
    let iz = (((z - v.origin_m[2]) / res).round().max(0.0) as usize).min(nz.saturating_sub(1));
    let values = (0..ny)
        .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
        .map(|(ix, iy)| Some(if v.at(ix, iy, iz) > 0.0 { 1.0 } else { 0.0 }))
        .collect();
    Heatmap {
        title: format!(
            "reachable area at z = {:.3} m (top view, 3-D grid with obstacles)",
            v.center(0, 0, iz).z
        ),
        x_label: "x [m]".to_string(),
        y_label: "y [m]".to_string(),
        x0: v.origin_m[0],
        dx: res,
        nx,
        y0: v.origin_m[1],
        dy: res,
        ny,
        values,
        value_label: "tool point".to_string(),
        equal_aspect: true,
        categories: yes_no("reachable", "not reachable"),
        overlays: top_overlays(),
        ..Heatmap::default()
    }
}

/// The grid of a top view of `map`: `(x0, step, n)`, the square holding the map's reach.
fn top_grid(map: &Map) -> (f64, f64, usize) {
    let (lo, hi) = r_span(map);
    let reach = lo.abs().max(hi.abs());
    let step = map.spec.resolution_m * 2.0;
    let n = (2.0 * reach / step).ceil() as usize;
    (-reach + step / 2.0, step, n)
}

/// Whether the map says the point at distance `r` ≥ 0 and azimuth `theta` \[rad\] at
/// height `z` is reachable: its cell at that azimuth (whose base sweep and pitch ranges,
/// in front and behind, cover every azimuth).
pub(crate) fn map_reaches(map: &Map, r: f64, theta: f64, z: f64) -> bool {
    map.locate(r, z)
        .and_then(|(ir, iz)| map.cell(ir, iz))
        .is_some_and(|c| c.reachable_at(theta, map.yaw_limits))
}

/// The reachable area at height `z`, seen from above: a cell (x, y) is reachable when
/// the map's cell at (hypot(x, y), z) is reachable at that azimuth.
fn top_view(map: &Map, z: f64) -> Heatmap {
    let (x0, step, n) = top_grid(map);
    let (_, reach) = r_span(map);
    let mut values = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (x0 + ix as f64 * step, x0 + iy as f64 * step);
            let r = x.hypot(y);
            let ok = map_reaches(map, r, y.atan2(x), z);
            values.push(if ok {
                Some(1.0)
            } else {
                (r <= reach).then_some(0.0)
            });
        }
    }
    Heatmap {
        title: format!("reachable area at z = {z:.3} m (top view)"),
        x_label: "x [m]".to_string(),
        y_label: "y [m]".to_string(),
        x0,
        dx: step,
        nx: n,
        y0: x0,
        dy: step,
        ny: n,
        values,
        value_label: "tool point".to_string(),
        equal_aspect: true,
        categories: yes_no("reachable", "not reachable"),
        overlays: top_overlays(),
        notes: vec![format!(
            "Seen from above at z = {z:.3} m; the base swept over its range ({:.0}° to {:.0}°).",
            map.yaw_limits.0.to_degrees(),
            map.yaw_limits.1.to_degrees()
        )],
        ..Heatmap::default()
    }
}

/// The tool pitches tried for "gripper down within `tol`" \[rad\]: 0, then ±tol/2, ±tol.
fn down_pitches(tol: f64) -> Vec<f64> {
    if tol > 0.0 {
        vec![0.0, 0.5 * tol, -0.5 * tol, tol, -tol]
    } else {
        vec![0.0]
    }
}

/// Whether the tool point reaches `p` with the gripper pointing down within `tol` \[rad\]
/// (a pick-and-place IK solution, paper §6, inside every joint limit and clear of the
/// map's obstacles).
pub(crate) fn reaches_down(arm: &Arm, map: &Map, p: &Vector3<f64>, tol: f64) -> bool {
    down_pitches(tol).into_iter().any(|phi| {
        arm.ik_pitch(p, phi)
            .valid()
            .any(|s| map.spec.obstacles.clear(&arm.joint_points(&s.q)))
    })
}

/// The pick-and-place view at height `z`: where the gripper can point down (within
/// `tol` \[rad\]), where the tool point is reachable only otherwise, and where not at all.
pub(crate) fn gripper_down_view(arm: &Arm, map: &Map, z: f64, tol: f64) -> Heatmap {
    let (x0, step, n) = top_grid(map);
    let (_, reach) = r_span(map);
    let mut values = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (x0 + ix as f64 * step, x0 + iy as f64 * step);
            let r = x.hypot(y);
            let v = if reaches_down(arm, map, &Vector3::new(x, y, z), tol) {
                Some(2.0)
            } else if map_reaches(map, r, y.atan2(x), z) {
                Some(1.0)
            } else {
                (r <= reach).then_some(0.0)
            };
            values.push(v);
        }
    }
    let within = if tol > 0.0 {
        format!("within {:.1}°", tol.to_degrees())
    } else {
        "straight".to_string()
    };
    Heatmap {
        title: format!("where the gripper can point down at z = {z:.3} m (top view)"),
        x_label: "x [m]".to_string(),
        y_label: "y [m]".to_string(),
        x0,
        dx: step,
        nx: n,
        y0: x0,
        dy: step,
        ny: n,
        values,
        value_label: "tool point".to_string(),
        equal_aspect: true,
        categories: vec![
            Category {
                value: 2.0,
                name: format!("gripper down {within}"),
                color: DOWN,
            },
            Category {
                value: 1.0,
                name: "reachable, gripper not down".to_string(),
                color: YES,
            },
            Category {
                value: 0.0,
                name: "not reachable".to_string(),
                color: NO,
            },
        ],
        overlays: top_overlays(),
        notes: vec![format!(
            "Pick and place: the tool point at z = {z:.3} m with the gripper vertical {within} (wrist roll 0), inside every joint limit{}.",
            if map.spec.obstacles.mounting_plane {
                ", links above the mounting plane"
            } else {
                ""
            }
        )],
        ..Heatmap::default()
    }
}

/// Renders the map's charts into `dir`; returns the PNG paths (relative to `dir`).
/// `pitch_tolerance_rad` is the "gripper down" tolerance of the pick-and-place views.
pub(crate) fn render(
    arm: &Arm,
    map: &Map,
    voxels: Option<&VoxelMap>,
    heights: &[f64],
    pitch_tolerance_rad: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, CliError> {
    let mut charts: Vec<(String, Heatmap)> = vec![
        (
            "reachability-index".to_string(),
            side_view(
                arm,
                map,
                "reachability index (fraction of approach directions), side view",
                "reachability index",
                |h| h.reached.then_some(h.index),
                None,
            ),
        ),
        (
            "pitch-range".to_string(),
            side_view(
                arm,
                map,
                "tool pitch range with the wrist roll at 0",
                "pitch range [deg]",
                |h| h.pitch_range.map(|(a, b)| (b - a).to_degrees()),
                None,
            ),
        ),
        (
            "quantisation-error".to_string(),
            side_view(
                arm,
                map,
                "tool-point error of one tick on every joint",
                "error [mm]",
                |h| (h.index > 0.0).then_some(h.tick_error_m * 1e3),
                None,
            ),
        ),
        (
            "manipulability".to_string(),
            side_view(
                arm,
                map,
                "best manipulability of the tool point",
                "manipulability [mm³/rad³]",
                |h| (h.index > 0.0).then_some(h.manipulability * 1e9),
                None,
            ),
        ),
    ];
    for z in heights {
        // No dot in the stem: the extension is added to it.
        let view = match voxels {
            Some(v) => voxel_top_view(v, *z),
            None => top_view(map, *z),
        };
        charts.push((format!("top-z{:.0}mm", z * 1e3), view));
    }
    for z in heights {
        charts.push((
            format!("down-z{:.0}mm", z * 1e3),
            gripper_down_view(arm, map, *z, pitch_tolerance_rad),
        ));
    }
    let mut out = Vec::new();
    for (stem, h) in charts {
        let [png, _svg] = render_heatmap(&h, &dir.join(stem), size_for(&h))?;
        out.push(PathBuf::from(
            png.file_name()
                .map(|n| n.to_os_string())
                .unwrap_or_default(),
        ));
    }
    Ok(out)
}

/// The "programmable accuracy" heat map; returns the PNG's file name.
pub(crate) fn render_accuracy(
    arm: &Arm,
    map: &Map,
    layer: &AccuracyLayer,
    dir: &Path,
) -> Result<PathBuf, CliError> {
    let h = side_view(
        arm,
        map,
        &format!(
            "programmable accuracy: best tool-point error by ticks, gripper down within {:.1}°",
            layer.pitch_tolerance_rad.to_degrees()
        ),
        "error [mm]",
        |h| {
            // The layer is computed in front of the yaw axis.
            (!h.behind)
                .then(|| layer.values_m.get(h.cell).copied().flatten())
                .flatten()
                .map(|e| e * 1e3)
        },
        None,
    );
    let [png, _svg] = render_heatmap(&h, &dir.join("programmable-accuracy"), size_for(&h))?;
    Ok(PathBuf::from(
        png.file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default(),
    ))
}

/// Writes `index.html` for the charts; `up` links the page above (the demo's).
// The page's parts, each a value of its own.
#[allow(clippy::too_many_arguments)]
pub(crate) fn index_html(
    arm: &Arm,
    map: &Map,
    voxels: Option<&VoxelMap>,
    s: &Summary,
    charts: &[PathBuf],
    dir: &Path,
    compute_s: f64,
    up: Option<(String, PathBuf)>,
) -> Result<PathBuf, CliError> {
    let spec = &map.spec;
    let mut headline = vec![
        ("arm".to_string(), arm.name.clone()),
        (
            "reachable volume".to_string(),
            format!("{:.4} m³", s.volume_m3),
        ),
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
            format!("{compute_s:.2} s ({} kinematic evaluations)", s.evaluations),
        ),
    ];
    if let Some(v) = voxels {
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
    let page = HtmlReport {
        title: format!("Workspace of {}", arm.name),
        intro: "Where the tool point can go, with which approach directions, at what pitch, how well conditioned and how finely quantised. The map lies in the arm's plane over (r, z), r signed (r < 0 behind the yaw axis), and is swept over the base range; the side views draw the arm's base and the mounting plane.".to_string(),
        headline,
        sections: vec![
            HtmlSection { heading: "Side views".to_string(), text: "The reachability index is the fraction of 500 near-uniform approach directions the closed-form 5-D IK reaches inside all joint limits at azimuth 0. Programmable accuracy is the smallest tool-point error integer ticks reach with the gripper pointing down (within the pitch tolerance), the median over 9 azimuths across the base range: where things can be placed precisely.".to_string(), images: side, links: vec![("the map (text; `pioneer-arm reach --map` reads it)".to_string(), PathBuf::from("reach-map.txt"))], ..Default::default() },
            HtmlSection { heading: "Top views".to_string(), text: "The reachable area at chosen heights, the base swept over its range.".to_string(), images: top, links: Vec::new(), ..Default::default() },
            HtmlSection { heading: "Where the gripper can point down".to_string(), text: "For pick and place: at each height, where the tool point is reached with the gripper vertical (within the pitch tolerance), where it is reached only with the gripper tilted, and where not at all.".to_string(), images: down, links: Vec::new(), ..Default::default() },
        ],
        up,
    };
    Ok(report::write_index(&page, dir)?)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;
    use planning::workspace::{Cell, MapSpec};

    /// A coarse map of the nominal arm (20 mm cells, 40 directions), as the CLI tests use.
    fn coarse() -> (Arm, Map) {
        let arm = Arm::nominal();
        let spec = MapSpec {
            resolution_m: 0.02,
            directions: 40,
            ..MapSpec::default_for_report()
        };
        let map = Map::compute(&arm, &spec).unwrap();
        (arm, map)
    }

    #[test]
    fn the_colour_scales_of_the_side_views_are_the_data_ranges() {
        let (arm, map) = coarse();
        let index = side_view(
            &arm,
            &map,
            "index",
            "index",
            |h| h.reached.then_some(h.index),
            None,
        );
        let yaw = map.yaw_limits;
        let drawn: Vec<f64> = map
            .cells
            .iter()
            .filter(|c| c.reachable_at(0.0, yaw))
            .map(|c| c.index)
            .chain(
                map.cells
                    .iter()
                    .filter(|c| c.reachable_at(std::f64::consts::PI, yaw))
                    .map(|c| c.behind.index),
            )
            .collect();
        let lo = drawn.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = drawn.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(hi < 1.0 && hi > lo, "index {lo}..{hi}");
        assert_eq!(index.value_range(), (lo, hi));
        // Every side view: the scale's ends are the least and the largest value drawn.
        for (name, h) in [
            ("index", index),
            (
                "manipulability",
                side_view(
                    &arm,
                    &map,
                    "m",
                    "m",
                    |h| (h.index > 0.0).then_some(h.manipulability * 1e9),
                    None,
                ),
            ),
        ] {
            let vals: Vec<f64> = h.values.iter().flatten().copied().collect();
            let want = (
                vals.iter().copied().fold(f64::INFINITY, f64::min),
                vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            assert_eq!(h.value_range(), want, "{name}");
            // The base and the mounting plane are drawn over it, inside the frame.
            assert_eq!(h.overlays.len(), 2, "{name}");
            let ((x0, x1), (y0, y1)) = h.extent();
            for p in h.overlays.iter().flat_map(|s| &s.points) {
                assert!(p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1, "{p:?}");
            }
        }
    }

    #[test]
    fn gripper_down_cells_are_reached_with_the_gripper_down_and_every_value_has_a_category() {
        let (arm, map) = coarse();
        for (z, tol) in [(0.02, 0.0), (0.1, 5f64.to_radians())] {
            let h = gripper_down_view(&arm, &map, z, tol);
            let categories: Vec<f64> = h.categories.iter().map(|c| c.value).collect();
            let mut down = 0;
            for (i, v) in h.values.iter().enumerate() {
                let Some(v) = v else { continue };
                assert!(categories.contains(v), "value {v} has no category");
                let (ix, iy) = (i % h.nx, i / h.nx);
                let p = Vector3::new(h.x0 + ix as f64 * h.dx, h.y0 + iy as f64 * h.dy, z);
                if *v != 2.0 {
                    continue;
                }
                down += 1;
                // FK round trip of a solution that puts the tool point there with the
                // approach within the tolerance of straight down.
                let ok = down_pitches(tol).into_iter().any(|phi| {
                    arm.ik_pitch(&p, phi).valid().any(|s| {
                        let (tool, approach) = arm.tool_point_and_approach(&s.q);
                        let angle = approach.angle(&-Vector3::z());
                        (tool - p).norm() < 1e-6 && angle <= tol + 1e-6
                    })
                });
                assert!(ok, "{p:?} is marked down but no pose reaches it so");
            }
            assert!(down > 0, "z = {z}: no cell with the gripper down");
        }
    }

    #[test]
    fn cells_behind_the_yaw_axis_are_drawn_at_their_side() {
        // A hand-made map whose only reachable cells are reached behind the yaw axis (a
        // roll-0 pitch solution with the base turned back): the side view draws them at
        // r < 0 with their index behind, and the top view finds them at azimuth π.
        let res = 0.02;
        let spec = MapSpec {
            resolution_m: res,
            ..MapSpec::default_for_report()
        };
        let (nr, nz) = (10, 3);
        let mut cells = vec![Cell::default(); nr * nz];
        for ir in 3..8 {
            cells[nr + ir].behind = planning::workspace::Behind {
                index: 0.25,
                pitch_range: Some((0.0, 0.0)),
                ..Default::default()
            };
        }
        let map = Map {
            spec,
            r0_m: res / 2.0,
            z0_m: 0.0,
            nr,
            nz,
            cells,
            yaw_limits: (-0.5, 0.5),
            evaluations: 0,
            behind: true,
        };
        assert!(map_reaches(&map, 0.1, std::f64::consts::PI, 0.02));
        assert!(!map_reaches(&map, 0.1, 0.0, 0.02));
        let arm = Arm::nominal();
        let side = side_view(&arm, &map, "t", "i", |h| h.reached.then_some(h.index), None);
        assert_eq!(side.nx, 2 * nr);
        let drawn: Vec<(f64, f64)> = side
            .values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.map(|v| (side.x0 + (i % side.nx) as f64 * side.dx, v)))
            .collect();
        assert_eq!(drawn.len(), 5, "{drawn:?}");
        for (r, v) in &drawn {
            assert!(*r < 0.0 && *v == 0.25, "drawn at r = {r} with {v}");
        }
        // Mirrored: column centres at ±(res/2 + k res), none on the axis.
        let centres: Vec<f64> = (0..side.nx).map(|j| side.x0 + j as f64 * res).collect();
        assert!(
            (centres[nr - 1] + res / 2.0).abs() < 1e-12 && (centres[nr] - res / 2.0).abs() < 1e-12
        );
        let ((x0, x1), _) = side.extent();
        assert!(
            x0 < -0.1 && x1 > 0.0,
            "the r < 0 cells and the base are shown: {x0}..{x1}"
        );
        let top = top_view(&map, 0.02);
        let reached: Vec<(f64, f64)> = top
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| **v == Some(1.0))
            .map(|(i, _)| {
                let (ix, iy) = (i % top.nx, i / top.nx);
                (top.x0 + ix as f64 * top.dx, top.y0 + iy as f64 * top.dy)
            })
            .collect();
        assert!(!reached.is_empty());
        assert!(reached.iter().all(|p| p.0 < 0.0), "{reached:?}");
        // A version 1 map has no half behind: only r > 0 columns, and a note says so.
        let v1 = Map {
            behind: false,
            ..map.clone()
        };
        let side = side_view(&arm, &v1, "t", "i", |h| h.reached.then_some(h.index), None);
        assert_eq!(side.nx, nr);
        assert!(side.notes.iter().any(|n| n.contains("version 1")));
    }

    #[test]
    fn the_nominal_map_draws_cells_reached_only_behind_at_negative_r() {
        let (arm, map) = coarse();
        let yaw = map.yaw_limits;
        let only_behind = map
            .cells
            .iter()
            .filter(|c| !c.reachable_at(0.0, yaw) && c.reachable_at(std::f64::consts::PI, yaw))
            .count();
        assert!(
            only_behind > 0,
            "the nominal arm reaches some cells only behind"
        );
        let side = side_view(&arm, &map, "t", "i", |h| h.reached.then_some(h.index), None);
        let (behind, front) = side
            .values
            .iter()
            .enumerate()
            .fold((0, 0), |(b, f), (i, v)| {
                let r = side.x0 + (i % side.nx) as f64 * side.dx;
                match v {
                    Some(_) if r < 0.0 => (b + 1, f),
                    Some(_) => (b, f + 1),
                    None => (b, f),
                }
            });
        let at = |theta: f64| {
            map.cells
                .iter()
                .filter(|c| c.reachable_at(theta, yaw))
                .count()
        };
        assert_eq!(front, at(0.0));
        assert_eq!(behind, at(std::f64::consts::PI));
    }
}
