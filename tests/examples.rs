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

/// The SO-101's stacking: what `pick-place` makes of programs/so101-pick-place.toml with
/// programs/arms/so101.toml, byte for byte.
#[test]
fn the_so101_stacking_program_is_regenerated_byte_for_byte() {
    let text = std::fs::read_to_string(root().join("programs/arms/so101.toml")).unwrap();
    let arm = arm::chain::ChainArm::from_toml_str(&text, "so101.toml").unwrap();
    let text = std::fs::read_to_string(root().join("programs/so101-pick-place.toml")).unwrap();
    let task = Task::from_toml_str(&text, "programs/so101-pick-place.toml").unwrap();
    let env = collision::Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let planned =
        planning::chain_pick_place::plan_chain(&arm, &task, &env, "so101-pick-place.toml").unwrap();
    assert!(planned.holds(&task));
    let committed = std::fs::read_to_string(root().join("programs/so101-pick-place.csv")).unwrap();
    assert!(
        planned.program.to_csv_for(&arm) == committed,
        "programs/so101-pick-place.csv differs from what the planner makes; regenerate it \
         with `cargo run --release -- --arm programs/arms/so101.toml pick-place \
         programs/so101-pick-place.toml -o programs/so101-pick-place.csv`"
    );
}

/// The SO-101's weld: what `weld` makes of programs/so101-weld.toml with
/// programs/arms/so101.toml, byte for byte.
#[test]
fn the_so101_weld_program_is_regenerated_byte_for_byte() {
    let text = std::fs::read_to_string(root().join("programs/arms/so101.toml")).unwrap();
    let arm = arm::chain::ChainArm::from_toml_str(&text, "so101.toml").unwrap();
    let text = std::fs::read_to_string(root().join("programs/so101-weld.toml")).unwrap();
    let job = planning::weld::WeldJob::from_toml_str(&text, "programs/so101-weld.toml").unwrap();
    let planned = planning::chain_weld::plan_chain_weld(&arm, &job, "so101-weld.toml").unwrap();
    assert!(planned.holds(&job));
    let committed = std::fs::read_to_string(root().join("programs/so101-weld.csv")).unwrap();
    assert!(
        planned.program.to_csv_for(&arm) == committed,
        "programs/so101-weld.csv differs from what the planner makes; regenerate it with \
         `cargo run --release -- --arm programs/arms/so101.toml weld programs/so101-weld.toml \
         -o programs/so101-weld.csv --no-charts`"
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

#[test]
fn the_so101_calibration_example_is_regenerated_byte_for_byte_and_fits_to_its_truth() {
    use arm::chain::ChainArm;
    use calibration::chain::fit::{ChainFitOptions, fit_chain};
    use calibration::chain::synthetic::{
        LENGTH_ERROR_MM, REVERSED, ZERO_ERROR_DEG, so101_worked_example,
    };
    let so101 = ChainArm::from_toml_str(
        &std::fs::read_to_string(root().join("programs/arms/so101.toml")).unwrap(),
        "so101.toml",
    )
    .unwrap();
    let (program, measurements) = so101_worked_example(&so101).unwrap();
    for (file, text) in [
        ("programs/so101-calibration-poses.csv", &program),
        ("programs/so101-calibration-measurements.csv", &measurements),
    ] {
        let committed = std::fs::read_to_string(root().join(file)).unwrap();
        assert!(
            *text == committed,
            "{file} differs from what the generator makes; regenerate it with \
             `cargo run --example calibration_example`"
        );
    }
    // Fitted with everything free, it finds the servo mounted the other way (not the
    // mirror image that turns three others and points the upper arm backwards) and the
    // truth's zeros and lengths within four standard errors.
    let names: [&str; 5] = std::array::from_fn(|j| so101.joints[j].name.as_str());
    let data =
        calibration::measurements::Measurements::<u16>::parse_columns(&measurements, "m", &names)
            .unwrap();
    let opts = ChainFitOptions {
        groups: calibration::chain::ChainGroups {
            geometry: true,
            frame: true,
        },
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&so101, &data, &opts).unwrap();
    assert_eq!(fit.reversed, vec![so101.joints[REVERSED].name.clone()]);
    for &(k, se) in &fit.standard_errors {
        let truth = match k {
            1..5 => ZERO_ERROR_DEG[k].to_radians(),
            5..8 => LENGTH_ERROR_MM[k - 5] * 1e-3,
            _ => continue,
        };
        assert!(
            (fit.solved.theta[k] - truth).abs() < 4.0 * se,
            "θ[{k}] = {}, truth {truth} ± {se}",
            fit.solved.theta[k]
        );
    }
    assert!(fit.rms_m < 0.25e-3, "{}", fit.rms_m);
}

/// The committed weld programs measured independently of the planner, from the CSV: the
/// wire tip at every commanded state along the seam (each servo linear in ticks between
/// keyframes and rounded, sampled at 64 fractions of every motion, none a half tick) by FK,
/// its distance from the seam sampled every 0.05 mm; the wire's angle from the torch
/// direction; the travel speed over the seam. The cone jobs keep within 1.5 mm and inside
/// the cone, every job within its tolerance and within 25 % of its travel speed, and the
/// seam keyframes are one-tick steps (so the states are the keyframes).
#[test]
fn weld_paths_keep_the_wire_tip_on_the_seam_at_every_commanded_state() {
    let arm = Arm::nominal();
    for name in ["weld-line", "weld-arc", "weld-line-cone", "weld-arc-cone"] {
        let text = std::fs::read_to_string(root().join(format!("programs/{name}.toml"))).unwrap();
        let job = planning::weld::WeldJob::from_toml_str(&text, name).unwrap();
        let program = Program::read(&root().join(format!("programs/{name}.csv")), &arm).unwrap();
        let len = job.seam.length();
        let n = (len / 5e-5).ceil() as usize;
        let samples: Vec<(f64, nalgebra::Vector3<f64>)> = (0..=n)
            .map(|k| {
                let s = len * k as f64 / n as f64;
                (s, job.seam.point(s))
            })
            .collect();
        // Distance to the sampled seam (point to each chord) and the arc length there.
        let nearest = |p: &nalgebra::Vector3<f64>| -> (f64, f64) {
            let mut best = (0.0, f64::INFINITY);
            for w in samples.windows(2) {
                let (a, b) = (w[0].1, w[1].1);
                let f = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                let d = (p - (a + (b - a) * f)).norm();
                if d < best.1 {
                    best = (w[0].0 + (w[1].0 - w[0].0) * f, d);
                }
            }
            best
        };
        let measure = |t: &[f64; 6]| {
            let q: [f64; 5] = std::array::from_fn(|j| arm.joints[j].angle(t[j]));
            let pose = arm.tool_pose(&q);
            let wire = pose.rotation * nalgebra::Vector3::x();
            let tip = pose.translation.vector + wire * job.stick_out_m;
            let (s, d) = nearest(&tip);
            let torch = job.torch_at(s).into_inner();
            (s, d, wire.cross(&torch).norm().atan2(wire.dot(&torch)))
        };
        let k = &program.keyframes;
        let seam = |i: usize| k[i].label.starts_with("seam ");
        let (mut worst, mut worst_wire, mut states) = (0.0f64, 0.0f64, 0usize);
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        for i in 0..k.len() {
            if !seam(i) {
                continue;
            }
            let at = |t: &[u8; 6]| t.map(f64::from);
            let (s, d, w) = measure(&at(&k[i].ticks));
            worst = worst.max(d);
            worst_wire = worst_wire.max(w);
            states += 1;
            if i > 0 && seam(i - 1) {
                runs.last_mut().unwrap().push((k[i].time_s, s));
                let (a, b) = (k[i - 1].ticks, k[i].ticks);
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= 1),
                    "{name}: {} → {} is not a one-tick step",
                    k[i - 1].label,
                    k[i].label
                );
                for m in 0..64 {
                    let f = (f64::from(m) + 0.5) / 64.0;
                    let t: [f64; 6] = std::array::from_fn(|j| {
                        let (x, y) = (f64::from(a[j]), f64::from(b[j]));
                        (x + (y - x) * f).round()
                    });
                    let (_, d, w) = measure(&t);
                    worst = worst.max(d);
                    worst_wire = worst_wire.max(w);
                }
            } else {
                runs.push(vec![(k[i].time_s, s)]);
            }
        }
        assert!(states > 10, "{name}: {states} seam keyframes");
        assert!(worst <= job.tolerance_m, "{name}: {worst} m off the seam");
        if job.cone_rad > 0.0 {
            assert!(worst <= 0.0015, "{name}: {worst} m off the seam");
            assert!(
                worst_wire <= job.cone_rad + 1e-12,
                "{name}: wire {worst_wire} rad"
            );
        }
        for r in &runs {
            let (a, b) = (r[0], r[r.len() - 1]);
            let v = (b.1 - a.1) / (b.0 - a.0);
            assert!(
                (v - job.travel_speed_m_s).abs() <= 0.25 * job.travel_speed_m_s,
                "{name}: {v} m/s"
            );
        }
        // The planner's own measure agrees with this one.
        let planned = planning::weld::plan::plan(&arm, &job, &Default::default(), "x").unwrap();
        assert!(
            (planned.verdict.worst_between_m - worst).abs() < 1e-4,
            "{name}: planner {} m, here {worst} m",
            planned.verdict.worst_between_m
        );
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
