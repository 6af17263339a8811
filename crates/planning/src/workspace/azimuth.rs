//! The azimuths at which each ring cell of a map is reached among box obstacles, and the
//! volume they give.
//!
//! A cell of the map stands for a ring about the yaw axis. Without boxes every azimuth is
//! alike, and the cell's base-angle arc says where it is reached ([`Cell::azimuth_coverage`]).
//! A box breaks the symmetry: the map then counts only the configurations clear of the
//! box swept about the axis, at every azimuth (a conservative answer, which blanks the
//! whole ring where the box stands at one azimuth). Here each cell is tried at
//! [`AZIMUTH_SAMPLES`] azimuths θ (every 2°): it is reached at θ when the conservative
//! answer says so ([`Cell::reachable_at`]), or when one of the cell's solutions at azimuth
//! 0 (for up to [`CANDIDATE_DIRECTIONS`] of the map's approach directions and its roll-0
//! pitch sweep, joints 2–5 inside their limits), turned by θ, has its base inside the limits and every link clear of every
//! box and above the plane there (a witness: [`AzimuthReach::witness`]).
//!
//! The cell's fraction of the circle is then its conservative coverage plus the samples
//! reached that the conservative answer does not cover; the volume over the azimuths
//! reached (Pappus, the cell's area times r times the angle) is at least the conservative
//! volume, and equal to it without boxes.

use std::f64::consts::{PI, TAU};

use arm::{Arm, IkSolutions, JointAngles};
use nalgebra::Vector3;
use rayon::prelude::*;

use super::directions::fibonacci_sphere;
use super::map::{Cell, Map, inside_but_base, wrap};

/// The azimuths each cell is tried at (every 2°).
pub const AZIMUTH_SAMPLES: usize = 180;

/// The most approach directions whose solutions are tried turned (with the roll-0 pitch
/// sweep's): fewer than a map's, since each is tried at every azimuth.
pub const CANDIDATE_DIRECTIONS: usize = 100;

/// The azimuth of sample `k` \[rad\]: the middle of its 2° slice of (−π, π].
pub fn azimuth(k: usize) -> f64 {
    -PI + (k as f64 + 0.5) * TAU / AZIMUTH_SAMPLES as f64
}

/// The azimuths at which each cell of a map is reached (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct AzimuthReach {
    /// Per cell (index `iz * nr + ir`): the fraction of the circle of azimuths at which the
    /// cell is reached, in 0..=1.
    pub fraction: Vec<f64>,
    /// Per cell: the samples reached (bit k for [`azimuth`]`(k)`), the conservative ones
    /// included.
    pub reached: Vec<[u64; 3]>,
}

/// The solutions at azimuth 0 of the point (r, 0, z), joints 2–5 inside their limits.
fn solutions(arm: &Arm, map: &Map, r: f64, z: f64, sols: &mut IkSolutions) -> Vec<JointAngles> {
    let target = Vector3::new(r, 0.0, z);
    let mut out = Vec::new();
    for a in fibonacci_sphere(map.spec.directions.min(CANDIDATE_DIRECTIONS)) {
        arm.ik_approach_into(&target, &a, sols);
        out.extend(sols.iter().map(|s| s.q).filter(|q| inside_but_base(arm, q)));
    }
    let steps = (TAU / map.spec.pitch_step_rad).round().max(1.0) as usize;
    for k in 0..steps {
        let phi = -PI + k as f64 * map.spec.pitch_step_rad;
        arm.ik_pitch_into(&target, phi, sols);
        out.extend(sols.iter().map(|s| s.q).filter(|q| inside_but_base(arm, q)));
    }
    out
}

/// `q` turned by `theta` about the yaw axis (its base angle wrapped into (−π, π]).
fn turned(q: &JointAngles, theta: f64) -> JointAngles {
    let mut t = *q;
    t[0] = wrap(q[0] + theta);
    t
}

