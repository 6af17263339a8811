#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! End-to-end tests of `pioneer-arm animate`: the GIF and the key-frame strip are written
//! where asked (or next to each other), JSON tells what was written, and bad input exits 2
//! without writing anything.

use std::path::{Path, PathBuf};

mod common;

use common::{run, stderr};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("cli-animate", name)
}

fn starts_with(path: &Path, magic: &[u8]) -> bool {
    std::fs::read(path).unwrap().starts_with(magic)
}

#[test]
fn animate_writes_the_gif_and_the_strip_next_to_it() {
    let dir = scratch("default-strip");
    let gif = dir.join("a.gif");
    let o = run(&[
        "animate",
        "programs/stacking.csv",
        "--fps",
        "5",
        "--speed",
        "4",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let strip = dir.join("a-keyframes.png");
    assert!(starts_with(&gif, b"GIF89a"));
    assert!(starts_with(&strip, b"\x89PNG\r\n\x1a\n"));
    let text = String::from_utf8_lossy(&o.stdout);
    // 35.09 s at 0.8 s of program per frame: 44 frames from t = 0, and the end.
    assert!(
        text.contains("45 frames of 640×480 px, 200 ms each"),
        "{text}"
    );
    assert!(text.contains("a-keyframes.png: 6 key frames"), "{text}");
}

#[test]
fn animate_with_a_task_reports_in_json_where_it_wrote() {
    let dir = scratch("json");
    let gif = dir.join("stack.gif");
    let strip = dir.join("strip/keys.png");
    let o = run(&[
        "animate",
        "programs/stacking.csv",
        "--task",
        "programs/stacking.toml",
        "--view",
        "top",
        "--fps",
        "2",
        "--speed",
        "10",
        "-o",
        gif.to_str().unwrap(),
        "--strip",
        strip.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["gif"], gif.display().to_string());
    assert_eq!(v["strip"], strip.display().to_string());
    assert_eq!(v["frame_delay_cs"], 50);
    assert_eq!(v["size_px"], serde_json::json!([640, 480]));
    // Six tiles of 640×480 in rows of two.
    assert_eq!(v["strip_size_px"], serde_json::json!([1280, 1440]));
    assert!(starts_with(&gif, b"GIF89a"));
    assert!(starts_with(&strip, b"\x89PNG\r\n\x1a\n"));
}

#[test]
fn a_malformed_program_exits_2_and_writes_nothing() {
    let dir = scratch("malformed");
    let program = dir.join("bad.csv");
    std::fs::write(
        &program,
        "# pioneer-arm program v1\n\
         time_s,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,label\n\
         0.000,127,127,127,127,127,127,start\n\
         1.000,127,127,nope,127,127,127,broken\n",
    )
    .unwrap();
    let out = dir.join("out");
    let gif = out.join("a.gif");
    let o = run(&[
        "animate",
        program.to_str().unwrap(),
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.csv"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written, not even the directory");
}

#[test]
fn bad_flags_exit_2_and_write_nothing() {
    let dir = scratch("flags");
    let gif = dir.join("a.gif");
    for flags in [["--fps", "0"], ["--fps", "100"], ["--speed", "0"]] {
        let mut args = vec![
            "animate",
            "programs/stacking.csv",
            "-o",
            gif.to_str().unwrap(),
        ];
        args.extend(flags);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(flags[0]), "{}", stderr(&o));
    }
    let o = run(&[
        "animate",
        "programs/stacking.csv",
        "--task",
        "missing.toml",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!gif.exists());
}

#[test]
fn animate_a_weld_program_with_its_seam() {
    let dir = scratch("weld");
    let gif = dir.join("w.gif");
    let o = run(&[
        "animate",
        "programs/weld-line.csv",
        "--weld",
        "programs/weld-line.toml",
        "--fps",
        "2",
        "--speed",
        "8",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(starts_with(&gif, b"GIF89a"));
    // With a weld the camera frames the seam in close-up unless told otherwise.
    let strip = |frame: &str| {
        let gif = dir.join(format!("{frame}.gif"));
        let mut args = vec![
            "animate",
            "programs/weld-line.csv",
            "--weld",
            "programs/weld-line.toml",
            "--fps",
            "2",
            "--speed",
            "8",
            "-o",
            gif.to_str().unwrap(),
        ];
        if !frame.is_empty() {
            args.extend(["--frame", frame]);
        }
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{frame}: {}", stderr(&o));
        std::fs::read(dir.join(format!("{frame}-keyframes.png"))).unwrap()
    };
    let default = std::fs::read(dir.join("w-keyframes.png")).unwrap();
    assert!(strip("seam") == default, "the default is not the close-up");
    assert!(
        strip("work") != default,
        "the close-up is the view of the work"
    );
    let o = run(&[
        "animate",
        "programs/weld-line.csv",
        "--frame",
        "nowhere",
        "-o",
        dir.join("x.gif").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--frame"), "{}", stderr(&o));
    // A seam close-up without a seam is refused, and nothing is written.
    let o = run(&[
        "animate",
        "programs/weld-line.csv",
        "--frame",
        "seam",
        "-o",
        dir.join("noseam.gif").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--frame") && stderr(&o).contains("--weld"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("noseam.gif").exists());
    // A task and a weld job at once is refused.
    let o = run(&[
        "animate",
        "programs/weld-line.csv",
        "--weld",
        "programs/weld-line.toml",
        "--task",
        "programs/stacking.toml",
        "-o",
        dir.join("x.gif").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("x.gif").exists());
}
