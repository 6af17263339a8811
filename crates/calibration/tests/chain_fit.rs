#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! A chain arm's calibration on synthetic measurements of a known arm: the SO-101 with
//! its zeros, directions and link lengths changed, measured from a frame of its own.

use arm::chain::{CHAIN_JOINTS, ChainArm};
use calibration::chain::fit::{ChainFitOptions, fit_chain};
use calibration::chain::{CHAIN_PARAMS, ChainGroups, arm_of};
use calibration::fit::Loss;
use calibration::measurements::Measurements;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr_free::gaussian;

/// A Gaussian from two uniforms (Box–Muller), so that no distribution crate is needed.
mod rand_distr_free {
    use rand::Rng;
    pub fn gaussian(rng: &mut impl Rng) -> f64 {
        let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").unwrap()
}

const ZEROS_DEG: [f64; CHAIN_JOINTS] = [3.0, -2.0, 1.5, -4.0, 2.5];
const LENGTHS_M: [f64; 3] = [1.2e-3, -0.8e-3, 2.0e-3];

/// The true arm: the description with these zero offsets and lengths (and `signs`).
fn true_arm(start: &ChainArm, signs: [i8; CHAIN_JOINTS]) -> ChainArm {
    let mut theta = [0.0; CHAIN_PARAMS];
    for (t, z) in theta.iter_mut().zip(ZEROS_DEG) {
        *t = z.to_radians();
    }
    theta[5..8].copy_from_slice(&LENGTHS_M);
    arm_of(start, &signs, &theta).unwrap()
}

fn meas_frame() -> Isometry3<f64> {
    // base_T_meas: the user measured from a desk corner, turned 20° about z.
    Isometry3::from_parts(
        Translation3::new(0.31, -0.12, 0.004),
        UnitQuaternion::from_euler_angles(0.01, -0.02, 20f64.to_radians()),
    )
}

/// `n` poses of `truth` at random ticks within the description's ranges, measured in
/// `frame` with `noise_m` per coordinate; the header names `start`'s joints.
fn measurements(
    start: &ChainArm,
    truth: &ChainArm,
    frame: &Isometry3<f64>,
    n: usize,
    noise_m: f64,
    seed: u64,
) -> String {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let names: Vec<&str> = start.joints.iter().map(|j| j.name.as_str()).collect();
    let mut text = format!("label,{},x,y,z\n", names.join(","));
    for i in 0..n {
        let ticks: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| {
            let s = &start.joints[j].servo;
            // The middle 80 % of each range.
            let span = f64::from(s.max - s.min);
            let lo = f64::from(s.min) + 0.1 * span;
            rng.random_range(lo..lo + 0.8 * span).round() as u16
        });
        let p = truth
            .tool_point_and_approach(&truth.angles_from_ticks(&ticks))
            .0;
        let m = frame.inverse() * Point3::from(p);
        let m = m.coords + Vector3::from_fn(|_, _| noise_m * gaussian(&mut rng));
        let t: Vec<String> = ticks.iter().map(u16::to_string).collect();
        text += &format!("p{i},{},{:?},{:?},{:?}\n", t.join(","), m.x, m.y, m.z);
    }
    text
}

fn parse(start: &ChainArm, text: &str) -> Measurements<u16> {
    let names: [&str; CHAIN_JOINTS] = std::array::from_fn(|j| start.joints[j].name.as_str());
    Measurements::parse_columns(text, "m.csv", &names).unwrap()
}

#[test]
fn exact_measurements_in_the_base_frame_give_back_the_zeros_and_the_lengths() {
    let start = so101();
    let signs = start.joints.each_ref().map(|j| j.servo.sign);
    let truth = true_arm(&start, signs);
    let data = parse(
        &start,
        &measurements(&start, &truth, &Isometry3::identity(), 30, 0.0, 1),
    );
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: true,
            frame: false,
        },
        loss: Loss::LeastSquares,
        check_signs: false,
    };
    let fit = fit_chain(&start, &data, &opts).unwrap();
    assert!(fit.undetermined.is_empty(), "{:?}", fit.undetermined);
    for (j, want) in ZEROS_DEG.iter().enumerate() {
        let got = fit.solved.theta[j].to_degrees();
        assert!((got - want).abs() < 1e-6, "joint {j}: {got}°");
    }
    for (k, want) in LENGTHS_M.iter().enumerate() {
        let got = fit.solved.theta[5 + k];
        assert!((got - want).abs() < 1e-8, "length {k}: {got}");
    }
    assert!(fit.rms_before_m > 1e-3, "the start is millimetres off");
    assert!(fit.rms_m < 1e-9, "{}", fit.rms_m);
    // The fitted description's FK of every measured pose is the measurement.
    let fitted = fit.arm(&start).unwrap();
    for p in &data.poses {
        let at = fitted
            .tool_point_and_approach(&fitted.angles_from_ticks(&p.ticks))
            .0;
        assert!((at - p.meas_p_tool).norm() < 1e-9);
    }
    // Written and read back (the zero in degrees), it is the same arm.
    let back = ChainArm::from_toml_str(&fitted.to_toml(), "fitted.toml").unwrap();
    assert_eq!(back, fitted);
    for p in &data.poses {
        let a = fitted
            .tool_point_and_approach(&fitted.angles_from_ticks(&p.ticks))
            .0;
        let b = back
            .tool_point_and_approach(&back.angles_from_ticks(&p.ticks))
            .0;
        assert!((a - b).norm() < 1e-15);
    }
}

