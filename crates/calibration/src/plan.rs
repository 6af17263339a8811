//! Planning calibration poses: a greedy D-optimal choice from random candidate poses
//! that are inside the joint limits and clear of the mounting plane and the scene, and
//! the servo program that visits them with a dwell at each for the measurement.
//!
//! Information is measured in typical steps (1 tick, 1 mm, 1 mrad: [`Param`]'s scale):
//! M = M₀ + Σ J_iᵀ J_i over the chosen poses, J_i the 3 × 23 Jacobian of pose i's tool
//! point at the start arm, M₀ = 10⁻³·I a weak prior. Each step adds the candidate with the
//! largest gain log det(M + J_cᵀJ_c) − log det M = log det(I₃ + J_c M⁻¹ J_cᵀ) (the matrix
//! determinant lemma).

use arm::{Arm, JOINT_COUNT, Servo};
use nalgebra::{Matrix3, SMatrix};
use planning::workspace::Obstacles;
use program::{Keyframe, Program};
use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::model::{Fixed, dual_theta, predict};
use crate::params::{self, Groups, PARAM_COUNT, Param};

/// How to plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Number of poses.
    pub poses: usize,
    /// Random candidate poses drawn.
    pub candidates: usize,
    /// Seed of the candidate draw (the same seed gives the same plan).
    pub seed: u64,
    /// The parameters the plan should determine.
    pub groups: Groups,
    /// Every link point (elbow to tool) at least this high above the mounting plane \[m\].
    pub clearance_m: f64,
    /// What the links must stay clear of.
    pub obstacles: Obstacles,
    /// Dwell at each pose for the measurement \[s\].
    pub dwell_s: f64,
    /// The design criterion.
    pub criterion: Criterion,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            poses: 40,
            candidates: 3000,
            seed: 1,
            groups: Groups {
                geometry: true,
                frame: true,
            },
            clearance_m: 0.03,
            obstacles: Obstacles {
                mounting_plane: true,
                boxes: Vec::new(),
            },
            dwell_s: 5.0,
            criterion: Criterion::A,
        }
    }
}

/// The most poses a plan takes.
pub const MAX_POSES: usize = 1000;
/// The most candidate poses a plan draws.
pub const MAX_CANDIDATES: usize = 1_000_000;
/// The longest dwell at a pose \[s\].
pub const MAX_DWELL_S: f64 = 600.0;
/// The time of a plan per candidate and pose \[s\]: the greedy choice and the exchange
/// evaluate every candidate for every pose. Measured with `calibrate --plan 40
/// --candidates 30000` on this project's 2-core machine, release build, at a load of
/// about 3.5: 5.42 s, 4.5 µs each (the criterion benchmark, quiet, plans 40 poses from
/// 3000 candidates in 95.3 ms, 0.79 µs each; the dev build, calibration at opt-level 2,
/// at a load of about 7: 40 × 3000 in 1.84 s, 100 × 3000 in 5.07 s, 40 × 30 000 in
/// 17.5 s, linear in candidates × poses).
pub const PLAN_S_PER_POSE_CANDIDATE: f64 = 4.5e-6;

/// The highest clearance above the mounting plane a plan may ask for \[m\].
pub const MAX_CLEARANCE_M: f64 = 0.4;

/// Which of a plan's options is out of its bounds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptionsError {
    /// Not 1..[`MAX_POSES`] poses.
    #[error("the number of poses must be 1..1000, got {0}")]
    Poses(usize),
    /// Fewer candidates than poses, or more than [`MAX_CANDIDATES`].
    #[error("must be at least the number of poses ({poses}) and at most 1000000, got {candidates}")]
    Candidates {
        /// Candidates asked for.
        candidates: usize,
        /// Poses asked for.
        poses: usize,
    },
    /// A dwell that is not 0..[`MAX_DWELL_S`].
    #[error("must be 0..600 s, got {0:?}")]
    Dwell(f64),
    /// A clearance that is not 0..[`MAX_CLEARANCE_M`].
    #[error("must be 0..0.4 m, got {0:?}")]
    Clearance(f64),
}

impl PlanOptions {
    /// The estimated time of the plan on this project's 2-core machine \[s\]: candidates ×
    /// poses × [`PLAN_S_PER_POSE_CANDIDATE`].
    pub fn work_estimate_s(&self) -> f64 {
        self.candidates as f64 * self.poses as f64 * PLAN_S_PER_POSE_CANDIDATE
    }

