//! `pioneer-arm workspace`: the reachability and orientation map, its charts and report.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use planning::workspace::{Analysis, Map, MapError, MapSpec, Scene, SceneError};

use crate::Outcome;
use crate::args::{MapArgs, WorkspaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::parse;

/// The scene of `--scene FILE`, `--deck X0,..,Z1` and `--no-mounting-plane`: the deck is
/// the box `deck`.
pub(crate) fn scene(
    path: Option<&Path>,
    deck: Option<&str>,
    no_mounting_plane: bool,
) -> Result<Scene, CliError> {
    let mut scene = match path {
        Some(path) => {
            crate::outputs::note_input(path);
            Scene::load(path).map_err(|e| match e {
                SceneError::Read { path, source } => CliError::ReadInput { path, source },
                SceneError::Input(e) => CliError::Input(e),
                e => CliError::BadArgument {
                    flag: "--scene",
                    reason: e.to_string(),
                },
            })?
        }
        None => Scene::default(),
    };
    scene.obstacles.mounting_plane &= !no_mounting_plane;
    if let Some(d) = deck {
        let v = parse::numbers::<6>("--deck", d)?;
        scene
            .add_box("deck", [v[0], v[1], v[2]], [v[3], v[4], v[5]])
            .map_err(|e| CliError::BadArgument {
                flag: "--deck",
                reason: e.to_string(),
            })?;
    }
    Ok(scene)
}

/// The cell size of the report's maps when `--resolution` is not given.
pub(crate) const DEFAULT_RESOLUTION: &str = "5mm";

/// The map specification of the common map flags, with cells of `default_resolution`
/// unless `--resolution` is given.
pub(crate) fn map_spec(
    arm: &Arm,
    a: &MapArgs,
    default_resolution: &str,
) -> Result<MapSpec, CliError> {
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
    let obstacles = scene(a.scene.as_deref(), a.deck.as_deref(), a.no_mounting_plane)?.obstacles;
    let spec = MapSpec {
        resolution_m,
        directions: a.directions,
        pitch_step_rad: a.pitch_step.to_radians(),
        obstacles,
    };
    spec.check().map_err(map_error)?;
    crate::work::check(
        "--directions",
        "the map",
        spec.work_estimate(arm).seconds,
        a.no_work_limit,
        "give fewer --directions, a coarser --resolution or fewer boxes",
    )?;
    Ok(spec)
}

/// Refuses two heights whose charts would have one name (whole millimetres).
pub(crate) fn check_heights(heights: &[f64]) -> Result<(), CliError> {
    for (i, z) in heights.iter().enumerate() {
        if let Some(w) = heights[..i]
            .iter()
            .find(|w| report::workspace::height_mm(**w) == report::workspace::height_mm(*z))
        {
            return Err(CliError::BadArgument {
                flag: "--heights",
                reason: format!(
                    "{w} and {z} are both {} mm, the charts' names (top-z{0}mm): give heights a millimetre apart",
                    report::workspace::height_mm(*z)
                ),
            });
        }
    }
    Ok(())
}

/// Computes a map with a progress bar on standard error.
pub(crate) fn compute(arm: &Arm, spec: &MapSpec, what: &str) -> Result<Map, CliError> {
    let bar = crate::progress::cells(what, spec.cell_count(arm));
    bar.set_prefix(crate::work::short(spec.work_estimate(arm).seconds));
    let map = Map::compute_with_progress(arm, spec, &|| bar.inc(1));
    match &map {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => bar.finish_and_clear(),
    }
    map.map_err(map_error)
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

/// What `workspace` made: the map and the answers about it, and where they went.
pub(crate) struct Made {
    /// The map and the answers about it.
    pub analysis: Analysis,
    /// How long the map took \[s\].
    compute_s: f64,
    /// The pitch tolerance of the accuracy layer \[deg\].
    pitch_tolerance_deg: f64,
    /// The map file, the page, the charts (relative to the page), every file written.
    map_path: PathBuf,
    index: PathBuf,
    charts: Vec<PathBuf>,
    written: Vec<PathBuf>,
}

impl Made {
    /// The paths made `unstage`d (the workspace written inside another command's staged
    /// directory).
    pub(crate) fn unstage(&mut self, unstage: impl Fn(&str) -> String) {
        let path = |p: &Path| PathBuf::from(unstage(&p.display().to_string()));
        self.map_path = path(&self.map_path);
        self.index = path(&self.index);
        self.written = self.written.iter().map(|p| path(p)).collect();
    }

    /// The document of `workspace --json`.
    pub(crate) fn json(&self) -> serde_json::Value {
        let mut doc = self.analysis.to_json();
        doc["map"] = serde_json::json!(self.map_path.display().to_string());
        doc["index"] = serde_json::json!(self.index.display().to_string());
        doc["compute_s"] = serde_json::json!(self.compute_s);
        doc["programmable_accuracy"]["pitch_tolerance_deg"] =
            serde_json::json!(self.pitch_tolerance_deg);
        doc["charts"] = self
            .charts
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        doc["written"] = crate::outputs::written_json(&self.written);
        doc
    }
}

/// Computes the map, its layers and views, and writes the map file, the charts and the
/// page (landing together, or not at all), with a progress bar of its own.
pub(crate) fn make(arm: &Arm, a: &WorkspaceArgs) -> Result<Made, CliError> {
    make_counted(arm, a, None)
}

/// [`make`], telling `cells(done, all)` the cells computed instead of drawing a bar of
/// its own when given (the demo counts them into its step).
pub(crate) fn make_counted(
    arm: &Arm,
    a: &WorkspaceArgs,
    cells: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<Made, CliError> {
    let spec = map_spec(arm, &a.map, DEFAULT_RESOLUTION)?;
    let heights = parse::number_list("--heights", &a.heights)?;
    check_heights(&heights)?;
    if !(a.pitch_tolerance.is_finite() && (0.0..=45.0).contains(&a.pitch_tolerance)) {
        return Err(CliError::BadArgument {
            flag: "--pitch-tolerance",
            reason: format!("must be in [0, 45] degrees, got {:?}", a.pitch_tolerance),
        });
    }
    let t0 = std::time::Instant::now();
    let map = match cells {
        None => compute(arm, &spec, "workspace")?,
        Some(cells) => {
            let all = spec.cell_count(arm);
            let done = std::sync::atomic::AtomicU64::new(0);
            let tick = || {
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                cells(d, all);
            };
            Map::compute_with_progress(arm, &spec, &tick).map_err(map_error)?
        }
    };
    let compute_s = t0.elapsed().as_secs_f64();
    // The top and gripper-down views: each cell centre decided as `reach` decides a point.
    let analysis =
        Analysis::of_map(arm, map, &heights, a.pitch_tolerance.to_radians()).map_err(map_error)?;
    let mut outputs = Outputs::new();
    let dir = outputs.dir(&a.out, &crate::outputs::label("the report", "-o", &a.out))?;
    let map_path = a.out.join("reach-map.txt");
    let map = &analysis.map;
    outputs.text(
        &map_path,
        &crate::outputs::label("the map", "-o", &a.out),
        &map.to_text(&arm.name, &program::arm_hash(arm)),
    )?;
    let files = outputs.check(report::workspace::page(
        &report::workspace::Workspace {
            arm,
            map,
            voxels: analysis.voxels.as_ref(),
            azimuths: analysis.azimuths.as_ref(),
            levels: &analysis.levels,
            accuracy: &analysis.accuracy,
            compute_s,
            up: a.up.clone(),
        },
        &dir,
    ))?;
    let index = outputs.dest(&files.index);
    let written = outputs.commit()?;
    Ok(Made {
        analysis,
        compute_s,
        pitch_tolerance_deg: a.pitch_tolerance,
        map_path,
        index,
        charts: files.charts,
        written,
    })
}

pub(crate) fn run(
    arm: &Arm,
    a: &WorkspaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let made = make(arm, a)?;
    if json {
        super::print_json(out, &made.json())?;
        return Ok(Outcome::Success);
    }
    let (map, s, spec) = (
        &made.analysis.map,
        made.analysis.map.summary(),
        &made.analysis.map.spec,
    );
    writeln!(
        out,
        "{} × {} cells of {:.1} mm, {} directions: {} reachable; computed in {:.2} s ({:.1} M kinematic evaluations/s)",
        map.nr,
        map.nz,
        spec.resolution_m * 1e3,
        spec.directions,
        s.reachable_cells,
        made.compute_s,
        s.evaluations as f64 / made.compute_s.max(1e-9) / 1e6
    )?;
    writeln!(out, "{s}")?;
    if made.analysis.azimuths.is_some() {
        writeln!(
            out,
            "with the boxes: reachable volume {:.4} m³ over the azimuths each ring is reached at (tried every {:.0}°); the {:.4} m³ above is what is reached at every azimuth the base allows (conservative)",
            made.analysis.volume_m3(),
            360.0 / planning::workspace::AZIMUTH_SAMPLES as f64,
            s.volume_m3
        )?;
    }
    if let Some(v) = &made.analysis.voxels {
        writeln!(out, "with the boxes, {v}")?;
    }
    let acc = made.analysis.accuracy.summary();
    if acc.cells > 0 {
        writeln!(
            out,
            "programmable accuracy (gripper down within {:.1} deg): {acc}",
            a.pitch_tolerance
        )?;
    }
    writeln!(out, "map: {}", made.map_path.display())?;
    writeln!(out, "report: {}", made.index.display())?;
    crate::outputs::print_written(out, &made.written)?;
    Ok(Outcome::Success)
}
