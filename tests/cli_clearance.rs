#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! End-to-end: the clearance verdict of `pick-place` around the wall scene, the same in the
//! terminal, in `--json` and on the `report` page, with the scene's boxes by their names.

mod common;

use common::{run, stderr};

fn mm(x: f64) -> String {
    format!("{:.1}", x * 1e3)
}

#[test]
fn the_wall_scene_verdict_agrees_between_json_terminal_and_page() {
    let dir = common::scratch("cli-clearance", "wall");
    let csv = dir.join("w.csv");
    let args = [
        "pick-place",
        "programs/stacking.toml",
        "--scene",
        "programs/wall-scene.toml",
        "-o",
        csv.to_str().unwrap(),
    ];
    let o = run(&[&args[..], &["--json"]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let margin = j["clearance_margin_m"].as_f64().unwrap();
    let at_states = j["least_margin_clearance_m"].as_f64().unwrap();
    let bound = j["least_margin_bound_m"].as_f64().unwrap();
    assert_eq!(margin, 0.005);
    assert!(bound >= margin && at_states >= bound, "{bound} {at_states}");
    assert_eq!(j["meets_margin"], serde_json::json!(true));
    // Each move's verdict, and the program's least values are the least of the moves'.
    let moves = j["moves"].as_array().unwrap();
    let least = |key: &str| {
        moves
            .iter()
            .filter_map(|m| m[key].as_f64())
            .fold(f64::INFINITY, f64::min)
    };
    assert_eq!(least("margin_clearance_m"), at_states);
    assert_eq!(least("margin_bound_m"), bound);
    assert!(
        moves
            .iter()
            .all(|m| m["meets_margin"] == serde_json::json!(true))
    );
    // The wall by its name, nowhere `box 1`.
    let scene = j["scene"].as_array().unwrap();
    assert_eq!(scene.len(), 1);
    assert_eq!(scene[0]["box"], "wall");
    let wall = scene[0]["clearance_m"].as_f64().unwrap();
    assert!(wall >= margin);
    let text = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(!text.contains("box 1"), "{text}");
    // The terminal says the same.
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let line = format!(
        "clearance from scene boxes and other objects: {} mm at the nearest commanded state, at least {} mm between states (margin 5.0 mm;",
        mm(at_states),
        mm(bound)
    );
    assert!(out.contains(&line), "{out}");
    assert!(out.contains("scene box  smallest clearance [mm]"), "{out}");
    // The page too: the verdict, the scene and the wall's least clearance.
    let page_dir = dir.join("page");
    let o = run(&[
        "report",
        "--task",
        "programs/stacking.toml",
        "--scene",
        "programs/wall-scene.toml",
        "-o",
        page_dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let html = std::fs::read_to_string(page_dir.join("index.html")).unwrap();
    for want in [
        format!(
            "kept: {} mm at the nearest commanded state, at least {} mm between states (margin 5.0 mm",
            mm(at_states),
            mm(bound)
        ),
        "`wall`".to_string(),
        "smallest clearance to scene box `wall`".to_string(),
        format!("{} mm (", mm(wall)),
    ] {
        assert!(html.contains(&want), "the page lacks {want:?}");
    }
}
