//! The charts and the HTML page of a workspace map.

use std::path::{Path, PathBuf};

use arm::Arm;
use planning::workspace::{AccuracyLayer, Map, Summary, VoxelMap};
use report::{Heatmap, HtmlReport, HtmlSection, Palette, render_heatmap};

use crate::error::CliError;

/// Chart size \[px\].
const SIZE: (u32, u32) = (900, 800);

/// A heat map over the map's (r, z) grid of `value(cell)`.
fn side_view(
    map: &Map,
    title: &str,
    label: &str,
    value: impl Fn(&planning::workspace::Cell) -> Option<f64>,
    palette: Palette,
    range: Option<(f64, f64)>,
) -> Heatmap {
    Heatmap {
        title: title.to_string(),
        x_label: "r: distance from the yaw axis [m]".to_string(),
        y_label: "z: height [m]".to_string(),
        x0: map.r0_m,
        dx: map.spec.resolution_m,
        nx: map.nr,
        y0: map.z0_m,
        dy: map.spec.resolution_m,
        ny: map.nz,
        values: map.cells.iter().map(value).collect(),
        value_label: label.to_string(),
        range,
        palette,
        equal_aspect: true,
    }
}

/// The reachable area at height `z` from the voxel grid's nearest layer (exact with box
/// obstacles).
fn voxel_top_view(v: &VoxelMap, z: f64) -> Heatmap {
    let res = v.spec.resolution_m;
    let [nx, ny, nz] = v.dims;
    let iz = (((z - v.origin_m[2]) / res).round().max(0.0) as usize).min(nz.saturating_sub(1));
    let values = (0..ny)
        .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
        .map(|(ix, iy)| (v.at(ix, iy, iz) > 0.0).then_some(1.0))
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
        value_label: "reachable".to_string(),
        range: Some((0.0, 1.0)),
        palette: Palette::Sequential,
        equal_aspect: true,
    }
}

/// The reachable area at height `z`, seen from above: a cell (x, y) is reachable when
/// the map's cell at (hypot(x, y), z) is reachable at that azimuth.
fn top_view(map: &Map, z: f64) -> Heatmap {
    let reach = (map.nr as f64) * map.spec.resolution_m;
    let step = map.spec.resolution_m * 2.0;
    let n = (2.0 * reach / step).ceil() as usize;
    let x0 = -reach + step / 2.0;
    let mut values = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (x0 + ix as f64 * step, x0 + iy as f64 * step);
            let r = x.hypot(y);
            let ok = map
                .locate(r, z)
                .and_then(|(ir, iz)| map.cell(ir, iz))
                .is_some_and(|c| c.reachable_at(y.atan2(x), map.yaw_limits));
            values.push(ok.then_some(1.0));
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
        value_label: "reachable".to_string(),
        range: Some((0.0, 1.0)),
        palette: Palette::Sequential,
        equal_aspect: true,
    }
}

/// Renders the map's charts into `dir`; returns the PNG paths (relative to `dir`).
pub(crate) fn render(
    _arm: &Arm,
    map: &Map,
    voxels: Option<&VoxelMap>,
    heights: &[f64],
    dir: &Path,
) -> Result<Vec<PathBuf>, CliError> {
    let mut charts: Vec<(String, Heatmap)> = vec![
        (
            "reachability-index".to_string(),
            side_view(
                map,
                "reachability index (fraction of approach directions), side view",
                "reachability index",
                |c| c.reachable().then_some(c.index),
                Palette::Sequential,
                Some((0.0, 1.0)),
            ),
        ),
        (
            "pitch-range".to_string(),
            side_view(
                map,
                "tool pitch range with the wrist roll at 0",
                "pitch range [deg]",
                |c| c.pitch_range.map(|(a, b)| (b - a).to_degrees()),
                Palette::Sequential,
                None,
            ),
        ),
        (
            "quantisation-error".to_string(),
            side_view(
                map,
                "tool-point error of one tick on every joint",
                "error [mm]",
                |c| (c.index > 0.0).then_some(c.tick_error_m * 1e3),
                Palette::Sequential,
                None,
            ),
        ),
        (
            "manipulability".to_string(),
            side_view(
                map,
                "best manipulability of the tool point",
                "manipulability [mm³/rad³]",
                |c| (c.index > 0.0).then_some(c.manipulability * 1e9),
                Palette::Sequential,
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
    let mut out = Vec::new();
    for (stem, h) in charts {
        let [png, _svg] = render_heatmap(&h, &dir.join(stem), SIZE)?;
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
    map: &Map,
    layer: &AccuracyLayer,
    dir: &Path,
) -> Result<PathBuf, CliError> {
    let mut h = side_view(
        map,
        &format!(
            "programmable accuracy: best tool-point error by ticks, gripper down within {:.1}°",
            layer.pitch_tolerance_rad.to_degrees()
        ),
        "error [mm]",
        |_| None,
        Palette::Sequential,
        None,
    );
    h.values = layer.values_m.iter().map(|v| v.map(|e| e * 1e3)).collect();
    let [png, _svg] = render_heatmap(&h, &dir.join("programmable-accuracy"), SIZE)?;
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
    let (side, top): (Vec<PathBuf>, Vec<PathBuf>) = charts
        .iter()
        .cloned()
        .partition(|p| !p.to_string_lossy().starts_with("top-"));
    let page = HtmlReport {
        title: format!("Workspace of {}", arm.name),
        intro: "Where the tool point can go, with which approach directions, at what pitch, how well conditioned and how finely quantised. The map lies in the arm's plane over (r, z) and is swept over the base range.".to_string(),
        headline,
        sections: vec![
            HtmlSection { heading: "Side views".to_string(), text: "The reachability index is the fraction of 500 near-uniform approach directions the closed-form 5-D IK reaches inside all joint limits at azimuth 0. Programmable accuracy is the smallest tool-point error integer ticks reach with the gripper pointing down (within the pitch tolerance), the median over 9 azimuths across the base range: where things can be placed precisely.".to_string(), images: side, links: vec![("the map (text; `pioneer-arm reach --map` reads it)".to_string(), PathBuf::from("reach-map.txt"))], ..Default::default() },
            HtmlSection { heading: "Top views".to_string(), text: "The reachable area at chosen heights, the base swept over its range.".to_string(), images: top, links: Vec::new(), ..Default::default() },
        ],
        up,
    };
    Ok(report::write_index(&page, dir)?)
}
