//! `pioneer-arm pick-place TASK.toml -o program.csv`: plan a pick-and-place task.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use planning::pick_place::{self, Task};

use crate::Outcome;
use crate::args::PickPlaceArgs;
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
    let plan = pick_place::plan(&task, arm, &file_name(&a.task))?;
    let path = output_path(a);
    let mut outputs = Outputs::new();
    outputs.program(&plan.program, &path, arm)?;
    let written = outputs.commit()?;
    let s = &plan.summary;
    if json {
        let doc = serde_json::json!({
            "program": path.display().to_string(),
            "cycle_time_s": s.cycle_time_s,
            "keyframes": s.keyframes,
            "pace": s.pace.iter().map(|(l, t)| serde_json::json!({"limiter": l.to_string(), "time_s": t})).collect::<Vec<_>>(),
            "margins": s.margins.iter().map(|m| serde_json::json!({"servo": m.servo.name(), "ticks": m.ticks, "at": m.at})).collect::<Vec<_>>(),
            "quantisation": s.quantisation.iter().map(|q| serde_json::json!({"object": q.object, "point": q.point, "error_m": q.error_m, "approach_from_vertical_rad": q.approach_from_vertical_rad, "pitch_rad": q.pitch_rad})).collect::<Vec<_>>(),
            "max_line_deviation_m": s.max_line_deviation_m,
            "min_transfer_height_m": s.min_transfer_height_m,
            "written": crate::outputs::written_json(&written),
        });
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
    if let Some((lim, t)) = s.pace.first() {
        writeln!(
            out,
            "pace set by: {lim} for {t:.3} s of {:.3} s",
            s.cycle_time_s
        )?;
    }
    writeln!(
        out,
        "straight descents and lifts: within {:.3} mm; transfers: lowest {:.4} m (clearance {:.4} m)",
        s.max_line_deviation_m * 1e3,
        s.min_transfer_height_m,
        task.clearance_height_m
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
