//! Fitting a chain arm's description to measured poses: the zero offsets, optionally the
//! link lengths and the measurement frame, for every combination of servo directions.
//!
//! For the description's servo directions, the same method as the Pioneer's fit
//! ([`crate::fit`]): the frame
//! started from the Kabsch alignment of the measured points to the predicted ones, the
//! SVD of the Jacobian holds what the data cannot determine (an arm parameter in
//! preference), LM inside IRLS with the robust loss solves the rest, and a fitted
//! parameter whose standard error exceeds [`weak_limit`] is held and the fit repeated.
//! With `check_signs`, the other 31 combinations of directions are ranked by a plain
//! least-squares fit of the zero offsets (and the frame), and the best three are fitted
//! in full too. A fit that changes a link by more than 10 mm or a zero by more than 45° is
//! another arm, not this one calibrated (a mirror image of the structure, three servos
//! turned and a link pointing backwards, can fit the same points), and is set aside;
//! among the others, the one with the fewest servos turned of those within a fifth of
//! the best RMS. The description's directions are kept unless it fits with less than
//! half their RMS: then the servos whose sign differs are reported reversed.

use arm::chain::{CHAIN_JOINTS, ChainArm};
use nalgebra::{Isometry3, Vector3};

use super::{CHAIN_PARAMS, ChainGroups, ChainModel, ChainParam, ChainTheta, arm_of, frame};
use crate::crossval::CrossValidation;
use crate::fit::{
    FitError, Loss, OUTLIER_THRESHOLD, PoseModel, Solved, align, rms_per_coordinate, solve,
    solve_capped,
};
use crate::identify::{Reason, Undetermined, identify_with, standard_errors_with};
use crate::measurements::Measurements;

/// The frame entries start at this index of θ.
const FRAME: usize = 8;

/// What the fit may change and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainFitOptions {
    /// The groups free besides the zero offsets.
    pub groups: ChainGroups,
    /// The robust loss.
    pub loss: Loss,
    /// Whether to try every combination of servo directions.
    pub check_signs: bool,
}

impl Default for ChainFitOptions {
    fn default() -> Self {
        ChainFitOptions {
            groups: ChainGroups::default(),
            loss: Loss::Cauchy,
            check_signs: true,
        }
    }
}

/// The largest standard error a fitted parameter may have before it counts as not
/// determined by the data (internal units): 1° of zero offset or frame rotation, 2 mm of
/// length or frame translation.
pub fn weak_limit(k: usize) -> f64 {
    match k {
        0..5 | 8..11 => 1f64.to_radians(),
        _ => 2e-3,
    }
}

/// A chain arm's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainFit {
    /// The servo directions of the description fitted from.
    pub signs_start: [i8; CHAIN_JOINTS],
    /// The servo directions of the fit.
    pub signs: [i8; CHAIN_JOINTS],
    /// The joints whose servo turns the other way than the description says.
    pub reversed: Vec<String>,
    /// The RMS per coordinate of the best fit with the description's directions \[m\]
    /// (the same as [`ChainFit::rms_m`] when none is reversed).
    pub rms_with_start_signs_m: f64,
    /// θ of the start (zero offsets and lengths 0, the frame aligned when free).
    pub theta_start: ChainTheta,
    /// The solution.
    pub solved: Solved<ChainTheta>,
    /// The parameters fitted (free and determined by the data), as indices of θ.
    pub fitted: Vec<usize>,
    /// The parameters held, and why.
    pub undetermined: Vec<Undetermined<ChainParam>>,
    /// One standard error of every fitted parameter (internal unit), by index of θ.
    pub standard_errors: Vec<(usize, f64)>,
    /// Per pose: the point residual of the start \[m\].
    pub before_m: Vec<f64>,
    /// Per pose: the point residual of the fit \[m\].
    pub after_m: Vec<f64>,
    /// Indices of the poses flagged as outliers.
    pub outliers: Vec<usize>,
    /// RMS per coordinate of the start over the poses not flagged \[m\].
    pub rms_before_m: f64,
    /// RMS per coordinate of the fit over the poses not flagged \[m\].
    pub rms_m: f64,
    /// Largest point residual of the fit \[m\].
    pub max_m: f64,
}

impl ChainFit {
    /// The fitted description.
    pub fn arm(&self, start: &ChainArm) -> Result<ChainArm, FitError> {
        arm_of(start, &self.signs, &self.solved.theta)
            .map_err(|e| FitError::InvalidChain(e.to_string()))
    }

