//! Whether the tool point reaches a point in space, optionally with an orientation: the
//! one answer behind `reach --point`, the top views and the gripper-down views.
//!
//! Every answer is decided by solving for a configuration inside every joint limit (the
//! base too: the point's azimuth is given) whose links are clear of the obstacles where
//! they are; a configuration found is returned as the witness. The map's sample of
//! approach directions never decides a point.
//!
//! Without an orientation, a point that no configuration can reach is the slow case of
//! the search (tens of milliseconds). A [`Reacher`] first bounds, over cells of at most 8°
//! of the shoulder and elbow angles, the distance of the point from every place the
//! wrist pitch joint can take inside the limits of the base, shoulder and elbow (those
//! places lie in the arm's vertical plane, the tool point one hand length from them):
//! where, in every cell, the joint stays farther than the hand length, or nearer, or the
//! direction to the point leaves the cone the wrist pitch allows about the forearm, no
//! configuration exists and the search is not run. A cell the bound leaves undecided is
//! halved in both angles, up to nine times. The bound only ever rules out points
//! the search could not reach. A point the bound leaves is first tried in closed form,
//! with the wrist roll at 0, at tool pitches every 15° ([`Arm::ik_pitch`]): most
//! reachable points are settled there, with a configuration checked like any other;
//! the rest go to the search.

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

/// The tool pitches \[rad\] tried in closed form before the search, for a point with
/// any orientation: every 15° from straight down, both ways, to horizontal and beyond.
fn quick_pitches() -> impl Iterator<Item = f64> {
    (0..=24).map(|k| {
        let k = f64::from(k);
        // 0, +15°, −15°, +30°, … : the gripper down first.
        let step = ((k + 1.0) / 2.0).floor() * 15f64.to_radians();
        if k as u32 % 2 == 1 { step } else { -step }
    })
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
    /// The wrist pitch joint in the arm's plane over the cells of a grid over the
    /// shoulder and elbow ranges (at most 8° square), at each cell's centre (see
    /// [`Sample`]); without the cells whose joints are all the way below the mounting
    /// plane (when it is an obstacle).
    wrist: Vec<Sample>,
}

/// The width of the coarsest cells of (q2, q3) \[deg\].
const CELL_DEG: f64 = 8.0;

/// How often an undecided cell of (q2, q3) is halved in both angles before the search
/// decides: 8°/2⁹, where the wrist pitch joint moves by less than 0.05 mm in a cell.
const REFINEMENTS: u32 = 9;

/// The most cells one answer looks at before it leaves the point to the search: a
/// reachable point leaves cells undecided however fine they are.
const BUDGET: usize = 20_000;

/// One cell of the shoulder and elbow angles (see [`Reacher`]): where the wrist pitch
/// joint is at its centre, how far it can be from there inside the cell, and the heights
/// the tool point can have from anywhere in the cell.
#[derive(Debug, Clone, Copy)]
struct Sample {
    /// The cell's centre (q2, q3) \[rad\].
    q: (f64, f64),
    /// The cell's half widths in q2 and q3 \[rad\].
    half: (f64, f64),
    /// The joint's signed distance from the yaw axis at the centre \[m\].
    rho: f64,
    /// The joint's height at the centre \[m\].
    z: f64,
    /// How far the joint can be from its place at the centre inside the cell \[m\].
    margin_m: f64,
    /// The lowest height the tool point can have from the cell \[m\].
    z_lo: f64,
    /// The highest.
    z_hi: f64,
}

impl Sample {
    /// The cell centred on (q2, q3) with half widths `half`; `None` when the mounting
    /// plane is an obstacle and a joint is below it everywhere in the cell.
    fn new(arm: &Arm, plane: bool, q: (f64, f64), half: (f64, f64)) -> Option<Sample> {
        let g = &arm.geometry;
        let (l1, f) = (g.l_cl1, g.forearm());
        let (q2, q23) = (q.0, q.0 + q.1);
        // Inside the cell a joint moves at most l1 |Δq2| + f |Δq2 + Δq3| (a rotation of
        // the upper arm about the shoulder, then of the forearm about the elbow); the
        // distance to it is 1-Lipschitz in it.
        let margin_m = l1.abs() * half.0 + f.abs() * (half.0 + half.1);
        let margin_rad = half.0 + half.1;
        // As arm::Arm's chain: the shoulder, the upper arm, the forearm to the wrist
        // pitch joint, in the plane of (forward, up).
        let elbow_z = g.h_sk1 + l1 * q2.cos();
        let roll_z = elbow_z + g.l_cl2 * q23.cos();
        let w_z = elbow_z + f * q23.cos();
        if plane && elbow_z.min(roll_z).min(w_z) < -margin_m {
            return None;
        }
        let r5 = arm.all_limits()[4];
        let tilt = r5.0.abs().max(r5.1.abs());
        let hand = g.hand().abs();
        // The hand's angle from the vertical is within the wrist pitch's tilt of the
        // forearm's.
        let forearm = q23.rem_euclid(TAU).min(TAU - q23.rem_euclid(TAU));
        let lo = (forearm - tilt - margin_rad).max(0.0);
        let hi = (forearm + tilt + margin_rad).min(PI);
        Some(Sample {
            q,
            half,
            rho: g.r_sk1 - l1 * q2.sin() - f * q23.sin(),
            z: w_z,
            margin_m,
            z_lo: w_z + hand * hi.cos() - margin_m - 1e-6,
            z_hi: w_z + hand * lo.cos() + margin_m + 1e-6,
        })
    }

