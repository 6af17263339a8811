//! The solids follow FK, and the program check finds what it must: the committed stacking
//! program is clear with every grasp inferred from the program alone; a block moved into
//! the arm's way, or a box across its path, is found and named.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::Arm;
use collision::{Block, Environment, Fixed, Link, Shape, arm_solids, check_program};
use nalgebra::Vector3;
use program::Program;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn stacking(arm: &Arm) -> Program {
    Program::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.csv"),
        arm,
    )
    .unwrap()
}

/// The stacking task's blocks (programs/stacking.toml): 20 mm cubes at their pick points.
fn blocks() -> Vec<Block> {
    [
        ("red", [0.22, -0.14]),
        ("green", [0.275, -0.03]),
        ("blue", [0.23, 0.14]),
    ]
    .iter()
    .map(|(n, xy)| Block {
        name: n.to_string(),
        size_m: 0.02,
        start: Vector3::new(xy[0], xy[1], 0.01),
    })
    .collect()
}

fn plane() -> Environment {
    Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    }
}

#[test]
fn the_links_run_between_the_joint_points_of_fk() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..200 {
        let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let gap = rng.random_range(0.0..0.05);
        let (solids, tool) = arm_solids(&arm, &q, gap);
        let p = arm.joint_points(&q);
        let ends = |l: Link| solids.iter().find(|s| s.link == l).unwrap().axis_ends();
        for (l, a, b) in [
            (Link::UpperArm, p[0], p[1]),
            (Link::Forearm, p[1], p[2]),
            (Link::Wrist, p[2], p[3]),
        ] {
            let [x, y] = ends(l);
            assert!((x - a).norm() < 1e-12 && (y - b).norm() < 1e-12, "{l:?}");
        }
        // The fingertips straddle the tool point of FK, the gap apart.
        assert!((tool.translation.vector - p[4]).norm() < 1e-12);
        let [_, tip_minus] = ends(Link::FingerMinus);
        let [_, tip_plus] = ends(Link::FingerPlus);
        assert!(((tip_minus + tip_plus) / 2.0 - p[4]).norm() < 1e-12);
        let inner = (tip_plus - tip_minus).norm() - collision::FINGER_THICKNESS_M;
        assert!((inner - gap).abs() < 1e-12, "{inner} vs {gap}");
    }
}

#[test]
fn the_stacking_program_is_clear_and_its_grasps_are_inferred() {
    let arm = Arm::nominal();
    let program = stacking(&arm);
    let b = blocks();
    let check = check_program(&arm, &program, &plane(), &b, 0.005);
    assert!(check.contacts.is_empty(), "{:?}", check.contacts);
    assert_eq!(
        check.grasps.iter().map(|g| g.0).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    // Each left on the stack at (0.26, 0.05), 20 mm apart, within the quantisation error.
    for (i, pose) in check.final_poses.iter().enumerate() {
        let want = Vector3::new(0.26, 0.05, 0.01 + 0.02 * i as f64);
        assert!((pose.translation.vector - want).norm() < 0.003, "{i}");
    }
    // Every commanded state (one per tick of the servo that moves most), and at least the
    // box between each two, on every move.
    let ticks: usize = program
        .keyframes
        .windows(2)
        .map(|w| {
            (0..6)
                .map(|j| usize::from(w[0].ticks[j].abs_diff(w[1].ticks[j])))
                .max()
                .unwrap()
        })
        .map(|n| 2 * n + 1)
        .sum();
    assert!(check.samples >= ticks, "{} < {ticks}", check.samples);
}

#[test]
fn a_block_in_the_way_and_a_box_across_the_path_are_found() {
    let arm = Arm::nominal();
    let program = stacking(&arm);
    // Blue stands where red is put down.
    let mut b = blocks();
    b[2].start = Vector3::new(0.26, 0.05, 0.01);
    let check = check_program(&arm, &program, &plane(), &b, 0.005);
    let first = check.contacts.first().unwrap();
    assert!(first.label.starts_with("red: "), "{first:?}");
    assert_eq!(first.other, "object `blue`");
    // A box over the red block's pick point: the descent strikes it.
    let env = Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "lid".to_string(),
            shape: Shape::aabb([0.2, -0.16, 0.03], [0.24, -0.12, 0.035]),
        }],
    };
    let check = check_program(&arm, &program, &env, &blocks(), 0.005);
    let first = check.contacts.first().unwrap();
    assert_eq!(first.other, "scene box `lid`", "{first:?}");
    assert!(first.label.starts_with("red: "), "{first:?}");
    // Without the plane, the carried blocks may sink below it: nothing else changes.
    let free = Environment::default();
    assert!(
        check_program(&arm, &program, &free, &blocks(), 0.005)
            .contacts
            .is_empty()
    );
}

