//! The weld along the seam: the wire tip as programmed against the seam (top and side
//! views), the errors and θ along the seam, and the error as programmed in ticks.

use nalgebra::Vector3;
use planning::weld::WeldJob;
use planning::weld::figures::{SeamSeries, THETA_REFERENCE};
use planning::weld::plan::WeldPlan;

use super::{chart, series};
use crate::chart::{Chart, Series, SeriesStyle};

/// The frame of a view on the seam: the seam's extent in `x` and `y` with a margin of a
/// quarter of it, at least 10 mm \[m\].
fn seam_frame(seam: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let span = |pick: fn(&(f64, f64)) -> f64| {
        let lo = seam.iter().map(pick).fold(f64::INFINITY, f64::min);
        let hi = seam.iter().map(pick).fold(f64::NEG_INFINITY, f64::max);
        let pad = (0.25 * (hi - lo)).max(0.01);
        (lo - pad, hi + pad)
    };
    (span(|p| p.0), span(|p| p.1))
}

/// The wire tip `tips` (each with whether it welds there) in top and side views with the
/// `seam`: framed on the seam, the tip coloured along the seam and grey in the air.
pub fn path_views(
    job: &WeldJob,
    tips: &[(Vector3<f64>, bool)],
    seam: &[Vector3<f64>],
) -> [Chart; 2] {
    let view = |name: &str,
                x: fn(&Vector3<f64>) -> f64,
                y: fn(&Vector3<f64>) -> f64,
                xl: &str,
                yl: &str| {
        let seam_xy: Vec<(f64, f64)> = seam.iter().map(|p| (x(p), y(p))).collect();
        let (fx, fy) = seam_frame(&seam_xy);
        // Each part as a line broken (NaN) where the other part runs; the samples at the
        // switch belong to both, so the two lines meet.
        let part = |along: bool| -> Vec<(f64, f64)> {
            tips.iter()
                .enumerate()
                .map(|(i, (p, on))| {
                    let near = |j: usize| tips.get(j).is_some_and(|t| t.1 == along);
                    if *on == along || near(i + 1) || (i > 0 && near(i - 1)) {
                        (x(p), y(p))
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                })
                .collect()
        };
        let outside = tips.iter().any(|(p, _)| {
            let (a, b) = (x(p), y(p));
            a < fx.0 || a > fx.1 || b < fy.0 || b > fy.1
        });
        let mut c = chart(
            format!("{}: wire tip as programmed, {name}", job.name),
            xl,
            yl,
            vec![
                series("seam", seam_xy, SeriesStyle::Line, 0),
                series(
                    "wire tip between passes (approach, retreat)",
                    part(false),
                    SeriesStyle::Line,
                    7,
                ),
                series(
                    "wire tip along the seam (ticks, servo motion)",
                    part(true),
                    SeriesStyle::Line,
                    1,
                ),
            ],
            true,
        );
        c.x_range = Some(fx);
        c.y_range = Some(fy);
        if outside {
            c.notes.push(
                "Framed on the seam: the approach from home and the retreat run out of the frame."
                    .to_string(),
            );
        }
        c
    };
    [
        view("top view", |p| p.x, |p| p.y, "x [m]", "y [m]"),
        view(
            "side view",
            |p| p.x.hypot(p.y),
            |p| p.z,
            "r: from the yaw axis [m]",
            "z [m]",
        ),
    ]
}

/// The tolerance as a dashed line over the seam's arc length \[mm\].
fn tolerance_line(job: &WeldJob, plan: &WeldPlan) -> Series {
    let ends = (
        plan.points.first().map_or(0.0, |p| p.s_m * 1e3),
        plan.points.last().map_or(0.0, |p| p.s_m * 1e3),
    );
    let tol = job.tolerance_m * 1e3;
    series(
        &format!("tolerance ({tol} mm)"),
        vec![(ends.0, tol), (ends.1, tol)],
        SeriesStyle::Dashed,
        7,
    )
}

/// `(s, v)` in metres as millimetres (both).
fn mm(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points.iter().map(|&(s, v)| (s * 1e3, v * 1e3)).collect()
}

/// `(s, θ)` as millimetres and degrees.
fn mm_deg(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .map(|&(s, t)| (s * 1e3, t.to_degrees()))
        .collect()
}

/// The top of a linear error axis from 0 \[mm\]: the largest value of `series` or the
/// tolerance `tol_mm`, with a margin.
fn error_axis_top(series: &[&[(f64, f64)]], tol_mm: f64) -> f64 {
    let top = series
        .iter()
        .flat_map(|s| s.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(tol_mm, f64::max);
    top * 1.08
}

/// The wire tip's error along the seam on a linear mm axis from 0, against the
/// tolerance: the fitted pose of each seam point rounded to ticks (stage 1's and the
/// fit's: what a keyframe at that point alone would give), the error of the angles before
/// rounding in a note (it is orders of magnitude smaller); and θ along the seam.
pub fn errors(job: &WeldJob, plan: &WeldPlan, d: &SeamSeries) -> [Chart; 2] {
    let stage1 = mm(&d.stage1_tip_ticks_m);
    let fitted = mm(&d.final_tip_ticks_m);
    let top = error_axis_top(&[&stage1, &fitted], job.tolerance_m * 1e3);
    let mut tip = chart(
        format!(
            "{}: wire-tip error of each seam point's pose in ticks",
            job.name
        ),
        "s: along the seam [mm]",
        "wire tip to seam point [mm]",
        vec![
            series(
                "stage 1, ticks (best of 3⁵ around its angles)",
                stage1,
                SeriesStyle::Line,
                1,
            ),
            series(
                "fit, ticks (best of 3⁵ around its angles)",
                fitted,
                SeriesStyle::Line,
                3,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    tip.y_range = Some((0.0, top));
    tip.notes.push(format!(
        "Before rounding to ticks (the angles): stage 1 at most {:.3} mm, the fit at most {:.1e} mm. The program follows the path of the path-error chart instead.",
        plan.stage1.tip_error_m.max * 1e3,
        plan.fitted.tip_error_m.max * 1e3
    ));
    let mut theta = chart(
        format!("{}: gripper direction θ along the seam", job.name),
        "s: along the seam [mm]",
        "θ [deg]",
        vec![
            series(
                "stage 1",
                mm_deg(&d.stage1_theta_rad),
                SeriesStyle::Hollow,
                0,
            ),
            series("final", mm_deg(&d.final_theta_rad), SeriesStyle::Line, 2),
        ],
        false,
    );
    theta.notes.push(THETA_REFERENCE.to_string());
    [tip, theta]
}

/// The name of the path-error chart's series of the commanded states.
pub const PATH_SERIES: &str = "every commanded state (written ticks)";

/// The path error along the seam against the tolerance (linear mm axis from 0): the wire
/// tip's distance from the seam at every commanded state, and each pass's best tube;
/// the worst, the RMS and the wire angle in a note.
pub fn programmed(job: &WeldJob, plan: &WeldPlan, d: &SeamSeries) -> Chart {
    let path = mm(&d.path_m);
    let tube = mm(&d.best_tube_m);
    let top = error_axis_top(&[&path, &tube], job.tolerance_m * 1e3);
    let mut c = chart(
        format!(
            "{}: path error, the wire tip at every commanded state",
            job.name
        ),
        "s: along the seam, nearest point [mm]",
        "wire tip to seam [mm]",
        vec![
            series(PATH_SERIES, path, SeriesStyle::Points, 3),
            series(
                "best tube the ticks allow (per pass)",
                tube,
                SeriesStyle::Line,
                1,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    c.y_range = Some((0.0, top));
    let v = &plan.verdict;
    c.notes.push(format!(
        "{} commanded states: worst {:.3} mm, RMS {:.3} mm off the seam; the wire at most {:.2}° from the torch direction{}.",
        v.states,
        v.worst_between_m * 1e3,
        v.rms_m * 1e3,
        v.worst_wire_rad.to_degrees(),
        if job.cone_rad > 0.0 {
            format!(" (cone {:.1}°)", job.cone_rad.to_degrees())
        } else {
            String::new()
        }
    ));
    c
}