    /// The cell's four quarters (those not below the plane).
    fn quarters(&self, arm: &Arm, plane: bool) -> impl Iterator<Item = Sample> {
        let (h2, h3) = (self.half.0 / 2.0, self.half.1 / 2.0);
        let (q2, q3) = self.q;
        [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
            .into_iter()
            .filter_map(move |(a, b)| Sample::new(arm, plane, (q2 + a * h2, q3 + b * h3), (h2, h3)))
    }
}

/// A target in the frame of the arm's plane: its distance from the yaw axis, its height,
/// and the cosines of the angles between its azimuth and the arm's heading (forward)
/// that the base's limits allow.
#[derive(Debug, Clone, Copy)]
struct Target {
    /// Distance from the yaw axis \[m\].
    r: f64,
    /// Height \[m\].
    z: f64,
    /// cos of the greatest and of the least angle between the target's azimuth and a
    /// heading inside the yaw range: every allowed heading has its cosine in between.
    cos: (f64, f64),
}

impl Target {
    /// By how much `s`'s cell misses the target: positive when no configuration of the
    /// cell puts the tool point on it. In the frame of the arm's plane the target lies
    /// on a circle about the yaw axis, at the angles from the heading the base allows;
    /// the wrist pitch joint is within `s.margin_m` of its place W at the cell's centre,
    /// so the target must be at distance hand ± margin from W, and the direction from W
    /// to it within the wrist pitch's tilt (plus the cell's widths) of the forearm's
    /// direction. Both are linear in the cosine c of the angle: the first bounds c to
    /// an interval, the second is tested at its ends. The wrist roll is taken as free
    /// (its limits only rule out more). Zero or less decides nothing; the size only
    /// orders the cells to look into.
    fn excess(&self, s: &Sample, hand: f64, tilt: f64) -> f64 {
        let height = (s.z_lo - self.z).max(self.z - s.z_hi);
        if height > 0.0 {
            return height;
        }
        let m = s.margin_m;
        let dz = self.z - s.z;
        // |target − W|² = a − b c.
        let a = self.r * self.r + s.rho * s.rho + dz * dz;
        let b = 2.0 * self.r * s.rho;
        let (near2, far2) = ((hand - m).max(0.0).powi(2), (hand + m).powi(2));
        let (mut lo, mut hi) = self.cos;
        if b.abs() < 1e-12 {
            let off = (near2 - a).max(a - far2);
            if off > 1e-9 {
                return off;
            }
        } else {
            let (c1, c2) = ((a - far2) / b, (a - near2) / b);
            lo = lo.max(c1.min(c2) - 1e-9);
            hi = hi.min(c1.max(c2) + 1e-9);
            if lo > hi {
                return lo - hi;
            }
        }
        if m >= hand {
            return height;
        }
        // The forearm's direction at the centre, (−sin q23, 0, cos q23); the direction
        // to the target within asin(m / hand) of that from the true W, the forearm within
        // the cell's widths.
        let q23 = s.q.0 + s.q.1;
        let (s23, c23) = q23.sin_cos();
        let cone = tilt + (m / hand).asin() + s.half.0 + s.half.1;
        if cone >= PI {
            return height;
        }
        let along = |c: f64| (self.r * c - s.rho) * (-s23) + dz * c23;
        let best = along(lo).max(along(hi));
        let need = if cone.cos() >= 0.0 {
            (hand - m) * cone.cos()
        } else {
            (hand + m) * cone.cos()
        };
        (need - 1e-9 - best).max(height)
    }

