//! End-to-end tests of `workspace`, `reach` and `limits` (coarse maps: a debug build).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{run, run_env};

/// A fresh scratch directory for one test.
fn dir(name: &str) -> PathBuf {
    common::scratch("cli-workspace", name)
}

const COARSE: [&str; 4] = ["--resolution", "20mm", "--directions", "40"];

fn workspace(out: &Path, env: &[(&str, &str)]) -> Output {
    let mut args = vec!["workspace"];
    args.extend(COARSE);
    args.extend(["--out", out.to_str().unwrap()]);
    run_env(&args, env)
}

#[test]
fn workspace_writes_the_map_the_charts_and_a_page_that_links_only_existing_files() {
    let d = dir("report");
    let o = workspace(&d, &[]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("reachable volume"), "{text}");
    assert!(d.join("reach-map.txt").exists());
    for stem in [
        "reachability-index",
        "pitch-range",
        "quantisation-error",
        "manipulability",
        "programmable-accuracy",
        "top-z20mm",
        // Where the gripper can point down, per height.
        "down-z20mm",
        "down-z100mm",
        "down-z200mm",
    ] {
        for ext in ["png", "svg"] {
            assert!(d.join(format!("{stem}.{ext}")).exists(), "{stem}.{ext}");
        }
    }
    assert!(
        text.contains("programmable accuracy (gripper down within 0.0 deg)"),
        "{text}"
    );
    let html = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(html.contains("programmable-accuracy.png"));
    // The page gives the programmable-accuracy numbers the terminal prints.
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("programmable accuracy (gripper down within 0.0 deg): "))
        .unwrap();
    assert!(
        html.contains("programmable accuracy (gripper down within 0.0°)"),
        "{html}"
    );
    assert!(html.contains(line), "{line}");
    assert!(
        html.contains("href=\"reach-map.txt\""),
        "the page links its map"
    );
    assert!(html.contains("down-z100mm.png") && html.contains("gripper can point down"));
    for attr in ["src=\"", "href=\""] {
        for part in html.split(attr).skip(1) {
            let target = part.split('"').next().unwrap();
            // The table of contents links the page's own sections.
            if let Some(id) = target.strip_prefix('#') {
                assert!(html.contains(&format!("id=\"{id}\"")), "no #{id}");
                continue;
            }
            assert!(
                d.join(target).exists(),
                "index.html links {target}, which does not exist"
            );
        }
    }
    assert!(
        !html.contains("http"),
        "the page must not load anything from the network"
    );
}

#[test]
fn the_map_file_is_byte_identical_with_one_and_two_threads() {
    let (a, b) = (dir("threads-1"), dir("threads-2"));
    assert_eq!(
        workspace(&a, &[("RAYON_NUM_THREADS", "1")]).status.code(),
        Some(0)
    );
    assert_eq!(
        workspace(&b, &[("RAYON_NUM_THREADS", "2")]).status.code(),
        Some(0)
    );
    let (x, y) = (
        std::fs::read(a.join("reach-map.txt")).unwrap(),
        std::fs::read(b.join("reach-map.txt")).unwrap(),
    );
    assert!(x == y, "maps differ between 1 and 2 threads");
}

