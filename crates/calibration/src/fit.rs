//! The fit: Levenberg–Marquardt (the `levenberg-marquardt` crate, MINPACK's trust-region
//! method) on the tool-point residuals, inside iteratively reweighted least squares for a
//! robust loss, with the Jacobian from forward-mode dual numbers.
//!
//! Residual of pose i: r_i = p̂_M(θ; ticks_i) − p_M,i (3 rows), and with a measured
//! approach also L_a·(ẑ_M(θ) − z_M,i) (3 rows, L_a = [`APPROACH_WEIGHT_M`]). The loss
//! Σ ρ(|r_i|/σ̂) is minimised by IRLS: LM on Σ w_i |r_i|², then w_i = ψ(u_i)/u_i from the
//! new residuals, until the weights settle; σ̂ is the robust scale median|r_i|/1.538
//! (the median of a χ with 3 degrees of freedom), per coordinate. Poses with
//! |r_i| > 4.03 σ̂ are then flagged as outliers and the rest refitted by ordinary least
//! squares (weight 1, the flagged weight 0), until the flags settle: the robust loss
//! finds the outliers, and the poses that remain keep the efficiency of least squares.

use arm::Arm;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, Isometry3, Matrix3, Point3, Vector3};
use nalgebra_lm as lm;

use crate::dual::Real;
use crate::identify::{self, Undetermined};
use crate::measurements::{Measurements, Pose};
use crate::model::{Fixed, dual_theta, predict};
use crate::params::{self, Groups, PARAM_COUNT, Param, ParamError};

/// Weight of a measured approach direction: an error of 1 rad counts as this many
/// metres of tool-point error (so 1 mrad ≈ 0.1 mm).
pub const APPROACH_WEIGHT_M: f64 = 0.1;

/// Median of the χ distribution with 3 degrees of freedom: median |r| / σ for a 3-D
/// Gaussian error of σ per coordinate.
const CHI3_MEDIAN: f64 = 1.5381;

/// A pose is an outlier when |r| > this × σ̂ (√ of the χ²₃ 99.9 % quantile 16.27).
pub const OUTLIER_THRESHOLD: f64 = 4.033;

/// The smallest robust scale σ̂ used for weights \[m\] (exact synthetic data would
/// otherwise weigh every pose by its round-off).
const MIN_SCALE_M: f64 = 1e-6;

/// The robust loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// Plain least squares (every pose weighs the same).
    LeastSquares,
    /// Huber: quadratic up to 2.33 σ̂ (of the 3-D residual), linear beyond.
    Huber,
    /// Cauchy (Lorentzian): ρ(u) = c²/2·ln(1 + (u/c)²), c = 4 σ̂; a gross error's
    /// influence falls to nearly nothing.
    Cauchy,
}

impl Loss {
    /// The IRLS weight of a residual of `u` robust scales.
    pub fn weight(self, u: f64) -> f64 {
        match self {
            Loss::LeastSquares => 1.0,
            Loss::Huber => {
                const K: f64 = 2.33;
                if u <= K { 1.0 } else { K / u }
            }
            Loss::Cauchy => {
                const C: f64 = 4.0;
                1.0 / (1.0 + (u / C) * (u / C))
            }
        }
    }
}

/// A loss name that is none of `cauchy`, `huber` and `none`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected cauchy, huber or none, got {0:?}")]
pub struct UnknownLoss(pub String);

impl std::str::FromStr for Loss {
    type Err = UnknownLoss;

    /// `cauchy`, `huber`, or `none` (plain least squares).
    fn from_str(text: &str) -> Result<Loss, UnknownLoss> {
        match text {
            "cauchy" => Ok(Loss::Cauchy),
            "huber" => Ok(Loss::Huber),
            "none" => Ok(Loss::LeastSquares),
            other => Err(UnknownLoss(other.to_string())),
        }
    }
}

/// What the fit may change and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// The parameter groups that are free (centres and scales always are).
    pub groups: Groups,
    /// The robust loss.
    pub loss: Loss,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            groups: Groups {
                geometry: false,
                frame: false,
            },
            loss: Loss::Cauchy,
        }
    }
}

