//! The limits page's figures and numbers against the what-if they are drawn from: every
//! point of the signed section agrees with the two reaches at its azimuth, every ring
//! with their coverages, the reach over azimuth integrates to the volumes, the curve
//! charts and the JSON hold the curves, and the sensitivity is the curves' reading.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::PI;

use arm::{Arm, Joint};
use planning::limits::{Bound, LimitChange, PointChange, Tuning};
use planning::workspace::{MapSpec, Obstacles};

fn spec() -> MapSpec {
    MapSpec {
        resolution_m: 0.03,
        directions: 20,
        pitch_step_rad: 6f64.to_radians(),
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        },
    }
}

/// The elbow's range cut by a quarter at one end and the shoulder's model max at 60°:
/// cells are lost and rings narrowed.
fn tuning() -> Tuning {
    let arm = Arm::nominal();
    let s = arm.joints[Joint::Elbow.index()].servo;
    let changes = [
        LimitChange {
            joint: Joint::Elbow,
            bound: Bound::Min,
            tick: s.min + (s.max - s.min) / 4,
            asked_deg: None,
        },
        LimitChange::parse(&arm, "shoulder.max=60", true).unwrap(),
    ];
    Tuning::run(&arm, &spec(), &changes, true, &|| {}).unwrap()
}

#[test]
fn every_point_of_the_section_agrees_with_the_two_reaches_at_its_azimuth() {
    let t = tuning();
    let (before, after) = (&t.before, &t.after);
    let h = report::limits::section(&Arm::nominal(), before, after);
    assert_eq!((h.nx, h.ny), (2 * before.nr, before.nz));
    let mut counts = std::collections::HashMap::new();
    for iz in 0..before.nz {
        for c in 0..h.nx {
            let x = h.x0 + c as f64 * h.dx;
            let (ir, theta) = if x < 0.0 {
                (
                    ((-x - before.r0_m) / before.spec.resolution_m).round() as usize,
                    PI,
                )
            } else {
                (
                    ((x - before.r0_m) / before.spec.resolution_m).round() as usize,
                    0.0,
                )
            };
            // The column is drawn at its cell's centre, on its side of the axis.
            let (r, z) = before.center(ir, iz);
            assert!((x.abs() - r).abs() < 1e-9, "column {c}: x {x}, r {r}");
            assert!((h.y0 + iz as f64 * h.dy - z).abs() < 1e-12);
            let i = iz * before.nr + ir;
            let (b, a) = (
                before.cells[i].reachable_at(theta),
                after.cells[i].reachable_at(theta),
            );
            let (cb, ca) = (before.cells[i].coverage_rad, after.cells[i].coverage_rad);
            let want = match (b, a) {
                (false, false) => None,
                (true, false) => Some(PointChange::Lost),
                (false, true) => Some(PointChange::Gained),
                (true, true) if ca < cb * (1.0 - 1e-9) => Some(PointChange::Fewer),
                (true, true) if ca > cb * (1.0 + 1e-9) => Some(PointChange::More),
                (true, true) => Some(PointChange::Same),
            };
            let drawn = h.values[iz * h.nx + c];
            assert_eq!(
                drawn,
                want.map(report::limits::section_value),
                "({c}, {iz})"
            );
            if let Some(v) = drawn {
                *counts.entry(v as i64).or_insert(0usize) += 1;
            }
        }
    }
    assert!(counts.get(&-2).copied().unwrap_or(0) > 0, "points are lost");
    // The legend counts what is drawn, and no category is the background's white.
    for cat in &h.categories {
        let n = counts.get(&(cat.value as i64)).copied().unwrap_or(0);
        assert!(cat.name.ends_with(&format!("({n} points)")), "{}", cat.name);
        assert_ne!(cat.color, (255, 255, 255));
    }
}

#[test]
fn every_ring_shows_the_azimuths_it_loses() {
    let t = tuning();
    let h = report::limits::rings(&Arm::nominal(), &t.before, &t.after);
    let mut narrowed = 0;
    for (i, v) in h.values.iter().enumerate() {
        let (b, a) = (&t.before.cells[i], &t.after.cells[i]);
        match v {
            None => assert!(!b.reachable() && !a.reachable()),
            Some(d) => {
                assert!((d - (b.coverage_rad - a.coverage_rad).to_degrees()).abs() < 1e-9);
                if b.reachable() && a.reachable() && *d > 1e-6 {
                    narrowed += 1;
                }
            }
        }
    }
    assert_eq!(narrowed, t.comparison.cells_narrowed);
    assert!(narrowed > 0);
}

#[test]
fn the_reach_over_azimuth_integrates_to_the_volumes_from_zero() {
    let t = tuning();
    let c = report::limits::azimuths(&t.before, &t.after, &t.comparison);
    for (series, map) in c.series.iter().zip([&t.before, &t.after]) {
        assert_eq!(series.points.len(), report::limits::AZIMUTH_BINS);
        // cm³ per degree, over 1° bins.
        let integral: f64 = series.points.iter().map(|p| p.1).sum::<f64>() * 1e-6;
        let v = map.summary().volume_m3;
        assert!((integral - v).abs() < 0.01 * v, "{integral} vs {v}");
        assert!(
            series.name.contains(&format!("{v:.4} m³")),
            "{}",
            series.name
        );
    }
    assert_eq!(c.y_range.map(|r| r.0), Some(0.0));
}

