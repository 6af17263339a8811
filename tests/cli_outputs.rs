#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! The rule for output paths, the same for every command: `-o FILE` the main file,
//! `--out DIR` the charts and pages, which without `--out` go to `reports/<name>/` beside
//! `-o FILE` (or under the current directory); every file written is printed as
//! `wrote PATH`, and listed under `"written"` with `--json`. Each command runs in an
//! empty directory of its own, so that every file it makes can be found and compared.
//!
//! What broke: `weld job.toml -o elsewhere/p.csv` wrote its charts silently into
//! `./reports/<job>/`; `simulate` listed its charts under a heading of its own and
//! `workspace` printed two of its files, so no one could tell what a run had written.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

use common::root;
use serde_json::Value;

/// Runs `pioneer-arm` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// An example input by its absolute path.
fn example(name: &str) -> String {
    root().join("programs").join(name).display().to_string()
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> BTreeSet<PathBuf> {
    let mut found = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                found.insert(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    found
}

/// The `wrote PATH` lines of a run.
fn wrote(o: &Output) -> BTreeSet<PathBuf> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.strip_prefix("wrote "))
        .map(PathBuf::from)
        .collect()
}

/// The `"written"` list of a JSON run.
fn written(o: &Output) -> BTreeSet<PathBuf> {
    let v: Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stdout)));
    v["written"]
        .as_array()
        .unwrap_or_else(|| panic!("no \"written\" list: {v}"))
        .iter()
        .map(|p| PathBuf::from(p.as_str().unwrap()))
        .collect()
}

/// Runs `args` in a fresh directory, plain and with `--json` (each in a directory of its
/// own): the files found there are exactly the files printed, and exactly the files
/// listed; returns them.
fn check(name: &str, args: &[&str]) -> BTreeSet<PathBuf> {
    let plain = common::scratch("cli-outputs", &format!("{name}-plain"));
    let o = run_in(&plain, args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let files = files_under(&plain);
    assert!(!files.is_empty(), "{name} wrote nothing");
    assert_eq!(wrote(&o), files, "{name}: printed and found differ");
    // The `wrote` lines come last, after the summary.
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let last = text.lines().last().unwrap_or_default();
    assert!(last.starts_with("wrote "), "{name}: {text}");

    let json = common::scratch("cli-outputs", &format!("{name}-json"));
    let mut with_json = vec!["--json"];
    with_json.extend_from_slice(args);
    let o = run_in(&json, &with_json);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{name} --json: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        written(&o),
        files_under(&json),
        "{name}: listed and found differ"
    );
    assert_eq!(
        files_under(&json),
        files,
        "{name}: --json wrote other files"
    );
    files
}

#[test]
fn weld_charts_go_beside_the_program_unless_out_names_a_directory() {
    let job = example("weld-line.toml");
    let files = check("weld-o", &["weld", &job, "-o", "jobs/line.csv"]);
    assert!(files.contains(Path::new("jobs/line.csv")));
    assert!(files.contains(Path::new("jobs/reports/weld-line/points.csv")));
    assert!(
        files.iter().all(|f| f.starts_with("jobs")),
        "nothing lands outside -o's directory: {files:?}"
    );
    let files = check(
        "weld-out",
        &["weld", &job, "-o", "jobs/line.csv", "--out", "charts"],
    );
    assert!(files.contains(Path::new("charts/fig11-l-star.png")));
    assert!(
        files
            .iter()
            .all(|f| f == Path::new("jobs/line.csv") || f.starts_with("charts")),
        "{files:?}"
    );
}

