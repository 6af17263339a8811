//! From a weld job to a servo program: densify the seam until the joint-interpolated
//! motion keeps the wire tip on it, solve the three stages, add approach and retreat
//! moves per pass, quantise to ticks, time the keyframes, and report every point.
//!
//! The densification tolerance applies to the motion of the unquantised joint angles
//! (linear in angles between keyframes, as the servos move linearly in ticks); the tick
//! quantisation's own error is reported separately, per point and for the program.

use std::ops::Range;

use arm::ticks::TickFk;
use arm::{Arm, JointAngles, Ticks};
use nalgebra::{Isometry3, UnitVector3, Vector3};
use program::{Keyframe, Program, distance_to_segment};
use thiserror::Error;

use super::fit::{Fit, FitNode, FitReport, FitSettings, SOLVED_TOL_M};
use super::job::WeldJob;
use super::path::{self, PassPathReport, PathReport};
use super::pose::{WeldPoint, wire_of};
use super::solve::{Solution, SolveSettings, solve, stage1};
use super::verdict::{Verdict, verdict};
use crate::timing::{ceil_ms, joint_move_time};

/// Planning options beyond the job file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeldOptions {
    /// Write a program that leaves out unreachable points (each gap becomes a retreat and
    /// a new approach) instead of refusing.
    pub skip_unreachable: bool,
    /// The first seam points are this far apart \[m\] (then densified as needed).
    pub initial_spacing_m: f64,
    /// Densification rounds at most.
    pub max_rounds: usize,
}

impl Default for WeldOptions {
    fn default() -> Self {
        WeldOptions {
            skip_unreachable: false,
            initial_spacing_m: 0.005,
            max_rounds: 12,
        }
    }
}

/// Wire-tip and torch errors of a pose, before and after tick quantisation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct PoseErrors {
    /// |l*_ČL1 − l_ČL1| of the pose's unknowns \[m\].
    pub residual_m: f64,
    /// Wire tip to seam point, from FK of the angles \[m\].
    pub tip_error_m: f64,
    /// Angle of the wire (x_T) from the torch direction, from FK \[rad\].
    pub torch_error_rad: f64,
    /// The same after quantising to ticks \[m\].
    pub tip_error_quantised_m: f64,
    /// The same after quantising to ticks \[rad\].
    pub torch_error_quantised_rad: f64,
}

/// Everything about one seam point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointReport {
    /// Index along the seam (the program labels it `seam N`).
    pub index: usize,
    /// Arc length \[m\].
    pub s_m: f64,
    /// The wire-tip target \[m\].
    pub tip: [f64; 3],
    /// Stage 1 (the paper's sweep) on the chosen branch.
    pub stage1: PoseErrors,
    /// The final result (after the fit).
    pub fitted: PoseErrors,
    /// θ of stage 1 and of the fit \[rad\].
    pub theta_rad: [f64; 2],
    /// Tilt of the wire from the torch direction in the fit \[rad\].
    pub tilt_rad: f64,
    /// Whether the pose is the exact planar one (eq. 11's degenerate case).
    pub planar: bool,
    /// The largest joint change from the previous point of the pass \[rad\].
    pub joint_motion_rad: f64,
    /// The fitted pose rounded to ticks (the best of its 3⁵ neighbourhood), servos 1–6:
    /// what a keyframe at this point alone would be; the program follows the path.
    pub ticks: Ticks,
}

/// A point that cannot be welded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unreachable {
    /// Index along the seam.
    pub index: usize,
    /// Arc length \[m\].
    pub s_m: f64,
    /// The wire-tip target \[m\].
    pub tip: [f64; 3],
    /// The closest the sweep came to a solution, |l* − l_ČL1| \[m\] (0 when roots exist
    /// but break the joint limits).
    pub residual_m: f64,
    /// Why, in words.
    pub reason: String,
}

/// Max and RMS of one quantity over the seam.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Spread {
    /// Largest value.
    pub max: f64,
    /// Root mean square.
    pub rms: f64,
}

impl Spread {
    pub(crate) fn of(values: impl Iterator<Item = f64>) -> Spread {
        let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
        for v in values {
            max = max.max(v);
            sum += v * v;
            n += 1;
        }
        Spread {
            max,
            rms: if n == 0 { 0.0 } else { (sum / n as f64).sqrt() },
        }
    }
}