#[test]
fn each_curve_chart_draws_its_joints_two_curves_in_model_degrees() {
    let t = tuning();
    let curves = t.curves.as_ref().unwrap();
    for joint in Joint::ALL {
        let chart = report::limits::curve_chart(&t.after_arm, curves, joint);
        let mine: Vec<_> = curves.curves.iter().filter(|c| c.joint == joint).collect();
        assert_eq!(chart.series.len(), 3);
        for (s, c) in chart.series.iter().zip(&mine) {
            assert_eq!(s.points.len(), c.ticks.len());
            for ((x, y), (&tick, &v)) in s.points.iter().zip(c.ticks.iter().zip(&c.volume_m3)) {
                let deg = t.after_arm.joints[joint.index()]
                    .angle(f64::from(tick))
                    .to_degrees();
                assert_eq!((*x, *y), (deg, v));
            }
            let model = c.change(c.current).model_bound(&t.after_arm);
            assert!(
                s.name.starts_with(&format!("model {}", model.name())),
                "{}",
                s.name
            );
        }
        // The current limits, on their curves.
        let marks = &chart.series[2].points;
        assert_eq!(marks.len(), 2);
        for (m, c) in marks.iter().zip(&mine) {
            assert_eq!(m.1, c.volume_at(c.current).unwrap());
        }
    }
}

#[test]
fn the_json_holds_the_changes_both_ways_the_sensitivity_and_the_curves() {
    let t = tuning();
    let arm = Arm::nominal();
    let lines = ["t.toml: object `red` pick becomes reachable".to_string()];
    let page = |show_curves| report::limits::Limits {
        arm: &arm,
        tuning: &t,
        sensitivity_step: 5,
        show_curves,
        checked: &[],
        task_lines: &lines,
    };
    let l = page(true);
    let j = l.to_json();
    // Both ways: the elbow's servo min is its model max (sign −1).
    let c = &j["changes"][0];
    assert_eq!(
        (&c["joint"], &c["bound"], &c["servo_bound"]),
        (
            &serde_json::json!("elbow"),
            &serde_json::json!("max"),
            &serde_json::json!("min"),
        )
    );
    let shoulder = &j["changes"][1];
    assert_eq!(shoulder["bound"], "max");
    assert_eq!(shoulder["asked_deg"], 60.0);
    let cmp = &t.comparison;
    assert_eq!(j["cells_lost"].as_u64(), Some(cmp.cells_lost as u64));
    assert_eq!(j["volume_lost_m3"], cmp.volume_lost_m3);
    assert_eq!(j["before"]["volume_m3"], t.before.summary().volume_m3);
    assert_eq!(j["after"]["volume_m3"], t.after.summary().volume_m3);
    assert_eq!(j["task_points"][0], lines[0]);
    // The sensitivity is the curves' reading at the changed limits.
    let curves = &t.curves.as_ref().unwrap().curves;
    let sens = j["sensitivity"].as_array().unwrap();
    assert_eq!(sens.len(), 10);
    for (s, c) in sens.iter().zip(curves) {
        let (ticks, per_tick) = c.sensitivity(5);
        assert_eq!(s["ticks"], ticks);
        assert_eq!(s["volume_per_tick_m3"], per_tick);
        assert_eq!(s["tick"], c.current);
        assert_eq!(s["servo_bound"], c.bound.name());
    }
    // The shoulder's changed max, relaxed: volume comes back.
    let shoulder_max = sens
        .iter()
        .find(|s| s["joint"] == "shoulder" && s["bound"] == "max")
        .unwrap();
    assert!(shoulder_max["volume_per_tick_m3"].as_f64().unwrap() > 0.0);
    // The curves, with --curves only.
    let js = j["curves"].as_array().unwrap();
    assert_eq!(js.len(), 10);
    for (jc, c) in js.iter().zip(curves) {
        assert_eq!(jc["ticks"].as_array().unwrap().len(), c.ticks.len());
        assert_eq!(jc["volume_m3"][0], c.volume_m3[0]);
        assert_eq!(jc["current_tick"], c.current);
    }
    assert!(page(false).to_json()["curves"].is_null());
    // The reach over azimuth, as the chart draws it.
    let chart = report::limits::azimuths(&t.before, &t.after, cmp);
    let r = &j["reach_over_azimuth"];
    for (k, key) in ["before_cm3_per_deg", "after_cm3_per_deg"]
        .into_iter()
        .enumerate()
    {
        let got: Vec<f64> = r[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let want: Vec<f64> = chart.series[k].points.iter().map(|p| p.1).collect();
        assert_eq!(got, want, "{key}");
    }
    assert_eq!(
        r["deg"].as_array().unwrap().len(),
        report::limits::AZIMUTH_BINS
    );
    // In words: the grid first, then the volumes and the cells.
    let words = l.summary_lines();
    assert_eq!(
        words[0],
        format!("grid: {}", report::limits::grid_line(&t.before))
    );
    assert!(
        words[3].starts_with(&format!("cells lost: {},", cmp.cells_lost)),
        "{}",
        words[3]
    );
}
