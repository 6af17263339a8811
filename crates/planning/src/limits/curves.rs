//! Every limit curve in one pass: for each of the ten bounds, the reachable volume and
//! the mean index as functions of that bound over the servo's whole range, the other
//! bounds at their current values.
//!
//! One pass samples each cell once ([`super::samples`]) and reads all ten curves off its
//! samples. A sample lies inside a bound up to the tick where the bound, tightening,
//! passes it; per cell and bound the samples leave in that order, and the cell's azimuth
//! coverage is kept up to date as each leaves: its base angles sit on a circular list,
//! and removing one merges two gaps, changing Σ min(gap, w) by a constant amount
//! ([`super::azimuths`]). A base bound leaves the samples alone and narrows w; the
//! coverage is then Σ min(gap, w(t)) over the sorted gaps. A direction counts toward the
//! index up to the loosest tick at which one of its samples is still inside. Each curve
//! is therefore, tick for tick, what [`super::LimitMap::compute`] gives for the arm with
//! that one bound changed (tested to 1e-9 m³).

use std::f64::consts::TAU;

use arm::{Arm, Joint};
use rayon::prelude::*;

use super::change::{Bound, LimitChange, with_limits};
use super::samples::{SWEEP, Sample, Scratch, TICK_EPS, full_range, sample_cell};
use super::window::{ARM_BOUNDS, BOUNDS, Window};
use crate::workspace::map::Grid;
use crate::workspace::{MapError, MapSpec, fibonacci_sphere};

/// The steps of a curve: the 256 ticks, from the loosest (0 for a min, 255 for a max).
const STEPS: usize = 256;

/// One bound's curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The joint.
    pub joint: Joint,
    /// The servo's bound (the model's is [`LimitChange::model_bound`]).
    pub bound: Bound,
    /// The bound's current tick.
    pub current: u8,
    /// The ticks the bound can take with the others at their current values (those a
    /// `--set` accepts), ascending.
    pub ticks: Vec<u8>,
    /// The reachable volume at each of `ticks` \[m³\].
    pub volume_m3: Vec<f64>,
    /// The volume-weighted mean reachability index at each of `ticks`.
    pub mean_index: Vec<f64>,
}

impl Curve {
    /// The change that sets this bound to `tick`.
    pub fn change(&self, tick: u8) -> LimitChange {
        LimitChange {
            joint: self.joint,
            bound: self.bound,
            tick,
            asked_deg: None,
        }
    }

    /// The volume at `tick`, if the bound can take it \[m³\].
    pub fn volume_at(&self, tick: u8) -> Option<f64> {
        self.ticks
            .binary_search(&tick)
            .ok()
            .map(|k| self.volume_m3[k])
    }

    /// The volume gained per tick of relaxing the bound by `step` ticks from its current
    /// value (toward 0 for a min, 255 for a max; fewer where the range ends), read off the
    /// curve: `(ticks relaxed, m³ per tick)`, `(0, 0)` when it cannot be relaxed.
    pub fn sensitivity(&self, step: u8) -> (u8, f64) {
        let to = match self.bound {
            Bound::Min => self.current.saturating_sub(step),
            Bound::Max => self.current.saturating_add(step),
        };
        let moved = self.current.abs_diff(to);
        match (self.volume_at(self.current), self.volume_at(to)) {
            (Some(v0), Some(v1)) if moved > 0 => (moved, (v1 - v0) / f64::from(moved)),
            _ => (0, 0.0),
        }
    }
}

/// The ten curves, base min first, in joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct Curves {
    /// One per bound: `2·joint` the servo min, `2·joint + 1` the max.
    pub curves: Vec<Curve>,
    /// Kinematic evaluations made.
    pub evaluations: u64,
}

/// Per bound and step: Σ weight·coverage and Σ weight·coverage·index.
struct Sums {
    volume: Vec<[f64; STEPS]>,
    weighted: Vec<[f64; STEPS]>,
}

impl Sums {
    fn new() -> Sums {
        Sums {
            volume: vec![[0.0; STEPS]; BOUNDS],
            weighted: vec![[0.0; STEPS]; BOUNDS],
        }
    }

    fn add(&mut self, other: &Sums) {
        for b in 0..BOUNDS {
            for s in 0..STEPS {
                self.volume[b][s] += other.volume[b][s];
                self.weighted[b][s] += other.weighted[b][s];
            }
        }
    }
}

/// The tick of step `s` of bound `b`.
fn tick_of(b: usize, s: usize) -> usize {
    if b.is_multiple_of(2) {
        s
    } else {
        STEPS - 1 - s
    }
}

/// The last step at which `tick` is inside bound `b` (steps tighten it); `None` when it
/// is outside the bound at every step (a base angle beyond the servo's range).
fn last_step(b: usize, tick: f64) -> Option<usize> {
    let s = if b.is_multiple_of(2) {
        (tick + TICK_EPS).floor()
    } else {
        (STEPS - 1) as f64 - (tick - TICK_EPS).ceil()
    };
    (s >= 0.0).then(|| s.min((STEPS - 1) as f64) as usize)
}