    /// The fitted measurement frame `base_T_meas`.
    pub fn frame(&self) -> Isometry3<f64> {
        frame(&self.solved.theta)
    }
}

/// One sign combination fitted.
struct Attempt {
    signs: [i8; CHAIN_JOINTS],
    theta_start: ChainTheta,
    solved: Solved<ChainTheta>,
    free: Vec<usize>,
    undetermined: Vec<Undetermined<ChainParam>>,
    rms_m: f64,
}

/// θ at the start for `signs`: zero offsets and lengths 0, the frame the Kabsch alignment
/// of the measured points onto the predicted ones when it is free (else the identity).
fn start_theta(
    start: &ChainArm,
    signs: &[i8; CHAIN_JOINTS],
    data: &Measurements<u16>,
    groups: ChainGroups,
) -> ChainTheta {
    let mut theta = [0.0; CHAIN_PARAMS];
    if !groups.frame {
        return theta;
    }
    let Ok(arm) = arm_of(start, signs, &theta) else {
        return theta;
    };
    let meas: Vec<Vector3<f64>> = data.poses.iter().map(|p| p.meas_p_tool).collect();
    let base: Vec<Vector3<f64>> = data
        .poses
        .iter()
        .map(|p| {
            arm.tool_point_and_approach(&arm.angles_from_ticks(&p.ticks))
                .0
        })
        .collect();
    super::set_frame(&mut theta, &align(&meas, &base));
    theta
}

/// The fit of one sign combination: identified, solved, weak parameters held.
fn attempt(
    start: &ChainArm,
    signs: [i8; CHAIN_JOINTS],
    data: &Measurements<u16>,
    opts: &ChainFitOptions,
) -> Attempt {
    let theta_start = start_theta(start, &signs, data, opts.groups);
    let model = ChainModel::new(start, signs, &data.poses);
    let name = |k: usize| ChainParam::at(start, k);
    let is_frame = |k: usize| k >= FRAME;
    let ones = vec![1.0; data.poses.len()];
    let all_free = opts.groups.free();
    let jac = model.jacobian(&theta_start, &ones, &all_free);
    let (mut free, mut undetermined) =
        identify_with(&jac, &all_free, &theta_start, &name, &is_frame);
    let mut solved = solve(&model, theta_start, &free, opts.loss);
    // Hold the weakest parameter while one is above its limit, and refit.
    loop {
        let jac = model.jacobian(&solved.theta, &solved.weights, &free);
        let weighted = model.residuals(&solved.theta, &solved.weights);
        let errors = standard_errors_with(&jac, &weighted, &free, &|k| k);
        // An arm parameter first, as `identify` prefers: a pan zero the frame can turn
        // for is held, not the frame's translation that makes up for the pan axis being
        // off the origin.
        let weak: Vec<(usize, f64, f64)> = errors
            .iter()
            .map(|&(k, se)| (k, se, se / weak_limit(k)))
            // Above its limit, or not a number (a column the data do not see).
            .filter(|(_, _, ratio)| ratio.is_nan() || *ratio > 1.0)
            .collect();
        let worst = weak
            .iter()
            .filter(|w| w.0 < FRAME)
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .or_else(|| weak.iter().max_by(|a, b| a.2.total_cmp(&b.2)))
            .copied();
        let Some((k, se, _)) = worst else { break };
        free.retain(|&f| f != k);
        undetermined.push(Undetermined {
            held: name(k),
            value: theta_start[k],
            combination: vec![(name(k), 1.0)],
            reason: Reason::Weak { standard_error: se },
        });
        solved = solve(&model, theta_start, &free, opts.loss);
    }
    let (_, norms) = model.pose_norms(&solved.theta);
    let keep: Vec<bool> = norms
        .iter()
        .map(|d| *d <= OUTLIER_THRESHOLD * solved.scale_m)
        .collect();
    let (point, _) = model.pose_norms(&solved.theta);
    Attempt {
        signs,
        theta_start,
        rms_m: rms_per_coordinate(&point, &keep),
        solved,
        free,
        undetermined,
    }
}

