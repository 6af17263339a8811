//! `pioneer-arm pick-place TASK.toml -o program.csv`: plan a pick-and-place task.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use collision::{Environment, Fixed, Shape};
use planning::pick_place::{self, Order, Plan, PlanOptions, Summary, Task};

use crate::Outcome;
use crate::args::{OrderArg, PickPlaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::{Table, f};

/// The file name of a path, for metadata that must not depend on where it was run.
fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The output path: `-o`, or the task file with the extension `.csv`.
fn output_path(a: &PickPlaceArgs) -> PathBuf {
    a.output
        .clone()
        .unwrap_or_else(|| a.task.with_extension("csv"))
}

/// The surroundings of `--scene FILE` and `--deck` (read as `workspace` reads them): the
/// scene's boxes are named `box 1`, `box 2`, … in file order, the deck `deck`.
pub(crate) fn environment(
    scene: Option<&Path>,
    deck: Option<&str>,
) -> Result<Environment, CliError> {
    let obstacles = super::workspace::obstacles(scene, deck, false)?;
    let n = obstacles.boxes.len();
    let fixed = obstacles
        .boxes
        .iter()
        .enumerate()
        .map(|(i, b)| Fixed {
            name: if deck.is_some() && i + 1 == n {
                "deck".to_string()
            } else {
                format!("box {}", i + 1)
            },
            shape: Shape::aabb(b.min, b.max),
        })
        .collect();
    Ok(Environment {
        mounting_plane: obstacles.mounting_plane,
        fixed,
    })
}

/// Consecutive moves with the same label (one straight line, one transfer's waypoints) as
/// one row: the label, the smallest clearance and what it is to, and per object.
fn move_rows(s: &Summary) -> Vec<(String, f64, String, Vec<Option<f64>>)> {
    let mut rows: Vec<(String, f64, String, Vec<Option<f64>>)> = Vec::new();
    for m in &s.moves {
        let nearest = format!("{} – {}", m.body, m.other);
        match rows.last_mut() {
            Some(r) if r.0 == m.label => {
                if m.clearance_m < r.1 {
                    r.1 = m.clearance_m;
                    r.2 = nearest;
                }
                for (a, b) in r.3.iter_mut().zip(&m.objects_m) {
                    *a = match (*a, *b) {
                        (Some(x), Some(y)) => Some(x.min(y)),
                        (x, y) => x.or(y),
                    };
                }
            }
            _ => rows.push((m.label.clone(), m.clearance_m, nearest, m.objects_m.clone())),
        }
    }
    rows
}

/// The summary as JSON (the keys of `pick-place --json`).
pub(crate) fn summary_json(s: &Summary, task: &Task) -> serde_json::Value {
    let names: Vec<&str> = task.objects.iter().map(|o| o.name.as_str()).collect();
    serde_json::json!({
        "cycle_time_s": s.cycle_time_s,
        "keyframes": s.keyframes,
        "order": s.order,
        "pace": s.pace.iter().map(|(l, t)| serde_json::json!({"limiter": l.to_string(), "time_s": t})).collect::<Vec<_>>(),
        "margins": s.margins.iter().map(|m| serde_json::json!({"servo": m.servo.name(), "ticks": m.ticks, "at": m.at})).collect::<Vec<_>>(),
        "quantisation": s.quantisation.iter().map(|q| serde_json::json!({"object": q.object, "point": q.point, "error_m": q.error_m, "approach_from_vertical_rad": q.approach_from_vertical_rad, "pitch_rad": q.pitch_rad})).collect::<Vec<_>>(),
        "max_line_deviation_m": s.max_line_deviation_m,
        "min_transfer_height_m": s.min_transfer_height_m,
        "approach": s.approach.iter().map(|a| serde_json::json!({"object": a.object, "point": a.point, "height_m": a.height_m, "limited_by": a.limited_by})).collect::<Vec<_>>(),
        "transfers": s.transfers.iter().map(|t| serde_json::json!({"label": t.label, "waypoints": t.waypoints})).collect::<Vec<_>>(),
        "checked_configurations": s.checked_configurations,
        "moves": s.moves.iter().map(|m| serde_json::json!({
            "label": m.label,
            "clearance_m": m.clearance_m,
            "nearest_body": m.body,
            "nearest": m.other,
            "objects_m": names.iter().zip(&m.objects_m).map(|(n, d)| ((*n).to_string(), serde_json::json!(d))).collect::<serde_json::Map<_, _>>(),
        })).collect::<Vec<_>>(),
        "objects": s.objects.iter().map(|o| serde_json::json!({"object": o.object, "clearance_m": o.clearance_m, "at": o.at})).collect::<Vec<_>>(),
    })
}

/// Plans `task` among the scene of `--scene`/`--deck` in the order asked for.
pub(crate) fn plan(
    arm: &Arm,
    task: &Task,
    env: Environment,
    order: Order,
    source: &str,
) -> Result<Plan, CliError> {
    let opts = PlanOptions { env, order };
    Ok(pick_place::plan_with(task, arm, source, &opts)?)
}

pub(crate) fn run(
    arm: &Arm,
    a: &PickPlaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    crate::outputs::note_input(&a.task);
    let text = toml_input::read_text(&a.task).map_err(|source| CliError::ReadInput {
        path: a.task.clone(),
        source,
    })?;
    let task = Task::from_toml_str(&text, &a.task.display().to_string())?;
    let env = environment(a.scene.as_deref(), a.deck.as_deref())?;
    let order = match a.order {
        OrderArg::File => Order::File,
        OrderArg::Auto => Order::Auto,
    };
    let mut plan = plan(arm, &task, env, order, &file_name(&a.task))?;
    // The program names the surroundings it was planned among.
    if let Some(scene) = &a.scene {
        plan.program.set_meta("scene", &file_name(scene));
    }
    if let Some(deck) = &a.deck {
        plan.program.set_meta("deck", deck);
    }
    let path = output_path(a);
    let mut outputs = Outputs::new();
    outputs.program(&plan.program, &path, arm)?;
    let written = outputs.commit()?;
    let s = &plan.summary;
    if json {
        let mut doc = summary_json(s, &task);
        doc["program"] = serde_json::json!(path.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    writeln!(
        out,
        "program: {} ({} keyframes)",
        path.display(),
        s.keyframes
    )?;
    writeln!(out, "cycle time: {:.3} s", s.cycle_time_s)?;
    writeln!(out, "order: {}", s.order.join(", "))?;
    if let Some((lim, t)) = s.pace.first() {
        writeln!(
            out,
            "pace set by: {lim} for {t:.3} s of {:.3} s",
            s.cycle_time_s
        )?;
    }
    writeln!(
        out,
        "straight descents and lifts: within {:.3} mm; transfers: lowest tool height {:.4} m",
        s.max_line_deviation_m * 1e3,
        s.min_transfer_height_m,
    )?;
    let searched: Vec<String> = s
        .transfers
        .iter()
        .filter(|t| t.waypoints > 0)
        .map(|t| format!("{} ({} waypoints)", t.label, t.waypoints))
        .collect();
    writeln!(
        out,
        "transfers: {} straight in joint space, {} around obstacles{}",
        s.transfers.len() - searched.len(),
        searched.len(),
        if searched.is_empty() {
            String::new()
        } else {
            format!(": {}", searched.join("; "))
        }
    )?;
    if let Some(w) = s.worst_quantisation() {
        writeln!(
            out,
            "worst quantisation error at a pick or place point: {:.3} mm ({} {})",
            w.error_m * 1e3,
            w.object,
            w.point
        )?;
    }
    writeln!(
        out,
        "collision check: {} configurations, one tick of the servo that moves most apart: clear",
        s.checked_configurations
    )?;
    writeln!(out)?;
    let mut t = Table::new([
        "object",
        "point",
        "approach from [m]",
        "below the clearance height because",
    ]);
    for h in &s.approach {
        t.row([
            h.object.clone(),
            h.point.to_string(),
            f(h.height_m, 4),
            h.limited_by.clone().unwrap_or_else(|| "-".to_string()),
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut header = vec![
        "move".to_string(),
        "clearance [mm]".to_string(),
        "nearest".to_string(),
    ];
    header.extend(task.objects.iter().map(|o| format!("{} [mm]", o.name)));
    let mut t = Table::new(header);
    for (label, c, nearest, per) in move_rows(s) {
        let mut row = vec![label, f(c * 1e3, 1), nearest];
        row.extend(
            per.iter()
                .map(|d| d.map_or_else(|| "held".to_string(), |d| f(d * 1e3, 1))),
        );
        t.row(row);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["object", "smallest clearance [mm]", "at"]);
    for o in &s.objects {
        t.row([o.object.clone(), f(o.clearance_m * 1e3, 1), o.at.clone()]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["servo", "margin [ticks]", "margin [deg]", "smallest at"]);
    for m in &s.margins {
        let deg = match m.servo.joint() {
            Some(j) => f(
                f64::from(m.ticks) * arm.joints[j.index()].rad_per_tick().to_degrees(),
                1,
            ),
            None => "-".to_string(),
        };
        t.row([
            m.servo.name().to_string(),
            m.ticks.to_string(),
            deg,
            m.at.clone(),
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
