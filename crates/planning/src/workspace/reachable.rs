//! Whether the tool point reaches a point in space, optionally with an orientation: the
//! one answer behind `reach --point`, the top views and the gripper-down views.
//!
//! Every answer is decided by solving for a configuration inside every joint limit (the
//! base too: the point's azimuth is given) whose links are clear of the obstacles where
//! they are; a configuration found is returned as the witness. The map's sample of
//! approach directions never decides a point.
//!
//! Without an orientation, a point that no configuration can reach is the slow case of
//! the search (tens of milliseconds). A [`Reacher`] first bounds the distance of the
//! point from every place the wrist pitch joint can take inside the limits of the base,
//! shoulder and elbow (those places lie in the arm's vertical plane, the tool point one
//! hand length from them): where even that lower bound exceeds the hand length, no
//! configuration exists and the search is not run. The bound only ever rules out points
//! the search could not reach, so the answer is the search's.

use std::f64::consts::{PI, TAU};

use arm::{Arm, JointAngles};
use nalgebra::{UnitVector3, Vector3};

use super::obstacles::Obstacles;
use super::point::{Base, Clearance, reach_point};

/// What the tool's orientation must be at the point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Any orientation: the position-only problem ([`reach_point`], the base inside its
    /// limits, the links clear where they are).
    Any,
    /// The approach direction z_T (base frame): the closed-form 5-D IK.
    Approach(UnitVector3<f64>),
    /// The gripper pointing down within a tolerance \[rad\] (pick and place, paper §6):
    /// the closed-form IK of a point and a tool pitch, wrist roll 0, at the pitches of
    /// [`down_pitches`].
    GripperDown {
        /// The largest tilt of the approach from straight down \[rad\], ≥ 0.
        tolerance_rad: f64,
    },
}

/// The tool pitches tried for "gripper down within `tolerance_rad`" \[rad\]: 0, then
/// ±tol/2, ±tol (only 0 when the tolerance is 0).
pub fn down_pitches(tolerance_rad: f64) -> Vec<f64> {
    if tolerance_rad > 0.0 {
        vec![
            0.0,
            0.5 * tolerance_rad,
            -0.5 * tolerance_rad,
            tolerance_rad,
            -tolerance_rad,
        ]
    } else {
        vec![0.0]
    }
}

/// The point at distance `r` from the yaw axis, azimuth `theta` \[rad\] and height `z`
/// (base frame \[m\]).
pub fn cylindrical(r: f64, theta: f64, z: f64) -> Vector3<f64> {
    Vector3::new(r * theta.cos(), r * theta.sin(), z)
}

/// How far the angle `a` is from `[lo, hi]` on the circle \[rad\], at most π.
fn angular_distance(a: f64, (lo, hi): (f64, f64)) -> f64 {
    if hi - lo >= TAU {
        return 0.0;
    }
    let x = (a - lo).rem_euclid(TAU);
    if x <= hi - lo {
        0.0
    } else {
        (x - (hi - lo)).min(TAU - x).min(PI)
    }
}

/// The answers of [`reachable`] for many points of one arm among one set of obstacles:
/// the places of the wrist pitch joint in the arm's plane are sampled once.
#[derive(Debug, Clone)]
pub struct Reacher<'a> {
    arm: &'a Arm,
    obstacles: &'a Obstacles,
    /// The wrist pitch joint in the arm's plane at the centres of a grid over the
    /// shoulder and elbow ranges: its signed distance from the yaw axis \[m\], and the
    /// heights \[m\] the tool point can have from it, from the wrist pitch's limits and
    /// the forearm's angle from the vertical (each widened by the sample's margin);
    /// without the samples whose joints go below the mounting plane (when it is an
    /// obstacle) by more than the margin.
    wrist: Vec<Sample>,
    /// How far the wrist pitch joint can be from the nearest sample \[m\].
    margin_m: f64,
}

/// One sample of the wrist pitch joint's places (see [`Reacher`]).
#[derive(Debug, Clone, Copy)]
struct Sample {
    /// Signed distance from the yaw axis \[m\].
    rho: f64,
    /// The lowest height the tool point can have from here \[m\].
    z_lo: f64,
    /// The highest.
    z_hi: f64,
    /// The joint's height \[m\].
    z: f64,
}