/// The LM patience of the ranking fits (evaluations per free parameter + 1).
const QUICK_PATIENCE: usize = 20;
/// How many of the best-ranked other directions are fitted in full.
const RANKED: usize = 3;
/// The largest change of a link's length a fit may make \[m\]: beyond it the solution is
/// another arm (a mirror image of the structure fits the same points with a link turned
/// the other way), not this one calibrated.
pub const MAX_LENGTH_CHANGE_M: f64 = 0.01;
/// The largest zero offset a fit of other servo directions may make \[rad\] (45°).
pub const MAX_ZERO_OFFSET_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Whether θ is this arm calibrated: every link within [`MAX_LENGTH_CHANGE_M`] and every
/// zero within [`MAX_ZERO_OFFSET_RAD`].
fn plausible(theta: &ChainTheta) -> bool {
    theta[..CHAIN_JOINTS]
        .iter()
        .all(|d| d.abs() <= MAX_ZERO_OFFSET_RAD)
        && theta[CHAIN_JOINTS..FRAME]
            .iter()
            .all(|l| l.abs() <= MAX_LENGTH_CHANGE_M)
}

/// How many servos an attempt turns against `signs`.
fn reversals(a: &Attempt, signs: &[i8; CHAIN_JOINTS]) -> usize {
    a.signs.iter().zip(signs).filter(|(a, b)| a != b).count()
}

/// The RMS per coordinate of a plain fit of `signs`' zero offsets (and frame) \[m\].
fn quick_rms(
    start: &ChainArm,
    signs: [i8; CHAIN_JOINTS],
    data: &Measurements<u16>,
    opts: &ChainFitOptions,
) -> f64 {
    let theta_start = start_theta(start, &signs, data, opts.groups);
    let model = ChainModel::new(start, signs, &data.poses);
    // A ranking, not a fit: LM stops after about 20 evaluations per parameter (a wrong
    // direction does not converge, and would take 100 a parameter).
    let solved = solve_capped(
        &model,
        theta_start,
        &opts.groups.free(),
        Loss::LeastSquares,
        Some(QUICK_PATIENCE),
    );
    let (point, _) = model.pose_norms(&solved.theta);
    rms_per_coordinate(&point, &vec![true; point.len()])
}

/// Every combination of five signs, the description's first.
fn sign_combinations(start: [i8; CHAIN_JOINTS]) -> Vec<[i8; CHAIN_JOINTS]> {
    (0u32..32)
        .map(|mask| {
            std::array::from_fn(|j| {
                if mask >> j & 1 == 1 {
                    -start[j]
                } else {
                    start[j]
                }
            })
        })
        .collect()
}