/// One stage's errors over the seam.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StageSummary {
    /// |l* − l_ČL1| \[m\].
    pub residual_m: Spread,
    /// Wire tip to seam, unquantised \[m\].
    pub tip_error_m: Spread,
    /// Torch angle error, unquantised \[rad\].
    pub torch_error_rad: Spread,
    /// Wire tip to seam, quantised \[m\].
    pub tip_error_quantised_m: Spread,
    /// Torch angle error, quantised \[rad\].
    pub torch_error_quantised_rad: Spread,
}

impl StageSummary {
    fn of<'a>(e: impl Iterator<Item = &'a PoseErrors> + Clone) -> StageSummary {
        StageSummary {
            residual_m: Spread::of(e.clone().map(|e| e.residual_m)),
            tip_error_m: Spread::of(e.clone().map(|e| e.tip_error_m)),
            torch_error_rad: Spread::of(e.clone().map(|e| e.torch_error_rad)),
            tip_error_quantised_m: Spread::of(e.clone().map(|e| e.tip_error_quantised_m)),
            torch_error_quantised_rad: Spread::of(e.map(|e| e.torch_error_quantised_rad)),
        }
    }
}

/// An approach or retreat made shorter than the job asks, because the full length is out
/// of reach.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Shortened {
    /// The pass (from 1).
    pub pass: usize,
    /// `approach` or `retreat`.
    pub what: &'static str,
    /// The length used \[m\] (0: straight onto or off the seam point).
    pub length_m: f64,
}

/// A planned weld.
#[derive(Debug, Clone, PartialEq)]
pub struct WeldPlan {
    /// The program.
    pub program: Program,
    /// Every welded point.
    pub points: Vec<PointReport>,
    /// Points left out (only with `skip_unreachable`).
    pub skipped: Vec<Unreachable>,
    /// Runs of `points` welded without a break (indices into `points`).
    pub passes: Vec<Range<usize>>,
    /// Points (index into `points`) before which the arm had to flip to another branch.
    pub flips: Vec<usize>,
    /// Approaches and retreats shorter than the job asks.
    pub shortened: Vec<Shortened>,
    /// Stage 1's errors over the seam.
    pub stage1: StageSummary,
    /// The final errors over the seam.
    pub fitted: StageSummary,
    /// The commanded path: every seam state, each pass's search, the errors.
    pub path: PathReport,
    /// The fit's report.
    pub fit: FitReport,
    /// Time of each stage in the last round \[s\]: sweep, branch choice, fit.
    pub stage_times_s: [f64; 3],
    /// Densification rounds run.
    pub rounds: usize,
    /// Largest distance of the wire tip from the seam during the joint-interpolated
    /// motion of the unquantised angles between the fitted points \[m\] (what the
    /// densification of the points holds; the program follows the path).
    pub max_interpolation_error_m: f64,
    /// Time of the program \[s\].
    pub duration_s: f64,
    /// The program against the job's tolerance, at and between the seam keyframes.
    pub verdict: Verdict,
}

impl WeldPlan {
    /// The plan's numbers as JSON (`weld --json`, beside the paths of its files): the
    /// tolerance and the verdict, the program's size, every point and pass, the three
    /// stages' summaries and timings.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "tolerance_m": self.verdict.tolerance_m,
            "meets_tolerance": self.verdict.meets_tolerance,
            "points_over_tolerance": self.verdict.points_over_tolerance,
            "verdict": self.verdict,
            "keyframes": self.program.keyframes.len(),
            "duration_s": self.duration_s,
            "path_error_m": self.path.error_m,
            "wire_angle_rad": self.path.wire_rad,
            "best_tube_m": self.path.best_tube_m,
            "travel_speed_m_s": self.verdict.travel,
            "path": self.path,
            "points": self.points,
            "skipped": self.skipped,
            "passes": self.passes.iter().map(|r| [r.start, r.end]).collect::<Vec<_>>(),
            "flips": self.flips,
            "shortened": self.shortened,
            "stage1": self.stage1,
            "fitted": self.fitted,
            "fit": self.fit,
            "stage_times_s": self.stage_times_s,
            "densification_rounds": self.rounds,
            "max_interpolation_error_m": self.max_interpolation_error_m,
        })
    }
}