    /// Checks the poses, the candidates, the dwell and the clearance against their
    /// bounds, in that order.
    pub fn check(&self) -> Result<(), OptionsError> {
        if !(1..=MAX_POSES).contains(&self.poses) {
            return Err(OptionsError::Poses(self.poses));
        }
        if !(self.candidates >= self.poses && self.candidates <= MAX_CANDIDATES) {
            return Err(OptionsError::Candidates {
                candidates: self.candidates,
                poses: self.poses,
            });
        }
        if !(self.dwell_s.is_finite() && (0.0..=MAX_DWELL_S).contains(&self.dwell_s)) {
            return Err(OptionsError::Dwell(self.dwell_s));
        }
        if !(self.clearance_m.is_finite() && (0.0..=MAX_CLEARANCE_M).contains(&self.clearance_m)) {
            return Err(OptionsError::Clearance(self.clearance_m));
        }
        Ok(())
    }
}

/// Why no plan can be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Fewer clear candidate poses than poses asked for.
    #[error(
        "only {clear} of {drawn} random poses are inside the limits and clear of the plane \
         and the scene; {wanted} are needed (draw more candidates or relax the clearance)"
    )]
    TooFewCandidates {
        /// Candidates that passed.
        clear: usize,
        /// Candidates drawn.
        drawn: usize,
        /// Poses asked for.
        wanted: usize,
    },
}

/// A plan: the chosen poses in visiting order.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Ticks of servos 1–5 per pose.
    pub poses: Vec<[u8; JOINT_COUNT]>,
    /// log det of the information matrix of the chosen poses (typical-step units).
    pub log_det: f64,
    /// Candidate poses that were clear.
    pub clear_candidates: usize,
}

type J3 = SMatrix<f64, 3, PARAM_COUNT>;
type M23 = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

/// The design criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// D-optimal: the largest log det of the information matrix (the smallest volume
    /// of the confidence ellipsoid).
    D,
    /// A-optimal: the smallest sum of the parameters' variances, in typical steps
    /// (so that a tick of centre, a tick of scale and a millimetre of length count
    /// alike).
    A,
}

/// The gain of adding a pose with Jacobian `j` to a design whose information matrix
/// has the inverse `inverse`: for D the increase of log det (matrix determinant lemma),
/// for A the decrease of the trace of the inverse (Woodbury).
fn gain(criterion: Criterion, j: &J3, inverse: &M23) -> f64 {
    let b = j * inverse; // 3 × 23
    let s = Matrix3::identity() + b * j.transpose();
    match criterion {
        Criterion::D => s.determinant().ln(),
        Criterion::A => match s.try_inverse() {
            // tr(M⁻¹ Jᵀ S⁻¹ J M⁻¹) = tr(S⁻¹ B Bᵀ)
            Some(si) => (si * (b * b.transpose())).trace(),
            None => f64::NEG_INFINITY,
        },
    }
}

/// The 3 × 23 tool-point Jacobian of a pose in typical steps, zero for parameters
/// outside `groups`.
fn scaled_jacobian(
    theta: &[f64; PARAM_COUNT],
    fixed: &Fixed,
    ticks: &[u8; JOINT_COUNT],
    groups: Groups,
) -> J3 {
    let (p, _) = predict(&dual_theta(theta), fixed, ticks);
    J3::from_fn(|r, k| {
        let param = Param::from_index(k);
        if groups.includes(param) {
            p[r].d[k] * param.typical_step()
        } else {
            0.0
        }
    })
}

fn log_det(m: &M23) -> f64 {
    m.cholesky().map_or(f64::NEG_INFINITY, |c| {
        2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>()
    })
}

/// Whether a pose is inside the limits and clear.
fn clear(arm: &Arm, ticks: &[u8; JOINT_COUNT], opts: &PlanOptions) -> bool {
    let q = arm.angles_from_ticks(ticks);
    let points = arm.joint_points(&q);
    points[1..].iter().all(|p| p.z >= opts.clearance_m) && opts.obstacles.clear(&points)
}

