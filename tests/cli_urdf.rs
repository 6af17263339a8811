#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! End-to-end tests of `pioneer-arm urdf`: the document on standard output or in a file,
//! the arm chosen by `--arm`, and exit code 2 for a bad arm file or an unwritable output.

use std::path::PathBuf;
use std::process::Output;

use arm::Arm;

mod common;

use common::{run, stderr};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-urdf-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The nominal description renamed (with XML specials) and with a longer upper arm,
/// written to `file` (one per test: the tests run in parallel).
fn bench_arm_file(file: &str) -> (PathBuf, Arm) {
    let text = arm::NOMINAL_TOML
        .replace(
            "name = \"Pioneer Arm (nominal)\"",
            "name = \"Bench <arm> & co\"",
        )
        .replace("l_cl1 = 0.16 ", "l_cl1 = 0.2 ");
    let path = scratch(file);
    std::fs::write(&path, &text).unwrap();
    let arm = Arm::from_toml_str(&text, file).unwrap();
    assert_eq!(arm.name, "Bench <arm> & co");
    assert_eq!(arm.geometry.l_cl1, 0.2);
    (path, arm)
}

#[test]
fn urdf_prints_the_nominal_arm_to_standard_output() {
    let o = run(&["urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n"));
    assert!(text.contains("<robot name=\"Pioneer Arm (nominal)\">"));
    assert!(text.trim_end().ends_with("</robot>"));
    assert_eq!(text, Arm::nominal().to_urdf());
}

#[test]
fn urdf_exports_the_arm_given_by_the_arm_option() {
    let (path, arm) = bench_arm_file("bench-arm-stdout.toml");
    let o = run(&["--arm", path.to_str().unwrap(), "urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("<robot name=\"Bench &lt;arm&gt; &amp; co\">"),
        "{text}"
    );
    assert!(text.contains("<origin xyz=\"0 0 0.2\" rpy=\"0 0 0\"/>"));
    assert_eq!(text, arm.to_urdf());
}

#[test]
fn urdf_output_option_writes_the_file_and_says_so() {
    let (arm_path, arm) = bench_arm_file("bench-arm-output.toml");
    let out = scratch("bench-arm.urdf");
    let _ = std::fs::remove_file(&out);
    for flag in ["-o", "--output"] {
        let o = run(&[
            "--arm",
            arm_path.to_str().unwrap(),
            "urdf",
            flag,
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(stdout(&o), format!("wrote {}\n", out.display()));
        assert_eq!(std::fs::read_to_string(&out).unwrap(), arm.to_urdf());
        std::fs::remove_file(&out).unwrap();
    }
}

#[test]
fn a_bad_arm_file_exits_2_naming_it() {
    let path = scratch("broken-arm.toml");
    std::fs::write(
        &path,
        arm::NOMINAL_TOML.replace("l_cl1 = 0.16 ", "l_cl1 = -0.16 "),
    )
    .unwrap();
    let o = run(&["--arm", path.to_str().unwrap(), "urdf"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).is_empty(), "no partial URDF: {}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("broken-arm.toml") && err.contains("l_cl1"),
        "{err}"
    );

    let missing = scratch("no-such-arm.toml");
    let o = run(&["--arm", missing.to_str().unwrap(), "urdf"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-arm.toml"), "{}", stderr(&o));
}

#[test]
fn an_unwritable_output_exits_2_naming_the_file() {
    // Missing directories are made (as for every output); a path under a regular file
    // cannot be.
    let file = scratch("plain-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("arm.urdf");
    let o = run(&["urdf", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains(&out.display().to_string()), "{err}");
    assert!(!out.exists());
}
