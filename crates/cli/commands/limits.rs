//! `pioneer-arm limits --set JOINT.BOUND=VALUE …`: what changed limits would do.

use std::io::Write;
use std::path::PathBuf;

use arm::Arm;
use planning::limits::{LimitChange, LimitParseError, Tuning, TuningError, with_limits};
use planning::workspace::job_changes;

use crate::Outcome;
use crate::args::LimitsArgs;
use crate::commands::workspace::{map_error, map_spec};
use crate::error::CliError;

/// The cell size of the what-if maps when `--resolution` is not given: `limits` makes up
/// to three passes over the grid (before, after, the curves), so a coarser grid than
/// the report's.
pub(crate) const DEFAULT_RESOLUTION: &str = "10mm";
/// Where the page goes when `-o` is not given.
const DEFAULT_OUT: &str = "reports/limits";
use crate::outputs::Outputs;
use crate::table::{Table, f};

/// The changed limit of one `--set`.
pub(crate) fn parse_change(arm: &Arm, text: &str, deg: bool) -> Result<LimitChange, CliError> {
    LimitChange::parse(arm, text, deg).map_err(|e| CliError::BadArgument {
        flag: "--set",
        reason: match e {
            LimitParseError::NotWholeTick(_) => format!("{e} (use --deg for degrees)"),
            e => e.to_string(),
        },
    })
}

/// Which task points stop (or start) being reachable: a weld job's seam points by the
/// weld solver, a pick-and-place task's points with the gripper vertical.
fn check_tasks(
    before: &Arm,
    after: &Arm,
    a: &LimitsArgs,
    obstacles: &planning::workspace::Obstacles,
) -> Result<Vec<String>, CliError> {
    let mut out = Vec::new();
    for path in &a.check {
        let text = super::read_input(path)?;
        let file = path.display().to_string();
        let changes = job_changes(before, after, &text, &file, obstacles)?;
        out.extend(changes.iter().map(|c| format!("{file}: {c}")));
    }
    Ok(out)
}

pub(crate) fn run(
    arm: &Arm,
    a: &LimitsArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if a.heights.is_some() {
        return Err(CliError::BadArgument {
            flag: "--heights",
            reason: "the Pioneer's limits compare the whole map (a chain arm's take \
                     heights for its top views)"
                .to_string(),
        });
    }
    if a.safe {
        return super::limits_safe::run(arm, a, json, out);
    }
    // Up to three passes over the grid: unless asked, a coarser grid than the report's.
    let spec = map_spec(arm, &a.map, DEFAULT_RESOLUTION)?;
    let changes: Vec<LimitChange> = a
        .set
        .iter()
        .map(|t| parse_change(arm, t, a.deg))
        .collect::<Result<_, _>>()?;
    let with_curves = a.curves || a.sensitivity_step > 0;
    // The changes are refused before any work.
    let after_arm = with_limits(arm, &changes).map_err(|e| CliError::BadArgument {
        flag: "--set",
        reason: e.to_string(),
    })?;
    if !json {
        for c in &changes {
            writeln!(out, "changed: {}", c.describe(arm))?;
        }
    }
    let passes = 1 + usize::from(!changes.is_empty()) + usize::from(with_curves);
    let bar = crate::progress::cells(
        &format!("limits ×{passes}"),
        Tuning::cell_count(arm, &spec, !changes.is_empty(), with_curves),
    );
    bar.set_prefix(crate::work::short(
        spec.work_estimate(arm).seconds * passes as f64,
    ));
    let tuning = Tuning::run(arm, &spec, &changes, with_curves, &|| bar.inc(1));
    match &tuning {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => bar.finish_and_clear(),
    }
    let tuning = tuning.map_err(|e| match e {
        TuningError::Map(e) => map_error(e),
        TuningError::Limits(e) => CliError::BadArgument {
            flag: "--set",
            reason: e.to_string(),
        },
    })?;
    let job_lines = check_tasks(arm, &after_arm, a, &spec.obstacles)?;
    // The figures and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let out_dir = a.out.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let dir = outputs.dir(
        &out_dir,
        &crate::outputs::label("the report", "-o", &out_dir),
    )?;
    let checked: Vec<String> = a.check.iter().map(|p| p.display().to_string()).collect();
    let limits = report::limits::Limits {
        arm,
        tuning: &tuning,
        sensitivity_step: a.sensitivity_step,
        show_curves: a.curves,
        checked: &checked,
        task_lines: &job_lines,
    };
    let index = outputs.check(report::limits::page(&limits, &dir))?;
    let sens = limits.sensitivity();
    let mut rows = Table::new([
        "limit (changed)",
        "relaxed by [ticks]",
        "volume gained [cm³/tick]",
    ]);
    for s in &sens {
        rows.row([
            limits.row_words(s),
            s.ticks.to_string(),
            f(s.volume_per_tick_m3 * 1e6, 2),
        ]);
    }
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    if json {
        let mut doc = limits.to_json();
        doc["report"] = serde_json::json!(index.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for line in limits.summary_lines() {
        writeln!(out, "{line}")?;
    }
    if !sens.is_empty() {
        writeln!(
            out,
            "\nsensitivity (each limit relaxed alone from the changed limits, read off its curve):"
        )?;
        write!(out, "{}", rows.render())?;
    }
    if !a.check.is_empty() {
        writeln!(out)?;
        if job_lines.is_empty() {
            writeln!(out, "task points: none changes reachability")?;
        }
        for l in &job_lines {
            writeln!(out, "{l}")?;
        }
    }
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
