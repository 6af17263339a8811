//! The charts and the per-point table of a weld plan, from the data of
//! [`planning::weld::figures`]: the paper's Fig. 11 for one point and as a heat strip over
//! the seam, the six inputs, the wire-tip path against the seam, the errors and θ along
//! the seam; and the weld's headline numbers.

mod chain;
mod fig11;
mod points;
mod seam;

use std::path::{Path, PathBuf};

use arm::Arm;
use planning::weld::WeldJob;
use planning::weld::figures::{self, SeamSeries};
use planning::weld::plan::WeldPlan;

use crate::chart::{Chart, Series, SeriesStyle};
use crate::error::ReportError;
use crate::heatmap::render_heatmap;
use crate::render::render;

pub use chain::chain_weld_charts;
pub use fig11::{fig11_chart, strip_chart};
pub use points::{TERMS, headline, path_csv, points_csv};
pub use seam::{PATH_SERIES, errors, path_views, programmed};

/// Chart size \[px\].
pub const SIZE: (u32, u32) = (1000, 600);
/// Seam samples of the path views.
const SEAM_SAMPLES: usize = 400;

pub(crate) fn series(
    name: &str,
    points: Vec<(f64, f64)>,
    style: SeriesStyle,
    color: usize,
) -> Series {
    Series {
        name: name.to_string(),
        points,
        style,
        color,
    }
}

pub(crate) fn chart(
    title: String,
    x: &str,
    y: &str,
    series: Vec<Series>,
    equal_aspect: bool,
) -> Chart {
    Chart {
        title,
        x_label: x.to_string(),
        y_label: y.to_string(),
        series,
        y_range: None,
        equal_aspect,
        ..Chart::default()
    }
}

/// Writes every chart (PNG and SVG) and points.csv into `dir` (which exists); returns the
/// files. Fig. 11 is drawn at seam point `fig11_point` (the middle one when `None`).
/// Nothing is drawn for a plan without points.
pub fn write(
    arm: &Arm,
    job: &WeldJob,
    plan: &WeldPlan,
    fig11_point: Option<usize>,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    if plan.points.is_empty() {
        return Ok(files);
    }
    let i = fig11_point.unwrap_or(plan.points.len() / 2);
    let f = figures::fig11(arm, job, plan, i).ok_or(ReportError::NoSuchPoint {
        point: i,
        points: plan.points.len(),
    })?;
    files.extend(render(&fig11_chart(&f), &dir.join("fig11-l-star"), SIZE)?);
    files.extend(render_heatmap(
        &strip_chart(&figures::l_star_strip(arm, job, plan), plan),
        &dir.join("l-star-strip"),
        SIZE,
    )?);
    files.extend(render(
        &crate::inputs_chart(&plan.program, &job.name),
        &dir.join("inputs"),
        SIZE,
    )?);
    let tips = figures::wire_tip_path(arm, job, plan);
    let seam = figures::seam_samples(job, SEAM_SAMPLES);
    let [top, side] = path_views(job, &tips, &seam);
    files.extend(render(&top, &dir.join("wire-top"), SIZE)?);
    files.extend(render(&side, &dir.join("wire-side"), SIZE)?);
    let series = SeamSeries::of(plan);
    let [tip, theta] = errors(job, plan, &series);
    files.extend(render(&tip, &dir.join("errors"), SIZE)?);
    files.extend(render(&theta, &dir.join("theta"), SIZE)?);
    files.extend(render(
        &programmed(job, plan, &series),
        &dir.join("programmed-error"),
        SIZE,
    )?);
    let csv = dir.join("points.csv");
    std::fs::write(&csv, points_csv(job, plan)).map_err(|source| ReportError::Io {
        file: csv.display().to_string(),
        source,
    })?;
    files.push(csv);
    let csv = dir.join("path.csv");
    std::fs::write(&csv, path_csv(plan)).map_err(|source| ReportError::Io {
        file: csv.display().to_string(),
        source,
    })?;
    files.push(csv);
    Ok(files)
}
