//! Whether a point is reachable with some orientation: the position-only problem,
//! decided by solving for a configuration instead of sampling approach directions.
//!
//! The tool point depends on all five joints, but with the wrist roll q4 and the wrist
//! pitch q5 given, the closed-form positional IK ([`Arm::position_ik`]) gives the base,
//! shoulder and elbow that put the tool point on the target (up to four solutions). The
//! point is reachable when some (q4, q5) inside their limits has a solution with q1–q3
//! inside theirs and the links clear of the obstacles. That is a search over a 2-D box:
//!
//! 1. a grid of (q4, q5) over the two limit ranges, each point scored by the smallest
//!    *violation* of its solutions — the sum of the squares of how far outside its limits
//!    each joint is \[rad\] and how deep below the mounting plane each joint point is
//!    \[m\] (a box struck counts 1) — plus, where the triangle does not close, the square
//!    of how far the nearest configuration leaves the tool point from the target \[m\];
//! 2. a pattern search (eight directions, the step halved down to 1e-10 rad) from the
//!    grid's local minima, best first, stopping at the first configuration whose largest
//!    violation is at most [`TOLERANCE`].
//!
//! A configuration found is a witness: the answer "reachable" is proved by it (its FK puts
//! the tool point on the target to 1e-9 m). Near the boundary of the reachable set the
//! feasible (q4, q5) region shrinks to a point, and the pattern search walks the
//! violation down to it; a point a micrometre beyond the boundary has a least violation
//! that the search cannot bring to zero. The tests check the answer against an
//! independent 5-D solver on thousands of points near the boundary.

use std::f64::consts::TAU;

use arm::{Arm, JOINT_COUNT, JointAngles};
use nalgebra::Vector3;

use super::obstacles::Obstacles;

/// The largest violation a witness may have: joint-limit excess \[rad\], or depth below
/// the mounting plane \[m\]. 1e-9 rad moves the tool point by under a nanometre.
pub const TOLERANCE: f64 = 1e-9;

/// How hard the search works.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effort {
    /// Grid points over each wrist range.
    pub grid: usize,
    /// Grid points the pattern search starts from (the best ones).
    pub starts: usize,
    /// The finest step of the pattern search \[rad\].
    pub finest_step_rad: f64,
    /// The most moves of one pattern search (bounds the work of a point).
    pub max_moves: usize,
}

impl Effort {
    /// For one point in space (`reach --point`): 5° grid steps over a 180° range, 16
    /// starts, steps down to 1e-8 rad before the least-squares polish; a few milliseconds.
    pub const POINT: Effort = Effort {
        grid: 37,
        starts: 16,
        finest_step_rad: 1e-8,
        max_moves: 400,
    };
    /// For a cell centre of a map: a 13 × 13 grid and the least-squares polish from its
    /// best point, no pattern search: a fraction of a millisecond, enough to settle the
    /// cells at the edge of the sampled region (a map cell is millimetres wide; a point
    /// query uses [`Effort::POINT`]).
    pub const CELL: Effort = Effort {
        grid: 13,
        starts: 1,
        finest_step_rad: 1e-7,
        max_moves: 0,
    };
}

/// What the base angle must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Base {
    /// The base is inside its limits (a point in space: its azimuth is given).
    Limited,
    /// The base may take any angle (a cell of the arm's plane swept over the azimuths).
    Free,
}

/// How the links must clear the obstacles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Clearance {
    /// Clear where they are.
    Here,
    /// Clear at every azimuth (the boxes swept about the yaw axis): what a cell of the
    /// map may claim for the whole ring it stands for.
    EveryAzimuth,
}

/// The answer for one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointReach {
    /// A configuration that reaches the point inside every limit and clear of the
    /// obstacles (violation ≤ [`TOLERANCE`]), if one was found.
    pub witness: Option<JointAngles>,
    /// The least violation found: 0 (or below [`TOLERANCE`]) with a witness; otherwise
    /// how far the best configuration is from being valid (see the module notes).
    pub least_violation: f64,
}

