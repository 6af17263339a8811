#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! A chain arm's calibration plan: its poses and every state its program commands stay
//! above the desk, the program is valid for the arm, and measurements taken at its poses
//! determine the parameters.

use arm::chain::{CHAIN_JOINTS, ChainArm};
use calibration::chain::fit::{ChainFitOptions, fit_chain};
use calibration::chain::plan::{chain_program, chain_template, plan_chain};
use calibration::chain::{CHAIN_PARAMS, ChainGroups, arm_of};
use calibration::measurements::Measurements;
use calibration::plan::PlanOptions;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

const CLEARANCE_M: f64 = 0.03;

fn options(poses: usize) -> PlanOptions {
    PlanOptions {
        poses,
        candidates: 400,
        seed: 7,
        clearance_m: CLEARANCE_M,
        dwell_s: 2.0,
        ..PlanOptions::default()
    }
}

fn all_groups() -> ChainGroups {
    ChainGroups {
        geometry: true,
        frame: true,
    }
}

/// The lowest of the elbow, wrist, roll joint, tool point and the moving links' box
/// corners at `ticks` \[m\], from the chain's frames and each body's corners.
fn lowest_m(arm: &ChainArm, ticks: &[u16]) -> f64 {
    let t: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| ticks[j]);
    let q = arm.angles_from_ticks(&t);
    let f = arm.frames(&q);
    let jaw = arm.jaw_angle(f64::from(ticks[CHAIN_JOINTS]));
    let corners = arm
        .bodies()
        .iter()
        .zip(arm.body_boxes(&q, jaw))
        .enumerate()
        .filter(|&(i, _)| arm.body_moves_vertically(i))
        .flat_map(|(_, (b, (r, c)))| {
            let h = b.half_extents();
            (0..8).map(move |k| {
                let s = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
                (c + r * nalgebra::Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)).z
            })
        });
    f.links[2..]
        .iter()
        .map(|(_, o)| o.z)
        .chain([f.tool_point().z])
        .chain(corners)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn every_commanded_state_of_the_plans_program_is_above_the_desk() {
    let arm = so101();
    let plan = plan_chain(&arm, &options(12), all_groups()).unwrap();
    assert_eq!(plan.poses.len(), 12);
    assert!(plan.clear_candidates >= 12 && plan.clear_candidates <= 400);
    let p = chain_program(&arm, &plan, 2.0, CLEARANCE_M, "12 -o plan.csv");
    // The file is valid for the arm (ranges, speeds, times) and reads back.
    let csv = p.checked_csv(&arm, "plan.csv").unwrap();
    assert_eq!(program::Program::parse(&csv, "plan.csv", &arm).unwrap(), p);
    // Each pose is measured between two keyframes of its label, a dwell apart.
    for k in 0..12 {
        let label = calibration::plan::pose_label(k);
        let i = p.keyframe_index(&label).unwrap();
        assert_eq!(p.keyframes[i + 1].label, format!("{label} done"));
        assert_eq!(p.keyframes[i].ticks, p.keyframes[i + 1].ticks);
        assert!((p.keyframes[i + 1].time_s - p.keyframes[i].time_s - 2.0).abs() < 1e-9);
        let t: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| p.keyframes[i].ticks[j]);
        assert_eq!(t, plan.poses[k]);
    }
    // Every state the servos are sent, move by move.
    let mut states = 0;
    let mut lowest = f64::INFINITY;
    for w in p.keyframes.windows(2) {
        for s in program::commanded_states(&w[0].ticks, &w[1].ticks) {
            lowest = lowest.min(lowest_m(&arm, &s));
            states += 1;
        }
    }
    assert!(states > 1000, "{states}");
    assert!(lowest >= CLEARANCE_M, "{lowest}");
    // It starts and ends at home.
    let home: Vec<u16> = arm.joints.iter().map(|j| j.servo.home).collect();
    assert_eq!(&p.keyframes[0].ticks[..5], &home[..]);
    assert_eq!(&p.keyframes.last().unwrap().ticks[..5], &home[..]);
}

#[test]
fn measurements_at_the_planned_poses_determine_the_parameters() {
    let arm = so101();
    let plan = plan_chain(&arm, &options(30), all_groups()).unwrap();
    // The arm as built, measured from a frame of the user's.
    let mut theta = [0.0; CHAIN_PARAMS];
    theta[..5].copy_from_slice(&[0.02, -0.03, 0.01, 0.04, -0.02]);
    theta[5..8].copy_from_slice(&[1e-3, -1e-3, 2e-3]);
    let signs = arm.joints.each_ref().map(|j| j.servo.sign);
    let truth = arm_of(&arm, &signs, &theta).unwrap();
    let frame = Isometry3::from_parts(
        Translation3::new(0.2, 0.1, -0.01),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
    );
    // Fill the template as the user would: x,y,z of each pose (a deterministic ±0.1 mm).
    let template = chain_template(&arm, &plan, "30 -o plan.csv");
    let mut filled = String::new();
    let mut k = 0u32;
    for line in template.lines() {
        if line.starts_with("measure") {
            let cells: Vec<&str> = line.split(',').collect();
            let t: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| cells[j + 1].parse().unwrap());
            let p = truth
                .tool_point_and_approach(&truth.angles_from_ticks(&t))
                .0;
            let m = frame.inverse() * Point3::from(p);
            let n = k;
            let e = |i: u32| 1e-4 * (f64::from((n * 7 + i * 3) % 11) / 5.0 - 1.0);
            k += 1;
            let stem = &cells[..=CHAIN_JOINTS].join(",");
            filled += &format!(
                "{stem},{:?},{:?},{:?}\n",
                m.x + e(0),
                m.y + e(1),
                m.z + e(2)
            );
        } else {
            filled += line;
            filled.push('\n');
        }
    }
    let names: [&str; CHAIN_JOINTS] = std::array::from_fn(|j| arm.joints[j].name.as_str());
    let data = Measurements::<u16>::parse_columns(&filled, "filled.csv", &names).unwrap();
    assert_eq!(data.poses.len(), 30);
    let opts = ChainFitOptions {
        groups: all_groups(),
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&arm, &data, &opts).unwrap();
    // Only the pan zero (the frame turns for it) is held.
    let held: Vec<String> = fit
        .undetermined
        .iter()
        .map(|u| u.held.to_string())
        .collect();
    assert_eq!(held, vec!["shoulder_pan.zero".to_string()]);
    for &(k, se) in &fit.standard_errors {
        let limit = if k < 5 { 0.2f64.to_radians() } else { 0.5e-3 };
        assert!(se < limit, "θ[{k}]: s.e. {se}");
        if (1..8).contains(&k) {
            assert!((fit.solved.theta[k] - theta[k]).abs() < 4.0 * se, "θ[{k}]");
        }
    }
    assert!(fit.rms_m < 1e-4, "{}", fit.rms_m);
}

#[test]
fn too_few_clear_candidates_are_refused_with_the_counts() {
    let arm = so101();
    let mut o = options(5);
    // Nothing of the arm reaches 0.6 m above the desk.
    o.clearance_m = 0.6;
    let e = plan_chain(&arm, &o, all_groups()).unwrap_err().to_string();
    assert!(e.contains("0 of 400"), "{e}");
}