/// Why a fit cannot be made (bad input: exit 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer distinct poses than free parameters.
    #[error(
        "{file}:{line}: {poses} distinct measured poses for {free} free parameters; at least \
         {free} are needed (plan them with `calibrate --plan`)"
    )]
    TooFewPoses {
        /// The measurements file.
        file: String,
        /// Its last pose's line.
        line: usize,
        /// Distinct tick vectors given.
        poses: usize,
        /// Parameters free.
        free: usize,
    },
    /// The fit left the values a description allows.
    #[error("the fit did not give a valid description: {0}")]
    Invalid(#[from] ParamError),
    /// A chain arm's fitted values do not make an arm of its structure.
    #[error("the fit did not give a valid description: {0}")]
    InvalidChain(String),
}

/// The outcome of the LM + IRLS iterations for one free set.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved<Theta = [f64; PARAM_COUNT]> {
    /// The parameters at the end.
    pub theta: Theta,
    /// The final IRLS weight of every pose.
    pub weights: Vec<f64>,
    /// The robust scale σ̂ per coordinate \[m\].
    pub scale_m: f64,
    /// IRLS rounds run.
    pub rounds: usize,
    /// Residual evaluations made by LM, over all rounds.
    pub evaluations: usize,
    /// How the last LM run ended (the crate's termination reason).
    pub termination: String,
    /// Whether every LM run ended by converging.
    pub converged: bool,
}

/// A complete fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// θ of the starting description (and the aligned frame when the frame is free).
    pub theta_start: [f64; PARAM_COUNT],
    /// The solution.
    pub solved: Solved,
    /// The parameters fitted (free and determined by the data).
    pub fitted: Vec<Param>,
    /// The parameters or combinations the data cannot determine; each names the
    /// parameter held at its start value.
    pub undetermined: Vec<Undetermined>,
    /// One standard error of every fitted parameter, in its internal unit.
    pub standard_errors: Vec<(Param, f64)>,
    /// Per pose: the point residual |p̂ − p| of the start \[m\].
    pub before_m: Vec<f64>,
    /// Per pose: the point residual of the fit \[m\].
    pub after_m: Vec<f64>,
    /// Indices of the poses flagged as outliers (|r| > 4.03 σ̂).
    pub outliers: Vec<usize>,
    /// RMS point residual per coordinate over the poses not flagged, start \[m\].
    pub rms_before_m: f64,
    /// RMS point residual per coordinate over the poses not flagged, fit \[m\].
    pub rms_m: f64,
    /// Largest point residual of the fit, outliers included \[m\].
    pub max_m: f64,
}

impl Fit {
    /// The fitted arm description (`start` with the fitted values).
    pub fn arm(&self, start: &Arm) -> Result<Arm, ParamError> {
        params::to_arm(start, &self.solved.theta)
    }

    /// Largest point residual of the start, outliers included \[m\].
    pub fn max_before_m(&self) -> f64 {
        self.before_m.iter().copied().fold(0.0, f64::max)
    }

    /// The fitted measurement frame `base_T_meas`.
    pub fn frame(&self) -> Isometry3<f64> {
        params::frame(&self.solved.theta)
    }
}

/// Rows of residuals for one pose.
fn rows_of(pose: &Pose) -> usize {
    if pose.meas_approach.is_some() { 6 } else { 3 }
}

/// Residuals and (optionally) Jacobian columns for the free parameters.
pub(crate) struct Model<'a> {
    pub fixed: Fixed,
    pub poses: &'a [Pose],
    pub rows: usize,
}

