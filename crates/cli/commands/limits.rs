//! `pioneer-arm limits --set JOINT.BOUND=VALUE …`: what changed limits would do.

use std::io::Write;

use arm::{Arm, Joint};
use nalgebra::Vector3;
use planning::pick_place::Task;
use planning::workspace::{Bound, LimitChange, Map, compare, sensitivity, with_limits};
use report::{Category, Heatmap, HtmlReport, HtmlSection, render_heatmap};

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

/// Which seam points of a weld job stop (or start) being reachable (the weld solver's
/// three stages on the planner's first points, 5 mm apart).
fn check_weld(
    before: &Arm,
    after: &Arm,
    path: &std::path::Path,
    text: &str,
) -> Result<Vec<String>, CliError> {
    let job = planning::weld::WeldJob::from_toml_str(text, &path.display().to_string())?;
    let points = planning::weld::plan::seam_points(
        &job,
        planning::weld::plan::WeldOptions::default().initial_spacing_m,
    );
    let settings = planning::weld::solve::SolveSettings {
        stick_out_m: job.stick_out_m,
        cone_rad: job.cone_rad,
        sweep_step_rad: job.sweep_step_rad,
    };
    let reach = |arm: &Arm| -> Vec<bool> {
        planning::weld::solve::solve(arm, &points, &settings)
            .fitted
            .iter()
            .map(Option::is_some)
            .collect()
    };
    let (b, a) = (reach(before), reach(after));
    let mut lines = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let at = format!(
            "{}: seam point at s = {:.1} mm ({:.3}, {:.3}, {:.3}) m",
            path.display(),
            p.s_m * 1e3,
            p.tip.x,
            p.tip.y,
            p.tip.z
        );
        match (b[i], a[i]) {
            (true, false) => lines.push(format!("{at} stops being reachable")),
            (false, true) => lines.push(format!("{at} becomes reachable")),
            _ => {}
        }
    }
    Ok(lines)
}

/// Which task points stop (or start) being reachable with the gripper vertical.
fn check_tasks(before: &Arm, after: &Arm, a: &LimitsArgs) -> Result<Vec<String>, CliError> {
    let mut lines = Vec::new();
    for path in &a.check {
        crate::outputs::note_input(path);
        let text = toml_input::read_text(path).map_err(|source| CliError::ReadInput {
            path: path.clone(),
            source,
        })?;
        let is_weld = text
            .parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("seam"));
        if is_weld {
            lines.extend(check_weld(before, after, path, &text)?);
            continue;
        }
        let task = Task::from_toml_str(&text, &path.display().to_string())?;
        let z_t = task.clearance_height_m + task.motion.line_tolerance_m;
        for o in &task.objects {
            for (what, p) in [
                ("pick", o.pick),
                ("place", o.place),
                ("above pick", [o.pick[0], o.pick[1], z_t]),
                ("above place", [o.place[0], o.place[1], z_t]),
            ] {
                let v = Vector3::from(p);
                let ok = |arm: &Arm| arm.ik_pitch(&v, 0.0).valid().next().is_some();
                match (ok(before), ok(after)) {
                    (true, false) => lines.push(format!(
                        "{}: object `{}` {what} ({:.3}, {:.3}, {:.3}) m stops being reachable",
                        path.display(),
                        o.name,
                        p[0],
                        p[1],
                        p[2]
                    )),
                    (false, true) => lines.push(format!(
                        "{}: object `{}` {what} becomes reachable",
                        path.display(),
                        o.name
                    )),
                    _ => {}
                }
            }
        }
    }
    Ok(lines)
}

/// The overlay's categories: the value of a cell, its legend text and colour.
const LOST: (f64, (u8, u8, u8)) = (-1.0, (178, 24, 43));
const KEPT: (f64, (u8, u8, u8)) = (0.0, (190, 190, 190));
const GAINED: (f64, (u8, u8, u8)) = (1.0, (33, 102, 172));

