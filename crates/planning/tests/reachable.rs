//! The one answer to "is this point reachable": the bound that skips the search never
//! rules out a point the search reaches, and the orientations are what they say.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use nalgebra::{Unit, Vector3};
use planning::workspace::{
    Base, Clearance, Level, Map, MapSpec, Obstacles, Orientation, Reacher, cylindrical,
    reach_point, reachable,
};
use rand::{Rng, SeedableRng};

#[test]
fn the_bound_never_rules_out_a_point_the_search_reaches() {
    let arm = arm::Arm::nominal();
    for obstacles in [
        Obstacles::default(),
        MapSpec::default_for_report().obstacles,
    ] {
        let reacher = Reacher::new(&arm, &obstacles);
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut reached = 0;
        // Tool points of random configurations (most inside the limits), and points around them.
        for _ in 0..300 {
            let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let p = arm.tool_pose(&q).translation.vector
                + Vector3::new(
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.02..0.02),
                );
            let search = reach_point(&arm, &obstacles, &p, Base::Limited, Clearance::Here);
            let answer = reacher.reach(&p, Orientation::Any);
            assert_eq!(answer.is_some(), search.witness.is_some(), "{p:?}");
            if let Some(w) = answer {
                let limits = arm.all_limits();
                assert!(
                    (arm.tool_pose(&w).translation.vector - p).norm() < 1e-9,
                    "{p:?}"
                );
                assert!((0..5).all(|i| w[i] >= limits[i].0 - 1e-12 && w[i] <= limits[i].1 + 1e-12));
                assert!(obstacles.clear(&arm.joint_points(&w)), "{p:?}: {w:?}");
            }
            reached += usize::from(answer.is_some());
        }
        assert!(reached > 50 && reached < 290, "{reached} of 300 reached");
    }
}

#[test]
fn the_answers_at_a_level_are_those_of_single_points() {
    let arm = arm::Arm::nominal();
    let spec = MapSpec {
        resolution_m: 0.04,
        directions: 20,
        ..MapSpec::default_for_report()
    };
    let map = Map::compute(&arm, &spec).unwrap();
    let level = Level::of_map(&map, 0.1);
    let any = planning::workspace::reach_level(&arm, &spec.obstacles, &level, Orientation::Any);
    for (i, yes) in any.iter().enumerate() {
        let p = level.point(i % level.n, i / level.n);
        let single = reachable(&arm, &spec.obstacles, &p, Orientation::Any).is_some();
        assert_eq!(*yes, single, "{p:?}");
    }
}

#[test]
fn witnesses_put_the_tool_point_there_with_the_orientation_asked() {
    let arm = arm::Arm::nominal();
    let none = Obstacles::default();
    let down = -Vector3::z();
    for (r, theta, z) in [(0.255, 0.197, 0.02), (0.255, -0.5, 0.02)] {
        let p = cylindrical(r, theta, z);
        let q = reachable(
            &arm,
            &none,
            &p,
            Orientation::GripperDown { tolerance_rad: 0.0 },
        )
        .unwrap();
        let (tool, approach) = arm.tool_point_and_approach(&q);
        assert!(
            (tool - p).norm() < 1e-9 && approach.angle(&down) < 1e-9,
            "{p:?}"
        );
        let q = reachable(&arm, &none, &p, Orientation::Any).unwrap();
        assert!((arm.tool_pose(&q).translation.vector - p).norm() < 1e-9);
    }
    let p = Vector3::new(0.25, 0.05, 0.02);
    let q = reachable(
        &arm,
        &none,
        &p,
        Orientation::Approach(Unit::new_normalize(down)),
    )
    .unwrap();
    let (tool, approach) = arm.tool_point_and_approach(&q);
    assert!(
        (tool - p).norm() < 1e-9 && approach.angle(&down) < 1e-9,
        "{p:?}"
    );
    // Far out: nothing.
    let far = cylindrical(1.0, 0.0, 0.1);
    assert!(reachable(&arm, &none, &far, Orientation::Any).is_none());
}

/// A configuration inside every limit, a tenth of its angles at a limit.
fn inside(arm: &arm::Arm, rng: &mut rand::rngs::StdRng) -> [f64; 5] {
    let limits = arm.all_limits();
    std::array::from_fn(|i| {
        let (lo, hi) = limits[i];
        match rng.random_range(0..20) {
            0 => lo,
            1 => hi,
            _ => rng.random_range(lo..=hi),
        }
    })
}