impl<'a> Reacher<'a> {
    /// The sampled grid: about 1° steps over the shoulder and elbow ranges.
    pub fn new(arm: &'a Arm, obstacles: &'a Obstacles) -> Reacher<'a> {
        let limits = arm.all_limits();
        let g = &arm.geometry;
        let (l1, f) = (g.l_cl1, g.forearm());
        let cells = |(lo, hi): (f64, f64)| (((hi - lo) / 1f64.to_radians()).ceil() as usize).max(1);
        let (r2, r3) = (limits[1], limits[2]);
        let (n2, n3) = (cells(r2), cells(r3));
        let (h2, h3) = ((r2.1 - r2.0) / n2 as f64, (r3.1 - r3.0) / n3 as f64);
        // Within half a step of a sample in each angle, a joint moves at most
        // l1 |Δq2| + f |Δq2 + Δq3|; the distance to it is 1-Lipschitz in it.
        let margin_m = l1.abs() * h2 / 2.0 + f.abs() * (h2 + h3) / 2.0;
        let margin_rad = (h2 + h3) / 2.0;
        let r5 = limits[4];
        let tilt = r5.0.abs().max(r5.1.abs());
        let hand = g.hand().abs();
        let mut wrist = Vec::with_capacity(n2 * n3);
        for i in 0..n2 {
            let q2 = r2.0 + (i as f64 + 0.5) * h2;
            for j in 0..n3 {
                let q23 = q2 + r3.0 + (j as f64 + 0.5) * h3;
                // As arm::Arm's chain: the shoulder, the upper arm, the forearm to the
                // wrist pitch joint, in the plane of (forward, up).
                let elbow_z = g.h_sk1 + l1 * q2.cos();
                let roll_z = elbow_z + g.l_cl2 * q23.cos();
                let w_z = elbow_z + f * q23.cos();
                if obstacles.mounting_plane && elbow_z.min(roll_z).min(w_z) < -margin_m {
                    continue;
                }
                // The hand's angle from the vertical is within the wrist pitch's tilt
                // of the forearm's.
                let forearm = q23.rem_euclid(TAU).min(TAU - q23.rem_euclid(TAU));
                let lo = (forearm - tilt - margin_rad).max(0.0);
                let hi = (forearm + tilt + margin_rad).min(PI);
                wrist.push(Sample {
                    rho: g.r_sk1 - l1 * q2.sin() - f * q23.sin(),
                    z_lo: w_z + hand * hi.cos() - margin_m - 1e-6,
                    z_hi: w_z + hand * lo.cos() + margin_m + 1e-6,
                    z: w_z,
                });
            }
        }
        Reacher {
            arm,
            obstacles,
            wrist,
            margin_m,
        }
    }

    /// Whether no configuration inside the limits can put the tool point on `p`: the
    /// wrist pitch joint stays farther than the hand length from it, or the hand would
    /// have to tilt from the forearm more than the wrist pitch allows to reach the
    /// point's height (see the module notes). Obstacles only rule out more.
    fn out_of_reach(&self, p: &Vector3<f64>) -> bool {
        let yaw = self.arm.all_limits()[0];
        let hand = self.arm.geometry.hand().abs();
        let (r, z) = (p.x.hypot(p.y), p.z);
        let theta = p.y.atan2(p.x);
        // The base angle nearest the point's azimuth (a joint in front) or its opposite
        // (a joint behind the yaw axis).
        let front = angular_distance(theta, yaw).cos();
        let back = angular_distance(theta + PI, yaw).cos();
        let nearest = self
            .wrist
            .iter()
            .filter(|w| z >= w.z_lo && z <= w.z_hi)
            .map(|w| {
                let c = if w.rho >= 0.0 { front } else { back };
                (r * r + w.rho * w.rho - 2.0 * r * w.rho.abs() * c + (z - w.z) * (z - w.z)).max(0.0)
            })
            .fold(f64::INFINITY, f64::min)
            .sqrt();
        nearest - self.margin_m > hand + 1e-6
    }

    /// [`reachable`] at `p`.
    pub fn reach(&self, p: &Vector3<f64>, orientation: Orientation) -> Option<JointAngles> {
        let (arm, obstacles) = (self.arm, self.obstacles);
        let clear = |q: &JointAngles| obstacles.clear(&arm.joint_points(q));
        match orientation {
            Orientation::Any if self.out_of_reach(p) => None,
            Orientation::Any => {
                reach_point(arm, obstacles, p, Base::Limited, Clearance::Here).witness
            }
            Orientation::Approach(u) => arm
                .ik_approach(p, &u)
                .valid()
                .find(|s| clear(&s.q))
                .map(|s| s.q),
            Orientation::GripperDown { tolerance_rad } => {
                down_pitches(tolerance_rad).into_iter().find_map(|phi| {
                    arm.ik_pitch(p, phi)
                        .valid()
                        .find(|s| clear(&s.q))
                        .map(|s| s.q)
                })
            }
        }
    }
}

/// A configuration that puts the tool point on `p` (base frame \[m\]) with
/// `orientation`, inside every joint limit and with the links clear of `obstacles`, if
/// one exists (see the module notes); `None` when none was found.
///
/// ```
/// use planning::workspace::{Obstacles, Orientation, reachable};
/// let arm = arm::Arm::nominal();
/// let q = [0.3, -0.6, -1.2, 0.1, -0.9];
/// let p = arm.tool_pose(&q).translation.vector;
/// let w = reachable(&arm, &Obstacles::default(), &p, Orientation::Any).unwrap();
/// assert!((arm.tool_pose(&w).translation.vector - p).norm() < 1e-9);
/// ```
pub fn reachable(
    arm: &Arm,
    obstacles: &Obstacles,
    p: &Vector3<f64>,
    orientation: Orientation,
) -> Option<JointAngles> {
    Reacher::new(arm, obstacles).reach(p, orientation)
}
