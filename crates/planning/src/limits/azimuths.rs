//! The azimuths at which a cell is reachable: the union, over its samples inside the
//! limits, of the azimuths that put the sample's base angle inside the base limits.
//!
//! A sample with base angle q reaches the point of the cell's ring at azimuth θ when
//! q + θ lies inside the base limits (lo, hi) (mod 2π): θ ∈ [lo − q, hi − q], an arc of
//! the base range's width w. Over the samples' sorted angles with circular gaps gᵢ, the
//! union's measure is Σ min(gᵢ, w): the arcs of two neighbours overlap where their gap is
//! at most w. Removing a sample or narrowing w never grows it; that is the monotone
//! guarantee of [`super`].

use std::f64::consts::{PI, TAU};

/// The measure of the union of the arcs of width `w` at the sorted angles `q` \[rad\]
/// (Σ min(gap, w), at most 2π; 0 without angles).
pub(crate) fn union_measure(q: &[f64], w: f64) -> f64 {
    let (Some(&first), Some(&last)) = (q.first(), q.last()) else {
        return 0.0;
    };
    if w <= 0.0 {
        return 0.0;
    }
    let mut total = (first + TAU - last).min(w);
    for pair in q.windows(2) {
        total += (pair[1] - pair[0]).min(w);
    }
    total.min(TAU)
}

/// The union as arcs of azimuth `(a, b)`, `a ≤ b < a + 2π`, for the sorted base angles
/// `q` and base limits `yaw`; one arc `(−π, π)` when it is the whole circle.
pub(crate) fn arcs(q: &[f64], yaw: (f64, f64)) -> Vec<(f64, f64)> {
    let w = yaw.1 - yaw.0;
    let n = q.len();
    if n == 0 || w <= 0.0 {
        return Vec::new();
    }
    let gap = |i: usize| {
        if i + 1 < n {
            q[i + 1] - q[i]
        } else {
            q[0] + TAU - q[n - 1]
        }
    };
    // Runs of angles separated by gaps of at most w; the first starts after a wider gap.
    let Some(wide) = (0..n).find(|&i| gap(i) > w) else {
        return vec![(-PI, PI)];
    };
    let start = (wide + 1) % n;
    let u: Vec<f64> = (0..n)
        .map(|k| q[(start + k) % n] + if start + k >= n { TAU } else { 0.0 })
        .collect();
    let mut out = Vec::new();
    let mut run_start = u[0];
    for k in 0..n {
        if k + 1 == n || u[k + 1] - u[k] > w {
            // Angles q in [run_start, u[k]] reach θ in [lo − u[k], hi − run_start].
            out.push((yaw.0 - u[k], yaw.1 - run_start));
            if k + 1 < n {
                run_start = u[k + 1];
            }
        }
    }
    out
}

/// Whether azimuth `theta` lies on one of `arcs`.
pub(crate) fn on_arcs(arcs: &[(f64, f64)], theta: f64) -> bool {
    arcs.iter()
        .any(|&(a, b)| (theta - a).rem_euclid(TAU) <= b - a + 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arcs cover exactly the azimuths some angle serves (checked on a fine grid of
    /// azimuths against the definition), and their lengths add up to the measure.
    #[test]
    fn the_arcs_are_the_union_and_measure_it() {
        let cases: [(&[f64], (f64, f64)); 5] = [
            (&[0.0], (-1.0, 1.5)),
            (&[-3.0, -2.9, 0.1, 0.2, 3.0], (-0.3, 0.4)),
            (&[-1.0, 1.0], (-1.7, 1.7)),
            (&[-2.0, 0.0, 2.0], (-0.5, 0.5)),
            (&[0.5, 0.6, 0.7], (-2.0, 2.0)),
        ];
        for (q, yaw) in cases {
            let w = yaw.1 - yaw.0;
            let arcs = arcs(q, yaw);
            let length: f64 = arcs.iter().map(|(a, b)| b - a).sum::<f64>().min(TAU);
            assert!(
                (length - union_measure(q, w)).abs() < 1e-12,
                "{q:?} {yaw:?}: {arcs:?} {length} vs {}",
                union_measure(q, w)
            );
            for k in 0..3600 {
                let theta = -PI + TAU * (f64::from(k) + 0.5) / 3600.0;
                let served = q.iter().any(|&qi| {
                    let t = (qi + theta - yaw.0).rem_euclid(TAU);
                    t <= w
                });
                assert_eq!(on_arcs(&arcs, theta), served, "{q:?} {yaw:?} θ {theta}");
            }
        }
    }
}
