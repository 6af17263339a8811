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

/// The surroundings of `--scene FILE` and `--deck` (read as `workspace` reads them): each
/// scene box by its `name` (`box 1`, `box 2`, … in file order where it has none), the deck
/// `deck`.
pub(crate) fn environment(
    scene: Option<&Path>,
    deck: Option<&str>,
) -> Result<Environment, CliError> {
    let (obstacles, names) = super::workspace::named_obstacles(scene, deck, false)?;
    let fixed = obstacles
        .boxes
        .iter()
        .zip(names)
        .map(|(b, name)| Fixed {
            name,
            shape: Shape::aabb(b.min, b.max),
        })
        .collect();
    Ok(Environment {
        mounting_plane: obstacles.mounting_plane,
        fixed,
    })
}

/// One row of the move table: consecutive moves with the same label (one straight line,
/// one transfer's waypoints) together.
struct MoveRow {
    label: String,
    /// The least clearance the margin applies to at the commanded states, and that pair.
    margin: (f64, String),
    /// The proven bound on it over the whole move.
    bound: f64,
    /// Per object (`None` while it is carried).
    objects: Vec<Option<f64>>,
}

fn move_rows(s: &Summary) -> Vec<MoveRow> {
    let mut rows: Vec<MoveRow> = Vec::new();
    for m in &s.moves {
        let margin = (
            m.margin_clearance_m,
            format!("{} – {}", m.margin_pair.0, m.margin_pair.1),
        );
        match rows.last_mut() {
            Some(r) if r.label == m.label => {
                if margin.0 < r.margin.0 {
                    r.margin = margin;
                }
                r.bound = r.bound.min(m.margin_bound_m);
                for (a, b) in r.objects.iter_mut().zip(&m.objects_m) {
                    *a = match (*a, *b) {
                        (Some(x), Some(y)) => Some(x.min(y)),
                        (x, y) => x.or(y),
                    };
                }
            }
            _ => rows.push(MoveRow {
                label: m.label.clone(),
                margin,
                bound: m.margin_bound_m,
                objects: m.objects_m.clone(),
            }),
        }
    }
    rows
}

/// A distance in millimetres for a table, "-" when nothing was within reach.
fn mm(d: f64) -> String {
    if d.is_finite() {
        f(d * 1e3, 1)
    } else {
        "-".to_string()
    }
}

/// A distance for JSON: `null` when nothing was within reach.
fn json_m(d: f64) -> serde_json::Value {
    if d.is_finite() {
        serde_json::json!(d)
    } else {
        serde_json::Value::Null
    }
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
        "clearance_margin_m": s.clearance_margin_m,
        "least_margin_clearance_m": json_m(s.least_margin_clearance_m),
        "least_margin_bound_m": json_m(s.least_margin_bound_m),
        "meets_margin": s.least_margin_bound_m >= s.clearance_margin_m,
        "moves": s.moves.iter().map(|m| serde_json::json!({
            "label": m.label,
            "margin_clearance_m": json_m(m.margin_clearance_m),
            "margin_nearest_body": m.margin_pair.0,
            "margin_nearest": m.margin_pair.1,
            "margin_bound_m": json_m(m.margin_bound_m),
            "meets_margin": m.margin_bound_m >= s.clearance_margin_m,
            "clearance_m": json_m(m.clearance_m),
            "nearest_body": m.body,
            "nearest": m.other,
            "objects_m": names.iter().zip(&m.objects_m).map(|(n, d)| ((*n).to_string(), d.map_or(serde_json::Value::Null, json_m))).collect::<serde_json::Map<_, _>>(),
        })).collect::<Vec<_>>(),
        "objects": s.objects.iter().map(|o| serde_json::json!({"object": o.object, "clearance_m": json_m(o.clearance_m), "at": o.at})).collect::<Vec<_>>(),
        "scene": s.scene.iter().map(|b| serde_json::json!({"box": b.name, "clearance_m": json_m(b.clearance_m), "at": b.at})).collect::<Vec<_>>(),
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
        "clearance from scene boxes and other objects: {} mm at the nearest commanded state, at least {} mm between states (margin {} mm; {} configurations measured): clear",
        mm(s.least_margin_clearance_m),
        mm(s.least_margin_bound_m),
        f(s.clearance_margin_m * 1e3, 1),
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
        "between states ≥ [mm]".to_string(),
        "nearest".to_string(),
    ];
    header.extend(task.objects.iter().map(|o| format!("{} [mm]", o.name)));
    let mut t = Table::new(header);
    for r in move_rows(s) {
        let pair = |d: f64, p: String| if d.is_finite() { p } else { "-".to_string() };
        let mut row = vec![
            r.label,
            mm(r.margin.0),
            mm(r.bound),
            pair(r.margin.0, r.margin.1),
        ];
        row.extend(
            r.objects
                .iter()
                .map(|d| d.map_or_else(|| "held".to_string(), mm)),
        );
        t.row(row);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["object", "smallest clearance [mm]", "at"]);
    for o in &s.objects {
        t.row([o.object.clone(), mm(o.clearance_m), o.at.clone()]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    if !s.scene.is_empty() {
        let mut t = Table::new(["scene box", "smallest clearance [mm]", "at"]);
        for b in &s.scene {
            t.row([b.name.clone(), mm(b.clearance_m), b.at.clone()]);
        }
        write!(out, "{}", t.render())?;
        writeln!(out)?;
    }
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
