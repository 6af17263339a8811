//! `pioneer-arm simulate program.csv`: sample a program, check its constraints, chart it
//! (the Pioneer's programs and a chain arm's alike).

use std::io::Write;

use program::{ProgramArm, Simulation};

use crate::Outcome;
use crate::args::SimulateArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

/// The chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);
pub(crate) fn run<A: ProgramArm>(
    arm: &A,
    a: &SimulateArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    program::check_rate(a.rate).map_err(|e| CliError::BadArgument {
        flag: "--rate",
        reason: e.to_string(),
    })?;
    let program = super::read_program(&a.program, arm)?;
    if let Some(other) = program.written_for_other(arm) {
        eprintln!(
            "warning: {} was {other}; simulating it as it is",
            a.program.display()
        );
    }
    let sim = Simulation::run(&program, arm, a.rate);
    let (rate_hz, trace) = (sim.rate_hz, &sim.trace);
    let name = super::stem(&a.program, "program");
    let dir = crate::outputs::side_dir(a.out.as_deref(), None, &name, &a.program)?;
    let title = program.meta("task").unwrap_or(&name).to_string();
    // The charts land together, or not at all.
    let mut outputs = Outputs::new();
    let staged = outputs.dir(&dir, &crate::outputs::label("the charts", "--out", &dir))?;
    let mut files = Vec::new();
    for (file, chart) in report::arm_simulation_charts(arm, &program, trace, &title) {
        let drawn = outputs.check(report::render(&chart, &staged.join(file), SIZE))?;
        files.extend(drawn.iter().map(|f| outputs.dest(f)));
    }
    let written = outputs.commit()?;
    let outcome = if sim.holds() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    };
    if json {
        let mut doc = sim.to_json(&program);
        doc["program"] = serde_json::json!(a.program.display().to_string());
        doc["charts"] = files.iter().map(|f| f.display().to_string()).collect();
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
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
    write!(out, "{sim}")?;
    crate::outputs::print_written(out, &written)?;
    Ok(outcome)
}
