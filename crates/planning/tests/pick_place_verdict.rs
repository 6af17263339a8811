//! The pick-and-place verdict, checked against numbers measured here: the tool point of
//! the written program's grasp and release keyframes (the keyframes labelled `close` and
//! `open`, where the arm stands at the pick and place points) by FK of their ticks, not
//! the summary's; a tolerance below the worst error flips the verdict and counts exactly
//! the points beyond it; the task key's hostile values are refused with file, line and
//! key.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::Arm;
use planning::pick_place::{DEFAULT_TARGET_TOLERANCE_M, Plan, Task, plan};
use program::Program;

fn task_text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../programs")
            .join(name),
    )
    .unwrap()
}

fn stacking() -> Task {
    Task::from_toml_str(&task_text("stacking.toml"), "stacking.toml").unwrap()
}

/// Per object, the distance of the tool point of the grasp (`X: close`) and the release
/// (`X: open`) keyframes from its pick and place points, by FK of the written ticks:
/// `(object, point, error [m])`, in program order.
fn target_errors(arm: &Arm, task: &Task, program: &Program) -> Vec<(String, &'static str, f64)> {
    let mut out = Vec::new();
    for k in &program.keyframes {
        let Some((object, what)) = k.label.split_once(": ") else {
            continue;
        };
        let point = match what {
            "close" => "pick",
            "open" => "place",
            _ => continue,
        };
        let o = task.objects.iter().find(|o| o.name == object).unwrap();
        let target = if point == "pick" { o.pick } else { o.place };
        let t = &k.ticks;
        let q = arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        let p = arm.tool_point_and_approach(&q).0;
        let e = ((p.x - target[0]).powi(2) + (p.y - target[1]).powi(2) + (p.z - target[2]).powi(2))
            .sqrt();
        out.push((object.to_string(), point, e));
    }
    out
}

fn planned(task: &Task) -> (Arm, Plan) {
    let arm = Arm::nominal();
    let p = plan(task, &arm, "stacking.toml").unwrap();
    (arm, p)
}

#[test]
fn the_verdict_is_what_fk_of_the_written_grasps_and_releases_gives() {
    let task = stacking();
    assert_eq!(task.motion.target_tolerance_m, DEFAULT_TARGET_TOLERANCE_M);
    let (arm, p) = planned(&task);
    let v = &p.summary.verdict;
    let errors = target_errors(&arm, &task, &p.program);
    // One grasp and one release per object.
    assert_eq!(errors.len(), 2 * task.objects.len());
    assert_eq!(v.targets, errors.len());
    let (wo, wp, we) = errors
        .iter()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .cloned()
        .unwrap();
    let w = v.worst_target.as_ref().unwrap();
    assert_eq!((w.object.as_str(), w.point), (wo.as_str(), wp));
    assert!((w.error_m - we).abs() < 1e-12, "{} vs {we}", w.error_m);
    // The committed example keeps the default tolerance (1.166 mm at the green pick).
    assert!(we < DEFAULT_TARGET_TOLERANCE_M && we > 1e-4, "{we}");
    assert_eq!(v.targets_over_tolerance, 0);
    assert!(v.meets_tolerance);
    // Every descent and lift: 2 per grasp and 2 per release, the worst the planner's.
    assert_eq!(v.lines, 4 * task.objects.len());
    assert_eq!(v.worst_line_deviation_m, p.summary.max_line_deviation_m);
    assert!(v.worst_line_deviation_m <= task.motion.line_tolerance_m);
    // The clearance part is the program check's.
    assert_eq!(v.least_clearance_bound_m, p.summary.least_margin_bound_m);
    assert!(v.clearance_meets_margin);
}

#[test]
fn a_tolerance_below_the_worst_error_flips_the_verdict_and_counts_the_points_beyond() {
    let mut task = stacking();
    let (arm, before) = planned(&task);
    let mut errors: Vec<f64> = target_errors(&arm, &task, &before.program)
        .iter()
        .map(|e| e.2)
        .collect();
    errors.sort_by(f64::total_cmp);
    // Between the 3rd and 4th smallest: exactly 3 points beyond it.
    let tol = (errors[2] + errors[3]) / 2.0;
    assert!(errors[2] < errors[3]);
    task.motion.target_tolerance_m = tol;
    let (_, after) = planned(&task);
    // The tolerance judges the plan; it does not change it.
    assert_eq!(after.program, before.program);
    let v = &after.summary.verdict;
    assert!(!v.meets_tolerance);
    assert_eq!(
        v.targets_over_tolerance,
        errors.iter().filter(|&&e| e > tol).count()
    );
    assert_eq!(v.targets_over_tolerance, 3);
    let text = v.to_string();
    assert!(
        text.starts_with("verdict: NOT within tolerance: 3 of 6 pick and place points"),
        "{text}"
    );
    let doc = after.summary.to_json(&task);
    assert_eq!(doc["meets_tolerance"], serde_json::json!(false));
    assert_eq!(doc["targets_over_tolerance"], serde_json::json!(3));
    assert_eq!(doc["tolerance_m"].as_f64(), Some(tol));
    assert_eq!(doc["verdict"]["targets"]["over"], serde_json::json!(3));
    assert_eq!(
        doc["verdict"]["clearance"]["meets"],
        serde_json::json!(true)
    );
    // At the worst error itself the points are within (the tolerance is inclusive).
    task.motion.target_tolerance_m = errors[5];
    let (_, at) = planned(&task);
    assert!(at.summary.verdict.meets_tolerance);
    assert_eq!(at.summary.verdict.targets_over_tolerance, 0);
}

#[test]
fn hostile_target_tolerances_are_refused_with_file_line_and_key() {
    let text = task_text("stacking.toml");
    let with = |value: &str| {
        text.replace(
            "line_tolerance_m = 0.001 ",
            &format!("target_tolerance_m = {value}\nline_tolerance_m = 0.001 "),
        )
    };
    // The key's line in the file.
    let line = with("0")
        .lines()
        .position(|l| l.starts_with("target_tolerance_m"))
        .unwrap()
        + 1;
    for bad in [
        "nan", "inf", "-inf", "-1", "1e308", "0.0501", "\"3 mm\"", "true",
    ] {
        let e = Task::from_toml_str(&with(bad), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("t.toml:{line}: ")), "{bad}: {e}");
        assert!(e.contains("`motion.target_tolerance_m`"), "{bad}: {e}");
    }
    for (ok, want) in [
        ("1e-320", 1e-320),
        ("0", 0.0),
        ("0.05", 0.05),
        ("0.0005", 0.0005),
    ] {
        let t = Task::from_toml_str(&with(ok), "t.toml").unwrap();
        assert_eq!(t.motion.target_tolerance_m, want, "{ok}");
    }
}