#[test]
fn pick_place_simulate_animate_and_urdf_print_every_file() {
    let files = check(
        "pick-place",
        &["pick-place", &example("stacking.toml"), "-o", "p/s.csv"],
    );
    assert_eq!(files, BTreeSet::from([PathBuf::from("p/s.csv")]));
    let files = check(
        "simulate",
        &["simulate", &example("stacking.csv"), "-o", "sim"],
    );
    assert_eq!(files.len(), 6);
    assert!(files.iter().all(|f| f.starts_with("sim")));
    // Without --out: reports/<program name>/ under the current directory.
    let files = check("simulate-default", &["simulate", &example("stacking.csv")]);
    assert!(files.iter().all(|f| f.starts_with("reports/stacking")));
    let files = check(
        "animate",
        &[
            "animate",
            &example("stacking.csv"),
            "--fps",
            "2",
            "--speed",
            "8",
            "-o",
            "a/s.gif",
        ],
    );
    assert_eq!(
        files,
        BTreeSet::from([PathBuf::from("a/s.gif"), PathBuf::from("a/s-keyframes.png")])
    );
    let files = check("urdf", &["urdf", "-o", "u/arm.urdf"]);
    assert_eq!(files, BTreeSet::from([PathBuf::from("u/arm.urdf")]));
}

#[test]
fn workspace_limits_and_calibration_print_every_file() {
    let coarse = ["--resolution", "25mm", "--directions", "12"];
    let mut args = vec!["workspace", "-o", "ws"];
    args.extend_from_slice(&coarse);
    let files = check("workspace", &args);
    assert!(files.contains(Path::new("ws/reach-map.txt")));
    assert!(files.contains(Path::new("ws/index.html")));
    let mut args = vec!["limits", "--set", "shoulder.min=60", "-o", "lim"];
    args.extend_from_slice(&coarse);
    let files = check("limits", &args);
    assert!(files.contains(Path::new("lim/index.html")));
    let files = check(
        "calibrate-plan",
        &[
            "calibrate",
            "--plan",
            "8",
            "--candidates",
            "200",
            "-o",
            "c/plan.csv",
        ],
    );
    assert_eq!(
        files,
        BTreeSet::from([
            PathBuf::from("c/plan.csv"),
            PathBuf::from("c/plan-measurements.csv")
        ])
    );
    // The fit's page goes beside the fitted description.
    let files = check(
        "calibrate-fit",
        &[
            "calibrate",
            "--fit",
            &example("calibration-measurements.csv"),
            "--geometry",
            "--frame",
            "-o",
            "fit/arm.toml",
        ],
    );
    assert!(files.contains(Path::new("fit/arm.toml")));
    assert!(
        files.contains(Path::new("fit/reports/calibration-measurements/index.html")),
        "{files:?}"
    );
}

#[test]
fn man_writes_a_page_per_command_and_completions_cover_every_command() {
    let files = check("man", &["man", "--out", "man"]);
    assert!(files.contains(Path::new("man/pioneer-arm.1")));
    let help = common::run(&["--help"]);
    let commands: Vec<String> = String::from_utf8_lossy(&help.stdout)
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        // A description wrapped onto a line of its own is indented further.
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 18, "{commands:?}");
    for c in &commands {
        assert!(
            files.contains(&PathBuf::from(format!("man/pioneer-arm-{c}.1"))),
            "no page for {c}"
        );
    }
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = common::run(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let script = String::from_utf8_lossy(&o.stdout);
        for c in &commands {
            assert!(script.contains(c.as_str()), "{shell} completes no {c}");
        }
        // A flag of a command, not only the command names.
        assert!(script.contains("skip-unreachable"), "{shell}");
    }
    let o = common::run(&["man"]);
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(
        page.starts_with(".ie") && page.contains(".SH NAME"),
        "{page}"
    );
    assert!(page.contains("Output paths"), "the page states the rule");
}

