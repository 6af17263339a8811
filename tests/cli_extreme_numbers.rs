//! Extreme numbers never crash, hang or exhaust memory: every numeric flag of every
//! command, and every number of the example task, weld job and arm description, set to
//! NaN, ±inf, ±1e308, 1e-320 and −0 in turn, gives exit 0, 1 or 2 (never a panic's 101
//! or a signal) within a generous time bound and a 4 GiB address-space limit.
//!
//! What broke: `simulate --rate 1e308` hung; `animate --speed 1e-320` aborted; a 1000 m
//! upper arm made `workspace` try to allocate 400 GB; `ik --approach=0,0,-1e155` lost its
//! direction; `angle_at_center_deg = 1e308` planned a 485 mm miss as a success.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{root, scratch};

const VALUES: [&str; 7] = ["NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "-0"];

/// A hang guard only: a debug build planning a weld takes well under a second.
const HANG_GUARD: Duration = Duration::from_secs(120);

/// Runs the binary under a 4 GiB address-space limit; returns the exit code, or panics
/// naming the case when it was killed, panicked or hung.
fn exit_code(args: &[String]) -> i32 {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_pioneer-arm"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut err);
            }
            match status.code() {
                Some(c @ 0..=2) => {
                    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
                    return c;
                }
                other => panic!("{args:?} ended with {other:?} ({status}): {err}"),
            }
        }
        if started.elapsed() > HANG_GUARD {
            let _ = child.kill();
            panic!("{args:?} did not end within {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every case of `template` (with `{v}` for the value, `{d}` for a scratch directory),
/// checked; returns the codes.
fn each_value(template: &[&str], dir: &Path) -> Vec<i32> {
    VALUES
        .iter()
        .map(|v| {
            let args: Vec<String> = template
                .iter()
                .map(|a| a.replace("{v}", v).replace("{d}", dir.to_str().unwrap()))
                .collect();
            exit_code(&args)
        })
        .collect()
}

#[test]
fn kinematics_flags() {
    let d = scratch("extreme", "kinematics");
    for t in [
        &["fk", "--joints", "{v},0,0,0,0"][..],
        &["fk", "--deg", "--joints", "0,{v},0,0,0"],
        &["ik", "--target", "{v},0.05,0.02", "--pitch", "0"],
        &["ik", "--target", "0.25,0.05,0.02", "--pitch", "{v}"],
        &["ik", "--target", "0.25,0.05,0.02", "--approach", "{v},0,-1"],
        &["ik", "--target", "0.25,0.05,0.02", "--approach", "0,0,{v}"],
    ] {
        each_value(t, &d);
    }
    // The direction of 0,0,-1e155 and of 0,0,-1e-320 is 0,0,-1: solved as that is.
    for a in ["0,0,-1e155", "0,0,-1e-320", "0,0,-1"] {
        let args: Vec<String> = ["ik", "--target", "0.25,0.05,0.02", "--approach", a]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(exit_code(&args), 0, "{a}");
    }
}

#[test]
fn program_flags() {
    let d = scratch("extreme", "program");
    for t in [
        &[
            "simulate",
            "programs/stacking.csv",
            "--rate",
            "{v}",
            "--out",
            "{d}/sim",
        ][..],
        &[
            "animate",
            "programs/stacking.csv",
            "--fps",
            "{v}",
            "-o",
            "{d}/a.gif",
        ],
        &[
            "animate",
            "programs/stacking.csv",
            "--speed",
            "{v}",
            "-o",
            "{d}/a.gif",
        ],
        &[
            "report",
            "--program",
            "programs/stacking.csv",
            "--speed",
            "{v}",
            "--out",
            "{d}/r",
        ],
        &["demo", "--speed", "{v}", "--out", "{d}/demo"],
    ] {
        let codes = each_value(t, &d);
        // Every one of these values is outside what the flag allows.
        assert!(codes.iter().all(|&c| c == 2), "{t:?}: {codes:?}");
    }
}

#[test]
fn workspace_flags() {
    let d = scratch("extreme", "workspace");
    let coarse = [
        "--resolution",
        "3cm",
        "--directions",
        "20",
        "--out",
        "{d}/ws",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["workspace"];
        v.extend_from_slice(extra);
        v
    };
    each_value(&with(&["--resolution", "{v}", "--out", "{d}/ws"]), &d);
    for extra in [
        &["--pitch-step", "{v}"][..],
        &["--heights", "{v}"],
        &["--deck", "{v},0,0,0.1,0.1,0.1"],
    ] {
        let mut t = with(extra);
        t.extend_from_slice(&coarse);
        each_value(&t, &d);
    }
    let mut limits = vec![
        "limits",
        "--set",
        "elbow.max={v}",
        "--deg",
        "--sensitivity-step",
        "0",
    ];
    limits.extend_from_slice(&coarse);
    each_value(&limits, &d);
}

fn map_file() -> PathBuf {
    let d = scratch("extreme", "map");
    let out = d.join("ws");
    let args: Vec<String> = [
        "workspace",
        "--resolution",
        "3cm",
        "--directions",
        "20",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([out.display().to_string()])
    .collect();
    assert_eq!(exit_code(&args), 0);
    out.join("reach-map.txt")
}

#[test]
fn reach_flags() {
    let map = map_file();
    let d = scratch("extreme", "reach");
    let m = map.to_str().unwrap();
    each_value(&["reach", "--map", m, "--point", "{v},0,0.1"], &d);
    each_value(
        &[
            "reach",
            "--map",
            m,
            "--point",
            "0.2,0,0.1",
            "--approach",
            "{v},0,-1",
        ],
        &d,
    );
}

/// The offsets of every number in `text` that stands as a TOML value: after `= ` or
/// inside `[…]` on a key's line (comments skipped).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        if let Some(eq) = code.find('=') {
            let bytes = code.as_bytes();
            let mut i = eq + 1;
            while i < code.len() {
                let c = bytes[i];
                let starts = c.is_ascii_digit()
                    || ((c == b'-' || c == b'+')
                        && i + 1 < code.len()
                        && bytes[i + 1].is_ascii_digit());
                let inside_word = i > 0
                    && (bytes[i - 1].is_ascii_alphanumeric()
                        || bytes[i - 1] == b'_'
                        || bytes[i - 1] == b'"');
                if starts && !inside_word && !code[eq..i].contains('"') {
                    let end = code[i..]
                        .find(|ch: char| !(ch.is_ascii_digit() || "+-.eE_".contains(ch)))
                        .map_or(code.len(), |k| i + k);
                    spans.push((offset + i, offset + end));
                    i = end;
                } else {
                    i += 1;
                }
            }
        }
        offset += line.len();
    }
    spans
}

