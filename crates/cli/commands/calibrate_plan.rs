//! `pioneer-arm calibrate --plan N -o PROGRAM.csv`: calibration poses as a program with a
//! dwell at each pose, and the measurement template to fill in.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use calibration::params::Groups;
use calibration::plan::{Criterion, OptionsError, PlanOptions, plan, program, template};
use serde::Serialize;

use crate::Outcome;
use crate::args::{CalibrateArgs, CalibrationArgs};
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
    let stem = super::stem(program, "calibration");
    program.with_file_name(format!("{stem}-measurements.csv"))
}

/// Refuses plan options out of their bounds, naming the flag.
pub(crate) fn check_options(opts: &PlanOptions) -> Result<(), CliError> {
    opts.check().map_err(|e| {
        let flag = match e {
            OptionsError::Poses(_) => "--plan",
            OptionsError::Candidates { .. } => "--candidates",
            OptionsError::Dwell(_) => "--dwell",
            OptionsError::Clearance(_) => "--clearance",
        };
        bad(flag, e.to_string())
    })
}

/// Where the measurement template goes (`--template`, or beside the program); refused
/// when it is the program.
pub(crate) fn template_path(c: &CalibrationArgs, output: &Path) -> Result<PathBuf, CliError> {
    let template_path = c.template.clone().map_or_else(
        || default_template(output),
        |t| crate::outputs::as_written(&t),
    );
    if template_path == *output {
        return Err(bad(
            "--template",
            "the template must not overwrite the program".to_string(),
        ));
    }
    Ok(template_path)
}

/// The lines naming a plan's program and template.
pub(crate) fn print_files(
    out: &mut dyn Write,
    program: &Path,
    template: &Path,
    poses: usize,
    keyframes: usize,
    duration_s: f64,
    dwell_s: f64,
) -> std::io::Result<()> {
    writeln!(
        out,
        "program: {} ({poses} poses, {keyframes} keyframes, {duration_s:.1} s with a \
         {dwell_s:.1} s dwell at each pose)",
        program.display(),
    )?;
    writeln!(
        out,
        "template: {} (fill in x,y,z [m] at each pose, then: calibrate --fit {} -o FITTED.toml)",
        template.display(),
        template.display()
    )
}

pub(crate) fn run(
    arm: &Arm,
    a: &CalibrateArgs,
    poses: usize,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let c = &a.calibration;
    let written = a.output.as_deref().map(crate::outputs::as_written);
    let Some(output) = &written else {
        return Err(bad("-o", "--plan needs -o PROGRAM.csv".to_string()));
    };
    let mut opts = PlanOptions {
        poses,
        candidates: c.candidates,
        seed: c.seed,
        // Planned for every parameter, so that the same poses serve any --fit.
        groups: Groups {
            geometry: true,
            frame: true,
        },
        clearance_m: c.clearance,
        dwell_s: c.dwell,
        criterion: Criterion::A,
        ..PlanOptions::default()
    };
    check_options(&opts)?;
    crate::work::check(
        "--candidates",
        &format!("the plan of {poses} poses from {} candidates", c.candidates),
        opts.work_estimate_s(),
        c.no_work_limit,
        "give fewer --candidates or fewer poses",
    )?;
    opts.obstacles =
        super::workspace::scene(c.scene.as_deref(), c.deck.as_deref(), false)?.obstacles;
    let template_path = template_path(c, output)?;
    let planned = plan(arm, &opts)?;
    let source = format!("{poses} -o {}", output.display());
    let prog = program(arm, &planned, c.dwell, &source);
    // The program and its template land together, or not at all.
    let mut outputs = Outputs::new();
    outputs.program(
        &prog,
        output,
        &crate::outputs::label("the program", "-o", output),
        arm,
    )?;
    outputs.text(
        &template_path,
        &crate::outputs::label("the measurements template", "--template", &template_path),
        &template(&planned, &source),
    )?;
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
        super::print_json(out, &doc)?;
    } else {
        print_files(
            out,
            output,
            &template_path,
            planned.poses.len(),
            prog.keyframes.len(),
            prog.duration_s(),
            c.dwell,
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
