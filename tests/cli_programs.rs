//! End-to-end tests of the program commands of the `pioneer-arm` binary: `pick-place`
//! (summary, JSON, the written file, refusal to write an unplannable task) and `simulate`
//! (charts, constraint violations, invalid programs, bad flags), with their exit codes.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::{Path, PathBuf};
use std::process::Output;

use arm::Arm;
use planning::pick_place::{Task, plan};
use serde_json::Value;

mod common;

use common::{root, run, stderr};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("cli-programs", name)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stacking_plan() -> planning::pick_place::Plan {
    let text = std::fs::read_to_string(root().join("programs/stacking.toml")).unwrap();
    let task = Task::from_toml_str(&text, "programs/stacking.toml").unwrap();
    plan(&task, &Arm::nominal(), "stacking.toml").unwrap()
}

#[test]
fn pick_place_writes_the_example_program_and_prints_its_summary() {
    let dir = scratch("pick-place");
    let out = dir.join("s.csv");
    let o = run(&["pick-place", "programs/stacking.toml", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = std::fs::read_to_string(&out).unwrap();
    let committed = std::fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    assert!(
        written == committed,
        "the written program differs from programs/stacking.csv"
    );

    let text = stdout(&o);
    let sum = stacking_plan().summary;
    assert!(
        text.contains(&format!(
            "program: {} ({} keyframes)",
            out.display(),
            sum.keyframes
        )) && text.ends_with(&format!("\nwrote {}\n", out.display())),
        "{text}"
    );
    assert!(
        text.contains(&format!("cycle time: {:.3} s", sum.cycle_time_s)),
        "{text}"
    );
    assert!(text.contains("cycle time: 34.854 s"), "{text}");
    let (lim, t) = &sum.pace[0];
    assert!(
        text.contains(&format!(
            "pace set by: {lim} for {t:.3} s of {:.3} s",
            sum.cycle_time_s
        )),
        "{text}"
    );
    assert!(
        text.contains(&format!("within {:.3} mm", sum.max_line_deviation_m * 1e3)),
        "{text}"
    );
    let worst = sum.worst_quantisation().unwrap();
    assert!(
        text.contains(&format!(
            "{:.3} mm ({} {})",
            worst.error_m * 1e3,
            worst.object,
            worst.point
        )),
        "{text}"
    );
    // The margin table: one row per servo with its margin and where it is smallest.
    for m in &sum.margins {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(m.servo.name()))
            .unwrap_or_else(|| panic!("no row for {}: {text}", m.servo));
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[1], m.ticks.to_string(), "{row}");
        assert!(row.trim_end().ends_with(&m.at), "{row}");
    }
}

