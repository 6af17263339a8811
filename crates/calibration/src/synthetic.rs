//! Synthetic measurements: a perturbed arm "measured" at given poses in a shifted and
//! turned frame, with Gaussian noise and optional gross errors. For tests, benchmarks
//! and the worked example (`programs/calibration-measurements.csv`), never for a fit of
//! a real arm.

use std::fmt::Write as _;

use arm::{Arm, FittedServo, Geometry, JOINT_COUNT};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::measurements::{Measurements, Pose, TEMPLATE_HEADER};

/// Centre errors of servos 1–5 \[ticks\] of [`perturbed_arm`] (within ±8).
pub const CENTRE_ERROR_TICKS: [f64; 5] = [7.3, -6.1, 8.0, -4.7, 5.5];
/// Ticks-per-90° factors of servos 1–5 of [`perturbed_arm`] (within ±5 %).
pub const SCALE_FACTOR: [f64; 5] = [1.05, 0.96, 1.03, 0.95, 1.045];
/// Length errors of r_SK1, h_SK1, l_ČL1, l_ČL2, l_ČL3, l_ČL4, l_PR \[mm\] (within ±3).
pub const LENGTH_ERROR_MM: [f64; 7] = [2.7, -3.0, 2.2, -1.9, 3.0, -2.5, 1.6];

/// `nominal` with every centre, scale and length perturbed by the constants above:
/// a stand-in for a real arm.
pub fn perturbed_arm(nominal: &Arm) -> Arm {
    let mut joints = nominal.joints;
    for (k, j) in joints.iter_mut().enumerate() {
        j.fitted = Some(FittedServo {
            center: j.center() + CENTRE_ERROR_TICKS[k],
            ticks_per_90: j.ticks_per_90() * SCALE_FACTOR[k],
        });
    }
    let g = nominal.geometry;
    let e = LENGTH_ERROR_MM.map(|mm| mm * 1e-3);
    let geometry = Geometry {
        r_sk1: g.r_sk1 + e[0],
        h_sk1: g.h_sk1 + e[1],
        l_cl1: g.l_cl1 + e[2],
        l_cl2: g.l_cl2 + e[3],
        l_cl3: g.l_cl3 + e[4],
        l_cl4: g.l_cl4 + e[5],
        l_pr: g.l_pr + e[6],
    };
    Arm::new(
        format!("{} (perturbed)", nominal.name),
        geometry,
        joints,
        nominal.gripper,
    )
}

/// `base_T_meas` of a measurement frame shifted 0.2 m and turned 30° about the vertical.
pub fn turned_frame() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.12, -0.16, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians()),
    )
}

/// The tool point of `ticks` on `arm`, in the frame `base_t_meas` \[m\] (no noise).
pub fn measure(arm: &Arm, base_t_meas: &Isometry3<f64>, ticks: &[u8; JOINT_COUNT]) -> Vector3<f64> {
    let q = arm.angles_from_ticks(ticks);
    let p = arm.tool_pose(&q).translation.vector;
    base_t_meas.inverse_transform_point(&Point3::from(p)).coords
}

/// A normal variate of standard deviation `sigma` (Box–Muller).
pub fn gaussian(rng: &mut impl Rng, sigma: f64) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Measurements of `arm` at `poses` in `base_t_meas`: Gaussian noise of `noise_m` per
/// coordinate, and an error of `gross_m` in a random direction at the `outliers`.
pub fn measurements(
    arm: &Arm,
    base_t_meas: &Isometry3<f64>,
    poses: &[[u8; JOINT_COUNT]],
    noise_m: f64,
    outliers: &[usize],
    gross_m: f64,
    seed: u64,
) -> Measurements {
    let mut rng = StdRng::seed_from_u64(seed);
    let poses = poses
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut p = measure(arm, base_t_meas, t);
            p += Vector3::from_fn(|_, _| gaussian(&mut rng, noise_m));
            if outliers.contains(&i) {
                let dir = Vector3::from_fn(|_, _| gaussian(&mut rng, 1.0)).normalize();
                p += dir * gross_m;
            }
            Pose {
                line: i + 2,
                label: crate::plan::pose_label(i),
                ticks: *t,
                meas_p_tool: p,
                meas_approach: None,
            }
        })
        .collect();
    Measurements {
        file: "<synthetic>".into(),
        poses,
    }
}

/// The measurements as a file: `comments` (each line gets `# `), the header, one row per
/// pose with the points to 0.1 µm.
pub fn to_csv(data: &Measurements, comments: &str) -> String {
    let mut out = String::new();
    for l in comments.lines() {
        let _ = writeln!(out, "# {l}");
    }
    let _ = writeln!(out, "{TEMPLATE_HEADER}");
    for p in &data.poses {
        let t = p.ticks;
        let m = p.meas_p_tool;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.7},{:.7},{:.7}",
            p.label, t[0], t[1], t[2], t[3], t[4], m.x, m.y, m.z
        );
    }
    out
}

/// The noise draw of the worked example.
pub const EXAMPLE_SEED: u64 = 2026;

/// The worked example as committed: the text of `programs/calibration-poses.csv` (the
/// plan of `calibrate --plan 40` for the nominal arm) and of
/// `programs/calibration-measurements.csv` ([`perturbed_arm`] measured at those poses in
/// [`turned_frame`], 0.5 mm noise, pose 18 off by 20 mm).
pub fn worked_example() -> Result<(String, String), crate::plan::PlanError> {
    use crate::plan::{PlanOptions, plan, program};
    let nominal = Arm::nominal();
    let planned = plan(&nominal, &PlanOptions::default())?;
    let source = "40 -o programs/calibration-poses.csv";
    let prog = program(&nominal, &planned, 5.0, source).to_csv();
    let real = perturbed_arm(&nominal);
    let data = measurements(
        &real,
        &turned_frame(),
        &planned.poses,
        0.5e-3,
        &[17],
        20e-3,
        EXAMPLE_SEED,
    );
    let comments = format!(
        "Worked example for `pioneer-arm calibrate --fit` (docs/calibration.md).\n\
         SYNTHETIC: not a real arm. Generated by `cargo run --example calibration_example`\n\
         from the nominal arm perturbed by: centres {CENTRE_ERROR_TICKS:?} ticks,\n\
         ticks per 90 x {SCALE_FACTOR:?},\n\
         lengths r_sk1..l_pr {LENGTH_ERROR_MM:?} mm;\n\
         measured in a frame shifted 0.2 m and turned 30 degrees about the vertical,\n\
         Gaussian noise 0.5 mm per coordinate (seed {EXAMPLE_SEED}), and pose 18 mis-measured by 20 mm.\n\
         The poses are those of programs/calibration-poses.csv (calibrate --plan 40).\n\
         Columns: label, servo ticks 1-5, measured tool point x,y,z [m] in the measurement frame."
    );
    Ok((prog, to_csv(&data, &comments)))
}