/// Why a weld cannot be planned.
#[derive(Debug, Error)]
pub enum WeldError {
    /// Some seam point cannot be reached.
    #[error(
        "seam point {} at s = {:.4} m ({:.4}, {:.4}, {:.4}) cannot be welded: {} ({} of {} points unreachable; --skip-unreachable welds the rest)",
        .first.index, .first.s_m, .first.tip[0], .first.tip[1], .first.tip[2], .first.reason, .count, .total
    )]
    Unreachable {
        /// The first unreachable point.
        first: Box<Unreachable>,
        /// How many are unreachable.
        count: usize,
        /// How many points the seam has.
        total: usize,
    },
    /// No point at all can be reached.
    #[error("no point of the seam can be welded: {0}")]
    Nothing(String),
    /// No chain of tick vectors links a pass from its first seam point to its last.
    #[error(
        "pass {pass} (s = {:.4} to {:.4} m) cannot be welded in ticks: {reason}",
        .from_m, .to_m
    )]
    NoPath {
        /// The pass (from 1).
        pass: usize,
        /// Its first point's arc length \[m\].
        from_m: f64,
        /// Its last point's arc length \[m\].
        to_m: f64,
        /// Why, in words.
        reason: String,
    },
    /// The planned program breaks a rule of the program file (a fault of the planner,
    /// caught before anything is written).
    #[error("the planned program is invalid (a planner fault, please report it): {0}")]
    Invalid(String),
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Arc lengths of the first seam points: evenly spaced, with every polyline corner.
fn initial_s(job: &WeldJob, spacing: f64) -> Vec<f64> {
    let len = job.seam.length();
    let n = (len / spacing.max(1e-5)).ceil().max(1.0) as usize;
    let mut s: Vec<f64> = (0..=n).map(|k| len * k as f64 / n as f64).collect();
    s.extend_from_slice(job.seam.corners());
    s.sort_by(f64::total_cmp);
    s.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    s
}

/// The seam points the planner starts from: `spacing` \[m\] apart, every corner included.
pub fn seam_points(job: &WeldJob, spacing: f64) -> Vec<WeldPoint> {
    initial_s(job, spacing)
        .into_iter()
        .map(|s| point_at(job, s))
        .collect()
}

fn point_at(job: &WeldJob, s: f64) -> WeldPoint {
    WeldPoint {
        s_m: s,
        tip: job.seam.point(s),
        torch: job.torch_at(s),
    }
}

/// `t + dt` on the program's whole-millisecond grid \[s\].
fn after(t: f64, dt: f64) -> f64 {
    ((t + dt) * 1000.0).round() / 1000.0
}

/// Consecutive points further apart than this \[m\] are not yet a flip: the gap is
/// halved first.
const FLIP_GAP_M: f64 = 0.0005;

/// Samples per segment of the interpolation check.
const CHECK_SAMPLES: usize = 8;

fn lerp_q(a: &JointAngles, b: &JointAngles, f: f64) -> JointAngles {
    std::array::from_fn(|j| a[j] + (b[j] - a[j]) * f)
}

/// The largest wire-tip distance from the seam between two fitted points.
fn segment_error(arm: &Arm, job: &WeldJob, a: &FitNode, b: &FitNode) -> f64 {
    (1..CHECK_SAMPLES)
        .map(|k| {
            let q = lerp_q(&a.eval.q, &b.eval.q, k as f64 / CHECK_SAMPLES as f64);
            let (tip, _) = wire_of(arm, &q, job.stick_out_m);
            job.seam.distance_between(&tip, a.point.s_m, b.point.s_m)
        })
        .fold(0.0, f64::max)
}

fn settings(job: &WeldJob) -> SolveSettings {
    SolveSettings {
        stick_out_m: job.stick_out_m,
        cone_rad: job.cone_rad,
        sweep_step_rad: job.sweep_step_rad,
    }
}

