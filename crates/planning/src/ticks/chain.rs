//! Dynamic programming over per-point tick candidates along a path.
//!
//! Each point `i` has candidates with a node cost (its programmed error); each pair of
//! neighbours a transition cost (what the motion between them does, e.g. how far the
//! tick-interpolated tip leaves the path). [`choose`] returns the candidate per point of
//! least total cost, exactly (Viterbi: O(n·k²)).

use arm::{Arm, JOINT_COUNT, JointAngles};

/// The candidate index per point minimising Σ node + Σ transition, with that total.
/// `node[i][a]` is the cost of candidate `a` at point `i`; `edge(i, a, b)` the cost of
/// moving from candidate `a` at point `i` to `b` at point `i + 1`. Points without
/// candidates make the choice empty.
pub fn choose(node: &[Vec<f64>], edge: impl Fn(usize, usize, usize) -> f64) -> (Vec<usize>, f64) {
    if node.is_empty() || node.iter().any(Vec::is_empty) {
        return (Vec::new(), f64::INFINITY);
    }
    let mut cost: Vec<f64> = node[0].clone();
    let mut back: Vec<Vec<usize>> = Vec::with_capacity(node.len());
    back.push(vec![0; node[0].len()]);
    for (i, here) in node.iter().enumerate().skip(1) {
        let mut next = Vec::with_capacity(here.len());
        let mut from = Vec::with_capacity(here.len());
        for (b, nb) in here.iter().enumerate() {
            let (a, c) = cost
                .iter()
                .enumerate()
                .map(|(a, ca)| (a, ca + edge(i - 1, a, b)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or((0, f64::INFINITY));
            next.push(c + nb);
            from.push(a);
        }
        cost = next;
        back.push(from);
    }
    let (mut k, total) = cost
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .map_or((0, f64::INFINITY), |(k, c)| (k, *c));
    let mut path = vec![0; node.len()];
    for i in (0..node.len()).rev() {
        path[i] = k;
        k = back[i][k];
    }
    (path, total)
}

/// The model angles at fraction `f` of the way from ticks `a` to `b`, moving linearly in
/// ticks as the servos do.
pub fn interpolated_ticks(
    arm: &Arm,
    a: &[u8; JOINT_COUNT],
    b: &[u8; JOINT_COUNT],
    f: f64,
) -> JointAngles {
    std::array::from_fn(|j| {
        let (ta, tb) = (f64::from(a[j]), f64::from(b[j]));
        arm.joints[j].angle(ta + (tb - ta) * f)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (no dependency needed for a few numbers).
    fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 1000.0
        }
    }

    #[test]
    fn dp_equals_brute_force_on_short_chains() {
        for seed in 1..40u64 {
            let mut r = numbers(seed * 7919);
            let n = 2 + (seed % 4) as usize;
            let k = 1 + (seed % 4) as usize;
            let node: Vec<Vec<f64>> = (0..n).map(|_| (0..k).map(|_| r()).collect()).collect();
            let edges: Vec<Vec<Vec<f64>>> = (0..n)
                .map(|_| (0..k).map(|_| (0..k).map(|_| r()).collect()).collect())
                .collect();
            let edge = |i: usize, a: usize, b: usize| edges[i][a][b];
            let (path, total) = choose(&node, edge);
            let cost = |p: &[usize]| {
                let mut c: f64 = p.iter().enumerate().map(|(i, &a)| node[i][a]).sum();
                for i in 1..n {
                    c += edge(i - 1, p[i - 1], p[i]);
                }
                c
            };
            let mut best = f64::INFINITY;
            for code in 0..k.pow(n as u32) {
                let p: Vec<usize> = (0..n).map(|i| code / k.pow(i as u32) % k).collect();
                best = best.min(cost(&p));
            }
            assert!(
                (total - best).abs() < 1e-12,
                "seed {seed}: {total} vs {best}"
            );
            assert!((cost(&path) - total).abs() < 1e-12);
        }
    }
}
