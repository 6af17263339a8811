//! `pioneer-arm limits --set JOINT.BOUND=VALUE …`: what changed limits would do.

use std::io::Write;

use arm::{Arm, Joint};
use planning::pick_place::Task;
use planning::workspace::{
    Bound, LimitChange, PointChange, PointKind, cell_changes, compare, sensitivity, task_changes,
    weld_changes, with_limits,
};

use crate::Outcome;
use crate::args::LimitsArgs;
use crate::commands::workspace::{compute, map_spec};
use crate::error::CliError;

/// The cell size of the what-if maps when `--resolution` is not given: `limits` computes
/// two maps and one per relaxed limit end, so a coarser grid than the report's.
const DEFAULT_RESOLUTION: &str = "10mm";
use crate::outputs::Outputs;
use crate::table::{Table, f};

fn parse_change(arm: &Arm, text: &str, deg: bool) -> Result<LimitChange, CliError> {
    let bad = |reason: String| CliError::BadArgument {
        flag: "--set",
        reason,
    };
    let (lhs, value) = text.split_once('=').ok_or_else(|| {
        bad(format!(
            "{text:?} must read JOINT.min=VALUE or JOINT.max=VALUE"
        ))
    })?;
    let (joint, bound) = lhs
        .trim()
        .split_once('.')
        .ok_or_else(|| bad(format!("{lhs:?} must read JOINT.min or JOINT.max")))?;
    let joint = Joint::ALL
        .into_iter()
        .find(|j| j.servo().name() == joint.trim())
        .ok_or_else(|| {
            bad(format!(
                "unknown joint {joint:?} (base, shoulder, elbow, wrist_roll, wrist_pitch)"
            ))
        })?;
    let bound = match bound.trim() {
        "min" => Bound::Min,
        "max" => Bound::Max,
        other => return Err(bad(format!("unknown bound {other:?} (min or max)"))),
    };
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| bad(format!("{value:?} is not a number")))?;
    if !v.is_finite() {
        return Err(bad(format!("{value:?} is not finite")));
    }
    let tick = if deg {
        arm.joints[joint.index()].tick_exact(v.to_radians()).round()
    } else {
        if v.fract() != 0.0 {
            return Err(bad(format!(
                "{value:?} is not a whole tick (use --deg for degrees)"
            )));
        }
        v
    };
    if !(0.0..=255.0).contains(&tick) {
        return Err(bad(format!("{text:?} gives tick {tick}, outside 0..255")));
    }
    Ok(LimitChange {
        joint,
        bound,
        tick: tick as u8,
    })
}

/// The lines of `changes` to the points of the job in `path`.
fn lines(path: &std::path::Path, changes: &[PointChange]) -> Vec<String> {
    changes
        .iter()
        .map(|c| {
            let p = c.point;
            match (&c.what, c.becomes_reachable) {
                (PointKind::Seam { s_m }, becomes) => format!(
                    "{}: seam point at s = {:.1} mm ({:.3}, {:.3}, {:.3}) m {}",
                    path.display(),
                    s_m * 1e3,
                    p.x,
                    p.y,
                    p.z,
                    if becomes {
                        "becomes reachable"
                    } else {
                        "stops being reachable"
                    }
                ),
                (PointKind::Object { object, point }, false) => format!(
                    "{}: object `{object}` {point} ({:.3}, {:.3}, {:.3}) m stops being reachable",
                    path.display(),
                    p.x,
                    p.y,
                    p.z
                ),
                (PointKind::Object { object, point }, true) => format!(
                    "{}: object `{object}` {point} becomes reachable",
                    path.display()
                ),
            }
        })
        .collect()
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
        crate::outputs::note_input(path);
        let text = toml_input::read_text(path).map_err(|source| CliError::ReadInput {
            path: path.clone(),
            source,
        })?;
        let is_weld = text
            .parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("seam"));
        let changes = if is_weld {
            let job = planning::weld::WeldJob::from_toml_str(&text, &path.display().to_string())?;
            weld_changes(before, after, &job)
        } else {
            let task = Task::from_toml_str(&text, &path.display().to_string())?;
            task_changes(before, after, &task, obstacles)
        };
        out.extend(lines(path, &changes));
    }
    Ok(out)
}

