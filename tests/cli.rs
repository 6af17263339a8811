//! End-to-end tests of the `pioneer-arm` binary: outputs, JSON, exit codes, and the
//! messages a user sees for bad input.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::PathBuf;
use std::process::Output;

use serde_json::Value;

mod common;

use common::{run, stderr};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("bad JSON ({e}): {}", stdout(o)))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    [0, 1, 2].map(|i| a[i].as_f64().unwrap())
}

#[test]
fn describe_prints_a_description_that_reads_back_identically() {
    let o = run(&["describe"]);
    assert_eq!(o.status.code(), Some(0));
    let text = stdout(&o);
    assert_eq!(text, arm::NOMINAL_TOML);
    let path = scratch("described.toml");
    std::fs::write(&path, &text).unwrap();
    let again = run(&["--arm", path.to_str().unwrap(), "describe"]);
    assert_eq!(again.status.code(), Some(0));
    assert_eq!(stdout(&again), text);
}

#[test]
fn fk_json_gives_the_hand_checked_pose() {
    let o = run(&["fk", "--deg", "--joints", "30,-45,-60,0,-75", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    let p = vec3(&v["tool_point_m"]);
    let expect = [0.272749, 0.157472, 0.005775];
    for i in 0..3 {
        assert!((p[i] - expect[i]).abs() < 5e-7, "tool point {p:?}");
    }
    let a = vec3(&v["approach"]);
    assert!((a[2] + 1.0).abs() < 1e-12 && a[0].abs() < 1e-12 && a[1].abs() < 1e-12);
    assert_eq!(v["frames"].as_array().unwrap().len(), 5);
}

#[test]
fn fk_from_ticks_equals_fk_from_the_same_angles() {
    let o = run(&["fk", "--ticks", "--joints", "100,150,200,127,60", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    let arm = arm::Arm::nominal();
    let q = arm.angles_from_ticks(&[100, 150, 200, 127, 60]);
    let (p, _) = arm.tool_point_and_approach(&q);
    let got = vec3(&v["tool_point_m"]);
    for i in 0..3 {
        assert!((got[i] - p[i]).abs() < 1e-15);
    }
}

#[test]
fn ik_pitch_solves_and_every_branch_round_trips() {
    let o = run(&[
        "ik",
        "--target",
        "0.25,0.05,0.02",
        "--pitch",
        "0",
        "--all",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["status"]["status"], "solved");
    let arm = arm::Arm::nominal();
    let branches = v["branches"].as_array().unwrap();
    assert!(!branches.is_empty());
    for b in branches {
        let q: Vec<f64> = b["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let (p, z) = arm.tool_point_and_approach(&[q[0], q[1], q[2], q[3], q[4]]);
        assert!((p - nalgebra::Vector3::new(0.25, 0.05, 0.02)).norm() < 1e-9);
        assert!((z + nalgebra::Vector3::z()).norm() < 1e-9);
        let ticks = b["quantized"]["ticks"].as_array().unwrap();
        assert_eq!(ticks.len(), 5);
    }
}

#[test]
fn ik_exit_code_1_with_numbers_when_out_of_reach() {
    let o = run(&["ik", "--target", "1,0,0", "--pitch", "0"]);
    assert_eq!(o.status.code(), Some(1));
    let text = stdout(&o);
    assert!(text.contains("out of reach"), "{text}");
    assert!(text.contains(" m beyond"), "{text}");
    let o = run(&["ik", "--target", "1,0,0", "--pitch", "0", "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let beyond = json(&o)["status"]["reach"]["beyond_m"].as_f64().unwrap();
    assert!(beyond > 0.5 && beyond < 0.7, "beyond = {beyond}");
}

#[test]
fn ik_exit_code_1_names_the_blocking_limit() {
    let o = run(&["ik", "--target", "0.2,0.1,0.1", "--approach", "1,0,-1"]);
    assert_eq!(o.status.code(), Some(1));
    let text = stdout(&o);
    assert!(text.contains("blocked by joint limits"), "{text}");
    assert!(text.contains("deg"), "{text}");
}

#[test]
fn bad_arguments_exit_2_with_a_message_naming_the_flag() {
    let cases: &[(&[&str], &str)] = &[
        (&["fk", "--joints", "1,2"], "--joints: expected 5"),
        (&["fk", "--joints", "1,2,x,4,5"], "value 3"),
        (&["fk", "--joints", "1,2,3,4,inf"], "not finite"),
        (
            &["fk", "--ticks", "--joints", "1,2,3,4,256"],
            "outside 0..255",
        ),
        (
            &["fk", "--ticks", "--joints", "1,2,3,4,-1"],
            "outside 0..255",
        ),
        (
            &["fk", "--ticks", "--joints", "1,2,3,4,5.5"],
            "not an integer",
        ),
        (
            &["ik", "--target", "0.2,0,0.1", "--approach", "0,0,0"],
            "zero vector",
        ),
        (&["ik", "--target", "0.2,0", "--pitch", "0"], "--target"),
        (
            &["ik", "--target", "0.2,0,0.1", "--pitch", "down"],
            "--pitch",
        ),
        (&["ik", "--target", "0.2,0,0.1"], "--pitch"),
        (
            &[
                "ik",
                "--target",
                "0.2,0,0.1",
                "--pitch",
                "0",
                "--approach",
                "0,0,1",
            ],
            "cannot be used",
        ),
        (
            &["fk", "--deg", "--ticks", "--joints", "1,2,3,4,5"],
            "cannot be used",
        ),
        (
            &["--arm", "/nonexistent/arm.toml", "describe"],
            "/nonexistent/arm.toml",
        ),
    ];
    for (args, needle) in cases {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle),
            "{args:?}: {:?} lacks {needle:?}",
            stderr(&o)
        );
    }
}

#[test]
fn bad_description_files_exit_2_naming_file_line_and_key() {
    let nominal = arm::NOMINAL_TOML;
    // (replace this, with that, expected key, expected words)
    let cases = [
        ("l_cl1 = 0.16", "l_cl1 = -0.16", "geometry.l_cl1", "above 0"),
        // A 1000 m upper arm made `workspace` try to allocate 400 GB and abort.
        (
            "l_cl1 = 0.16",
            "l_cl1 = 1000.0",
            "geometry.l_cl1",
            "at most 1 m",
        ),
        // A name with a newline made pick-place and weld write programs their own reader
        // rejects.
        (
            "name = \"Pioneer Arm (nominal)\"",
            "name = \"two\\nlines\"",
            "name",
            "one line",
        ),
        // A closed gap at or above the open gap made "close" command the gripper open.
        (
            "gap_closed_m = 0.0",
            "gap_closed_m = 0.05",
            "servo.gripper.gap_closed_m",
            "smaller than gap_open_m",
        ),
        // angle_at_center_deg = 1e308 was accepted; pick-place then missed by 485 mm.
        (
            "angle_at_center_deg = 0.0",
            "angle_at_center_deg = 1e308",
            "angle_at_center_deg",
            "[-180, 180]",
        ),
        (
            "max_speed_ticks_per_s = 100.0",
            "max_speed_ticks_per_s = 1e308",
            "max_speed_ticks_per_s",
            "[1, 1000]",
        ),
        (
            "r_sk1 = 0.06875",
            "r_sk1 = 0.06875\nlenght = 1.0",
            "",
            "lenght",
        ),
        (
            "ticks_per_90 = 100",
            "ticks_per_90 = 0",
            "servo.base.ticks_per_90",
            "at least 1",
        ),
        (
            "min = 25",
            "min = 240",
            "servo.base.min",
            "greater than max",
        ),
        (
            "center = 127",
            "center = 20",
            "servo.base.center",
            "outside [min, max]",
        ),
        ("max = 235", "max = 300", "servo.base.max", "outside 0..255"),
        ("sign = -1", "sign = 0", "servo.base.sign", "1 or -1"),
    ];
    for (i, (from, to, key, words)) in cases.iter().enumerate() {
        let text = nominal.replacen(from, to, 1);
        assert_ne!(text, nominal, "case {i} did not change the text");
        let path = scratch(&format!("bad-{i}.toml"));
        std::fs::write(&path, &text).unwrap();
        let line = text[..text.find(to.lines().last().unwrap()).unwrap()]
            .lines()
            .count()
            + 1;
        let o = run(&[
            "--arm",
            path.to_str().unwrap(),
            "fk",
            "--joints",
            "0,0,0,0,0",
        ]);
        assert_eq!(o.status.code(), Some(2), "case {i}");
        assert!(
            o.stdout.is_empty(),
            "case {i}: nothing on stdout for bad input"
        );
        let err = stderr(&o);
        assert!(
            err.contains(&format!("{}:{line}", path.display())),
            "case {i}: {err}"
        );
        assert!(err.contains(key), "case {i}: {err}");
        assert!(err.contains(words), "case {i}: {err}");
    }
}
