//! `pioneer-arm --arm ARM.toml limits --set JOINT.BOUND=VALUE …` for a chain arm: the
//! workspace map with the description's limits and with the changed ones, cell by cell
//! (planning::chain_limits), its figures, and a page.

use std::io::Write;
use std::path::PathBuf;

use arm::chain::ChainArm;
use planning::chain_limits::{ChainLimitSet, WhatIfError, parse_set, what_if, with_limits};

use crate::Outcome;
use crate::args::LimitsArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

/// Where the page goes when `-o` is not given.
const DEFAULT_OUT: &str = "reports/limits";
/// The cell size when `--resolution` is not given \[m\]: the Pioneer's limits' default
/// (`limits --help`).
const DEFAULT_RESOLUTION_M: f64 = 0.01;
/// The top views' heights when `--heights` is not given \[m\].
const DEFAULT_HEIGHTS: &str = "0.02,0.05";
/// The IK calls a second, as for the chain's workspace (0.75 µs each on one core).
const IK_PER_S: f64 = 1.0e6;

fn bad(flag: &'static str, reason: String) -> CliError {
    CliError::BadArgument { flag, reason }
}

pub(crate) fn run(
    arm: &ChainArm,
    a: &LimitsArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    for (given, flag, why) in [
        (
            a.safe,
            "--safe",
            "safe limits need the arm's solids against the scene's boxes",
        ),
        (
            a.curves,
            "--curves",
            "a chain arm's limits compare the maps before and after",
        ),
        (
            !a.check.is_empty(),
            "--check",
            "tasks and weld jobs are planned for the Pioneer",
        ),
        (
            a.sensitivity_step != 5,
            "--sensitivity-step",
            "a chain arm's limits compare the maps before and after",
        ),
    ] {
        if given {
            return Err(bad(
                flag,
                format!("{why}; a pitch–roll arm's limits do not take it"),
            ));
        }
    }
    if a.set.is_empty() {
        return Err(bad(
            "--set",
            format!(
                "give the limits to change, JOINT.min=TICK or JOINT.max=TICK (or degrees with \
                 --deg); the joints are {}",
                arm.joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let spec =
        // Two maps: the coarser grid of the Pioneer's limits unless asked.
        super::chain_workspace::map_spec(
            &a.map,
            a.heights.as_deref().unwrap_or(DEFAULT_HEIGHTS),
            DEFAULT_RESOLUTION_M,
        )?;
    let sets: Vec<ChainLimitSet> = a
        .set
        .iter()
        .map(|t| parse_set(arm, t, a.deg).map_err(|e| bad("--set", e.to_string())))
        .collect::<Result<_, _>>()?;
    // Refused before any work.
    with_limits(arm, &sets).map_err(|e| bad("--set", e.to_string()))?;
    let calls = 2.0 * spec.evaluations(arm) as f64;
    let threads = std::thread::available_parallelism().map_or(1, usize::from) as f64;
    let seconds = calls / IK_PER_S / threads;
    crate::work::check(
        "--resolution",
        "the two maps",
        seconds,
        a.map.no_work_limit,
        "give a coarser --resolution or a larger --pitch-step",
    )?;
    let (side, top) = spec.cell_counts(arm);
    let bar = crate::progress::cells("limits ×2", 2 * (side + top * spec.heights_m.len() as u64));
    bar.set_prefix(crate::work::short(seconds));
    let t0 = std::time::Instant::now();
    let w = what_if(arm, sets, &spec, &|| bar.inc(1));
    match &w {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => crate::progress::abandon(&bar),
    }
    let w = w.map_err(|e| match e {
        WhatIfError::Set(e) => bad("--set", e.to_string()),
        WhatIfError::Map(e) => bad("--resolution", e.to_string()),
    })?;
    let compute_s = t0.elapsed().as_secs_f64();
    let out_dir = a.out.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let mut outputs = Outputs::new();
    let dir = outputs.dir(
        &out_dir,
        &crate::outputs::label("the report", "-o", &out_dir),
    )?;
    let index = outputs.check(report::workspace::chain_limits_page(
        arm, &w, compute_s, &dir,
    ))?;
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    let headline = report::workspace::chain_limits_headline(&w);
    if json {
        let doc = serde_json::json!({
            "arm": arm.name,
            "what_if": &w,
            "figures": headline
                .iter()
                .map(|(k, v)| serde_json::json!({"quantity": k, "value": v}))
                .collect::<Vec<_>>(),
            "report": index,
            "written": crate::outputs::written_json(&written),
        });
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for (k, v) in &headline {
        writeln!(out, "{k}: {v}")?;
    }
    writeln!(out, "computed in {compute_s:.2} s")?;
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
