#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! A chain arm's weld: the wire tip at every commanded state of the seam within the
//! tolerance of the seam and the wire within the cone of the torch, recomputed here from
//! the chain's frames (the roll axis, out of the wrist); a cone narrower than the arm's
//! plane allows is refused with the angle needed; the tip travels no faster than asked.

use arm::chain::ChainArm;
use nalgebra::Vector3;
use planning::chain_weld::{ChainWeldError, plan_chain_weld};
use planning::weld::WeldJob;
use program::commanded_states;

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

fn job() -> WeldJob {
    let text = include_str!("../../../programs/so101-weld.toml");
    WeldJob::from_toml_str(text, "so101-weld.toml").unwrap()
}

/// The wire tip and direction from the frames: the tool point, and the last joint's axis
/// pointed away from the wrist (the roll axis, out of the jaws).
fn tip(arm: &ChainArm, t: &[u16; 6], stick_out: f64) -> (Vector3<f64>, Vector3<f64>) {
    let q: [f64; 5] = std::array::from_fn(|j| arm.joints[j].servo.angle(f64::from(t[j])));
    let f = arm.frames(&q);
    let axis = f.axes[4];
    // Out of the wrist: from the wrist_flex joint toward the tool point.
    let out = f.tool_point() - f.links[3].1;
    let a = if axis.dot(&out) >= 0.0 { axis } else { -axis };
    (f.tool_point() + a * stick_out, a)
}

#[test]
fn every_commanded_state_of_the_seam_keeps_the_tolerance_and_the_cone() {
    let arm = so101();
    let job = job();
    let plan = plan_chain_weld(&arm, &job, "so101-weld.toml").unwrap();
    assert!(plan.holds(&job));
    let k = &plan.program.keyframes;
    let start = k.iter().position(|f| f.label == "seam start").unwrap();
    let end = k.iter().position(|f| f.label == "seam end").unwrap();
    let (from, to) = (
        Vector3::new(0.22, -0.06, 0.02),
        Vector3::new(0.22, 0.06, 0.02),
    );
    let d = Vector3::new(0.3, 0.0, -1.0).normalize();
    let (mut worst_tip, mut worst_angle, mut states): (f64, f64, usize) = (0.0, 0.0, 0);
    for w in k[start..=end].windows(2) {
        for s in commanded_states(&w[0].ticks, &w[1].ticks) {
            let (p, a) = tip(&arm, &s, job.stick_out_m);
            worst_tip = worst_tip.max(program::distance_to_segment(&p, &from, &to));
            worst_angle = worst_angle.max(a.dot(&d).clamp(-1.0, 1.0).acos());
            states += 1;
        }
        // No faster than the job's travel speed along the seam (the keyframes' tips).
        let (pa, _) = tip(&arm, &w[0].ticks, job.stick_out_m);
        let (pb, _) = tip(&arm, &w[1].ticks, job.stick_out_m);
        let dt = w[1].time_s - w[0].time_s;
        let along = (pb - pa).dot(&(to - from).normalize()).abs();
        assert!(
            along / dt <= job.travel_speed_m_s * 1.05 + 1e-9,
            "{}",
            w[1].label
        );
    }
    assert_eq!(states, plan.seam_states.len());
    assert!(worst_tip <= job.tolerance_m, "{worst_tip}");
    assert!((worst_tip - plan.max_tip_error_m).abs() < 1e-9);
    assert!(worst_angle <= job.cone_rad, "{}", worst_angle.to_degrees());
    assert!((worst_angle - plan.max_wire_angle_rad).abs() < 1e-9);
    // The plane forces an angle away from the seam's middle, where the torch lies in it.
    assert!(plan.max_plane_angle_rad.to_degrees() > 3.0);
    let middle = plan
        .seam_states
        .iter()
        .min_by(|a, b| (a.0 - 0.06).abs().total_cmp(&(b.0 - 0.06).abs()))
        .unwrap();
    assert!(middle.2.to_degrees() < 0.5, "{}", middle.2.to_degrees());
    // The program is valid for the arm and passes the desk check.
    let csv = plan.program.checked_csv(&arm, "w.csv").unwrap();
    assert_eq!(
        program::Program::parse(&csv, "w.csv", &arm).unwrap(),
        plan.program
    );
    let desk = program::DeskCheck::measure(&plan.program, &arm).unwrap();
    assert!(desk.holds());
    assert_eq!(plan.desk.as_ref(), Some(&desk));
}

#[test]
fn a_cone_narrower_than_the_plane_allows_is_refused_with_the_angle_needed() {
    let arm = so101();
    let mut narrow = job();
    narrow.cone_rad = 2f64.to_radians();
    match plan_chain_weld(&arm, &narrow, "t") {
        Err(ChainWeldError::OutsideCone {
            needed_deg,
            cone_deg,
            s_mm,
        }) => {
            assert!(needed_deg > 2.0 && needed_deg < 8.0, "{needed_deg}");
            assert!((cone_deg - 2.0).abs() < 1e-9);
            assert_eq!(s_mm, 0.0, "the seam's start is farthest from the plane");
        }
        other => panic!("{other:?}"),
    }
    // A torch in the arm's plane needs no cone along a radial seam but for the ticks'
    // quantisation (a tick turns the wire by 0.088°): the plane forces nothing but the
    // URDF's rounding of π (3e-5 rad).
    let mut radial = job();
    radial.cone_rad = 0.5f64.to_radians();
    radial.seam = planning::weld::Seam::polyline(vec![
        Vector3::new(0.18, 0.0, 0.02),
        Vector3::new(0.26, 0.0, 0.02),
    ])
    .unwrap();
    let plan = plan_chain_weld(&arm, &radial, "t").unwrap();
    assert!(
        plan.max_plane_angle_rad < 1e-4,
        "{}",
        plan.max_plane_angle_rad
    );
    // Out of reach.
    let mut far = job();
    far.seam = planning::weld::Seam::polyline(vec![
        Vector3::new(0.6, 0.0, 0.02),
        Vector3::new(0.7, 0.0, 0.02),
    ])
    .unwrap();
    assert!(matches!(
        plan_chain_weld(&arm, &far, "t"),
        Err(ChainWeldError::Unreachable { .. })
    ));
}

/// No approach: the program goes from home to the seam's start and leaves from its end,
/// with no keyframe of zero length (the file stays valid).
#[test]
fn an_approach_of_nothing_leaves_no_empty_move() {
    let arm = so101();
    let mut job = job();
    job.approach_m = 0.0;
    let plan = plan_chain_weld(&arm, &job, "t").unwrap();
    assert!(plan.holds(&job));
    let labels: Vec<&str> = plan
        .program
        .keyframes
        .iter()
        .map(|k| k.label.as_str())
        .collect();
    assert!(
        !labels.contains(&"approach") && !labels.contains(&"retreat"),
        "{labels:?}"
    );
    assert_eq!(labels[1], "seam start");
    let csv = plan.program.checked_csv(&arm, "w.csv").unwrap();
    assert_eq!(
        program::Program::parse(&csv, "w.csv", &arm).unwrap(),
        plan.program
    );
}
