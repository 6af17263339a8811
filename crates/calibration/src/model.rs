//! The predicted measurement of a pose as a function of the calibration parameters θ:
//! the tool point (and approach direction) in the measurement frame M. Written once,
//! generically over [`Real`], so that [`Dual`] gives the exact Jacobian (forward mode).
//!
//! The chain is the arm's forward kinematics (`arm/src/fk.rs`, docs/conventions.md):
//! q_j = sign_j·(tick_j − centre_j)·(π/2)/ticks_per_90_j + angle_at_centre_j, then
//! shoulder = r_SK1·f + h_SK1·z, elbow = shoulder + l_ČL1·(−sin q2·f + cos q2·z),
//! wrist pitch = elbow + (l_ČL2 + l_ČL3)·z_F, tool = wrist pitch + (l_ČL4 + l_PR)·z_T.
//! In M: p_M = Rᵀ·(p_B − t) for `base_T_meas` = (R, t).

use std::f64::consts::FRAC_PI_2;

use arm::{Arm, JOINT_COUNT};
use nalgebra::Vector3;

use crate::dual::{Dual, Real};
use crate::params::{FRAME, LENGTHS, PARAM_COUNT};

/// The parts of the arm a fit does not change: joint signs and angles at the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed {
    /// +1 or −1 per joint.
    pub sign: [f64; JOINT_COUNT],
    /// Model angle at the centre tick per joint \[rad\].
    pub angle_at_center: [f64; JOINT_COUNT],
}

impl Fixed {
    /// The fixed parts of `arm`.
    pub fn of(arm: &Arm) -> Fixed {
        Fixed {
            sign: arm.joints.map(|j| f64::from(j.sign)),
            angle_at_center: arm.joints.map(|j| j.angle_at_center),
        }
    }
}

type V3<T> = [T; 3];

fn add<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn mul<T: Real>(a: V3<T>, k: T) -> V3<T> {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// The rotation matrix of a rotation vector ω (Rodrigues), rows first.
fn rotation<T: Real>(w: V3<T>) -> [[T; 3]; 3] {
    let theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let (a, b) = if theta2.value() < 1e-16 {
        // First order near zero: exact value and exact first derivative at ω = 0.
        (T::cst(1.0), T::cst(0.5))
    } else {
        let theta = theta2.sqrt();
        let (s, c) = theta.sin_cos();
        (s / theta, (T::cst(1.0) - c) / theta2)
    };
    // R = I + a·[ω]× + b·[ω]×², [ω]×² = ω ωᵀ − |ω|² I.
    let k = [
        [T::cst(0.0), -w[2], w[1]],
        [w[2], T::cst(0.0), -w[0]],
        [-w[1], w[0], T::cst(0.0)],
    ];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let eye = if i == j { T::cst(1.0) } else { T::cst(0.0) };
            let k2 = w[i] * w[j] - if i == j { theta2 } else { T::cst(0.0) };
            eye + a * k[i][j] + b * k2
        })
    })
}

/// The predicted tool point p_M \[m\] and approach direction z_T (unit) of a pose with
/// servo ticks `ticks`, both in the measurement frame.
pub fn predict<T: Real>(
    theta: &[T; PARAM_COUNT],
    fixed: &Fixed,
    ticks: &[u8; JOINT_COUNT],
) -> (V3<T>, V3<T>) {
    let q: [T; JOINT_COUNT] = std::array::from_fn(|j| {
        (T::cst(f64::from(ticks[j])) - theta[j]) / theta[5 + j] * T::cst(fixed.sign[j] * FRAC_PI_2)
            + T::cst(fixed.angle_at_center[j])
    });
    let l = |i: usize| theta[LENGTHS + i];
    let zero = T::cst(0.0);
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let (s23, c23) = (q[1] + q[2]).sin_cos();
    let (s4, c4) = q[3].sin_cos();
    let (s5, c5) = q[4].sin_cos();
    let up = [zero, zero, T::cst(1.0)];
    let f = [c1, s1, zero];
    let left = [-s1, c1, zero];
    let shoulder = add(mul(f, l(0)), mul(up, l(1)));
    let upper = add(mul(f, -s2), mul(up, c2));
    let elbow = add(shoulder, mul(upper, l(2)));
    let forearm_x = add(mul(f, c23), mul(up, s23));
    let forearm_z = add(mul(f, -s23), mul(up, c23));
    let wrist_pitch = add(elbow, mul(forearm_z, l(3) + l(4)));
    let rolled_x = add(mul(forearm_x, c4), mul(left, s4));
    let tool_z = add(mul(forearm_z, c5), mul(rolled_x, -s5));
    let tool = add(wrist_pitch, mul(tool_z, l(5) + l(6)));
    let r = rotation([theta[FRAME], theta[FRAME + 1], theta[FRAME + 2]]);
    let d = [
        tool[0] - theta[FRAME + 3],
        tool[1] - theta[FRAME + 4],
        tool[2] - theta[FRAME + 5],
    ];
    // Rᵀ·v: column i of R dotted with v.
    let rt = |v: V3<T>| -> V3<T> {
        std::array::from_fn(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2])
    };
    (rt(d), rt(tool_z))
}

