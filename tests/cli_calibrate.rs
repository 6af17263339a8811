//! End-to-end tests of `pioneer-arm calibrate --plan` and `--fit`: the plan runs as a
//! program, the worked example fits to its synthetic truth, a fitted description works
//! with every `--arm` command, and bad measurement files exit 2 with file, line and
//! column and write nothing.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::{Path, PathBuf};

use arm::Arm;
use serde_json::Value;

mod common;

use common::{root, run, stderr};

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-calibrate");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_plan_is_a_runnable_program_with_a_template_of_its_poses() {
    let prog = scratch("plan.csv");
    let o = run(&["calibrate", "--plan", "30", "-o", s(&prog), "--seed", "4"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let template = prog.with_file_name("plan-measurements.csv");
    let arm = Arm::nominal();
    let program = program::Program::read(&prog, &arm).unwrap();
    assert!(program.validate(&arm).is_empty());
    // Home, 30 × (arrive, dwell), home.
    assert_eq!(program.keyframes.len(), 62);
    let text = std::fs::read_to_string(&template).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect();
    assert_eq!(rows.len(), 30);
    for (k, row) in rows.iter().enumerate() {
        let f: Vec<&str> = row.split(',').collect();
        let arrive = &program.keyframes[1 + 2 * k];
        assert_eq!(f[0], arrive.label);
        let ticks: Vec<u8> = f[1..6].iter().map(|t| t.parse().unwrap()).collect();
        assert_eq!(ticks, arrive.ticks[..5].to_vec());
        assert_eq!(&f[6..], ["", "", ""]);
        // A dwell at each pose, at the same ticks.
        let dwell = &program.keyframes[2 + 2 * k];
        assert_eq!(dwell.ticks, arrive.ticks);
        assert!((dwell.time_s - arrive.time_s - 5.0).abs() < 1e-9);
        // Clear of the plane (elbow, wrist and tool at least 3 cm up).
        let q = arm.angles_from_ticks(&ticks.clone().try_into().unwrap());
        assert!(arm.joint_points(&q)[1..].iter().all(|p| p.z >= 0.03));
    }
    let o = run(&["run", s(&prog), "--dry-run"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The unfilled template is refused, located at its first empty x.
    let o = run(&[
        "calibrate",
        "--fit",
        s(&template),
        "-o",
        s(&scratch("never.toml")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(":5:7: column `x`: the field is empty"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_worked_example_fits_to_its_synthetic_truth() {
    let out = scratch("fitted.toml");
    let report = scratch("report");
    let o = run(&[
        "calibrate",
        "--fit",
        "programs/calibration-measurements.csv",
        "--geometry",
        "--frame",
        "-o",
        s(&out),
        "--report",
        s(&report),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // Pose 18 was mis-measured by 20 mm: flagged, and only it.
    let outliers = v["outliers"].as_array().unwrap();
    assert_eq!(outliers.len(), 1);
    assert_eq!(outliers[0]["label"], "measure 18");
    assert!(v["rms_m"].as_f64().unwrap() < 0.6e-3);
    assert!(v["held_out_rms_m"].as_f64().unwrap() < 0.8e-3);
    let undetermined: Vec<&str> = v["undetermined"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u.as_str().unwrap())
        .collect();
    assert!(
        undetermined
            .iter()
            .any(|u| u.starts_with("base.center held") && u.contains("frame.rotation_z"))
    );
    // The fitted centres of servos 2–5 are the synthetic truth within half a tick.
    let fitted = Arm::from_toml_str(&std::fs::read_to_string(&out).unwrap(), "fitted").unwrap();
    let truth = calibration::synthetic::perturbed_arm(&Arm::nominal());
    for j in 1..5 {
        assert!((fitted.joints[j].center() - truth.joints[j].center()).abs() < 0.5);
        assert!(
            (fitted.joints[j].ticks_per_90() / truth.joints[j].ticks_per_90() - 1.0).abs() < 0.005
        );
    }
    let fit = fitted.fit.as_ref().unwrap();
    assert_eq!(fit.poses, 40);
    assert!(report.join("index.html").is_file() && report.join("residuals.png").is_file());
    // describe shows the provenance as comments, and every --arm command takes the file.
    let o = run(&["--arm", s(&out), "describe"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("# Fitted to 40 measured poses (programs/calibration-measurements.csv)"),
        "{text}"
    );
    assert!(
        text.contains("# tool-point RMS per coordinate 0.4"),
        "{text}"
    );
    assert!(text.contains("ticks_per_90_fitted = ") && text.contains("(1 s.e. of the fit)"));
    assert_eq!(Arm::from_toml_str(&text, "described").unwrap(), fitted);
    for args in [
        vec!["fk", "--ticks", "--joints", "100,150,90,140,80"],
        vec!["ik", "--target", "0.25,0.05,0.02", "--pitch", "0"],
        vec!["simulate", "programs/stacking.csv"],
    ] {
        let mut a = vec!["--arm", s(&out)];
        a.extend(args.iter());
        let o = run(&a);
        // simulate may report a broken constraint (exit 1) for a program made for the
        // nominal arm; it must not refuse the description.
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    // FK of the fitted description is the model the fit used: its prediction in the
    // fitted frame matches the measured point of a pose the fit kept.
    let frame_t = v["frame_translation_m"].as_array().unwrap();
    let frame_w = v["frame_rotation_vector_rad"].as_array().unwrap();
    let t = nalgebra::Vector3::new(
        frame_t[0].as_f64().unwrap(),
        frame_t[1].as_f64().unwrap(),
        frame_t[2].as_f64().unwrap(),
    );
    let w = nalgebra::Vector3::new(
        frame_w[0].as_f64().unwrap(),
        frame_w[1].as_f64().unwrap(),
        frame_w[2].as_f64().unwrap(),
    );
    let frame =
        nalgebra::Isometry3::from_parts(t.into(), nalgebra::UnitQuaternion::from_scaled_axis(w));
    let text =
        std::fs::read_to_string(root().join("programs/calibration-measurements.csv")).unwrap();
    let data = calibration::measurements::Measurements::parse(&text, "m").unwrap();
    let pose = &data.poses[0];
    let p = calibration::synthetic::measure(&fitted, &frame, &pose.ticks);
    let after = v["per_pose"][0]["after_m"].as_f64().unwrap();
    assert!(((p - pose.meas_p_tool).norm() - after).abs() < 1e-9);
}

#[test]
fn bad_measurement_files_exit_2_with_file_line_and_column_and_write_nothing() {
    let good =
        std::fs::read_to_string(root().join("programs/calibration-measurements.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let header = lines.iter().position(|l| l.starts_with("label,")).unwrap();
    let first = header + 1; // 0-based index of the first pose; its line is first + 1
    let row = lines[first];
    let with_row = |new: &str| {
        let mut l = lines.clone();
        l[first] = new;
        l.join("\n") + "\n"
    };
    let fields: Vec<&str> = row.split(',').collect();
    let replace = |col: usize, v: &str| {
        let mut f = fields.clone();
        f[col] = v;
        f.join(",")
    };
    let line = first + 1;
    let cases = [
        (
            with_row(&replace(3, "")),
            format!(":{line}:4: column `elbow`: the field is empty"),
        ),
        (
            with_row(&fields[..8].join(",")),
            format!(":{line}: expected 9 fields"),
        ),
        (
            with_row(&replace(7, "0.1x")),
            format!(":{line}:8: column `y`: \"0.1x\" is not a number"),
        ),
        (
            with_row(&replace(2, "256")),
            format!(":{line}:3: column `shoulder`: tick 256 is outside 0..255"),
        ),
        (
            with_row(&replace(2, "-3")),
            format!(":{line}:3: column `shoulder`: tick -3 is outside 0..255"),
        ),
        (
            with_row(&replace(6, "10.0")),
            format!(":{line}:7: column `x`: 10.0 m is outside ±3 m"),
        ),
        (
            with_row(&replace(8, "NaN")),
            format!(":{line}:9: column `z`: must be a finite number"),
        ),
        (
            with_row(&replace(8, "-inf")),
            format!(":{line}:9: column `z`: must be a finite number"),
        ),
        (
            with_row(&replace(8, "1e308")),
            format!(":{line}:9: column `z`: 1e308 m is outside ±3 m"),
        ),
        (
            lines[..header + 11].join("\n") + "\n",
            format!(
                ":{}: 10 distinct measured poses for 23 free parameters",
                header + 11
            ),
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let input = scratch(&format!("bad-{k}.csv"));
        std::fs::write(&input, text).unwrap();
        let out = scratch(&format!("bad-{k}.toml"));
        let report = scratch(&format!("bad-{k}-report"));
        let o = run(&[
            "calibrate",
            "--fit",
            s(&input),
            "--geometry",
            "--frame",
            "-o",
            s(&out),
            "--report",
            s(&report),
        ]);
        assert_eq!(o.status.code(), Some(2), "case {k}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("{}{want}", input.display())),
            "case {k}: {err}\nwanted {want}"
        );
        assert!(!out.exists() && !report.exists(), "case {k} wrote output");
    }
}

#[test]
fn measurements_in_another_frame_without_frame_are_not_a_calibration() {
    let out = scratch("wrong-frame.toml");
    let report = scratch("wrong-frame-report");
    let o = run(&[
        "calibrate",
        "--fit",
        "programs/calibration-measurements.csv",
        "-o",
        s(&out),
        "--report",
        s(&report),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("try --frame") && text.contains("nothing written"),
        "{text}"
    );
    assert!(!out.exists() && !report.exists());
}

#[test]
fn bad_numbers_in_the_flags_exit_2_and_write_nothing() {
    let prog = scratch("flags.csv");
    let fitted = scratch("flags.toml");
    for (flag, v) in [
        ("--dwell", "nan"),
        ("--dwell", "inf"),
        ("--dwell", "-1"),
        ("--dwell", "1e308"),
        ("--clearance", "nan"),
        ("--clearance", "-inf"),
        ("--clearance", "1e308"),
        ("--candidates", "10"),
    ] {
        let o = run(&["calibrate", "--plan", "40", "-o", s(&prog), flag, v]);
        assert_eq!(o.status.code(), Some(2), "{flag} {v}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{flag} {v}: {}", stderr(&o));
        assert!(!prog.exists());
    }
    // Tiny but valid: a dwell of 1e-320 s rounds to the next millisecond.
    let o = run(&[
        "calibrate",
        "--plan",
        "12",
        "-o",
        s(&prog),
        "--dwell",
        "1e-320",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["poses"].as_array().unwrap().len(), 12);
    assert_eq!(v["keyframes"], 26);
    for v in ["nan", "inf", "0", "-1"] {
        let o = run(&[
            "calibrate",
            "--fit",
            "programs/calibration-measurements.csv",
            "--frame",
            "-o",
            s(&fitted),
            "--max-rms",
            v,
        ]);
        assert_eq!(o.status.code(), Some(2), "--max-rms {v}: {}", stderr(&o));
        assert!(stderr(&o).contains("--max-rms") && !fitted.exists());
    }
}

/// A synthetic measurements file (the perturbed arm in its base frame, 0.3 mm noise) with
/// pose `bad` 20 mm off, behind three comment lines: its text.
fn synthetic_file(bad: usize) -> String {
    let poses: Vec<[u8; 5]> = (0..24u32)
        .map(|k| {
            let t = |a: u32, b: u32, lo: u32, span: u32| (lo + (a * k + b) % span) as u8;
            [
                t(37, 11, 40, 170),
                t(53, 29, 90, 100),
                t(71, 5, 70, 120),
                t(29, 17, 40, 170),
                t(47, 3, 60, 130),
            ]
        })
        .collect();
    let data = calibration::synthetic::measurements(
        &calibration::synthetic::perturbed_arm(&Arm::nominal()),
        &nalgebra::Isometry3::identity(),
        &poses,
        0.3e-3,
        &[bad],
        20e-3,
        7,
    );
    calibration::synthetic::to_csv(&data, "synthetic\nthree comment lines\nbefore the header")
}

/// The verdict comes first: the held-out RMS against --max-rms, the outlier named by the
/// line of the file it is on, with its row's ticks — in the terminal, in --json and first
/// on the page; a bound just below the held-out RMS flips it, and the fit is written
/// either way (exit 0).
#[test]
fn the_verdict_names_the_outlier_by_its_line_and_flips_with_max_rms() {
    let bad = 13;
    let text = synthetic_file(bad);
    let file = scratch("verdict-measurements.csv");
    std::fs::write(&file, &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with(&format!("{},", calibration::plan::pose_label(bad))))
        .unwrap()
        + 1;
    let row: Vec<&str> = text.lines().nth(line - 1).unwrap().split(',').collect();
    let ticks = row[1..6].join(", ");
    let fit = |max_rms_mm: f64, json: bool, name: &str| {
        let out = scratch(&format!("{name}.toml"));
        let report = scratch(name);
        let max = format!("{max_rms_mm}");
        let mut args = vec![
            "calibrate",
            "--fit",
            s(&file),
            "--folds",
            "4",
            "--max-rms",
            &max,
            "-o",
            s(&out),
            "--report",
            s(&report),
        ];
        if json {
            args.push("--json");
        }
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(out.is_file(), "the fit is written");
        let page = std::fs::read_to_string(report.join("index.html")).unwrap();
        (String::from_utf8(o.stdout).unwrap(), page)
    };
    let (doc, _) = fit(5.0, true, "verdict-loose");
    let v: Value = serde_json::from_str(&doc).unwrap();
    let held_out = v["heldout_rms_m"].as_f64().unwrap();
    let own = v["rms_m"].as_f64().unwrap();
    assert_eq!(v["held_out_rms_m"].as_f64(), Some(held_out));
    assert!(own < 0.99 * held_out, "{own} {held_out}");
    assert_eq!(v["max_rms_m"].as_f64(), Some(5e-3));
    assert_eq!(v["meets_tolerance"], Value::Bool(true));
    assert_eq!(v["verdict_based_on"], "held_out");
    let outliers = v["outliers"].as_array().unwrap();
    assert_eq!(outliers.len(), 1);
    assert_eq!(outliers[0]["line"].as_u64(), Some(line as u64));
    let t: Vec<String> = outliers[0]["ticks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap().to_string())
        .collect();
    assert_eq!(t.join(", "), ticks);
    assert_eq!(outliers[0]["angles_rad"].as_array().unwrap().len(), 5);
    assert_eq!(outliers[0]["measured_m"].as_array().unwrap().len(), 3);
    assert!(outliers[0]["residual_m"].as_f64().unwrap() > 10e-3);

    for (factor, meets) in [(1.01, true), (0.99, false)] {
        let bound_mm = held_out * 1e3 * factor;
        let (terminal, page) = fit(bound_mm, false, &format!("verdict-{factor}"));
        let first = terminal.lines().next().unwrap();
        let want = format!(
            "verdict: {} --max-rms {bound_mm:.3} mm: held-out RMS {:.3} mm per coordinate (4-fold cross-validation)",
            if meets { "within" } else { "NOT within" },
            held_out * 1e3
        );
        assert_eq!(first, want, "{terminal}");
        let named = format!("{}:{line} ", s(&file));
        let outlier = terminal.lines().nth(2).unwrap();
        assert!(
            outlier.starts_with(&format!("  {named}"))
                && outlier.contains(&format!("ticks ({ticks})")),
            "{terminal}"
        );
        // The page: the same verdict as its first headline, then the outlier by its line.
        let rows: Vec<&str> = page.split("<tr><th scope=\"row\">").skip(1).collect();
        assert!(
            rows[0].starts_with(&format!(
                "verdict</th><td class=\"value\">{}</td>",
                &want["verdict: ".len()..]
            )),
            "{}",
            rows[0]
        );
        assert!(
            rows[1].starts_with(&format!("outlier: line {line}</th>")),
            "{}",
            rows[1]
        );
        assert!(page.contains(&named));
    }
}

#[test]
fn a_plan_or_a_fit_estimated_beyond_ten_minutes_is_refused_at_once() {
    let dir = scratch("work-limit");
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("plan.csv");
    let o = run(&[
        "calibrate",
        "--plan",
        "1000",
        "--candidates",
        "1000000",
        "-o",
        s(&program),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--candidates: the plan of 1000 poses from 1000000 candidates"),
        "{e}"
    );
    assert!(e.contains("--no-work-limit"), "{e}");
    assert!(!program.exists());
    // The README's plan is far inside the limit.
    let opts = calibration::plan::PlanOptions {
        poses: 40,
        candidates: 3000,
        ..calibration::plan::PlanOptions::default()
    };
    assert!(opts.work_estimate_s() < 1.0);
    // 12 000 measured rows with twenty folds (the reading, not the estimate, takes the
    // time of this test: a few rows).
    let text =
        std::fs::read_to_string(root().join("programs/calibration-measurements.csv")).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    let mut many = format!("{}\n", rows[0]);
    for i in 0..12_000 {
        many += rows[1 + i % (rows.len() - 1)];
        many.push('\n');
    }
    let measurements = dir.join("many.csv");
    std::fs::write(&measurements, many).unwrap();
    let fitted = dir.join("fitted.toml");
    let o = run(&[
        "calibrate",
        "--fit",
        s(&measurements),
        "--folds",
        "20",
        "-o",
        s(&fitted),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--fit: the fit of 12000 measured rows with 20 folds"),
        "{e}"
    );
    assert!(!fitted.exists());
    // The worked example's 40 rows are far inside it.
    assert!(calibration::fit::work_estimate_s(40, 5) < 1.0);
}