/// Why point `i` of a solution is unreachable.
fn unreachable(sol: &Solution, points: &[WeldPoint], i: usize) -> Unreachable {
    let st = &sol.stage1[i];
    let (residual_m, reason) = if st.candidates.iter().any(|c| !c.seed) {
        let least = st
            .candidates
            .iter()
            .filter_map(|c| c.eval.violation)
            .min_by(|a, b| a.by_rad.total_cmp(&b.by_rad));
        let why = match least {
            Some(v) if v.by_rad > 0.0 => format!(
                "every solution breaks a joint limit (the least: {} by {:.1}°)",
                v.joint.servo().name(),
                v.by_rad.to_degrees()
            ),
            _ => "no solution stays inside the joint limits continuously".to_string(),
        };
        (0.0, why)
    } else {
        match st.closest {
            Some((_, _, r)) => (
                r,
                format!(
                    "no gripper direction gives l*_ČL1 = l_ČL1; the closest misses by {:.2} mm",
                    r * 1e3
                ),
            ),
            None => (f64::INFINITY, "out of reach on every branch".to_string()),
        }
    };
    Unreachable {
        index: i,
        s_m: points[i].s_m,
        tip: points[i].tip.into(),
        residual_m,
        reason,
    }
}

/// The wire of a fitted node (its tilt applied).
fn wire_of_node(n: &FitNode) -> UnitVector3<f64> {
    n.point.wire(n.x[1], n.x[2])
}

/// Quantises `q` to ticks that put the wire tip nearest `tip` and the wire nearest
/// `wire` (one millimetre weighs as much as 0.1 rad).
fn quantise(
    arm: &Arm,
    job: &WeldJob,
    q: &JointAngles,
    tip: &Vector3<f64>,
    wire: &Vector3<f64>,
) -> [u8; 5] {
    let l = job.stick_out_m;
    arm.quantize_best_by_pose(q, |t: &Isometry3<f64>| {
        let x_t = t.rotation * Vector3::x();
        let p = t.translation.vector + x_t * l;
        (p - tip).norm() + 0.01 * angle_between(&x_t, wire)
    })
    .ticks
}

fn errors(
    arm: &Arm,
    job: &WeldJob,
    point: &WeldPoint,
    residual: f64,
    q: &JointAngles,
    ticks: &[u8; 5],
) -> PoseErrors {
    let (tip, wire) = wire_of(arm, q, job.stick_out_m);
    let (tip_q, wire_q) = wire_of(arm, &arm.angles_from_ticks(ticks), job.stick_out_m);
    let torch = point.torch.into_inner();
    PoseErrors {
        residual_m: residual.abs(),
        tip_error_m: (tip - point.tip).norm(),
        torch_error_rad: angle_between(&wire, &torch),
        tip_error_quantised_m: (tip_q - point.tip).norm(),
        torch_error_quantised_rad: angle_between(&wire_q, &torch),
    }
}

/// Solves the approach (or retreat) point `tip` with the torch of `end`, continuing from
/// `end`'s pose: the candidate nearest to it, refined by the fit.
fn approach_pose(arm: &Arm, job: &WeldJob, end: &FitNode, length_m: f64) -> Option<FitNode> {
    let wire = wire_of_node(end);
    let point = WeldPoint {
        s_m: end.point.s_m,
        tip: end.point.tip - wire.into_inner() * length_m,
        torch: wire,
    };
    if length_m == 0.0 {
        return Some(FitNode { point, ..*end });
    }
    let s = SolveSettings {
        cone_rad: 0.0,
        ..settings(job)
    };
    let st = stage1(arm, &point, &s);
    let best = st
        .candidates
        .iter()
        .filter(|c| c.eval.violation.is_none() && !c.seed)
        .min_by(|a, b| {
            let d = |c: &super::solve::Candidate| {
                c.eval
                    .q
                    .iter()
                    .zip(&end.eval.q)
                    .map(|(x, y)| (x - y).powi(2))
                    .sum::<f64>()
            };
            d(a).total_cmp(&d(b))
        })?;
    let mut nodes = [FitNode {
        point,
        branch: best.branch,
        x: best.x,
        eval: best.eval,
    }];
    let settings = FitSettings {
        stick_out_m: job.stick_out_m,
        cone_rad: 0.0,
    };
    let passes = [Range { start: 0, end: 1 }]; // one pass of one node
    Fit::new(arm, settings, &passes).run(&mut nodes);
    let n = nodes[0];
    let ok = n.eval.violation.is_none()
        && (n.branch.is_none() || n.eval.residual_m.abs() <= SOLVED_TOL_M);
    ok.then_some(n)
}

