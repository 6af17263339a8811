//! `pioneer-arm calibrate --plan N -o PROGRAM.csv`: calibration poses as a program with a
//! dwell at each pose, and the measurement template to fill in.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use calibration::params::Groups;
use calibration::plan::{Criterion, PlanOptions, plan, program, template};
use serde::Serialize;

use crate::Outcome;
use crate::args::CalibrateArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

#[derive(Serialize)]
struct PlanJson<'a> {
    program: &'a Path,
    template: &'a Path,
    written: &'a [PathBuf],
    poses: &'a [[u8; 5]],
    keyframes: usize,
    duration_s: f64,
    clear_candidates: usize,
    candidates: usize,
    log_det_information: f64,
}

fn bad(flag: &'static str, reason: String) -> CliError {
    CliError::BadArgument { flag, reason }
}

/// `<stem>-measurements.csv` beside the program.
fn default_template(program: &Path) -> PathBuf {
    let stem = program
        .file_stem()
        .map_or("calibration".into(), |s| s.to_string_lossy().into_owned());
    program.with_file_name(format!("{stem}-measurements.csv"))
}

pub(crate) fn run(
    arm: &Arm,
    a: &CalibrateArgs,
    poses: usize,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let c = &a.calibration;
    let Some(output) = &a.output else {
        return Err(bad("-o", "--plan needs -o PROGRAM.csv".to_string()));
    };
    if !(1..=1000).contains(&poses) {
        return Err(bad(
            "--plan",
            format!("the number of poses must be 1..1000, got {poses}"),
        ));
    }
    if !(c.candidates >= poses && c.candidates <= 1_000_000) {
        return Err(bad(
            "--candidates",
            format!(
                "must be at least the number of poses ({poses}) and at most 1000000, got {}",
                c.candidates
            ),
        ));
    }
    if !(c.dwell.is_finite() && (0.0..=600.0).contains(&c.dwell)) {
        return Err(bad(
            "--dwell",
            format!("must be 0..600 s, got {:?}", c.dwell),
        ));
    }
    if !(c.clearance.is_finite() && (0.0..=0.4).contains(&c.clearance)) {
        return Err(bad(
            "--clearance",
            format!("must be 0..0.4 m, got {:?}", c.clearance),
        ));
    }
    let obstacles = super::workspace::obstacles(c.scene.as_deref(), c.deck.as_deref(), false)?;
    let template_path = c
        .template
        .clone()
        .unwrap_or_else(|| default_template(output));
    if template_path == *output {
        return Err(bad(
            "--template",
            "the template must not overwrite the program".to_string(),
        ));
    }
    let opts = PlanOptions {
        poses,
        candidates: c.candidates,
        seed: c.seed,
        // Planned for every parameter, so that the same poses serve any --fit.
        groups: Groups {
            geometry: true,
            frame: true,
        },
        clearance_m: c.clearance,
        obstacles,
        dwell_s: c.dwell,
        criterion: Criterion::A,
    };
    let planned = plan(arm, &opts)?;
    let source = format!("{poses} -o {}", output.display());
    let prog = program(arm, &planned, c.dwell, &source);
    let faults = prog.validate(arm);
    if !faults.is_empty() {
        return Err(CliError::Program(program::ProgramError::Invalid {
            file: output.display().to_string(),
            faults,
        }));
    }
    let csv = prog.to_csv();
    let tmpl = template(&planned, &source);
    // The program and its template land together, or not at all.
    let mut outputs = Outputs::new();
    outputs.text(output, &csv)?;
    outputs.text(&template_path, &tmpl)?;
    let written = outputs.commit()?;
    if json {
        let doc = PlanJson {
            program: output,
            template: &template_path,
            written: &written,
            poses: &planned.poses,
            keyframes: prog.keyframes.len(),
            duration_s: prog.duration_s(),
            clear_candidates: planned.clear_candidates,
            candidates: c.candidates,
            log_det_information: planned.log_det,
        };
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "program: {} ({} poses, {} keyframes, {:.1} s with a {:.1} s dwell at each pose)",
            output.display(),
            planned.poses.len(),
            prog.keyframes.len(),
            prog.duration_s(),
            c.dwell
        )?;
        writeln!(
            out,
            "template: {} (fill in x,y,z [m] at each pose, then: calibrate --fit {} -o FITTED.toml)",
            template_path.display(),
            template_path.display()
        )?;
        writeln!(
            out,
            "poses: A-optimal for all 23 parameters, from {} clear of {} random candidates (seed {})",
            planned.clear_candidates, c.candidates, c.seed
        )?;
        crate::outputs::print_written(out, &written)?;
    }
    Ok(Outcome::Success)
}