/// The cells of the arm's plane that a limit change loses, keeps and gains, as three
/// categories (unreachable before and after: blank), with the base and the mounting
/// plane; the legend counts the cells of each.
fn overlay(arm: &Arm, before: &Map, after: &Map) -> Heatmap {
    let values: Vec<Option<f64>> = before
        .cells
        .iter()
        .zip(&after.cells)
        .map(|(b, a)| match (b.reachable(), a.reachable()) {
            (true, true) => Some(KEPT.0),
            (true, false) => Some(LOST.0),
            (false, true) => Some(GAINED.0),
            (false, false) => None,
        })
        .collect();
    let count = |v: f64| values.iter().filter(|c| **c == Some(v)).count();
    let category = |(value, color): (f64, (u8, u8, u8)), what: &str| Category {
        value,
        name: format!("{what} ({} cells)", count(value)),
        color,
    };
    let res = before.spec.resolution_m;
    let r = (
        before.r0_m - res / 2.0,
        before.r0_m + (before.nr as f64 - 0.5) * res,
    );
    Heatmap {
        title: "limit change: cells lost, kept and gained (side view)".to_string(),
        x_label: report::workspace::R_LABEL.to_string(),
        y_label: "z: height above the mounting plane [m]".to_string(),
        x0: before.r0_m,
        dx: res,
        nx: before.nr,
        y0: before.z0_m,
        dy: res,
        ny: before.nz,
        categories: vec![
            category(LOST, "lost"),
            category(KEPT, "kept"),
            category(GAINED, "gained"),
        ],
        values,
        value_label: "reachable cells".to_string(),
        equal_aspect: true,
        overlays: report::workspace::side_overlays(arm, before.spec.obstacles.mounting_plane, r),
        ..Heatmap::default()
    }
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
    let job_lines = check_tasks(arm, &after_arm, a)?;
    // The overlay and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let dir = outputs.dir(&a.out)?;
    let [png, _] = outputs.check(render_heatmap(
        &overlay(arm, &before, &after),
        &dir.join("limits-overlay"),
        (900, 800),
    ))?;
    let mut rows = Table::new(["limit", "relaxed by [ticks]", "volume gained [cm³/tick]"]);
    for s in &sens {
        rows.row([
            format!("{}.{}", s.joint, s.bound.name()),
            s.ticks.to_string(),
            f(s.volume_per_tick_m3 * 1e6, 2),
        ]);
    }
    let page = HtmlReport {
        title: format!("Joint-limit change for {}", arm.name),
        intro: format!(
            "Changed: {}",
            if a.set.is_empty() {
                "nothing".to_string()
            } else {
                a.set.join(", ")
            }
        ),
        headline: vec![
            (
                "volume before / after".to_string(),
                format!("{:.4} / {:.4} m³", sb.volume_m3, sa.volume_m3),
            ),
            (
                "mean index before / after".to_string(),
                format!("{:.3} / {:.3}", sb.mean_index, sa.mean_index),
            ),
            (
                "cells lost / gained".to_string(),
                format!("{} / {}", cmp.cells_lost, cmp.cells_gained),
            ),
            (
                "cells reachable over fewer / more azimuths".to_string(),
                format!("{} / {}", cmp.cells_narrowed, cmp.cells_widened),
            ),
            (
                "volume lost / gained".to_string(),
                format!("{:.4} / {:.4} m³", cmp.volume_lost_m3, cmp.volume_gained_m3),
            ),
            ("grid".to_string(), grid_line(&spec)),
        ]
        .into_iter()
        .chain(sens.iter().map(|s| {
            (
                format!(
                    "volume gained per tick, {}.{} relaxed by {} ticks alone",
                    s.joint,
                    s.bound.name(),
                    s.ticks
                ),
                format!("{} cm³/tick", f(s.volume_per_tick_m3 * 1e6, 2)),
            )
        }))
        .collect(),
        sections: vec![
            HtmlSection {
                heading: "Before and after".to_string(),
                text: "Cells in the arm's plane (r, z) that the change loses (red), keeps (grey) and gains (blue); blank cells are unreachable before and after. The arm's base and the mounting plane are drawn for reference.".to_string(),
                images: vec![
                    png.file_name()
                        .map(std::path::PathBuf::from)
                        .unwrap_or_default(),
                ],
                links: Vec::new(),
                ..Default::default()
            },
            HtmlSection {
                heading: "Task checks".to_string(),
                text: if a.check.is_empty() {
                    "No task was checked (--check TASK.toml names one).".to_string()
                } else if job_lines.is_empty() {
                    format!(
                        "Checked {}: no task point changes reachability.",
                        a.check
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                } else {
                    job_lines.join("\n\n")
                },
                images: Vec::new(),
                links: Vec::new(),
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    let index = outputs.check(report::write_index(&page, &dir))?;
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
    writeln!(out, "grid: {}", grid_line(&spec))?;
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

/// "10 mm cells, 500 directions": the grid as computed, without needless decimals.
fn grid_line(spec: &planning::workspace::MapSpec) -> String {
    let mm = format!("{:.2}", spec.resolution_m * 1e3);
    let mm = mm.trim_end_matches('0').trim_end_matches('.');
    format!("{mm} mm cells, {} directions", spec.directions)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;
    use planning::workspace::{Cell, MapSpec};

    fn map(reachable: &[bool]) -> Map {
        Map {
            spec: MapSpec::default_for_report(),
            r0_m: 0.0,
            z0_m: 0.0,
            nr: reachable.len(),
            nz: 1,
            cells: reachable
                .iter()
                .map(|&r| Cell {
                    pitch_range: r.then_some((0.0, 0.0)),
                    ..Cell::default()
                })
                .collect(),
            yaw_limits: (-1.0, 1.0),
            evaluations: 0,
            behind: false,
        }
    }

    /// "kept" was white on white: the overlay of an unchanged map was blank.
    #[test]
    fn the_overlay_draws_lost_kept_and_gained_as_three_visible_categories() {
        let before = map(&[true, true, false, true, false]);
        let after = map(&[true, false, true, true, false]);
        let h = overlay(&Arm::nominal(), &before, &after);
        assert_eq!(
            h.values,
            [Some(0.0), Some(-1.0), Some(1.0), Some(0.0), None]
        );
        let names: Vec<&str> = h.categories.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["lost (1 cells)", "kept (2 cells)", "gained (1 cells)"]
        );
        // Distinct colours, none of them the white of the background.
        for (i, c) in h.categories.iter().enumerate() {
            assert_ne!(c.color, (255, 255, 255), "{}", c.name);
            for d in &h.categories[i + 1..] {
                assert_ne!(c.color, d.color);
            }
        }
    }
}
