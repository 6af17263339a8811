//! The position-only reach decision (`reach_point`) against configurations that reach by
//! construction and against an independent 5-D solver near the boundary.
//!
//! What broke: `reach --point` answered from the map's 500 sampled approach directions,
//! and refused points that a configuration inside every limit reaches, such as the tool
//! point of (60.14°, −58.02°, −4.64°, −38.01°, 6.56°).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::{Arm, JOINT_COUNT, JointAngles};
use nalgebra::{Matrix3, Vector3};
use planning::workspace::{Base, Clearance, Obstacles, REACH_TOLERANCE, reach_point};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn plane() -> Obstacles {
    Obstacles {
        mounting_plane: true,
        boxes: Vec::new(),
    }
}

/// A witness must reach the point, inside every limit, above the plane.
fn assert_witness(arm: &Arm, q: &JointAngles, p: &Vector3<f64>) {
    let reached = arm.tool_pose(q).translation.vector;
    assert!(
        (reached - *p).norm() < 1e-9,
        "witness {q:?} misses {p:?} by {}",
        (reached - *p).norm()
    );
    assert!(arm.within_limits(q, 2.0 * REACH_TOLERANCE), "{q:?}");
    assert!(
        arm.joint_points(q).iter().all(|x| x.z >= -REACH_TOLERANCE),
        "{q:?} goes below the plane"
    );
}

#[test]
fn the_configuration_the_map_refused_is_found() {
    let arm = Arm::nominal();
    let q = [60.14f64, -58.02, -4.64, -38.01, 6.56].map(f64::to_radians);
    assert!(arm.within_limits(&q, 0.0));
    let p = arm.tool_pose(&q).translation.vector;
    let found = reach_point(&arm, &plane(), &p, Base::Limited, Clearance::Here);
    assert_witness(&arm, &found.witness.unwrap(), &p);
}

/// A random configuration inside the limits, each joint `inset` \[rad\] inside one of its
/// limits with probability `at_limit`, links above the plane.
fn random_config(arm: &Arm, rng: &mut StdRng, at_limit: f64, inset: f64) -> JointAngles {
    loop {
        let mut q = [0.0; JOINT_COUNT];
        for (i, &(lo, hi)) in arm.all_limits().iter().enumerate() {
            q[i] = if rng.random_bool(at_limit) {
                if rng.random_bool(0.5) {
                    lo + inset
                } else {
                    hi - inset
                }
            } else {
                rng.random_range(lo..=hi)
            };
        }
        if arm.joint_points(&q).iter().all(|x| x.z >= 0.0) {
            return q;
        }
    }
}

#[test]
fn every_point_a_configuration_reaches_is_reachable() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(20_261_217);
    let mut missed = 0;
    for k in 0..3000 {
        // A third anywhere inside, two thirds with joints 1e-5 rad inside their limits:
        // a few micrometres inside the boundary (a point on it may go either way).
        let q = random_config(&arm, &mut rng, if k % 3 == 0 { 0.0 } else { 0.4 }, 1e-5);
        let p = arm.tool_pose(&q).translation.vector;
        let found = reach_point(&arm, &plane(), &p, Base::Limited, Clearance::Here);
        match found.witness {
            Some(w) => assert_witness(&arm, &w, &p),
            None => {
                missed += 1;
                eprintln!("{q:?} reaches {p:?}: violation {}", found.least_violation);
            }
        }
    }
    assert_eq!(missed, 0);
}