    /// Whether every configuration of the cells `cells` (each with its
    /// [`Target::excess`]) is ruled out, halving the undecided cells up to `depth` more
    /// times while `budget` cells remain to be looked at. The least missed cells are
    /// looked into first: a reachable target is found undecided soonest.
    fn rules_out_cells(
        &self,
        arm: &Arm,
        plane: bool,
        cells: &[(f64, Sample)],
        depth: u32,
        budget: &mut usize,
    ) -> bool {
        let mut open: Vec<&(f64, Sample)> = cells.iter().filter(|c| c.0 <= 0.0).collect();
        if open.is_empty() {
            return true;
        }
        if depth == 0 {
            return false;
        }
        open.sort_by(|a, b| a.0.total_cmp(&b.0));
        let hand = arm.geometry.hand().abs();
        let r5 = arm.all_limits()[4];
        let tilt = r5.0.abs().max(r5.1.abs());
        open.into_iter().all(|(_, s)| {
            if *budget < 4 {
                return false;
            }
            *budget -= 4;
            let quarters: Vec<(f64, Sample)> = s
                .quarters(arm, plane)
                .map(|c| (self.excess(&c, hand, tilt), c))
                .collect();
            self.rules_out_cells(arm, plane, &quarters, depth - 1, budget)
        })
    }
}

/// The least and greatest angle between the azimuth `a` and the azimuths of
/// `[lo, hi]` on the circle \[rad\], each at most π.
fn angular_span(a: f64, (lo, hi): (f64, f64)) -> (f64, f64) {
    if hi - lo >= TAU {
        return (0.0, PI);
    }
    let near = angular_distance(a, (lo, hi));
    // The farthest azimuth of the range is an end, or the opposite of `a` if inside.
    let far = if angular_distance(a + PI, (lo, hi)) == 0.0 {
        PI
    } else {
        angular_distance(a, (lo, lo)).max(angular_distance(a, (hi, hi)))
    };
    (near, far)
}

impl<'a> Reacher<'a> {
    /// The sampled grid: cells of at most 8° over the shoulder and elbow ranges.
    pub fn new(arm: &'a Arm, obstacles: &'a Obstacles) -> Reacher<'a> {
        let limits = arm.all_limits();
        let cells =
            |(lo, hi): (f64, f64)| (((hi - lo) / CELL_DEG.to_radians()).ceil() as usize).max(1);
        let (r2, r3) = (limits[1], limits[2]);
        let (n2, n3) = (cells(r2), cells(r3));
        let (h2, h3) = ((r2.1 - r2.0) / n2 as f64, (r3.1 - r3.0) / n3 as f64);
        let mut wrist = Vec::with_capacity(n2 * n3);
        for i in 0..n2 {
            for j in 0..n3 {
                let q = (r2.0 + (i as f64 + 0.5) * h2, r3.0 + (j as f64 + 0.5) * h3);
                wrist.extend(Sample::new(
                    arm,
                    obstacles.mounting_plane,
                    q,
                    (h2 / 2.0, h3 / 2.0),
                ));
            }
        }
        Reacher {
            arm,
            obstacles,
            wrist,
        }
    }

    /// Whether no configuration inside the limits can put the tool point on `p`, proved
    /// without the search: for every cell of the shoulder and elbow angles, the wrist
    /// pitch joint's places (about the yaw axis, inside the base's limits) stay farther
    /// than the hand length from `p`, or nearer, or the hand would have to tilt from the
    /// forearm more than the wrist pitch allows to reach the point's height (see the
    /// module notes). Undecided cells are halved up to nine times. Obstacles only rule
    /// out more, so `true` means unreachable whatever the obstacles; `false` decides
    /// nothing.
    pub fn rules_out(&self, p: &Vector3<f64>) -> bool {
        let yaw = self.arm.all_limits()[0];
        let (near, far) = angular_span(p.y.atan2(p.x), yaw);
        let target = Target {
            r: p.x.hypot(p.y),
            z: p.z,
            cos: (far.cos(), near.cos()),
        };
        let plane = self.obstacles.mounting_plane;
        let hand = self.arm.geometry.hand().abs();
        let r5 = self.arm.all_limits()[4];
        let tilt = r5.0.abs().max(r5.1.abs());
        let cells: Vec<(f64, Sample)> = self
            .wrist
            .iter()
            .map(|s| (target.excess(s, hand, tilt), *s))
            .collect();
        let mut budget = BUDGET;
        target.rules_out_cells(self.arm, plane, &cells, REFINEMENTS, &mut budget)
    }

    /// [`reachable`] at `p`.
    pub fn reach(&self, p: &Vector3<f64>, orientation: Orientation) -> Option<JointAngles> {
        let (arm, obstacles) = (self.arm, self.obstacles);
        let clear = |q: &JointAngles| obstacles.clear(&arm.joint_points(q));
        match orientation {
            Orientation::Any if self.rules_out(p) => None,
            // Most reachable points are reached with the wrist roll at 0 at one of a few
            // tool pitches (closed form, a microsecond each); the rest by the search.
            Orientation::Any => quick_pitches()
                .find_map(|phi| {
                    arm.ik_pitch(p, phi)
                        .valid()
                        .find(|s| clear(&s.q))
                        .map(|s| s.q)
                })
                .or_else(|| reach_point(arm, obstacles, p, Base::Limited, Clearance::Here).witness),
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