/// Whether `q` is inside every joint limit (the base included) and clear of the map's
/// obstacles.
fn clear(arm: &Arm, map: &Map, q: &JointAngles) -> bool {
    let yaw = arm.all_limits()[0];
    (-1..=1).any(|k| {
        let b = q[0] + f64::from(k) * TAU;
        b >= yaw.0 - 1e-12 && b <= yaw.1 + 1e-12
    }) && inside_but_base(arm, q)
        && map.spec.obstacles.clear(&arm.joint_points(q))
}

impl AzimuthReach {
    /// Tries every cell of `map` (computed for `arm`) at every sample azimuth, in
    /// parallel over the cells.
    pub fn compute(arm: &Arm, map: &Map) -> AzimuthReach {
        let yaw = map.yaw_limits;
        let per_cell: Vec<(f64, [u64; 3])> = (0..map.cells.len())
            .into_par_iter()
            .map_init(IkSolutions::new, |sols, i| {
                let c = &map.cells[i];
                let (ir, iz) = (i % map.nr, i / map.nr);
                let (r, z) = map.center(ir, iz);
                let mut bits = [0u64; 3];
                let set = |k: usize, bits: &mut [u64; 3]| bits[k / 64] |= 1 << (k % 64);
                let has = |k: usize, bits: &[u64; 3]| bits[k / 64] & 1 << (k % 64) != 0;
                let mut extra = 0usize;
                for k in 0..AZIMUTH_SAMPLES {
                    if c.reachable_at(azimuth(k), yaw) {
                        set(k, &mut bits);
                    }
                }
                if !map.spec.obstacles.boxes.is_empty() {
                    let candidates = solutions(arm, map, r, z, sols);
                    for q in &candidates {
                        for k in 0..AZIMUTH_SAMPLES {
                            if !has(k, &bits) && clear(arm, map, &turned(q, azimuth(k))) {
                                set(k, &mut bits);
                                extra += 1;
                            }
                        }
                        if (0..AZIMUTH_SAMPLES).all(|k| has(k, &bits)) {
                            break;
                        }
                    }
                }
                let fraction = (covered(c, yaw) + extra as f64 / AZIMUTH_SAMPLES as f64).min(1.0);
                (fraction, bits)
            })
            .collect();
        let (fraction, reached) = per_cell.into_iter().unzip();
        AzimuthReach { fraction, reached }
    }

    /// Whether the cell at column `ir`, row `iz` is reached at sample `k`.
    pub fn reached_at(&self, map: &Map, ir: usize, iz: usize, k: usize) -> bool {
        self.reached
            .get(iz * map.nr + ir)
            .is_some_and(|b| k < AZIMUTH_SAMPLES && b[k / 64] & 1 << (k % 64) != 0)
    }

    /// A configuration inside every limit, clear of the obstacles, reaching the cell at
    /// column `ir`, row `iz` at sample azimuth `k`, among the cell's solutions turned (the
    /// witness of a sample the conservative answer does not cover); `None` if none.
    pub fn witness(arm: &Arm, map: &Map, ir: usize, iz: usize, k: usize) -> Option<JointAngles> {
        let (r, z) = map.center(ir, iz);
        let mut sols = IkSolutions::new();
        solutions(arm, map, r, z, &mut sols)
            .iter()
            .map(|q| turned(q, azimuth(k)))
            .find(|q| clear(arm, map, q))
    }

    /// The reachable volume over the azimuths reached \[m³\]: Σ r · res² · 2π · fraction.
    pub fn volume_m3(&self, map: &Map) -> f64 {
        let res = map.spec.resolution_m;
        (0..map.cells.len())
            .map(|i| {
                let (r, _) = map.center(i % map.nr, i / map.nr);
                r * res * res * TAU * self.fraction[i]
            })
            .sum()
    }
}

/// The fraction of the circle the conservative answer covers.
fn covered(c: &Cell, yaw: (f64, f64)) -> f64 {
    if c.reachable() {
        c.azimuth_coverage(yaw) / TAU
    } else {
        0.0
    }
}