#[test]
fn reach_answers_with_exit_codes_and_the_nearest_cell() {
    let d = dir("reach");
    assert_eq!(workspace(&d, &[]).status.code(), Some(0));
    let map = d.join("reach-map.txt");
    let map = map.to_str().unwrap();
    let o = run(&[
        "reach",
        "--map",
        map,
        "--point",
        "0.25,0.05,0.02",
        "--approach",
        "0,0,-1",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = run(&["reach", "--map", map, "--point", "0.7,0,0.1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("nearest reachable point: ("));
    let o = run(&["reach", "--map", map, "--point", "0.7,0,0.1", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["reachable"], false);
    // The point offered is one reach itself calls reachable.
    let at = &v["nearest_reachable_point_m"];
    let point = format!("{},{},{}", at[0], at[1], at[2]);
    assert!(v["nearest_reachable_distance_m"].as_f64().unwrap() > 0.2);
    let again = run(&["reach", "--map", map, "--point", &point]);
    assert_eq!(again.status.code(), Some(0), "{point}");
    for (args, needle) in [
        (
            vec![
                "reach",
                "--map",
                map,
                "--point",
                "0.2,0,0.1",
                "--approach",
                "0,0,0",
            ],
            "zero vector",
        ),
        (
            vec![
                "reach",
                "--map",
                "/nonexistent/map.txt",
                "--point",
                "0.2,0,0.1",
            ],
            "/nonexistent/map.txt",
        ),
        (vec!["reach", "--map", map, "--point", "0.2,0"], "--point"),
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Decided by solving, not by the map's 40 directions: the tool point of (60.14°,
    // −58.02°, −4.64°, −38.01°, 6.56°), inside every limit, links above the plane, was
    // refused with "index 0.000"; the configuration printed reaches it.
    let o = run(&[
        "reach",
        "--map",
        map,
        "--point",
        "0.2032,0.3700,0.2502",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["reachable"], true);
    let q: Vec<f64> = v["configuration_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_radians())
        .collect();
    let arm = arm::Arm::nominal();
    let q = [q[0], q[1], q[2], q[3], q[4]];
    assert!(arm.within_limits(&q, 1e-9));
    let p = arm.tool_pose(&q).translation.vector;
    assert!((p - nalgebra::Vector3::new(0.2032, 0.3700, 0.2502)).norm() < 1e-9);
    // A map made for another arm is refused.
    let other = d.join("other-arm.toml");
    std::fs::write(
        &other,
        arm::NOMINAL_TOML.replacen("l_cl1 = 0.16", "l_cl1 = 0.17", 1),
    )
    .unwrap();
    let o = run(&[
        "--arm",
        other.to_str().unwrap(),
        "reach",
        "--map",
        map,
        "--point",
        "0.2,0,0.1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another arm"));

    // A point behind the yaw axis gets the map's numbers behind it; a version 1 map,
    // which holds none, says so instead of passing the front's off as the point's.
    let behind = |map: &str| {
        let o = run(&[
            "reach",
            "--map",
            map,
            "--point",
            "-0.25,0.05,0.02",
            "--json",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let o = run(&["reach", "--map", map, "--point", "-0.25,0.05,0.02"]);
        (v, String::from_utf8_lossy(&o.stdout).to_string())
    };
    let (v, text) = behind(map);
    assert_eq!(v["cell_behind_the_yaw_axis"], true);
    assert!(text.contains("behind the yaw axis"), "{text}");
    let v1: String = std::fs::read_to_string(map)
        .unwrap()
        .lines()
        .map(|l| match l {
            "# pioneer-arm reach map v2" => "# pioneer-arm reach map v1".to_string(),
            l if l.starts_with('#') => l.to_string(),
            l => l.split(',').take(9).collect::<Vec<_>>().join(","),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let old = d.join("reach-map-v1.txt");
    std::fs::write(&old, v1).unwrap();
    let (v, text) = behind(old.to_str().unwrap());
    assert_eq!(v["cell_behind_the_yaw_axis"], false);
    assert!(text.contains("holds nothing behind it"), "{text}");
}

#[test]
fn bad_map_arguments_exit_2_with_clear_messages() {
    let d = dir("bad");
    let out = d.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["workspace", "--resolution", "0", "--out", out],
            "--resolution",
        ),
        (
            vec!["workspace", "--resolution", "fine", "--out", out],
            "not a length",
        ),
        (
            vec!["workspace", "--resolution", "0.1mm", "--out", out],
            "finer than 0.5 mm",
        ),
        (
            vec!["workspace", "--directions", "0", "--out", out],
            "--directions",
        ),
        (
            vec!["workspace", "--deck", "0,0,0,0,1,1", "--out", out],
            "min < max",
        ),
        (
            vec!["workspace", "--heights", "0.0201,0.0204", "--out", out],
            "0.0201 and 0.0204 are both 20 mm, the charts' names (top-z20mm)",
        ),
        (
            vec!["limits", "--set", "base.min=300", "--out", out],
            "outside 0..255",
        ),
        (
            vec!["limits", "--set", "elbow.low=30", "--out", out],
            "unknown bound",
        ),
        (
            vec!["limits", "--set", "knee.min=30", "--out", out],
            "unknown joint",
        ),
        (
            vec!["limits", "--set", "base.min=240", "--out", out],
            "invalid arm",
        ),
    ] {
        let o = run(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn limits_reports_the_change_sensitivity_and_task_points() {
    let d = dir("limits");
    let o = run(&[
        "limits",
        "--set",
        "elbow.max=150",
        "--resolution",
        "20mm",
        "--directions",
        "30",
        "--sensitivity-step",
        "10",
        "--check",
        concat!(env!("CARGO_MANIFEST_DIR"), "/programs/stacking.toml"),
        "--out",
        d.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let before = v["before"]["volume_m3"].as_f64().unwrap();
    let after = v["after"]["volume_m3"].as_f64().unwrap();
    assert!(
        after < before,
        "narrowing the elbow must lose volume: {before} → {after}"
    );
    assert_eq!(v["sensitivity"].as_array().unwrap().len(), 10);
    // The stacking task needs the elbow up to ~230 ticks: its points stop being reachable.
    let points = v["task_points"].as_array().unwrap();
    assert!(
        points
            .iter()
            .any(|p| p.as_str().unwrap().contains("stops being reachable")),
        "{points:?}"
    );
    assert!(d.join("index.html").exists() && d.join("limits-overlay.png").exists());
    // The counts agree with the volume: what is lost is in cells lost or in cells
    // reachable over fewer azimuths, and the grid is the one computed.
    assert_eq!(v["resolution_m"], 0.02);
    let lost = v["volume_lost_m3"].as_f64().unwrap();
    let gained = v["volume_gained_m3"].as_f64().unwrap();
    assert!(((gained - lost) - (after - before)).abs() < 1e-12);
    assert!(lost > 0.0);
    assert!(v["cells_lost"].as_u64().unwrap() + v["cells_narrowed"].as_u64().unwrap() > 0);
}

#[test]
fn limits_says_the_grid_it_computed_and_counts_what_the_volume_loses() {
    // `limits` printed "grid: 10.0 mm cells" while its help said 5 mm, and "cells lost: 0,
    // gained: 0" beside a volume drop.
    let d = dir("limits-grid");
    let o = run(&[
        "limits",
        "--set",
        "shoulder.min=60",
        "--directions",
        "20",
        "--pitch-step",
        "10",
        "--sensitivity-step",
        "0",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("grid: 10 mm cells, 20 directions"), "{text}");
    let help = String::from_utf8_lossy(&run(&["limits", "--help"]).stdout).to_string();
    assert!(help.contains("[default: 10mm"), "{help}");
    let change: f64 = text
        .split("m³ (")
        .nth(1)
        .and_then(|t| t.split(" m³)").next())
        .unwrap()
        .parse()
        .unwrap();
    if change < 0.0 {
        assert!(
            !text.contains("cells lost: 0, gained: 0; reachable over fewer azimuths: 0"),
            "{text}"
        );
    }
}

#[test]
fn limits_checks_a_weld_job_point_by_point() {
    let d = dir("limits-weld");
    let o = run(&[
        "limits",
        "--set",
        "wrist_pitch.max=192",
        "--resolution",
        "30mm",
        "--directions",
        "20",
        "--sensitivity-step",
        "0",
        "--check",
        concat!(env!("CARGO_MANIFEST_DIR"), "/programs/weld-line.toml"),
        "--out",
        d.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points: Vec<&str> = v["task_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    // weld-line's program needs the wrist pitch up to 198 ticks at the seam's +y end.
    assert!(!points.is_empty(), "{points:?}");
    assert!(
        points
            .iter()
            .all(|p| p.contains("weld-line.toml: seam point at s =")
                && p.ends_with("stops being reachable"))
    );
    assert!(
        points.iter().any(|p| p.contains("s = 100.0 mm")),
        "{points:?}"
    );
    // Every reported point needs more wrist pitch than the new limit allows: the untouched
    // start of the seam stays reachable.
    assert!(
        !points.iter().any(|p| p.contains("s = 0.0 mm")),
        "{points:?}"
    );
}

/// The programmable-accuracy layer in --json: a tolerance only adds cells and never makes
/// the best or the median worse; the numbers are plausible tick errors.
#[test]
fn the_programmable_accuracy_layer_improves_with_a_pitch_tolerance() {
    let json = |tol: &str, name: &str| -> serde_json::Value {
        let d = dir(name);
        let mut args = vec!["--json", "workspace"];
        args.extend(COARSE);
        args.extend(["--pitch-tolerance", tol, "--out", d.to_str().unwrap()]);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        doc["programmable_accuracy"].clone()
    };
    let (a, b) = (json("0", "accuracy-0"), json("10", "accuracy-10"));
    let n = |v: &serde_json::Value| v["cells"].as_u64().unwrap();
    let m = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    assert!(n(&a) > 0 && n(&b) >= n(&a), "{a} {b}");
    assert!(m(&b, "best_m") <= m(&a, "best_m"), "{a} {b}");
    // One tick moves the tool by millimetres: the best is below that, never zero.
    assert!(m(&a, "median_m") > 0.0 && m(&a, "median_m") < 0.003, "{a}");
    assert_eq!(b["pitch_tolerance_deg"].as_f64(), Some(10.0));
}

#[test]
fn with_a_wall_the_page_gives_the_volume_over_the_azimuths_reached_and_the_conservative_one() {
    let d = dir("wall");
    let mut args = vec!["--json", "workspace", "--scene", "programs/wall-scene.toml"];
    args.extend(COARSE);
    args.extend(["--out", d.to_str().unwrap()]);
    let o = run(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (true_v, every) = (
        v["volume_m3"].as_f64().unwrap(),
        v["volume_every_azimuth_m3"].as_f64().unwrap(),
    );
    assert!(true_v > every, "{v}");
    assert_eq!(v["azimuth_samples"], 180);
    let html = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(
        html.contains(&format!(
            "{true_v:.4} m³ over the azimuths each ring is reached at (tried every 2°); {every:.4} m³ reached at every azimuth the base allows (conservative)"
        )),
        "{html}"
    );
    // The azimuth chart comes first, with its file.
    assert!(d.join("azimuths-reached.png").exists());
    let first = html.find("azimuths-reached.png").unwrap();
    assert!(first < html.find("reachability-index.png").unwrap());
    // The point in front of the wall's foot: reach says reachable on this map.
    let o = run(&[
        "reach",
        "--map",
        d.join("reach-map.txt").to_str().unwrap(),
        "--point",
        "0.25,0,0.02",
    ]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        String::from_utf8_lossy(&o.stdout).starts_with("(0.2500, 0.0000, 0.0200) m: reachable")
    );
}

#[test]
fn work_estimated_beyond_ten_minutes_is_refused_at_once_naming_the_flag_that_accepts_it() {
    let out = dir("work-limit");
    let o = run(&[
        "workspace",
        "--resolution",
        "0.5mm",
        "--directions",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--directions: the map would take about"), "{e}");
    assert!(
        e.contains("minutes") && e.contains("--no-work-limit"),
        "{e}"
    );
    assert!(!out.join("reach-map.txt").exists());
    // A scene of 1000 boxes in reach.
    let boxes: String = (0..1000)
        .map(|i| {
            let x = -0.3 + 0.0006 * i as f64;
            format!(
                "[[box]]\nmin = [{x}, 0.2, 0.1]\nmax = [{}, 0.21, 0.11]\n",
                x + 0.0005
            )
        })
        .collect();
    let scene = out.join("scene.toml");
    std::fs::write(&scene, boxes).unwrap();
    let o = run(&[
        "workspace",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--no-work-limit"), "{e}");
    assert!(!out.join("reach-map.txt").exists());
}

/// What broke: the example of `limits --help`, `--deg --set elbow.max=45`, exited 2 ("center
/// 127 is outside [min, max] = [25, 77]"): with --deg the bound was taken as the servo's,
/// and the elbow's servo runs against its model angle. Now it is the model's maximum,
/// and the terminal, the page and the JSON give it both ways.
#[test]
fn limits_in_degrees_set_the_models_bound_and_say_it_both_ways() {
    let d = dir("limits-deg");
    let o = run(&[
        "limits",
        "--deg",
        "--set",
        "elbow.max=45",
        "--resolution",
        "20mm",
        "--directions",
        "10",
        "--sensitivity-step",
        "0",
        "--out",
        d.to_str().unwrap(),
        "--json",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["changes"][0];
    assert_eq!(c["joint"], "elbow");
    assert_eq!(c["bound"], "max");
    assert_eq!(c["servo_bound"], "min");
    assert_eq!(c["asked_deg"], 45.0);
    let deg = c["deg"].as_f64().unwrap();
    assert!(deg <= 45.0 && deg > 45.0 - 0.9, "{deg}");
    let page = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(
        page.contains("elbow model max ") && page.contains("(asked 45°): servo min tick "),
        "the page does not give the change both ways"
    );
}

/// The examples of `limits --help` run as written (from a scratch directory holding the
/// committed programs, so that the default output lands there), and exit 0.
#[test]
fn the_limits_help_examples_run() {
    let help = String::from_utf8_lossy(&run(&["limits", "--help"]).stdout).to_string();
    let examples: Vec<&str> = help
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("pioneer-arm limits "))
        .collect();
    assert_eq!(examples.len(), 3, "{help}");
    let d = dir("limits-help");
    std::fs::create_dir_all(d.join("programs")).unwrap();
    for file in ["stacking.toml", "pack-scene.toml"] {
        std::fs::copy(
            common::root().join("programs").join(file),
            d.join("programs").join(file),
        )
        .unwrap();
    }
    for example in examples {
        let mut args: Vec<String> = example
            .split_whitespace()
            .skip(1)
            .map(|a| {
                // Into the scratch directory rather than /tmp.
                if a == "/tmp/limits" {
                    d.join("tmp-limits").display().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        if example.contains("--safe") {
            // A smaller proof and grid: the debug build is slow.
            args.extend(
                [
                    "--proof-budget",
                    "50000",
                    "--resolution",
                    "50mm",
                    "--directions",
                    "10",
                ]
                .map(String::from),
            );
        }
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
            .args(&args)
            .current_dir(&d)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{example}: {}",
            common::stderr(&o)
        );
    }
    assert!(d.join("reports/limits/index.html").exists());
    assert!(d.join("tmp-limits/index.html").exists());
    assert!(d.join("safe.toml").exists() && d.join("reports/limits-safe/index.html").exists());
}

/// `limits --curves`: ten curves in the JSON and one chart per joint; each curve equals a
/// direct `limits --set` of its bound at the ticks tried (to 1e-9 m³), and never falls as
/// its bound loosens.
#[test]
fn limits_curves_equal_direct_what_ifs_end_to_end() {
    let grid = [
        "--resolution",
        "40mm",
        "--directions",
        "12",
        "--pitch-step",
        "10",
    ];
    let d = dir("limits-curves");
    let mut args = vec!["limits", "--curves", "--json", "--out", d.to_str().unwrap()];
    args.extend(grid);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 10);
    for joint in ["base", "shoulder", "elbow", "wrist_roll", "wrist_pitch"] {
        assert!(
            d.join(format!("limits-curve-{joint}.png")).exists(),
            "{joint}"
        );
    }
    let page = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(page.contains("limits-curve-elbow.png"));
    for (c, k) in curves
        .iter()
        .zip([3usize, 40, 17, 60, 9, 33, 50, 2, 25, 70])
    {
        let ticks = c["ticks"].as_array().unwrap();
        let volumes = c["volume_m3"].as_array().unwrap();
        let servo_bound = c["servo_bound"].as_str().unwrap();
        let loosening: Vec<f64> = volumes.iter().map(|x| x.as_f64().unwrap()).collect();
        for pair in loosening.windows(2) {
            match servo_bound {
                "min" => assert!(pair[0] >= pair[1] - 1e-12, "{c}"),
                _ => assert!(pair[1] >= pair[0] - 1e-12, "{c}"),
            }
        }
        let k = k.min(ticks.len() - 1);
        let set = format!(
            "{}.{servo_bound}={}",
            c["joint"].as_str().unwrap(),
            ticks[k]
        );
        let out = d.join(format!("direct-{set}"));
        let mut direct = vec![
            "limits",
            "--set",
            &set,
            "--sensitivity-step",
            "0",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ];
        direct.extend(grid);
        let o = run(&direct);
        assert_eq!(o.status.code(), Some(0), "{set}: {}", common::stderr(&o));
        let w: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let (curve, direct) = (
            volumes[k].as_f64().unwrap(),
            w["after"]["volume_m3"].as_f64().unwrap(),
        );
        assert!((curve - direct).abs() < 1e-9, "{set}: {curve} vs {direct}");
    }
}

/// `limits --safe`: the description it writes reads back (as `--arm`) and plans the kept
/// task, and it names what binds each moved bound. (The proof itself is checked against
/// an independent sampler and by brute force in the planning crate's tests.)
#[test]
fn limits_safe_writes_a_description_that_keeps_the_task_and_clears_the_pack() {
    let d = dir("limits-safe");
    let safe = d.join("safe.toml");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/programs/pack-scene.toml");
    let task = concat!(env!("CARGO_MANIFEST_DIR"), "/programs/stacking.toml");
    let o = run(&[
        "limits",
        "--safe",
        "--scene",
        scene,
        "--keep",
        task,
        "--proof-budget",
        "50000",
        "--resolution",
        "50mm",
        "--directions",
        "10",
        "-o",
        safe.to_str().unwrap(),
        "--report",
        d.join("report").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (before, after) = (
        v["before"]["volume_m3"].as_f64().unwrap(),
        v["after"]["volume_m3"].as_f64().unwrap(),
    );
    assert!(after < before && after > 0.3 * before, "{before} → {after}");
    let bounds = v["bounds"].as_array().unwrap();
    assert_eq!(bounds.len(), 10);
    assert!(bounds.iter().any(|b| b["binding"]["kind"] == "scene"
        && b["binding"]["scene_box"] == "battery pack"));
    let text = std::fs::read_to_string(&safe).unwrap();
    assert!(text.contains("scene box `battery pack`"), "{text}");
    assert!(d.join("report/index.html").exists());
    // The description reads back and the kept task still plans with it.
    let planned = d.join("stacking.csv");
    let o = run(&[
        "--arm",
        safe.to_str().unwrap(),
        "pick-place",
        task,
        "-o",
        planned.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
}

/// A scene in `d` with a post beside the stacking task's red pick point, which the
/// committed stacking program reaches into.
fn post_scene(d: &Path) -> PathBuf {
    let scene = d.join("scene.toml");
    std::fs::write(
        &scene,
        "mounting_plane = true\n[[box]]\nname = \"post\"\nmin = [0.22, -0.13, 0.0]\nmax = [0.26, -0.09, 0.2]\n",
    )
    .unwrap();
    scene
}

/// A kept program with a keyframe in the scene exits 1 naming the program, the keyframe
/// and the box, and writes nothing.
#[test]
fn limits_safe_names_a_kept_keyframe_that_strikes_the_scene() {
    let d = dir("limits-safe-conflict");
    let scene = post_scene(&d);
    let safe = d.join("safe.toml");
    let o = run(&[
        "limits",
        "--safe",
        "--scene",
        scene.to_str().unwrap(),
        "--keep",
        concat!(env!("CARGO_MANIFEST_DIR"), "/programs/stacking.csv"),
        "-o",
        safe.to_str().unwrap(),
        "--report",
        d.join("report").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{text} {}", common::stderr(&o));
    assert!(
        text.contains("programs/stacking.csv: keyframe 2 (red: to above pick (gripper open)) puts the wrist into scene box `post`"),
        "{text}"
    );
    assert!(!safe.exists() && !d.join("report").exists());
}

/// `--safe` checks where it will write before it searches: an output under a file exits 2
/// at once (before the kept program's conflict with the scene, exit 1, is even found).
#[test]
fn limits_safe_checks_its_outputs_before_the_search() {
    let d = dir("limits-safe-outputs");
    let scene = post_scene(&d);
    let file = d.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let o = run(&[
        "limits",
        "--safe",
        "--scene",
        scene.to_str().unwrap(),
        "--keep",
        concat!(env!("CARGO_MANIFEST_DIR"), "/programs/stacking.csv"),
        "-o",
        file.join("safe.toml").to_str().unwrap(),
        "--report",
        d.join("report").to_str().unwrap(),
    ]);
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("a-file"), "{err}");
    assert!(!d.join("report").exists());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
}

/// `--safe` refuses the flags of a what-if that it would ignore, naming them, and starts
/// from the limits `--set` gives.
#[test]
fn limits_safe_refuses_what_it_would_ignore_and_starts_from_set() {
    let d = dir("limits-safe-flags");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/programs/pack-scene.toml");
    let out = d.join("safe.toml");
    for (flag, extra) in [
        ("--curves", vec!["--curves"]),
        ("--check", vec!["--check", scene]),
    ] {
        let mut args = vec![
            "limits",
            "--safe",
            "--scene",
            scene,
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(common::stderr(&o).contains(flag), "{}", common::stderr(&o));
    }
    let o = run(&[
        "limits",
        "--safe",
        "--scene",
        scene,
        "--set",
        "shoulder.min=110",
        "--proof-budget",
        "20000",
        "--resolution",
        "50mm",
        "--directions",
        "10",
        "--json",
        "-o",
        out.to_str().unwrap(),
        "--report",
        d.join("report").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let shoulder_min = v["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["joint"] == "shoulder" && b["servo_bound"] == "min")
        .unwrap()
        .clone();
    assert!(
        shoulder_min["was_tick"].as_u64().unwrap() == 110,
        "{shoulder_min}"
    );
    assert!(
        shoulder_min["tick"].as_u64().unwrap() >= 110,
        "{shoulder_min}"
    );
}
