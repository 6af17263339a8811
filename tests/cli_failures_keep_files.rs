//! A failed run leaves every existing file as it was: for every command that writes, a
//! run that fails part-way (an output path under a regular file, a file name too long for
//! the file system, a full disk, an input refused after the plan) exits non-zero with the
//! old outputs byte-identical, no new directory and no staging directory left behind.
//!
//! What broke: `weld` wrote the program before its charts and then failed with the old
//! program overwritten; `animate` wrote the GIF before the strip; `report` and `workspace`
//! left partial files; on a full disk `pick-place` left `out.csv` cut at 4096 bytes.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{root, run, scratch, stderr};

/// Every path below `dir` with its bytes (directories as `None`), sorted.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Option<Vec<u8>>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                out.push((p.clone(), None));
                stack.push(p);
            } else {
                out.push((p.clone(), Some(fs::read(&p).unwrap())));
            }
        }
    }
    out.sort();
    out
}

/// A directory holding the outputs a command would overwrite, each with old bytes, and a
/// regular file `plain` to put paths under.
fn workdir(name: &str, files: &[&str]) -> PathBuf {
    let dir = scratch("keep-files", name);
    for f in files {
        let p = dir.join(f);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, format!("old contents of {f}\n")).unwrap();
    }
    fs::write(dir.join("plain"), "a regular file\n").unwrap();
    dir
}

/// Runs `args` (with `{d}` standing for `dir`) and checks that it fails with `code`,
/// says `words`, and leaves `dir` exactly as it was.
fn fails_and_keeps(dir: &Path, args: &[&str], code: i32, words: &str) {
    let before = snapshot(dir);
    let d = dir.to_str().unwrap();
    let args: Vec<String> = args.iter().map(|a| a.replace("{d}", d)).collect();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run(&refs);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(words), "{args:?}: {err}");
    assert!(
        !err.contains(".pioneer-arm-staging"),
        "{args:?} names a staging path: {err}"
    );
    assert_eq!(snapshot(dir), before, "{args:?} changed {d}");
}

#[test]
fn weld_with_charts_under_a_file_keeps_the_old_program() {
    let dir = workdir("weld", &["weld.csv"]);
    fails_and_keeps(
        &dir,
        &[
            "weld",
            "programs/weld-line.toml",
            "-o",
            "{d}/weld.csv",
            "--out",
            "{d}/plain/charts",
        ],
        2,
        "not a directory",
    );
}

#[test]
fn weld_with_a_job_name_too_long_for_the_file_system_keeps_the_old_program() {
    let dir = workdir("weld-long", &["weld.csv"]);
    let job = fs::read_to_string(root().join("programs/weld-line.toml")).unwrap();
    let long = "n".repeat(300);
    let job = job.replacen("name = \"weld-line\"", &format!("name = \"{long}\""), 1);
    assert!(job.contains(&long));
    let job_path = dir.join("long.toml");
    fs::write(&job_path, job).unwrap();
    fails_and_keeps(
        &dir,
        &[
            "weld",
            "{d}/long.toml",
            "-o",
            "{d}/weld.csv",
            "--out",
            &format!("{{d}}/{long}"),
        ],
        2,
        "name too long",
    );
}

#[test]
fn animate_with_a_strip_under_a_file_keeps_the_old_gif() {
    let dir = workdir("animate", &["a.gif"]);
    fails_and_keeps(
        &dir,
        &[
            "animate",
            "programs/stacking.csv",
            "--speed",
            "20",
            "-o",
            "{d}/a.gif",
            "--strip",
            "{d}/plain/strip.png",
        ],
        2,
        "not a directory",
    );
}

#[test]
fn simulate_and_workspace_and_limits_under_a_file_write_nothing() {
    let dir = workdir("charts", &[]);
    fails_and_keeps(
        &dir,
        &["simulate", "programs/stacking.csv", "--out", "{d}/plain/x"],
        2,
        "not a directory",
    );
    fails_and_keeps(
        &dir,
        &[
            "workspace",
            "--resolution",
            "3cm",
            "--directions",
            "20",
            "--out",
            "{d}/plain",
        ],
        2,
        "not a directory",
    );
    fails_and_keeps(
        &dir,
        &[
            "limits",
            "--set",
            "elbow.max=230",
            "--resolution",
            "3cm",
            "--directions",
            "20",
            "--sensitivity-step",
            "0",
            "--out",
            "{d}/plain/l",
        ],
        2,
        "not a directory",
    );
}

