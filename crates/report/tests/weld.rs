//! The weld charts against the plan: every series is the plan's value at the same seam
//! point, and Fig. 11 marks the plan's roots.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use planning::weld::WeldJob;
use planning::weld::figures::{SeamSeries, fig11, l_star_strip, wire_tip_path};
use planning::weld::plan::{WeldPlan, plan};

fn weld_line() -> (arm::Arm, WeldJob, WeldPlan) {
    let arm = arm::Arm::nominal();
    let text = include_str!("../../../programs/weld-line.toml");
    let job = WeldJob::from_toml_str(text, "weld-line.toml").unwrap();
    let p = plan(&arm, &job, &Default::default(), "weld-line.toml").unwrap();
    (arm, job, p)
}

#[test]
fn the_error_and_theta_series_are_the_plans_values_at_its_points() {
    let (_, job, plan) = weld_line();
    let d = SeamSeries::of(&plan);
    let [tip, theta] = report::weld::errors(&job, &plan, &d);
    let programmed = report::weld::programmed(&job, &plan, &d);
    let at = |c: &report::Chart, name: &str| -> Vec<(f64, f64)> {
        c.series
            .iter()
            .find(|s| s.name == name)
            .unwrap()
            .points
            .clone()
    };
    let want = |f: &dyn Fn(&planning::weld::plan::PointReport) -> f64| -> Vec<(f64, f64)> {
        plan.points.iter().map(|p| (p.s_m * 1e3, f(p))).collect()
    };
    assert_eq!(
        at(&tip, "stage 1, angles"),
        want(&|p| p.stage1.tip_error_m * 1e3)
    );
    assert_eq!(
        at(&tip, "final, ticks"),
        want(&|p| p.fitted.tip_error_quantised_m * 1e3)
    );
    assert_eq!(at(&theta, "final"), want(&|p| p.theta_rad[1].to_degrees()));
    assert_eq!(
        at(&theta, "stage 1"),
        want(&|p| p.theta_rad[0].to_degrees())
    );
    assert_eq!(
        at(&programmed, "at the keyframes (ticks)"),
        want(&|p| p.programmed.programmed_tip_error_m * 1e3)
    );
    // Tick by tick to the next keyframe: every point of a pass but its last.
    let inner: usize = plan.passes.iter().map(|r| r.len().saturating_sub(1)).sum();
    assert_eq!(
        at(&programmed, "to the next keyframe, tick by tick (max)").len(),
        inner
    );
}

#[test]
fn fig11_marks_the_plans_roots_and_the_strip_holds_the_curve() {
    let (arm, job, plan) = weld_line();
    let i = plan.points.len() / 2;
    let f = fig11(&arm, &job, &plan, i).unwrap();
    assert!(fig11(&arm, &job, &plan, plan.points.len()).is_none());
    let c = report::weld::fig11_chart(&f);
    let chosen = &c
        .series
        .iter()
        .find(|s| s.name == "the fit's root (chosen)")
        .unwrap()
        .points;
    assert_eq!(
        chosen,
        &vec![(plan.points[i].theta_rad[1].to_degrees(), arm.geometry.l_cl1)]
    );
    // The curve crosses l_ČL1 at the fit's θ on some branch (within the curve's step).
    let near: Vec<f64> = f
        .curve
        .iter()
        .filter(|(t, _, _)| (t - f.fitted_theta_rad).abs() < 0.02)
        .map(|(_, _, l)| (l - arm.geometry.l_cl1).abs())
        .collect();
    assert!(near.iter().any(|d| *d < 2e-3), "{near:?}");
    // The strip's rows are seam points of the plan, and its least value per row is the
    // curve's least distance from l_ČL1 there.
    let strip = l_star_strip(&arm, &job, &plan);
    let h = report::weld::strip_chart(&strip, &plan);
    assert_eq!(h.ny, strip.rows.len());
    assert_eq!(h.y0, plan.points[strip.rows[0]].s_m * 1e3);
    for (row, values) in strip.values_m.chunks(strip.bins).enumerate() {
        let least = values
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let (grip, wire) = job.grip_and_wire(plan.points[strip.rows[row]].s_m);
        let curve = planning::weld::l_star_curve(&arm, &grip, &wire, strip.bins);
        let want = curve
            .iter()
            .map(|(_, _, l)| (l - arm.geometry.l_cl1).abs())
            .fold(f64::INFINITY, f64::min);
        assert_eq!(least, want, "row {row}");
    }
}

#[test]
fn the_wire_tip_welds_on_the_seam() {
    let (arm, job, plan) = weld_line();
    let tips = wire_tip_path(&arm, &job, &plan);
    let on: Vec<_> = tips.iter().filter(|(_, w)| *w).collect();
    assert!(!on.is_empty());
    // Welding, the tip stays within the plan's largest tick-by-tick error of the seam
    // (with room for the 100 Hz sampling of the line between seam points).
    let seam = planning::weld::figures::seam_samples(&job, 2000);
    for (p, _) in on {
        let d = seam
            .iter()
            .map(|s| (s - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= plan.programmed.interpolated_tip_error_m.max + 1e-4,
            "{p:?} is {d} m off the seam"
        );
    }
}
