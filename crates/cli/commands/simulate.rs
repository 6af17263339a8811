//! `pioneer-arm simulate program.csv`: sample a program, check its constraints, chart it.

use std::io::Write;
use std::path::Path;

use arm::Arm;
use program::{Checks, Program, Trace};

use crate::Outcome;
use crate::args::SimulateArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

/// The chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);
/// The slowest sampling rate \[Hz\].
const MIN_RATE_HZ: f64 = 0.001;
/// The fastest sampling rate \[Hz\]: the servos step at most once a millisecond.
const MAX_RATE_HZ: f64 = 1000.0;

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || "program".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

pub(crate) fn run(
    arm: &Arm,
    a: &SimulateArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if !(a.rate >= MIN_RATE_HZ && a.rate <= MAX_RATE_HZ) {
        return Err(CliError::BadArgument {
            flag: "--rate",
            reason: format!(
                "the sampling rate must be from {MIN_RATE_HZ} to {MAX_RATE_HZ} Hz (one sample per servo step at most), got {:?}",
                a.rate
            ),
        });
    }
    crate::outputs::note_input(&a.program);
    let program = Program::read(&a.program, arm)?;
    if let Some(h) = program.meta("arm-hash")
        && h != program::arm_hash(arm)
    {
        eprintln!(
            "warning: {} was written for another arm description ({}), simulating it on {:?}",
            a.program.display(),
            program.meta("arm").unwrap_or("unnamed"),
            arm.name
        );
    }
    let rate_hz = Trace::rate_for(&program, a.rate);
    let trace = Trace::sample(&program, arm, a.rate);
    let checks = Checks::measure(&program, &trace);
    let name = stem(&a.program);
    let dir = crate::outputs::side_dir(a.out.as_deref(), None, &name);
    let title = program.meta("task").unwrap_or(&name).to_string();
    // The charts land together, or not at all.
    let mut outputs = Outputs::new();
    let staged = outputs.dir(&dir)?;
    let mut files = Vec::new();
    for (file, chart) in [
        ("inputs", report::inputs_chart(&program, &title)),
        (
            "path-side",
            report::side_view_chart(&trace, &program, &title),
        ),
        ("path-top", report::top_view_chart(&trace, &program, &title)),
    ] {
        let drawn = outputs.check(report::render(&chart, &staged.join(file), SIZE))?;
        files.extend(drawn.iter().map(|f| outputs.dest(f)));
    }
    let written = outputs.commit()?;
    let tolerance: Option<f64> = program
        .meta("line-tolerance-m")
        .and_then(|v| v.parse().ok());
    let worst = checks.worst_line();
    let line_ok = match (worst, tolerance) {
        (Some(w), Some(t)) => w.max_deviation_m <= t,
        _ => true,
    };
    let violations: Vec<_> = checks.clearance_violations().collect();
    let outcome = if line_ok && violations.is_empty() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    };
    if json {
        let doc = serde_json::json!({
            "program": a.program.display().to_string(),
            "duration_s": program.duration_s(),
            "samples": trace.samples.len(),
            "rate_hz": rate_hz,
            "path_length_m": trace.path_length_m(),
            "lines": checks.lines.iter().map(|l| serde_json::json!({"label": l.label, "from_keyframe": l.from_keyframe, "to_keyframe": l.to_keyframe, "max_deviation_m": l.max_deviation_m})).collect::<Vec<_>>(),
            "line_tolerance_m": tolerance,
            "above": checks.above.iter().map(|c| serde_json::json!({"label": c.label, "keyframe": c.keyframe, "required_m": c.required_m, "lowest_m": c.lowest_m, "violated": c.violated()})).collect::<Vec<_>>(),
            "charts": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
            "written": crate::outputs::written_json(&written),
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(outcome);
    }
    writeln!(
        out,
        "{}: {} keyframes, {:.3} s, sampled at {} Hz ({} samples)",
        a.program.display(),
        program.keyframes.len(),
        program.duration_s(),
        // The rate asked for as it was given; a lowered one to four decimals.
        if rate_hz < a.rate {
            format!("{rate_hz:.4}")
        } else {
            a.rate.to_string()
        },
        trace.samples.len()
    )?;
    if rate_hz < a.rate {
        writeln!(
            out,
            "note: sampled at {rate_hz:.4} Hz instead of {} Hz, to stay within {} samples",
            a.rate,
            program::MAX_GRID_SAMPLES
        )?;
    }
    writeln!(out, "tool path length: {:.4} m", trace.path_length_m())?;
    match worst {
        Some(w) => writeln!(
            out,
            "straight moves: {} runs, largest deviation {:.3} mm ({}){}",
            checks.lines.len(),
            w.max_deviation_m * 1e3,
            w.label,
            match tolerance {
                Some(t) if w.max_deviation_m > t =>
                    format!(" — over the {:.3} mm tolerance", t * 1e3),
                Some(t) => format!(", within the {:.3} mm tolerance", t * 1e3),
                None => String::new(),
            }
        )?,
        None => writeln!(out, "straight moves: none asked for")?,
    }
    if checks.above.is_empty() {
        writeln!(out, "clearance: no moves ask for it")?;
    } else if violations.is_empty() {
        let low = checks
            .above
            .iter()
            .map(|c| c.lowest_m - c.required_m)
            .fold(f64::INFINITY, f64::min);
        writeln!(
            out,
            "clearance: {} moves, all above their height (smallest margin {:.3} mm)",
            checks.above.len(),
            low * 1e3
        )?;
    } else {
        for v in &violations {
            writeln!(
                out,
                "clearance violated: {} dips to {:.4} m, below {:.4} m",
                v.label, v.lowest_m, v.required_m
            )?;
        }
    }
    crate::outputs::print_written(out, &written)?;
    Ok(outcome)
}
