//! Pick and place among scene boxes and other objects: a wall the straight transfer would
//! strike is passed by the search, and the independent program check finds the program
//! clear; a place point that another object still occupies is refused naming both; the
//! automatic order finds the order a stack needs.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::Arm;
use collision::{Block, Environment, Fixed, Shape};
use nalgebra::Vector3;
use planning::pick_place::{Order, PlanError, PlanOptions, Task, blocks, plan_with};

fn stacking() -> Task {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.toml"),
    )
    .unwrap();
    Task::from_toml_str(&text, "stacking.toml").unwrap()
}

fn wall() -> Environment {
    Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "wall".to_string(),
            shape: Shape::aabb([0.18, -0.095, 0.0], [0.34, -0.085, 0.08]),
        }],
    }
}

fn task_blocks(t: &Task) -> Vec<Block> {
    t.objects
        .iter()
        .map(|o| Block {
            name: o.name.clone(),
            size_m: o.width_m,
            start: Vector3::from(o.pick),
        })
        .collect()
}

#[test]
fn a_wall_in_the_way_is_passed_by_the_search_and_the_program_is_clear() {
    let arm = Arm::nominal();
    let t = stacking();
    let env = wall();
    let opts = PlanOptions {
        env: env.clone(),
        order: Order::File,
    };
    let plan = plan_with(&t, &arm, "stacking.toml", &opts).unwrap();
    // Without the wall every transfer is straight; with it, one is not.
    let free = plan_with(&t, &arm, "stacking.toml", &PlanOptions::default()).unwrap();
    assert!(free.summary.transfers.iter().all(|x| x.waypoints == 0));
    let around: Vec<_> = plan
        .summary
        .transfers
        .iter()
        .filter(|x| x.waypoints > 0)
        .collect();
    assert!(!around.is_empty());
    // The straight version of that transfer strikes the wall: the check of the plan
    // without the wall, in the scene with it, finds the contact.
    let blocks = task_blocks(&t);
    assert_eq!(blocks, planning::pick_place::blocks(&t));
    let unplanned = collision::check_program(&arm, &free.program, &env, &blocks, 0.005);
    assert!(
        unplanned
            .contacts
            .iter()
            .any(|c| c.other == "scene box `wall`"),
        "{:?}",
        unplanned.contacts
    );
    // The planned program, by the independent check, at tick resolution.
    let check = collision::check_program(&arm, &plan.program, &env, &blocks, 0.005);
    assert!(check.contacts.is_empty(), "{:?}", check.contacts);
    assert_eq!(check.grasps.len(), 3);
    // Deterministic: the same input gives the same program.
    let again = plan_with(&t, &arm, "stacking.toml", &opts).unwrap();
    assert_eq!(again.program.to_csv(), plan.program.to_csv());
}

#[test]
fn a_place_point_still_occupied_is_refused_naming_both_objects() {
    let arm = Arm::nominal();
    let mut t = stacking();
    // Red is put down where green still stands.
    t.objects[0].place = t.objects[1].pick;
    let e = plan_with(&t, &arm, "t.toml", &PlanOptions::default()).unwrap_err();
    let PlanError::Collision {
        object,
        step,
        other,
        ticks,
        required_m,
        ..
    } = &e
    else {
        panic!("expected a collision, got {e}");
    };
    assert_eq!(object, "red", "{e}");
    // What broke: once the carried block's true shape touched green (within the contact
    // allowance), the deeper samples were skipped as "no nearer", and the contact surfaced
    // only later, at the fingers as they opened.
    assert_eq!(step, "red: down to place [line]", "{e}");
    assert!(
        matches!(&e, PlanError::Collision { body, .. } if body == "the carried object `red`"),
        "{e}"
    );
    assert_eq!(other, "object `green`", "{e}");
    // Independently: at those ticks, the arm or red in the gripper meets green where it
    // stands.
    let blocks = blocks(&t);
    let env = Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let mut w = collision::World::new(&env, &blocks);
    let q: [f64; 5] = std::array::from_fn(|i| arm.joints[i].angle(ticks[i]));
    w.held = Some((0, nalgebra::Isometry3::identity()));
    let mut c = collision::Clearances::new(&w, f64::INFINITY);
    w.measure(&arm, &q, arm.gripper.gap(ticks[5]), &mut c);
    // It comes inside the 5 mm margin (green is not what red is set on: the plane is).
    assert_eq!(*required_m, 0.005);
    assert!(c.distance_m[1] < *required_m, "{}", c.distance_m[1]);
    assert!(
        e.to_string()
            .contains("from object `green`, inside the 5.0 mm clearance margin"),
        "{e}"
    );
}

