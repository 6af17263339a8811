//! Pick and place with collision checking: the stacking example (programs/stacking.toml),
//! the same around the wall scene (programs/wall-scene.toml), a random 5-object task
//! (3 to 5 cubes drawn as the tests draw them, the first with five), its automatic order
//! and that of eight cubes standing apart (every order allowed), the program check
//! alone, and one box–box distance.

use std::hint::black_box;

use arm::Arm;
use collision::{Environment, Fixed, Shape};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};
use planning::pick_place::{Order, PlanOptions, Task, blocks, plan_with};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn task(text: &str) -> Task {
    match Task::from_toml_str(text, "bench.toml") {
        Ok(t) => t,
        Err(e) => panic!("invalid task: {e}"),
    }
}

/// A task of five 20 mm cubes standing apart in the gripper-vertical band, each put down
/// on the plane or on one put down before (seeded: the same task every run).
fn five_cubes(arm: &Arm) -> Task {
    let mut rng = StdRng::seed_from_u64(5);
    let reach = |p: [f64; 3]| {
        arm.ik_pitch(&Vector3::from(p), 0.0)
            .valid()
            .next()
            .is_some()
    };
    let mut spots: Vec<[f64; 2]> = Vec::new();
    let mut spot = |rng: &mut StdRng| loop {
        let rho: f64 = rng.random_range(0.255..0.295);
        let az: f64 = rng.random_range(-80.0f64..80.0).to_radians();
        let xy = [rho * az.cos(), rho * az.sin()];
        if spots
            .iter()
            .all(|s| (s[0] - xy[0]).hypot(s[1] - xy[1]) >= 0.06)
            && reach([xy[0], xy[1], 0.01])
        {
            spots.push(xy);
            return xy;
        }
    };
    let picks: Vec<[f64; 2]> = (0..5).map(|_| spot(&mut rng)).collect();
    let mut text = "name = \"five\"\nclearance_height_m = 0.06\n".to_string();
    let mut tops: Vec<([f64; 2], f64)> = Vec::new();
    for (i, p) in picks.iter().enumerate() {
        let place = if !tops.is_empty() && rng.random_bool(0.4) {
            let j = rng.random_range(0..tops.len());
            if tops[j].1 + 0.02 < 0.06 {
                tops[j].1 += 0.02;
                [tops[j].0[0], tops[j].0[1], tops[j].1 - 0.01]
            } else {
                let xy = spot(&mut rng);
                tops.push((xy, 0.02));
                [xy[0], xy[1], 0.01]
            }
        } else {
            let xy = spot(&mut rng);
            tops.push((xy, 0.02));
            [xy[0], xy[1], 0.01]
        };
        text += &format!(
            "[[object]]\nname = \"o{i}\"\npick = [{}, {}, 0.01]\nplace = [{}, {}, {}]\nwidth_m = 0.02\n",
            p[0], p[1], place[0], place[1], place[2]
        );
    }
    task(&text)
}

/// A task of `n` 20 mm cubes standing apart in the gripper-vertical band, each put down
/// on the plane (seeded): no stack, so every order is allowed, the search's worst case.
fn free_cubes(arm: &Arm, n: usize, seed: u64) -> Task {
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
    let mut text = "name = \"free\"\nclearance_height_m = 0.06\n".to_string();
    for i in 0..n {
        let (p, q) = (spot(&mut rng), spot(&mut rng));
        text += &format!(
            "[[object]]\nname = \"o{i}\"\npick = [{}, {}, 0.01]\nplace = [{}, {}, 0.01]\nwidth_m = 0.02\n",
            p[0], p[1], q[0], q[1]
        );
    }
    task(&text)
}

fn pick_place(c: &mut Criterion) {
    let arm = Arm::nominal();
    let stacking = task(include_str!("../programs/stacking.toml"));
    let free = PlanOptions::default();
    let wall = PlanOptions {
        env: Environment {
            mounting_plane: true,
            fixed: vec![Fixed {
                name: "wall".to_string(),
                shape: Shape::aabb([0.18, -0.095, 0.0], [0.34, -0.085, 0.08]),
            }],
        },
        order: Order::File,
    };
    let five = five_cubes(&arm);
    let mut g = c.benchmark_group("pick_place");
    g.bench_function("stacking", |b| {
        b.iter(|| black_box(plan_with(black_box(&stacking), &arm, "s.toml", &free)))
    });
    g.bench_function("stacking_wall", |b| {
        b.iter(|| black_box(plan_with(black_box(&stacking), &arm, "s.toml", &wall)))
    });
    g.bench_function("five_cubes", |b| {
        b.iter(|| black_box(plan_with(black_box(&five), &arm, "f.toml", &free)))
    });
    let auto = PlanOptions {
        order: Order::Auto,
        ..PlanOptions::default()
    };
    g.bench_function("five_cubes_auto_order", |b| {
        b.iter(|| black_box(plan_with(black_box(&five), &arm, "f.toml", &auto)))
    });
    let planned = match plan_with(&stacking, &arm, "s.toml", &free) {
        Ok(p) => p,
        Err(e) => panic!("the stacking example does not plan: {e}"),
    };
    let bl = blocks(&stacking);
    g.bench_function("check_stacking_program", |b| {
        b.iter(|| {
            black_box(collision::check_program(
                &arm,
                &planned.program,
                &free.env,
                &bl,
                stacking.motion.clearance_m,
            ))
        })
    });
    let a = Shape::Box {
        centre: Vector3::zeros(),
        rotation: UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
        half_extents: Vector3::new(0.01, 0.02, 0.08),
    };
    let bx = Shape::Box {
        centre: Vector3::new(0.05, 0.03, 0.02),
        rotation: UnitQuaternion::from_euler_angles(-0.2, 0.5, 0.9),
        half_extents: Vector3::new(0.01, 0.01, 0.01),
    };
    g.bench_function("box_box_distance", |b| {
        b.iter(|| black_box(collision::distance(black_box(&a), black_box(&bx))))
    });
    g.finish();
    // Eight cubes, every one of the 40320 orders allowed: the exact search's target is
    // 10 s. Ten samples of one plan each.
    let eight = free_cubes(&arm, 8, 2);
    let mut g = c.benchmark_group("pick_place_order");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(60));
    g.bench_function("eight_cubes_auto_order", |b| {
        b.iter(|| black_box(plan_with(black_box(&eight), &arm, "e.toml", &auto)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = pick_place
}
criterion_main!(benches);
