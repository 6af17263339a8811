//! The reach under one set of limits: per cell of the arm's plane, the azimuths it is
//! reachable at and its reachability index, from the limit-free samples of
//! [`super::samples`] that lie inside the limits.

use std::f64::consts::TAU;

use arm::Arm;
use rayon::prelude::*;

use super::azimuths::{arcs, on_arcs, union_measure};
use super::samples::{SWEEP, Scratch, full_range, sample_cell};
use super::window::{ARM_BOUNDS, Window};
use crate::workspace::map::Grid;
use crate::workspace::{MapError, MapSpec, Summary, fibonacci_sphere};

/// What one cell holds under a set of limits.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LimitCell {
    /// The arcs of azimuth `(a, b)` \[rad\] at which the cell's ring is reachable: some
    /// sample inside the limits of joints 2–5, clear at every azimuth, has its base
    /// angle plus the azimuth inside the base limits.
    pub arcs: Vec<(f64, f64)>,
    /// Their measure \[rad\], at most 2π.
    pub coverage_rad: f64,
    /// The fraction of the approach directions reached at azimuth 0 inside every limit
    /// and clear where it is (the map's reachability index).
    pub index: f64,
}

impl LimitCell {
    /// Whether some azimuth reaches the cell.
    pub fn reachable(&self) -> bool {
        self.coverage_rad > 0.0
    }

    /// Whether the point of the ring at azimuth `theta` \[rad\] is reachable.
    pub fn reachable_at(&self, theta: f64) -> bool {
        on_arcs(&self.arcs, theta)
    }
}

/// The reach of an arm under its limits, over the (r, z) grid of a map spec.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitMap {
    /// What was computed.
    pub spec: MapSpec,
    /// r of the first column's centre \[m\].
    pub r0_m: f64,
    /// z of the first row's centre \[m\].
    pub z0_m: f64,
    /// Columns (r).
    pub nr: usize,
    /// Rows (z).
    pub nz: usize,
    /// The cells, row-major: `iz * nr + ir`.
    pub cells: Vec<LimitCell>,
    /// The base limits \[rad\].
    pub yaw_limits: (f64, f64),
    /// Kinematic evaluations made.
    pub evaluations: u64,
}

/// Evaluates one cell's samples (in `scratch`) under `window`, with base limits `yaw`
/// and `directions` approach directions.
fn evaluate(
    scratch: &Scratch,
    window: &Window,
    yaw: (f64, f64),
    directions: usize,
    q: &mut Vec<f64>,
) -> LimitCell {
    q.clear();
    let mut hits = 0usize;
    let mut last = SWEEP;
    for s in &scratch.samples {
        let v = window.violations(s);
        if s.clear_everywhere && v & ARM_BOUNDS == 0 {
            q.push(s.q1);
        }
        // Samples come in direction order: count each direction once.
        if s.direction != SWEEP && s.direction != last && s.clear_here && v == 0 {
            hits += 1;
            last = s.direction;
        }
    }
    q.sort_unstable_by(f64::total_cmp);
    LimitCell {
        arcs: arcs(q, yaw),
        coverage_rad: union_measure(q, yaw.1 - yaw.0),
        index: hits as f64 / directions as f64,
    }
}

impl LimitMap {
    /// Computes the reach of `arm` under its own limits, in parallel over the cells; the
    /// result is the same, bit for bit, for any number of threads. `tick` is called once
    /// per cell done.
    pub fn compute(
        arm: &Arm,
        spec: &MapSpec,
        tick: &(dyn Fn() + Sync),
    ) -> Result<LimitMap, MapError> {
        let Grid { r0, z0, nr, nz } = spec.checked_grid(arm)?;
        let full = full_range(arm);
        let dirs = fibonacci_sphere(spec.directions);
        let window = Window::of(arm);
        let yaw = arm.all_limits()[0];
        let res = spec.resolution_m;
        let results: Vec<(LimitCell, u64)> = (0..nr * nz)
            .into_par_iter()
            .map_init(
                || (Scratch::default(), Vec::new()),
                |(scratch, q), idx| {
                    let (ir, iz) = (idx % nr, idx / nr);
                    let at = (r0 + ir as f64 * res, z0 + iz as f64 * res);
                    let evals = sample_cell(&full, spec, &dirs, at, scratch);
                    let cell = evaluate(scratch, &window, yaw, spec.directions, q);
                    tick();
                    (cell, evals)
                },
            )
            .collect();
        Ok(LimitMap {
            spec: spec.clone(),
            r0_m: r0,
            z0_m: z0,
            nr,
            nz,
            evaluations: results.iter().map(|(_, e)| *e).sum(),
            cells: results.into_iter().map(|(c, _)| c).collect(),
            yaw_limits: yaw,
        })
    }

    /// The centre (r, z) of the cell at column `ir`, row `iz` \[m\].
    pub fn center(&self, ir: usize, iz: usize) -> (f64, f64) {
        let res = self.spec.resolution_m;
        (self.r0_m + ir as f64 * res, self.z0_m + iz as f64 * res)
    }

    /// The volume cell `i` (`iz * nr + ir`) stands for: its area swept over the azimuths
    /// it is reachable at (Pappus) \[m³\].
    pub fn cell_volume(&self, i: usize) -> f64 {
        let res = self.spec.resolution_m;
        let (r, _) = self.center(i % self.nr, i / self.nr);
        r * res * res * self.cells[i].coverage_rad
    }

    /// Volume, volume-weighted mean index, maximum reach, reachable cells.
    pub fn summary(&self) -> Summary {
        let (mut volume, mut weighted, mut max_reach, mut count) = (0.0, 0.0, 0.0f64, 0);
        for (i, c) in self.cells.iter().enumerate() {
            if !c.reachable() {
                continue;
            }
            let v = self.cell_volume(i);
            volume += v;
            weighted += v * c.index;
            max_reach = max_reach.max(self.center(i % self.nr, i / self.nr).0);
            count += 1;
        }
        Summary {
            volume_m3: volume,
            mean_index: if volume > 0.0 { weighted / volume } else { 0.0 },
            max_reach_m: max_reach,
            reachable_cells: count,
            evaluations: self.evaluations,
        }
    }

    /// The reachable volume per radian of azimuth at `bins` azimuths evenly over
    /// (−π, π] (bin centres), \[m³/rad\]: the area of the cells reachable there, each
    /// weighted by its r. It integrates to the volume, to the bins' resolution.
    pub fn azimuth_profile(&self, bins: usize) -> Vec<(f64, f64)> {
        let res = self.spec.resolution_m;
        (0..bins)
            .map(|k| {
                let theta = -std::f64::consts::PI + TAU * (k as f64 + 0.5) / bins as f64;
                let density = self
                    .cells
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.reachable_at(theta))
                    .map(|(i, _)| self.center(i % self.nr, i / self.nr).0 * res * res)
                    .sum();
                (theta, density)
            })
            .collect()
    }
}
