#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! A chain arm's limit what-if: monotone by construction (checked cell by cell for bounds
//! widened and narrowed), a lost cell confirmed by the IK at every sampled pitch, and
//! every `--set` refused that cannot be applied.

use arm::chain::{ApproachTarget, ChainArm};
use nalgebra::Vector3;
use planning::chain_limits::{CellChange, ChainBound, parse_set, what_if, with_limits};
use planning::chain_workspace::ChainMapSpec;

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

fn spec() -> ChainMapSpec {
    ChainMapSpec {
        resolution_m: 0.02,
        pitch_step_rad: 10f64.to_radians(),
        heights_m: vec![0.02, 0.06],
        mounting_plane: true,
    }
}

#[test]
fn a_narrowed_bound_never_gains_and_a_widened_one_never_loses() {
    let arm = so101();
    for (joint, bound, delta) in [
        ("wrist_flex", "max", -300i32),
        ("wrist_flex", "max", -40),
        ("shoulder_lift", "min", 200),
        ("elbow_flex", "max", -500),
        ("shoulder_pan", "min", 600),
    ] {
        let servo = &arm.joints[arm.joints.iter().position(|j| j.name == joint).unwrap()].servo;
        let from = if bound == "min" { servo.min } else { servo.max };
        let narrowed = i32::from(from) + delta;
        let set = parse_set(&arm, &format!("{joint}.{bound}={narrowed}"), false).unwrap();
        let w = what_if(&arm, vec![set], &spec(), &|| {}).unwrap();
        let label = format!("{joint}.{bound} {delta:+}");
        assert_eq!(w.side_gained + w.side_more, 0, "{label}");
        assert!(w.tops.iter().all(|t| t.gained == 0), "{label}");
        assert!(w.side_pitches[1] <= w.side_pitches[0], "{label}");
        // The side view is at zero pan: a pan bound shows in the top views only.
        let top_lost: usize = w.tops.iter().map(|t| t.lost).sum();
        if joint == "shoulder_pan" {
            assert_eq!(w.side_lost + w.side_fewer, 0, "{label}");
            assert!(top_lost > 0, "{label} changes the desk");
        } else {
            assert!(w.side_lost + w.side_fewer > 0, "{label} changes something");
        }
        // The same change the other way: from the narrowed arm back to the description.
        let narrowed_arm = with_limits(&arm, &w.sets).unwrap();
        let back = parse_set(&narrowed_arm, &format!("{joint}.{bound}={from}"), false).unwrap();
        let v = what_if(&narrowed_arm, vec![back], &spec(), &|| {}).unwrap();
        assert_eq!(v.side_lost + v.side_fewer, 0, "{label} widened");
        assert!(v.tops.iter().all(|t| t.lost == 0), "{label} widened");
        // Cell for cell the mirror image of the narrowing.
        for (a, b) in w.side.iter().zip(&v.side) {
            let mirror = a.map(|c| match c {
                CellChange::Lost => CellChange::Gained,
                CellChange::Fewer => CellChange::More,
                other => other,
            });
            assert_eq!(*b, mirror, "{label}");
        }
    }
}

#[test]
fn nested_narrowings_lose_nested_cells() {
    let arm = so101();
    let max = arm.joints[3].servo.max;
    let reached = |delta: u16| {
        let set = parse_set(&arm, &format!("wrist_flex.max={}", max - delta), false).unwrap();
        let w = what_if(&arm, vec![set], &spec(), &|| {}).unwrap();
        w.after
            .side
            .cells
            .iter()
            .map(|c| c.map_or(0, |c| c.pitches))
            .collect::<Vec<u32>>()
    };
    let (a, b, c) = (reached(0), reached(100), reached(400));
    for i in 0..a.len() {
        assert!(
            a[i] >= b[i] && b[i] >= c[i],
            "cell {i}: {} {} {}",
            a[i],
            b[i],
            c[i]
        );
    }
}

