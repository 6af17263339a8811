//! `pioneer-arm calibrate --fit MEASUREMENTS.csv -o FITTED.toml`: the arm description
//! fitted to measured poses, a summary table (or `--json`), and an HTML page with the
//! residual of every pose before and after.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arm::Arm;
use calibration::crossval::{CrossValidation, cross_validate};
use calibration::fit::{Fit, FitOptions, Loss, OUTLIER_THRESHOLD, fit};
use calibration::measurements::Measurements;
use calibration::output::{Row, Status, fitted_arm, summary};
use calibration::params::Groups;
use report::calibration::{mm, value};
use serde::Serialize;

use super::calibrate::utc_now;
use crate::Outcome;
use crate::args::CalibrateArgs;
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::Table;

#[derive(Serialize)]
struct ParamJson {
    parameter: String,
    unit: &'static str,
    start: f64,
    fitted: f64,
    standard_error: Option<f64>,
    status: Status,
}

#[derive(Serialize)]
struct PoseJson<'a> {
    line: usize,
    label: &'a str,
    before_m: f64,
    after_m: f64,
    held_out_m: Option<f64>,
    outlier: bool,
}

#[derive(Serialize)]
struct FitJson<'a> {
    measurements: String,
    output: &'a Path,
    report: PathBuf,
    written: Vec<PathBuf>,
    poses: usize,
    loss: Loss,
    parameters: Vec<ParamJson>,
    undetermined: Vec<String>,
    rms_before_m: f64,
    rms_m: f64,
    max_m: f64,
    held_out_rms_m: Option<f64>,
    folds: usize,
    robust_scale_m: f64,
    outliers: Vec<PoseJson<'a>>,
    per_pose: Vec<PoseJson<'a>>,
    frame_translation_m: [f64; 3],
    frame_rotation_vector_rad: [f64; 3],
    irls_rounds: usize,
    evaluations: usize,
    termination: String,
    fit_time_s: f64,
}

fn loss(text: &str) -> Result<Loss, CliError> {
    match text {
        "cauchy" => Ok(Loss::Cauchy),
        "huber" => Ok(Loss::Huber),
        "none" => Ok(Loss::LeastSquares),
        other => Err(CliError::BadArgument {
            flag: "--loss",
            reason: format!("expected cauchy, huber or none, got {other:?}"),
        }),
    }
}

fn pose_rows<'a>(
    data: &'a Measurements,
    f: &Fit,
    cv: Option<&CrossValidation>,
) -> Vec<PoseJson<'a>> {
    data.poses
        .iter()
        .enumerate()
        .map(|(i, p)| PoseJson {
            line: p.line,
            label: &p.label,
            before_m: f.before_m[i],
            after_m: f.after_m[i],
            held_out_m: cv.and_then(|c| c.held_out_m[i]),
            outlier: f.outliers.contains(&i),
        })
        .collect()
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

