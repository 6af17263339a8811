//! `pioneer-arm pick-place TASK.toml -o program.csv`: plan a pick-and-place task.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use collision::Environment;
use planning::pick_place::{self, Order, PlanOptions};

use crate::Outcome;
use crate::args::{OrderArg, PickPlaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::{Table, f};

/// The output path: `-o`, or the task file with the extension `.csv`.
pub(crate) fn output_path(a: &PickPlaceArgs) -> PathBuf {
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
    Ok(super::workspace::scene(scene, deck, false)?.environment())
}

/// A distance in millimetres for a table, "-" when nothing was within reach.
fn mm(d: f64) -> String {
    if d.is_finite() {
        f(d * 1e3, 1)
    } else {
        "-".to_string()
    }
}

pub(crate) fn run(
    arm: &Arm,
    a: &PickPlaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let task = super::animate::load_task(&a.task)?;
    let env = environment(a.scene.as_deref(), a.deck.as_deref())?;
    let order = match a.order {
        OrderArg::File => Order::File,
        OrderArg::Auto => Order::Auto,
    };
    let opts = PlanOptions { env, order };
    let mut plan = pick_place::plan_with(&task, arm, &super::file_name(&a.task), &opts)?;
    // The program names the surroundings it was planned among.
    if let Some(scene) = &a.scene {
        plan.program.set_meta("scene", &super::file_name(scene));
    }
    if let Some(deck) = &a.deck {
        plan.program.set_meta("deck", deck);
    }
    let path = crate::outputs::as_written(&output_path(a));
    let mut outputs = Outputs::new();
    outputs.program(
        &plan.program,
        &path,
        &crate::outputs::label("the program", "-o", &path),
        arm,
    )?;
    let written = outputs.commit()?;
    let s = &plan.summary;
    if json {
        let mut doc = s.to_json(&task);
        doc["program"] = serde_json::json!(path.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    // The verdict first; a plan that misses its tolerance is written all the same (exit
    // 0, as `weld` does), and the verdict says so.
    writeln!(out, "{}", s.verdict)?;
    writeln!(
        out,
        "program: {} ({} keyframes)",
        path.display(),
        s.keyframes
    )?;
    writeln!(out, "cycle time: {:.3} s", s.cycle_time_s)?;
    match &s.search {
        Some(search) => writeln!(out, "order: {}: {}", s.order.join(", "), search.describe())?,
        None => writeln!(out, "order: {}", s.order.join(", "))?,
    }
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
    for r in s.move_groups() {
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