#[test]
fn the_check_as_the_program_grows_equals_the_check_of_the_whole_program() {
    let arm = Arm::nominal();
    let program = stacking(&arm);
    let env = Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "wall".to_string(),
            shape: Shape::aabb([0.18, -0.095, 0.0], [0.34, -0.085, 0.08]),
        }],
    };
    // Blue standing where red is put down: a contact.
    let mut moved = blocks();
    moved[2].start = Vector3::new(0.26, 0.05, 0.01);
    let mut contacts = 0;
    for (env, b) in [(plane(), blocks()), (env, blocks()), (plane(), moved)] {
        let whole = check_program(&arm, &program, &env, &b, 0.005);
        contacts += whole.contacts.len();
        let k = &program.keyframes;
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..4 {
            let mut c = collision::Checker::new(&arm, &env, &b, 0.005);
            let mut at = 0;
            let mut settled = Vec::new();
            while at < k.len() {
                let n = rng.random_range(1..=6).min(k.len() - at);
                let r = c.extend(k[at..at + n].iter().map(|k| (&k.ticks, k.label.as_str())));
                // Settled moves never come back: each is swept once, with its final rules.
                assert!(
                    settled
                        .iter()
                        .all(|s: &std::ops::Range<usize>| s.end <= r.start)
                );
                settled.push(r.clone());
                // Measured as they settle, or some of them only at the end.
                if rng.random_bool(0.7) {
                    let _ = c.measure(r);
                }
                at += n;
            }
            assert_eq!(c.len(), k.len());
            assert_eq!(c.finish(), whole);
        }
        // The first contact of a measured range is the whole check's first contact.
        let mut c = collision::Checker::new(&arm, &env, &b, 0.005);
        let r = c.extend(k.iter().map(|k| (&k.ticks, k.label.as_str())));
        let close = c.close();
        let first = c.measure(r.start..close.end);
        assert_eq!(first.as_ref(), whole.contacts.first());
    }
    assert!(contacts > 0);
}

#[test]
fn a_deck_whose_top_is_the_mounting_plane_supports_the_base_and_one_above_it_is_struck() {
    // The README's deck: its top, z = 0, is the plane the base stands on.
    let arm = Arm::nominal();
    let program = stacking(&arm);
    let deck = |top: f64| Environment {
        mounting_plane: true,
        fixed: vec![Fixed {
            name: "deck".to_string(),
            shape: Shape::aabb([-0.2, -0.15, -0.1], [0.05, 0.15, top]),
        }],
    };
    for top in [0.0, -0.001, -0.05] {
        let check = check_program(&arm, &program, &deck(top), &blocks(), 0.005);
        assert!(check.contacts.is_empty(), "top {top}: {:?}", check.contacts);
    }
    // A deck 1 mm into the base is a collision, with or without the plane.
    for plane in [true, false] {
        let mut env = deck(0.001);
        env.mounting_plane = plane;
        let check = check_program(&arm, &program, &env, &blocks(), 0.005);
        let first = check.contacts.first().unwrap();
        assert_eq!(
            (first.body.as_str(), first.other.as_str()),
            ("the base", "scene box `deck`"),
            "{first:?}"
        );
        assert!(first.distance_m <= 0.0, "{first:?}");
    }
}
