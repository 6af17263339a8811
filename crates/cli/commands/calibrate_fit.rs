//! `pioneer-arm calibrate --fit MEASUREMENTS.csv -o FITTED.toml`: the arm description
//! fitted to measured poses, a summary table (or `--json`), and an HTML page with the
//! residual of every pose before and after.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arm::Arm;
use calibration::crossval::{CrossValidation, cross_validate};
use calibration::fit::{FitOptions, Loss, UnknownLoss, fit};
use calibration::measurements::Measurements;
use calibration::output::{FitReport, Row, Status, fitted_arm, summary, utc_now};
use calibration::params::Groups;
use calibration::verdict::Verdict;
use report::calibration::{mm, value};
use serde::Serialize;

use crate::Outcome;
use crate::args::{CalibrateArgs, CalibrationArgs};
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::Table;

/// `calibrate --fit --json`: the files, then every number of the fit.
#[derive(Serialize)]
struct FitJson<'a> {
    measurements: String,
    output: &'a Path,
    report: PathBuf,
    written: Vec<PathBuf>,
    #[serde(flatten)]
    fit: FitReport<'a>,
}

fn table(rows: &[Row]) -> String {
    let mut t = Table::new(["parameter", "unit", "start", "fitted", "± s.e.", "status"]);
    for r in rows {
        t.row([
            r.param.to_string(),
            r.param.unit().to_string(),
            value(r.start),
            value(r.fitted),
            r.standard_error.map_or("-".to_string(), value),
            match r.status {
                Status::Fitted => "fitted".to_string(),
                Status::Held => "held (undetermined)".to_string(),
            },
        ]);
    }
    t.render()
}

/// The fit's loss (`--loss`), after checking `--max-rms`.
pub(crate) fn loss_and_max_rms(c: &CalibrationArgs) -> Result<Loss, CliError> {
    let loss: Loss = c
        .loss
        .parse()
        .map_err(|e: UnknownLoss| CliError::BadArgument {
            flag: "--loss",
            reason: e.to_string(),
        })?;
    if !(c.max_rms.is_finite() && c.max_rms > 0.0) {
        return Err(CliError::BadArgument {
            flag: "--max-rms",
            reason: format!(
                "must be a positive number of millimetres, got {:?}",
                c.max_rms
            ),
        });
    }
    Ok(loss)
}

pub(crate) fn run(
    start: &Arm,
    a: &CalibrateArgs,
    path: &Path,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let c = &a.calibration;
    let written = a.output.as_deref().map(crate::outputs::as_written);
    let Some(output) = &written else {
        return Err(CliError::BadArgument {
            flag: "-o",
            reason: "--fit needs -o FITTED.toml".to_string(),
        });
    };
    let loss = loss_and_max_rms(c)?;
    let text = super::read_input(path)?;
    let file = path.display().to_string();
    let data = Measurements::parse(&text, &file)?;
    crate::work::check(
        "--fit",
        &format!(
            "the fit of {} measured rows with {} folds",
            data.poses.len(),
            c.folds
        ),
        calibration::fit::work_estimate_s(data.poses.len(), c.folds),
        c.no_work_limit,
        "measure fewer poses, or give --folds 0",
    )?;
    let groups = Groups {
        geometry: c.geometry,
        frame: c.frame,
    };
    let opts = FitOptions { groups, loss };
    let clock = Instant::now();
    let f = fit(start, &data, &opts)?;
    let fit_time_s = clock.elapsed().as_secs_f64();
    if !f.solved.converged {
        writeln!(
            out,
            "the fit did not converge ({}); nothing written",
            f.solved.termination
        )?;
        return Ok(Outcome::NoSolution);
    }
    if f.rms_m > c.max_rms * 1e-3 {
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
    let cv = (c.folds >= 2).then(|| cross_validate(start, &data, &opts, &f, c.folds));
    let fitted = fitted_arm(start, &f, cv.as_ref(), &utc_now(), &file, data.poses.len())
        .map_err(calibration::fit::FitError::from)?;
    let toml = fitted.to_toml();
    // The description must read back as it is (the same checks as any --arm file).
    Arm::from_toml_str(&toml, &output.display().to_string())?;
    let rows = summary(&f, groups);
    let stem = super::stem(path, "calibration");
    let report_dir = crate::outputs::side_dir(c.report.as_deref(), Some(output), &stem, path)?;
    let verdict = Verdict::new(&fitted, &data, &f, cv.as_ref(), c.max_rms * 1e-3);
    let numbers = FitReport::new(&data, &f, cv.as_ref(), loss, &rows, fit_time_s, verdict);
    // The description, the charts and the page land together, or not at all.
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
    let index = outputs.check(report::calibration::page(
        &report::calibration::Calibration {
            start,
            file: &file,
            data: &data,
            fit: &f,
            cv: cv.as_ref(),
            loss,
            rows: &rows,
            undetermined: &numbers.undetermined,
            verdict: &numbers.verdict,
            output,
        },
        &staged,
    ))?;
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    if json {
        let doc = FitJson {
            measurements: file.clone(),
            output,
            report: index,
            written: written.clone(),
            fit: numbers,
        };
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    // The verdict first: the held-out RMS against --max-rms, and the outliers by line and
    // pose. A fit beyond it is written all the same (exit 0), as a weld beyond its
    // tolerance is; a fit that does not explain its own data is not (above).
    writeln!(out, "{}", numbers.verdict)?;
    writeln!(
        out,
        "{file}: {} poses; {} of {} free parameters fitted ({loss:?} loss)",
        data.poses.len(),
        f.fitted.len(),
        rows.len()
    )?;
    write!(out, "{}", table(&rows))?;
    if !numbers.undetermined.is_empty() {
        writeln!(out, "\nnot determined by the data (held at the start):")?;
        for u in &numbers.undetermined {
            writeln!(out, "  {u}")?;
        }
    }
    let mut t = Table::new(["residual [mm]", "before", "after", "held out"]);
    t.row([
        "RMS per coordinate".to_string(),
        mm(f.rms_before_m),
        mm(f.rms_m),
        numbers.held_out_rms_m.map_or("-".to_string(), mm),
    ]);
    let max_before = f.max_before_m();
    let max_held = cv.as_ref().map(CrossValidation::max_m);
    t.row([
        "max |r| (3-D norm)".to_string(),
        mm(max_before),
        mm(f.max_m),
        max_held.map_or("-".to_string(), mm),
    ]);
    writeln!(out)?;
    write!(out, "{}", t.render())?;
    if c.frame {
        let frame = f.frame();
        let t = frame.translation.vector * 1e3;
        let (roll, pitch, yaw) = frame.rotation.euler_angles();
        writeln!(
            out,
            "measurement frame in the base frame: origin ({:.2}, {:.2}, {:.2}) mm, roll/pitch/yaw ({:.3}, {:.3}, {:.3}) deg",
            t.x,
            t.y,
            t.z,
            roll.to_degrees(),
            pitch.to_degrees(),
            yaw.to_degrees()
        )?;
    }
    writeln!(
        out,
        "fit: {} IRLS rounds, {} evaluations, {:.1} ms",
        f.solved.rounds,
        f.solved.evaluations,
        fit_time_s * 1e3
    )?;
    writeln!(out, "report: {}", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