/// The approach (or retreat) pose of the job's length, or of half, a quarter, an eighth
/// of it where that is out of reach, or none (the seam point itself); with its length.
fn approach_or_shorter(arm: &Arm, job: &WeldJob, end: &FitNode) -> (FitNode, f64) {
    for f in [1.0, 0.5, 0.25, 0.125] {
        let l = job.approach_m * f;
        if let Some(n) = approach_pose(arm, job, end, l) {
            return (n, l);
        }
    }
    (*end, 0.0)
}

/// Plans `job` into a program.
/// `source` names the job file in the program's metadata.
pub fn plan(
    arm: &Arm,
    job: &WeldJob,
    opts: &WeldOptions,
    source: &str,
) -> Result<WeldPlan, WeldError> {
    let mut s_values = initial_s(job, opts.initial_spacing_m);
    let mut rounds = 0;
    let (points, sol, max_interp) = loop {
        rounds += 1;
        let points: Vec<WeldPoint> = s_values.iter().map(|&s| point_at(job, s)).collect();
        let sol = solve(arm, &points, &settings(job));
        let mut splits = Vec::new();
        let mut worst: f64 = 0.0;
        for pass in &sol.passes {
            for i in pass.start + 1..pass.end {
                if let (Some(a), Some(b)) = (&sol.fitted[i - 1], &sol.fitted[i]) {
                    let e = segment_error(arm, job, a, b);
                    worst = worst.max(e);
                    if e > job.tolerance_m && (b.point.s_m - a.point.s_m) > 1e-5 {
                        splits.push(0.5 * (a.point.s_m + b.point.s_m));
                    }
                }
            }
        }
        // A jump between two reachable neighbours may be a real flip or just points too
        // far apart for a fast-turning torch: halve such gaps down to FLIP_GAP_M first.
        for &i in &sol.flips {
            if let (Some(a), Some(b)) = (&sol.fitted[i - 1], &sol.fitted[i])
                && b.point.s_m - a.point.s_m > FLIP_GAP_M
            {
                splits.push(0.5 * (a.point.s_m + b.point.s_m));
            }
        }
        if splits.is_empty() || rounds >= opts.max_rounds {
            break (points, sol, worst);
        }
        s_values.extend(splits);
        s_values.sort_by(f64::total_cmp);
    };
    let bad: Vec<usize> = (0..points.len())
        .filter(|&i| sol.fitted[i].is_none())
        .collect();
    if bad.len() == points.len() {
        return Err(WeldError::Nothing(unreachable(&sol, &points, 0).reason));
    }
    if !bad.is_empty() && !opts.skip_unreachable {
        return Err(WeldError::Unreachable {
            first: Box::new(unreachable(&sol, &points, bad[0])),
            count: bad.len(),
            total: points.len(),
        });
    }
    let skipped: Vec<Unreachable> = bad.iter().map(|&i| unreachable(&sol, &points, i)).collect();
    build(arm, job, &sol, skipped, rounds, max_interp, source)
}

/// The time a row of a path takes at least per servo it changes \[s\]: what the slowest
/// line the executor drives, ARCOS at 9600 baud, needs for a SPEED and a POS of 9 bytes
/// each (10 bits a byte), so that the joints of a step land together on time.
pub const STEP_LINE_S_PER_SERVO: f64 = 2.0 * 9.0 * 10.0 / 9600.0;

/// The non-decreasing sequence nearest `x` in least squares (pool adjacent violators).
fn monotone(x: &[f64]) -> Vec<f64> {
    // Blocks of (mean, count), merged while a block's mean falls below the one before.
    let mut blocks: Vec<(f64, usize)> = Vec::with_capacity(x.len());
    for &v in x {
        blocks.push((v, 1));
        while blocks.len() > 1 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (m1, n1) = blocks.pop().unwrap_or((v, 1));
            let (m0, n0) = blocks.pop().unwrap_or((v, 1));
            let n = n0 + n1;
            blocks.push(((m0 * n0 as f64 + m1 * n1 as f64) / n as f64, n));
        }
    }
    blocks
        .into_iter()
        .flat_map(|(m, n)| std::iter::repeat_n(m, n))
        .collect()
}