/// Plans `opts.poses` calibration poses for `arm`.
pub fn plan(arm: &Arm, opts: &PlanOptions) -> Result<Plan, PlanError> {
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let mut candidates = Vec::with_capacity(opts.candidates);
    for _ in 0..opts.candidates {
        let ticks: [u8; JOINT_COUNT] = std::array::from_fn(|j| {
            let (lo, hi) = (arm.joints[j].servo.min, arm.joints[j].servo.max);
            // Informative poses lie mostly near the limits: draw each joint from its
            // outer sixths with probability 1/2, uniformly otherwise.
            let edge = (hi - lo) / 6;
            match rng.random_range(0..4) {
                0 => rng.random_range(lo..=lo + edge),
                1 => rng.random_range(hi - edge..=hi),
                _ => rng.random_range(lo..=hi),
            }
        });
        if clear(arm, &ticks, opts) {
            candidates.push(ticks);
        }
    }
    if candidates.len() < opts.poses {
        return Err(PlanError::TooFewCandidates {
            clear: candidates.len(),
            drawn: opts.candidates,
            wanted: opts.poses,
        });
    }
    let theta = params::from_arm(arm, &nalgebra::Isometry3::identity());
    let fixed = Fixed::of(arm);
    let jacobians: Vec<J3> = candidates
        .iter()
        .map(|t| scaled_jacobian(&theta, &fixed, t, opts.groups))
        .collect();
    let mut info = M23::identity() * 1e-3;
    let mut taken = vec![false; candidates.len()];
    let mut chosen_index = Vec::with_capacity(opts.poses);
    for _ in 0..opts.poses {
        let Some(inverse) = info.cholesky().map(|c| c.inverse()) else {
            break;
        };
        let mut best = (f64::NEG_INFINITY, usize::MAX);
        for (i, j) in jacobians.iter().enumerate() {
            if taken[i] {
                continue;
            }
            let gain = gain(opts.criterion, j, &inverse);
            if gain > best.0 {
                best = (gain, i);
            }
        }
        let i = best.1;
        if i == usize::MAX {
            break;
        }
        taken[i] = true;
        info += jacobians[i].transpose() * jacobians[i];
        chosen_index.push(i);
    }
    if opts.criterion == Criterion::A {
        exchange(&jacobians, &mut taken, &mut chosen_index, &mut info);
    }
    let chosen: Vec<[u8; JOINT_COUNT]> = chosen_index.iter().map(|&i| candidates[i]).collect();
    let log_det = log_det(&info);
    Ok(Plan {
        poses: visiting_order(arm, chosen),
        log_det,
        clear_candidates: candidates.len(),
    })
}