#[test]
fn the_bound_never_rules_out_the_tool_point_of_a_configuration_inside_the_limits() {
    let arm = arm::Arm::nominal();
    let plane = Obstacles {
        mounting_plane: true,
        boxes: Vec::new(),
    };
    let free = Obstacles {
        mounting_plane: false,
        boxes: Vec::new(),
    };
    let (with_plane, without) = (Reacher::new(&arm, &plane), Reacher::new(&arm, &free));
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut above = 0;
    for _ in 0..4000 {
        let q = inside(&arm, &mut rng);
        let p = arm.tool_pose(&q).translation.vector;
        assert!(!without.rules_out(&p), "{q:?} puts the tool point on {p:?}");
        if plane.clear(&arm.joint_points(&q)) {
            above += 1;
            assert!(!with_plane.rules_out(&p), "{q:?} (above the plane): {p:?}");
        }
    }
    assert!(above > 1000, "{above} configurations above the plane");
}

#[test]
fn the_bound_rules_out_points_two_millimetres_beyond_the_reach() {
    // Along rays out of a reachable point, the search's boundary (by bisection to
    // 0.1 mm); 2 mm beyond it, the bound alone says no.
    let arm = arm::Arm::nominal();
    let none = Obstacles {
        mounting_plane: false,
        boxes: Vec::new(),
    };
    let reacher = Reacher::new(&arm, &none);
    let reached = |p: &Vector3<f64>| {
        reach_point(&arm, &none, p, Base::Limited, Clearance::Here)
            .witness
            .is_some()
    };
    let mut ruled_out = 0;
    let rays = 24;
    for k in 0..rays {
        let (theta, z) = (-1.5 + 3.0 * k as f64 / rays as f64, 0.05 + 0.01 * k as f64);
        let (mut lo, mut hi) = (0.25, 0.8);
        assert!(reached(&cylindrical(lo, theta, z)) && !reached(&cylindrical(hi, theta, z)));
        while hi - lo > 1e-4 {
            let mid = 0.5 * (lo + hi);
            if reached(&cylindrical(mid, theta, z)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let beyond = cylindrical(hi + 0.002, theta, z);
        assert!(!reached(&beyond), "{beyond:?}");
        ruled_out += usize::from(reacher.rules_out(&beyond));
    }
    assert_eq!(ruled_out, rays, "ruled out by the bound alone");
}

#[test]
fn the_nearest_reachable_point_is_reached_and_no_farther_than_any_sampled_reachable_point() {
    let arm = arm::Arm::nominal();
    let spec = MapSpec {
        resolution_m: 0.01,
        directions: 20,
        ..MapSpec::default_for_report()
    };
    let map = Map::compute(&arm, &spec).unwrap();
    let obstacles = &map.spec.obstacles;
    // Reachable points by brute force: tool points of configurations inside the limits,
    // clear of the obstacles.
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let sampled: Vec<Vector3<f64>> = (0..100_000)
        .map(|_| inside(&arm, &mut rng))
        .filter(|q| obstacles.clear(&arm.joint_points(q)))
        .map(|q| arm.tool_pose(&q).translation.vector)
        .collect();
    // Up to the map's resolution (a cell's diagonal) and the azimuth step on the ring.
    let slack = 1.5 * spec.resolution_m + 0.6 * planning::workspace::AZIMUTH_STEP_DEG.to_radians();
    for target in [
        Vector3::new(0.10, 0.0, 0.05),
        Vector3::new(0.8, 0.1, 0.1),
        Vector3::new(-0.3, -0.3, 0.0),
        Vector3::new(0.0, 0.0, 0.6),
    ] {
        assert!(reachable(&arm, obstacles, &target, Orientation::Any).is_none());
        let n =
            planning::workspace::nearest_reachable(&arm, &map, &target, Orientation::Any).unwrap();
        let w = reachable(&arm, obstacles, &n.point_m, Orientation::Any);
        assert!(w.is_some(), "{target:?}: {:?} is not reached", n.point_m);
        let tool = arm.tool_pose(&n.configuration).translation.vector;
        assert!((tool - n.point_m).norm() < 1e-9, "{target:?}");
        assert!(((n.point_m - target).norm() - n.distance_m).abs() < 1e-12);
        let brute = sampled
            .iter()
            .map(|p| (p - target).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            n.distance_m <= brute + slack,
            "{target:?}: {:.4} m, a sampled point at {brute:.4} m",
            n.distance_m
        );
    }
    // With an approach, the point is reached with it.
    let down = Unit::new_normalize(-Vector3::z());
    let target = Vector3::new(0.8, 0.1, 0.1);
    let n =
        planning::workspace::nearest_reachable(&arm, &map, &target, Orientation::Approach(down))
            .unwrap();
    let (tool, approach) = arm.tool_point_and_approach(&n.configuration);
    assert!((tool - n.point_m).norm() < 1e-9 && approach.angle(&down) < 1e-9);
}