/// The keyframe rows of one leg of a pass (approach, seam or retreat), timed by the wire
/// tip's progress along the leg's curve at `speed` (the progress made monotone by least
/// squares: a state a little behind the one before shares its time slot), and never faster
/// than the servos allow or than [`STEP_LINE_S_PER_SERVO`] per servo changed.
fn timed_rows(
    arm: &Arm,
    keyframes: &mut Vec<Keyframe>,
    rows: Vec<(Ticks, f64, String)>,
    start_progress: f64,
    speed: f64,
) {
    let Some(last) = keyframes.last() else {
        return;
    };
    let mut progress: Vec<f64> = vec![start_progress];
    progress.extend(rows.iter().map(|r| r.1));
    let progress = monotone(&progress);
    let (mut t_ref, mut m_ref) = (last.time_s, progress[0]);
    for ((ticks, _, label), &m) in rows.into_iter().zip(&progress[1..]) {
        let prev = &keyframes[keyframes.len() - 1];
        let by_speed = after(t_ref, (m - m_ref) / speed);
        let (tj, _) = joint_move_time(arm, &prev.ticks, &ticks, 1.0);
        let changed = prev
            .ticks
            .iter()
            .zip(&ticks)
            .filter(|(a, b)| a != b)
            .count();
        let line = STEP_LINE_S_PER_SERVO * changed as f64;
        let earliest = after(prev.time_s, ceil_ms(tj.max(line)).max(0.001));
        let time_s = if earliest > by_speed {
            // The servos set the pace: the speed counts on from here.
            (t_ref, m_ref) = (earliest, m);
            earliest
        } else {
            by_speed
        };
        keyframes.push(Keyframe {
            time_s,
            ticks,
            label,
        });
    }
}

/// The rows of a leg after its first state: each state with the gripper's tick, its
/// progress along the leg and its label (`last` for the final one, `step(k)` before it).
fn leg_rows(
    leg: &super::lattice::LatticePath,
    gripper: u8,
    last: &str,
    step: impl Fn(usize) -> String,
) -> Vec<(Ticks, f64, String)> {
    let m = leg.states.len();
    leg.states
        .iter()
        .zip(&leg.judged)
        .enumerate()
        .skip(1)
        .map(|(k, (t, j))| {
            let label = if k + 1 == m {
                last.to_string()
            } else {
                step(k)
            };
            ([t[0], t[1], t[2], t[3], t[4], gripper], j.s_m, label)
        })
        .collect()
}