/// Fedorov exchange for the A criterion: swap a chosen pose for a candidate while that
/// lowers the trace of the inverse information (at most three passes).
fn exchange(jacobians: &[J3], taken: &mut [bool], chosen: &mut [usize], info: &mut M23) {
    for _ in 0..3 {
        let mut improved = false;
        for slot in chosen.iter_mut() {
            let Some(current) = info.cholesky().map(|c| c.inverse().trace()) else {
                return;
            };
            let out = *slot;
            let without = *info - jacobians[out].transpose() * jacobians[out];
            let Some(inverse) = without.cholesky().map(|c| c.inverse()) else {
                continue;
            };
            let base = inverse.trace();
            let mut best = (current, usize::MAX);
            for (i, j) in jacobians.iter().enumerate() {
                if taken[i] {
                    continue;
                }
                let t = base - gain(Criterion::A, j, &inverse);
                if t < best.0 * (1.0 - 1e-9) {
                    best = (t, i);
                }
            }
            if best.1 != usize::MAX {
                taken[out] = false;
                taken[best.1] = true;
                *slot = best.1;
                *info = without + jacobians[best.1].transpose() * jacobians[best.1];
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
}

/// Nearest neighbour from the home pose, by the slowest servo's travel time.
fn visiting_order(arm: &Arm, poses: Vec<[u8; JOINT_COUNT]>) -> Vec<[u8; JOINT_COUNT]> {
    let home = arm.home_ticks();
    let home: [u8; JOINT_COUNT] = std::array::from_fn(|j| home[j]);
    nearest_neighbour_order(home, poses, &|a, b| move_time_s(arm, a, b))
}

/// `poses` in nearest-neighbour order from `start`, by `time` between two poses (of
/// either arm's ticks).
pub(crate) fn nearest_neighbour_order<P: Copy>(
    start: P,
    mut poses: Vec<P>,
    time: &dyn Fn(&P, &P) -> f64,
) -> Vec<P> {
    let mut at = start;
    let mut ordered = Vec::with_capacity(poses.len());
    while !poses.is_empty() {
        let (i, _) = poses
            .iter()
            .enumerate()
            .map(|(i, p)| (i, time(&at, p)))
            .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
        at = poses.swap_remove(i);
        ordered.push(at);
    }
    ordered
}

/// The time the slowest servo needs between two poses at its top speed \[s\].
fn move_time_s(arm: &Arm, from: &[u8; JOINT_COUNT], to: &[u8; JOINT_COUNT]) -> f64 {
    (0..JOINT_COUNT)
        .map(|j| f64::from(from[j].abs_diff(to[j])) / arm.joints[j].servo.max_speed_ticks_per_s)
        .fold(0.0, f64::max)
}

/// The label of pose `k` (0-based) in the program and in the measurement template.
pub fn pose_label(k: usize) -> String {
    format!("measure {:02}", k + 1)
}

/// The program visiting the plan's poses from home and back: each move at 80 % of the
/// slowest servo's top speed (at least 0.5 s), then a dwell (whole milliseconds, at
/// least one) at the pose whose two
/// keyframes carry the pose's label (`measure 01` on arrival, `measure 01 done` after the
/// dwell), so that `run` shows where to measure and `--resume-from` can restart there.
pub fn program(arm: &Arm, plan: &Plan, dwell_s: f64, source: &str) -> Program {
    let home = arm.home_ticks();
    let gripper = home[Servo::Gripper.number() as usize - 1];
    let full = |p: &[u8; JOINT_COUNT]| -> arm::Ticks {
        std::array::from_fn(|s| if s < JOINT_COUNT { p[s] } else { gripper })
    };
    // Times are kept in whole milliseconds (as the program format holds them); the
    // casts saturate and every duration here is finite and below 10⁶ s.
    let ms = |seconds: f64| (seconds * 1000.0).ceil().max(1.0) as u64;
    let dwell_ms = ms(dwell_s);
    let mut program = Program::default();
    program.set_meta("arm", &arm.name);
    program.set_meta("arm-hash", &program::arm_hash(arm));
    program.set_meta(
        "generator",
        &format!("pioneer-arm calibrate --plan {source}"),
    );
    program.set_meta("poses", &plan.poses.len().to_string());
    program.set_meta("dwell-s", &format!("{dwell_s:.3}"));
    program.keyframes.push(Keyframe {
        time_s: 0.0,
        ticks: home,
        label: "home".to_string(),
    });
    let mut at: [u8; JOINT_COUNT] = std::array::from_fn(|j| home[j]);
    let mut t: u64 = 0;
    let time_s = |t: u64| t as f64 / 1000.0;
    for (k, pose) in plan.poses.iter().enumerate() {
        t += ms((move_time_s(arm, &at, pose) / 0.8).max(0.5));
        program.keyframes.push(Keyframe {
            time_s: time_s(t),
            ticks: full(pose),
            label: pose_label(k),
        });
        t += dwell_ms;
        program.keyframes.push(Keyframe {
            time_s: time_s(t),
            ticks: full(pose),
            label: format!("{} done", pose_label(k)),
        });
        at = *pose;
    }
    let back: [u8; JOINT_COUNT] = std::array::from_fn(|j| home[j]);
    t += ms((move_time_s(arm, &at, &back) / 0.8).max(0.5));
    program.keyframes.push(Keyframe {
        time_s: time_s(t),
        ticks: home,
        label: "home".to_string(),
    });
    program
}

/// The measurement template: the header and one row per pose with empty `x,y,z`.
pub fn template(plan: &Plan, source: &str) -> String {
    let mut out = format!(
        "# Measurement template (pioneer-arm calibrate --plan {source}).\n\
         # Fill in x,y,z [m]: the tool point (between the fingertips) in your measurement\n\
         # frame at each pose, then run: pioneer-arm calibrate --fit THIS_FILE -o fitted.toml\n{}\n",
        crate::measurements::TEMPLATE_HEADER
    );
    for (k, p) in plan.poses.iter().enumerate() {
        out.push_str(&format!(
            "{},{},{},{},{},{},,,\n",
            pose_label(k),
            p[0],
            p[1],
            p[2],
            p[3],
            p[4]
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_out_of_their_bounds_are_named_in_order() {
        let ok = PlanOptions::default();
        assert_eq!(ok.check(), Ok(()));
        let with = |f: &dyn Fn(&mut PlanOptions)| {
            let mut o = PlanOptions::default();
            f(&mut o);
            o.check()
        };
        assert_eq!(with(&|o| o.poses = 0), Err(OptionsError::Poses(0)));
        assert_eq!(
            with(&|o| o.poses = MAX_POSES + 1),
            Err(OptionsError::Poses(1001))
        );
        assert_eq!(
            with(&|o| o.candidates = 39),
            Err(OptionsError::Candidates {
                candidates: 39,
                poses: 40
            })
        );
        assert!(with(&|o| o.candidates = MAX_CANDIDATES + 1).is_err());
        assert_eq!(with(&|o| o.candidates = 40), Ok(()));
        for bad in [f64::NAN, f64::INFINITY, -1.0, 600.5] {
            assert!(matches!(
                with(&|o| o.dwell_s = bad),
                Err(OptionsError::Dwell(_))
            ));
        }
        assert_eq!(with(&|o| o.dwell_s = 0.0), Ok(()));
        for bad in [f64::NAN, -0.01, 0.41] {
            assert!(matches!(
                with(&|o| o.clearance_m = bad),
                Err(OptionsError::Clearance(_))
            ));
        }
        // Poses first, then candidates, dwell and clearance.
        assert_eq!(
            with(&|o| {
                o.dwell_s = -1.0;
                o.poses = 0;
            }),
            Err(OptionsError::Poses(0))
        );
        assert_eq!(
            with(&|o| o.dwell_s = -1.0).map_err(|e| e.to_string()),
            Err("must be 0..600 s, got -1.0".to_string())
        );
    }
}