/// `a` moved by whole turns to lie in or nearest to `[lo, hi]`, then clamped into it.
fn clamp_circular(a: f64, (lo, hi): (f64, f64)) -> f64 {
    let best = (-1..=1)
        .map(|k| a + f64::from(k) * TAU)
        .min_by(|x, y| excess(*x, (lo, hi)).total_cmp(&excess(*y, (lo, hi))))
        .unwrap_or(a);
    best.clamp(lo, hi)
}

/// How far the angle `a` is outside `[lo, hi]` on the circle \[rad\].
fn excess(a: f64, (lo, hi): (f64, f64)) -> f64 {
    (-1..=1)
        .map(|k| {
            let x = a + f64::from(k) * TAU;
            (lo - x).max(x - hi).max(0.0)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A point of the search: the squared and the largest violation of its best solution.
#[derive(Clone, Copy)]
struct Scored {
    sum: f64,
    worst: f64,
    /// The configuration: on the target when `exact`, otherwise the nearest one found.
    q: Option<JointAngles>,
    exact: bool,
}

impl Scored {
    fn witness(&self) -> bool {
        self.exact && self.q.is_some() && self.worst <= TOLERANCE
    }
}

struct Problem<'a> {
    arm: &'a Arm,
    obstacles: &'a Obstacles,
    /// The boxes alone (the plane is scored by depth).
    boxes: Obstacles,
    target: Vector3<f64>,
    base: Base,
    clearance: Clearance,
}

impl Problem<'_> {
    /// The violation of a full configuration: the sum of the squares of every joint's
    /// excess beyond its limits \[rad\] and of every joint point's depth below the
    /// mounting plane \[m\] (smooth where it is small, so that the search does not stall
    /// on the ridge where two excesses are equal), and the largest of them.
    fn violation(&self, q: &JointAngles) -> (f64, f64) {
        let limits = self.arm.all_limits();
        let first = match self.base {
            Base::Limited => 0,
            Base::Free => 1,
        };
        let (mut sum, mut worst) = (0.0, 0.0f64);
        let mut add = |e: f64| {
            if e > 0.0 {
                sum += e * e;
                worst = worst.max(e);
            }
        };
        for i in first..JOINT_COUNT {
            add(excess(q[i], limits[i]));
        }
        let points = self.arm.joint_points(q);
        if self.obstacles.mounting_plane {
            for p in &points {
                add(-p.z);
            }
        }
        if !self.boxes.boxes.is_empty() {
            let clear = match self.clearance {
                Clearance::Here => self.boxes.clear(&points),
                Clearance::EveryAzimuth => self.boxes.clear_at_every_azimuth(&points),
            };
            if !clear {
                add(1.0);
            }
        }
        (sum, worst)
    }

    /// The best configuration at wrist angles (q4, q5): of the four branches of the
    /// positional IK (each, where the triangle does not close, the configuration that
    /// brings the point nearest), the one with the least squared violation plus squared
    /// distance from the target \[m\], so that the search walks from where the triangle
    /// does not close to where it does (the outer and inner edges of the workspace, where
    /// the wrist's few degrees of freedom decide).
    fn at(&self, q4: f64, q5: f64) -> Scored {
        let mut best = Scored {
            sum: f64::INFINITY,
            worst: f64::INFINITY,
            q: None,
            exact: false,
        };
        for s in self.arm.position_ik_closest(&self.target, q4, q5, 0.0) {
            let q = [s[0], s[1], s[2], q4, q5];
            let miss = (self.arm.tool_pose(&q).translation.vector - self.target).norm();
            let (sum, worst) = self.violation(&q);
            let sum = sum + miss * miss;
            if sum < best.sum {
                best = Scored {
                    sum,
                    worst: worst.max(miss),
                    q: Some(q),
                    exact: miss < 1e-10,
                };
            }
        }
        best
    }

    /// Damped least squares on all five joints from `start`, each step projected onto
    /// the limit box with the joints that sit on a limit and are pushed past it taken out
    /// of the step: moves a configuration whose limits are met onto the target, or one
    /// slightly outside its limits back inside while the others make up for it. Ends at a
    /// witness when the tool point is within 1e-10 m of the target, the limits met and
    /// the links clear.
    fn polish(&self, start: &Scored) -> Scored {
        let Some(q0) = start.q else {
            return *start;
        };
        let limits = self.arm.all_limits();
        let first = match self.base {
            Base::Limited => 0,
            Base::Free => 1,
        };
        let mut q = q0;
        for i in first..JOINT_COUNT {
            q[i] = clamp_circular(q[i], limits[i]);
        }
        let miss_of = |q: &JointAngles| self.target - self.arm.tool_pose(q).translation.vector;
        let mut e = miss_of(&q);
        // Levenberg–Marquardt damping: a step is taken only when it brings the point
        // nearer (a stretched arm's Jacobian is near singular, and undamped steps fly off).
        let mut lambda = 1e-6;
        for _ in 0..100 {
            if e.norm() < 1e-12 {
                break;
            }
            let mut j = self.arm.jacobian(&q).position;
            // Joints on a limit that the unconstrained step would push past it.
            let gradient = j.transpose() * e;
            for i in first..JOINT_COUNT {
                let (lo, hi) = limits[i];
                if (q[i] <= lo && gradient[i] < 0.0) || (q[i] >= hi && gradient[i] > 0.0) {
                    j.column_mut(i).fill(0.0);
                }
            }
            let mut taken = false;
            while lambda < 1e3 {
                let jjt = j * j.transpose() + nalgebra::Matrix3::identity() * lambda;
                let Some(inv) = jjt.try_inverse() else {
                    lambda *= 10.0;
                    continue;
                };
                let dq = j.transpose() * (inv * e);
                let mut next = q;
                for i in 0..JOINT_COUNT {
                    next[i] += dq[i];
                    if i >= first {
                        next[i] = next[i].clamp(limits[i].0, limits[i].1);
                    }
                }
                let en = miss_of(&next);
                if en.norm() < e.norm() {
                    (q, e) = (next, en);
                    lambda = (lambda / 10.0).max(1e-15);
                    taken = true;
                    break;
                }
                lambda *= 10.0;
            }
            if !taken {
                break;
            }
        }
        let miss = (self.arm.tool_pose(&q).translation.vector - self.target).norm();
        let (sum, worst) = self.violation(&q);
        if miss < 1e-10 && worst <= TOLERANCE {
            Scored {
                sum,
                worst,
                q: Some(q),
                exact: true,
            }
        } else {
            *start
        }
    }
}

/// Decides whether the tool point can be put on `target` (base frame \[m\]) with some
/// orientation, inside the limits and clear of `obstacles`. See the module notes.
///
/// ```
/// use planning::workspace::{Base, Clearance, Obstacles, reach_point};
/// let arm = arm::Arm::nominal();
/// let q = [0.3, -0.6, -1.2, 0.1, -0.9];
/// let p = arm.tool_pose(&q).translation.vector;
/// let none = Obstacles::default();
/// let found = reach_point(&arm, &none, &p, Base::Limited, Clearance::Here);
/// let w = found.witness.unwrap();
/// assert!((arm.tool_pose(&w).translation.vector - p).norm() < 1e-9);
/// let far = nalgebra::Vector3::new(2.0, 0.0, 0.2);
/// assert!(reach_point(&arm, &none, &far, Base::Limited, Clearance::Here).witness.is_none());
/// ```
pub fn reach_point(
    arm: &Arm,
    obstacles: &Obstacles,
    target: &Vector3<f64>,
    base: Base,
    clearance: Clearance,
) -> PointReach {
    reach_point_with(arm, obstacles, target, base, clearance, Effort::POINT)
}

/// [`reach_point`] with a chosen [`Effort`].
pub fn reach_point_with(
    arm: &Arm,
    obstacles: &Obstacles,
    target: &Vector3<f64>,
    base: Base,
    clearance: Clearance,
    effort: Effort,
) -> PointReach {
    let problem = Problem {
        arm,
        obstacles,
        boxes: Obstacles {
            mounting_plane: false,
            boxes: obstacles.boxes.clone(),
        },
        target: *target,
        base,
        clearance,
    };
    let limits = arm.all_limits();
    let (r4, r5) = (limits[3], limits[4]);
    let at = |i: usize, n: usize, (lo, hi): (f64, f64)| {
        lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64
    };
    let mut scored: Vec<(Scored, f64, f64)> = Vec::with_capacity(effort.grid * effort.grid);
    for i in 0..effort.grid {
        for j in 0..effort.grid {
            let (q4, q5) = (at(i, effort.grid, r4), at(j, effort.grid, r5));
            let here = problem.at(q4, q5);
            if here.witness() {
                return PointReach {
                    witness: here.q,
                    least_violation: here.worst,
                };
            }
            scored.push((here, q4, q5));
        }
    }
    // The starts: the grid's local minima (each basin of the violation once), best first;
    // then the best of the rest.
    let n = effort.grid;
    let local_min = |k: usize| {
        let (i, j) = (k / n, k % n);
        (i.saturating_sub(1)..(i + 2).min(n)).all(|a| {
            (j.saturating_sub(1)..(j + 2).min(n))
                .all(|b| (a, b) == (i, j) || scored[a * n + b].0.sum >= scored[k].0.sum)
        })
    };
    let mut order: Vec<usize> = (0..scored.len()).collect();
    order.sort_by(|&a, &b| {
        local_min(b)
            .cmp(&local_min(a))
            .then(scored[a].0.sum.total_cmp(&scored[b].0.sum))
    });
    let scored: Vec<(Scored, f64, f64)> = order.into_iter().map(|k| scored[k]).collect();
    let cells = (effort.grid.max(2) - 1) as f64;
    let step0 = ((r4.1 - r4.0) / cells).max((r5.1 - r5.0) / cells);
    let mut least = f64::INFINITY;
    for &(start, q4, q5) in scored.iter().take(effort.starts) {
        let polished = problem.polish(&start);
        if polished.witness() {
            return PointReach {
                witness: polished.q,
                least_violation: polished.worst,
            };
        }
        let end = pattern_search(&problem, (r4, r5), (q4, q5), start, step0, effort);
        let end = problem.polish(&end);
        if end.witness() {
            return PointReach {
                witness: end.q,
                least_violation: end.worst,
            };
        }
        least = least.min(end.worst);
    }
    PointReach {
        witness: None,
        least_violation: least,
    }
}

/// Walks (q4, q5) inside the wrist box down the violation: eight directions, the step
/// halved when none improves, until a witness or the finest step.
fn pattern_search(
    problem: &Problem<'_>,
    (r4, r5): ((f64, f64), (f64, f64)),
    start: (f64, f64),
    at_start: Scored,
    step0: f64,
    effort: Effort,
) -> Scored {
    const D: f64 = std::f64::consts::FRAC_1_SQRT_2;
    const DIRS: [(f64, f64); 8] = [
        (1.0, 0.0),
        (-1.0, 0.0),
        (0.0, 1.0),
        (0.0, -1.0),
        (D, D),
        (-D, D),
        (D, -D),
        (-D, -D),
    ];
    let (mut x, mut best) = (start, at_start);
    let mut step = step0 / 2.0;
    let mut moves = 0;
    while step >= effort.finest_step_rad && !best.witness() && moves < effort.max_moves {
        moves += 1;
        let mut improved = false;
        for (dx, dy) in DIRS {
            let y = (
                (x.0 + dx * step).clamp(r4.0, r4.1),
                (x.1 + dy * step).clamp(r5.0, r5.1),
            );
            let here = problem.at(y.0, y.1);
            if here.sum < best.sum {
                (x, best) = (y, here);
                improved = true;
                break;
            }
        }
        step = if improved {
            // Longer steps again after a success: valleys are followed faster.
            (step * 1.5).min(step0)
        } else {
            step / 2.0
        };
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn excess_is_circular_distance_to_the_interval() {
        assert_eq!(excess(0.5, (0.0, 1.0)), 0.0);
        assert!((excess(1.5, (0.0, 1.0)) - 0.5).abs() < 1e-15);
        // 3.1 and −3.1 are 0.083 rad apart across ±π.
        assert!((excess(-3.1, (2.0, 3.1)) - (TAU - 6.2)).abs() < 1e-12);
        assert!(excess(PI, (-1.0, 1.0)) > 2.0);
    }
}