impl<'a> Model<'a> {
    pub fn new(start: &Arm, poses: &'a [Pose]) -> Model<'a> {
        Model {
            fixed: Fixed::of(start),
            poses,
            rows: poses.iter().map(rows_of).sum(),
        }
    }

    /// The residual rows of one pose (3 or 6) at θ.
    fn pose_rows<T: Real>(&self, theta: &[T; PARAM_COUNT], pose: &Pose, out: &mut Vec<T>) {
        let (p, a) = predict(theta, &self.fixed, &pose.ticks);
        for (pi, mi) in p.iter().zip(pose.meas_p_tool.iter()) {
            out.push(*pi - T::cst(*mi));
        }
        if let Some(m) = pose.meas_approach {
            for (ai, mi) in a.iter().zip(m.iter()) {
                out.push((*ai - T::cst(*mi)).scale(APPROACH_WEIGHT_M));
            }
        }
    }

    /// Per-pose point residual |p̂ − p| \[m\] and whole residual norm (with approach).
    pub fn pose_norms(&self, theta: &[f64; PARAM_COUNT]) -> (Vec<f64>, Vec<f64>) {
        let mut rows = Vec::with_capacity(6);
        self.poses
            .iter()
            .map(|pose| {
                rows.clear();
                self.pose_rows(theta, pose, &mut rows);
                let point = (rows[0] * rows[0] + rows[1] * rows[1] + rows[2] * rows[2]).sqrt();
                let all = rows.iter().map(|r| r * r).sum::<f64>().sqrt();
                (point, all)
            })
            .unzip()
    }

    /// Weighted residuals √w_i·r_i.
    pub fn residuals(&self, theta: &[f64; PARAM_COUNT], weights: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.rows);
        for (pose, w) in self.poses.iter().zip(weights) {
            let from = out.len();
            self.pose_rows(theta, pose, &mut out);
            let s = w.sqrt();
            out[from..].iter_mut().for_each(|r| *r *= s);
        }
        out
    }

    /// The weighted Jacobian √w_i·∂r_i/∂θ (rows × free parameters), from dual numbers.
    pub fn jacobian(
        &self,
        theta: &[f64; PARAM_COUNT],
        weights: &[f64],
        free: &[usize],
    ) -> DMatrix<f64> {
        let dual = dual_theta(theta);
        let mut j = DMatrix::zeros(self.rows, free.len());
        let mut row = 0;
        let mut rows = Vec::with_capacity(6);
        for (pose, w) in self.poses.iter().zip(weights) {
            rows.clear();
            self.pose_rows(&dual, pose, &mut rows);
            let s = w.sqrt();
            for r in &rows {
                for (c, &k) in free.iter().enumerate() {
                    j[(row, c)] = s * r.d[k];
                }
                row += 1;
            }
        }
        j
    }
}

/// What LM inside IRLS fits: residual rows per pose at a parameter vector θ. The
/// Pioneer's model ([`Model`]) and a chain arm's (`crate::chain`) implement it.
pub(crate) trait PoseModel {
    /// The parameter vector.
    type Theta: Copy + AsRef<[f64]> + AsMut<[f64]>;
    /// How many poses.
    fn pose_count(&self) -> usize;
    /// Per pose: the point residual |p̂ − p| \[m\] and the whole residual's norm.
    fn pose_norms(&self, theta: &Self::Theta) -> (Vec<f64>, Vec<f64>);
    /// Weighted residuals √w_i·r_i (non-finite where θ gives no arm).
    fn residuals(&self, theta: &Self::Theta, weights: &[f64]) -> Vec<f64>;
    /// The weighted Jacobian √w_i·∂r_i/∂θ (rows × free parameters).
    fn jacobian(&self, theta: &Self::Theta, weights: &[f64], free: &[usize]) -> DMatrix<f64>;
}

impl PoseModel for Model<'_> {
    type Theta = [f64; PARAM_COUNT];

    fn pose_count(&self) -> usize {
        self.poses.len()
    }

    fn pose_norms(&self, theta: &Self::Theta) -> (Vec<f64>, Vec<f64>) {
        Model::pose_norms(self, theta)
    }

    fn residuals(&self, theta: &Self::Theta, weights: &[f64]) -> Vec<f64> {
        Model::residuals(self, theta, weights)
    }

    fn jacobian(&self, theta: &Self::Theta, weights: &[f64], free: &[usize]) -> DMatrix<f64> {
        Model::jacobian(self, theta, weights, free)
    }
}

/// The LM problem over the free parameters, with fixed IRLS weights.
struct Problem<'b, M: PoseModel> {
    model: &'b M,
    theta: M::Theta,
    free: &'b [usize],
    weights: &'b [f64],
}