/// Fits `start` to `data` (ticks of its five joints and measured tool points).
pub fn fit_chain(
    start: &ChainArm,
    data: &Measurements<u16>,
    opts: &ChainFitOptions,
) -> Result<ChainFit, FitError> {
    let free = opts.groups.free();
    let mut distinct: Vec<[u16; CHAIN_JOINTS]> = data.poses.iter().map(|p| p.ticks).collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() < free.len() {
        return Err(FitError::TooFewPoses {
            file: data.file.clone(),
            line: data.poses.last().map_or(0, |p| p.line),
            poses: distinct.len(),
            free: free.len(),
        });
    }
    let signs_start = start.joints.each_ref().map(|j| j.servo.sign);
    let with_start = attempt(start, signs_start, data, opts);
    // The other directions ranked by a plain least-squares fit of the zeros (and the
    // frame), then the best of them fitted as the description's were.
    let ranked = if opts.check_signs {
        let quick = ChainFitOptions {
            groups: ChainGroups {
                geometry: false,
                ..opts.groups
            },
            loss: Loss::LeastSquares,
            check_signs: false,
        };
        let mut ranked: Vec<([i8; CHAIN_JOINTS], f64)> = sign_combinations(signs_start)
            .into_iter()
            .skip(1)
            .map(|s| (s, quick_rms(start, s, data, &quick)))
            .filter(|(_, rms)| rms.is_finite())
            .collect();
        ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
        ranked.truncate(RANKED);
        ranked
    } else {
        Vec::new()
    };
    let fitted: Vec<Attempt> = ranked
        .into_iter()
        .map(|(s, _)| s)
        .map(|s| attempt(start, s, data, opts))
        .filter(|a| a.rms_m.is_finite() && plausible(&a.solved.theta))
        .collect();
    // The fewest servos turned among the fits within a fifth of the best: a structure's
    // mirror images fit the same points with more of them turned.
    let least = fitted.iter().map(|a| a.rms_m).fold(f64::INFINITY, f64::min);
    let best = fitted
        .into_iter()
        .filter(|a| a.rms_m <= 1.2 * least)
        .min_by(|a, b| {
            reversals(a, &signs_start)
                .cmp(&reversals(b, &signs_start))
                .then(a.rms_m.total_cmp(&b.rms_m))
        });
    let rms_with_start_signs_m = with_start.rms_m;
    let chosen = match best {
        Some(b) if b.rms_m < 0.5 * with_start.rms_m || !with_start.rms_m.is_finite() => b,
        _ => with_start,
    };
    let reversed = (0..CHAIN_JOINTS)
        .filter(|&j| chosen.signs[j] != signs_start[j])
        .map(|j| start.joints[j].name.clone())
        .collect();
    let model = ChainModel::new(start, chosen.signs, &data.poses);
    // The start is the description as it is: its own directions, no offsets.
    let start_model = ChainModel::new(start, signs_start, &data.poses);
    let (before_m, _) =
        start_model.pose_norms(&start_theta(start, &signs_start, data, opts.groups));
    let (after_m, after_all) = model.pose_norms(&chosen.solved.theta);
    let outliers: Vec<usize> = after_all
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > OUTLIER_THRESHOLD * chosen.solved.scale_m)
        .map(|(i, _)| i)
        .collect();
    let keep: Vec<bool> = (0..data.poses.len())
        .map(|i| !outliers.contains(&i))
        .collect();
    let jac = model.jacobian(&chosen.solved.theta, &chosen.solved.weights, &chosen.free);
    let weighted = model.residuals(&chosen.solved.theta, &chosen.solved.weights);
    let standard_errors = standard_errors_with(&jac, &weighted, &chosen.free, &|k| k);
    let fit = ChainFit {
        signs_start,
        signs: chosen.signs,
        reversed,
        rms_with_start_signs_m,
        theta_start: chosen.theta_start,
        fitted: chosen.free,
        undetermined: chosen.undetermined,
        standard_errors,
        rms_before_m: rms_per_coordinate(&before_m, &keep),
        rms_m: rms_per_coordinate(&after_m, &keep),
        max_m: after_m.iter().copied().fold(0.0, f64::max),
        before_m,
        after_m,
        outliers,
        solved: chosen.solved,
    };
    fit.arm(start)?;
    Ok(fit)
}

/// Held-out error of a chain fit by k-fold cross-validation, as [`crate::crossval`] does
/// for the Pioneer: pose `i` in fold `i mod k`, each fold predicted by a fit of the rest
/// with the same servo directions, free parameters and loss, from the same start.
pub fn cross_validate_chain(
    start: &ChainArm,
    data: &Measurements<u16>,
    opts: &ChainFitOptions,
    fit: &ChainFit,
    k: usize,
) -> CrossValidation {
    crate::crossval::k_fold(
        &data.poses,
        fit.fitted.len(),
        &fit.outliers,
        k,
        &|train, test| {
            let model = ChainModel::new(start, fit.signs, train);
            let solved = solve(&model, fit.theta_start, &fit.fitted, opts.loss);
            ChainModel::new(start, fit.signs, test)
                .pose_norms(&solved.theta)
                .0
        },
    )
}

/// The time of a chain arm's `calibrate --fit` per measured row, every servo direction
/// tried, link lengths and frame free \[s\]: measured on this project's 2-core machine,
/// release build, on 400 synthetic SO-101 rows (0.2 mm of noise, one servo reversed):
/// 4.5–5.2 s for the fit, 4.6–5.4 s with 5 folds (three runs each); the worked
/// example's 30 rows take 229 ms (`benches/calibration.rs`).
pub const CHAIN_FIT_S_PER_ROW: f64 = 12.5e-3;

/// The estimated time of a chain arm's `calibrate --fit` of `rows` measured rows with
/// `folds` folds of held-out error on this project's 2-core machine \[s\] (each fold
/// refits four fifths of the rows or more, its directions known: 1/32 of the fit).
pub fn chain_work_estimate_s(rows: usize, folds: usize) -> f64 {
    let refits = if folds >= 2 {
        0.8 * folds as f64 / 32.0
    } else {
        0.0
    };
    rows as f64 * CHAIN_FIT_S_PER_ROW * (1.0 + refits)
}
