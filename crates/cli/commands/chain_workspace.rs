//! `pioneer-arm --arm CHAIN.toml workspace`: the workspace of a chain arm (pitch–roll
//! wrist): the side view's pitch range, the gripper-down top views with the accuracy at
//! the servos, their figures, and a page.

use std::io::Write;

use arm::chain::ChainArm;
use planning::chain_workspace::{ChainMap, ChainMapSpec};

use crate::Outcome;
use crate::args::{MapArgs, WorkspaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::parse;

/// The cell size when `--resolution` is not given \[m\].
const DEFAULT_RESOLUTION_M: f64 = 0.005;
/// The IK calls a second this machine makes, for the work estimate (0.75 µs each on one
/// core, `cargo bench --bench chain`; the map runs on all of them, counted as one).
const IK_PER_S: f64 = 1.0e6;

/// The spec of `a`, refusing the options that describe the Pioneer's map only.
fn spec(a: &WorkspaceArgs) -> Result<ChainMapSpec, CliError> {
    if a.pitch_tolerance != 0.0 {
        return Err(CliError::BadArgument {
            flag: "--pitch-tolerance",
            reason: "the top views are the gripper pointing down; a pitch–roll arm's map \
                     does not take it"
                .to_string(),
        });
    }
    map_spec(&a.map, &a.heights, DEFAULT_RESOLUTION_M)
}

/// The spec of a chain arm's map from the map options and the heights of its top views,
/// refusing the options that describe the Pioneer's map only (the `workspace` and
/// `limits` of a chain arm).
pub(crate) fn map_spec(
    map: &MapArgs,
    heights: &str,
    default_resolution_m: f64,
) -> Result<ChainMapSpec, CliError> {
    let refuse = |flag: &'static str, why: &str| {
        Err(CliError::BadArgument {
            flag,
            reason: format!("{why}; a pitch–roll arm's map does not take it"),
        })
    };
    if map.scene.is_some() {
        return refuse("--scene", "box obstacles need the arm's solids");
    }
    if map.deck.is_some() {
        return refuse("--deck", "box obstacles need the arm's solids");
    }
    if map.directions != 500 {
        return refuse(
            "--directions",
            "a pitch–roll wrist aims only in the arm's plane, swept by --pitch-step",
        );
    }
    let resolution_m = match &map.resolution {
        Some(r) => parse::length("--resolution", r)?,
        None => default_resolution_m,
    };
    let heights_m = parse::number_list("--heights", heights)?;
    super::workspace::check_heights(&heights_m)?;
    if !(map.pitch_step >= 0.1 && map.pitch_step <= 90.0) {
        return Err(CliError::BadArgument {
            flag: "--pitch-step",
            reason: format!("must be in [0.1, 90] degrees, got {:?}", map.pitch_step),
        });
    }
    if !(0.001..=0.1).contains(&resolution_m) {
        return Err(CliError::BadArgument {
            flag: "--resolution",
            reason: format!("must be from 1 mm to 0.1 m for this map, got {resolution_m} m"),
        });
    }
    if let Some(h) = heights_m.iter().find(|h| h.abs() > 2.0) {
        return Err(CliError::BadArgument {
            flag: "--heights",
            reason: format!("{h} m is beyond ±2 m"),
        });
    }
    Ok(ChainMapSpec {
        resolution_m,
        pitch_step_rad: map.pitch_step.to_radians(),
        heights_m,
        mounting_plane: !map.no_mounting_plane,
    })
}

pub(crate) fn run(
    arm: &ChainArm,
    a: &WorkspaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let spec = spec(a)?;
    let calls = spec.evaluations(arm) as f64;
    let threads = std::thread::available_parallelism().map_or(1, usize::from) as f64;
    let seconds = calls / IK_PER_S / threads;
    crate::work::check(
        "--resolution",
        "the map",
        seconds,
        a.map.no_work_limit,
        "give a coarser --resolution or a larger --pitch-step",
    )?;
    let (side, top) = spec.cell_counts(arm);
    let bar = crate::progress::cells("workspace", side + top * spec.heights_m.len() as u64);
    bar.set_prefix(crate::work::short(seconds));
    let t0 = std::time::Instant::now();
    let map = ChainMap::compute(arm, &spec, &|| bar.inc(1));
    match &map {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => crate::progress::abandon(&bar),
    }
    let map = map.map_err(|e| CliError::BadArgument {
        flag: "--resolution",
        reason: e.to_string(),
    })?;
    let compute_s = t0.elapsed().as_secs_f64();
    let mut outputs = Outputs::new();
    let dir = outputs.dir(&a.out, &crate::outputs::label("the report", "-o", &a.out))?;
    let json_path = a.out.join("workspace.json");
    let doc = serde_json::json!({
        "arm": arm.name,
        "map": &map,
        "figures": report::workspace::chain_headline(arm, &map)
            .into_iter()
            .map(|(k, v)| serde_json::json!({"quantity": k, "value": v}))
            .collect::<Vec<_>>(),
    });
    outputs.text(
        &json_path,
        &crate::outputs::label("the map's figures", "-o", &a.out),
        &format!("{}\n", serde_json::to_string_pretty(&doc)?),
    )?;
    let files = outputs.check(report::workspace::chain_page(
        arm, &map, compute_s, None, &dir,
    ))?;
    let index = outputs.dest(&files.index);
    let written = outputs.commit()?;
    if json {
        let mut doc = doc;
        doc["index"] = serde_json::json!(index.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for (k, v) in report::workspace::chain_headline(arm, &map) {
        writeln!(out, "{k}: {v}")?;
    }
    writeln!(out, "computed in {compute_s:.2} s")?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
