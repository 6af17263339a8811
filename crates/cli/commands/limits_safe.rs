//! `pioneer-arm limits --safe --scene FILE [--keep PROGRAM|TASK|JOB …] -o SAFE.toml`: the
//! safe limits among a scene, proved, and the description that holds them.

use std::io::Write;
use std::path::Path;

use arm::Arm;
use planning::limits::{Keep, Objective, SafeError, SafeSpec, safe_limits};

use crate::Outcome;
use crate::args::LimitsArgs;
use crate::commands::workspace::{map_error, map_spec, scene};
use crate::error::CliError;
use crate::outputs::Outputs;

/// The what-if grid of the search when `--resolution` is not given: it makes one curves
/// pass per cut.
const SAFE_RESOLUTION: &str = "20mm";

/// A kept file's keyframes, and the widest object a kept task carries \[m\].
fn keep_of(arm: &Arm, path: &Path) -> Result<(Keep, Option<f64>), CliError> {
    let name = path.display().to_string();
    let is_program = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let (program, carried) = if is_program {
        (super::read_program(path, arm)?, None)
    } else {
        let text = super::read_input(path)?;
        if planning::weld::is_weld_job(&text) {
            let job = planning::weld::WeldJob::from_toml_str(&text, &name)?;
            let plan = planning::weld::plan::plan(
                arm,
                &job,
                &planning::weld::plan::WeldOptions::default(),
                &name,
            )?;
            (plan.program, None)
        } else {
            let task = planning::pick_place::Task::from_toml_str(&text, &name)?;
            let widest = task.objects.iter().map(|o| o.width_m).fold(0.0, f64::max);
            let plan = planning::pick_place::plan(&task, arm, &name)?;
            (plan.program, (widest > 0.0).then_some(widest))
        }
    };
    let keyframes = program
        .keyframes
        .iter()
        .enumerate()
        .map(|(i, k)| {
            let label = if k.label.is_empty() {
                format!("{}", i + 1)
            } else {
                format!("{} ({})", i + 1, k.label)
            };
            (label, k.ticks)
        })
        .collect();
    Ok((Keep { name, keyframes }, carried))
}

pub(crate) fn run(
    arm: &Arm,
    a: &LimitsArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let Some(dest) = a.out.clone() else {
        return Err(CliError::BadArgument {
            flag: "-o",
            reason: "--safe writes a description: name it, e.g. -o safe.toml".to_string(),
        });
    };
    if !a.check.is_empty() || a.curves {
        return Err(CliError::BadArgument {
            flag: if a.curves { "--curves" } else { "--check" },
            reason: "does not apply to --safe (--keep names what the safe limits must keep)"
                .to_string(),
        });
    }
    // The search starts from the limits as changed by --set, if any.
    let changes: Vec<planning::limits::LimitChange> = a
        .set
        .iter()
        .map(|t| super::limits::parse_change(arm, t, a.deg))
        .collect::<Result<_, _>>()?;
    let start =
        planning::limits::with_limits(arm, &changes).map_err(|e| CliError::BadArgument {
            flag: "--set",
            reason: e.to_string(),
        })?;
    let arm = &start;
    if !(a.margin.is_finite() && (0.0..=100.0).contains(&a.margin)) {
        return Err(CliError::BadArgument {
            flag: "--margin",
            reason: format!("must be a distance from 0 to 100 mm, got {}", a.margin),
        });
    }
    let spec = map_spec(arm, &a.map, SAFE_RESOLUTION)?;
    // The what-if maps measure the arm's own reach: the scene is what the limits avoid.
    let spec = planning::workspace::MapSpec {
        obstacles: planning::workspace::Obstacles {
            mounting_plane: spec.obstacles.mounting_plane,
            boxes: Vec::new(),
        },
        ..spec
    };
    let env = scene(a.map.scene.as_deref(), a.map.deck.as_deref(), false)?.environment();
    let mut keeps = Vec::new();
    let mut carried: Option<f64> = None;
    for path in &a.keep {
        let (k, c) = keep_of(arm, path)?;
        keeps.push(k);
        carried = match (carried, c) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        };
    }
    let safe_spec = SafeSpec {
        scene: env,
        carried_m: carried,
        margin_m: a.margin * 1e-3,
        budget: a.proof_budget.max(1),
        objective: match a.objective {
            crate::args::SafeObjective::Volume => Objective::Volume,
            crate::args::SafeObjective::Weighted => Objective::Weighted,
        },
    };
    // The outputs are checked before the search: an unwritable path fails at once.
    let mut outputs = Outputs::new();
    let label = crate::outputs::label("the safe description", "-o", &dest);
    outputs.check_file(&dest, &label)?;
    let dir = outputs.dir(
        &a.report,
        &crate::outputs::label("the report", "--report", &a.report),
    )?;
    let bar = crate::progress::counter("safe limits", "cells mapped");
    let found = safe_limits(arm, &spec, &safe_spec, &keeps, &|| bar.inc(1), &|what| {
        bar.set_message(what)
    });
    crate::progress::finish(&bar);
    let safe = match found {
        Ok(s) => s,
        Err(SafeError::Map(e)) => return Err(map_error(e)),
        Err(e) => {
            if json {
                super::print_json(
                    out,
                    &serde_json::json!({"safe": null, "error": e.to_string()}),
                )?;
            } else {
                writeln!(out, "no safe limits: {e}; nothing written")?;
            }
            return Ok(Outcome::NoSolution);
        }
    };
    outputs.text(&dest, &label, &safe.to_toml())?;
    let index = outputs.check(report::limits::safe_page(arm, &safe, &dir))?;
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    if json {
        let mut doc = report::limits::safe_json(arm, &safe);
        doc["description"] = serde_json::json!(dest.display().to_string());
        doc["report"] = serde_json::json!(index.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for line in report::limits::safe_lines(arm, &safe) {
        writeln!(out, "{line}")?;
    }
    writeln!(out, "description: {}", dest.display())?;
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
