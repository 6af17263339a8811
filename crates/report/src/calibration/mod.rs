//! The page of a calibration fit: the residual of every pose before and after (and held
//! out, with k-fold cross-validation), the headline numbers and every parameter.

pub mod chain;

use std::path::{Path, PathBuf};

use arm::Arm;
use calibration::crossval::CrossValidation;
use calibration::fit::{Fit, Loss};
use calibration::measurements::Measurements;
use calibration::output::Row;
use calibration::verdict::Verdict;

use crate::chart::{Chart, Series, SeriesStyle};
use crate::error::ReportError;
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::render::render;

/// The residual charts' size \[px\].
const SIZE: (u32, u32) = (900, 480);

/// A parameter's value as the page and the summary table write it.
pub fn value(x: f64) -> String {
    format!("{x:.4}")
}

/// A length \[m\] in millimetres, as the page and the summary write it.
pub fn mm(x: f64) -> String {
    format!("{:.3}", x * 1e3)
}

/// A pose's residual as the charts plot it \[m\]: its RMS per coordinate, |r|/√3, the
/// quantity of the headline RMS (the RMS of these over the poses kept is that RMS).
pub fn per_coordinate(norm_m: f64) -> f64 {
    norm_m / 3f64.sqrt()
}

/// The charts' y axis: the quantity of the headline RMS.
pub const Y_LABEL: &str = "residual per coordinate, |measured - predicted| / sqrt 3 [mm]";

/// The residual charts, each with the stem of its file: every pose before and after, and
/// after with the held-out error; each pose's residual per coordinate (|r|/√3, the
/// quantity of the headline RMS), the flagged outliers as crosses; on the second, the RMS
/// after, the held-out RMS (the verdict's) and `max_rms_m` (its bound, when given) as
/// dashed lines across (one above the chart's scale is named in a note instead).
pub fn charts(
    data: &Measurements,
    f: &Fit,
    cv: Option<&CrossValidation>,
    max_rms_m: Option<f64>,
) -> [(String, Chart); 2] {
    let lines: Vec<usize> = data.poses.iter().map(|p| p.line).collect();
    let r = Residuals {
        lines: &lines,
        before_m: &f.before_m,
        after_m: &f.after_m,
        outliers: &f.outliers,
        rms_m: f.rms_m,
    };
    residual_charts(&r, cv, max_rms_m)
}

/// A fit's residuals, as its charts show them (the Pioneer's fit or a chain arm's).
#[derive(Debug, Clone, Copy)]
pub struct Residuals<'a> {
    /// The line of each pose in the measurements file.
    pub lines: &'a [usize],
    /// Per pose: the point residual of the start \[m\].
    pub before_m: &'a [f64],
    /// Per pose: the point residual of the fit \[m\].
    pub after_m: &'a [f64],
    /// The poses flagged as outliers.
    pub outliers: &'a [usize],
    /// The RMS per coordinate after the fit \[m\].
    pub rms_m: f64,
}

