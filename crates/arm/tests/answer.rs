//! The answers of `fk --json` and `ik --json`: what FK and IK give, the limits judged, the
//! branches shown with their best ticks, and the status said in words.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::{Arm, IkStatus, Joint, Reach};
use nalgebra::{Unit, Vector3};

#[test]
fn the_fk_answer_is_fk_with_each_joint_judged_against_its_limits() {
    let arm = Arm::nominal();
    let mut q = arm.home_angles();
    let (lo, _) = arm.limits(Joint::Elbow);
    q[Joint::Elbow.index()] = lo - 0.1;
    let ticks = arm.nearest_ticks(&q);
    let a = arm.fk_answer(&q, &ticks);
    let tool = arm.tool_pose(&q);
    let p = tool.translation.vector;
    assert_eq!(a.tool_point_m, [p.x, p.y, p.z]);
    assert_eq!(a.frames.last().map(|f| f.origin_m), Some([p.x, p.y, p.z]));
    assert_eq!(a.frames.len(), 5);
    for j in &a.joints {
        assert_eq!(j.tick, ticks[j.joint.index()]);
        if j.joint == Joint::Elbow {
            assert!((j.outside_limits_rad - 0.1).abs() < 1e-12);
        } else {
            assert_eq!(j.outside_limits_rad, 0.0, "{}", j.joint);
        }
    }
    // The rotation rows: its columns are the frame's axes.
    let z = tool.rotation * Vector3::z();
    let r = a.frames[4].rotation;
    assert!((Vector3::new(r[0][2], r[1][2], r[2][2]) - z).norm() < 1e-15);
    // The keys in order; the fingers are not among them.
    let text = serde_json::to_string(&a).unwrap();
    assert!(
        text.starts_with("{\"arm\":\"") && text.contains("],\"frames\":[{\"name\":\"shoulder\"")
    );
    assert!(text.ends_with(&format!(
        "\"approach\":{}}}",
        serde_json::to_string(&a.approach).unwrap()
    )));
    assert!(!text.contains("fingers"));
}

#[test]
fn the_ik_answer_shows_the_valid_branches_or_all_with_their_ticks() {
    let arm = Arm::nominal();
    let target = Vector3::new(0.25, 0.05, 0.05);
    let sols = arm.ik_pitch(&target, 0.0);
    let valid = arm.ik_answer(&target, Some(0.0), None, &sols, false);
    let all = arm.ik_answer(&target, Some(0.0), None, &sols, true);
    assert_eq!(valid.status, IkStatus::Solved);
    assert!(!valid.branches.is_empty() && valid.branches.iter().all(|b| b.valid));
    assert_eq!(all.branches.len(), sols.len());
    for b in &all.branches {
        assert_eq!(b.quantized, arm.quantize_best(&b.solution.q));
    }
    let json = serde_json::to_value(&valid).unwrap();
    assert_eq!(json["pitch_rad"], 0.0);
    assert!(json.get("approach").is_none());
    assert_eq!(json["status"]["status"], "solved");
    // The solution's own keys sit beside `valid` and `quantized`.
    assert!(json["branches"][0]["branch"].is_object() && json["branches"][0]["valid"] == true);
    // Along an approach, out of reach: no branch, and why.
    let up = Unit::new_normalize(Vector3::new(0.0, 0.0, 1.0));
    let far = Vector3::new(2.0, 0.0, 0.3);
    let sols = arm.ik_approach(&far, &up);
    let a = arm.ik_answer(&far, None, Some(&up), &sols, true);
    assert!(a.branches.is_empty());
    let IkStatus::OutOfReach {
        reach: Reach::TooFar { beyond_m },
    } = a.status
    else {
        panic!("{:?}", a.status);
    };
    assert_eq!(
        a.status.to_string(),
        format!(
            "out of reach: the wrist pitch joint would be {beyond_m:.4} m beyond the stretched arm"
        )
    );
    let json = serde_json::to_value(&a).unwrap();
    assert_eq!(json["approach"], serde_json::json!([0.0, 0.0, 1.0]));
    assert!(json.get("pitch_rad").is_none());
    assert_eq!(IkStatus::Solved.to_string(), "solved");
}

#[test]
fn the_description_holds_the_toml_and_each_joint_in_order() {
    let arm = Arm::nominal();
    let d = arm.description();
    assert_eq!(d.toml, arm.to_toml());
    assert_eq!(d.joints.len(), 5);
    let home = arm.home_angles();
    for (j, joint) in d.joints.iter().zip(Joint::ALL) {
        assert_eq!(j.joint, joint);
        let (lo, hi) = arm.limits(joint);
        assert_eq!(j.limits_rad, [lo, hi]);
        assert!(lo <= j.home_rad && j.home_rad <= hi);
        assert_eq!(j.home_rad, home[joint.index()]);
        assert_eq!(j.rad_per_tick, arm.joints[joint.index()].rad_per_tick());
    }
    let text = serde_json::to_string(&d).unwrap();
    assert!(
        text.starts_with("{\"name\":")
            && text.contains(",\"toml\":\"")
            && text.contains(",\"joints\":[{\"joint\":")
    );
}
