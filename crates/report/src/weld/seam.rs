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

/// The note of a log axis whose data hold zeros.
fn zeros_note(c: &Chart) -> Option<String> {
    let zeros = c
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| p.1 <= 0.0)
        .count();
    (zeros > 0).then(|| format!("Log axis: {zeros} values of exactly 0 are not drawn."))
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

/// The wire tip's error at the seam keyframes along the seam on a linear mm axis from 0,
/// against the tolerance: with the written ticks (what the servos are commanded) and with
/// stage 1's ticks (the best of 3⁵ around its angles), the error of the angles before
/// rounding to ticks in a note (it is orders of magnitude smaller); and θ along the seam.
pub fn errors(job: &WeldJob, plan: &WeldPlan, d: &SeamSeries) -> [Chart; 2] {
    let stage1 = mm(&d.stage1_tip_ticks_m);
    let written = mm(&d.programmed_tip_m);
    let top = error_axis_top(&[&stage1, &written], job.tolerance_m * 1e3);
    let mut tip = chart(
        format!("{}: wire-tip error at the seam keyframes", job.name),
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
                "written ticks (what the servos are commanded)",
                written,
                SeriesStyle::Line,
                3,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    tip.y_range = Some((0.0, top));
    tip.notes.push(format!(
        "Before rounding to ticks (the angles): stage 1 at most {:.3} mm, the fit at most {:.1e} mm.",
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

/// The name of the programmed-error chart's series of the motion to the next keyframe.
pub const INTERPOLATED_SERIES: &str =
    "to the next keyframe, ticks interpolated without rounding (max)";

/// The programmed tip error along the seam against the tolerance (log axis), with the
/// best the searched box holds and the error of the ticks interpolated without rounding
/// to the next keyframe; the worst commanded state between keyframes in a note.
pub fn programmed(job: &WeldJob, plan: &WeldPlan, d: &SeamSeries) -> Chart {
    let mut c = chart(
        format!("{}: wire-tip error as programmed in ticks", job.name),
        "s: along the seam [mm]",
        "wire tip to seam [mm] (log)",
        vec![
            series(
                "least in the searched box (lattice bound)",
                mm(&d.lattice_bound_m),
                SeriesStyle::Hollow,
                1,
            ),
            series(
                "at the keyframes (ticks)",
                mm(&d.programmed_tip_m),
                SeriesStyle::Points,
                3,
            ),
            series(
                INTERPOLATED_SERIES,
                mm(&d.interpolated_tip_m),
                SeriesStyle::Line,
                0,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    c.y_log = true;
    c.notes.push(format!(
        "Between seam keyframes the commanded states (whole ticks) put the wire tip up to {:.3} mm off the seam (the verdict).",
        plan.verdict.worst_between_m * 1e3
    ));
    c.notes.extend(zeros_note(&c));
    c
}