#[test]
fn pick_place_json_gives_the_same_numbers() {
    let dir = scratch("pick-place-json");
    let out = dir.join("s.csv");
    let o = run(&[
        "--json",
        "pick-place",
        "programs/stacking.toml",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", stdout(&o)));
    let sum = stacking_plan().summary;
    assert_eq!(v["program"], s(&out));
    assert_eq!(v["cycle_time_s"].as_f64(), Some(sum.cycle_time_s));
    assert_eq!(v["cycle_time_s"].as_f64(), Some(34.854));
    assert_eq!(v["keyframes"].as_u64(), Some(sum.keyframes as u64));
    assert_eq!(
        v["max_line_deviation_m"].as_f64(),
        Some(sum.max_line_deviation_m)
    );
    assert_eq!(
        v["min_transfer_height_m"].as_f64(),
        Some(sum.min_transfer_height_m)
    );
    let pace = v["pace"].as_array().unwrap();
    assert_eq!(pace.len(), sum.pace.len());
    for (j, (lim, t)) in pace.iter().zip(&sum.pace) {
        assert_eq!(j["limiter"], lim.to_string());
        assert_eq!(j["time_s"].as_f64(), Some(*t));
    }
    let margins = v["margins"].as_array().unwrap();
    assert_eq!(margins.len(), 6);
    for (j, m) in margins.iter().zip(&sum.margins) {
        assert_eq!(j["servo"], m.servo.name());
        assert_eq!(j["ticks"].as_u64(), Some(u64::from(m.ticks)));
        assert_eq!(j["at"], m.at.as_str());
    }
    let q = v["quantisation"].as_array().unwrap();
    assert_eq!(q.len(), sum.quantisation.len());
    for (j, e) in q.iter().zip(&sum.quantisation) {
        assert_eq!(
            (j["object"].as_str(), j["point"].as_str()),
            (Some(e.object.as_str()), Some(e.point))
        );
        assert_eq!(j["error_m"].as_f64(), Some(e.error_m));
    }
    // The same file as without --json.
    let committed = std::fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    assert!(std::fs::read_to_string(&out).unwrap() == committed);
}

#[test]
fn an_unreachable_task_exits_1_names_the_object_and_writes_nothing() {
    // A valid task the arm cannot do is "no solution" (exit 1), as for `weld`; it was
    // exit 2, as if the input were malformed.
    let dir = scratch("unreachable");
    let text = std::fs::read_to_string(root().join("programs/stacking.toml"))
        .unwrap()
        .replace("pick = [0.275, -0.03, 0.010]", "pick = [0.6, 0.0, 0.010]");
    let task = dir.join("far.toml");
    std::fs::write(&task, &text).unwrap();
    let out = dir.join("far-out.csv");
    let o = run(&["pick-place", s(&task), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("`green`") && err.contains("out of reach"),
        "{err}"
    );
    assert!(err.contains("pick point (0.6000, 0.0000, 0.0100)"), "{err}");
    assert!(
        !out.exists(),
        "a program was written for an unplannable task"
    );
    // Nor at the default path.
    let o = run(&["pick-place", s(&task)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        !dir.join("far.csv").exists(),
        "a program was written at the default path"
    );
}

/// The files a command says it wrote (`wrote PATH` lines).
fn chart_files(text: &str) -> Vec<PathBuf> {
    text.lines()
        .filter_map(|l| l.strip_prefix("wrote "))
        .map(PathBuf::from)
        .collect()
}

#[test]
fn simulate_charts_the_example_and_exits_0() {
    let dir = scratch("simulate");
    let sim = dir.join("sim");
    let o = run(&["simulate", "programs/stacking.csv", "--out", s(&sim)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("34 keyframes, 34.854 s, sampled at 100 Hz"),
        "{text}"
    );
    assert!(
        text.contains("12 runs") && text.contains("within the 1.000 mm tolerance"),
        "{text}"
    );
    // The transfers are checked for collisions by the planner, not held above a height.
    assert!(text.contains("clearance: no moves ask for it"), "{text}");
    let files = chart_files(&text);
    let mut names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "inputs.png",
            "inputs.svg",
            "path-side.png",
            "path-side.svg",
            "path-top.png",
            "path-top.svg"
        ]
    );
    for f in &files {
        assert_eq!(f.parent(), Some(sim.as_path()), "{}", f.display());
        let bytes = std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        if f.extension().unwrap() == "png" {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        } else {
            assert!(String::from_utf8(bytes).unwrap().contains("<svg"));
        }
    }
    // --json lists the same charts.
    let o = run(&[
        "--json",
        "simulate",
        "programs/stacking.csv",
        "--out",
        s(&sim),
        "--rate",
        "50",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["charts"].as_array().unwrap().len(), 6);
    assert_eq!(v["rate_hz"].as_f64(), Some(50.0));
    assert_eq!(v["lines"].as_array().unwrap().len(), 12);
}

/// A program whose one move swings the tool down between two keyframes at the same
/// height (the wrist pitch turns the tool through straight down).
fn dipping_program(required_z: f64) -> String {
    format!(
        "{}\n# arm: Pioneer Arm (nominal)\n{}\n\
         0.000,127,177,227,127,127,127,start\n\
         2.000,127,177,227,127,27,127,swing [above {required_z}]\n",
        program::MAGIC,
        program::HEADER
    )
}

#[test]
fn simulate_exits_1_when_a_move_dips_below_its_height() {
    let dir = scratch("dip");
    let path = dir.join("dip.csv");
    // The ends are at −0.0228 m, the lowest point at −0.0560 m.
    std::fs::write(&path, dipping_program(-0.03)).unwrap();
    let o = run(&["simulate", s(&path), "--out", s(&dir.join("charts"))]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("clearance violated: swing [above -0.03] dips to -0.0560 m, below -0.0300 m"),
        "{text}"
    );
    // The same program with a height it keeps exits 0.
    std::fs::write(&path, dipping_program(-0.06)).unwrap();
    let o = run(&["simulate", s(&path), "--out", s(&dir.join("charts"))]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(!stdout(&o).contains("violated"));
}

#[test]
fn simulate_exits_1_when_a_line_strays_beyond_the_tolerance() {
    let dir = scratch("arc");
    let path = dir.join("arc.csv");
    let text = format!(
        "{}\n# line-tolerance-m: 0.001\n{}\n\
         0.000,100,150,200,127,60,127,start\n\
         1.000,150,150,200,127,60,127,turn [line]\n",
        program::MAGIC,
        program::HEADER
    );
    std::fs::write(&path, text).unwrap();
    let o = run(&["simulate", s(&path), "--out", s(&dir.join("charts"))]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("over the 1.000 mm tolerance"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn simulate_exits_2_on_an_invalid_program_naming_file_and_line() {
    let dir = scratch("invalid");
    let path = dir.join("bad.csv");
    let text = std::fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    assert!(lines[11].starts_with("2.705,163,152,220,"), "{}", lines[11]);
    lines[11] = lines[11].replacen("2.705,163,152,220,", "2.705,163,152,240,", 1); // elbow above max
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let charts = dir.join("charts");
    let o = run(&["simulate", s(&path), "--out", s(&charts)]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(err.contains(&format!("{}:12:", path.display())), "{err}");
    assert!(err.contains("`elbow`"), "{err}");
    assert!(!charts.exists(), "charts drawn for an invalid program");
}

#[test]
fn simulate_rejects_a_rate_outside_what_the_servos_resolve() {
    // --rate 1e308 hung; -1 got clap's hint to write `-- -1`.
    let dir = scratch("rate");
    for rate in ["0", "-5", "NaN", "inf", "1e308", "1e-320", "-0"] {
        let charts = dir.join(format!("charts-{rate}"));
        let o = run(&[
            "simulate",
            "programs/stacking.csv",
            "--rate",
            rate,
            "--out",
            s(&charts),
        ]);
        assert_eq!(o.status.code(), Some(2), "--rate {rate}: {}", stdout(&o));
        assert!(
            stderr(&o).contains("--rate: the sampling rate must be from 0.001 to 1000 Hz"),
            "{}",
            stderr(&o)
        );
        assert!(!charts.exists(), "--rate {rate}: charts drawn");
    }
}

/// A bad pitch tolerance is refused with file, line and key (exit 2), nothing written.
#[test]
fn a_bad_pitch_tolerance_exits_2_naming_the_file_line_and_key() {
    let dir = scratch("pitch-tolerance");
    for bad in ["nan", "-1.0", "46.0", "inf"] {
        let text = std::fs::read_to_string(root().join("programs/stacking-tol.toml"))
            .unwrap()
            .replace(
                "pitch_tolerance_deg = 10",
                &format!("pitch_tolerance_deg = {bad}"),
            );
        let line = text
            .lines()
            .position(|l| l.starts_with("pitch_tolerance_deg"))
            .unwrap()
            + 1;
        let task = dir.join("bad.toml");
        std::fs::write(&task, &text).unwrap();
        let out = dir.join("bad-out.csv");
        let o = run(&["pick-place", s(&task), "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stdout(&o));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("bad.toml:{line}: `gripper.pitch_tolerance_deg`")),
            "{bad}: {err}"
        );
        assert!(!out.exists(), "{bad}: a program was written");
    }
    let o = run(&[
        "workspace",
        "--pitch-tolerance",
        "-3",
        "--out",
        s(&dir.join("ws")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--pitch-tolerance"));
}

#[test]
fn pick_place_around_a_scene_writes_the_wall_example_and_reports_clearances() {
    let dir = scratch("pick-place-scene");
    let out = dir.join("w.csv");
    let o = run(&[
        "--json",
        "pick-place",
        "programs/stacking.toml",
        "--scene",
        "programs/wall-scene.toml",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = std::fs::read_to_string(&out).unwrap();
    let committed = std::fs::read_to_string(root().join("programs/stacking-wall.csv")).unwrap();
    assert!(
        written == committed,
        "differs from programs/stacking-wall.csv"
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["order"], serde_json::json!(["red", "green", "blue"]));
    let approach = v["approach"].as_array().unwrap();
    assert_eq!(approach.len(), 6);
    for a in approach {
        assert_eq!(a["height_m"].as_f64(), Some(0.065), "{a}");
        assert!(a["limited_by"].is_null(), "{a}");
    }
    let transfers = v["transfers"].as_array().unwrap();
    assert_eq!(transfers.len(), 7);
    assert!(transfers.iter().any(|t| t["waypoints"].as_u64() > Some(0)));
    // One clearance row per move, with every object's distance (null while carried).
    let moves = v["moves"].as_array().unwrap();
    assert_eq!(moves.len() as u64 + 1, v["keyframes"].as_u64().unwrap());
    for m in moves {
        assert!(m["clearance_m"].as_f64().unwrap() >= 0.0, "{m}");
        assert_eq!(m["objects_m"].as_object().unwrap().len(), 3, "{m}");
    }
    let held = moves
        .iter()
        .find(|m| m["label"] == "red: to above place")
        .unwrap();
    assert!(held["objects_m"]["red"].is_null(), "{held}");
    assert!(held["objects_m"]["green"].as_f64().unwrap() > 0.0, "{held}");
    assert_eq!(v["objects"].as_array().unwrap().len(), 3);
    assert!(v["checked_configurations"].as_u64().unwrap() > 1000);
}

#[test]
fn a_valid_task_the_planner_refuses_exits_1_with_the_objects_named_and_keeps_the_output() {
    let dir = scratch("pick-place-refused");
    let task = dir.join("occupied.toml");
    // Red is to be put down where green still stands.
    let text = std::fs::read_to_string(root().join("programs/stacking.toml"))
        .unwrap()
        .replace(
            "place = [0.26, 0.05, 0.010]",
            "place = [0.275, -0.03, 0.010]",
        );
    std::fs::write(&task, text).unwrap();
    let out = dir.join("o.csv");
    std::fs::write(&out, "keep me").unwrap();
    let o = run(&["pick-place", s(&task), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("red: ")
            && err.contains("from object `green`, inside the 5.0 mm clearance margin"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    // In the automatic order green leaves first, and the task is planned.
    let o = run(&["pick-place", s(&task), "--order", "auto", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("order: green, "), "{}", stdout(&o));
    // Of the two orders the stack allows (green before red), the other is ruled out.
    assert!(
        stdout(&o).contains(": the shortest of 2 orders the stack allows, proved: the other is infeasible or no shorter ("),
        "{}",
        stdout(&o)
    );
    let o = run(&[
        "--json",
        "pick-place",
        s(&task),
        "--order",
        "auto",
        "-o",
        s(&out),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let search = &v["order_search"];
    assert_eq!(search["exact"], true);
    assert_eq!(search["orders_allowed"], 2);
    assert_eq!(search["orders_ruled_out"], 1);
    assert_eq!(v["order"][0], "green");
    // The file's order was not searched for.
    let o = run(&[
        "--json",
        "pick-place",
        "programs/stacking.toml",
        "-o",
        s(&out),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["order_search"].is_null());
}

#[test]
fn a_deck_that_blocks_every_pick_is_refused_with_exit_1() {
    let dir = scratch("pick-place-deck");
    let out = dir.join("d.csv");
    // A slab over the whole reach, 10 cm up: the blocks are under it.
    let o = run(&[
        "pick-place",
        "programs/stacking.toml",
        "--deck",
        "0.1,-0.3,0.1,0.5,0.3,0.12",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("scene box `deck`"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn a_deck_under_the_base_is_a_support_and_one_into_it_is_struck() {
    let dir = scratch("pick-place-deck-under-base");
    let out = dir.join("d.csv");
    // The README's deck: its top is the mounting plane the base stands on.
    let o = run(&[
        "pick-place",
        "programs/stacking.toml",
        "--deck",
        "-0.2,-0.15,-0.1,0.05,0.15,0",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.exists());
    // 5 mm higher it is inside the base.
    let out = dir.join("e.csv");
    let o = run(&[
        "pick-place",
        "programs/stacking.toml",
        "--deck",
        "-0.2,-0.15,-0.1,0.05,0.15,0.005",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the base") && stderr(&o).contains("scene box `deck`"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn too_many_objects_or_boxes_and_two_objects_in_one_place_are_refused_at_once() {
    let dir = scratch("pick-place-counts");
    let out = dir.join("p.csv");
    let head = "name = \"many\"\nclearance_height_m = 0.06\n";
    let object = |i: usize, x: f64, y: f64| {
        format!(
            "[[object]]\nname = \"o{i}\"\npick = [{x}, {y}, 0.01]\nplace = [{x}, {}, 0.01]\nwidth_m = 0.02\n",
            y + 0.3
        )
    };
    // 101 objects, a grid 5 mm apart.
    let many: String = (0..101)
        .map(|i| {
            object(
                i,
                0.2 + 0.025 * (i % 10) as f64,
                -0.15 + 0.025 * (i / 10) as f64,
            )
        })
        .collect();
    let task = dir.join("many.toml");
    std::fs::write(&task, format!("{head}{many}")).unwrap();
    let o = run(&["pick-place", s(&task), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("many.toml:3:"), "{e}");
    assert!(e.contains("101 objects, at most 100"), "{e}");
    // Two copies of one object.
    let task = dir.join("twice.toml");
    std::fs::write(
        &task,
        format!("{head}{}{}", object(0, 0.27, 0.0), object(1, 0.27, 0.0)),
    )
    .unwrap();
    let o = run(&["pick-place", s(&task), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("twice.toml:10: `object[1].pick`"), "{e}");
    assert!(
        e.contains("`o1`") && e.contains("`o0` (") && e.contains("twice.toml:5)"),
        "{e}"
    );
    // A scene of 1001 boxes.
    let boxes: String = (0..1001)
        .map(|i| {
            format!(
                "[[box]]\nmin = [{}, 1, 0]\nmax = [{}, 1.001, 0.001]\n",
                i as f64 * 0.002,
                i as f64 * 0.002 + 0.001
            )
        })
        .collect();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, boxes).unwrap();
    let o = run(&[
        "pick-place",
        "programs/stacking.toml",
        "--scene",
        s(&scene),
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("scene.toml:") && e.contains("1001 boxes, at most 1000"),
        "{e}"
    );
    assert!(!out.exists());
}
