#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! A chain arm's pick and place: the shipped SO-101 task plans, every descent and lift is
//! straight within its tolerance at every commanded state (recomputed here by FK), every
//! object is grasped once and ends where it is placed, obstacles are gone round or named,
//! and what cannot be done is refused with the reason; the sweep's bound between
//! commanded states is below the distance at every configuration sampled between them.

use arm::chain::ChainArm;
use collision::{
    Block, Clearances, Environment, Fixed, Shape, World, chain_levers, chain_solids, chain_sweep,
};
use nalgebra::Vector3;
use planning::chain_pick_place::{ChainPickError, plan_chain};
use planning::pick_place::Task;
use program::{ProgramArm, commanded_states};
use rand::{Rng, SeedableRng};

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

fn task() -> Task {
    let text = include_str!("../../../programs/so101-pick-place.toml");
    Task::from_toml_str(text, "so101-pick-place.toml").unwrap()
}

fn desk() -> Environment {
    Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    }
}

#[test]
fn the_shipped_task_plans_straight_lines_and_puts_every_block_where_it_goes() {
    let arm = so101();
    let task = task();
    let plan = plan_chain(&arm, &task, &desk(), "so101-pick-place.toml").unwrap();
    assert!(plan.holds(&task), "{:?}", plan.check.contacts);
    // The file is valid for the arm and reads back.
    let csv = plan.program.checked_csv(&arm, "p.csv").unwrap();
    assert_eq!(
        program::Program::parse(&csv, "p.csv", &arm).unwrap(),
        plan.program
    );
    // Every [line] run: each commanded state's tool point within the tolerance of the
    // segment between the run's first and last keyframes; and the program's own [line]
    // check of a 100 Hz simulation agrees.
    let k = &plan.program.keyframes;
    let point = |f: &program::Keyframe<u16>| arm.tool_point(&f.ticks.map(f64::from));
    let mut runs = 0;
    let mut worst: f64 = 0.0;
    let mut i = 1;
    while i < k.len() {
        if !k[i].label.ends_with("[line]") {
            i += 1;
            continue;
        }
        let start = i - 1;
        let mut end = i;
        while end + 1 < k.len() && k[end + 1].label.ends_with("[line]") {
            end += 1;
        }
        runs += 1;
        let (a, b) = (point(&k[start]), point(&k[end]));
        for w in k[start..=end].windows(2) {
            for s in commanded_states(&w[0].ticks, &w[1].ticks) {
                let p = arm.tool_point(&s.map(f64::from));
                worst = worst.max(program::distance_to_segment(&p, &a, &b));
            }
        }
        i = end + 1;
    }
    assert_eq!(runs, 12);
    assert!(worst <= plan.max_line_deviation_m + 1e-12, "{worst}");
    assert!(plan.max_line_deviation_m <= task.motion.line_tolerance_m);
    let trace = program::Trace::sample(&plan.program, &arm, 100.0);
    let checks = program::Checks::measure(&plan.program, &trace);
    assert_eq!(checks.lines.len(), 12);
    let simulated = checks.worst_line().unwrap().max_deviation_m;
    // The simulation samples the path the planner measured every eighth of a tick.
    assert!(simulated <= plan.max_line_deviation_m + 5e-5, "{simulated}");
    assert!(checks.hold(None), "{checks:?}");
    // One grasp per object, in order, and each block ends at its place point (within
    // the target tolerance: the ticks are quantised).
    let grasped: Vec<usize> = plan.check.grasps.iter().map(|g| g.0).collect();
    assert_eq!(grasped, [0, 1, 2]);
    for (o, pose) in task.objects.iter().zip(&plan.check.final_poses) {
        let d = (pose.translation.vector - Vector3::from(o.place)).norm();
        assert!(d <= task.motion.target_tolerance_m, "{}: {d}", o.name);
    }
    // The target errors are the FK of the written ticks at the close and open keyframes.
    for (i, (name, pick, place)) in plan.target_errors_m.iter().enumerate() {
        let o = &task.objects[i];
        assert_eq!(name, &o.name);
        let at = |label: &str| {
            let f = k
                .iter()
                .find(|f| f.label == format!("{}: {label}", o.name))
                .unwrap();
            arm.tool_point(&f.ticks.map(f64::from))
        };
        assert!(((at("close") - Vector3::from(o.pick)).norm() - pick).abs() < 1e-12);
        assert!(((at("open") - Vector3::from(o.place)).norm() - place).abs() < 1e-12);
    }
    // The jaws close on each block to its width less the squeeze, at most.
    for (t, o) in plan.jaw_closed.iter().zip(&task.objects) {
        let g = arm.gripper.as_ref().unwrap().servo;
        let gap = arm.jaw_gap_m(g.angle(f64::from(*t)));
        assert!(gap <= o.width_m - task.gripper.squeeze_m + 1e-12);
        let next = arm.jaw_gap_m(g.angle(f64::from(*t + 1)));
        assert!(
            next > o.width_m - task.gripper.squeeze_m,
            "the widest such tick"
        );
    }
    // Speeds: no servo faster than the task's fraction of its maximum.
    let columns = arm.servo_columns();
    for w in k.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        for (j, c) in columns.iter().enumerate() {
            let ticks = f64::from(w[0].ticks[j].abs_diff(w[1].ticks[j]));
            let most = task.motion.joint_speed_fraction * c.max_speed_ticks_per_s * dt;
            assert!(ticks <= most + 1e-9, "{}: servo {j}", w[1].label);
        }
    }
}