/// [`charts`] of any fit's residuals.
pub fn residual_charts(
    f: &Residuals<'_>,
    cv: Option<&CrossValidation>,
    max_rms_m: Option<f64>,
) -> [(String, Chart); 2] {
    let n = f.lines.len();
    let series = |name: &str, color: usize, pick: &dyn Fn(usize) -> Option<f64>| Series {
        name: name.to_string(),
        points: (0..n)
            .filter_map(|i| pick(i).map(|v| ((i + 1) as f64, per_coordinate(v) * 1e3)))
            .collect(),
        style: SeriesStyle::Points,
        color,
    };
    let across = |name: String, y_m: f64, color: usize| Series {
        name,
        points: vec![(0.5, y_m * 1e3), (n as f64 + 0.5, y_m * 1e3)],
        style: SeriesStyle::Dashed,
        color,
    };
    let rms_line = across(format!("RMS after: {} mm", mm(f.rms_m)), f.rms_m, 1);
    let mut references = vec![rms_line];
    if let Some(h) = cv.and_then(|c| c.rms_m) {
        references.push(across(format!("held-out RMS: {} mm", mm(h)), h, 2));
    }
    if let Some(m) = max_rms_m {
        references.push(across(format!("--max-rms: {} mm", mm(m)), m, 4));
    }
    let flagged = |cap: Option<f64>| Series {
        name: if f.outliers.is_empty() {
            "flagged outliers: none".to_string()
        } else {
            format!("flagged outliers ({}), after the fit", f.outliers.len())
        },
        // An outlier above the scale is drawn at its top, and named in a note.
        points: f
            .outliers
            .iter()
            .map(|&i| {
                let v = per_coordinate(f.after_m[i]) * 1e3;
                ((i + 1) as f64, cap.map_or(v, |c| v.min(c)))
            })
            .collect(),
        style: SeriesStyle::Cross,
        color: 3,
    };
    let top_both = 1.3e3
        * per_coordinate(
            f.before_m
                .iter()
                .chain(f.after_m)
                .copied()
                .fold(1e-6, f64::max),
        );
    let both_series = vec![
        series("before (start description)", 0, &|i| Some(f.before_m[i])),
        series("after (fitted)", 1, &|i| {
            (!f.outliers.contains(&i)).then_some(f.after_m[i])
        }),
        flagged(None),
    ];
    let both = Chart {
        title: "Residual per coordinate of every pose, before and after the fit".to_string(),
        x_label: "pose".to_string(),
        y_label: Y_LABEL.to_string(),
        series: both_series,
        // Headroom above the points for the legend.
        y_range: Some((0.0, top_both)),
        equal_aspect: false,
        ..Default::default()
    };
    let mut after = vec![series("after (fitted)", 1, &|i| {
        (!f.outliers.contains(&i)).then_some(f.after_m[i])
    })];
    if let Some(c) = cv {
        after.push(series("held out (k-fold)", 2, &|i| c.held_out_m[i]));
    }
    // The scale of the poses kept; flagged outliers above it are drawn at its top.
    let kept_max = (0..n)
        .filter(|i| !f.outliers.contains(i))
        .flat_map(|i| [Some(f.after_m[i]), cv.and_then(|c| c.held_out_m[i])])
        .flatten()
        .fold(1e-6, f64::max);
    let top = 1.4e3 * per_coordinate(kept_max);
    // The marker's top edge stays inside the frame.
    let cap = 0.97 * top;
    let above: Vec<String> = f
        .outliers
        .iter()
        .filter(|&&i| per_coordinate(f.after_m[i]) * 1e3 > cap)
        .map(|&i| {
            format!(
                "pose {} (line {}): {} mm",
                i + 1,
                f.lines[i],
                mm(per_coordinate(f.after_m[i]))
            )
        })
        .collect();
    after.push(flagged(Some(cap)));
    let mut notes = Vec::new();
    if !above.is_empty() {
        notes.push(format!(
            "Flagged outliers above the scale, drawn at its top: {}.",
            above.join("; ")
        ));
    }
    for r in references {
        if r.points[0].1 <= top {
            after.push(r);
        } else {
            notes.push(format!("{}, above the scale.", r.name));
        }
    }
    let after = Chart {
        title: "Residual per coordinate of every pose after the fit, flagged outliers crossed"
            .to_string(),
        x_label: "pose".to_string(),
        y_label: Y_LABEL.to_string(),
        series: after,
        y_range: Some((0.0, top)),
        equal_aspect: false,
        notes,
        ..Default::default()
    };
    [
        ("residuals".to_string(), both),
        ("residuals-after".to_string(), after),
    ]
}

/// What the calibration page is made from.
pub struct Calibration<'a> {
    /// The start description.
    pub start: &'a Arm,
    /// The measurements file, as named on the page.
    pub file: &'a str,
    /// The measurements.
    pub data: &'a Measurements,
    /// The fit.
    pub fit: &'a Fit,
    /// Its cross-validation, if made.
    pub cv: Option<&'a CrossValidation>,
    /// The loss the fit used.
    pub loss: Loss,
    /// The summary rows, one per free parameter.
    pub rows: &'a [Row],
    /// The parameters the data do not determine, described.
    pub undetermined: &'a [String],
    /// The fit's verdict (the held-out RMS against `--max-rms`, the outliers).
    pub verdict: &'a Verdict<'a>,
    /// Where the fitted description is written (for the intro).
    pub output: &'a Path,
}

