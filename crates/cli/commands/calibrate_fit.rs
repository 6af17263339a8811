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
use report::{Chart, HtmlReport, HtmlSection, Series, SeriesStyle};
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

fn value(x: f64) -> String {
    format!("{x:.4}")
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

fn mm(x: f64) -> String {
    format!("{:.3}", x * 1e3)
}

/// The residual charts: every pose before and after, and after with the held-out error.
fn charts(data: &Measurements, f: &Fit, cv: Option<&CrossValidation>) -> [(String, Chart); 2] {
    let series = |name: &str, color: usize, pick: &dyn Fn(usize) -> Option<f64>| Series {
        name: name.to_string(),
        points: (0..data.poses.len())
            .filter_map(|i| pick(i).map(|v| ((i + 1) as f64, v * 1e3)))
            .collect(),
        style: SeriesStyle::Points,
        color,
    };
    let outliers = series("flagged outliers", 3, &|i| {
        f.outliers.contains(&i).then_some(f.after_m[i])
    });
    let both = Chart {
        title: "Tool-point residual per pose, before and after the fit".to_string(),
        x_label: "pose".to_string(),
        y_label: "|measured - predicted| [mm]".to_string(),
        series: vec![
            series("before (start description)", 0, &|i| Some(f.before_m[i])),
            series("after (fitted)", 1, &|i| Some(f.after_m[i])),
            outliers.clone(),
        ],
        // Headroom above the points for the legend.
        y_range: Some((
            0.0,
            1.3e3
                * f.before_m
                    .iter()
                    .chain(&f.after_m)
                    .copied()
                    .fold(1e-6, f64::max),
        )),
        equal_aspect: false,
        ..Default::default()
    };
    let mut after = vec![series("after (fitted)", 1, &|i| Some(f.after_m[i]))];
    if let Some(c) = cv {
        after.push(series("held out (k-fold)", 2, &|i| c.held_out_m[i]));
    }
    after.push(outliers);
    // The scale of the poses kept; flagged outliers above it are listed in the summary.
    let kept_max = (0..data.poses.len())
        .filter(|i| !f.outliers.contains(i))
        .flat_map(|i| [Some(f.after_m[i]), cv.and_then(|c| c.held_out_m[i])])
        .flatten()
        .fold(1e-6, f64::max);
    let clipped = f.outliers.iter().any(|&i| f.after_m[i] > 1.3 * kept_max);
    let after = Chart {
        title: if clipped {
            "Residual per pose after the fit (outliers above the scale)".to_string()
        } else {
            "Tool-point residual per pose after the fit".to_string()
        },
        x_label: "pose".to_string(),
        y_label: "|measured - predicted| [mm]".to_string(),
        series: after,
        y_range: Some((0.0, 1.4e3 * kept_max)),
        equal_aspect: false,
        ..Default::default()
    };
    [
        ("residuals".to_string(), both),
        ("residuals-after".to_string(), after),
    ]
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
    let mut images = Vec::new();
    for (stem, chart) in charts(&data, &f, cv.as_ref()) {
        outputs.check(report::render(&chart, &staged.join(&stem), (900, 480)))?;
        images.push(PathBuf::from(format!("{stem}.png")));
    }
    let held_out = cv.as_ref().and_then(|c| c.rms_m);
    let mut headline = vec![
        (
            "measurements".to_string(),
            format!("{file} ({} poses)", data.poses.len()),
        ),
        (
            "RMS per coordinate before [mm]".to_string(),
            mm(f.rms_before_m),
        ),
        ("RMS per coordinate after [mm]".to_string(), mm(f.rms_m)),
        (
            "held out (k-fold) RMS [mm]".to_string(),
            held_out.map_or("-".to_string(), mm),
        ),
        ("max after [mm]".to_string(), mm(f.max_m)),
        ("outliers flagged".to_string(), f.outliers.len().to_string()),
    ];
    for r in &rows {
        headline.push((
            format!("{} [{}]", r.param, r.param.unit()),
            format!(
                "{} → {}{}",
                value(r.start),
                value(r.fitted),
                r.standard_error
                    .map_or(" (held: undetermined)".to_string(), |s| format!(
                        " ± {}",
                        value(s)
                    ))
            ),
        ));
    }
    let page = HtmlReport {
        title: format!("Calibration of {} from {file}", start.name),
        intro: format!(
            "The arm description fitted to {} measured poses by robust least squares ({loss:?} loss, \
             Levenberg-Marquardt). RMS is per coordinate over the poses not flagged as outliers; \
             the fitted description is {}.",
            data.poses.len(),
            output.display()
        ),
        headline,
        sections: vec![HtmlSection {
            heading: "Residual per pose".to_string(),
            text: if undetermined.is_empty() {
                "Every free parameter is determined by the data.".to_string()
            } else {
                format!(
                    "Not determined by the data, held at the start values:\n\n{}",
                    undetermined.join("\n\n")
                )
            },
            images,
            links: Vec::new(),
            ..Default::default()
        }],
        ..Default::default()
    };
    let index = outputs.check(report::write_index(&page, &staged))?;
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