pub(crate) fn run(
    start: &Arm,
    a: &CalibrateArgs,
    path: &Path,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let c = &a.calibration;
    let Some(output) = &a.output else {
        return Err(CliError::BadArgument {
            flag: "-o",
            reason: "--fit needs -o FITTED.toml".to_string(),
        });
    };
    let loss = loss(&c.loss)?;
    if !(c.max_rms.is_finite() && c.max_rms > 0.0) {
        return Err(CliError::BadArgument {
            flag: "--max-rms",
            reason: format!(
                "must be a positive number of millimetres, got {:?}",
                c.max_rms
            ),
        });
    }
    crate::outputs::note_input(path);
    let text = toml_input::read_text(path).map_err(|source| CliError::ReadInput {
        path: path.to_path_buf(),
        source,
    })?;
    let file = path.display().to_string();
    let data = Measurements::parse(&text, &file)?;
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
    let stem = path
        .file_stem()
        .map_or("calibration".into(), |s| s.to_string_lossy().into_owned());
    let report_dir = crate::outputs::side_dir(c.report.as_deref(), Some(output), &stem);
    let undetermined: Vec<String> = f.undetermined.iter().map(|u| u.describe()).collect();
    let frame = f.frame();
    // The description, the charts and the page land together, or not at all.
    let mut outputs = Outputs::new();
    outputs.text(output, &toml)?;
    let staged = outputs.dir(&report_dir)?;
    let held_out = cv.as_ref().and_then(|c| c.rms_m);
    let index = outputs.check(report::calibration::page(
        &report::calibration::Calibration {
            start,
            file: &file,
            data: &data,
            fit: &f,
            cv: cv.as_ref(),
            loss,
            rows: &rows,
            undetermined: &undetermined,
            output,
        },
        &staged,
    ))?;
    let index = outputs.dest(&index);
    let written = outputs.commit()?;
    let per_pose = pose_rows(&data, &f, cv.as_ref());
    if json {
        let outliers = per_pose
            .iter()
            .filter(|p| p.outlier)
            .map(|p| PoseJson { ..*p })
            .collect();
        let doc = FitJson {
            measurements: file.clone(),
            output,
            report: index,
            written: written.clone(),
            poses: data.poses.len(),
            loss,
            parameters: rows
                .iter()
                .map(|r| ParamJson {
                    parameter: r.param.to_string(),
                    unit: r.param.unit(),
                    start: r.start,
                    fitted: r.fitted,
                    standard_error: r.standard_error,
                    status: r.status,
                })
                .collect(),
            undetermined,
            rms_before_m: f.rms_before_m,
            rms_m: f.rms_m,
            max_m: f.max_m,
            held_out_rms_m: held_out,
            folds: cv.as_ref().map_or(0, |c| c.folds),
            robust_scale_m: f.solved.scale_m,
            outliers,
            per_pose,
            frame_translation_m: frame.translation.vector.into(),
            frame_rotation_vector_rad: frame.rotation.scaled_axis().into(),
            irls_rounds: f.solved.rounds,
            evaluations: f.solved.evaluations,
            termination: f.solved.termination.clone(),
            fit_time_s,
        };
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    writeln!(
        out,
        "{file}: {} poses; {} of {} free parameters fitted ({loss:?} loss)",
        data.poses.len(),
        f.fitted.len(),
        rows.len()
    )?;
    write!(out, "{}", table(&rows))?;
    if !undetermined.is_empty() {
        writeln!(out, "\nnot determined by the data (held at the start):")?;
        for u in &undetermined {
            writeln!(out, "  {u}")?;
        }
    }
    let mut t = Table::new(["residual [mm]", "before", "after", "held out"]);
    t.row([
        "RMS per coordinate".to_string(),
        mm(f.rms_before_m),
        mm(f.rms_m),
        held_out.map_or("-".to_string(), mm),
    ]);
    let max_before = f.before_m.iter().copied().fold(0.0, f64::max);
    let max_held = cv
        .as_ref()
        .map(|c| c.held_out_m.iter().flatten().copied().fold(0.0, f64::max));
    t.row([
        "max".to_string(),
        mm(max_before),
        mm(f.max_m),
        max_held.map_or("-".to_string(), mm),
    ]);
    writeln!(out)?;
    write!(out, "{}", t.render())?;
    if f.outliers.is_empty() {
        writeln!(
            out,
            "outliers: none (|r| > {OUTLIER_THRESHOLD} σ = {} mm)",
            mm(OUTLIER_THRESHOLD * f.solved.scale_m)
        )?;
    } else {
        writeln!(
            out,
            "outliers: {} {} (|r| > {OUTLIER_THRESHOLD} σ = {} mm), left out of the final fit:",
            f.outliers.len(),
            if f.outliers.len() == 1 {
                "pose"
            } else {
                "poses"
            },
            mm(OUTLIER_THRESHOLD * f.solved.scale_m)
        )?;
        for p in per_pose.iter().filter(|p| p.outlier) {
            writeln!(out, "  {file}:{} {} {} mm", p.line, p.label, mm(p.after_m))?;
        }
    }
    if c.frame {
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
