//! Held-out error by k-fold cross-validation: every pose is predicted by a fit that did
//! not see it (the same free parameters and loss as the full fit, from the same start).

use arm::Arm;

use crate::fit::{Fit, FitOptions, Model, solve};
use crate::measurements::{Measurements, Pose};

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
    let free: Vec<usize> = fit.fitted.iter().map(|p| p.index()).collect();
    k_fold(&data.poses, free.len(), &fit.outliers, k, &|train, test| {
        let solved = solve(&Model::new(start, train), fit.theta_start, &free, opts.loss);
        Model::new(start, test).pose_norms(&solved.theta).0
    })
}

/// A fold's fit: the training poses and the test poses in, each test pose's point
/// residual \[m\] out.
pub(crate) type HeldOut<'a, T> = dyn Fn(&[Pose<T>], &[Pose<T>]) -> Vec<f64> + 'a;

/// The k-fold loop of any fit: pose `i` in fold `i mod k`; `held_out(train, test)` fits
/// the training poses and returns each test pose's point residual \[m\]. A fold with
/// fewer training poses than the `free` parameters is skipped.
pub(crate) fn k_fold<T: program::Tick>(
    poses: &[Pose<T>],
    free: usize,
    outliers: &[usize],
    k: usize,
    held_out: &HeldOut<'_, T>,
) -> CrossValidation {
    let n = poses.len();
    let k = k.clamp(2, n.max(2));
    let mut held_out_m = vec![None; n];
    let mut folds = 0;
    for fold in 0..k {
        let (test, train): (Vec<usize>, Vec<usize>) = (0..n).partition(|i| i % k == fold);
        if train.len() < free || test.is_empty() {
            continue;
        }
        let train_poses: Vec<_> = train.iter().map(|&i| poses[i].clone()).collect();
        let test_poses: Vec<_> = test.iter().map(|&i| poses[i].clone()).collect();
        for (&i, d) in test.iter().zip(held_out(&train_poses, &test_poses)) {
            held_out_m[i] = Some(d);
        }
        folds += 1;
    }
    let (sum, count) = held_out_m
        .iter()
        .enumerate()
        .filter(|(i, _)| !outliers.contains(i))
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
