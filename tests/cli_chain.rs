#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! End-to-end tests of the commands with a URDF chain arm (`--arm programs/arms/so101.toml`):
//! import-urdf rebuilds the shipped descriptions, fk's tool frame is the URDF's tool link,
//! every ik branch round-trips through FK, the URDF export imports back, and every other
//! command refuses the arm clearly.

use std::process::Output;

use arm::chain::ChainArm;
use nalgebra::Vector3;

mod common;

use common::{root, run, scratch, stderr};

const SO101: &str = "programs/arms/so101.toml";

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", stdout(o)))
}

fn so101() -> ChainArm {
    let text = std::fs::read_to_string(root().join(SO101)).unwrap();
    ChainArm::from_toml_str(&text, SO101).unwrap()
}

fn vec3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

#[test]
fn import_urdf_rebuilds_the_shipped_descriptions_byte_for_byte() {
    for (urdf, extra, shipped) in [
        (
            "programs/arms/urdf/so101_new_calib.urdf",
            vec!["--name", "SO-101"],
            "programs/arms/so101.toml",
        ),
        (
            "programs/arms/urdf/so100.urdf",
            vec!["--name", "SO-100", "--tool-link", "gripper"],
            "programs/arms/so100.toml",
        ),
    ] {
        let mut args = vec!["import-urdf", urdf];
        args.extend(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let expected = std::fs::read_to_string(root().join(shipped)).unwrap();
        assert_eq!(
            stdout(&o),
            expected,
            "{shipped} is not what import-urdf makes"
        );
    }
}

#[test]
fn fk_reports_the_urdf_tool_link_as_the_frame_named_tool() {
    let arm = so101();
    let q = [0.4, -0.3, 0.5, -0.6, 0.7];
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "fk",
        "--joints",
        "0.4,-0.3,0.5,-0.6,0.7",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let frames = doc["frames"].as_array().unwrap();
    let tool = frames.last().unwrap();
    assert_eq!(tool["name"], "tool");
    assert_eq!(tool["link"], "gripper_frame_link");
    let (r, p) = arm.tool_pose(&q);
    assert!((vec3(&tool["origin_m"]) - p).norm() < 1e-12);
    for i in 0..3 {
        for j in 0..3 {
            let got = tool["rotation"][i][j].as_f64().unwrap();
            assert!((got - r[(i, j)]).abs() < 1e-12);
        }
    }
    // The joints are named as in the URDF; ticks of the URDF zero are 2048.
    assert_eq!(doc["joints"][0]["joint"], "shoulder_pan");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "fk",
        "--ticks",
        "--joints",
        "2048,2048,2048,2048,2048",
    ]);
    let doc = json(&o);
    for j in doc["joints"].as_array().unwrap() {
        assert_eq!(j["q_rad"].as_f64().unwrap(), 0.0);
    }
    // Ticks beyond the register are refused, naming the flag.
    let o = run(&[
        "--arm",
        SO101,
        "fk",
        "--ticks",
        "--joints",
        "2048,2048,4096,2048,2048",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--joints: tick 3 (4096) is outside 0..4095"));
}

#[test]
fn every_ik_branch_round_trips_through_fk_and_its_ticks_error_is_what_it_says() {
    let arm = so101();
    for (target, pitch, roll) in [
        ("0.25,0.05,0.05", "0", "0"),
        ("0.2,-0.1,0.12", "60", "-45"),
        ("0.3,0.0,0.15", "90", "30"),
    ] {
        let o = run(&[
            "--arm", SO101, "--json", "ik", "--target", target, "--pitch", pitch, "--roll", roll,
            "--all",
        ]);
        assert!(o.status.success(), "{target}: {}", stderr(&o));
        let doc = json(&o);
        let p = vec3(&doc["target_m"]);
        let branches = doc["branches"].as_array().unwrap();
        assert!(!branches.is_empty());
        let phi = pitch.parse::<f64>().unwrap().to_radians();
        for b in branches {
            let q: [f64; 5] = std::array::from_fn(|i| b["q"][i].as_f64().unwrap());
            let (t, a) = arm.tool_point_and_approach(&q);
            if b["residual_m"].is_null() {
                // Far outside a limit: the ideal model's solution, micrometres off.
                assert!(b["violation"]["by_rad"].as_f64().unwrap() > 1e-3);
                assert!((t - p).norm() < 1e-5);
                continue;
            }
            assert!((t - p).norm() < 1e-9, "{target}: {:e}", (t - p).norm());
            assert!((b["residual_m"].as_f64().unwrap() - (t - p).norm()).abs() < 1e-15);
            assert!((q[4] - roll.parse::<f64>().unwrap().to_radians()).abs() < 1e-12);
            // The pitch: 0 points down, 90 horizontal away from the pan axis.
            let d = arm.approach_pitch(&q) - (phi - std::f64::consts::FRAC_PI_2);
            assert!(d.sin().abs() < 1e-6 && d.cos() > 0.0, "{target}: {d}");
            assert!((vec3(&b["approach"]) - a).norm() < 1e-12);
            let ticks: [u16; 5] = std::array::from_fn(|i| b["ticks"][i].as_u64().unwrap() as u16);
            let (at_ticks, _) = arm.tool_point_and_approach(&arm.angles_from_ticks(&ticks));
            let err = b["tick_error_m"].as_f64().unwrap();
            assert!(((at_ticks - p).norm() - err).abs() < 1e-12);
            // A 4096-tick servo: the nearest ticks are within half a tick of each joint.
            if b["valid"].as_bool().unwrap() {
                for (i, &t) in ticks.iter().enumerate() {
                    let s = &arm.joints[i].servo;
                    assert!((s.tick_exact(q[i]) - f64::from(t)).abs() <= 0.5 + 1e-9);
                }
            }
        }
    }
}

#[test]
fn an_approach_across_the_plane_is_projected_or_refused() {
    let arm = so101();
    let args = [
        "--arm",
        SO101,
        "--json",
        "ik",
        "--target",
        "0.25,0.05,0.05",
        "--approach",
        "0,1,-1",
    ];
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let u = Vector3::new(0.0, 1.0, -1.0).normalize();
    for b in doc["branches"].as_array().unwrap() {
        let q: [f64; 5] = std::array::from_fn(|i| b["q"][i].as_f64().unwrap());
        // The arm's plane is across its pitch axes: the angle out of it, from the exact
        // chain's pitch axis.
        let w = arm.frames(&q).axes[1];
        let expected = u.dot(&w).abs().asin();
        let got = b["off_plane_rad"].as_f64().unwrap();
        assert!((got - expected).abs() < 1e-4, "{got} vs {expected}");
        let (_, a) = arm.tool_point_and_approach(&q);
        assert!((b["approach_error_rad"].as_f64().unwrap() - a.angle(&u)).abs() < 1e-9);
    }
    let mut strict = args.to_vec();
    strict.extend(["--in-plane-tol", "1"]);
    let o = run(&strict);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let e: serde_json::Value = serde_json::from_str(stderr(&o).trim()).unwrap();
    assert_eq!(e["flag"], "--approach");
    assert!(
        e["error"]
            .as_str()
            .unwrap()
            .contains("from the arm's vertical plane")
    );
}

#[test]
fn the_urdf_export_imports_back_to_the_same_chain() {
    let dir = scratch("cli-chain", "export");
    let urdf = dir.join("so101.urdf");
    let o = run(&["--arm", SO101, "urdf", "-o", urdf.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["import-urdf", urdf.to_str().unwrap(), "--name", "SO-101"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let back = ChainArm::from_toml_str(&stdout(&o), "back.toml").unwrap();
    let arm = so101();
    assert_eq!(back.joints, arm.joints);
    assert_eq!(back.tool, arm.tool);
    assert_eq!(back.gripper, arm.gripper);
}

#[test]
fn describe_prints_the_description_that_reads_back() {
    let o = run(&["--arm", SO101, "describe"]);
    assert!(o.status.success());
    assert_eq!(
        stdout(&o),
        std::fs::read_to_string(root().join(SO101)).unwrap()
    );
    let o = run(&["--arm", SO101, "--json", "describe"]);
    let doc = json(&o);
    let g = &doc["geometry"];
    assert_eq!(g["structure"], "pitch-roll");
    // The upper arm and forearm the SO-101's users measure: 116.0 and 135.0 mm.
    assert!((g["upper_arm_m"].as_f64().unwrap() - 0.1160).abs() < 1e-4);
    assert!((g["forearm_m"].as_f64().unwrap() - 0.1350).abs() < 1e-4);
    let tick = doc["joints"][0]["rad_per_tick"].as_f64().unwrap();
    assert!((tick.to_degrees() - 360.0 / 4096.0).abs() < 1e-12);
}

#[test]
fn every_other_command_refuses_a_chain_arm_naming_the_file_and_what_it_can_do() {
    let dir = scratch("cli-chain", "refusals");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let mut args = vec!["--arm", SO101, "--json", "demo", "-o", out];
    let o = run(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(o.stdout.is_empty());
    let doc: serde_json::Value = serde_json::from_str(e.trim()).unwrap_or_else(|_| panic!("{e}"));
    let msg = doc["error"].as_str().unwrap();
    assert!(msg.starts_with("demo works on the Pioneer Arm's"), "{msg}");
    assert!(
        msg.contains(
            "animate, calibrate (--fit, --plan, --port with --protocol feetech), describe, \
             emulate and run (--protocol feetech), fk, ik, limits, pick-place, reach, report, \
             simulate, urdf, weld, workspace"
        ),
        "{msg}"
    );
    assert_eq!(doc["file"], SO101);
    assert_eq!(doc["flag"], "--arm");
    assert!(!std::path::Path::new(out).exists(), "nothing is written");
    // The commands that drive a controller take the chain's own bus, and say so for
    // the Pioneer's protocols.
    for case in [
        vec!["run", "programs/so101-weld.csv", "--dry-run"],
        vec!["calibrate", "--port", "/dev/null"],
        vec!["emulate", "--seconds", "0"],
    ] {
        args = vec!["--arm", SO101, "--json"];
        args.extend(&case);
        let o = run(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{case:?}: {e}");
        let doc: serde_json::Value =
            serde_json::from_str(e.trim()).unwrap_or_else(|_| panic!("{case:?}: {e}"));
        let msg = doc["error"].as_str().unwrap();
        assert!(msg.contains("use --protocol feetech"), "{case:?}: {msg}");
        assert!(msg.contains("one byte, 0..255"), "{case:?}: {msg}");
    }
}

/// A program for the SO-101 through four gripper-down poses over a desk, from the
/// chain's IK, the last move asked to stay above `above_m`.
fn desk_program(arm: &ChainArm, above_m: f64) -> program::Program<u16> {
    use arm::chain::{ApproachTarget, CHAIN_JOINTS};
    let points = [
        (0.20, 0.05, 0.06),
        (0.25, -0.05, 0.03),
        (0.18, -0.10, 0.08),
        (0.22, 0.08, 0.05),
    ];
    let keyframes = points
        .iter()
        .enumerate()
        .map(|(i, &(x, y, z))| {
            let sols = arm.ik(
                &Vector3::new(x, y, z),
                ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                0.0,
            );
            let q = sols
                .valid()
                .next()
                .unwrap_or_else(|| panic!("{x},{y},{z} is reachable"));
            let t = arm.nearest_ticks(&q.q);
            let gripper = arm.gripper.as_ref().unwrap().servo.home;
            let ticks: [u16; 6] =
                std::array::from_fn(|j| if j < CHAIN_JOINTS { t[j] } else { gripper });
            let label = if i == 3 {
                format!("over [above {above_m}]")
            } else {
                format!("p{i}")
            };
            program::Keyframe {
                time_s: 2.0 * i as f64,
                ticks,
                label,
            }
        })
        .collect();
    let mut p = program::Program {
        keyframes,
        ..Default::default()
    };
    program::record_arm(&mut p, arm);
    p
}

#[test]
fn simulate_samples_a_chain_program_through_its_fk_and_checks_its_labels() {
    let arm = so101();
    let dir = scratch("cli-chain", "simulate");
    let csv = dir.join("desk.csv");
    // Held above 1 cm it holds; above 20 cm it cannot.
    for (above, holds) in [(0.01, true), (0.2, false)] {
        let p = desk_program(&arm, above);
        std::fs::write(&csv, p.to_csv_for(&arm)).unwrap();
        let out = dir.join(format!("charts-{above}"));
        let o = run(&[
            "--arm",
            SO101,
            "--json",
            "simulate",
            csv.to_str().unwrap(),
            "--rate",
            "50",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(if holds { 0 } else { 1 }),
            "{}",
            stderr(&o)
        );
        let doc = json(&o);
        // The samples, recomputed here from the file's ticks and the chain's FK.
        let trace = program::Trace::sample(&p, &arm, 50.0);
        assert_eq!(doc["samples"], trace.samples.len());
        let length: f64 = trace
            .samples
            .windows(2)
            .map(|w| (w[1].base_p_tool - w[0].base_p_tool).norm())
            .sum();
        assert!((doc["path_length_m"].as_f64().unwrap() - length).abs() < 1e-12);
        let lowest = trace
            .samples
            .iter()
            .filter(|s| s.time_s >= 4.0 - 1e-9)
            .map(|s| {
                let q: [f64; 5] = std::array::from_fn(|j| arm.joints[j].servo.angle(s.ticks[j]));
                arm.tool_point_and_approach(&q).0.z
            })
            .fold(f64::INFINITY, f64::min);
        // Every commanded state keeps the arm (joints, tool point, boxes) above the desk.
        assert_eq!(doc["desk"]["above_desk"], true, "{}", doc["desk"]);
        assert!(doc["desk"]["states"].as_u64().unwrap() > 100);
        let above_doc = &doc["above"][0];
        assert!((above_doc["lowest_m"].as_f64().unwrap() - lowest).abs() < 1e-12);
        assert_eq!(above_doc["violated"], !holds);
        // The charts name the arm's joints.
        let inputs = std::fs::read_to_string(out.join("inputs.svg")).unwrap();
        for j in &arm.joints {
            assert!(
                inputs.contains(&format!("{} (servo {})", j.name, j.servo.id)),
                "{}",
                j.name
            );
        }
        assert!(out.join("path-side.png").exists() && out.join("path-top.png").exists());
    }
    // A Pioneer program is refused for the SO-101, and an SO-101 program for the Pioneer.
    let o = run(&["--arm", SO101, "simulate", "programs/stacking.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("a version 1 program"), "{}", stderr(&o));
    let o = run(&["simulate", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("a version 2 program"), "{}", stderr(&o));
}

#[test]
fn import_urdf_refuses_what_it_cannot_model_naming_the_file_and_the_joint() {
    let dir = scratch("cli-chain", "import-errors");
    // The Pioneer Arm's own export: a roll–pitch wrist.
    let pioneer = dir.join("pioneer.urdf");
    assert!(
        run(&["urdf", "-o", pioneer.to_str().unwrap()])
            .status
            .success()
    );
    let o = run(&[
        "import-urdf",
        pioneer.to_str().unwrap(),
        "--tool-link",
        "tool",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("pioneer.urdf: joint `"), "{e}");
    assert!(e.contains("roll–pitch wrist"), "{e}");
    // Endless zeros, and a file that is not XML.
    let o = run(&["import-urdf", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/dev/zero"), "{}", stderr(&o));
    let junk = dir.join("junk.urdf");
    std::fs::write(&junk, "not xml <").unwrap();
    let o = run(&["import-urdf", junk.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("junk.urdf: not a URDF"),
        "{}",
        stderr(&o)
    );
    // An output under a file: refused, nothing written.
    let o = run(&[
        "import-urdf",
        "programs/arms/urdf/so101_new_calib.urdf",
        "-o",
        "programs/stacking.csv/arm.toml",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // A tool link the URDF does not have.
    let o = run(&[
        "import-urdf",
        "programs/arms/urdf/so101_new_calib.urdf",
        "--tool-link",
        "nose",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("tool link `nose`: the URDF has no link"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_pioneer_ik_refuses_a_roll_it_cannot_take() {
    let o = run(&[
        "ik",
        "--target",
        "0.3,0,0.1",
        "--pitch",
        "0",
        "--roll",
        "10",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--roll: applies to a pitch–roll arm"));
}

#[test]
fn a_broken_chain_description_is_located() {
    let dir = scratch("cli-chain", "broken");
    let text = std::fs::read_to_string(root().join(SO101))
        .unwrap()
        .replacen(
            "max_speed_ticks_per_s = 2048.0",
            "max_speed_ticks_per_s = nan",
            1,
        );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let o = run(&[
        "--arm",
        bad.to_str().unwrap(),
        "--json",
        "fk",
        "--joints",
        "0,0,0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e: serde_json::Value = serde_json::from_str(stderr(&o).trim()).unwrap();
    assert_eq!(e["key"], "joint[1].servo.max_speed_ticks_per_s");
    assert!(e["line"].as_u64().unwrap() > 1);
}

#[test]
fn workspace_maps_the_chain_arm_into_a_page_with_its_figures() {
    let dir = scratch("cli-chain", "workspace");
    let out = dir.join("ws");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "workspace",
        "--resolution",
        "20mm",
        "--pitch-step",
        "10",
        "--heights",
        "0.02,0.1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let map = &doc["map"];
    assert_eq!(map["spec"]["resolution_m"], 0.02);
    let radius = map["reach_radius_m"].as_f64().unwrap();
    // The farthest the SO-101 can reach: the shoulder's offset and the links stretched.
    let g = so101().description().geometry;
    let bound =
        g.shoulder_forward_m + g.upper_arm_m + g.forearm_m + g.hand_along_m.hypot(g.hand_off_m);
    assert!(
        radius <= bound && radius > bound - 0.05,
        "{radius} vs {bound}"
    );
    // The desk is reached pointing down, 0.1 m is not (the wrist_flex limit).
    let tops = map["tops"].as_array().unwrap();
    assert!(tops[0]["accuracy_m"].is_array());
    assert!(tops[1]["accuracy_m"].is_null());
    for f in [
        "index.html",
        "workspace.json",
        "pitches-side.png",
        "pitches-side.svg",
        "accuracy-down-z20mm.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // No picture of a height nothing reaches.
    assert!(!out.join("accuracy-down-z100mm.png").exists());
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("pitches-side.png") && page.contains("accuracy-down-z20mm.png"));
    // Each picture has its own caption as alt text.
    for f in ["pitches-side.png", "accuracy-down-z20mm.png"] {
        let alt = report::captions::caption(std::path::Path::new(f));
        assert!(page.contains(&alt.replace('\'', "&#39;")), "{f}: {alt}");
    }
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("workspace.json")).unwrap())
            .unwrap();
    assert_eq!(file["map"], doc["map"]);
}

#[test]
fn workspace_refuses_the_options_of_the_pioneers_map() {
    let dir = scratch("cli-chain", "workspace-refusals");
    let out = dir.join("ws");
    for (flag, value) in [
        ("--directions", "100"),
        ("--deck", "0,0,0,1,1,1"),
        ("--scene", "programs/pack-scene.toml"),
        ("--pitch-tolerance", "5"),
    ] {
        let o = run(&[
            "--arm",
            SO101,
            "workspace",
            flag,
            value,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(stderr(&o).contains(&format!("{flag}: ")), "{}", stderr(&o));
        assert!(stderr(&o).contains("a pitch–roll arm's map does not take it"));
    }
    for (flag, value) in [
        ("--resolution", "0.0001"),
        ("--resolution", "nan"),
        ("--pitch-step", "0"),
    ] {
        let o = run(&[
            "--arm",
            SO101,
            "workspace",
            flag,
            value,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {}", stderr(&o));
    }
    assert!(!out.exists(), "nothing is written");
}

/// A measurements file of `truth` at random ticks inside `start`'s ranges (its joints'
/// names as columns), measured with `noise_m` per coordinate (a fixed pseudo-random
/// sequence).
fn chain_measurements(start: &ChainArm, truth: &ChainArm, n: usize, noise_m: f64) -> String {
    let names: Vec<&str> = start.joints.iter().map(|j| j.name.as_str()).collect();
    let mut text = format!("label,{},x,y,z\n", names.join(","));
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..n {
        let ticks: [u16; 5] = std::array::from_fn(|j| {
            let s = &start.joints[j].servo;
            let span = f64::from(s.max - s.min);
            (f64::from(s.min) + span * (0.1 + 0.8 * uniform())).round() as u16
        });
        let p = truth
            .tool_point_and_approach(&truth.angles_from_ticks(&ticks))
            .0;
        // Uniform noise of the same standard deviation (√3 of half the width).
        let e = |u: f64| noise_m * 3f64.sqrt() * (2.0 * u - 1.0);
        let t: Vec<String> = ticks.iter().map(u16::to_string).collect();
        text += &format!(
            "pose {i},{},{:?},{:?},{:?}\n",
            t.join(","),
            p.x + e(uniform()),
            p.y + e(uniform()),
            p.z + e(uniform())
        );
    }
    text
}

#[test]
fn calibrate_fit_finds_the_zeros_and_a_reversed_servo_of_an_so101() {
    let start = so101();
    let dir = scratch("cli-chain", "calibrate");
    // The arm as built: zeros off by a few degrees, the wrist_flex servo mounted the
    // other way round.
    let text = std::fs::read_to_string(root().join(SO101)).unwrap();
    let mut zeros = [2.0, -3.0, 1.0, 4.0, -2.0].into_iter();
    let mut joint = 0;
    let truth_text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("[[joint]]") {
                joint += 1;
            }
            if l == "angle_at_center_deg = 0.0" && joint >= 1 {
                format!("angle_at_center_deg = {:?}", zeros.next().unwrap_or(0.0))
            } else if l.starts_with("sign = 1") && joint == 4 {
                "sign = -1".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let truth = ChainArm::from_toml_str(&truth_text, "truth.toml").unwrap();
    assert_eq!(truth.joints[3].servo.sign, -1);
    let noise = 0.2e-3;
    let meas = dir.join("so101-measured.csv");
    std::fs::write(&meas, chain_measurements(&start, &truth, 40, noise)).unwrap();
    let fitted = dir.join("fitted.toml");
    let report = dir.join("report");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "calibrate",
        "--fit",
        meas.to_str().unwrap(),
        "-o",
        fitted.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    assert_eq!(doc["servos_reversed"], serde_json::json!(["wrist_flex"]));
    let rms = doc["rms_m"].as_f64().unwrap();
    assert!(rms < 1.3 * noise && rms > 0.7 * noise, "{rms}");
    assert!(doc["held_out_rms_m"].as_f64().unwrap() < 1.5 * noise);
    assert!(doc["rms_before_m"].as_f64().unwrap() > 0.01);
    // Each zero within 4 standard errors of the truth, and the JSON's rows are the fit.
    for (j, want) in [2.0, -3.0, 1.0, 4.0, -2.0].iter().enumerate() {
        let row = doc["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["parameter"] == format!("{}.zero", start.joints[j].name))
            .unwrap();
        let (got, se) = (
            row["fitted"].as_f64().unwrap(),
            row["standard_error"].as_f64().unwrap(),
        );
        assert!(
            (got - want).abs() < 4.0 * se,
            "{}: {got} ± {se}",
            start.joints[j].name
        );
        assert_eq!(row["unit"], "deg");
    }
    // The fitted description predicts every measured point to within the noise: FK of
    // the measured ticks, recomputed here.
    let arm = ChainArm::from_toml_str(&std::fs::read_to_string(&fitted).unwrap(), "f").unwrap();
    assert_eq!(arm.joints[3].servo.sign, -1);
    let names: [&str; 5] = std::array::from_fn(|j| start.joints[j].name.as_str());
    let data = calibration::measurements::Measurements::<u16>::parse_columns(
        &std::fs::read_to_string(&meas).unwrap(),
        "m",
        &names,
    )
    .unwrap();
    let sq: f64 = data
        .poses
        .iter()
        .map(|p| {
            (arm.tool_point_and_approach(&arm.angles_from_ticks(&p.ticks))
                .0
                - p.meas_p_tool)
                .norm_squared()
        })
        .sum();
    let rms_here = (sq / (3.0 * data.poses.len() as f64)).sqrt();
    assert!((rms_here - rms).abs() < 1e-6, "{rms_here} against {rms}");
    assert!(report.join("index.html").exists() && report.join("residuals.png").exists());
    // A Pioneer measurements file is refused for the SO-101, naming the columns it takes.
    let o = run(&[
        "--arm",
        SO101,
        "calibrate",
        "--fit",
        "programs/calibration-measurements.csv",
        "-o",
        dir.join("x.toml").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("the columns are shoulder_pan, shoulder_lift"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("x.toml").exists());
    // A plan the desk leaves too few poses for says what it kept them from.
    let plan = dir.join("plan.csv");
    let o = run(&[
        "--arm",
        SO101,
        "calibrate",
        "--plan",
        "10",
        "--clearance",
        "0.39",
        "--candidates",
        "200",
        "-o",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("tool point and links' boxes) 0.39 m above the desk"),
        "{}",
        stderr(&o)
    );
    assert!(!plan.exists());
}

#[test]
fn a_chain_fit_estimated_beyond_ten_minutes_is_refused_before_it_starts() {
    let start = so101();
    let dir = scratch("cli-chain", "calibrate-work");
    let one = chain_measurements(&start, &start, 10, 0.0);
    let (header, rows) = one.split_once('\n').unwrap();
    let mut text = format!("{header}\n");
    for _ in 0..5_000 {
        text.push_str(rows);
    }
    let meas = dir.join("many.csv");
    std::fs::write(&meas, text).unwrap();
    let fitted = dir.join("fitted.toml");
    let o = run(&[
        "--arm",
        SO101,
        "calibrate",
        "--fit",
        meas.to_str().unwrap(),
        "-o",
        fitted.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("50000 measured rows"), "{e}");
    assert!(e.contains("--no-work-limit"), "{e}");
    assert!(!fitted.exists());
}

#[test]
fn reach_solves_a_point_for_the_so101_and_says_why_not() {
    let arm = so101();
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "reach",
        "--point",
        "0.2,0.05,0.02",
        "--approach",
        "0,0,-1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc = json(&o);
    let q: Vec<f64> = doc["witness"]["q_rad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let q: [f64; 5] = std::array::from_fn(|j| q[j]);
    let (p, a) = arm.tool_point_and_approach(&q);
    assert!((p - Vector3::new(0.2, 0.05, 0.02)).norm() < 1e-9);
    assert!((a + Vector3::z()).norm() < 2e-5);
    assert!(arm.within_limits(&q, 0.0));
    assert_eq!(doc["asked"], "the gripper pointing down");
    // Too high to point down, and refused a map.
    let o = run(&[
        "--arm",
        SO101,
        "reach",
        "--point",
        "0.2,0.05,0.15",
        "--approach",
        "0,0,-1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o)
            .contains("not reachable: every configuration that reaches it breaks a joint limit"),
        "{}",
        stdout(&o)
    );
    let o = run(&[
        "--arm",
        SO101,
        "reach",
        "--map",
        "x.txt",
        "--point",
        "0.2,0,0.1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("solved without a map"),
        "{}",
        stderr(&o)
    );
    for bad in ["nan,0,0", "1e308,0,0", "0.2,0"] {
        let o = run(&["--arm", SO101, "reach", "--point", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
    // The Pioneer still needs its map.
    let o = run(&["reach", "--point", "0.2,0,0.1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("needs the map file"), "{}", stderr(&o));
}

#[test]
fn limits_compares_the_so101_maps_before_and_after_a_change() {
    let dir = scratch("cli-chain", "limits");
    let out = dir.join("report");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "limits",
        "--set",
        "wrist_flex.max=2900",
        "--resolution",
        "20mm",
        "--pitch-step",
        "10",
        "--heights",
        "0.02,0.06",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let w = &doc["what_if"];
    assert_eq!(w["sets"][0]["joint"], "wrist_flex");
    assert_eq!(w["sets"][0]["to_tick"], 2900);
    // Narrowed: nothing gained, something lost, and the counts add up.
    assert_eq!(w["side_gained"], 0);
    assert_eq!(w["side_more"], 0);
    let lost = w["side_lost"].as_u64().unwrap();
    let reached = w["side_reached"].as_array().unwrap();
    assert!(lost > 0);
    assert_eq!(
        reached[0].as_u64().unwrap() - lost,
        reached[1].as_u64().unwrap()
    );
    for t in w["tops"].as_array().unwrap() {
        assert_eq!(t["gained"], 0);
        assert!(t["area_after_m2"].as_f64().unwrap() <= t["area_before_m2"].as_f64().unwrap());
    }
    for f in [
        "index.html",
        "limits-side.png",
        "limits-down-z20mm.png",
        "limits-down-z60mm.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Refused before any work, nothing written.
    let nothing = dir.join("nothing");
    for (args, has) in [
        (vec!["limits"], "give the limits to change"),
        (
            vec!["limits", "--set", "wrist_flex.max=2000"],
            "home tick 2048",
        ),
        (
            vec!["limits", "--set", "wrist.max=2000"],
            "the joints are shoulder_pan",
        ),
        (
            vec!["limits", "--set", "wrist_flex.max=3000", "--curves"],
            "--curves",
        ),
        (
            vec![
                "limits",
                "--set",
                "wrist_flex.max=3000",
                "--check",
                "programs/stacking.toml",
            ],
            "--check",
        ),
        (
            vec!["limits", "--set", "wrist_flex.max=3000", "--heights", "nan"],
            "--heights",
        ),
    ] {
        let mut full = vec!["--arm", SO101];
        full.extend(&args);
        full.extend(["-o", nothing.to_str().unwrap()]);
        let o = run(&full);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(has), "{args:?}: {}", stderr(&o));
    }
    assert!(!nothing.exists());
    // The Pioneer's limits take no heights.
    let o = run(&["limits", "--set", "base.min=10", "--heights", "0.02"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--heights"), "{}", stderr(&o));
}

/// `animate` and `report --program` draw a chain program with its links' boxes; the
/// page's tool path and desk line are the program's, recomputed here; `report --task`
/// plans as `pick-place` does.
#[test]
fn animate_and_report_draw_a_chain_program() {
    let arm = so101();
    let dir = scratch("cli-chain", "animate-report");
    let csv = dir.join("desk.csv");
    let p = desk_program(&arm, 0.01);
    std::fs::write(&csv, p.to_csv_for(&arm)).unwrap();
    let gif = dir.join("a.gif");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "animate",
        csv.to_str().unwrap(),
        "--speed",
        "4",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let opts = report::AnimationOptions {
        speed: 4.0,
        ..Default::default()
    };
    assert_eq!(doc["frames"], report::frame_times(&p, &opts).len());
    assert!(gif.exists() && dir.join("a-keyframes.png").exists());

    let page = dir.join("page");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "report",
        "--program",
        csv.to_str().unwrap(),
        "--speed",
        "4",
        "-o",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let headline: Vec<(String, String)> = serde_json::from_value(doc["headline"].clone()).unwrap();
    let get = |k: &str| {
        headline
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("no {k} in {headline:?}"))
    };
    assert_eq!(get("arm"), "SO-101");
    let trace = program::Trace::sample(&p, &arm, 100.0);
    let length: f64 = trace
        .samples
        .windows(2)
        .map(|w| (w[1].base_p_tool - w[0].base_p_tool).norm())
        .sum();
    assert!(
        get("tool path").starts_with(&format!("{length:.3} m")),
        "{}",
        get("tool path")
    );
    let Some(program::DeskCheck::Measured { lowest_m, part, .. }) =
        program::DeskCheck::measure(&p, &arm)
    else {
        panic!("a chain program is checked against the desk")
    };
    let desk = get("desk");
    assert!(
        desk.contains(&format!("lowest {:.1} mm, {part}", lowest_m * 1e3)),
        "{desk}"
    );
    for f in [
        "index.html",
        "animation.gif",
        "keyframes.png",
        "program.csv",
        "inputs.png",
    ] {
        assert!(page.join(f).exists(), "{f}");
    }
    // The page's program is the file, byte for byte.
    assert_eq!(
        std::fs::read(page.join("program.csv")).unwrap(),
        std::fs::read(&csv).unwrap()
    );
    let html = std::fs::read_to_string(page.join("index.html")).unwrap();
    assert!(html.contains("SO-101") && html.contains("desk"));

    // A task's page: planned as `pick-place` plans it (the committed program).
    let task_page = dir.join("task");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "report",
        "--task",
        "programs/so101-pick-place.toml",
        "--speed",
        "8",
        "-o",
        task_page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let verdict = doc["headline"]
        .as_array()
        .unwrap()
        .iter()
        .find(|kv| kv[0] == "verdict")
        .unwrap()[1]
        .as_str()
        .unwrap()
        .to_string();
    assert!(verdict.starts_with("holds"), "{verdict}");
    assert_eq!(
        std::fs::read_to_string(task_page.join("program.csv")).unwrap(),
        std::fs::read_to_string(root().join("programs/so101-pick-place.csv")).unwrap()
    );
}

/// `weld` for the SO-101: the program and its two charts, the JSON's numbers those of
/// the plan; the Pioneer's θ-sweep options refused; a cone too narrow refused naming the
/// angle needed, with nothing written.
#[test]
fn weld_plans_the_so101_seam_within_its_cone() {
    let arm = so101();
    let dir = scratch("cli-chain", "weld");
    let csv = dir.join("w.csv");
    let charts = dir.join("charts");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "weld",
        "programs/so101-weld.toml",
        "-o",
        csv.to_str().unwrap(),
        "--out",
        charts.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    assert_eq!(doc["holds"], true);
    let text = std::fs::read_to_string(root().join("programs/so101-weld.toml")).unwrap();
    let job = planning::weld::WeldJob::from_toml_str(&text, "j").unwrap();
    let plan = planning::chain_weld::plan_chain_weld(&arm, &job, "so101-weld.toml").unwrap();
    assert_eq!(
        doc["max_tip_error_m"].as_f64().unwrap(),
        plan.max_tip_error_m
    );
    assert_eq!(doc["seam_states"], plan.seam_states.len());
    assert_eq!(program::Program::read(&csv, &arm).unwrap(), {
        let mut p = plan.program.clone();
        p.set_meta("generator", "pioneer-arm weld so101-weld.toml");
        p
    });
    for f in ["wire-tip-error.png", "wire-angle.png"] {
        assert!(charts.join(f).exists(), "{f}");
    }
    let other = dir.join("other.csv");
    let o = run(&[
        "--arm",
        SO101,
        "weld",
        "programs/so101-weld.toml",
        "--points",
        "-o",
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let narrow = dir.join("narrow.toml");
    std::fs::write(&narrow, text.replace("cone_deg = 8", "cone_deg = 2")).unwrap();
    let o = run(&[
        "--arm",
        SO101,
        "weld",
        narrow.to_str().unwrap(),
        "-o",
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("widen torch.cone_deg"),
        "{}",
        stderr(&o)
    );
    assert!(!other.exists());
}

/// `pick-place` for the SO-101 writes a program that the independent program check and
/// `simulate` pass, with the numbers it prints recomputed here; `--order auto` is refused
/// with nothing written.
#[test]
fn pick_place_plans_the_so101_stacking_with_the_gripper_down() {
    let arm = so101();
    let dir = scratch("cli-chain", "pick-place");
    let csv = dir.join("stack.csv");
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "pick-place",
        "programs/so101-pick-place.toml",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    assert_eq!(doc["holds"], true, "{doc}");
    let p = program::Program::read(&csv, &arm).unwrap();
    assert_eq!(doc["keyframes"], p.keyframes.len());
    assert!((doc["cycle_time_s"].as_f64().unwrap() - p.duration_s()).abs() < 1e-12);
    // The check of the file as written, here.
    let text = std::fs::read_to_string(root().join("programs/so101-pick-place.toml")).unwrap();
    let task = planning::pick_place::Task::from_toml_str(&text, "t").unwrap();
    let env = collision::Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let check = collision::check_program(
        &arm,
        &p,
        &env,
        &planning::pick_place::blocks(&task),
        task.motion.clearance_m,
    );
    assert!(check.contacts.is_empty());
    assert_eq!(doc["grasps"], 3);
    assert_eq!(doc["checked_configurations"], check.samples);
    let least = check
        .moves
        .iter()
        .map(|m| m.margin_clearance_m)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(doc["least_margin_clearance_m"].as_f64().unwrap(), least);
    // simulate passes it: its [line] labels and the desk.
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "simulate",
        csv.to_str().unwrap(),
        "-o",
        dir.join("sim").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let sim = json(&o);
    assert_eq!(sim["desk"]["above_desk"], true);
    let other = dir.join("auto.csv");
    let o = run(&[
        "--arm",
        SO101,
        "pick-place",
        "programs/so101-pick-place.toml",
        "--order",
        "auto",
        "-o",
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!other.exists());
}

/// `import-urdf --json` names the bodies it made and the links it left without one, and
/// why: the SO-100's base has a placeholder inertia.
#[test]
fn import_urdf_names_the_bodies_and_the_links_left_without_one() {
    let dir = scratch("cli-chain", "import-bodies");
    let out = dir.join("so100.toml");
    let o = run(&[
        "--json",
        "import-urdf",
        "programs/arms/urdf/so100.urdf",
        "--tool-link",
        "gripper",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = json(&o);
    let bodies: Vec<&str> = doc["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    assert_eq!(
        bodies,
        [
            "shoulder",
            "upper_arm",
            "lower_arm",
            "wrist",
            "gripper",
            "jaw"
        ]
    );
    let left = doc["bodies_left_out"].as_array().unwrap();
    assert_eq!(left.len(), 1);
    assert_eq!(left[0]["link"], "base");
    assert!(left[0]["reason"].as_str().unwrap().contains("placeholder"));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("# No body for `base`"));
    let arm = ChainArm::from_toml_str(&text, "so100.toml").unwrap();
    assert_eq!(arm.bodies().len(), 6);
}
