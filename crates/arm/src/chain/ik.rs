//! Closed-form inverse kinematics of a pitch–roll arm: the tool point, the approach's
//! angle in the arm's vertical plane and the roll about it (five constraints, five
//! joints), every branch returned and judged against the limits.
//!
//! The steps, on the ideal model ([`Structure`]):
//! 1. the roll ψ fixes the hand: the tool point's offset from the wrist pitch joint, and so
//!    its sideways offset d from the pan axis;
//! 2. the pan puts the tool point at d beside the arm's plane: forward coordinate
//!    X = ±√(ρ² − d²) (front and back branches), pan = azimuth − atan2(d, X);
//! 3. the approach angle α fixes the sum of the pitches, σ = α₀ − α, and so the wrist pitch
//!    joint, hand-length back from the tool point;
//! 4. the shoulder and elbow reach the wrist pitch joint as a planar two-link chain (elbow
//!    up and down), the wrist pitch takes the rest of σ.
//!
//! A Newton step on the exact chain then moves q1..q4 until the tool point and the
//! approach's angle in the plane are the URDF's to 1e-12 (the ideal model is a few
//! micrometres off where the URDF rounds its angles).

use nalgebra::{Matrix4, Vector3, Vector4};
use serde::Serialize;

use super::structure::Structure;
use super::{CHAIN_JOINTS, ChainAngles, ChainArm};
use crate::ik::{Elbow, Reach, Yaw};

/// What the approach must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ApproachTarget {
    /// Its angle above the horizontal in the arm's plane, from the direction the arm faces
    /// \[rad\]; −π/2 points the gripper down.
    Pitch(f64),
    /// A direction in the base frame (unit); the part across the arm's plane, which a
    /// pitch–roll wrist cannot give, is dropped and its angle reported.
    Direction(Vector3<f64>),
}

/// One branch: which way the arm faces the target and where the elbow is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct ChainBranch {
    /// Front: the arm faces the target; back: it reaches back over itself.
    pub yaw: Yaw,
    /// Elbow above or below the line from the shoulder to the wrist pitch joint.
    pub elbow: Elbow,
}

impl std::fmt::Display for ChainBranch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let yaw = match self.yaw {
            Yaw::Front => "front",
            Yaw::Back => "back",
        };
        let elbow = match self.elbow {
            Elbow::Up => "elbow-up",
            Elbow::Down => "elbow-down",
        };
        write!(f, "{yaw}/{elbow}")
    }
}

/// How far one joint lies outside its limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChainViolation {
    /// The joint, 0-based in chain order.
    pub joint: usize,
    /// Distance outside the nearer limit \[rad\], > 0.
    pub by_rad: f64,
}

/// One solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChainIkSolution {
    /// Its branch.
    pub branch: ChainBranch,
    /// The joint angles \[rad\] (URDF joint positions), each wrapped by 2π into its limits
    /// where that is possible.
    pub q: ChainAngles,
    /// The worst limit violation, `None` when the solution is valid.
    pub violation: Option<ChainViolation>,
    /// The approach the exact chain gives (unit); for a branch left unrefined
    /// (`residual_m` is `None`), the ideal model's: the approach asked, in the plane.
    pub approach: [f64; 3],
    /// The angle between the approach asked for and its projection on the arm's plane
    /// \[rad\] (0 for a pitch).
    pub off_plane_rad: f64,
    /// The angle between the approach asked for and the approach given \[rad\].
    pub approach_error_rad: f64,
    /// |FK(q) − target| on the exact chain \[m\], at most 1e-9; `None` for a branch
    /// outside its limits by more than 1e-3 rad, which is the ideal model's solution
    /// (micrometres from the exact chain's: the Newton step is spent on branches that can
    /// be used).
    pub residual_m: Option<f64>,
    /// The tool point lies on the pan axis: the pan is free (set to 0 or π).
    pub yaw_singular: bool,
}

impl ChainIkSolution {
    /// Whether every joint lies inside its limits.
    pub fn is_valid(&self) -> bool {
        self.violation.is_none()
    }
}