/// The independent check: damped least squares on all five joints, projected onto the
/// limit box, from several starts; the configuration it ends at, if it reaches the point
/// to 1e-9 m, inside the limits and above the plane.
fn independent(arm: &Arm, p: &Vector3<f64>, starts: &[JointAngles]) -> Option<JointAngles> {
    let limits = arm.all_limits();
    for start in starts {
        let mut q = *start;
        for _ in 0..300 {
            let e = p - arm.tool_pose(&q).translation.vector;
            if e.norm() < 1e-12 {
                break;
            }
            let j = arm.jacobian(&q).position;
            let jjt = j * j.transpose() + Matrix3::identity() * 1e-8;
            let Some(inv) = jjt.try_inverse() else { break };
            let dq = j.transpose() * inv * e;
            for i in 0..JOINT_COUNT {
                q[i] = (q[i] + dq[i]).clamp(limits[i].0, limits[i].1);
            }
        }
        let reached = arm.tool_pose(&q).translation.vector;
        if (reached - p).norm() < 1e-9 && arm.joint_points(&q).iter().all(|x| x.z >= 0.0) {
            return Some(q);
        }
    }
    None
}

/// The boundary along the ray `p0 + t·dir` as `reach_point` sees it: the last `t` \[m\]
/// reachable before the first unreachable one (stepping 5 cm, then bisecting to 1e-8 m),
/// and the witness there.
fn boundary_along(arm: &Arm, p0: &Vector3<f64>, dir: &Vector3<f64>) -> Option<(f64, JointAngles)> {
    let at = |t: f64| {
        reach_point(
            arm,
            &plane(),
            &(p0 + dir * t),
            Base::Limited,
            Clearance::Here,
        )
    };
    let mut inside = (0.0, at(0.0).witness?);
    let mut t = 0.05;
    let outside = loop {
        if t > 1.0 {
            return None;
        }
        match at(t).witness {
            Some(w) => inside = (t, w),
            None => break t,
        }
        t += 0.05;
    };
    let mut out = outside;
    while out - inside.0 > 1e-8 {
        let mid = 0.5 * (inside.0 + out);
        match at(mid).witness {
            Some(w) => inside = (mid, w),
            None => out = mid,
        }
    }
    Some(inside)
}

#[test]
fn just_beyond_the_boundary_the_independent_solver_reaches_nothing() {
    // Rays from reachable points out through the boundary `reach_point` finds: a point
    // 1 µm to 1 mm beyond it must be out of reach for an independent 5-D solver started
    // from the configuration at the boundary and from random ones; a point that solver
    // reached would be one `reach_point` refused.
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(17);
    let (mut rays, mut refused) = (0, 0);
    while rays < 30 {
        let q0 = random_config(&arm, &mut rng, 0.3, 0.0);
        let p0 = arm.tool_pose(&q0).translation.vector;
        let dir = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let Some((t, at_boundary)) = boundary_along(&arm, &p0, &dir) else {
            continue;
        };
        rays += 1;
        for beyond in [1e-6, 1e-5, 1e-4, 1e-3] {
            let p = p0 + dir * (t + beyond);
            let mut starts = vec![at_boundary];
            starts.extend((0..8).map(|_| random_config(&arm, &mut rng, 0.0, 0.0)));
            if let Some(q) = independent(&arm, &p, &starts) {
                refused += 1;
                eprintln!("{beyond} m beyond the boundary at {p:?}: reached at {q:?}");
            }
        }
    }
    assert_eq!(refused, 0, "points refused that a configuration reaches");
}

#[test]
fn a_free_base_turns_to_any_azimuth() {
    // A cell of the map stands for its whole ring: with the base free, a point straight
    // behind the base is reached by turning it.
    let arm = Arm::nominal();
    let q = [0.0, -0.6, -1.0, 0.0, -0.5];
    let p = arm.tool_pose(&q).translation.vector;
    let behind = Vector3::new(-p.x, -p.y, p.z);
    let free = reach_point(&arm, &plane(), &behind, Base::Free, Clearance::Here);
    let w = free.witness.unwrap();
    let reached = arm.tool_pose(&w).translation.vector;
    assert!((reached - behind).norm() < 1e-9);
    let limits = arm.all_limits();
    assert!((1..JOINT_COUNT).all(|i| w[i] >= limits[i].0 - 1e-9 && w[i] <= limits[i].1 + 1e-9));
}
