//! The exact tick search: its result equals brute force over the declared box, its
//! numbers are what FK of the ticks gives, and it never loses to the 3⁵ quantisation.
#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use arm::ticks::{DirectionTerm, TickBox, TickObjective, ToolAxis};
use arm::{Arm, JOINT_COUNT};
use common::{angle_between, random_q_within, rng};
use nalgebra::Vector3;

/// A welding objective at the wire tip of `q`: wire along x_T of `q`, inside `cone`.
fn weld_objective(arm: &Arm, q: &[f64; JOINT_COUNT], stick: f64, cone: f64) -> TickObjective {
    let pose = arm.tool_pose(q);
    let wire = pose.rotation * Vector3::x();
    TickObjective {
        target: pose.translation.vector + wire * stick,
        stick_out_m: stick,
        line: None,
        direction: DirectionTerm {
            axis: ToolAxis::X,
            reference: wire,
            weight_m_per_rad: 0.01,
            limit_rad: if cone > 0.0 { cone } else { f64::INFINITY },
        },
    }
}

/// Brute force: every member of the box evaluated; the best `keep` costs.
fn brute(arm: &Arm, o: &TickObjective, b: &TickBox, keep: usize) -> Vec<f64> {
    let mut costs: Vec<f64> = arm
        .tick_box_members(o, b)
        .iter()
        .filter_map(|t| arm.tick_candidate(o, t))
        .map(|c| c.cost)
        .collect();
    costs.sort_by(f64::total_cmp);
    costs.truncate(keep);
    costs
}

#[test]
fn search_equals_brute_force_over_the_box() {
    let arm = Arm::nominal();
    let mut rng = rng(0x71c5);
    let mut pruned = 0;
    for case in 0..60 {
        let q = random_q_within(&arm, &mut rng);
        let (stick, cone, w) = match case % 3 {
            0 => (0.03, 5f64.to_radians(), [4, 4]),
            1 => (0.03, 0.0, [2, 2]),
            _ => (0.0, 0.0, [1, 3]),
        };
        let o = weld_objective(&arm, &q, stick, cone);
        let b = TickBox {
            centre: q,
            wrist_half_width: w,
        };
        for keep in [1, 5] {
            let s = arm.search_ticks(&o, &b, keep);
            let costs: Vec<f64> = s.best.iter().map(|c| c.cost).collect();
            assert_eq!(
                costs,
                brute(&arm, &o, &b, keep),
                "case {case} keep {keep} q {q:?}"
            );
            pruned += s.members - s.evaluated;
            // Distinct, inside the limits, and honest: FK of the ticks gives the numbers.
            for (i, c) in s.best.iter().enumerate() {
                assert!(s.best[..i].iter().all(|d| d.ticks != c.ticks));
                for j in 0..JOINT_COUNT {
                    assert!(arm.joints[j].servo.contains(c.ticks[j]));
                }
                let p = arm.tool_pose(&arm.angles_from_ticks(&c.ticks));
                let x = p.rotation * Vector3::x();
                let tip = p.translation.vector + x * stick;
                assert!(((tip - o.target).norm() - c.tip_error_m).abs() < 1e-15);
                assert!(
                    (angle_between(&x, &o.direction.reference) - c.direction_error_rad).abs()
                        < 1e-12
                );
                assert!(c.direction_error_rad <= o.direction.limit_rad);
            }
        }
    }
    assert!(
        pruned > 0,
        "the bound never excluded a member: the test does not exercise it"
    );
}

#[test]
fn search_never_loses_to_the_3x5_quantisation() {
    let arm = Arm::nominal();
    let mut rng = rng(0xbe57);
    let mut better = 0;
    for _ in 0..200 {
        let q = random_q_within(&arm, &mut rng);
        let (p, z) = arm.tool_point_and_approach(&q);
        let o = TickObjective::tool_point(p, z);
        let s = arm.search_ticks(
            &o,
            &TickBox {
                centre: q,
                wrist_half_width: [1, 1],
            },
            1,
        );
        let old = arm.quantize_best(&q);
        let new = s.best[0].tip_error_m;
        assert!(
            new <= old.tool_point_error_m + 1e-15,
            "{new} vs {}",
            old.tool_point_error_m
        );
        if new < old.tool_point_error_m - 1e-6 {
            better += 1;
        }
    }
    // 50 of the 200 on this seed: the wider box often finds a closer tick vector.
    assert!(
        better >= 40,
        "the wider box should often do better; {better} of 200"
    );
}

#[test]
fn tip_and_wire_is_the_tool_pose_s_x_axis() {
    let arm = Arm::nominal();
    let mut rng = rng(0x7157);
    for _ in 0..100 {
        let q = random_q_within(&arm, &mut rng);
        let p = arm.tool_pose(&q);
        let x = p.rotation * Vector3::x();
        let (tip, wire) = arm.tip_and_wire(&q, 0.03);
        assert!((wire - x).norm() < 1e-12);
        assert!((tip - (p.translation.vector + x * 0.03)).norm() < 1e-12);
    }
}