/// The outcome of an IK call.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum ChainIkStatus {
    /// At least one branch lies inside every limit.
    Solved,
    /// Every branch breaks a limit; this one breaks it least.
    LimitBlocked {
        /// The branch that breaks its limits least.
        branch: ChainBranch,
        /// Its worst violation.
        least: ChainViolation,
    },
    /// No branch exists.
    OutOfReach {
        /// By how much.
        reach: Reach,
    },
}

/// All branches of one call (at most four, no allocation).
#[derive(Debug, Clone, Copy)]
pub struct ChainIkSolutions {
    items: [Option<ChainIkSolution>; 4],
    len: usize,
    reach: Reach,
    /// The pan axis was nearer than the hand's sideways offset (`d > ρ`).
    near_pan: Option<f64>,
}

impl Default for ChainIkSolutions {
    fn default() -> ChainIkSolutions {
        ChainIkSolutions {
            items: [None; 4],
            len: 0,
            reach: Reach::Reachable,
            near_pan: None,
        }
    }
}

impl ChainIkSolutions {
    /// The branches found.
    pub fn iter(&self) -> impl Iterator<Item = &ChainIkSolution> {
        self.items[..self.len].iter().flatten()
    }

    /// The branches inside every limit.
    pub fn valid(&self) -> impl Iterator<Item = &ChainIkSolution> {
        self.iter().filter(|s| s.is_valid())
    }

    /// How many branches were found.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no branch was found.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The valid branch whose joints are nearest `q` (largest joint change least), if any.
    pub fn nearest_valid(&self, q: &ChainAngles) -> Option<&ChainIkSolution> {
        let cost = |s: &ChainIkSolution| {
            s.q.iter()
                .zip(q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        self.valid().min_by(|a, b| cost(a).total_cmp(&cost(b)))
    }

    /// The status: solved, blocked by limits (the least violation), or out of reach.
    pub fn status(&self) -> ChainIkStatus {
        if self.valid().next().is_some() {
            return ChainIkStatus::Solved;
        }
        let least = self
            .iter()
            .filter_map(|s| s.violation.map(|v| (s.branch, v)))
            .min_by(|a, b| a.1.by_rad.total_cmp(&b.1.by_rad));
        match least {
            Some((branch, least)) => ChainIkStatus::LimitBlocked { branch, least },
            None => ChainIkStatus::OutOfReach {
                reach: match self.near_pan {
                    Some(inside_m) => Reach::TooNear { inside_m },
                    None => self.reach,
                },
            },
        }
    }

    /// Keeps only the branches for which `keep` holds.
    pub fn retain(&mut self, keep: impl Fn(&ChainIkSolution) -> bool) {
        let kept: Vec<ChainIkSolution> = self.iter().copied().filter(|s| keep(s)).collect();
        self.items = [None; 4];
        self.len = 0;
        for s in kept {
            self.push(s);
        }
    }

    /// Whether the target was nearer the pan axis than the hand's sideways offset.
    pub fn too_near_pan_axis(&self) -> bool {
        self.near_pan.is_some()
    }

    fn push(&mut self, s: ChainIkSolution) {
        if self.len < self.items.len() {
            self.items[self.len] = Some(s);
            self.len += 1;
        }
    }

    /// Keeps the reach nearest to reachable.
    fn note_reach(&mut self, r: Reach) {
        let size = |r: &Reach| match *r {
            Reach::Reachable => 0.0,
            Reach::TooFar { beyond_m } => beyond_m,
            Reach::TooNear { inside_m } => inside_m,
        };
        if matches!(self.reach, Reach::Reachable) || size(&r) < size(&self.reach) {
            self.reach = r;
        }
    }
}

impl std::fmt::Display for ChainIkStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChainIkStatus::Solved => write!(f, "solved"),
            ChainIkStatus::LimitBlocked { branch, least } => write!(
                f,
                "blocked by joint limits: every branch breaks one; the least is {branch}, \
                 joint {} by {:.3} deg",
                least.joint + 1,
                least.by_rad.to_degrees()
            ),
            ChainIkStatus::OutOfReach {
                reach: Reach::TooFar { beyond_m },
            } => write!(
                f,
                "out of reach: the wrist pitch joint would be {beyond_m:.4} m beyond the \
                 stretched arm"
            ),
            ChainIkStatus::OutOfReach {
                reach: Reach::TooNear { inside_m },
            } => write!(
                f,
                "out of reach: {inside_m:.4} m too close (to the pan axis, or to the shoulder \
                 for the folded arm)"
            ),
            ChainIkStatus::OutOfReach {
                reach: Reach::Reachable,
            } => write!(f, "out of reach"),
        }
    }
}