impl<M: PoseModel> LeastSquaresProblem<f64, lm::Dyn, lm::Dyn> for Problem<'_, M> {
    type ResidualStorage = lm::VecStorage<f64, lm::Dyn, lm::U1>;
    type JacobianStorage = lm::VecStorage<f64, lm::Dyn, lm::Dyn>;
    type ParameterStorage = lm::VecStorage<f64, lm::Dyn, lm::U1>;

    fn set_params(&mut self, x: &lm::DVector<f64>) {
        for (&k, &v) in self.free.iter().zip(x.iter()) {
            self.theta.as_mut()[k] = v;
        }
    }

    fn params(&self) -> lm::DVector<f64> {
        let theta = self.theta.as_ref();
        lm::DVector::from_iterator(self.free.len(), self.free.iter().map(|&k| theta[k]))
    }

    fn residuals(&self) -> Option<lm::DVector<f64>> {
        let r = self.model.residuals(&self.theta, self.weights);
        r.iter()
            .all(|v| v.is_finite())
            .then(|| lm::DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<lm::DMatrix<f64>> {
        let j = self.model.jacobian(&self.theta, self.weights, self.free);
        j.iter()
            .all(|v| v.is_finite())
            .then(|| lm::DMatrix::from_column_slice(j.nrows(), j.ncols(), j.as_slice()))
    }
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The robust scale σ̂ per coordinate of residual norms \[m\].
pub(crate) fn robust_scale(norms: &[f64]) -> f64 {
    (median(norms) / CHI3_MEDIAN).max(MIN_SCALE_M)
}

/// LM inside IRLS from `theta0`, changing only `free`.
pub(crate) fn solve<M: PoseModel>(
    model: &M,
    theta0: M::Theta,
    free: &[usize],
    loss: Loss,
) -> Solved<M::Theta> {
    solve_capped(model, theta0, free, loss, None)
}

/// [`solve`] with LM's patience (its evaluations per free parameter + 1) capped where
/// given.
pub(crate) fn solve_capped<M: PoseModel>(
    model: &M,
    theta0: M::Theta,
    free: &[usize],
    loss: Loss,
    patience: Option<usize>,
) -> Solved<M::Theta> {
    const MAX_ROUNDS: usize = 12;
    let n = model.pose_count();
    let mut weights = vec![1.0; n];
    let mut theta = theta0;
    let mut evaluations = 0;
    let mut termination = String::from("no parameter is free");
    let mut converged = true;
    let mut scale_m = MIN_SCALE_M;
    let mut rounds = 0;
    let solver = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-12)
        .with_gtol(1e-12);
    let solver = match patience {
        Some(p) => solver.with_patience(p),
        None => solver,
    };
    // One weighted LM solve of the free parameters from `theta` (none when nothing is free).
    let mut minimize = |theta: M::Theta, weights: &[f64]| {
        if free.is_empty() {
            return theta;
        }
        let (done, report) = solver.minimize(Problem {
            model,
            theta,
            free,
            weights,
        });
        evaluations += report.number_of_evaluations;
        converged &= report.termination.was_successful();
        termination = format!("{:?}", report.termination);
        done.theta
    };
    while rounds < MAX_ROUNDS {
        rounds += 1;
        theta = minimize(theta, &weights);
        let (_, norms) = model.pose_norms(&theta);
        scale_m = robust_scale(&norms);
        let new: Vec<f64> = norms.iter().map(|d| loss.weight(d / scale_m)).collect();
        let change = new
            .iter()
            .zip(&weights)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        weights = new;
        if loss == Loss::LeastSquares || change < 1e-4 {
            break;
        }
    }
    if loss != Loss::LeastSquares {
        // Refit the poses the robust fit does not flag, by ordinary least squares (full
        // efficiency for them, no down-weighting bias); repeat while the flags change.
        let mut previous: Option<Vec<bool>> = None;
        for _ in 0..3 {
            let (_, norms) = model.pose_norms(&theta);
            let flagged: Vec<bool> = norms
                .iter()
                .map(|d| *d > OUTLIER_THRESHOLD * scale_m)
                .collect();
            if previous.as_ref() == Some(&flagged) {
                break;
            }
            weights = flagged.iter().map(|&f| if f { 0.0 } else { 1.0 }).collect();
            theta = minimize(theta, &weights);
            rounds += 1;
            let (_, norms) = model.pose_norms(&theta);
            let kept: Vec<f64> = norms
                .iter()
                .zip(&flagged)
                .filter(|(_, f)| !**f)
                .map(|(d, _)| *d)
                .collect();
            scale_m = robust_scale(&kept);
            previous = Some(flagged);
        }
    }
    Solved {
        theta,
        weights,
        scale_m,
        rounds,
        evaluations,
        termination,
        converged,
    }
}

/// The rigid transform `base_T_meas` that best maps the measured points onto the points
/// `base_p` the start arm predicts (Kabsch/Horn, by SVD of the cross-covariance).
pub(crate) fn align(meas: &[Vector3<f64>], base_p: &[Vector3<f64>]) -> Isometry3<f64> {
    let n = meas.len().max(1) as f64;
    let cm = meas.iter().sum::<Vector3<f64>>() / n;
    let cb = base_p.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (m, b) in meas.iter().zip(base_p) {
        h += (m - cm) * (b - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Isometry3::identity();
    };
    let mut d = Matrix3::identity();
    if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = v_t.transpose() * d * u.transpose();
    let rot = nalgebra::UnitQuaternion::from_matrix(&r);
    let t = cb - rot * cm;
    Isometry3::from_parts(nalgebra::Translation3::from(t), rot)
}

/// The start θ: the start arm, and the measurement frame aligned to its predictions
/// when the frame is free (the identity otherwise).
pub fn start_theta(start: &Arm, data: &Measurements, groups: Groups) -> [f64; PARAM_COUNT] {
    let identity = params::from_arm(start, &Isometry3::identity());
    if !groups.frame {
        return identity;
    }
    let fixed = Fixed::of(start);
    let base_p: Vec<Vector3<f64>> = data
        .poses
        .iter()
        .map(|p| Vector3::from(predict(&identity, &fixed, &p.ticks).0))
        .collect();
    let meas: Vec<Vector3<f64>> = data.poses.iter().map(|p| p.meas_p_tool).collect();
    params::from_arm(start, &align(&meas, &base_p))
}

/// The indices of the free parameters of `groups`.
pub fn free_indices(groups: Groups) -> Vec<usize> {
    Param::all()
        .iter()
        .filter(|p| groups.includes(**p))
        .map(|p| p.index())
        .collect()
}

pub(crate) fn rms_per_coordinate(norms: &[f64], keep: &[bool]) -> f64 {
    let (sum, count) = norms
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .fold((0.0, 0usize), |(s, c), (d, _)| (s + d * d, c + 1));
    if count == 0 {
        0.0
    } else {
        (sum / (3 * count) as f64).sqrt()
    }
}

fn standard_errors_at(model: &Model<'_>, solved: &Solved, free: &[usize]) -> Vec<(Param, f64)> {
    let jac = model.jacobian(&solved.theta, &solved.weights, free);
    let weighted = model.residuals(&solved.theta, &solved.weights);
    identify::standard_errors(&jac, &weighted, free)
}

/// Holds, one at a time, the fitted parameter that left its range or whose standard
/// error is furthest above [`identify::weak_limit`], and refits, until none is: data
/// that barely determine a parameter do not get to fit it to their noise.
fn hold_weak(
    start: &Arm,
    model: &Model<'_>,
    theta_start: [f64; PARAM_COUNT],
    mut free: Vec<usize>,
    mut undetermined: Vec<Undetermined>,
    mut solved: Solved,
    loss: Loss,
) -> Result<(Vec<usize>, Vec<Undetermined>, Solved), FitError> {
    while !free.is_empty() {
        let (k, reason) = match params::to_arm(start, &solved.theta) {
            Err(ParamError::OutOfRange { param, value, .. }) => {
                (param.index(), identify::Reason::OutOfRange { value })
            }
            Ok(_) => {
                let worst = standard_errors_at(model, &solved, &free)
                    .into_iter()
                    .map(|(p, se)| (p, se, se / identify::weak_limit(p)))
                    .filter(|(_, _, ratio)| ratio.is_nan() || *ratio > 1.0)
                    .max_by(|a, b| a.2.total_cmp(&b.2));
                match worst {
                    None => break,
                    Some((p, se, _)) => (p.index(), identify::Reason::Weak { standard_error: se }),
                }
            }
        };
        if !free.contains(&k) {
            // A held parameter out of range: the start itself is invalid.
            return Err(FitError::Invalid(
                match params::to_arm(start, &solved.theta) {
                    Err(e) => e,
                    Ok(_) => break,
                },
            ));
        }
        free.retain(|&f| f != k);
        undetermined.push(Undetermined {
            held: Param::from_index(k),
            value: theta_start[k],
            combination: vec![(Param::from_index(k), 1.0)],
            reason,
        });
        solved = solve(model, theta_start, &free, loss);
    }
    params::to_arm(start, &solved.theta)?;
    Ok((free, undetermined, solved))
}

/// The time of `calibrate --fit` per measured row \[s\]: reading, the fit and the report.
/// Measured on this project's 2-core machine with 2000 rows (the worked example's 40
/// repeated with 0.3 mm of noise), release build, load about 3.5: 7.5 s, 3.75 ms a row
/// (the dev build, calibration at opt-level 2, load about 7: 400 rows in 4.8 s, 2000 in
/// 25.2 s, linear in the rows).
pub const FIT_S_PER_ROW: f64 = 3.75e-3;

/// The estimated time of `calibrate --fit` of `rows` measured rows with `folds` folds of
/// held-out error on this project's 2-core machine \[s\]: each fold refits four fifths of
/// the rows or more.
pub fn work_estimate_s(rows: usize, folds: usize) -> f64 {
    let refits = if folds >= 2 { 0.8 * folds as f64 } else { 0.0 };
    rows as f64 * FIT_S_PER_ROW * (1.0 + refits)
}

/// Fits `start` to `data`: identifies what the data determine, holds the rest at the
/// start values, solves, flags outliers and computes standard errors.
pub fn fit(start: &Arm, data: &Measurements, opts: &FitOptions) -> Result<Fit, FitError> {
    let all_free = free_indices(opts.groups);
    let poses = data.poses.len();
    // A pose measured twice adds no new equations: count distinct tick vectors.
    let mut distinct: Vec<[u8; 5]> = data.poses.iter().map(|p| p.ticks).collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() < all_free.len() {
        return Err(FitError::TooFewPoses {
            file: data.file.clone(),
            line: data.poses.last().map_or(0, |p| p.line),
            poses: distinct.len(),
            free: all_free.len(),
        });
    }
    let theta_start = start_theta(start, data, opts.groups);
    let model = Model::new(start, &data.poses);
    let ones = vec![1.0; poses];
    let jac = model.jacobian(&theta_start, &ones, &all_free);
    let (free, undetermined) = identify::identify(&jac, &all_free, &theta_start);
    let solved = solve(&model, theta_start, &free, opts.loss);
    // What a degenerate start hid may show at the solution: check once more there.
    let jac = model.jacobian(&solved.theta, &solved.weights, &free);
    let (free2, more) = identify::identify(&jac, &free, &solved.theta);
    let (free, undetermined, solved) = if more.is_empty() {
        (free, undetermined, solved)
    } else {
        let mut und = undetermined;
        und.extend(more);
        let again = solve(&model, theta_start, &free2, opts.loss);
        (free2, und, again)
    };
    let (free, undetermined, solved) = hold_weak(
        start,
        &model,
        theta_start,
        free,
        undetermined,
        solved,
        opts.loss,
    )?;
    let (before_m, _) = model.pose_norms(&theta_start);
    let (after_m, after_all) = model.pose_norms(&solved.theta);
    let outliers: Vec<usize> = after_all
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > OUTLIER_THRESHOLD * solved.scale_m)
        .map(|(i, _)| i)
        .collect();
    let keep: Vec<bool> = (0..poses).map(|i| !outliers.contains(&i)).collect();
    let standard_errors = standard_errors_at(&model, &solved, &free);
    Ok(Fit {
        theta_start,
        fitted: free.iter().map(|&k| Param::from_index(k)).collect(),
        undetermined,
        standard_errors,
        rms_before_m: rms_per_coordinate(&before_m, &keep),
        rms_m: rms_per_coordinate(&after_m, &keep),
        max_m: after_m.iter().copied().fold(0.0, f64::max),
        before_m,
        after_m,
        outliers,
        solved,
    })
}

/// The points the arm `arm` predicts for `poses` in the frame `base_t_meas` \[m\].
pub fn predicted_points(
    arm: &Arm,
    base_t_meas: &Isometry3<f64>,
    poses: &[Pose],
) -> Vec<Point3<f64>> {
    let theta = params::from_arm(arm, base_t_meas);
    let fixed = Fixed::of(arm);
    poses
        .iter()
        .map(|p| Point3::from(Vector3::from(predict(&theta, &fixed, &p.ticks).0)))
        .collect()
}
