//! The committed example programs are exactly what the planners generate from the
//! committed tasks, so the examples can never drift from the code.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::Arm;
use planning::pick_place::{Task, plan};
use program::{Checks, Program, Trace};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn stacking_program_is_regenerated_byte_for_byte() {
    let arm = Arm::nominal();
    let task_path = root().join("programs/stacking.toml");
    let text = std::fs::read_to_string(&task_path).unwrap();
    let task = Task::from_toml_str(&text, "programs/stacking.toml").unwrap();
    let planned = plan(&task, &arm, "stacking.toml").unwrap();
    let committed = std::fs::read_to_string(root().join("programs/stacking.csv")).unwrap();
    assert!(
        planned.program.to_csv() == committed,
        "programs/stacking.csv differs from what the planner makes of programs/stacking.toml; \
         regenerate it with `cargo run --release -- pick-place programs/stacking.toml -o programs/stacking.csv`"
    );
}

#[test]
fn stacking_program_reads_back_and_keeps_its_constraints() {
    let arm = Arm::nominal();
    let path = root().join("programs/stacking.csv");
    let program = Program::read(&path, &arm).unwrap();
    assert_eq!(program.to_csv(), std::fs::read_to_string(&path).unwrap());
    assert_eq!(
        program.meta("arm-hash"),
        Some(program::arm_hash(&arm).as_str())
    );
    let trace = Trace::sample(&program, &arm, 100.0);
    let checks = Checks::measure(&program, &trace);
    // 3 objects × (down, lift, down, lift) straight runs; every transfer tagged.
    assert_eq!(checks.lines.len(), 12);
    let tol: f64 = program.meta("line-tolerance-m").unwrap().parse().unwrap();
    for l in &checks.lines {
        assert!(
            l.max_deviation_m <= tol,
            "{}: {} m",
            l.label,
            l.max_deviation_m
        );
    }
    assert!(checks.clearance_violations().next().is_none());
}

#[test]
fn weld_programs_are_regenerated_byte_for_byte() {
    let arm = Arm::nominal();
    for name in ["weld-line", "weld-arc"] {
        let job_path = root().join(format!("programs/{name}.toml"));
        let text = std::fs::read_to_string(&job_path).unwrap();
        let job = planning::weld::WeldJob::from_toml_str(&text, &format!("programs/{name}.toml"))
            .unwrap();
        let planned = planning::weld::plan::plan(
            &arm,
            &job,
            &planning::weld::plan::WeldOptions::default(),
            &format!("{name}.toml"),
        )
        .unwrap();
        let committed =
            std::fs::read_to_string(root().join(format!("programs/{name}.csv"))).unwrap();
        assert!(
            planned.program.to_csv() == committed,
            "programs/{name}.csv differs from what the planner makes of programs/{name}.toml; \
             regenerate it with `cargo run --release -- weld programs/{name}.toml -o programs/{name}.csv`"
        );
        // The committed program reads back byte for byte and holds the seam.
        let program = Program::read(&root().join(format!("programs/{name}.csv")), &arm).unwrap();
        assert_eq!(program.to_csv(), committed);
        assert!(planned.fitted.residual_m.max <= 1e-9);
        assert!(planned.max_interpolation_error_m <= job.tolerance_m);
    }
}

#[test]
fn calibration_example_is_regenerated_byte_for_byte() {
    let (program, measurements) = calibration::synthetic::worked_example().unwrap();
    for (file, text) in [
        ("programs/calibration-poses.csv", program),
        ("programs/calibration-measurements.csv", measurements),
    ] {
        let committed = std::fs::read_to_string(root().join(file)).unwrap();
        assert!(
            text == committed,
            "{file} differs from what the generator makes; regenerate it with \
             `cargo run --example calibration_example`"
        );
    }
}