#[test]
fn the_automatic_order_builds_a_stack_given_top_first() {
    let arm = Arm::nominal();
    let mut t = stacking();
    t.objects.reverse(); // blue (top of the stack) first
    let file = plan_with(&t, &arm, "t.toml", &PlanOptions::default());
    assert!(
        matches!(file, Err(PlanError::Collision { .. })),
        "the top block first cannot work: {file:?}"
    );
    let auto = plan_with(
        &t,
        &arm,
        "t.toml",
        &PlanOptions {
            order: Order::Auto,
            ..PlanOptions::default()
        },
    )
    .unwrap();
    assert_eq!(auto.summary.order, ["red", "green", "blue"]);
    // The only order the stack allows.
    assert_eq!(planning::pick_place::orders(&t), vec![vec![2, 1, 0]]);
    let check = collision::check_program(
        &arm,
        &auto.program,
        &wall_free(),
        &task_blocks(&stacking()),
        0.005,
    );
    assert!(check.contacts.is_empty(), "{:?}", check.contacts);
}

fn wall_free() -> Environment {
    PlanOptions::default().env
}

#[test]
fn the_automatic_order_is_never_slower_than_the_file_order() {
    let arm = Arm::nominal();
    let mut t = stacking();
    // Three blocks side by side: every order is allowed.
    for (i, o) in t.objects.iter_mut().enumerate() {
        o.place = [0.27, -0.08 + 0.08 * i as f64, 0.010];
    }
    assert_eq!(planning::pick_place::orders(&t).len(), 6);
    let file = plan_with(&t, &arm, "t.toml", &PlanOptions::default()).unwrap();
    let auto = plan_with(
        &t,
        &arm,
        "t.toml",
        &PlanOptions {
            order: Order::Auto,
            ..PlanOptions::default()
        },
    )
    .unwrap();
    assert!(auto.summary.cycle_time_s <= file.summary.cycle_time_s);
    // It is the shortest of all orders, each planned on its own.
    for order in planning::pick_place::orders(&t) {
        let mut u = t.clone();
        u.objects = order.iter().map(|&i| t.objects[i].clone()).collect();
        if let Ok(p) = plan_with(&u, &arm, "t.toml", &PlanOptions::default()) {
            assert!(auto.summary.cycle_time_s <= p.summary.cycle_time_s);
        }
    }
}

#[test]
fn the_wall_scene_file_plans_as_its_boxes_say_and_the_summary_reports_each_move_and_box() {
    let arm = Arm::nominal();
    let t = stacking();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/wall-scene.toml"),
    )
    .unwrap();
    let scene = planning::workspace::Scene::from_toml_str(&text, "wall-scene.toml").unwrap();
    // The file's wall is the scene box `wall`.
    assert_eq!(scene.environment(), wall());
    let opts = PlanOptions {
        env: scene.environment(),
        order: Order::File,
    };
    let s = plan_with(&t, &arm, "stacking.toml", &opts).unwrap().summary;
    // One group per run of a label, its numbers the least over the run.
    let groups = s.move_groups();
    let mut runs: Vec<Vec<&planning::pick_place::MoveClearance>> = Vec::new();
    for m in &s.moves {
        match runs.last_mut() {
            Some(r) if r[0].label == m.label => r.push(m),
            _ => runs.push(vec![m]),
        }
    }
    assert_eq!(groups.len(), runs.len());
    assert!(groups.len() < s.moves.len(), "some moves share a label");
    for (g, run) in groups.iter().zip(&runs) {
        assert_eq!(g.label, run[0].label);
        let least = run
            .iter()
            .map(|m| m.margin_clearance_m)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(g.margin.0, least);
        let bound = run
            .iter()
            .map(|m| m.margin_bound_m)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(g.bound, bound);
        for (k, d) in g.objects.iter().enumerate() {
            let ds: Vec<f64> = run.iter().filter_map(|m| m.objects_m[k]).collect();
            let want = (!ds.is_empty()).then(|| ds.iter().copied().fold(f64::INFINITY, f64::min));
            assert_eq!(*d, want, "{} object {k}", g.label);
        }
    }
    // The JSON: every move, each object by name, the wall by its name, the verdict.
    let j = s.to_json(&t);
    assert_eq!(j["moves"].as_array().unwrap().len(), s.moves.len());
    let names: Vec<&String> = j["moves"][0]["objects_m"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    let mut want: Vec<&String> = t.objects.iter().map(|o| &o.name).collect();
    want.sort();
    assert_eq!(names, want);
    assert_eq!(j["scene"][0]["box"], "wall");
    assert_eq!(j["meets_margin"], true);
    assert_eq!(j["cycle_time_s"], s.cycle_time_s);
}