/// Every number of `file` replaced by every value in turn, run as `command` (with `{f}`
/// for the mutated file and `{d}` for a scratch directory).
fn every_number_of(file: &str, command: &[&str], name: &str) -> usize {
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    let spans = number_spans(&text);
    assert!(spans.len() >= 5, "{file}: found {} numbers", spans.len());
    let d = scratch("extreme", name);
    let mut runs = 0;
    for (k, (a, b)) in spans.iter().enumerate() {
        for v in VALUES {
            // TOML spells these nan, inf, -inf; a bare -0 and exponents are numbers.
            let toml_value = match v {
                "NaN" => "nan",
                other => other,
            };
            let mutated = format!("{}{toml_value}{}", &text[..*a], &text[*b..]);
            let f = d.join(format!("case-{k}.toml"));
            std::fs::write(&f, mutated).unwrap();
            let args: Vec<String> = command
                .iter()
                .map(|s| {
                    s.replace("{f}", f.to_str().unwrap())
                        .replace("{d}", d.to_str().unwrap())
                })
                .collect();
            exit_code(&args);
            runs += 1;
        }
    }
    runs
}

#[test]
fn every_number_of_the_stacking_task() {
    let n = every_number_of(
        "programs/stacking.toml",
        &["pick-place", "{f}", "-o", "{d}/out.csv"],
        "task",
    );
    assert!(n >= 100, "{n}");
}

#[test]
fn every_number_of_the_weld_job() {
    let n = every_number_of(
        "programs/weld-line.toml",
        &["weld", "{f}", "-o", "{d}/out.csv", "--no-charts"],
        "weld",
    );
    assert!(n >= 50, "{n}");
}

#[test]
fn every_number_of_the_so101_description() {
    // The chain arm's description: every joint origin, axis and servo number, through fk
    // and ik (the IK's Newton step and the structure's recognition meet each value).
    let n = every_number_of(
        "programs/arms/so101.toml",
        &["--arm", "{f}", "fk", "--joints", "0.1,0.2,0.3,0.4,0.5"],
        "so101-fk",
    );
    assert!(n >= 500, "{n}");
    every_number_of(
        "programs/arms/so101.toml",
        &[
            "--arm",
            "{f}",
            "ik",
            "--target",
            "0.2,0.05,0.05",
            "--pitch",
            "0",
            "--all",
        ],
        "so101-ik",
    );
}

#[test]
fn every_number_of_the_arm_description() {
    let nominal = scratch("extreme", "nominal").join("nominal.toml");
    std::fs::write(&nominal, arm::NOMINAL_TOML).unwrap();
    let rel = nominal.to_str().unwrap().to_string();
    let n = every_number_of(
        &rel,
        &["--arm", "{f}", "fk", "--joints", "0,0,0,0,0"],
        "arm",
    );
    assert!(n >= 300, "{n}");
    // And the planners on a description at its bounds: links of 1 m are accepted and
    // planned (or refused with exit 1), never a crash.
    let big = arm::NOMINAL_TOML.replacen("l_cl1 = 0.16", "l_cl1 = 1.0", 1);
    let f = scratch("extreme", "big-arm").join("big.toml");
    std::fs::write(&f, big).unwrap();
    let f = f.to_str().unwrap().to_string();
    let out = scratch("extreme", "big-arm-out");
    let (ws, csv) = (out.join("ws"), out.join("x.csv"));
    let (ws, csv) = (ws.to_str().unwrap(), csv.to_str().unwrap());
    for cmd in [
        vec![
            "--arm",
            &f,
            "workspace",
            "--resolution",
            "5mm",
            "--directions",
            "10",
            "--out",
            ws,
            "--heights",
            "0.1",
        ],
        vec![
            "--arm",
            &f,
            "pick-place",
            "programs/stacking.toml",
            "-o",
            csv,
        ],
    ] {
        let args: Vec<String> = cmd.iter().map(|s| s.to_string()).collect();
        exit_code(&args);
    }
}

#[test]
fn a_file_that_is_not_utf8_is_refused_with_its_line_and_column() {
    let d = scratch("extreme", "utf8");
    let mut bytes = std::fs::read(root().join("programs/stacking.toml")).unwrap();
    let at = bytes.windows(5).position(|w| w == b"width").unwrap();
    bytes[at + 2] = 0xff;
    let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
    let f = d.join("bad.toml");
    std::fs::write(&f, bytes).unwrap();
    let o = common::run(&[
        "pick-place",
        f.to_str().unwrap(),
        "-o",
        d.join("x.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = common::stderr(&o);
    assert!(err.contains(&format!("line {line}, column 3")), "{err}");
    assert!(err.contains("0xff"), "{err}");
}
