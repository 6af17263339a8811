//! The page of a calibration fit: the residual of every pose before and after (and held
//! out, with k-fold cross-validation), the headline numbers and every parameter.

use std::path::{Path, PathBuf};

use arm::Arm;
use calibration::crossval::CrossValidation;
use calibration::fit::{Fit, Loss};
use calibration::measurements::Measurements;
use calibration::output::Row;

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

/// The residual charts, each with the stem of its file: every pose before and after, and
/// after with the held-out error.
pub fn charts(data: &Measurements, f: &Fit, cv: Option<&CrossValidation>) -> [(String, Chart); 2] {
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
    /// Where the fitted description is written (for the intro).
    pub output: &'a Path,
}

/// Writes the residual charts (PNG and SVG) and `index.html` into `dir` (which exists);
/// returns the page's path.
pub fn page(c: &Calibration<'_>, dir: &Path) -> Result<PathBuf, ReportError> {
    let f = c.fit;
    let mut images = Vec::new();
    for (stem, chart) in charts(c.data, f, c.cv) {
        render(&chart, &dir.join(&stem), SIZE)?;
        images.push(PathBuf::from(format!("{stem}.png")));
    }
    let held_out = c.cv.and_then(|c| c.rms_m);
    let mut headline = vec![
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
        ("max after [mm]".to_string(), mm(f.max_m)),
        ("outliers flagged".to_string(), f.outliers.len().to_string()),
    ];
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
             Levenberg-Marquardt). RMS is per coordinate over the poses not flagged as outliers; \
             the fitted description is {}.",
            c.data.poses.len(),
            c.loss,
            c.output.display()
        ),
        headline,
        sections: vec![HtmlSection {
            heading: "Residual per pose".to_string(),
            text: if c.undetermined.is_empty() {
                "Every free parameter is determined by the data.".to_string()
            } else {
                format!(
                    "Not determined by the data, held at the start values:\n\n{}",
                    c.undetermined.join("\n\n")
                )
            },
            images,
            links: Vec::new(),
            ..Default::default()
        }],
        ..Default::default()
    };
    write_index(&page, dir)
}
