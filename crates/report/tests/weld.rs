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
        at(&tip, "stage 1, ticks (best of 3⁵ around its angles)"),
        want(&|p| p.stage1.tip_error_quantised_m * 1e3)
    );
    assert_eq!(
        at(&tip, "fit, ticks (best of 3⁵ around its angles)"),
        want(&|p| p.fitted.tip_error_quantised_m * 1e3)
    );
    assert_eq!(at(&theta, "final"), want(&|p| p.theta_rad[1].to_degrees()));
    assert_eq!(
        at(&theta, "stage 1"),
        want(&|p| p.theta_rad[0].to_degrees())
    );
    // The path error: one value per commanded seam state, FK of its ticks.
    let arm = arm::Arm::nominal();
    let path = at(&programmed, report::weld::PATH_SERIES);
    assert_eq!(path.len(), plan.path.states.len());
    for (p, s) in path.iter().zip(&plan.path.states) {
        let q =
            arm.angles_from_ticks(&[s.ticks[0], s.ticks[1], s.ticks[2], s.ticks[3], s.ticks[4]]);
        let (tip, _) = arm.tip_and_wire(&q, job.stick_out_m);
        let d = job.seam.distance_between(&tip, 0.0, job.seam.length());
        assert!((p.1 - d * 1e3).abs() < 1e-9 && (p.0 - s.s_m * 1e3).abs() < 1e-9);
    }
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
    // Welding, the tip stays within the path's largest error of the (straight) seam: the
    // fractional interpolation between two steps runs on the chord between their tips.
    let seam = planning::weld::figures::seam_samples(&job, 2000);
    for (p, _) in on {
        let d = seam
            .iter()
            .map(|s| (s - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= plan.verdict.worst_between_m + 1e-4,
            "{p:?} is {d} m off the seam"
        );
    }
}

#[test]
fn the_error_chart_plots_the_points_in_ticks_against_the_tolerance_on_a_linear_mm_axis() {
    let (_, job, plan) = weld_line();
    let d = SeamSeries::of(&plan);
    let [tip, _] = report::weld::errors(&job, &plan, &d);
    assert!(!tip.y_log, "a linear axis");
    let ((_, _), (y0, y1)) = tip.bounds();
    assert_eq!(y0, 0.0);
    let written = tip
        .series
        .iter()
        .find(|s| s.name.starts_with("fit, ticks"))
        .unwrap();
    let want: Vec<(f64, f64)> = plan
        .points
        .iter()
        .map(|p| (p.s_m * 1e3, p.fitted.tip_error_quantised_m * 1e3))
        .collect();
    assert_eq!(written.points, want);
    // Every plotted value is on the axis; the tolerance is a line at its value.
    let tol = tip
        .series
        .iter()
        .find(|s| s.name.starts_with("tolerance"))
        .unwrap();
    assert!(tol.points.iter().all(|p| p.1 == job.tolerance_m * 1e3));
    for s in &tip.series {
        assert!(
            s.points.iter().all(|p| p.1 >= 0.0 && p.1 <= y1),
            "{}",
            s.name
        );
        // No un-quantised series: those errors are orders of magnitude below the axis.
        assert!(s.points.iter().all(|p| p.1 > 1e-3), "{}", s.name);
    }
    // The continuous error is a note, with its number.
    let fit = format!("{:.1e} mm", plan.fitted.tip_error_m.max * 1e3);
    assert!(
        tip.notes.iter().any(|n| n.contains(&fit)),
        "{:?}",
        tip.notes
    );
    // The caption says what is plotted: the tip against the tolerance, no torch error.
    let caption = report::captions::caption(std::path::Path::new("errors.png"));
    assert!(!caption.contains("torch"), "{caption}");
    for word in ["rounded to ticks", "tolerance", "linear", "note"] {
        assert!(caption.contains(word), "{caption}: {word}");
    }
}

#[test]
fn the_path_error_chart_holds_every_state_on_its_linear_axis_and_names_the_verdicts_worst() {
    let (_, job, plan) = weld_line();
    let c = report::weld::programmed(&job, &plan, &SeamSeries::of(&plan));
    assert!(!c.y_log);
    let ((_, _), (y0, y1)) = c.bounds();
    assert_eq!(y0, 0.0);
    for s in &c.series {
        assert!(
            s.points.iter().all(|p| p.1 >= 0.0 && p.1 <= y1),
            "{}",
            s.name
        );
    }
    assert!(y1 >= job.tolerance_m * 1e3 && y1 >= plan.path.best_tube_m * 1e3);
    let worst = format!("{:.3} mm", plan.verdict.worst_between_m * 1e3);
    assert!(c.notes.iter().any(|n| n.contains(&worst)), "{:?}", c.notes);
}

#[test]
fn the_headline_gives_one_number_per_quantity_in_mm_each_defined() {
    let (_, job, plan) = weld_line();
    let h = report::weld::headline(&job, &plan);
    let row = |key: &str| -> &str {
        let found: Vec<&(String, String)> = h.iter().filter(|(k, _)| k.contains(key)).collect();
        assert_eq!(found.len(), 1, "one row for {key}: {h:?}");
        &found[0].1
    };
    let mm = |m: f64| format!("{:.3} mm", m * 1e3);
    let path = row("path error");
    let max_rms = format!(
        "{:.3} / {:.3} mm",
        plan.verdict.worst_between_m * 1e3,
        plan.verdict.rms_m * 1e3
    );
    assert!(path.starts_with(&max_rms), "{path}");
    assert!(row("best tube").contains(&mm(plan.path.best_tube_m)));
    assert!(row("travel speed").contains("mm/s"));
    let verdict = row("verdict");
    assert!(verdict.contains(&mm(plan.verdict.worst_between_m)));
    // Lengths in mm throughout: no value in metres.
    for (k, v) in &h {
        assert!(
            !v.split([' ', ';', '(', ')']).any(|w| w == "m"),
            "{k}: {v} is in metres"
        );
    }
    // Each term the rows use is defined in the text beside the table.
    for term in ["Path error", "Best tube", "Seam points"] {
        assert!(report::weld::TERMS.contains(term), "{term}");
    }
}

#[test]
fn the_tool_path_charts_of_a_weld_draw_the_seam_and_the_wire_tip() {
    let (arm, job, plan) = weld_line();
    let trace = program::Trace::sample(&plan.program, &arm, 20.0);
    let seam = planning::weld::figures::seam_samples(&job, 50);
    let tips: Vec<_> = wire_tip_path(&arm, &job, &plan)
        .into_iter()
        .map(|(p, _)| p)
        .collect();
    for (mut c, view) in [
        (
            report::side_view_chart(&trace, &plan.program, "w"),
            report::PathView::Side,
        ),
        (
            report::top_view_chart(&trace, &plan.program, "w"),
            report::PathView::Top,
        ),
    ] {
        report::add_weld_paths(&mut c, view, &seam, &tips);
        let find = |name: &str| c.series.iter().find(|s| s.name == name).unwrap();
        let want: Vec<(f64, f64)> = seam.iter().map(|p| view.project(p)).collect();
        assert_eq!(find("seam").points, want);
        assert_eq!(find("wire tip").points.len(), tips.len());
        // Four series, so all of them are in the legend.
        assert_eq!(c.series.len(), 4);
    }
}