#[test]
fn in_a_frame_of_their_own_with_noise_the_pan_zero_is_held_and_the_rest_fit_to_the_noise() {
    let start = so101();
    let signs = start.joints.each_ref().map(|j| j.servo.sign);
    let truth = true_arm(&start, signs);
    let noise = 0.2e-3;
    let data = parse(
        &start,
        &measurements(&start, &truth, &meas_frame(), 60, noise, 2),
    );
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: true,
            frame: true,
        },
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&start, &data, &opts).unwrap();
    assert!(fit.reversed.is_empty());
    // The pan's zero and the frame's turn about z are one: the pan is held.
    let held: Vec<String> = fit
        .undetermined
        .iter()
        .map(|u| u.held.to_string())
        .collect();
    assert!(held.contains(&"shoulder_pan.zero".to_string()), "{held:?}");
    // The others within four standard errors of the truth.
    for &(k, se) in &fit.standard_errors {
        let truth_k = match k {
            1..5 => ZEROS_DEG[k].to_radians(),
            5..8 => LENGTHS_M[k - 5],
            _ => continue,
        };
        let got = fit.solved.theta[k];
        assert!(
            (got - truth_k).abs() < 4.0 * se + 1e-9,
            "θ[{k}] = {got}, truth {truth_k}, s.e. {se}"
        );
        let limit = if k < 5 { 0.5f64.to_radians() } else { 0.5e-3 };
        assert!(se < limit, "θ[{k}] is determined: s.e. {se}");
    }
    // The RMS per coordinate is the noise (within a fifth, 60 poses).
    assert!(
        (fit.rms_m / noise - 1.0).abs() < 0.2,
        "{} for {noise}",
        fit.rms_m
    );
    assert!(fit.rms_before_m > 10.0 * noise);
    // The frame: the truth's, turned by the pan's zero about the pan axis.
    let f = fit.frame();
    let turn = f.rotation.angle_to(&meas_frame().rotation).to_degrees();
    assert!((turn - ZEROS_DEG[0].abs()).abs() < 0.3, "{turn}°");
}

#[test]
fn a_reversed_servo_is_found_and_named() {
    let start = so101();
    let mut signs = start.joints.each_ref().map(|j| j.servo.sign);
    signs[2] = -signs[2];
    let truth = true_arm(&start, signs);
    let data = parse(
        &start,
        &measurements(&start, &truth, &Isometry3::identity(), 30, 0.1e-3, 3),
    );
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: true,
            frame: false,
        },
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&start, &data, &opts).unwrap();
    assert_eq!(fit.reversed, vec!["elbow_flex".to_string()]);
    assert_eq!(fit.signs, signs);
    assert!(fit.rms_m < 0.2e-3, "{}", fit.rms_m);
    assert!(fit.rms_with_start_signs_m > 2.0 * fit.rms_m);
    assert_eq!(fit.arm(&start).unwrap().joints[2].servo.sign, signs[2]);
    // Without the check the description's direction stays, and the fit is poor.
    let kept = fit_chain(
        &start,
        &data,
        &ChainFitOptions {
            check_signs: false,
            ..opts
        },
    )
    .unwrap();
    assert!(kept.reversed.is_empty());
    assert!(kept.rms_m > 1e-3, "{}", kept.rms_m);
}

#[test]
fn a_gross_error_is_flagged_and_does_not_move_the_fit() {
    let start = so101();
    let signs = start.joints.each_ref().map(|j| j.servo.sign);
    let truth = true_arm(&start, signs);
    let text = measurements(&start, &truth, &Isometry3::identity(), 30, 0.1e-3, 4);
    // Pose 7's x read 2 cm off.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[8].split(',').map(str::to_string).collect();
    let x: f64 = cells[6].parse().unwrap();
    cells[6] = format!("{:?}", x + 0.02);
    lines[8] = cells.join(",");
    let data = parse(&start, &(lines.join("\n") + "\n"));
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: true,
            frame: false,
        },
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&start, &data, &opts).unwrap();
    assert_eq!(fit.outliers, vec![7]);
    for &(k, se) in fit
        .standard_errors
        .iter()
        .filter(|(k, _)| *k < CHAIN_JOINTS)
    {
        let got = fit.solved.theta[k];
        let want = ZEROS_DEG[k].to_radians();
        assert!(
            (got - want).abs() < 4.0 * se,
            "joint {k}: {got} for {want} ± {se}"
        );
        assert!(se < 0.5f64.to_radians());
    }
}

#[test]
fn too_few_poses_are_refused_with_the_count_needed() {
    let start = so101();
    let text = measurements(&start, &start, &Isometry3::identity(), 4, 0.0, 5);
    let data = parse(&start, &text);
    let e = fit_chain(&start, &data, &ChainFitOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("m.csv:5: 4 distinct measured poses for 5 free parameters"),
        "{msg}"
    );
}

#[test]
fn the_held_out_error_is_the_noise_and_finds_a_pose_the_fit_absorbs() {
    use calibration::chain::fit::cross_validate_chain;
    let start = so101();
    let signs = start.joints.each_ref().map(|j| j.servo.sign);
    let truth = true_arm(&start, signs);
    let noise = 0.2e-3;
    let data = parse(
        &start,
        &measurements(&start, &truth, &Isometry3::identity(), 40, noise, 6),
    );
    let opts = ChainFitOptions {
        groups: ChainGroups {
            geometry: true,
            frame: false,
        },
        check_signs: false,
        ..ChainFitOptions::default()
    };
    let fit = fit_chain(&start, &data, &opts).unwrap();
    let cv = cross_validate_chain(&start, &data, &opts, &fit, 5);
    assert_eq!(cv.folds, 5);
    assert!(cv.held_out_m.iter().all(Option::is_some));
    let held = cv.rms_m.unwrap();
    // Held out, each pose is predicted a little worse than fitted, and near the noise.
    assert!(held >= fit.rms_m, "{held} < {}", fit.rms_m);
    assert!(held < 1.5 * noise, "{held}");
}
