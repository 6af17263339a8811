//! `pioneer-arm workspace`: the reachability and orientation map, its charts and report.

use std::io::Write;
use std::path::Path;

use arm::Arm;
use planning::workspace::{BoxObstacle, LevelReach, Map, MapError, MapSpec, Obstacles};
use serde::Deserialize;
use toml::Spanned;
use toml_input::Vec3;

use crate::Outcome;
use crate::args::{MapArgs, WorkspaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::parse;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default = "yes")]
    mounting_plane: bool,
    #[serde(default, rename = "box")]
    boxes: Vec<RawBox>,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    #[serde(default)]
    name: Option<Spanned<String>>,
    min: Spanned<Vec3>,
    max: Spanned<Vec3>,
}

fn make_box(flag: &'static str, min: [f64; 3], max: [f64; 3]) -> Result<BoxObstacle, CliError> {
    if min.iter().chain(&max).any(|v| !v.is_finite()) || (0..3).any(|i| min[i] >= max[i]) {
        return Err(CliError::BadArgument {
            flag,
            reason: format!(
                "a box needs finite corners with min < max on every axis, got {min:?}..{max:?}"
            ),
        });
    }
    Ok(BoxObstacle { min, max })
}

/// The obstacles of `--scene FILE`, `--deck X0,..,Z1` and `--no-mounting-plane`.
pub(crate) fn obstacles(
    scene: Option<&Path>,
    deck: Option<&str>,
    no_mounting_plane: bool,
) -> Result<Obstacles, CliError> {
    Ok(named_obstacles(scene, deck, no_mounting_plane)?.0)
}

/// [`obstacles`] and each box's name: its `name`, or `box N` (N from 1 in file order)
/// where it has none, and `deck` for `--deck`. Names are unique.
pub(crate) fn named_obstacles(
    scene: Option<&Path>,
    deck: Option<&str>,
    no_mounting_plane: bool,
) -> Result<(Obstacles, Vec<String>), CliError> {
    let mut obstacles = Obstacles {
        mounting_plane: !no_mounting_plane,
        boxes: Vec::new(),
    };
    let mut names: Vec<String> = Vec::new();
    if let Some(path) = scene {
        crate::outputs::note_input(path);
        let text = toml_input::read_text(path).map_err(|source| CliError::ReadInput {
            path: path.to_path_buf(),
            source,
        })?;
        let file = path.display().to_string();
        let src = toml_input::Source::new(&text, &file);
        let raw: RawScene = src.deserialize()?;
        obstacles.mounting_plane = raw.mounting_plane && !no_mounting_plane;
        for (i, b) in raw.boxes.iter().enumerate() {
            let (min, max) = (b.min.get_ref().0, b.max.get_ref().0);
            // Located at the box's `max` (where min < max fails) or `min`.
            let name = match &b.name {
                Some(n) => {
                    let key = format!("box[{i}].name");
                    if let Some(why) = toml_input::bad_name(n.get_ref()) {
                        return Err(src.error_at(&key, n, why).into());
                    }
                    n.get_ref().clone()
                }
                None => format!("box {}", i + 1),
            };
            if names.contains(&name) {
                let why = format!("two boxes are named `{name}`: names must be unique");
                return Err(match &b.name {
                    Some(n) => src.error_at(&format!("box[{i}].name"), n, why),
                    None => src.error_at(&format!("box[{i}].min"), &b.min, why),
                }
                .into());
            }
            match make_box("--scene", min, max) {
                Ok(obstacle) => {
                    obstacles.boxes.push(obstacle);
                    names.push(name);
                }
                Err(CliError::BadArgument { reason, .. }) => {
                    let (name, at) = if min.iter().all(|v| v.is_finite()) {
                        ("max", &b.max)
                    } else {
                        ("min", &b.min)
                    };
                    return Err(src.error_at(&format!("box[{i}].{name}"), at, reason).into());
                }
                Err(e) => return Err(e),
            }
        }
    }
    if let Some(d) = deck {
        let v = parse::numbers::<6>("--deck", d)?;
        obstacles
            .boxes
            .push(make_box("--deck", [v[0], v[1], v[2]], [v[3], v[4], v[5]])?);
        if names.iter().any(|n| n == "deck") {
            return Err(CliError::BadArgument {
                flag: "--deck",
                reason: "the scene already has a box named `deck`".to_string(),
            });
        }
        names.push("deck".to_string());
    }
    Ok((obstacles, names))
}