#[test]
fn every_help_states_the_output_rule_or_that_nothing_is_written() {
    let help = common::run(&["--help"]);
    let top = String::from_utf8_lossy(&help.stdout).into_owned();
    assert!(
        top.contains("Output paths (one rule for every command)"),
        "{top}"
    );
    assert!(top.contains("--json an error is one JSON object"), "{top}");
    for c in [
        "describe",
        "fk",
        "ik",
        "pick-place",
        "simulate",
        "run",
        "calibrate",
        "emulate",
        "workspace",
        "reach",
        "limits",
        "animate",
        "urdf",
        "weld",
        "report",
        "demo",
        "completions",
        "man",
    ] {
        let o = common::run(&[c, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{c}");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("Examples:\n  pioneer-arm "), "{c}: {text}");
        // Wrapped at 80 columns (clap's usage line is its own).
        for line in text.lines().filter(|l| !l.starts_with("Usage:")) {
            assert!(line.chars().count() <= 80, "{c}: {line}");
        }
        assert!(
            text.contains("Output paths (one rule for every command)")
                || text.contains("Writes no file"),
            "{c}: {text}"
        );
    }
}

/// A command line, its exit code and fields its JSON error must hold.
type ErrorCase = (Vec<String>, u8, Vec<(&'static str, Value)>);

/// Bad input under --json: one JSON object on standard error with the message, where it
/// is and the exit code; nothing on standard output.
#[test]
fn errors_under_json_are_one_object_on_stderr() {
    let dir = common::scratch("cli-outputs", "json-errors");
    let arm = dir.join("arm.toml");
    let described = common::run(&["describe"]);
    let text = String::from_utf8_lossy(&described.stdout).replacen("min = ", "min = 300 #", 1);
    std::fs::write(&arm, text).unwrap();
    let job = dir.join("job.toml");
    let src = std::fs::read_to_string(root().join("programs/weld-line.toml")).unwrap();
    std::fs::write(
        &job,
        src.replace("stick_out_m = 0.03", "stick_out_m = -0.03"),
    )
    .unwrap();
    let cases: Vec<ErrorCase> = vec![
        (
            vec!["fk".into(), "--joints".into(), "1,2".into()],
            2,
            vec![("flag", Value::from("--joints"))],
        ),
        (
            vec!["fk".into(), "--bogus".into()],
            2,
            vec![("flag", Value::from("--bogus"))],
        ),
        (
            vec![
                "--arm".into(),
                arm.display().to_string(),
                "fk".into(),
                "--joints".into(),
                "0,0,0,0,0".into(),
            ],
            2,
            vec![("file", Value::from(arm.display().to_string()))],
        ),
        (
            vec![
                "weld".into(),
                job.display().to_string(),
                "--no-charts".into(),
            ],
            2,
            vec![
                ("file", Value::from(job.display().to_string())),
                ("key", Value::from("wire.stick_out_m")),
            ],
        ),
        (
            vec![
                "ik".into(),
                "--target".into(),
                "x,0,0".into(),
                "--pitch".into(),
                "0".into(),
            ],
            2,
            vec![("flag", Value::from("--target"))],
        ),
    ];
    for (args, code, fields) in cases {
        let mut all = vec!["--json".to_string()];
        all.extend(args.iter().cloned());
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        let o = common::run(&all);
        assert_eq!(o.status.code(), Some(i32::from(code)), "{args:?}");
        assert!(
            o.stdout.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        let v: Value = serde_json::from_str(err.trim())
            .unwrap_or_else(|e| panic!("{args:?}: not one JSON object ({e}): {err}"));
        assert_eq!(v["exit_code"], code, "{args:?}");
        assert!(
            v["error"].as_str().is_some_and(|m| !m.is_empty()),
            "{args:?}: {v}"
        );
        for (k, want) in fields {
            assert_eq!(v[k], want, "{args:?}: {v}");
        }
        // Without --json the same error is the plain message.
        let plain = common::run(&all[1..]);
        assert_eq!(plain.status.code(), Some(i32::from(code)));
        let plain_err = String::from_utf8_lossy(&plain.stderr);
        assert!(
            plain_err.contains(v["error"].as_str().unwrap().lines().next().unwrap()),
            "{args:?}: {plain_err}"
        );
    }
    // The arm file's error has its line too.
    let o = common::run(&[
        "--json",
        "--arm",
        arm.to_str().unwrap(),
        "fk",
        "--joints",
        "0,0,0,0,0",
    ]);
    let v: Value = serde_json::from_slice(&o.stderr).unwrap();
    assert!(v["line"].as_u64().is_some_and(|l| l > 1), "{v}");
}

/// Progress bars draw only on a terminal: with standard error piped, nothing of them
/// appears (no `0/0`, no bar, no blank line).
#[test]
fn progress_bars_are_hidden_when_stderr_is_not_a_terminal() {
    let dir = common::scratch("cli-outputs", "quiet");
    for args in [
        vec![
            "animate".to_string(),
            example("stacking.csv"),
            "--fps".into(),
            "2".into(),
            "--speed".into(),
            "8".into(),
            "-o".into(),
            "a.gif".into(),
        ],
        vec![
            "workspace".into(),
            "--resolution".into(),
            "25mm".into(),
            "--directions".into(),
            "12".into(),
            "-o".into(),
            "ws".into(),
        ],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_in(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        assert!(
            o.stderr.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn dot_dot_after_a_link_writes_where_the_system_goes_and_prints_that_path() {
    // `-o la/../y.urdf`, `la` a link to a directory elsewhere, wrote ./y.urdf and printed
    // a path that did not exist.
    let dir = common::scratch("cli-outputs", "link-dot-dot");
    let dir = std::fs::canonicalize(&dir).unwrap();
    std::fs::create_dir_all(dir.join("elsewhere/d")).unwrap();
    std::fs::create_dir_all(dir.join("here")).unwrap();
    std::os::unix::fs::symlink(dir.join("elsewhere/d"), dir.join("here/la")).unwrap();
    let o = run_in(&dir.join("here"), &["urdf", "-o", "la/../y.urdf"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(dir.join("elsewhere/y.urdf").is_file());
    assert!(!dir.join("here/y.urdf").exists());
    let printed = wrote(&o);
    assert_eq!(printed.len(), 1, "{printed:?}");
    assert!(
        printed.iter().all(|p| dir.join("here").join(p).is_file()),
        "{printed:?}"
    );
    // The main file's path in the JSON document is the one written too.
    let o = run_in(&dir.join("here"), &["--json", "urdf", "-o", "la/../z.urdf"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["urdf"],
        dir.join("elsewhere/z.urdf").display().to_string()
    );
}

#[test]
fn what_a_killed_run_left_is_removed_by_the_next_run_there() {
    // A SIGKILL left `.pioneer-arm-staging-PID-N/` behind for good.
    let dir = common::scratch("cli-outputs", "stale-staging");
    // A process that has been reaped, and an id above the kernel's largest (2^22).
    let mut child = Command::new("true").spawn().unwrap();
    let reaped = child.id();
    child.wait().unwrap();
    let stale = [
        format!(".pioneer-arm-staging-{reaped}-0"),
        ".pioneer-arm-staging-4194305-3".to_string(),
        ".pioneer-arm-4194305-4.tmp".to_string(),
    ];
    for s in &stale[..2] {
        std::fs::create_dir_all(dir.join(s).join("x")).unwrap();
        std::fs::write(dir.join(s).join("x/prog.csv"), "half").unwrap();
    }
    std::fs::write(dir.join(&stale[2]), "half").unwrap();
    // This test's own process is alive: its staging directory stays.
    let live = format!(".pioneer-arm-staging-{}-7", std::process::id());
    std::fs::create_dir(dir.join(&live)).unwrap();
    let o = run_in(&dir, &["urdf", "-o", "arm.urdf"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for s in &stale {
        assert!(!dir.join(s).exists(), "{s} was left");
    }
    assert!(dir.join(&live).is_dir());
    assert!(dir.join("arm.urdf").is_file());
}