/// θ as dual numbers, each parameter its own variable.
pub fn dual_theta(theta: &[f64; PARAM_COUNT]) -> [Dual; PARAM_COUNT] {
    std::array::from_fn(|k| Dual::variable(theta[k], k))
}

/// The predicted tool point in the measurement frame \[m\].
pub fn predict_point(
    theta: &[f64; PARAM_COUNT],
    fixed: &Fixed,
    ticks: &[u8; JOINT_COUNT],
) -> Vector3<f64> {
    let (p, _) = predict(theta, fixed, ticks);
    Vector3::from(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{frame, from_arm};
    use arm::Arm;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn perturbed() -> Arm {
        let mut arm = Arm::nominal();
        for (k, j) in arm.joints.iter_mut().enumerate() {
            j.servo.center = 120 + k as u8 * 3;
            j.servo.ticks_per_90 = 95 + k as u8 * 2;
        }
        arm.geometry.h_sk1 = 0.05;
        Arm::new(arm.name.clone(), arm.geometry, arm.joints, arm.gripper)
    }

    #[test]
    fn the_prediction_is_the_arms_forward_kinematics_moved_into_the_frame() {
        let arm = perturbed();
        let m = Isometry3::from_parts(
            Translation3::new(0.2, -0.1, 0.03),
            UnitQuaternion::from_euler_angles(0.05, -0.1, 0.52),
        );
        let theta = from_arm(&arm, &m);
        let fixed = Fixed::of(&arm);
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let ticks: [u8; 5] = std::array::from_fn(|_| rng.random_range(25..=235));
            let q = arm.angles_from_ticks(&ticks);
            let tool = arm.tool_pose(&q);
            let want_p = frame(&theta).inverse_transform_point(&tool.translation.vector.into());
            let want_a = frame(&theta).inverse_transform_vector(&(tool.rotation * Vector3::z()));
            let (p, a) = predict(&theta, &fixed, &ticks);
            assert!((Vector3::from(p) - want_p.coords).norm() < 1e-14);
            assert!((Vector3::from(a) - want_a).norm() < 1e-14);
        }
    }

    #[test]
    fn the_dual_jacobian_matches_central_differences() {
        let arm = perturbed();
        let m = Isometry3::from_parts(
            Translation3::new(0.2, -0.1, 0.03),
            UnitQuaternion::from_euler_angles(0.05, -0.1, 0.52),
        );
        let fixed = Fixed::of(&arm);
        let ticks = [90, 150, 60, 170, 200];
        // At a general frame and at the identity (the small-angle branch).
        for frame0 in [m, Isometry3::identity()] {
            let theta = from_arm(&arm, &frame0);
            let (p, a) = predict(&dual_theta(&theta), &fixed, &ticks);
            for k in 0..PARAM_COUNT {
                let h = if k < 10 { 1e-4 } else { 1e-7 };
                let (mut tp, mut tm) = (theta, theta);
                tp[k] += h;
                tm[k] -= h;
                let (pp, ap) = predict(&tp, &fixed, &ticks);
                let (pm, am) = predict(&tm, &fixed, &ticks);
                for i in 0..3 {
                    let fd = (pp[i] - pm[i]) / (2.0 * h);
                    assert!(
                        (p[i].d[k] - fd).abs() < 1e-7,
                        "point {i} / θ{k}: {} vs {fd}",
                        p[i].d[k]
                    );
                    let fd = (ap[i] - am[i]) / (2.0 * h);
                    assert!((a[i].d[k] - fd).abs() < 1e-7, "approach {i} / θ{k}");
                }
            }
        }
    }
}