/// Writes the residual charts (PNG and SVG) and `index.html` into `dir` (which exists);
/// returns the page's path.
pub fn page(c: &Calibration<'_>, dir: &Path) -> Result<PathBuf, ReportError> {
    let f = c.fit;
    let mut images = Vec::new();
    for (stem, chart) in charts(c.data, f, c.cv, Some(c.verdict.max_rms_m)) {
        render(&chart, &dir.join(&stem), SIZE)?;
        images.push(PathBuf::from(format!("{stem}.png")));
    }
    let held_out = c.cv.and_then(|c| c.rms_m);
    let v = c.verdict;
    let mut headline = vec![("verdict".to_string(), v.headline())];
    for o in &v.outliers {
        headline.push((format!("outlier: line {}", o.pose.line), v.describe(o)));
    }
    headline.extend([
        (
            "measurements".to_string(),
            format!("{} ({} poses)", c.file, c.data.poses.len()),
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
        ("max after, 3-D norm |r| [mm]".to_string(), mm(f.max_m)),
        ("outliers flagged".to_string(), f.outliers.len().to_string()),
    ]);
    for r in c.rows {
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
        title: format!("Calibration of {} from {}", c.start.name, c.file),
        intro: format!(
            "The arm description fitted to {} measured poses by robust least squares ({:?} loss, \
             Levenberg-Marquardt). RMS is per coordinate over the poses not flagged as outliers, \
             and so are the charts; the fitted description is {}.",
            c.data.poses.len(),
            c.loss,
            c.output.display()
        ),
        headline,
        sections: vec![
            HtmlSection {
                heading: "Residual per pose".to_string(),
                text: format!(
                    "Each pose's residual per coordinate, |measured − predicted| / √3: the quantity \
                     of the RMS above (their RMS over the poses kept is that RMS; the max is the \
                     3-D norm |r|). Flagged outliers are crosses, left out of the final fit; the \
                     dashed lines are the RMS after the fit, the held-out RMS (the verdict's) and --max-rms. Outliers: {}.",
                    if v.outliers.is_empty() {
                        "none".to_string()
                    } else {
                        v.outliers
                            .iter()
                            .map(|o| format!("line {}", o.pose.line))
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
                images,
                links: Vec::new(),
                ..Default::default()
            },
            HtmlSection {
                heading: "Not determined by the data".to_string(),
                text: if c.undetermined.is_empty() {
                    "Every free parameter is determined by the data.".to_string()
                } else {
                    format!(
                        "Held at the start values:\n\n{}",
                        c.undetermined.join("\n\n")
                    )
                },
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    write_index(&page, dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use calibration::crossval::cross_validate;
    use calibration::fit::{FitOptions, fit};
    use calibration::output::summary;
    use calibration::synthetic::{measurements, perturbed_arm};
    use nalgebra::Isometry3;

    /// 24 spread poses of the perturbed arm in its base frame, 0.3 mm noise, pose 9 off
    /// by 20 mm.
    fn data() -> Measurements {
        let poses: Vec<[u8; 5]> = (0..24u32)
            .map(|k| {
                let t = |a: u32, b: u32, lo: u32, span: u32| (lo + (a * k + b) % span) as u8;
                [
                    t(37, 11, 40, 170),
                    t(53, 29, 90, 100),
                    t(71, 5, 70, 120),
                    t(29, 17, 40, 170),
                    t(47, 3, 60, 130),
                ]
            })
            .collect();
        measurements(
            &perturbed_arm(&Arm::nominal()),
            &Isometry3::identity(),
            &poses,
            0.3e-3,
            &[9],
            20e-3,
            7,
        )
    }

    #[test]
    fn the_charts_plot_the_headline_quantity_and_cross_the_flagged_outliers() {
        let data = data();
        let start = Arm::nominal();
        let opts = FitOptions::default();
        let f = fit(&start, &data, &opts).expect("fits");
        let cv = cross_validate(&start, &data, &opts, &f, 4);
        assert_eq!(f.outliers, vec![9]);
        let [(_, both), (_, after)] = charts(&data, &f, Some(&cv), Some(1e-3));
        for chart in [&both, &after] {
            assert_eq!(chart.y_label, Y_LABEL);
            // The poses kept, plotted: their RMS is the headline RMS per coordinate.
            let kept = chart
                .series
                .iter()
                .find(|s| s.name == "after (fitted)")
                .expect("the fitted residuals");
            assert_eq!(kept.points.len(), data.poses.len() - 1);
            let rms = (kept.points.iter().map(|p| p.1 * p.1).sum::<f64>()
                / kept.points.len() as f64)
                .sqrt();
            assert!(
                (rms - f.rms_m * 1e3).abs() < 1e-9,
                "{rms} vs {}",
                f.rms_m * 1e3
            );
            // The outlier: its own marker and legend entry, at its pose.
            let crossed: Vec<&Series> = chart
                .series
                .iter()
                .filter(|s| s.style == SeriesStyle::Cross)
                .collect();
            assert_eq!(crossed.len(), 1);
            assert!(crossed[0].name.starts_with("flagged outliers (1)"));
            assert_eq!(crossed[0].points.len(), 1);
            assert_eq!(crossed[0].points[0].0, 10.0);
            assert!(
                chart
                    .series
                    .iter()
                    .filter(|s| s.name != crossed[0].name)
                    .all(|s| s.style != SeriesStyle::Cross)
            );
        }
        // The after chart's outlier lies above its scale: drawn at the top, and named.
        let (lo, hi) = after.y_range.expect("a fixed range");
        let y = after
            .series
            .iter()
            .find(|s| s.style == SeriesStyle::Cross)
            .map(|s| s.points[0].1)
            .expect("the outlier");
        assert!(lo < y && y < hi, "{y} in {lo}..{hi}");
        assert!(
            after
                .notes
                .iter()
                .any(|n| n.contains(&format!("line {}", data.poses[9].line)))
        );
        // The verdict's quantities as dashed lines: the RMS after and held out, the bound.
        let dashed: Vec<&str> = after
            .series
            .iter()
            .filter(|s| s.style == SeriesStyle::Dashed)
            .map(|s| s.name.as_str())
            .collect();
        assert_eq!(dashed.len(), 3, "{dashed:?}");
        assert!(dashed[1].starts_with("held-out RMS: "));
        assert!(dashed[2] == "--max-rms: 1.000 mm");
    }

    #[test]
    fn the_page_leads_with_the_verdict_and_heads_the_undetermined_apart() {
        let data = data();
        let start = Arm::nominal();
        let opts = FitOptions::default();
        let f = fit(&start, &data, &opts).expect("fits");
        let fitted = f.arm(&start).expect("a valid description");
        let verdict = Verdict::new(&fitted, &data, &f, None, 1e-3);
        let rows = summary(&f, opts.groups);
        let undetermined = vec!["base.center held at 127 ticks: because".to_string()];
        let dir = std::env::temp_dir().join(format!("calibration-page-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a scratch directory");
        let index = page(
            &Calibration {
                start: &start,
                file: "synthetic.csv",
                data: &data,
                fit: &f,
                cv: None,
                loss: opts.loss,
                rows: &rows,
                undetermined: &undetermined,
                verdict: &verdict,
                output: Path::new("fitted.toml"),
            },
            &dir,
        )
        .expect("the page is written");
        let html = std::fs::read_to_string(index).expect("the page reads");
        let _ = std::fs::remove_dir_all(&dir);
        let first = html.find("<tr><th scope=\"row\">").expect("a headline");
        assert!(html[first..].starts_with(&format!(
            "<tr><th scope=\"row\">verdict</th><td class=\"value\">{}",
            verdict.headline()
        )));
        assert!(html.contains(&format!("outlier: line {}", data.poses[9].line)));
        let heading = html
            .find(">Not determined by the data</h2>")
            .expect("its own heading");
        assert!(html[heading..].contains("base.center held at 127 ticks: because"));
        assert!(!html.contains("Not determined by the data, held"));
    }
}
