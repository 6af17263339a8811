//! `pioneer-arm --arm ARM.toml calibrate --fit MEASUREMENTS.csv -o FITTED.toml` for a
//! chain arm: its zero offsets (and with --geometry its link lengths, with --frame the
//! measurement frame) fitted to measured poses, every servo direction checked; the
//! summary (or `--json`), the fitted description and a page with the residuals.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use arm::chain::{CHAIN_JOINTS, ChainArm};
use calibration::chain::ChainGroups;
use calibration::chain::fit::{
    ChainFitOptions, chain_work_estimate_s, cross_validate_chain, fit_chain,
};
use calibration::measurements::Measurements;
use calibration::output::utc_now;
use report::calibration::chain::{ChainCalibration, ChainRow, chain_page, chain_rows};
use report::calibration::mm;
use serde_json::json;

use crate::Outcome;
use crate::args::CalibrateArgs;
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::Table;

fn bad(flag: &'static str, reason: String) -> CliError {
    CliError::BadArgument { flag, reason }
}

fn table(rows: &[ChainRow]) -> String {
    let mut t = Table::new(["parameter", "unit", "start", "fitted", "± s.e.", "status"]);
    for r in rows {
        t.row([
            r.param.to_string(),
            r.param.unit().to_string(),
            format!("{:.4}", r.start),
            format!("{:.4}", r.fitted),
            r.standard_error
                .map_or("-".to_string(), |s| format!("{s:.4}")),
            if r.standard_error.is_some() {
                "fitted".to_string()
            } else {
                "held (undetermined)".to_string()
            },
        ]);
    }
    t.render()
}