#[test]
fn a_lost_cell_is_reached_before_and_not_after_at_every_sampled_pitch() {
    let arm = so101();
    let set = parse_set(&arm, "wrist_flex.max=2600", false).unwrap();
    let w = what_if(&arm, vec![set], &spec(), &|| {}).unwrap();
    let after_arm = with_limits(&arm, &w.sets).unwrap();
    let g = &w.before.side;
    let [px, py] = arm.structure().pan_point_m();
    let forward = arm.structure().forward_at_zero();
    let step = spec().pitch_step_rad;
    let above = |a: &ChainArm, q: &[f64; 5]| {
        let f = a.frames(q);
        f.joint_points().iter().all(|p| p.z >= 0.0) && f.tool_point().z >= 0.0
    };
    let mut lost = 0;
    for (i, c) in w.side.iter().enumerate() {
        if *c != Some(CellChange::Lost) {
            continue;
        }
        lost += 1;
        let (r, z) = g.center(i);
        let p = Vector3::new(px, py, 0.0) + forward * r + Vector3::z() * z;
        let any = |a: &ChainArm| {
            (0..36).any(|k| {
                let phi = -std::f64::consts::PI + f64::from(k) * step;
                a.ik(
                    &p,
                    ApproachTarget::Pitch(phi - std::f64::consts::FRAC_PI_2),
                    0.0,
                )
                .valid()
                .any(|s| above(a, &s.q))
            })
        };
        assert!(any(&arm), "cell {i} was reached");
        assert!(!any(&after_arm), "cell {i} is lost");
    }
    assert!(lost > 0);
}

#[test]
fn a_set_is_parsed_in_ticks_or_degrees_rounded_inward_and_refused_when_it_cannot_be() {
    let arm = so101();
    let s = parse_set(&arm, "elbow_flex.max=3000", false).unwrap();
    assert_eq!((s.index, s.bound, s.to_tick), (2, ChainBound::Max, 3000));
    assert_eq!(s.from_tick, arm.joints[2].servo.max);
    // In degrees the tick's angle lies inside the bound asked for.
    for (text, bound) in [
        ("wrist_flex.max=80.05", ChainBound::Max),
        ("wrist_flex.min=-80.05", ChainBound::Min),
    ] {
        let s = parse_set(&arm, text, true).unwrap();
        let asked: f64 = text
            .split('=')
            .nth(1)
            .unwrap()
            .parse::<f64>()
            .unwrap()
            .to_radians();
        match bound {
            ChainBound::Max => {
                assert!(s.to_rad <= asked && s.to_rad > asked - arm.joints[3].servo.rad_per_tick())
            }
            ChainBound::Min => {
                assert!(s.to_rad >= asked && s.to_rad < asked + arm.joints[3].servo.rad_per_tick())
            }
        }
    }
    for (text, deg, has) in [
        ("elbow.max=3000", false, "the joints are shoulder_pan"),
        ("elbow_flex.top=3000", false, "not min or max"),
        ("elbow_flex.max", false, "expected JOINT.min=VALUE"),
        ("elbow_flex.max=4096", false, "outside 0..4095"),
        ("elbow_flex.max=-1", false, "outside 0..4095"),
        ("elbow_flex.max=3000.5", false, "not a whole tick"),
        ("elbow_flex.max=NaN", true, "not a joint bound"),
        ("elbow_flex.max=1e308", true, "not a joint bound"),
        ("elbow_flex.max=300", true, "outside 0..4095"),
    ] {
        let e = parse_set(&arm, text, deg).unwrap_err().to_string();
        assert!(e.contains(has), "{text}: {e}");
    }
    let empty = parse_set(&arm, "elbow_flex.max=900", false).unwrap();
    let e = with_limits(&arm, &[empty]).unwrap_err().to_string();
    assert!(
        e.contains("range would be empty") || e.contains("home tick"),
        "{e}"
    );
    let no_home = parse_set(&arm, "elbow_flex.max=2000", false).unwrap();
    let e = with_limits(&arm, &[no_home]).unwrap_err().to_string();
    assert!(e.contains("leave out the servo's home tick 2048"), "{e}");
}
