//! Held-out error by k-fold cross-validation: every pose is predicted by a fit that did
//! not see it (the same free parameters and loss as the full fit, from the same start).

use arm::Arm;

use crate::fit::{Fit, FitOptions, Model, solve};
use crate::measurements::Measurements;

/// The held-out error of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossValidation {
    /// Number of folds run.
    pub folds: usize,
    /// Per pose: its point residual \[m\] under the fit of the folds without it
    /// (`None` when its fold could not be fitted: too few poses left).
    pub held_out_m: Vec<Option<f64>>,
    /// RMS held-out residual per coordinate over the poses the full fit did not flag
    /// as outliers \[m\] (`None` when no fold could be fitted).
    pub rms_m: Option<f64>,
}

impl CrossValidation {
    /// Largest held-out point residual over the poses whose fold was fitted \[m\].
    pub fn max_m(&self) -> f64 {
        self.held_out_m
            .iter()
            .flatten()
            .copied()
            .fold(0.0, f64::max)
    }
}

/// Pose `i` is in fold `i mod k` (interleaved, so that folds span the plan).
pub fn cross_validate(
    start: &Arm,
    data: &Measurements,
    opts: &FitOptions,
    fit: &Fit,
    k: usize,
) -> CrossValidation {
    let n = data.poses.len();
    let k = k.clamp(2, n.max(2));
    let free: Vec<usize> = fit.fitted.iter().map(|p| p.index()).collect();
    let mut held_out_m = vec![None; n];
    let mut folds = 0;
    for fold in 0..k {
        let (test, train): (Vec<usize>, Vec<usize>) = (0..n).partition(|i| i % k == fold);
        if train.len() < free.len() || test.is_empty() {
            continue;
        }
        let train_poses: Vec<_> = train.iter().map(|&i| data.poses[i].clone()).collect();
        let model = Model::new(start, &train_poses);
        let solved = solve(&model, fit.theta_start, &free, opts.loss);
        let test_poses: Vec<_> = test.iter().map(|&i| data.poses[i].clone()).collect();
        let (norms, _) = Model::new(start, &test_poses).pose_norms(&solved.theta);
        for (&i, d) in test.iter().zip(norms) {
            held_out_m[i] = Some(d);
        }
        folds += 1;
    }
    let (sum, count) = held_out_m
        .iter()
        .enumerate()
        .filter(|(i, _)| !fit.outliers.contains(i))
        .filter_map(|(_, d)| *d)
        .fold((0.0, 0usize), |(s, c), d| (s + d * d, c + 1));
    CrossValidation {
        folds,
        held_out_m,
        rms_m: (count > 0).then(|| (sum / (3 * count) as f64).sqrt()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_held_out_residual_skips_the_poses_not_held_out() {
        let cv = CrossValidation {
            folds: 3,
            held_out_m: vec![Some(0.001), None, Some(0.003), Some(0.002)],
            rms_m: Some(0.002),
        };
        assert_eq!(cv.max_m(), 0.003);
        let none = CrossValidation {
            folds: 3,
            held_out_m: vec![None, None],
            rms_m: None,
        };
        assert_eq!(none.max_m(), 0.0);
    }
}