/// `calibrate --fit` of a chain arm.
pub(crate) fn fit(
    start: &ChainArm,
    a: &CalibrateArgs,
    path: &Path,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let c = &a.calibration;
    let written = a.output.as_deref().map(crate::outputs::as_written);
    let Some(output) = &written else {
        return Err(bad("-o", "--fit needs -o FITTED.toml".to_string()));
    };
    let loss = super::calibrate_fit::loss_and_max_rms(c)?;
    let text = super::read_input(path)?;
    let file = path.display().to_string();
    let names: [&str; CHAIN_JOINTS] = std::array::from_fn(|j| start.joints[j].name.as_str());
    let data = Measurements::<u16>::parse_columns(&text, &file, &names)?;
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: c.geometry,
            frame: c.frame,
        },
        loss,
        check_signs: true,
    };
    crate::work::check(
        "--fit",
        &format!(
            "the fit of {} measured rows, every servo direction, with {} folds",
            data.poses.len(),
            c.folds
        ),
        chain_work_estimate_s(data.poses.len(), c.folds),
        c.no_work_limit,
        "measure fewer poses, or give --folds 0",
    )?;
    let clock = Instant::now();
    let f = fit_chain(start, &data, &opts).map_err(|e| bad("--fit", e.to_string()))?;
    let fit_time_s = clock.elapsed().as_secs_f64();
    if !f.solved.converged {
        writeln!(
            out,
            "the fit did not converge ({}); nothing written",
            f.solved.termination
        )?;
        return Ok(Outcome::NoSolution);
    }
    let max_rms_m = c.max_rms * 1e-3;
    if f.rms_m > max_rms_m {
        writeln!(
            out,
            "the fit leaves an RMS residual of {} mm per coordinate (before: {} mm), more than \
             --max-rms {} mm: the model cannot explain these measurements{}; nothing written",
            mm(f.rms_m),
            mm(f.rms_before_m),
            c.max_rms,
            if c.frame {
                ""
            } else {
                " (measured in another frame than the base frame? try --frame)"
            }
        )?;
        return Ok(Outcome::NoSolution);
    }
    let cv = (c.folds >= 2).then(|| cross_validate_chain(start, &data, &opts, &f, c.folds));
    let held_out = cv.as_ref().and_then(|v| v.rms_m);
    let verdict = match held_out {
        Some(h) if h > max_rms_m => format!(
            "held-out RMS {} mm per coordinate is over --max-rms {} mm: the fit explains its \
             own poses but predicts others worse; measure more poses (calibrate --plan)",
            mm(h),
            c.max_rms
        ),
        Some(h) => format!(
            "held-out RMS {} mm per coordinate, within --max-rms {} mm",
            mm(h),
            c.max_rms
        ),
        None => format!(
            "RMS {} mm per coordinate, within --max-rms {} mm (no held-out error: --folds {})",
            mm(f.rms_m),
            c.max_rms,
            c.folds
        ),
    };
    let fitted = f.arm(start).map_err(|e| bad("--fit", e.to_string()))?;
    let toml = format!(
        "# Fitted by pioneer-arm calibrate --fit {} on {} (UTC): {} poses, RMS {} mm per \
         coordinate{}.\n{}",
        super::file_name(path),
        utc_now(),
        data.poses.len(),
        mm(f.rms_m),
        if f.reversed.is_empty() {
            String::new()
        } else {
            format!("; servos reversed: {}", f.reversed.join(", "))
        },
        fitted.to_toml()
    );
    // The description must read back as it is (the same checks as any --arm file).
    ChainArm::from_toml_str(&toml, &output.display().to_string())?;
    let rows = chain_rows(start, &f, &opts.groups.free());
    let stem = super::stem(path, "calibration");
    let report_dir = crate::outputs::side_dir(c.report.as_deref(), Some(output), &stem, path)?;
    let lines: Vec<usize> = data.poses.iter().map(|p| p.line).collect();
    let mut outputs = Outputs::new();
    outputs.text(
        output,
        &crate::outputs::label("the fitted description", "-o", output),
        &toml,
    )?;
    let staged = outputs.dir(
        &report_dir,
        &crate::outputs::label("the calibration report", "--out", &report_dir),
    )?;
    let index = outputs.check(chain_page(
        &ChainCalibration {
            start,
            file: &file,
            lines: &lines,
            fit: &f,
            cv: cv.as_ref(),
            loss,
            rows: &rows,
            verdict: &verdict,
            max_rms_m,
            output,
        },
        &staged,
    ))?;
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    if json {
        let frame = f.frame();
        let doc = json!({
            "measurements": file,
            "output": output,
            "report": index,
            "written": crate::outputs::written_json(&written),
            "verdict": verdict,
            "poses": data.poses.len(),
            "loss": loss,
            "servos_reversed": f.reversed,
            "rms_with_description_directions_m": f.rms_with_start_signs_m,
            "rms_before_m": f.rms_before_m,
            "rms_m": f.rms_m,
            "held_out_rms_m": held_out,
            "max_m": f.max_m,
            "outliers": f.outliers.iter().map(|&i| json!({"pose": i + 1, "line": lines[i], "residual_m": f.after_m[i]})).collect::<Vec<_>>(),
            "parameters": rows.iter().map(|r| json!({
                "parameter": r.param.to_string(),
                "unit": r.param.unit(),
                "start": r.start,
                "fitted": r.fitted,
                "standard_error": r.standard_error,
                "status": if r.standard_error.is_some() { "fitted" } else { "held" },
            })).collect::<Vec<_>>(),
            "frame": c.frame.then(|| json!({
                "translation_m": frame.translation.vector.as_slice(),
                "rotation_vector_rad": frame.rotation.scaled_axis().as_slice(),
            })),
            "fit_time_s": fit_time_s,
        });
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "{verdict}")?;
    if !f.reversed.is_empty() {
        writeln!(
            out,
            "servos reversed against the description: {} (with the description's directions \
             the best fit leaves {} mm; the fitted description turns them)",
            f.reversed.join(", "),
            mm(f.rms_with_start_signs_m)
        )?;
    }
    writeln!(
        out,
        "{file}: {} poses; {} of {} free parameters fitted ({loss:?} loss)",
        data.poses.len(),
        f.fitted.len(),
        rows.len()
    )?;
    write!(out, "{}", table(&rows))?;
    let mut t = Table::new(["residual [mm]", "before", "after", "held out"]);
    t.row([
        "RMS per coordinate".to_string(),
        mm(f.rms_before_m),
        mm(f.rms_m),
        held_out.map_or("-".to_string(), mm),
    ]);
    t.row([
        "max |r| (3-D norm)".to_string(),
        mm(f.before_m.iter().copied().fold(0.0, f64::max)),
        mm(f.max_m),
        cv.as_ref().map_or("-".to_string(), |v| mm(v.max_m())),
    ]);
    writeln!(out)?;
    write!(out, "{}", t.render())?;
    for &i in &f.outliers {
        writeln!(
            out,
            "outlier: pose {} (line {}), {} mm after the fit",
            i + 1,
            lines[i],
            mm(f.after_m[i])
        )?;
    }
    writeln!(out, "fit time {:.1} ms", fit_time_s * 1e3)?;
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}