#[test]
fn workspace_with_an_absurd_resolution_writes_nothing_and_names_the_flag() {
    // It wrote reach-map.txt and some charts, then failed naming a PNG.
    let dir = workdir("ws", &["out/reach-map.txt", "out/index.html"]);
    for r in ["1e308", "1e-320", "nan", "inf", "-0"] {
        fails_and_keeps(
            &dir,
            &["workspace", "--resolution", r, "--out", "{d}/out"],
            2,
            "--resolution",
        );
    }
}

#[test]
fn report_and_demo_under_a_file_write_nothing() {
    let dir = workdir("report", &["r/index.html", "r/program.csv"]);
    fails_and_keeps(
        &dir,
        &[
            "report",
            "--program",
            "programs/stacking.csv",
            "--out",
            "{d}/plain/r",
        ],
        2,
        "not a directory",
    );
    // A report whose animation would hold too many frames: refused before any file.
    fails_and_keeps(
        &dir,
        &[
            "report",
            "--program",
            "programs/stacking.csv",
            "--speed",
            "0.01",
            "--out",
            "{d}/r",
        ],
        2,
        "--speed",
    );
    fails_and_keeps(
        &dir,
        &["demo", "--out", "{d}/plain/demo"],
        2,
        "not a directory",
    );
}

#[test]
fn pick_place_and_urdf_into_a_directory_or_under_a_file_keep_what_is_there() {
    let dir = workdir("files", &["out.csv", "arm.urdf"]);
    fs::create_dir_all(dir.join("adir")).unwrap();
    fails_and_keeps(
        &dir,
        &[
            "pick-place",
            "programs/stacking.toml",
            "-o",
            "{d}/plain/out.csv",
        ],
        2,
        "not a directory",
    );
    fails_and_keeps(
        &dir,
        &["pick-place", "programs/stacking.toml", "-o", "{d}/adir"],
        2,
        "is a directory",
    );
    fails_and_keeps(
        &dir,
        &["urdf", "-o", "{d}/plain/arm.urdf"],
        2,
        "not a directory",
    );
}

/// A small tmpfs, or `None` where this process may not mount one (not root).
struct SmallFs(PathBuf);

impl SmallFs {
    fn mount(name: &str, size: &str) -> Option<SmallFs> {
        let dir = scratch("keep-files-fs", name);
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            Some(SmallFs(dir))
        } else {
            eprintln!("cannot mount a tmpfs here (needs root): full-disk case not exercised");
            None
        }
    }
}

impl Drop for SmallFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_leaves_the_old_program_whole_and_no_stub_is_accepted() {
    let Some(fs_) = SmallFs::mount("full", "16k") else {
        return;
    };
    let dir = &fs_.0;
    fs::write(dir.join("out.csv"), "old program\n").unwrap();
    // Fill the disk but for a few bytes.
    let mut fill = 0;
    while fs::write(dir.join(format!("fill-{fill}")), vec![b'x'; 1024]).is_ok() {
        fill += 1;
    }
    let _ = fs::remove_file(dir.join(format!("fill-{fill}")));
    fails_and_keeps(
        dir,
        &["pick-place", "programs/stacking.toml", "-o", "{d}/out.csv"],
        2,
        "out.csv",
    );
    fails_and_keeps(
        dir,
        &[
            "weld",
            "programs/weld-line.toml",
            "-o",
            "{d}/out.csv",
            "--out",
            "{d}/charts",
        ],
        2,
        "out.csv",
    );
}

