//! A job's page: a program reported as it is takes its task's name (else its file's), and
//! the steps a progress bar counts are the messages the page gives and the page itself.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;
use std::sync::Mutex;

use arm::Arm;
use program::{Keyframe, Program};
use report::AnimationOptions;
use report::job::{Job, page};

fn short_program() -> Program {
    let keyframe = |time_s: f64, base: u8| Keyframe {
        time_s,
        ticks: [base, 127, 127, 127, 127, 127],
        label: String::new(),
    };
    Program {
        keyframes: vec![keyframe(0.0, 127), keyframe(0.5, 137)],
        ..Program::default()
    }
}

#[test]
fn a_program_is_named_by_its_task_else_its_file_and_its_steps_are_its_messages() {
    let mut program = short_program();
    assert_eq!(
        Job::program(program.clone(), Path::new("dir/line.csv")).name(),
        "line"
    );
    assert_eq!(
        Job::program(program.clone(), Path::new("")).name(),
        "program"
    );
    program.set_meta("task", "stacking");
    let job = Job::program(program, Path::new("dir/line.csv"));
    assert_eq!(job.name(), "stacking");
    let steps = job.steps();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("job-steps");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let messages = Mutex::new(Vec::new());
    let opts = AnimationOptions {
        fps: 4.0,
        size: (160, 120),
        ..AnimationOptions::default()
    };
    let made = page(
        &Arm::nominal(),
        job,
        &dir,
        None,
        &opts,
        &|m| messages.lock().unwrap().push(m.to_string()),
        &|_, _| {},
    )
    .unwrap();
    assert!(made.index.exists());
    let j = made.to_json();
    assert_eq!(j["name"], "stacking");
    assert_eq!(j["index"], made.index.display().to_string());
    assert_eq!(j["headline"][0], serde_json::json!(made.headline[0]));
    let messages = messages.into_inner().unwrap();
    assert_eq!(steps, messages.len() as u64 + 1, "{messages:?}");
}