/// Below this horizontal distance from the pan axis \[m\] the pan is undetermined.
const PAN_SINGULAR_TOL_M: f64 = 1e-12;
/// The Newton step stops when the tool point is this close \[m\] and the approach this
/// close to its plane \[rad\] (a tenth of what a branch must meet).
const POLISH_TOL: f64 = 1e-10;
/// How far the ideal model may be from the exact chain \[m\]: the URDFs' rounding of π/2
/// to 1.5708 moves the tool point by micrometres (the tests measure the branches left
/// unrefined: at most 2.4 µm on the SO-101, 5.2 µm on the SO-100); near the edges of the
/// reach the Newton step is tried within this slack, a hundred times that.
const IDEAL_SLACK_M: f64 = 5e-4;
/// A branch outside its limits by more than this \[rad\] keeps the ideal model's solution
/// (the Newton step moves angles by about 1e-5 rad).
const REFINE_WITHIN_RAD: f64 = 1e-3;
/// A branch whose tool point the exact chain misses by more \[m\] is not one.
const ACCEPT_M: f64 = 1e-9;
/// How far from the fold the Newton step starts when the tool point is within the ideal
/// model's slack of the cylinder |d| round the pan axis \[m\].
const NEAR_PAN_AXIS_M: f64 = 1e-4;
/// The elbow angle the Newton step starts from at a stretched or folded ideal arm \[rad\].
const NEAR_STRAIGHT: f64 = 1e-3;
/// How many times a step that makes things worse is halved before the Newton step stops.
const POLISH_HALVINGS: i32 = 8;
/// The damping of the Newton step \[m²\] (negligible unless J loses rank).
const POLISH_DAMPING: f64 = 1e-16;
/// Newton steps at most (one is enough for the URDFs' rounding; a pose near a straight
/// elbow takes a few more).
const POLISH_STEPS: usize = 40;

fn wrap_pi(a: f64) -> f64 {
    if a > -std::f64::consts::PI && a <= std::f64::consts::PI {
        return a;
    }
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + std::f64::consts::TAU
    } else {
        w
    }
}

/// The `(sin, cos)` of a − b from those of a and b.
#[inline]
fn sub((sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> (f64, f64) {
    (sa * cb - ca * sb, ca * cb + sa * sb)
}

/// The `(sin, cos)` of an angle turned by `d` to `to`, from its `(s, c)`: by the angle
/// sum with the series of `d` where |d| < 1e-3 (exact to 1e-20, no call), else directly.
#[inline]
fn turned((s, c): (f64, f64), d: f64, to: f64) -> (f64, f64) {
    if d.abs() < 1e-3 {
        let d2 = d * d;
        let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
        let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0);
        (s * cd + c * sd, c * cd - s * sd)
    } else {
        to.sin_cos()
    }
}

/// The angle between two unit vectors \[rad\]: |a × b| itself below 1e-4 (where it
/// differs from the angle by less than 2e-13 rad), else by atan2.
fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let c = a.cross(b);
    let s = c.norm();
    let d = a.dot(b);
    if s < 1e-4 && d > 0.0 { s } else { s.atan2(d) }
}

impl Structure {
    /// Wrist pitch joint → tool point at zero pan and pitch, the roll joint at the angle
    /// whose `(sin, cos)` is given.
    pub(super) fn hand_at_roll(&self, (s_psi, c_psi): (f64, f64)) -> Vector3<f64> {
        let (ax, az) = self.approach0;
        let a = Vector3::new(ax, 0.0, az);
        let r = Vector3::new(
            self.roll_to_tool.x,
            self.roll_to_tool.l,
            self.roll_to_tool.z,
        );
        let (s, c) = (self.s_roll * s_psi, c_psi);
        let rolled = r * c + a.cross(&r) * s + a * (a.dot(&r) * (1.0 - c));
        Vector3::new(
            self.wrist_to_roll.x,
            self.wrist_to_roll.l,
            self.wrist_to_roll.z,
        ) + rolled
    }
}

