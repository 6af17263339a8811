//! The automatic order: the search's choice against every order planned on its own (brute
//! force), its count of the orders it rules out, and the program check done as the plan
//! is written against the check of the finished program.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::Arm;
use nalgebra::Vector3;
use planning::pick_place::{Order, Plan, PlanOptions, Task, orders, plan_with, shortest};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

/// A task of `n` 20 mm cubes standing apart in the gripper-vertical band, each put down on
/// the plane or (with probability `stack`) on one put down before (seeded).
fn cubes(arm: &Arm, n: usize, seed: u64, stack: f64) -> Task {
    let mut rng = StdRng::seed_from_u64(seed);
    let reach = |p: [f64; 3]| {
        arm.ik_pitch(&Vector3::from(p), 0.0)
            .valid()
            .next()
            .is_some()
    };
    let mut spots: Vec<[f64; 2]> = Vec::new();
    let mut spot = |rng: &mut StdRng| loop {
        let rho: f64 = rng.random_range(0.25..0.30);
        let az: f64 = rng.random_range(-85.0f64..85.0).to_radians();
        let xy = [rho * az.cos(), rho * az.sin()];
        if spots
            .iter()
            .all(|s| (s[0] - xy[0]).hypot(s[1] - xy[1]) >= 0.055)
            && reach([xy[0], xy[1], 0.01])
        {
            spots.push(xy);
            return xy;
        }
    };
    let picks: Vec<[f64; 2]> = (0..n).map(|_| spot(&mut rng)).collect();
    let mut text = "name = \"cubes\"\nclearance_height_m = 0.06\n".to_string();
    let mut tops: Vec<([f64; 2], f64)> = Vec::new();
    for (i, p) in picks.iter().enumerate() {
        let j =
            (!tops.is_empty() && rng.random_bool(stack)).then(|| rng.random_range(0..tops.len()));
        let place = match j {
            Some(j) if tops[j].1 + 0.02 < 0.06 => {
                tops[j].1 += 0.02;
                [tops[j].0[0], tops[j].0[1], tops[j].1 - 0.01]
            }
            _ => {
                let xy = spot(&mut rng);
                tops.push((xy, 0.02));
                [xy[0], xy[1], 0.01]
            }
        };
        text += &format!(
            "[[object]]\nname = \"o{i}\"\npick = [{}, {}, 0.01]\nplace = [{}, {}, {}]\nwidth_m = 0.02\n",
            p[0], p[1], place[0], place[1], place[2]
        );
    }
    Task::from_toml_str(&text, "cubes.toml").unwrap()
}

/// Every order the stack allows, each planned on its own in the file's order: the
/// fastest feasible (the first in lexicographic order on a tie) and its plan.
fn brute_force(t: &Task, arm: &Arm) -> Option<(Vec<usize>, Plan)> {
    let all = orders(t);
    let plans: Vec<Option<Plan>> = all
        .par_iter()
        .map(|order| {
            let mut u = t.clone();
            u.objects = order.iter().map(|&i| t.objects[i].clone()).collect();
            plan_with(&u, arm, "t.toml", &PlanOptions::default()).ok()
        })
        .collect();
    let mut best: Option<(Vec<usize>, Plan)> = None;
    for (order, p) in all.into_iter().zip(plans) {
        if let Some(p) = p
            && best
                .as_ref()
                .is_none_or(|(_, b)| p.program.duration_s() < b.program.duration_s())
        {
            best = Some((order, p));
        }
    }
    best
}

