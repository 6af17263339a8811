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

/// The wall example: the stacking task planned around programs/wall-scene.toml (what
/// `pick-place --scene` reads), one transfer passing over the wall.
#[test]
fn stacking_around_the_wall_is_regenerated_byte_for_byte_and_is_clear() {
    let arm = Arm::nominal();
    let text = std::fs::read_to_string(root().join("programs/stacking.toml")).unwrap();
    let task = Task::from_toml_str(&text, "programs/stacking.toml").unwrap();
    let env = collision::Environment {
        mounting_plane: true,
        fixed: vec![collision::Fixed {
            name: "wall".to_string(),
            shape: collision::Shape::aabb([0.18, -0.095, 0.0], [0.34, -0.085, 0.08]),
        }],
    };
    let scene = std::fs::read_to_string(root().join("programs/wall-scene.toml")).unwrap();
    assert!(
        scene.contains("min = [0.18, -0.095, 0.0]") && scene.contains("max = [0.34, -0.085, 0.08]")
    );
    let opts = planning::pick_place::PlanOptions {
        env: env.clone(),
        order: planning::pick_place::Order::File,
    };
    let mut planned = planning::pick_place::plan_with(&task, &arm, "stacking.toml", &opts).unwrap();
    planned.program.set_meta("scene", "wall-scene.toml");
    let committed = std::fs::read_to_string(root().join("programs/stacking-wall.csv")).unwrap();
    assert!(
        planned.program.to_csv() == committed,
        "programs/stacking-wall.csv differs from what the planner makes; regenerate it with \
         `cargo run --release -- pick-place programs/stacking.toml --scene programs/wall-scene.toml -o programs/stacking-wall.csv`"
    );
    assert!(planned.summary.transfers.iter().any(|t| t.waypoints > 0));
    let program = Program::read(&root().join("programs/stacking-wall.csv"), &arm).unwrap();
    let margin = task.motion.clearance_m;
    let check = collision::check_program(
        &arm,
        &program,
        &env,
        &planning::pick_place::blocks(&task),
        margin,
    );
    assert!(check.contacts.is_empty(), "{:?}", check.contacts);
    assert!(
        check.margin_bound_m() >= margin,
        "{}",
        check.margin_bound_m()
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
    for name in ["weld-line", "weld-arc", "weld-line-cone", "weld-arc-cone"] {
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

/// The seam keyframes of the committed weld programs, recomputed by FK from the CSV:
/// the planner's programmed errors are what the ticks give, a cone holds the wire, and
/// the shortfall count is honest.
#[test]
fn weld_programmed_errors_are_what_fk_of_the_written_ticks_gives() {
    let arm = Arm::nominal();
    for name in ["weld-line", "weld-arc", "weld-line-cone", "weld-arc-cone"] {
        let text = std::fs::read_to_string(root().join(format!("programs/{name}.toml"))).unwrap();
        let job = planning::weld::WeldJob::from_toml_str(&text, name).unwrap();
        let planned = planning::weld::plan::plan(&arm, &job, &Default::default(), "x").unwrap();
        let program = Program::read(&root().join(format!("programs/{name}.csv")), &arm).unwrap();
        let mut over = 0;
        for p in &planned.points {
            let k = program
                .keyframes
                .iter()
                .find(|k| k.label == format!("seam {}", p.index))
                .unwrap();
            let t = [k.ticks[0], k.ticks[1], k.ticks[2], k.ticks[3], k.ticks[4]];
            let pose = arm.tool_pose(&arm.angles_from_ticks(&t));
            let wire = pose.rotation * nalgebra::Vector3::x();
            let tip = pose.translation.vector + wire * job.stick_out_m;
            let err = (tip - nalgebra::Vector3::from(p.tip)).norm();
            assert!(
                (err - p.programmed.programmed_tip_error_m).abs() < 1e-12,
                "{name} point {}",
                p.index
            );
            let torch = job.torch_at(p.s_m).into_inner();
            let angle = wire.cross(&torch).norm().atan2(wire.dot(&torch));
            assert!((angle - p.programmed.programmed_wire_angle_rad).abs() < 1e-12);
            if job.cone_rad > 0.0 {
                assert!(
                    angle <= job.cone_rad,
                    "{name} point {}: wire {angle} rad outside the cone",
                    p.index
                );
            }
            // The chosen ticks are members of the box: never better than its least error.
            assert!(p.programmed.lattice_bound_m <= err + 1e-15);
            // And never beyond the tolerance where the box holds ticks within it, nor
            // beyond the box's least error where it does not.
            assert!(
                err <= job.tolerance_m.max(p.programmed.lattice_bound_m) + 1e-15,
                "{name} point {}: {err} m programmed, bound {} m, tolerance {} m",
                p.index,
                p.programmed.lattice_bound_m,
                job.tolerance_m
            );
            if err > job.tolerance_m {
                over += 1;
            }
        }
        assert_eq!(over, planned.programmed.points_over_tolerance, "{name}");
    }
}

/// The stacking task with a 10° pitch tolerance: regenerated byte for byte, and by FK of
/// the written ticks every pick and place point's tool point lies within 0.5 mm, with
/// the approach within 10° of straight down.
#[test]
fn stacking_with_a_pitch_tolerance_is_accurate_at_every_pick_and_place_point() {
    let arm = Arm::nominal();
    let text = std::fs::read_to_string(root().join("programs/stacking-tol.toml")).unwrap();
    let task = Task::from_toml_str(&text, "programs/stacking-tol.toml").unwrap();
    let planned = plan(&task, &arm, "stacking-tol.toml").unwrap();
    let committed = std::fs::read_to_string(root().join("programs/stacking-tol.csv")).unwrap();
    assert!(
        planned.program.to_csv() == committed,
        "programs/stacking-tol.csv differs from what the planner makes of programs/stacking-tol.toml; \
         regenerate it with `cargo run --release -- pick-place programs/stacking-tol.toml -o programs/stacking-tol.csv`"
    );
    let program = Program::read(&root().join("programs/stacking-tol.csv"), &arm).unwrap();
    for o in &task.objects {
        for (what, at) in [("pick", o.pick), ("place", o.place)] {
            let k = program
                .keyframes
                .iter()
                .rev()
                .find(|k| k.label.starts_with(&format!("{}: down to {what}", o.name)))
                .unwrap();
            let t = [k.ticks[0], k.ticks[1], k.ticks[2], k.ticks[3], k.ticks[4]];
            let pose = arm.tool_pose(&arm.angles_from_ticks(&t));
            let err = (pose.translation.vector - nalgebra::Vector3::from(at)).norm();
            assert!(err <= 0.0005, "{} {what}: {:.3} mm", o.name, err * 1e3);
            let z = pose.rotation * nalgebra::Vector3::z();
            assert!((-z.z).acos() <= 10f64.to_radians() + 1e-12);
        }
    }
}