impl ChainArm {
    /// Every branch for the tool point `p` \[m\], the approach `target` and the roll joint
    /// at `roll` \[rad\].
    pub fn ik(&self, p: &Vector3<f64>, target: ApproachTarget, roll: f64) -> ChainIkSolutions {
        let mut out = ChainIkSolutions::default();
        self.ik_into(p, target, roll, &mut out);
        out
    }

    /// [`ChainArm::ik`] into a caller's buffer (cleared first).
    pub fn ik_into(
        &self,
        p: &Vector3<f64>,
        target: ApproachTarget,
        roll: f64,
        out: &mut ChainIkSolutions,
    ) {
        *out = ChainIkSolutions::default();
        let s = &self.structure;
        let roll_trig = roll.sin_cos();
        let v = s.hand_at_roll(roll_trig);
        let d = s.wrist_lateral + v.y;
        let (hx, hy) = (p.x - s.pan_xy[0], p.y - s.pan_xy[1]);
        let rho2 = hx * hx + hy * hy;
        let rho = rho2.sqrt();
        // Within the ideal model's slack of the cylinder |d| round the pan axis, the exact
        // chain may still reach: start on it and let the Newton step decide.
        if rho < d.abs() - IDEAL_SLACK_M {
            out.near_pan = Some(d.abs() - rho);
            return;
        }
        // On the cylinder the pan's fold makes the Newton step blind across it: start a
        // little off it.
        let x_exact = (rho2 - d * d).max(0.0).sqrt();
        let near_fold = rho < d.abs() + IDEAL_SLACK_M && x_exact < NEAR_PAN_AXIS_M;
        let x0 = if near_fold { NEAR_PAN_AXIS_M } else { x_exact };
        let yaw_singular = rho < PAN_SINGULAR_TOL_M;
        let up = Vector3::z();
        // Angles are carried as (sin, cos) and combined by the angle sums: the only
        // calls are one sin_cos for the pitch and one atan2 per angle given back.
        let pitch_trig = match target {
            ApproachTarget::Pitch(a) => a.sin_cos(),
            ApproachTarget::Direction(_) => (0.0, 1.0),
        };
        let (l1, _) = s.upper;
        let (l2, _) = s.forearm;
        for (yaw, x) in [(Yaw::Front, x0), (Yaw::Back, -x0)] {
            // θ = azimuth of the target − azimuth of the hand at zero pan.
            let (st, ct) = if yaw_singular {
                (0.0, if yaw == Yaw::Front { 1.0 } else { -1.0 })
            } else {
                // |hv| is ρ, but where the start is moved off the pan's fold.
                let hv = s.e_f * x + s.e_l * d;
                let n = hv.norm();
                sub((hy / rho, hx / rho), (hv.y / n, hv.x / n))
            };
            let theta = st.atan2(ct);
            let rot =
                |v: &Vector3<f64>| Vector3::new(ct * v.x - st * v.y, st * v.x + ct * v.y, v.z);
            let (ef, el) = (rot(&s.e_f), rot(&s.e_l));
            let (sa, ca, asked, off_plane) = match target {
                ApproachTarget::Pitch(_) => (pitch_trig.0, pitch_trig.1, None, 0.0),
                ApproachTarget::Direction(u) => {
                    let (along, upward) = (u.dot(&ef), u.z);
                    // Bounded lengths (a unit vector's parts): no need for hypot's guards.
                    let norm = (along * along + upward * upward).sqrt();
                    let (sa, ca) = if norm > 0.0 {
                        (upward / norm, along / norm)
                    } else {
                        (0.0, 1.0)
                    };
                    (sa, ca, Some(u), u.dot(&el).abs().min(1.0).asin())
                }
            };
            let t = ef * ca + up * sa;
            // σ = α₀ − α: the sum of the three pitches.
            let (ss, cs) = sub((s.approach0.1, s.approach0.0), (sa, ca));
            let (hx_r, hz_r) = (v.x * cs + v.z * ss, -v.x * ss + v.z * cs);
            let (dx, dz) = (x - hx_r - s.shoulder.x, p.z - hz_r - s.shoulder.z);
            let dd = (dx * dx + dz * dz).sqrt();
            let mut c = (dx * dx + dz * dz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
            // Within the ideal model's slack of the stretched or folded arm, the exact
            // chain may still reach: start just off the straight (or folded) elbow, where
            // the Newton step can turn it, and let the step decide.
            let stretched = (dd - (l1 + l2)).abs() < IDEAL_SLACK_M;
            let folded = (dd - (l1 - l2).abs()).abs() < IDEAL_SLACK_M;
            let clamped = if stretched || folded {
                c.clamp(-NEAR_STRAIGHT.cos(), NEAR_STRAIGHT.cos())
            } else {
                c
            };
            // A start moved off a fold is not the ideal model's solution: always refined.
            let nudged = clamped != c || near_fold;
            c = clamped;
            if c > 1.0 {
                out.note_reach(Reach::TooFar {
                    beyond_m: dd - (l1 + l2),
                });
                continue;
            }
            if c < -1.0 {
                out.note_reach(Reach::TooNear {
                    inside_m: (l1 - l2).abs() - dd,
                });
                continue;
            }
            let facing = if dx < 0.0 { -1.0 } else { 1.0 };
            let to_wrist = if dd > 0.0 {
                (dz / dd, dx / dd)
            } else {
                (0.0, 1.0)
            };
            let sd0 = (1.0 - c * c).max(0.0).sqrt();
            for sd in [sd0, -sd0] {
                // The elbow angle δ (cos δ = c); the upper arm's direction A1.
                let (ex, ez) = (l1 + l2 * c, l2 * sd);
                let en = (ex * ex + ez * ez).sqrt();
                let a1 = sub(to_wrist, (ez / en, ex / en));
                let t2 = sub(s.upper_trig, a1);
                let t3 = sub(s.bend_trig, (sd, c));
                let t4 = sub(sub((ss, cs), t2), t3);
                let cross = dx * a1.0 - dz * a1.1;
                let elbow = if cross * facing > 0.0 {
                    Elbow::Up
                } else {
                    Elbow::Down
                };
                let [k2, k3, k4] = s.s_pitch;
                let mut q = [
                    s.s_pan * theta,
                    k2 * t2.0.atan2(t2.1),
                    k3 * t3.0.atan2(t3.1),
                    k4 * t4.0.atan2(t4.1),
                    roll,
                ];
                let trig = [
                    (s.s_pan * st, ct),
                    (k2 * t2.0, t2.1),
                    (k3 * t3.0, t3.1),
                    (k4 * t4.0, t4.1),
                    roll_trig,
                ];
                let mut ideal = q;
                if !nudged
                    && let Some(v) = self.judge(&mut ideal)
                    && v.by_rad > REFINE_WITHIN_RAD
                {
                    out.push(ChainIkSolution {
                        branch: ChainBranch { yaw, elbow },
                        q: ideal,
                        violation: Some(v),
                        approach: [t.x, t.y, t.z],
                        off_plane_rad: off_plane,
                        approach_error_rad: asked.map_or(0.0, |u| angle_between(&u, &t)),
                        residual_m: None,
                        yaw_singular,
                    });
                    continue;
                }
                let (residual_m, a, across) = self.polish(&mut q, trig, p, (sa, ca));
                if residual_m.is_nan()
                    || residual_m > ACCEPT_M
                    || across.is_nan()
                    || across > ACCEPT_M
                {
                    // The ideal model reached where the exact chain does not (at the edge
                    // of the reach, by micrometres): no branch.
                    out.note_reach(Reach::TooFar {
                        beyond_m: residual_m,
                    });
                    continue;
                }
                let violation = self.judge(&mut q);
                out.push(ChainIkSolution {
                    branch: ChainBranch { yaw, elbow },
                    q,
                    violation,
                    approach: [a.x, a.y, a.z],
                    off_plane_rad: off_plane,
                    approach_error_rad: angle_between(&asked.unwrap_or(t), &a),
                    residual_m: Some(residual_m),
                    yaw_singular,
                });
            }
        }
    }

    /// Newton steps on q1..q4 of the exact chain toward the tool point `p` with the
    /// approach at the angle whose `(sin, cos)` is `alpha` in the arm's plane (the plane
    /// the pan q1 gives), from `q` whose `(sin, cos)` are `trig`; returns the tool point's
    /// final distance from `p` \[m\], the approach there and the sine of its angle from
    /// the plane asked for.
    fn polish(
        &self,
        q: &mut ChainAngles,
        mut trig: [(f64, f64); CHAIN_JOINTS],
        p: &Vector3<f64>,
        (sa, ca): (f64, f64),
    ) -> (f64, Vector3<f64>, f64) {
        let s = &self.structure;
        let s_roll = s.roll_outward();
        // The best point seen: its merit, angles, distance and approach.
        let mut best = (f64::INFINITY, *q, f64::NAN, Vector3::zeros(), f64::NAN);
        let mut at = *q;
        let mut last = [0.0; 4];
        let mut halvings = 0;
        for step in 0..=POLISH_STEPS {
            let f = self.compiled.frames_trig(&trig);
            let tool = f.tool.1;
            let a = f.axes[CHAIN_JOINTS - 1] * s_roll;
            // The normal, in the plane, of the approach asked for; it turns with the pan.
            let (st, ct) = (s.s_pan * trig[0].0, trig[0].1);
            let ef = Vector3::new(
                ct * s.e_f.x - st * s.e_f.y,
                st * s.e_f.x + ct * s.e_f.y,
                0.0,
            );
            let el = Vector3::new(
                ct * s.e_l.x - st * s.e_l.y,
                st * s.e_l.x + ct * s.e_l.y,
                0.0,
            );
            let n = (ef * ca + Vector3::z() * sa).cross(&el);
            let e = tool - p;
            let r = Vector4::new(e.x, e.y, e.z, a.dot(&n));
            let merit = r.norm();
            if merit.is_nan() || merit >= best.0 {
                // Worse (near a singularity the full step overshoots): back to the best
                // point, half as far along the step taken from it.
                halvings += 1;
                if halvings > POLISH_HALVINGS {
                    break;
                }
                let scale = 0.5f64.powi(halvings);
                for i in 0..4 {
                    at[i] = best.1[i] + last[i] * scale;
                    trig[i] = at[i].sin_cos();
                }
                continue;
            }
            halvings = 0;
            best = (merit, at, e.norm(), a, r.w.abs());
            if e.norm() <= POLISH_TOL && r.w.abs() <= POLISH_TOL || step == POLISH_STEPS {
                break;
            }
            let dn = Vector3::z().cross(&n) * s.s_pan;
            let mut j = Matrix4::zeros();
            for i in 0..4 {
                let w = f.axes[i];
                let dp = w.cross(&(tool - f.links[i].1));
                let da = w.cross(&a).dot(&n) + if i == 0 { a.dot(&dn) } else { 0.0 };
                j[(0, i)] = dp.x;
                j[(1, i)] = dp.y;
                j[(2, i)] = dp.z;
                j[(3, i)] = da;
            }
            // Damped least squares: Newton's step where J is well conditioned, a short
            // one along a direction it nearly loses (the elbow straight).
            let jt = j.transpose();
            let normal = jt * j + Matrix4::identity() * POLISH_DAMPING;
            let Some(dq) = normal.cholesky().map(|c| c.solve(&(-(jt * r)))) else {
                break;
            };
            for i in 0..4 {
                at[i] += dq[i];
                trig[i] = turned(trig[i], dq[i], at[i]);
                last[i] = dq[i];
            }
        }
        *q = best.1;
        (best.2, best.3, best.4)
    }

    /// Wraps each angle by 2π into its limits where possible; the worst violation left.
    fn judge(&self, q: &mut ChainAngles) -> Option<ChainViolation> {
        let mut worst: Option<ChainViolation> = None;
        for (i, (a, &(lo, hi))) in q.iter_mut().zip(self.limits()).enumerate() {
            *a = wrap_pi(*a);
            let mut best = *a;
            let mut by = (lo - *a).max(*a - hi).max(0.0);
            for k in [-1.0, 1.0] {
                let b = *a + k * std::f64::consts::TAU;
                let o = (lo - b).max(b - hi).max(0.0);
                if o < by {
                    best = b;
                    by = o;
                }
            }
            *a = best;
            if by > 0.0 && worst.is_none_or(|w| by > w.by_rad) {
                worst = Some(ChainViolation {
                    joint: i,
                    by_rad: by,
                });
            }
        }
        worst
    }
}
