#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! `pioneer-arm weld` end to end: the program and the charts are written, the summary
//! and --json carry the stages' numbers; a seam out of reach exits 1 and a bad job exits
//! 2, neither writing anything.

use std::path::{Path, PathBuf};

mod common;

use common::run;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("cli-weld", name)
}

fn job_with(dir: &Path, from: &str, to: &str) -> PathBuf {
    example_with(dir, "weld-line", from, to)
}

/// `programs/<example>.toml` with `from` replaced by `to`, written into `dir`.
fn example_with(dir: &Path, example: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("programs/{example}.toml")),
    )
    .unwrap()
    .replace(from, to);
    let p = dir.join("job.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn weld_writes_the_program_the_charts_and_the_summary() {
    let dir = scratch("ok");
    let csv = dir.join("w.csv");
    let charts = dir.join("charts");
    let o = run(&[
        "weld",
        "programs/weld-arc.toml",
        "-o",
        csv.to_str().unwrap(),
        "--out",
        charts.to_str().unwrap(),
        "--points",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "wrote ",
        "1: sweep",
        "final",
        "|l* - l_CL1|",
        "tip error, ticks",
        "theta1 [deg]",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
    // The program is the committed example.
    assert_eq!(
        std::fs::read_to_string(&csv)
            .unwrap()
            .replace("weld-arc.toml", "-"),
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("programs/weld-arc.csv")
        )
        .unwrap()
        .replace("weld-arc.toml", "-")
    );
    for f in [
        "fig11-l-star.png",
        "fig11-l-star.svg",
        "l-star-strip.png",
        "inputs.png",
        "wire-top.png",
        "wire-side.png",
        "errors.png",
        "theta.png",
        "points.csv",
    ] {
        assert!(charts.join(f).is_file(), "{f}");
    }
    // points.csv: a header and one row per seam point.
    let points = std::fs::read_to_string(charts.join("points.csv")).unwrap();
    assert!(points.starts_with("point,s_m,"));
    assert_eq!(points.lines().count(), 1 + 20);
}

#[test]
fn weld_json_carries_every_stage() {
    let dir = scratch("json");
    let csv = dir.join("w.csv");
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["fitted"]["residual_m"]["max"].as_f64().unwrap() <= 1e-9);
    assert!(v["stage1"]["residual_m"]["max"].as_f64().unwrap() > 1e-9);
    assert_eq!(v["points"].as_array().unwrap().len(), 21);
    assert!(v["max_interpolation_error_m"].as_f64().unwrap() <= 0.0005);
    assert!(v["charts"].as_array().unwrap().is_empty());
}

