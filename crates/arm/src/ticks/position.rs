//! Closed-form positional IK of the base, shoulder and elbow for given wrist angles.
//!
//! With the wrist roll q4 and wrist pitch q5 fixed, a point fixed in the tool frame at
//! `stick_out` along x_T (the tool point for 0, a wire tip otherwise) is, from FK
//! (`fk.rs`),
//!
//! tip = shoulder + l_ČL1·u + A·z_F + B·cos q4·x_F + B·sin q4·left,
//!
//! with A = l_ČL2 + l_ČL3 + l_hand·cos q5 + stick·sin q5, B = stick·cos q5 − l_hand·sin q5,
//! u the upper-arm direction and x_F, z_F the forearm's axes in the arm's vertical plane.
//! The lateral offset B·sin q4 fixes the yaw (two branches, forward and backward), and
//! the in-plane part is a two-link problem (two elbow branches): up to four solutions.

use nalgebra::Vector3;

use crate::description::Arm;

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a - t * ((a + std::f64::consts::PI) / t).floor();
    if w <= -std::f64::consts::PI { w + t } else { w }
}

impl Arm {
    /// The (q1, q2, q3) \[rad\] that put the point `stick_out_m` along x_T of the tool frame
    /// on `tip` (base frame) with wrist roll `q4` and wrist pitch `q5` \[rad\]; up to four,
    /// without joint-limit checks.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let arm = arm::Arm::nominal();
    /// let q = [0.3, -0.6, -1.2, 0.1, -0.9];
    /// let pose = arm.tool_pose(&q);
    /// let tip = pose.translation.vector + pose.rotation * Vector3::x() * 0.02;
    /// let sols = arm.position_ik(&tip, q[3], q[4], 0.02);
    /// assert!(sols.iter().any(|s| (0..3).all(|j| (s[j] - q[j]).abs() < 1e-9)));
    /// ```
    pub fn position_ik(
        &self,
        tip: &Vector3<f64>,
        q4: f64,
        q5: f64,
        stick_out_m: f64,
    ) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(4);
        self.position_ik_each(tip, q4, q5, stick_out_m, |s| out.push(s));
        out
    }

    /// [`Arm::position_ik`] where it has solutions; where the target is out of reach of
    /// the base, shoulder and elbow at these wrist angles, the (q1, q2, q3) that bring the
    /// point nearest to it instead (the elbow straight or folded, the lateral offset taken
    /// as far as it goes): a start for a solver that also moves the wrist.
    pub fn position_ik_closest(
        &self,
        tip: &Vector3<f64>,
        q4: f64,
        q5: f64,
        stick_out_m: f64,
    ) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(4);
        self.position_ik_inner(tip, q4, q5, stick_out_m, true, |s| out.push(s));
        out
    }

    /// [`Arm::position_ik`] handing each solution to `f` (no allocation).
    pub(crate) fn position_ik_each(
        &self,
        tip: &Vector3<f64>,
        q4: f64,
        q5: f64,
        stick_out_m: f64,
        f: impl FnMut([f64; 3]),
    ) {
        self.position_ik_inner(tip, q4, q5, stick_out_m, false, f);
    }

    fn position_ik_inner(
        &self,
        tip: &Vector3<f64>,
        q4: f64,
        q5: f64,
        stick_out_m: f64,
        closest: bool,
        mut f: impl FnMut([f64; 3]),
    ) {
        let g = &self.geometry;
        let (s4, c4) = q4.sin_cos();
        let (s5, c5) = q5.sin_cos();
        let a = g.forearm() + g.hand() * c5 + stick_out_m * s5;
        let b = stick_out_m * c5 - g.hand() * s5;
        let lateral = b * s4;
        let rho2 = tip.x * tip.x + tip.y * tip.y;
        let mut f2 = rho2 - lateral * lateral;
        if f2 < 0.0 {
            if !closest {
                return;
            }
            f2 = 0.0;
        }
        let (v0x, v0y) = (b * c4, a);
        let n = v0x.hypot(v0y);
        let l1 = g.l_cl1;
        if n < 1e-12 {
            return;
        }
        let psi = v0y.atan2(v0x);
        let azimuth = tip.y.atan2(tip.x);
        for forward in [f2.sqrt(), -f2.sqrt()] {
            let q1 = wrap(azimuth - lateral.atan2(forward));
            let (pa, pb) = (forward - g.r_sk1, tip.z - g.h_sk1);
            let mut k = (pa * pa + pb * pb - l1 * l1 - n * n) / (2.0 * l1 * n);
            if !(-1.0..=1.0).contains(&k) {
                if !closest || !k.is_finite() {
                    continue;
                }
                k = k.clamp(-1.0, 1.0);
            }
            let asin = k.asin();
            for q3 in [asin - psi, std::f64::consts::PI - asin - psi] {
                let q3 = wrap(q3);
                let (s3, c3) = q3.sin_cos();
                // w = (0, l1) + R(q3)·v0, and R(q2)·w = P.
                let wx = c3 * v0x - s3 * v0y;
                let wy = l1 + s3 * v0x + c3 * v0y;
                let q2 = wrap(pb.atan2(pa) - wy.atan2(wx));
                f([q1, q2, q3]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the exact IK has solutions the closest one gives them too; beyond reach it
    /// still gives configurations, and the straight arm pointed at the target gets the
    /// tool point to within the shortfall of the reach.
    #[test]
    fn position_ik_closest_extends_the_exact_solutions() {
        let arm = Arm::nominal();
        let q = [0.3, -0.6, -1.2, 0.1, -0.9];
        let tip = arm.tool_pose(&q).translation.vector;
        let closest = arm.position_ik_closest(&tip, q[3], q[4], 0.0);
        for s in arm.position_ik(&tip, q[3], q[4], 0.0) {
            assert!(closest.contains(&s));
        }
        let g = &arm.geometry;
        let far = Vector3::new(2.0, 0.0, g.h_sk1);
        assert!(arm.position_ik(&far, 0.0, 0.0, 0.0).is_empty());
        let near = arm.position_ik_closest(&far, 0.0, 0.0, 0.0);
        assert!(!near.is_empty());
        let best = near
            .iter()
            .map(|s| {
                (arm.tool_pose(&[s[0], s[1], s[2], 0.0, 0.0])
                    .translation
                    .vector
                    - far)
                    .norm()
            })
            .fold(f64::INFINITY, f64::min);
        let reach = g.r_sk1 + g.l_cl1 + g.forearm() + g.hand();
        assert!(
            (best - (2.0 - reach)).abs() < 1e-9,
            "{best} vs {}",
            2.0 - reach
        );
    }

    /// FK round trip over a grid of poses and stick-outs: every returned solution puts the
    /// tip on the target, and the generating pose is among them.
    #[test]
    fn position_ik_round_trips_through_fk() {
        let arm = Arm::nominal();
        let mut found = 0;
        let mut cases = 0;
        for i in 0..7 {
            for j in 0..7 {
                for k in 0..5 {
                    let q = [
                        -1.4 + 0.45 * f64::from(i),
                        -1.5 + 0.5 * f64::from(j),
                        -1.6 + 0.6 * f64::from(k),
                        0.7 * f64::from(i) - 2.0,
                        1.3 - 0.4 * f64::from(j),
                    ];
                    for stick in [0.0, 0.03] {
                        cases += 1;
                        let pose = arm.tool_pose(&q);
                        let tip = pose.translation.vector + pose.rotation * Vector3::x() * stick;
                        let sols = arm.position_ik(&tip, q[3], q[4], stick);
                        for s in &sols {
                            let qs = [s[0], s[1], s[2], q[3], q[4]];
                            let p = arm.tool_pose(&qs);
                            let t = p.translation.vector + p.rotation * Vector3::x() * stick;
                            assert!(
                                (t - tip).norm() < 1e-9,
                                "q {q:?} sol {s:?}: {}",
                                (t - tip).norm()
                            );
                        }
                        if sols
                            .iter()
                            .any(|s| (0..3).all(|m| wrap(s[m] - q[m]).abs() < 1e-9))
                        {
                            found += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(
            found, cases,
            "the generating pose must be one of the solutions"
        );
    }
}