/// The cell size of the report's maps when `--resolution` is not given.
pub(crate) const DEFAULT_RESOLUTION: &str = "5mm";

/// The map specification of the common map flags, with cells of `default_resolution`
/// unless `--resolution` is given.
pub(crate) fn map_spec(a: &MapArgs, default_resolution: &str) -> Result<MapSpec, CliError> {
    let resolution = a.resolution.as_deref().unwrap_or(default_resolution);
    let resolution_m = parse::length("--resolution", resolution)?;
    if resolution_m < 0.0005 {
        return Err(CliError::BadArgument {
            flag: "--resolution",
            reason: format!("{resolution} is finer than 0.5 mm, which no servo resolves"),
        });
    }
    if a.directions == 0 {
        return Err(CliError::BadArgument {
            flag: "--directions",
            reason: "at least one direction is needed".to_string(),
        });
    }
    if !(a.pitch_step >= 0.1 && a.pitch_step <= 90.0) {
        return Err(CliError::BadArgument {
            flag: "--pitch-step",
            reason: format!("must be in [0.1, 90] degrees, got {:?}", a.pitch_step),
        });
    }
    let obstacles = obstacles(a.scene.as_deref(), a.deck.as_deref(), a.no_mounting_plane)?;
    let spec = MapSpec {
        resolution_m,
        directions: a.directions,
        pitch_step_rad: a.pitch_step.to_radians(),
        obstacles,
    };
    spec.check().map_err(map_error)?;
    Ok(spec)
}

/// Computes a map with a progress bar on standard error.
pub(crate) fn compute(arm: &Arm, spec: &MapSpec, what: &str) -> Result<Map, CliError> {
    let bar = crate::progress::cells(what, cell_count(arm, spec));
    let map = Map::compute_with_progress(arm, spec, &|| bar.inc(1));
    match &map {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => bar.finish_and_clear(),
    }
    map.map_err(map_error)
}

/// The cells `Map::compute` visits (its grid over r and z), for the progress bar's total.
fn cell_count(arm: &Arm, spec: &MapSpec) -> u64 {
    let g = &arm.geometry;
    let res = spec.resolution_m;
    let arm_len = g.l_cl1 + g.forearm() + g.hand();
    let nr = ((g.r_sk1 + arm_len) / res).ceil() + 1.0;
    let z0 = ((g.h_sk1 - arm_len) / res).floor() * res + res / 2.0;
    let nz = ((g.h_sk1 + arm_len - z0) / res).ceil() + 1.0;
    (nr * nz).max(0.0) as u64
}

/// A map that cannot be computed, as the flag that asked for it.
pub(crate) fn map_error(e: MapError) -> CliError {
    let flag = match e {
        MapError::BadResolution(_) | MapError::TooManyCells { .. } => "--resolution",
        MapError::NoDirections(_) => "--directions",
        MapError::BadPitchStep(_) => "--pitch-step",
    };
    CliError::BadArgument {
        flag,
        reason: e.to_string(),
    }
}

