#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! End-to-end: the verdict of `pick-place` against a target tolerance its ticks cannot
//! meet — first in the terminal, in `--json` (the keys and their types), and first on the
//! `report` page after the arm — with the points over it counted from FK of the written
//! program's grasps and releases, and the program written all the same (exit 0, as `weld`
//! does).

mod common;

use arm::Arm;
use common::{run, stderr};
use program::Program;

/// The distance of each grasp (`X: close`) and release (`X: open`) keyframe's tool point
/// from its pick or place point in `task_text`, by FK of the program's ticks.
fn target_errors(arm: &Arm, task_text: &str, program: &Program) -> Vec<f64> {
    let task = planning::pick_place::Task::from_toml_str(task_text, "t.toml").unwrap();
    let mut out = Vec::new();
    for k in &program.keyframes {
        let Some((object, what)) = k.label.split_once(": ") else {
            continue;
        };
        let o = task.objects.iter().find(|o| o.name == object);
        let target = match (what, o) {
            ("close", Some(o)) => o.pick,
            ("open", Some(o)) => o.place,
            _ => continue,
        };
        let t = &k.ticks;
        let q = arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        let p = arm.tool_point_and_approach(&q).0;
        out.push((p - nalgebra::Vector3::from(target)).norm());
    }
    out
}

#[test]
fn a_target_tolerance_the_ticks_miss_is_planned_with_the_verdict_first_everywhere() {
    let dir = common::scratch("cli-pick-place-verdict", "tight");
    let text = std::fs::read_to_string(common::root().join("programs/stacking.toml"))
        .unwrap()
        .replace(
            "line_tolerance_m = 0.001 ",
            "target_tolerance_m = 0.0008\nline_tolerance_m = 0.001 ",
        );
    let task = dir.join("tight.toml");
    std::fs::write(&task, &text).unwrap();
    let csv = dir.join("tight.csv");
    let args = [
        "pick-place",
        task.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ];

    // The terminal: written (exit 0), the verdict first.
    let o = run(&args);
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    let arm = Arm::nominal();
    let program = Program::read(&csv, &arm).unwrap();
    let errors = target_errors(&arm, &text, &program);
    assert_eq!(errors.len(), 6);
    let over = errors.iter().filter(|&&e| e > 0.0008).count();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    // The example's ticks miss 0.8 mm at some points and meet it at others.
    assert!(over > 0 && over < 6, "{errors:?}");
    let first = out.lines().next().unwrap();
    assert!(
        first.starts_with(&format!(
            "verdict: NOT within tolerance: {over} of 6 pick and place points farther than 0.800 mm"
        )),
        "{out}"
    );
    assert!(
        out.lines()
            .nth(1)
            .unwrap()
            .contains(&format!("(worst {:.3} mm,", worst * 1e3)),
        "{out}"
    );

    // --json: the keys, their types and the same numbers.
    let o = run(&[&["--json"], &args[..]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["tolerance_m"].as_f64(), Some(0.0008));
    assert_eq!(j["meets_tolerance"].as_bool(), Some(false));
    assert_eq!(j["targets_over_tolerance"].as_u64(), Some(over as u64));
    let v = &j["verdict"];
    assert_eq!(v["meets_tolerance"].as_bool(), Some(false));
    assert_eq!(v["targets"]["count"].as_u64(), Some(6));
    assert_eq!(v["targets"]["over"].as_u64(), Some(over as u64));
    let we = v["targets"]["worst"]["error_m"].as_f64().unwrap();
    assert!((we - worst).abs() < 1e-12, "{we} vs {worst}");
    assert!(v["targets"]["worst"]["object"].is_string());
    assert!(v["targets"]["worst"]["point"].is_string());
    assert_eq!(v["lines"]["count"].as_u64(), Some(12));
    assert_eq!(v["lines"]["over"].as_u64(), Some(0));
    let c = &v["clearance"];
    assert_eq!(c["margin_m"].as_f64(), j["clearance_margin_m"].as_f64());
    assert_eq!(c["least_at_states_m"], j["least_margin_clearance_m"]);
    assert_eq!(c["proven_bound_m"], j["least_margin_bound_m"]);
    assert_eq!(c["meets"].as_bool(), Some(true));
    // The keys there were before stay.
    for key in [
        "quantisation",
        "moves",
        "meets_margin",
        "max_line_deviation_m",
    ] {
        assert!(!j[key].is_null(), "{key}");
    }

    // The page: the verdict is its first headline after the arm, in the same words.
    let page = dir.join("page");
    let o = run(&[
        "--json",
        "report",
        "--task",
        task.to_str().unwrap(),
        "--speed",
        "20",
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let headline = r["headline"].as_array().unwrap();
    assert_eq!(headline[0][0], "arm");
    assert_eq!(headline[1][0], "verdict");
    assert_eq!(
        format!("verdict: {}", headline[1][1].as_str().unwrap()),
        first
    );
    let html = std::fs::read_to_string(page.join("index.html")).unwrap();
    assert!(
        html.contains("NOT within tolerance"),
        "the page lacks the verdict"
    );
}

#[test]
fn the_committed_examples_meet_the_default_target_tolerance() {
    let dir = common::scratch("cli-pick-place-verdict", "examples");
    for (name, want) in [
        ("stacking", "1.166 mm, green pick"),
        ("stacking-tol", "0.307 mm, red place"),
    ] {
        let csv = dir.join(format!("{name}.csv"));
        let o = run(&[
            "--json",
            "pick-place",
            &format!("programs/{name}.toml"),
            "-o",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["tolerance_m"].as_f64(), Some(0.003), "{name}");
        assert_eq!(j["meets_tolerance"].as_bool(), Some(true), "{name}");
        assert_eq!(j["targets_over_tolerance"].as_u64(), Some(0), "{name}");
        let w = &j["verdict"]["targets"]["worst"];
        let text = format!(
            "{:.3} mm, {} {}",
            w["error_m"].as_f64().unwrap() * 1e3,
            w["object"].as_str().unwrap(),
            w["point"].as_str().unwrap()
        );
        assert_eq!(text, want, "{name}");
        // The plan is the committed program.
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            std::fs::read_to_string(common::root().join(format!("programs/{name}.csv"))).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn a_hostile_target_tolerance_is_refused_naming_file_line_and_key() {
    let dir = common::scratch("cli-pick-place-verdict", "hostile");
    let base = std::fs::read_to_string(common::root().join("programs/stacking.toml")).unwrap();
    for bad in ["nan", "inf", "-1", "1e308", "\"3 mm\""] {
        let text = base.replace(
            "line_tolerance_m = 0.001 ",
            &format!("target_tolerance_m = {bad}\nline_tolerance_m = 0.001 "),
        );
        let line = text
            .lines()
            .position(|l| l.starts_with("target_tolerance_m"))
            .unwrap()
            + 1;
        let task = dir.join("bad.toml");
        std::fs::write(&task, &text).unwrap();
        let csv = dir.join("bad.csv");
        let o = run(&[
            "pick-place",
            task.to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(&format!("bad.toml:{line}: `motion.target_tolerance_m`: ")),
            "{bad}: {e}"
        );
        assert!(!e.contains("panicked") && !csv.exists(), "{bad}: {e}");
    }
}