#[test]
fn a_program_cut_short_is_refused_by_run_and_simulate() {
    // `run --dry-run` accepted a program cut at 4096 bytes as a valid shorter one.
    let dir = workdir("cut", &[]);
    let text = fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    // Half its lines: the preamble, the header and half the keyframes.
    let lines: Vec<&str> = text.lines().collect();
    let cut = lines[..lines.len() / 2].join("\n") + "\n";
    fs::write(dir.join("cut.csv"), cut).unwrap();
    for args in [
        vec!["run", "{d}/cut.csv", "--dry-run"],
        vec!["simulate", "{d}/cut.csv", "--out", "{d}/sim"],
    ] {
        fails_and_keeps(&dir, &args, 2, "truncated");
    }
}

#[test]
fn a_successful_run_replaces_the_old_files_and_leaves_no_staging() {
    let dir = workdir("ok", &["w.csv", "charts/errors.png"]);
    let d = dir.to_str().unwrap();
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        &format!("{d}/w.csv"),
        "--out",
        &format!("{d}/charts"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let program = fs::read_to_string(dir.join("w.csv")).unwrap();
    assert!(program.starts_with("# pioneer-arm program v1"));
    assert!(
        fs::read(dir.join("charts/errors.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
    let left: Vec<_> = snapshot(&dir)
        .into_iter()
        .filter(|(p, _)| p.to_string_lossy().contains(".pioneer-arm"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn calibrate_with_an_output_under_a_file_sends_nothing_and_writes_nothing() {
    let dir = workdir("calibrate", &["arm.toml"]);
    fails_and_keeps(
        &dir,
        &[
            "calibrate",
            "--port",
            "/nonexistent-port",
            "-o",
            "{d}/plain/arm.toml",
        ],
        2,
        "not a directory",
    );
    // A port that cannot be opened leaves an existing output as it was.
    fails_and_keeps(
        &dir,
        &[
            "calibrate",
            "--port",
            "/nonexistent-port",
            "-o",
            "{d}/arm.toml",
        ],
        2,
        "/nonexistent-port",
    );
}

/// Waits until `dir` holds a staging directory (the command is writing its files).
fn wait_for_staging(dir: &Path, child: &mut std::process::Child) -> bool {
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(300) {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        let staging = fs::read_dir(dir).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".pioneer-arm-staging-")
        });
        if staging {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    false
}

#[test]
fn sigterm_while_writing_removes_the_staged_files_and_keeps_the_old_ones() {
    // SIGTERM and SIGHUP ended a command with whatever it had written so far.
    for signal in ["TERM", "HUP", "INT"] {
        let dir = workdir(&format!("signal-{signal}"), &["demo/index.html"]);
        let before = snapshot(&dir);
        let mut child = Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
            .args(["demo", "--out"])
            .arg(dir.join("demo"))
            .current_dir(root())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        assert!(
            wait_for_staging(&dir, &mut child),
            "the demo ended before it staged anything"
        );
        let killed = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(130),
            "SIG{signal}: {}",
            stderr(&out)
        );
        assert!(stderr(&out).contains("interrupted"), "{}", stderr(&out));
        assert_eq!(snapshot(&dir), before, "SIG{signal} left files behind");
    }
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    // `pick-place t.toml -o t.toml` wrote the program over the task.
    let dir = workdir("input", &[]);
    fs::copy(root().join("programs/stacking.toml"), dir.join("t.toml")).unwrap();
    fs::copy(root().join("programs/weld-line.toml"), dir.join("w.toml")).unwrap();
    fs::copy(root().join("programs/stacking.csv"), dir.join("p.csv")).unwrap();
    std::os::unix::fs::symlink(dir.join("t.toml"), dir.join("link.csv")).unwrap();
    for args in [
        vec!["pick-place", "{d}/t.toml", "-o", "{d}/t.toml"],
        vec!["pick-place", "{d}/t.toml", "-o", "{d}/link.csv"],
        vec!["weld", "{d}/w.toml", "-o", "{d}/w.toml", "--no-charts"],
        vec![
            "animate",
            "{d}/p.csv",
            "--speed",
            "20",
            "-o",
            "{d}/a.gif",
            "--strip",
            "{d}/p.csv",
        ],
    ] {
        fails_and_keeps(&dir, &args, 2, "an input of this run");
    }
}

#[test]
fn report_of_a_task_the_arm_cannot_do_exits_1_and_writes_nothing() {
    // A valid task with an object out of reach was exit 2, as if the input were malformed.
    let dir = workdir("report-far", &["r/index.html"]);
    let text = fs::read_to_string(root().join("programs/stacking.toml"))
        .unwrap()
        .replace("pick = [0.275, -0.03, 0.010]", "pick = [0.6, 0.0, 0.010]");
    fs::write(dir.join("far.toml"), text).unwrap();
    fails_and_keeps(
        &dir,
        &["report", "--task", "{d}/far.toml", "--out", "{d}/r"],
        1,
        "out of reach",
    );
    // An object wider than the gripper opens: exit 1 naming it.
    let text = fs::read_to_string(root().join("programs/stacking.toml"))
        .unwrap()
        .replacen(
            "squeeze_m = 0.004",
            "squeeze_m = 0.004\nopen_gap_m = 0.03",
            1,
        )
        .replacen("width_m = 0.020", "width_m = 0.045", 1);
    fs::write(dir.join("wide.toml"), text).unwrap();
    fails_and_keeps(
        &dir,
        &["pick-place", "{d}/wide.toml", "-o", "{d}/wide.csv"],
        2,
        "could never be gripped",
    );
    // Wider than this arm's gripper opens (50 mm): a task this arm cannot do, exit 1.
    // (Red alone: 60 mm wide, it would stand where green is stacked on it.)
    let text = fs::read_to_string(root().join("programs/stacking.toml")).unwrap();
    let red_only = &text[..text.find("name = \"green\"").unwrap()];
    let red_only = red_only.trim_end().trim_end_matches("[[object]]");
    let text = red_only.replacen("width_m = 0.020", "width_m = 0.060", 1);
    fs::write(dir.join("wider.toml"), text).unwrap();
    fails_and_keeps(
        &dir,
        &["pick-place", "{d}/wider.toml", "-o", "{d}/wider.csv"],
        1,
        "could never be gripped",
    );
}

/// A directory that this process cannot write to, even as root (a read-only bind mount
/// of itself), or `None` where none can be made here.
struct ReadOnlyDir(PathBuf);

impl ReadOnlyDir {
    fn make(dir: PathBuf) -> Option<ReadOnlyDir> {
        fs::create_dir_all(&dir).unwrap();
        let root = Command::new("id")
            .arg("-u")
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
        if !root {
            use std::os::unix::fs::PermissionsExt;
            fs::set_permissions(&dir, fs::Permissions::from_mode(0o555)).unwrap();
            return Some(ReadOnlyDir(dir));
        }
        let bind = Command::new("mount")
            .args(["--bind"])
            .arg(&dir)
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        let ro = bind
            && Command::new("mount")
                .args(["-o", "remount,ro,bind"])
                .arg(&dir)
                .status()
                .is_ok_and(|s| s.success());
        if ro {
            return Some(ReadOnlyDir(dir));
        }
        if bind {
            let _ = Command::new("umount").arg(&dir).status();
        }
        eprintln!("cannot make a read-only directory here: case not exercised");
        None
    }
}

impl Drop for ReadOnlyDir {
    fn drop(&mut self) {
        use std::os::unix::fs::PermissionsExt;
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = fs::set_permissions(&self.0, fs::Permissions::from_mode(0o755));
    }
}

#[test]
fn weld_with_charts_into_a_directory_it_cannot_write_keeps_the_old_program() {
    // The program was renamed into place, then the first chart's rename failed: exit 2
    // with the program already replaced.
    let dir = workdir("weld-read-only", &["prog.csv"]);
    let Some(_ro) = ReadOnlyDir::make(dir.join("ro")) else {
        return;
    };
    fails_and_keeps(
        &dir,
        &[
            "weld",
            "programs/weld-line.toml",
            "-o",
            "{d}/prog.csv",
            "--out",
            "{d}/ro",
        ],
        2,
        "ro",
    );
}

#[test]
fn two_outputs_at_one_path_are_refused_naming_both() {
    // `weld J -o r/points.csv --out r` replaced the program by the points table, exit 0.
    let dir = workdir("clash", &["r/points.csv", "a.gif"]);
    let before = snapshot(&dir);
    let d = dir.display();
    let o = run(&[
        "weld",
        "programs/weld-line.toml",
        "-o",
        &format!("{d}/r/points.csv"),
        "--out",
        &format!("{d}/r"),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "it is both the program (-o {d}/r/points.csv) and points.csv of the charts (--out {d}/r)"
        )),
        "{err}"
    );
    assert_eq!(snapshot(&dir), before);
    fails_and_keeps(
        &dir,
        &[
            "calibrate",
            "--fit",
            "programs/calibration-measurements.csv",
            "--geometry",
            "--frame",
            "-o",
            "{d}/r/index.html",
            "--out",
            "{d}/r",
        ],
        2,
        "index.html of the calibration report (--out",
    );
    fails_and_keeps(
        &dir,
        &[
            "animate",
            "programs/stacking.csv",
            "--speed",
            "20",
            "-o",
            "{d}/a.gif",
            "--strip",
            "{d}/./a.gif",
        ],
        2,
        "the key-frame strip (--strip",
    );
}

#[test]
fn a_program_named_dot_dot_csv_is_refused_as_a_report_name() {
    // `simulate ...csv` wrote its charts to `reports/../` (the current directory), and
    // `..csv` straight into `reports/`.
    let dir = workdir("dot-names", &[]);
    // Without a `# task` line, `report --program` names its directory by the file stem.
    let program = fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    let untitled: String = program
        .lines()
        .filter(|l| !l.starts_with("# task:"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(untitled.len(), program.len());
    for name in ["...csv", "..csv"] {
        fs::write(dir.join(name), &untitled).unwrap();
    }
    for args in [
        vec!["simulate", "{d}/...csv"],
        vec!["simulate", "{d}/..csv"],
        vec!["report", "--program", "{d}/...csv"],
        vec!["animate", "{d}/..csv", "--speed", "20"],
    ] {
        let before = snapshot(&dir);
        let d = dir.to_str().unwrap();
        let args: Vec<String> = args.iter().map(|a| a.replace("{d}", d)).collect();
        let o = Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("it names the reports directory"),
            "{args:?}: {err}"
        );
        assert_eq!(snapshot(&dir), before, "{args:?}");
    }
}

#[test]
fn the_log_of_run_is_never_one_of_its_inputs() {
    // `--arm arm.toml run p.csv -o arm.toml` made the arm description the log, and a log
    // that was a hard link to the program destroyed the program.
    let dir = workdir("run-log", &[]);
    fs::copy(root().join("programs/stacking.csv"), dir.join("p.csv")).unwrap();
    let arm = run(&["describe"]);
    assert!(arm.status.success(), "{}", stderr(&arm));
    fs::write(dir.join("arm.toml"), arm.stdout).unwrap();
    fs::hard_link(dir.join("p.csv"), dir.join("hard.csv")).unwrap();
    for (args, named) in [
        (
            vec![
                "--arm",
                "{d}/arm.toml",
                "run",
                "{d}/p.csv",
                "--port",
                "{d}/no-port",
                "-o",
                "{d}/arm.toml",
            ],
            "arm.toml",
        ),
        (
            vec![
                "run",
                "{d}/p.csv",
                "--port",
                "{d}/no-port",
                "-o",
                "{d}/hard.csv",
            ],
            "p.csv",
        ),
        (
            vec!["run", "{d}/p.csv", "--port", "{d}/p.csv", "-o", "{d}/p.csv"],
            "p.csv",
        ),
    ] {
        fails_and_keeps(&dir, &args, 2, "an input of this run");
        let d = dir.to_str().unwrap();
        let args: Vec<String> = args.iter().map(|a| a.replace("{d}", d)).collect();
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = stderr(&run(&refs));
        assert!(err.contains(named), "{args:?}: {err}");
    }
    // A device is no log: refused before the port is opened.
    fails_and_keeps(
        &dir,
        &[
            "run",
            "{d}/p.csv",
            "--port",
            "{d}/no-port",
            "-o",
            "/dev/null",
        ],
        2,
        "a character device",
    );
}