pub(crate) fn run(
    arm: &Arm,
    a: &LimitsArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    // The what-if maps are many: unless asked, a coarser grid than the report's.
    let spec = map_spec(&a.map, DEFAULT_RESOLUTION)?;
    let changes: Vec<LimitChange> = a
        .set
        .iter()
        .map(|t| parse_change(arm, t, a.deg))
        .collect::<Result<_, _>>()?;
    let after_arm = with_limits(arm, &changes).map_err(|e| CliError::BadArgument {
        flag: "--set",
        reason: e.to_string(),
    })?;
    let before = compute(arm, &spec, "current limits")?;
    let after = compute(&after_arm, &spec, "changed limits")?;
    let cmp = compare(&before, &after);
    let (sb, sa) = (before.summary(), after.summary());
    let sens = if a.sensitivity_step > 0 {
        sensitivity(arm, &spec, a.sensitivity_step, &before).map_err(|e| CliError::BadArgument {
            flag: "--sensitivity-step",
            reason: e.to_string(),
        })?
    } else {
        Vec::new()
    };
    let job_lines = check_tasks(arm, &after_arm, a, &spec.obstacles)?;
    let cells = cell_changes(&before, &after);
    // The overlay and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let dir = outputs.dir(&a.out)?;
    let checked: Vec<String> = a.check.iter().map(|p| p.display().to_string()).collect();
    let index = outputs.check(report::limits::page(
        &report::limits::Limits {
            arm,
            changes: &a.set,
            before: &before,
            summaries: (sb, sa),
            comparison: &cmp,
            cells: &cells,
            sensitivity: &sens,
            checked: &checked,
            task_lines: &job_lines,
        },
        &dir,
    ))?;
    let mut rows = Table::new(["limit", "relaxed by [ticks]", "volume gained [cm³/tick]"]);
    for s in &sens {
        rows.row([
            format!("{}.{}", s.joint, s.bound.name()),
            s.ticks.to_string(),
            f(s.volume_per_tick_m3 * 1e6, 2),
        ]);
    }
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    if json {
        let doc = serde_json::json!({
            "changes": a.set,
            "before": {"volume_m3": sb.volume_m3, "mean_index": sb.mean_index, "max_reach_m": sb.max_reach_m},
            "after": {"volume_m3": sa.volume_m3, "mean_index": sa.mean_index, "max_reach_m": sa.max_reach_m},
            "resolution_m": spec.resolution_m,
            "directions": spec.directions,
            "cells_lost": cmp.cells_lost,
            "cells_gained": cmp.cells_gained,
            "cells_narrowed": cmp.cells_narrowed,
            "cells_widened": cmp.cells_widened,
            "volume_lost_m3": cmp.volume_lost_m3,
            "volume_gained_m3": cmp.volume_gained_m3,
            "sensitivity": sens.iter().map(|s| serde_json::json!({"joint": s.joint, "bound": s.bound.name(), "ticks": s.ticks, "volume_per_tick_m3": s.volume_per_tick_m3})).collect::<Vec<_>>(),
            "task_points": job_lines,
            "report": index.display().to_string(),
            "written": crate::outputs::written_json(&written),
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "grid: {}", report::limits::grid_line(&before))?;
    writeln!(
        out,
        "reachable volume: {:.4} → {:.4} m³ ({:+.4} m³)",
        sb.volume_m3, sa.volume_m3, cmp.volume_change_m3
    )?;
    writeln!(
        out,
        "mean reachability index: {:.3} → {:.3} ({:+.3})",
        sb.mean_index, sa.mean_index, cmp.mean_index_change
    )?;
    writeln!(
        out,
        "cells lost: {}, gained: {}; reachable over fewer azimuths: {}, more: {}",
        cmp.cells_lost, cmp.cells_gained, cmp.cells_narrowed, cmp.cells_widened
    )?;
    writeln!(
        out,
        "volume lost: {:.4} m³, gained: {:.4} m³",
        cmp.volume_lost_m3, cmp.volume_gained_m3
    )?;
    if !sens.is_empty() {
        writeln!(out, "\nsensitivity (each limit relaxed alone):")?;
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