#[test]
fn a_box_in_the_way_is_gone_round_through_home_or_named() {
    let arm = so101();
    let task = task();
    // A wall across the straight transfers from the picks on the right to the place.
    let wall = Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "wall".into(),
            shape: Shape::aabb([0.16, -0.045, 0.0], [0.30, -0.035, 0.20]),
        }],
    };
    match plan_chain(&arm, &task, &wall, "t") {
        Ok(plan) => {
            assert!(!plan.via_home.is_empty());
            assert!(plan.holds(&task), "{:?}", plan.check.contacts);
            let (states, bound) = plan.least_margin_m();
            assert!(states >= task.motion.clearance_m && bound >= task.motion.clearance_m);
        }
        Err(ChainPickError::Contact { description, .. }) => {
            assert!(description.contains("scene box `wall`"), "{description}")
        }
        Err(e) => panic!("{e}"),
    }
    // A box on a pick point: the descent strikes it, and the plan names it.
    let on_pick = Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "lid".into(),
            shape: Shape::aabb([0.17, -0.15, 0.03], [0.23, -0.09, 0.035]),
        }],
    };
    match plan_chain(&arm, &task, &on_pick, "t") {
        Err(ChainPickError::Contact { label, description }) => {
            assert!(label.starts_with("red"), "{label}");
            assert!(description.contains("scene box `lid`"), "{description}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn what_cannot_be_done_is_refused_with_the_reason() {
    let arm = so101();
    let mut far = task();
    far.objects[1].pick = [0.6, 0.0, 0.0125];
    match plan_chain(&arm, &far, &desk(), "t") {
        Err(ChainPickError::Unreachable { object, point, .. }) => {
            assert_eq!((object.as_str(), point), ("green", "pick"));
        }
        other => panic!("{other:?}"),
    }
    let mut wide = task();
    wide.objects[0].width_m = 0.15;
    let e = plan_chain(&arm, &wide, &desk(), "t").unwrap_err();
    assert!(matches!(e, ChainPickError::Jaws(_)), "{e}");
    let mut no_gripper = arm.clone();
    no_gripper.gripper = None;
    let e = plan_chain(&no_gripper, &task(), &desk(), "t").unwrap_err();
    assert!(matches!(e, ChainPickError::NoGripper { .. }), "{e}");
}

/// Between two consecutive commanded states, every configuration of the box they span
/// (sampled at random, each servo anywhere between its two ticks) is at least the sweep's
/// bound from every block, box and the desk; the states' distances are the exact ones.
#[test]
fn the_sweep_bounds_every_configuration_between_commanded_states() {
    let arm = so101();
    let env = Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "post".into(),
            shape: Shape::aabb([0.18, -0.02, 0.0], [0.22, 0.02, 0.06]),
        }],
    };
    let blocks = vec![Block {
        name: "cube".into(),
        size_m: 0.025,
        start: Vector3::new(0.25, 0.1, 0.0125),
    }];
    let world = World::new(&env, &blocks).with_margin(0.005);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let servos: Vec<_> = arm
        .joints
        .iter()
        .map(|j| j.servo)
        .chain(arm.gripper.iter().map(|g| g.servo))
        .collect();
    let levers = chain_levers(&arm, 0.0);
    assert!(levers.iter().all(|l| *l > 0.0 && *l < 1.0), "{levers:?}");
    for _ in 0..6 {
        let a: [u16; 6] = std::array::from_fn(|j| rng.random_range(servos[j].min..=servos[j].max));
        let b: [u16; 6] = std::array::from_fn(|j| {
            let s = servos[j];
            (i32::from(a[j]) + rng.random_range(-40..=40)).clamp(i32::from(s.min), i32::from(s.max))
                as u16
        });
        let swept = chain_sweep(&arm, &world, &a, &b);
        let states = commanded_states(&a, &b);
        let distances = |t: &[f64; 6]| {
            let q: [f64; 5] = std::array::from_fn(|j| arm.joints[j].servo.angle(t[j]));
            let solids = chain_solids(&arm, &q, arm.jaw_angle(t[5]));
            let (r, p) = arm.tool_pose(&q);
            let tool = nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::from(p),
                nalgebra::UnitQuaternion::from_rotation_matrix(
                    &nalgebra::Rotation3::from_matrix_unchecked(r),
                ),
            );
            let mut c = Clearances::new(&world, f64::INFINITY);
            world.measure_solids(&solids, &tool, 0.0, &mut c);
            c.distance_m
        };
        let mut exact = vec![f64::INFINITY; world.others()];
        for s in &states {
            for (e, d) in exact.iter_mut().zip(distances(&s.map(f64::from))) {
                *e = e.min(d);
            }
        }
        for (e, d) in exact.iter().zip(&swept.at_states.distance_m) {
            assert_eq!(e, d);
        }
        for w in states.windows(2) {
            for _ in 0..20 {
                let t: [f64; 6] = std::array::from_fn(|j| {
                    let (x, y) = (f64::from(w[0][j]), f64::from(w[1][j]));
                    x + (y - x) * rng.random::<f64>()
                });
                for (k, d) in distances(&t).iter().enumerate() {
                    assert!(
                        *d >= swept.bound.distance_m[k] - 1e-12,
                        "{k}: {d} below the bound {}",
                        swept.bound.distance_m[k]
                    );
                }
            }
        }
    }
}

/// A clearance height at the pick and place points themselves: no descent or lift (no
/// keyframe of zero length), and the transfer drags the cube along the desk, which the
/// check names.
#[test]
fn a_clearance_height_at_the_points_drags_the_cube_and_is_refused() {
    let arm = so101();
    let mut low = task();
    low.objects.truncate(1);
    low.clearance_height_m = 0.0;
    match plan_chain(&arm, &low, &desk(), "t") {
        Err(ChainPickError::Contact { label, description }) => {
            assert_eq!(label, "red: to above place (carrying it)");
            assert!(
                description.contains("strikes the mounting plane"),
                "{description}"
            );
        }
        other => panic!("{other:?}"),
    }
}