#[test]
fn a_seam_out_of_reach_exits_1_and_writes_nothing_unless_asked() {
    let dir = scratch("far");
    let job = job_with(&dir, "to = [0.40, 0.05, 0.02]", "to = [0.50, 0.05, 0.02]");
    let csv = dir.join("far.csv");
    let o = run(&[
        "weld",
        job.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot be welded")
            && err.contains("misses by")
            && err.contains("--skip-unreachable"),
        "{err}"
    );
    assert!(!csv.exists());
    let o = run(&[
        "weld",
        job.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
        "--skip-unreachable",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("skipped: point at s ="));
    assert!(csv.is_file());
}

#[test]
fn a_bad_job_exits_2_naming_the_file_line_and_key() {
    let dir = scratch("bad");
    let job = job_with(&dir, "stick_out_m = 0.03", "stick_out_m = -0.03");
    let csv = dir.join("bad.csv");
    let o = run(&["weld", job.to_str().unwrap(), "-o", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("job.toml:") && err.contains("wire.stick_out_m"),
        "{err}"
    );
    assert!(!csv.exists());
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        csv.to_str().unwrap(),
        "--fig11-point",
        "999",
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--fig11-point"));
    assert!(!csv.exists() && !dir.join("c").exists());
}

/// With a cone, on a seam searched in one piece, the best tube is proved: a tolerance
/// below it is one no chain of ticks meets, and the note says so with both numbers.
#[test]
fn a_tolerance_below_the_proved_best_tube_is_named_as_such() {
    let dir = scratch("proved");
    let job = example_with(
        &dir,
        "weld-line-cone",
        "tolerance_m = 0.0015",
        "tolerance_m = 0.0005",
    );
    let csv = dir.join("tight.csv");
    let o = run(&[
        "weld",
        job.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(
        text.contains(
            "warning: the ticks allow no path within the 0.500 mm tolerance: the best chain of one-tick steps keeps the wire tip within 0.757 mm of the seam (this one: 0.757 mm)"
        ),
        "{text}"
    );
}

/// A tolerance the tick lattice cannot meet is still planned (exit 0): the program is
/// written and the verdict says so first, with the best tube the ticks allow, in the
/// summary and in --json, per state of the path too.
#[test]
fn a_tolerance_the_ticks_cannot_meet_is_planned_with_the_verdict_first() {
    let dir = scratch("shortfall");
    let job = job_with(&dir, "tolerance_m = 0.0015", "tolerance_m = 0.0001");
    let csv = dir.join("tight.csv");
    let o = run(&[
        "weld",
        job.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(csv.exists());
    // The verdict comes first, and says the tolerance is not met.
    assert!(
        text.starts_with("verdict: NOT within the 0.100 mm tolerance: "),
        "{text}"
    );
    let o = run(&[
        "--json",
        "weld",
        job.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["tolerance_m"], serde_json::json!(0.0001));
    assert_eq!(doc["meets_tolerance"], serde_json::json!(false));
    // Without a cone the search's least error weighs the wire's angle: the note does not
    // claim that no path exists.
    assert!(
        text.contains("warning: the path leaves the 0.100 mm tolerance"),
        "{text}"
    );
    let over = doc["points_over_tolerance"].as_u64().unwrap();
    let states = doc["path"]["states"].as_array().unwrap();
    let per_state = states
        .iter()
        .filter(|p| p["distance_m"].as_f64().unwrap() > 0.0001)
        .count();
    assert!(over > 0);
    assert_eq!(over as usize, per_state);
    assert!(doc["best_tube_m"].as_f64().unwrap() > 0.0001);
    for s in states {
        for key in ["time_s", "s_m", "distance_m", "wire_rad"] {
            assert!(s[key].as_f64().is_some_and(f64::is_finite), "{key}: {s}");
        }
    }
}

/// `--fig11-point N --json` carries the curve of the paper's Fig. 11 at that point: the
/// four branches, every root (each where its branch's curve crosses l_ČL1), the chosen
/// roots and the θ reference.
#[test]
fn weld_json_carries_the_fig11_curve_of_the_point_asked() {
    let dir = scratch("fig11-json");
    let csv = dir.join("w.csv");
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
        "--fig11-point",
        "7",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = &v["fig11"];
    assert_eq!(f["point"], 7);
    assert!(f["theta_reference"].as_str().unwrap().contains("θ = 0"));
    let l = f["l_cl1_m"].as_f64().unwrap();
    let curves = f["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 4);
    let roots = f["roots"].as_array().unwrap();
    assert!(!roots.is_empty());
    for r in roots {
        let theta = r["theta_rad"].as_f64().unwrap();
        let b = &r["branch"];
        let curve = curves.iter().find(|c| c["branch"] == *b).unwrap()["theta_rad_l_star_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect::<Vec<_>>();
        // The samples either side of the root lie on either side of l_ČL1.
        let step = std::f64::consts::TAU / 720.0;
        let near: Vec<f64> = curve
            .iter()
            .filter(|(t, _)| (t - theta).abs() <= step)
            .map(|(_, v)| v - l)
            .collect();
        assert!(
            near.iter().any(|d| *d <= 1e-9) && near.iter().any(|d| *d >= -1e-9),
            "root at {theta} rad on {b}: {near:?}"
        );
    }
    // The chosen root is among the roots inside the limits, to the fit's precision.
    let chosen = f["fitted"]["theta_rad"].as_f64().unwrap();
    assert!(
        roots.iter().any(|r| r["inside_limits"] == true
            && (r["theta_rad"].as_f64().unwrap() - chosen).abs() < 0.02),
        "{chosen} vs {roots:?}"
    );
    // Without --fig11-point there is none.
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        csv.to_str().unwrap(),
        "--no-charts",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["fig11"].is_null());
}