#[test]
fn the_automatic_order_of_six_blocks_is_the_best_of_every_order_each_planned_alone() {
    let arm = Arm::nominal();
    // Two blocks set on others: the stack allows 180 of the 720 orders.
    let t = cubes(&arm, 6, 4, 0.5);
    let allowed = orders(&t).len();
    assert_eq!(allowed, 180);
    let (order, best) = brute_force(&t, &arm).unwrap();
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
    let names: Vec<String> = order.iter().map(|&i| t.objects[i].name.clone()).collect();
    assert_eq!(auto.summary.order, names);
    assert_eq!(auto.program.keyframes, best.program.keyframes);
    assert_eq!(auto.summary.cycle_time_s, best.summary.cycle_time_s);
    let s = auto.summary.search.unwrap();
    assert!(s.exact);
    assert_eq!(s.orders_allowed, Some(allowed as u128));
    // Every other order is accounted for: infeasible, or no shorter.
    assert_eq!(s.orders_ruled_out, Some(allowed as u128 - 1));
    // Fewer partial plans than the orders' prefixes: states reached twice were merged.
    assert!(s.merged > 0 && s.partial_plans < allowed * 6);
    // The file's order is no faster.
    let file = plan_with(&t, &arm, "t.toml", &PlanOptions::default()).unwrap();
    assert!(file.summary.cycle_time_s >= auto.summary.cycle_time_s);
    assert!(file.summary.search.is_none());
}

#[test]
fn beyond_eight_objects_the_order_is_a_heuristic_and_says_so() {
    let arm = Arm::nominal();
    // Nine blocks, most stacked three high: many orders, few allowed next at each step.
    let t = cubes(&arm, 9, 4, 0.9);
    let s = shortest(&t, &arm, &PlanOptions::default().env).unwrap();
    assert!(!s.report.exact);
    assert!(
        s.report.describe().starts_with(
            "a heuristic beyond 8 objects (the 49 fastest partial plans kept per object added): "
        ),
        "{}",
        s.report.describe()
    );
    let allowed = orders(&t).len() as u128;
    assert_eq!(s.report.orders_allowed, Some(allowed));
    let ruled = s.report.orders_ruled_out.unwrap();
    assert!(ruled < allowed, "{ruled} of {allowed}");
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
    assert_eq!(
        auto.summary.order,
        s.order
            .iter()
            .map(|&i| t.objects[i].name.clone())
            .collect::<Vec<_>>()
    );
    assert_eq!(auto.program.duration_s() * 1000.0, s.time_ms as f64);
    let file = plan_with(&t, &arm, "t.toml", &PlanOptions::default());
    if let Ok(file) = file {
        assert!(file.summary.cycle_time_s >= auto.summary.cycle_time_s);
    }
}

#[test]
fn more_objects_than_the_search_takes_are_refused_naming_the_count() {
    let mut text = "name = \"many\"\nclearance_height_m = 0.06\n".to_string();
    // An 8 × 8 grid of cubes 5 mm apart (two cannot stand in one place).
    for i in 0..64 {
        let (x, y) = (0.2 + 0.025 * (i % 8) as f64, -0.1 + 0.025 * (i / 8) as f64);
        text += &format!(
            "[[object]]\nname = \"o{i}\"\npick = [{x}, {y}, 0.01]\nplace = [{x}, {y}, 0.01]\nwidth_m = 0.02\n"
        );
    }
    let t = Task::from_toml_str(&text, "many.toml").unwrap();
    let e = plan_with(
        &t,
        &Arm::nominal(),
        "many.toml",
        &PlanOptions {
            order: Order::Auto,
            ..PlanOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "the task has 64 objects; `--order auto` orders at most 63 (plan them in the file's order, or in parts)"
    );
}

#[test]
fn free_objects_make_a_node_per_set_and_last_object_moved() {
    let arm = Arm::nominal();
    // Four cubes, each put down on the plane: every order allowed.
    let t = cubes(&arm, 4, 9, 0.0);
    let s = shortest(&t, &arm, &PlanOptions::default().env)
        .unwrap()
        .report;
    assert_eq!(s.orders_allowed, Some(24));
    assert_eq!(s.orders_ruled_out, Some(23));
    assert!(s.exact && s.infeasible == 0);
    // From the root 4, then each (set, last object) node extended by every object not
    // moved yet: n + n (n − 1) 2ⁿ⁻² partial plans, n·2ⁿ⁻¹ − n of them merged into the
    // n·2ⁿ⁻¹ nodes past the root.
    assert_eq!(s.partial_plans, 4 + 4 * 3 * 4);
    assert_eq!(s.merged, 4 + 4 * 3 * 4 - 4 * 8);
}
