#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! A chain arm's reach answers against brute force: the tool points of random
//! configurations inside the limits and above the desk are reached, every witness is
//! confirmed by FK, and the points that are not reached say why.

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainArm};
use nalgebra::{Unit, Vector3};
use planning::chain_reach::{ChainOrientation, chain_reach};
use rand::{Rng, SeedableRng};

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

fn above(arm: &ChainArm, q: &[f64; CHAIN_JOINTS]) -> bool {
    let f = arm.frames(q);
    f.joint_points().iter().all(|p| p.z >= 0.0) && f.tool_point().z >= 0.0
}

/// The witness is inside the limits, above the desk, and FK puts the tool point there.
fn confirmed(arm: &ChainArm, p: &Vector3<f64>, r: &planning::chain_reach::ChainReach) {
    let w = r.witness.as_ref().unwrap();
    assert!(arm.within_limits(&w.q_rad, 0.0), "{w:?}");
    assert!(above(arm, &w.q_rad));
    let (at, _) = arm.tool_point_and_approach(&w.q_rad);
    assert!((at - p).norm() < 1e-9);
    assert_eq!(w.ticks, arm.nearest_ticks(&w.q_rad));
    let (at_ticks, _) = arm.tool_point_and_approach(&arm.angles_from_ticks(&w.ticks));
    assert!(((at_ticks - p).norm() - w.tick_error_m).abs() < 1e-12);
    assert!(w.tick_error_m <= 1.01 * arm.tick_error_bound_m(&w.q_rad) + 1e-9);
}

#[test]
fn the_tool_points_of_random_configurations_are_reached() {
    let arm = so101();
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let (mut tried, mut reached) = (0, 0);
    while tried < 300 {
        let q: [f64; CHAIN_JOINTS] = std::array::from_fn(|j| {
            let (lo, hi) = arm.limits()[j];
            rng.random_range(lo..hi)
        });
        if !above(&arm, &q) {
            continue;
        }
        tried += 1;
        let (p, _) = arm.tool_point_and_approach(&q);
        let r = chain_reach(&arm, &p, ChainOrientation::Any, true);
        if r.reachable() {
            reached += 1;
            confirmed(&arm, &p, &r);
        }
    }
    // The pitch grid (a quarter degree) misses only points at the edge of their pitches.
    assert!(reached >= 297, "{reached} of {tried}");
}

#[test]
fn gripper_down_points_of_the_ik_are_reached_down_and_others_say_why() {
    let arm = so101();
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    let mut down = 0;
    for _ in 0..400 {
        let p = Vector3::new(
            rng.random_range(-0.1..0.35),
            rng.random_range(-0.3..0.3),
            rng.random_range(0.0..0.15),
        );
        // Brute force over the roll, every 5°.
        let truth = (0..72).any(|k| {
            let roll = f64::from(k) * 5f64.to_radians() - std::f64::consts::PI;
            let sols = arm.ik(
                &p,
                ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                roll,
            );
            sols.valid().any(|s| above(&arm, &s.q))
        });
        let r = chain_reach(&arm, &p, ChainOrientation::GripperDown, true);
        if r.reachable() {
            down += 1;
            confirmed(&arm, &p, &r);
            let w = r.witness.as_ref().unwrap();
            let (_, a) = arm.tool_point_and_approach(&w.q_rad);
            // Down to the exact chain's few microradians (the URDF rounds π/2).
            assert!((a + Vector3::z()).norm() < 2e-5, "points down: {a:?}");
        } else {
            // What a 5° roll sweep finds, the 15° sweep finds too, or the point is
            // within a roll step of the edge.
            assert!(r.why_not.is_some());
            if truth {
                let near_edge = (0..360).filter(|k| {
                    let roll = f64::from(*k) * std::f64::consts::PI / 180.0 - std::f64::consts::PI;
                    arm.ik(
                        &p,
                        ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                        roll,
                    )
                    .valid()
                    .any(|s| above(&arm, &s.q))
                });
                assert!(
                    near_edge.count() < 15,
                    "{p:?} is reached over a wide roll range"
                );
            }
        }
    }
    assert!(down > 50, "{down}");
}

#[test]
fn what_is_not_reached_says_why() {
    let arm = so101();
    let far = chain_reach(
        &arm,
        &Vector3::new(1.0, 0.0, 0.2),
        ChainOrientation::Any,
        true,
    );
    assert_eq!(far.why_not.as_deref(), Some("out of the arm's reach"));
    let across = chain_reach(
        &arm,
        &Vector3::new(0.2, 0.05, 0.05),
        ChainOrientation::Approach(Unit::new_normalize(Vector3::y())),
        true,
    );
    assert!(
        across
            .why_not
            .as_deref()
            .unwrap()
            .contains("out of the arm's vertical plane"),
        "{across:?}"
    );
    let under = chain_reach(
        &arm,
        &Vector3::new(0.15, 0.0, -0.03),
        ChainOrientation::Any,
        true,
    );
    assert!(
        under.why_not.as_deref().unwrap().contains("below the desk"),
        "{under:?}"
    );
    // Without the desk the same point is reached.
    assert!(
        chain_reach(
            &arm,
            &Vector3::new(0.15, 0.0, -0.03),
            ChainOrientation::Any,
            false
        )
        .reachable()
    );
    // Above 95 mm the gripper cannot point down (wrist_flex stops at ±95°).
    let high = chain_reach(
        &arm,
        &Vector3::new(0.2, 0.0, 0.15),
        ChainOrientation::GripperDown,
        true,
    );
    assert!(
        high.why_not.as_deref().unwrap().contains("joint limit"),
        "{high:?}"
    );
}