pub(crate) fn run(
    arm: &Arm,
    a: &WorkspaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let spec = map_spec(&a.map, DEFAULT_RESOLUTION)?;
    let heights = parse::number_list("--heights", &a.heights)?;
    if !(a.pitch_tolerance.is_finite() && (0.0..=45.0).contains(&a.pitch_tolerance)) {
        return Err(CliError::BadArgument {
            flag: "--pitch-tolerance",
            reason: format!("must be in [0, 45] degrees, got {:?}", a.pitch_tolerance),
        });
    }
    let t0 = std::time::Instant::now();
    let map = compute(arm, &spec, "workspace")?;
    let compute_s = t0.elapsed().as_secs_f64();
    // Boxes break the yaw symmetry: the exact volume comes from a 3-D voxel grid (coarser,
    // as it has a dimension more).
    let voxels = if spec.obstacles.boxes.is_empty() {
        None
    } else {
        let vspec = MapSpec {
            resolution_m: spec.resolution_m.max(0.02),
            directions: spec.directions.min(100),
            ..spec.clone()
        };
        Some(planning::workspace::VoxelMap::compute(arm, &vspec).map_err(map_error)?)
    };
    // The map, the charts and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let dir = outputs.dir(&a.out)?;
    let map_path = a.out.join("reach-map.txt");
    outputs.text(&map_path, &map.to_text(&arm.name, &program::arm_hash(arm)))?;
    let tolerance = a.pitch_tolerance.to_radians();
    let layer = planning::workspace::programmable_accuracy(arm, &map, tolerance);
    // The top and gripper-down views: each cell centre decided as `reach` decides a point.
    let levels: Vec<LevelReach> = heights
        .iter()
        .map(|&z| LevelReach::compute(arm, &map, z, tolerance))
        .collect();
    let files = outputs.check(report::workspace::page(
        &report::workspace::Workspace {
            arm,
            map: &map,
            voxels: voxels.as_ref(),
            levels: &levels,
            accuracy: &layer,
            compute_s,
            up: a.up.clone(),
        },
        &dir,
    ))?;
    let (charts, index) = (files.charts, files.index);
    let mut accurate: Vec<f64> = layer.values_m.iter().flatten().copied().collect();
    accurate.sort_by(f64::total_cmp);
    let accuracy = serde_json::json!({
        "pitch_tolerance_deg": a.pitch_tolerance,
        "cells": accurate.len(),
        "best_m": accurate.first(),
        "median_m": accurate.get(accurate.len() / 2),
        "cells_within_0_5_mm": accurate.iter().filter(|&&e| e <= 0.0005).count(),
    });
    let s = map.summary();
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    let voxel_numbers = voxels.as_ref().map(|v| {
        (
            v.volume_and_mean_index(),
            v.spec.resolution_m,
            v.spec.directions,
        )
    });
    if json {
        let doc = serde_json::json!({
            "map": map_path.display().to_string(),
            "index": index.display().to_string(),
            "cells": map.nr * map.nz,
            "reachable_cells": s.reachable_cells,
            "volume_m3": s.volume_m3,
            "mean_index": s.mean_index,
            "max_reach_m": s.max_reach_m,
            "evaluations": s.evaluations,
            "voxels": voxel_numbers.map(|((v, m), r, d)| serde_json::json!({"volume_m3": v, "mean_index": m, "resolution_m": r, "directions": d})),
            "compute_s": compute_s,
            "programmable_accuracy": accuracy,
            "charts": charts.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "written": crate::outputs::written_json(&written),
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    writeln!(
        out,
        "{} × {} cells of {:.1} mm, {} directions: {} reachable; computed in {:.2} s ({:.1} M kinematic evaluations/s)",
        map.nr,
        map.nz,
        spec.resolution_m * 1e3,
        spec.directions,
        s.reachable_cells,
        compute_s,
        s.evaluations as f64 / compute_s.max(1e-9) / 1e6
    )?;
    writeln!(
        out,
        "reachable volume: {:.4} m³; mean reachability index: {:.3}; maximum reach: {:.4} m",
        s.volume_m3, s.mean_index, s.max_reach_m
    )?;
    if let Some(((v, m), r, d)) = voxel_numbers {
        writeln!(
            out,
            "with the boxes, on a 3-D grid of {:.0} mm voxels and {d} directions: reachable volume {v:.4} m³, mean index {m:.3}",
            r * 1e3
        )?;
    }
    if let (Some(best), Some(median)) = (accurate.first(), accurate.get(accurate.len() / 2)) {
        writeln!(
            out,
            "programmable accuracy (gripper down within {:.1} deg): {} cells, best {:.3} mm, median {:.3} mm, {} within 0.5 mm",
            a.pitch_tolerance,
            accurate.len(),
            best * 1e3,
            median * 1e3,
            accurate.iter().filter(|&&e| e <= 0.0005).count()
        )?;
    }
    writeln!(out, "map: {}", map_path.display())?;
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