#[allow(clippy::too_many_arguments)] // one private step of `plan`, its state passed whole
fn build(
    arm: &Arm,
    job: &WeldJob,
    sol: &Solution,
    skipped: Vec<Unreachable>,
    rounds: usize,
    max_interp: f64,
    source: &str,
) -> Result<WeldPlan, WeldError> {
    let gripper = arm.gripper.servo.min;
    let with_gripper = |t: [u8; 5]| -> Ticks { [t[0], t[1], t[2], t[3], t[4], gripper] };
    let home: Ticks = std::array::from_fn(|i| match arm.joints.get(i) {
        Some(j) => j.servo.home,
        None => gripper,
    });
    let mut keyframes = vec![Keyframe {
        time_s: 0.0,
        ticks: home,
        label: "home".to_string(),
    }];
    let air = |kf: &mut Vec<Keyframe>, ticks: Ticks, label: String, fraction: f64| {
        let last = &kf[kf.len() - 1];
        let (t, _) = joint_move_time(arm, &last.ticks, &ticks, fraction);
        let time_s = after(last.time_s, ceil_ms(t).max(0.05));
        kf.push(Keyframe {
            time_s,
            ticks,
            label,
        });
    };
    let fk = TickFk::new(arm);
    let search_started = std::time::Instant::now();
    let mut reports: Vec<PointReport> = Vec::new();
    let mut passes_out = Vec::new();
    let mut path_passes = Vec::new();
    let mut flips_out = Vec::new();
    let mut shortened = Vec::new();
    let mut seam_rows = 0usize;
    let approach_speed = (4.0 * job.travel_speed_m_s).min(0.05);
    for (pass_no, pass) in sol.passes.iter().enumerate() {
        let first = sol.fitted[pass.start].as_ref();
        let last = sol.fitted[pass.end - 1].as_ref();
        let (Some(first), Some(last)) = (first, last) else {
            continue;
        };
        let n = pass_no + 1;
        let (into, into_m) = approach_or_shorter(arm, job, first);
        let (out, out_m) = approach_or_shorter(arm, job, last);
        for (what, l) in [("approach", into_m), ("retreat", out_m)] {
            if l < job.approach_m {
                shortened.push(Shortened {
                    pass: n,
                    what,
                    length_m: l,
                });
            }
        }
        // The seam, then the approach onto its first state and the retreat from its last.
        let mut seeds = path::start_seeds(arm, job, first);
        seeds.push(quantise(
            arm,
            job,
            &first.eval.q,
            &first.point.tip,
            &wire_of_node(first),
        ));
        let seam =
            path::seam_path(&fk, job, first.point.s_m, last.point.s_m, &seeds).map_err(|e| {
                WeldError::NoPath {
                    pass: n,
                    from_m: first.point.s_m,
                    to_m: last.point.s_m,
                    reason: e.to_string(),
                }
            })?;
        let states = seam.states();
        let (Some(&s_first), Some(&s_last)) = (states.first(), states.last()) else {
            continue;
        };
        let q_into = quantise(
            arm,
            job,
            &into.eval.q,
            &into.point.tip,
            &wire_of_node(&into),
        );
        let q_out = quantise(arm, job, &out.eval.q, &out.point.tip, &wire_of_node(&out));
        let approach = path::leg(&fk, job, &s_first, into_m, q_into, false);
        let retreat = path::leg(&fk, job, &s_last, out_m, q_out, true);
        let seam_label = |k: usize| format!("seam {}", seam_rows + k);
        match &approach {
            Some(a) => {
                air(
                    &mut keyframes,
                    with_gripper(a.states[0]),
                    format!("approach pass {n}"),
                    job.joint_speed_fraction,
                );
                let rows = leg_rows(a, gripper, &seam_label(0), |k| {
                    format!("approach pass {n}, step {k}")
                });
                timed_rows(arm, &mut keyframes, rows, a.judged[0].s_m, approach_speed);
            }
            None => {
                // Through the air to the approach pose (the seam pose, without an
                // approach), then onto the seam.
                air(
                    &mut keyframes,
                    with_gripper(q_into),
                    format!("approach pass {n}"),
                    job.joint_speed_fraction,
                );
                let lastk = &keyframes[keyframes.len() - 1];
                let (tj, _) = joint_move_time(arm, &lastk.ticks, &with_gripper(s_first), 1.0);
                let dt = ceil_ms((into_m / approach_speed).max(tj)).max(0.001);
                keyframes.push(Keyframe {
                    time_s: after(lastk.time_s, dt),
                    ticks: with_gripper(s_first),
                    label: seam_label(0),
                });
            }
        }
        let judged: Vec<_> = seam
            .pieces
            .iter()
            .enumerate()
            .flat_map(|(k, p)| p.judged.iter().skip(usize::from(k > 0)))
            .copied()
            .collect();
        let rows = states
            .iter()
            .zip(&judged)
            .enumerate()
            .skip(1)
            .map(|(k, (t, j))| (with_gripper(*t), j.s_m, seam_label(k)));
        timed_rows(
            arm,
            &mut keyframes,
            rows.collect(),
            judged[0].s_m,
            job.travel_speed_m_s,
        );
        seam_rows += states.len();
        match &retreat {
            Some(r) => {
                let rows = leg_rows(r, gripper, &format!("retreat pass {n}"), |k| {
                    format!("retreat pass {n}, step {k}")
                });
                timed_rows(arm, &mut keyframes, rows, r.judged[0].s_m, approach_speed);
            }
            None => {
                let lastk = &keyframes[keyframes.len() - 1];
                let ticks = with_gripper(q_out);
                let (tj, _) = joint_move_time(arm, &lastk.ticks, &ticks, 1.0);
                keyframes.push(Keyframe {
                    time_s: after(
                        lastk.time_s,
                        ceil_ms((out_m / approach_speed).max(tj)).max(0.001),
                    ),
                    ticks,
                    label: format!("retreat pass {n}"),
                });
            }
        }
        path_passes.push(PassPathReport {
            pass: n,
            s_m: [first.point.s_m, last.point.s_m],
            pieces: seam.pieces.len(),
            best_tube_m: seam.error_m(),
            cone_kept: seam.cone_kept,
            states: states.len(),
            evaluated: seam.evaluated()
                + approach.as_ref().map_or(0, |a| a.evaluated)
                + retreat.as_ref().map_or(0, |r| r.evaluated),
            approach_error_m: approach.as_ref().map(|a| a.error_m),
            retreat_error_m: retreat.as_ref().map(|r| r.error_m),
        });
        // The fitted points of the pass, for the report.
        if sol.flips.contains(&pass.start) {
            flips_out.push(reports.len());
        }
        let start = reports.len();
        for i in pass.clone() {
            let Some(node) = sol.fitted[i].as_ref() else {
                continue;
            };
            let st = &sol.stage1[i];
            let c1 = sol.chosen[i].map(|k| st.candidates[k]);
            let ticks = quantise(arm, job, &node.eval.q, &node.point.tip, &wire_of_node(node));
            let fitted = errors(
                arm,
                job,
                &node.point,
                node.eval.residual_m,
                &node.eval.q,
                &ticks,
            );
            let stage1 = c1.map_or(PoseErrors::default(), |c| {
                let t1 = quantise(arm, job, &c.eval.q, &node.point.tip, &node.point.torch);
                errors(arm, job, &node.point, c.eval.residual_m, &c.eval.q, &t1)
            });
            let prev = reports.last().filter(|_| i > pass.start);
            let joint_motion_rad = prev.map_or(0.0, |_| {
                sol.fitted[i - 1].as_ref().map_or(0.0, |p| {
                    super::branch::largest_jump(&p.eval.q, &node.eval.q)
                })
            });
            reports.push(PointReport {
                index: reports.len(),
                s_m: node.point.s_m,
                tip: node.point.tip.into(),
                stage1,
                fitted,
                theta_rad: [c1.map_or(node.x[0], |c| c.x[0]), node.x[0]],
                tilt_rad: node.x[1].hypot(node.x[2]).atan(),
                planar: node.branch.is_none(),
                joint_motion_rad,
                ticks: with_gripper(ticks),
            });
        }
        passes_out.push(start..reports.len());
    }
    let search_s = search_started.elapsed().as_secs_f64();
    air(
        &mut keyframes,
        home,
        "home".to_string(),
        job.joint_speed_fraction,
    );
    let mut program = Program {
        keyframes,
        ..Program::default()
    };
    program.set_meta("task", &job.name);
    program::record_arm(&mut program, arm);
    program.set_meta("generator", &format!("pioneer-arm weld {source}"));
    program.set_meta("stick-out-m", &format!("{}", job.stick_out_m));
    let faults = program.validate(arm);
    if let Some(f) = faults.first() {
        return Err(WeldError::Invalid(format!(
            "{f} ({} fault(s), as the CSV file would number its lines)",
            faults.len()
        )));
    }
    let duration_s = program.duration_s();
    let verdict = verdict(arm, job, &program);
    let path = PathReport::of(arm, job, &program, path_passes, search_s);
    Ok(WeldPlan {
        stage1: StageSummary::of(reports.iter().map(|r| &r.stage1)),
        fitted: StageSummary::of(reports.iter().map(|r| &r.fitted)),
        path,
        program,
        points: reports,
        skipped,
        passes: passes_out,
        flips: flips_out,
        shortened,
        fit: sol.fit,
        stage_times_s: sol.stage_times_s,
        rounds,
        max_interpolation_error_m: max_interp,
        duration_s,
        verdict,
    })
}

/// The distance from `p` to the approach line of a pass (for tests and charts).
pub fn distance_to_approach(
    p: &Vector3<f64>,
    tip: &Vector3<f64>,
    wire: &Vector3<f64>,
    approach_m: f64,
) -> f64 {
    distance_to_segment(p, &(tip - wire * approach_m), tip)
}
