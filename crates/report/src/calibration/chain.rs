//! The page of a chain arm's calibration fit: the verdict, the servos found reversed,
//! the residual of every pose before and after (and held out), and every parameter.

use std::path::{Path, PathBuf};

use arm::chain::ChainArm;
use calibration::chain::ChainParam;
use calibration::chain::fit::ChainFit;
use calibration::crossval::CrossValidation;
use calibration::fit::Loss;

use super::{Residuals, SIZE, mm, residual_charts};
use crate::error::ReportError;
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::render::render;

/// One parameter of the fit as the page and the summary table show it (in its unit:
/// degrees, millimetres).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRow {
    /// The parameter.
    pub param: ChainParam,
    /// Its start value.
    pub start: f64,
    /// Its fitted value (the start where held).
    pub fitted: f64,
    /// One standard error (`None`: held).
    pub standard_error: Option<f64>,
}

/// The rows of every free parameter of `fit`, fitted or held, in θ order.
pub fn chain_rows(arm: &ChainArm, fit: &ChainFit, free: &[usize]) -> Vec<ChainRow> {
    free.iter()
        .map(|&k| {
            let param = ChainParam::at(arm, k);
            let se = fit
                .standard_errors
                .iter()
                .find(|(i, _)| *i == k)
                .map(|(_, s)| param.shown(*s));
            ChainRow {
                start: param.shown(fit.theta_start[k]),
                fitted: param.shown(fit.solved.theta[k]),
                standard_error: se,
                param,
            }
        })
        .collect()
}

/// What the page is made from.
pub struct ChainCalibration<'a> {
    /// The start description.
    pub start: &'a ChainArm,
    /// The measurements file, as named on the page.
    pub file: &'a str,
    /// The line of each pose in it.
    pub lines: &'a [usize],
    /// The fit.
    pub fit: &'a ChainFit,
    /// Its cross-validation, if made.
    pub cv: Option<&'a CrossValidation>,
    /// The loss.
    pub loss: Loss,
    /// The rows of the free parameters.
    pub rows: &'a [ChainRow],
    /// The verdict in words.
    pub verdict: &'a str,
    /// The bound on the RMS \[m\].
    pub max_rms_m: f64,
    /// Where the fitted description is written.
    pub output: &'a Path,
}

/// Writes the residual charts and `index.html` into `dir` (which exists); returns the
/// page's path.
pub fn chain_page(c: &ChainCalibration<'_>, dir: &Path) -> Result<PathBuf, ReportError> {
    let f = c.fit;
    let r = Residuals {
        lines: c.lines,
        before_m: &f.before_m,
        after_m: &f.after_m,
        outliers: &f.outliers,
        rms_m: f.rms_m,
    };
    let mut images = Vec::new();
    for (stem, chart) in residual_charts(&r, c.cv, Some(c.max_rms_m)) {
        render(&chart, &dir.join(&stem), SIZE)?;
        images.push(PathBuf::from(format!("{stem}.png")));
    }
    let mut headline = vec![
        ("verdict".to_string(), c.verdict.to_string()),
        (
            "servos reversed".to_string(),
            if f.reversed.is_empty() {
                "none".to_string()
            } else {
                f.reversed.join(", ")
            },
        ),
        (
            "measurements".to_string(),
            format!("{} ({} poses)", c.file, c.lines.len()),
        ),
        (
            "RMS per coordinate before [mm]".to_string(),
            mm(f.rms_before_m),
        ),
        ("RMS per coordinate after [mm]".to_string(), mm(f.rms_m)),
        (
            "held out (k-fold) RMS [mm]".to_string(),
            c.cv.and_then(|v| v.rms_m).map_or("-".to_string(), mm),
        ),
        ("max after, 3-D norm |r| [mm]".to_string(), mm(f.max_m)),
        ("outliers flagged".to_string(), f.outliers.len().to_string()),
    ];
    for r in c.rows {
        headline.push((
            format!("{} [{}]", r.param, r.param.unit()),
            format!(
                "{:.4} → {:.4}{}",
                r.start,
                r.fitted,
                r.standard_error
                    .map_or(" (held: undetermined)".to_string(), |s| format!(
                        " ± {s:.4}"
                    ))
            ),
        ));
    }
    let held: Vec<String> = f
        .undetermined
        .iter()
        .map(|u| {
            format!(
                "{} held at {:.4} {}",
                u.held,
                u.held.shown(u.value),
                u.held.unit()
            )
        })
        .collect();
    let page = HtmlReport {
        title: format!("Calibration of {} from {}", c.start.name, c.file),
        intro: format!(
            "The description fitted to {} measured poses by robust least squares ({:?} loss, \
             Levenberg-Marquardt), for every combination of servo directions: a zero offset \
             per joint, and the link lengths and the measurement frame where asked. RMS is \
             per coordinate over the poses not flagged as outliers, and so are the charts; \
             the fitted description is {}.",
            c.lines.len(),
            c.loss,
            c.output.display()
        ),
        headline,
        sections: vec![
            HtmlSection {
                heading: "Residual per pose".to_string(),
                text: "Each pose's residual per coordinate, |measured − predicted| / √3. \
                       Flagged outliers are crosses, left out of the final fit; the dashed \
                       lines are the RMS after the fit, the held-out RMS and --max-rms."
                    .to_string(),
                images,
                ..Default::default()
            },
            HtmlSection {
                heading: "Not determined by the data".to_string(),
                text: if held.is_empty() {
                    "Every free parameter is determined by the data.".to_string()
                } else {
                    format!(
                        "Held at the start values (the measurement frame, when fitted, \
                         takes up a pan zero):\n\n{}",
                        held.join("\n\n")
                    )
                },
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    write_index(&page, dir)
}