/// `calibrate --plan N -o PROGRAM.csv` of a chain arm: the poses, the program that
/// visits them (every commanded state clear of the desk) and the measurement template.
pub(crate) fn plan(
    arm: &ChainArm,
    a: &CalibrateArgs,
    poses: usize,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    use calibration::chain::plan::{chain_program, chain_template, plan_chain};
    use calibration::plan::PlanOptions;
    let c = &a.calibration;
    let written = a.output.as_deref().map(crate::outputs::as_written);
    let Some(output) = &written else {
        return Err(bad("-o", "--plan needs -o PROGRAM.csv".to_string()));
    };
    if c.scene.is_some() || c.deck.is_some() {
        return Err(bad(
            if c.scene.is_some() {
                "--scene"
            } else {
                "--deck"
            },
            "a chain arm's plan keeps its links above the desk (--clearance); scenes and \
             decks are the Pioneer's"
                .to_string(),
        ));
    }
    let opts = PlanOptions {
        poses,
        candidates: c.candidates,
        seed: c.seed,
        clearance_m: c.clearance,
        dwell_s: c.dwell,
        ..PlanOptions::default()
    };
    super::calibrate_plan::check_options(&opts)?;
    crate::work::check(
        "--candidates",
        &format!("the plan of {poses} poses from {} candidates", c.candidates),
        calibration::chain::plan::chain_plan_work_estimate_s(poses, c.candidates),
        c.no_work_limit,
        "give fewer --candidates or fewer poses",
    )?;
    let template_path = super::calibrate_plan::template_path(c, output)?;
    // Planned for every parameter, so that the same poses serve any --fit.
    let groups = ChainGroups {
        geometry: true,
        frame: true,
    };
    let planned = plan_chain(arm, &opts, groups).map_err(|e| match e {
        calibration::plan::PlanError::TooFewCandidates {
            clear,
            drawn,
            wanted,
        } => bad(
            "--plan",
            format!(
                "only {clear} of {drawn} random poses keep the arm (its joints from the elbow \
                 on, tool point and links' boxes) {} m above the desk, there and on the way \
                 from home; {wanted} \
                 are needed (draw more --candidates or lower --clearance)",
                c.clearance
            ),
        ),
    })?;
    let source = format!("{poses} -o {}", output.display());
    let prog = chain_program(arm, &planned, c.dwell, c.clearance, &source);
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
        &chain_template(arm, &planned, &source),
    )?;
    let written = outputs.commit()?;
    if json {
        let doc = json!({
            "program": output,
            "template": template_path,
            "written": crate::outputs::written_json(&written),
            "poses": planned.poses,
            "keyframes": prog.keyframes.len(),
            "duration_s": prog.duration_s(),
            "clear_candidates": planned.clear_candidates,
            "candidates": c.candidates,
            "log_det_information": planned.log_det,
        });
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    super::calibrate_plan::print_files(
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
        "poses: D-optimal for the zeros, link lengths and frame, from {} clear of {} random \
         candidates (seed {}); every commanded state {} m or more above the desk",
        planned.clear_candidates, c.candidates, c.seed, c.clearance
    )?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