/// The width of the base range \[rad\] at each step of the base's two bounds, the other at
/// its current tick (as [`arm::JointCalibration::limits`] computes it).
fn base_widths(arm: &Arm) -> [[f64; STEPS]; 2] {
    let j = &arm.joints[0];
    let (min, max) = (f64::from(j.servo.min), f64::from(j.servo.max));
    let mut out = [[0.0; STEPS]; 2];
    for (b, row) in out.iter_mut().enumerate() {
        for (s, width) in row.iter_mut().enumerate() {
            let (lo, hi) = if b == 0 {
                (tick_of(0, s) as f64, max)
            } else {
                (min, tick_of(1, s) as f64)
            };
            *width = if lo > hi {
                0.0
            } else {
                let (a, c) = (j.angle(lo), j.angle(hi));
                a.max(c) - a.min(c)
            };
        }
    }
    out
}

/// Per-thread work space of one cell's curves.
#[derive(Default)]
struct Work {
    violations: Vec<u16>,
    /// Samples that can count toward the volume of some curve, by base angle.
    by_angle: Vec<usize>,
    q: Vec<f64>,
    last: Vec<usize>,
    gap: Vec<f64>,
    prev: Vec<usize>,
    next: Vec<usize>,
    bucket_start: Vec<usize>,
    bucket: Vec<usize>,
    gaps: Vec<f64>,
}

/// Buckets `items` (positions 0..n) by `key` into `w.bucket`, by step, with starts in
/// `w.bucket_start` (counting sort).
fn bucket_by(w_start: &mut Vec<usize>, w_bucket: &mut Vec<usize>, keys: &[usize]) {
    w_start.clear();
    w_start.resize(STEPS + 1, 0);
    for &k in keys {
        w_start[k + 1] += 1;
    }
    for s in 0..STEPS {
        w_start[s + 1] += w_start[s];
    }
    w_bucket.clear();
    w_bucket.resize(keys.len(), 0);
    let mut fill = w_start.clone();
    for (i, &k) in keys.iter().enumerate() {
        w_bucket[fill[k]] = i;
        fill[k] += 1;
    }
}

/// The coverage \[rad\] at every step of a bound of joints 2–5, for the samples at the
/// sorted angles `w.q` with last steps `w.last`, base width `width`.
fn arm_bound_coverage(w: &mut Work, width: f64, out: &mut [f64; STEPS]) {
    let n = w.q.len();
    if n == 0 {
        out.fill(0.0);
        return;
    }
    w.gap.clear();
    w.prev.clear();
    w.next.clear();
    for k in 0..n {
        let g = if n == 1 {
            TAU
        } else if k + 1 < n {
            w.q[k + 1] - w.q[k]
        } else {
            w.q[0] + TAU - w.q[n - 1]
        };
        w.gap.push(g);
        w.prev.push((k + n - 1) % n);
        w.next.push((k + 1) % n);
    }
    let mut total: f64 = w.gap.iter().map(|g| g.min(width)).sum();
    let mut count = n;
    let (mut start, mut bucket) = (
        std::mem::take(&mut w.bucket_start),
        std::mem::take(&mut w.bucket),
    );
    bucket_by(&mut start, &mut bucket, &w.last);
    for (s, slot) in out.iter_mut().enumerate() {
        if s > 0 {
            // Those whose last step was s − 1 leave.
            for &x in &bucket[start[s - 1]..start[s]] {
                count -= 1;
                if count == 0 {
                    total = 0.0;
                    continue;
                }
                let (p, nx) = (w.prev[x], w.next[x]);
                let (g1, g2) = (w.gap[p], w.gap[x]);
                let merged = g1 + g2;
                total += merged.min(width) - g1.min(width) - g2.min(width);
                w.gap[p] = merged;
                w.next[p] = nx;
                w.prev[nx] = p;
            }
        }
        *slot = if count == 0 {
            0.0
        } else {
            total.clamp(0.0, TAU)
        };
    }
    w.bucket_start = start;
    w.bucket = bucket;
}

/// Adds one cell's ten curves, weighted by `weight` (r·res²), to `sums`.
fn cell_curves(
    samples: &[Sample],
    w: &mut Work,
    window: &Window,
    widths: &[[f64; STEPS]; 2],
    directions: usize,
    weight: f64,
    sums: &mut Sums,
) {
    if samples.is_empty() {
        return;
    }
    let current_width = widths[0][window.min[0] as usize];
    w.violations.clear();
    w.violations
        .extend(samples.iter().map(|s| window.violations(s)));
    // The samples that count toward some curve's volume, by base angle.
    w.by_angle.clear();
    w.by_angle.extend((0..samples.len()).filter(|&i| {
        samples[i].clear_everywhere && (w.violations[i] & ARM_BOUNDS).count_ones() <= 1
    }));
    w.by_angle
        .sort_unstable_by(|&x, &y| samples[x].q1.total_cmp(&samples[y].q1));
    let mut coverage = [0.0; STEPS];
    let mut hits = [0usize; STEPS + 1];
    for b in 0..BOUNDS {
        let joint = b / 2;
        let own = 1u16 << b;
        // The volume.
        if joint == 0 {
            // The same samples at every step; the width narrows.
            w.gaps.clear();
            let inside: Vec<f64> = w
                .by_angle
                .iter()
                .filter(|&&i| w.violations[i] & ARM_BOUNDS == 0)
                .map(|&i| samples[i].q1)
                .collect();
            let n = inside.len();
            for k in 0..n {
                w.gaps.push(if n == 1 {
                    TAU
                } else if k + 1 < n {
                    inside[k + 1] - inside[k]
                } else {
                    inside[0] + TAU - inside[n - 1]
                });
            }
            w.gaps.sort_unstable_by(f64::total_cmp);
            // Σ min(g, width) = Σ_{g < width} g + width · #{g ≥ width}.
            let mut below = 0usize;
            let mut below_sum = 0.0;
            // Widths shrink as the steps tighten: walk from the narrowest.
            for s in (0..STEPS).rev() {
                let width = widths[usize::from(b == 1)][s];
                while below < n && w.gaps[below] < width {
                    below_sum += w.gaps[below];
                    below += 1;
                }
                coverage[s] = if n == 0 || width <= 0.0 {
                    0.0
                } else {
                    (below_sum + width * (n - below) as f64).min(TAU)
                };
            }
        } else {
            w.q.clear();
            w.last.clear();
            for &i in &w.by_angle {
                if w.violations[i] & ARM_BOUNDS & !own == 0 {
                    // Joints 2–5 lie in the servo's range: always inside at step 0.
                    w.q.push(samples[i].q1);
                    w.last
                        .push(last_step(b, samples[i].tick[joint]).unwrap_or(0));
                }
            }
            arm_bound_coverage(w, current_width, &mut coverage);
        }
        // The index: each direction up to the loosest step one of its samples is inside.
        hits.fill(0);
        let mut k = 0;
        while k < samples.len() {
            let d = samples[k].direction;
            let mut best: Option<usize> = None;
            while k < samples.len() && samples[k].direction == d {
                let s = &samples[k];
                if d != SWEEP
                    && s.clear_here
                    && w.violations[k] & !own == 0
                    && let Some(l) = last_step(b, s.tick[joint])
                {
                    best = Some(best.map_or(l, |x: usize| x.max(l)));
                }
                k += 1;
            }
            if let Some(l) = best {
                hits[l] += 1;
            }
        }
        let mut count = 0usize;
        for s in (0..STEPS).rev() {
            count += hits[s];
            let v = weight * coverage[s];
            sums.volume[b][s] += v;
            sums.weighted[b][s] += v * (count as f64 / directions as f64);
        }
    }
}

/// All ten curves of `arm` in one pass over the map grid of `spec` (`tick` once per cell).
pub fn curves(arm: &Arm, spec: &MapSpec, tick: &(dyn Fn() + Sync)) -> Result<Curves, MapError> {
    let Grid { r0, z0, nr, nz } = spec.checked_grid(arm)?;
    let full = full_range(arm);
    let dirs = fibonacci_sphere(spec.directions);
    let window = Window::of(arm);
    let widths = base_widths(arm);
    let res = spec.resolution_m;
    // One sum per row, added in row order: the same for any number of threads.
    let rows: Vec<(Sums, u64)> = (0..nz)
        .into_par_iter()
        .map_init(
            || (Scratch::default(), Work::default()),
            |(scratch, w), iz| {
                let mut sums = Sums::new();
                let mut evals = 0;
                for ir in 0..nr {
                    let (r, z) = (r0 + ir as f64 * res, z0 + iz as f64 * res);
                    evals += sample_cell(&full, spec, &dirs, (r, z), scratch);
                    cell_curves(
                        &scratch.samples,
                        w,
                        &window,
                        &widths,
                        spec.directions,
                        r * res * res,
                        &mut sums,
                    );
                    tick();
                }
                (sums, evals)
            },
        )
        .collect();
    let mut sums = Sums::new();
    let mut evaluations = 0;
    for (row, e) in &rows {
        sums.add(row);
        evaluations += e;
    }
    let mut curves = Vec::with_capacity(BOUNDS);
    for b in 0..BOUNDS {
        let joint = Joint::ALL[b / 2];
        let bound = if b % 2 == 0 { Bound::Min } else { Bound::Max };
        let servo = arm.joints[b / 2].servo;
        let current = if bound == Bound::Min {
            servo.min
        } else {
            servo.max
        };
        let mut c = Curve {
            joint,
            bound,
            current,
            ticks: Vec::new(),
            volume_m3: Vec::new(),
            mean_index: Vec::new(),
        };
        for t in 0..=255u8 {
            if with_limits(arm, &[c.change(t)]).is_err() {
                continue;
            }
            let s = tick_of(b, usize::from(t));
            let v = sums.volume[b][s];
            c.ticks.push(t);
            c.volume_m3.push(v);
            c.mean_index.push(if v > 0.0 {
                sums.weighted[b][s] / v
            } else {
                0.0
            });
        }
        curves.push(c);
    }
    Ok(Curves {
        curves,
        evaluations,
    })
}
