//! The (r, z) map: computing it in parallel, summarising it.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use arm::{Arm, IkSolutions, JOINT_COUNT, JointAngles};
use nalgebra::{Unit, Vector3};
use rayon::prelude::*;

use super::directions::fibonacci_sphere;
use super::obstacles::Obstacles;
use super::point::{Base, Clearance, Effort, reach_point_with};

/// The most approach directions a map takes (bounds the work of one cell).
pub const MAX_DIRECTIONS: usize = 100_000;
/// The finest pitch step of the roll-0 sweep \[rad\] (0.1°).
pub const MIN_PITCH_STEP_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;
/// The finest cell \[m\]: finer than any servo resolves.
pub const MIN_RESOLUTION_M: f64 = 0.0005;
/// The coarsest cell \[m\]: coarser cells no longer describe an arm of this size.
pub const MAX_RESOLUTION_M: f64 = 0.1;
/// The most cells (or voxels) one map holds: bounds its memory (about 100 bytes a cell)
/// and its time, whatever the arm's size.
pub const MAX_CELLS: f64 = 4_000_000.0;

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSpec {
    /// Cell size in r and z \[m\].
    pub resolution_m: f64,
    /// Number of approach directions per cell.
    pub directions: usize,
    /// Step of the pitch sweep (wrist roll 0) \[rad\].
    pub pitch_step_rad: f64,
    /// What the links must stay clear of.
    pub obstacles: Obstacles,
}

impl MapSpec {
    /// 5 mm cells, 500 directions, 2° pitch steps, the mounting plane as an obstacle.
    pub fn default_for_report() -> MapSpec {
        MapSpec {
            resolution_m: 0.005,
            directions: 500,
            pitch_step_rad: 2f64.to_radians(),
            obstacles: Obstacles {
                mounting_plane: true,
                boxes: Vec::new(),
            },
        }
    }
}

/// Why a map cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The cell size is not a length between [`MIN_RESOLUTION_M`] and [`MAX_RESOLUTION_M`].
    #[error("the resolution must be a length from 0.5 mm to 100 mm, got {0:?} m")]
    BadResolution(f64),
    /// The arm's reach at this resolution makes more cells than [`MAX_CELLS`].
    #[error(
        "{cells:.3e} cells of {resolution_m} m over the arm's reach of {reach_m:.3} m: more than the {max:.0e} a map may hold; choose a coarser resolution"
    )]
    TooManyCells {
        /// Cells the map would need.
        cells: f64,
        /// The cell size \[m\].
        resolution_m: f64,
        /// The arm's reach \[m\].
        reach_m: f64,
        /// [`MAX_CELLS`].
        max: f64,
    },
    /// No directions, or more than any map needs.
    #[error("between 1 and 100 000 approach directions are needed, got {0}")]
    NoDirections(usize),
    /// The pitch step is not an angle from 0.1° to 90°.
    #[error("the pitch step must be an angle from 0.1° to 90°, got {0:?} rad")]
    BadPitchStep(f64),
}

impl MapSpec {
    /// Checks the resolution, the directions and the pitch step against their bounds.
    pub fn check(&self) -> Result<(), MapError> {
        if !(MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&self.resolution_m) {
            return Err(MapError::BadResolution(self.resolution_m));
        }
        if self.directions == 0 || self.directions > MAX_DIRECTIONS {
            return Err(MapError::NoDirections(self.directions));
        }
        // (0.1° given in degrees may convert to an ulp below the constant.)
        if !(self.pitch_step_rad >= MIN_PITCH_STEP_RAD * (1.0 - 1e-12)
            && self.pitch_step_rad <= FRAC_PI_2 * (1.0 + 1e-12))
        {
            return Err(MapError::BadPitchStep(self.pitch_step_rad));
        }
        Ok(())
    }

    /// The grid [`Map::compute`] visits for `arm`: cell centres from (r0, z0), `nr` × `nz`
    /// cells of `resolution_m`, covering the arm's reach in r and its height range in z.
    pub(crate) fn grid(&self, arm: &Arm) -> Grid {
        let g = &arm.geometry;
        let reach = g.r_sk1 + g.l_cl1 + g.forearm() + g.hand();
        let res = self.resolution_m;
        let z_lo = g.h_sk1 - (g.l_cl1 + g.forearm() + g.hand());
        let z_hi = g.h_sk1 + g.l_cl1 + g.forearm() + g.hand();
        let z0 = (z_lo / res).floor() * res + res / 2.0;
        Grid {
            r0: res / 2.0,
            z0,
            nr: (reach / res).ceil() as usize + 1,
            nz: ((z_hi - z0) / res).ceil() as usize + 1,
        }
    }

    /// The number of cells [`Map::compute`] visits for `arm` (each calls the progress
    /// tick of [`Map::compute_with_progress`] once), for a spec that [`MapSpec::check`]
    /// accepts.
    pub fn cell_count(&self, arm: &Arm) -> u64 {
        let g = self.grid(arm);
        (g.nr as u64).saturating_mul(g.nz as u64)
    }

    /// The work of a `workspace` run on this spec, estimated before it starts: the map's
    /// kinematic evaluations, and with boxes the voxel map's, each box adding a check to
    /// every evaluation; then the per-cell work of the views, the accuracy layer, the file
    /// and the charts ([`WorkEstimate`]).
    pub fn work_estimate(&self, arm: &Arm) -> WorkEstimate {
        let cells = self.cell_count(arm) as f64;
        let boxes = self.obstacles.boxes.len() as f64;
        let per_evaluation = 1.0 + WORK_PER_BOX * boxes;
        let evaluations = self.estimated_evaluations(cells, self.directions);
        let voxel_evaluations = if self.obstacles.boxes.is_empty() {
            0.0
        } else {
            let res = self.resolution_m.max(super::voxel::VOXEL_RESOLUTION_M);
            let g = &arm.geometry;
            let arm_reach = g.l_cl1 + g.forearm() + g.hand();
            let reach = g.r_sk1 + arm_reach;
            let voxels = (2.0 * reach / res + 2.0).powi(2) * (2.0 * arm_reach / res + 3.0);
            self.estimated_evaluations(voxels, self.directions.min(super::voxel::VOXEL_DIRECTIONS))
        };
        let seconds = (evaluations + voxel_evaluations) * per_evaluation / EVALUATIONS_PER_S
            + cells * VIEW_S_PER_CELL;
        WorkEstimate {
            cells,
            evaluations,
            seconds,
        }
    }

    /// The kinematic evaluations of `cells` cells of `directions` directions each at this
    /// spec's pitch step.
    fn estimated_evaluations(&self, cells: f64, directions: usize) -> f64 {
        let steps = std::f64::consts::TAU / self.pitch_step_rad;
        cells
            * (EVALUATIONS_PER_CELL
                + EVALUATIONS_PER_PITCH_STEP * steps
                + EVALUATIONS_PER_CELL_DIRECTION * directions as f64)
    }

    /// [`MapSpec::check`], then the grid for `arm`, refused when it holds more than
    /// [`MAX_CELLS`] cells.
    pub(crate) fn checked_grid(&self, arm: &Arm) -> Result<Grid, MapError> {
        self.check()?;
        let g = &arm.geometry;
        let reach = g.r_sk1 + g.l_cl1 + g.forearm() + g.hand();
        let cells = (reach / self.resolution_m + 2.0)
            * (2.0 * (g.l_cl1 + g.forearm() + g.hand()) / self.resolution_m + 3.0);
        self.check_cells(cells, reach)?;
        Ok(self.grid(arm))
    }

    /// Refuses a grid of more than [`MAX_CELLS`] cells.
    pub(crate) fn check_cells(&self, cells: f64, reach_m: f64) -> Result<(), MapError> {
        if cells.is_finite() && cells <= MAX_CELLS {
            Ok(())
        } else {
            Err(MapError::TooManyCells {
                cells,
                resolution_m: self.resolution_m,
                reach_m,
                max: MAX_CELLS,
            })
        }
    }
}

/// Kinematic evaluations (IK branches, FK and Jacobian calls, as
/// [`Summary::evaluations`] counts them) a cell takes whatever its directions and pitch
/// step: at the edge, the position-only decision. Counted on the nominal arm (mounting
/// plane only) with 20 mm cells and 1 direction: 347 per cell at a 2° pitch step, 189 at
/// 5°; with 10 mm cells at 2°, 326 with 1 direction, 614 with 100, 1783 with 500.
pub const EVALUATIONS_PER_CELL: f64 = 84.0;
/// Kinematic evaluations per cell for each step of the pitch sweep over a full turn
/// (2π / the pitch step: 180 at 2°; the same counts).
pub const EVALUATIONS_PER_PITCH_STEP: f64 = 1.46;
/// Kinematic evaluations each direction adds to a cell (the same counts: 2.9 per cell
/// and direction between 100 and 500 directions).
pub const EVALUATIONS_PER_CELL_DIRECTION: f64 = 2.92;
/// Kinematic evaluations per second of a `workspace` run's map on this project's 2-core
/// machine, release build: measured 3.4 M (5 mm cells, 500 directions: 28.7 M
/// evaluations in 8.4 s, at a load of about 3.5 from other builds); the criterion
/// benchmark of [`Map::compute`] alone, quiet, gives 30.5 to 34 M (ARCHITECTURE.md,
/// "Workspace map scaling"). The estimate takes 4 M: a run on a busy machine stays inside
/// it, one on a quiet machine is faster.
pub const EVALUATIONS_PER_S: f64 = 4.0e6;
/// What each scene box adds to an evaluation, relative to one without boxes: a
/// 1000-box scene made the map 250 times slower.
pub const WORK_PER_BOX: f64 = 0.25;
/// The rest of a `workspace` run per map cell \[s\]: the top and gripper-down views of the
/// three default heights, the accuracy layer, the map file and the charts. Measured on
/// this machine, release build, load about 3.5: 2.5 mm cells with 1 direction, 39.8 s
/// besides the map for 63 690 cells (625 µs each); 5 mm cells with 500 directions ran
/// 16.4 s in all, where the estimate gives 16.8 s. In the dev build (planning at
/// opt-level 2) the views alone took 541 µs a cell at 10 mm and 609 µs at 5 mm.
pub const VIEW_S_PER_CELL: f64 = 600e-6;

/// A map's estimated work ([`MapSpec::work_estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkEstimate {
    /// The map's cells.
    pub cells: f64,
    /// The map's kinematic evaluations (as [`Summary::evaluations`] counts them).
    pub evaluations: f64,
    /// The whole run's time on this project's 2-core machine (release build; see
    /// [`EVALUATIONS_PER_S`] and [`VIEW_S_PER_CELL`]) \[s\].
    pub seconds: f64,
}

/// What a map holds for a point in space ([`Map::at_point`]). Lengths \[m\], angles
/// \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPoint {
    /// The point's distance from the yaw axis.
    pub r: f64,
    /// The centre (r, z) of its cell, if the grid holds it.
    pub cell: Option<(f64, f64)>,
    /// Whether the numbers are those behind the yaw axis (azimuth π).
    pub behind: bool,
    /// The cell's reachability index on that side (0 outside the grid).
    pub index: f64,
    /// The cell's pitch range with the wrist roll at 0 on that side.
    pub pitch_range: Option<(f64, f64)>,
}

/// A map's grid over (r, z): the first cell centre and the number of cells each way.
pub(crate) struct Grid {
    pub(crate) r0: f64,
    pub(crate) z0: f64,
    pub(crate) nr: usize,
    pub(crate) nz: usize,
}

/// What the half-plane behind the yaw axis holds at a cell's mirror image: the point
/// (−r, 0, z), reached with the base turned by π from the cell's own solutions (the
/// direction sample turned with it). Angles \[rad\], lengths \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Behind {
    /// Fraction of the directions reached at azimuth π, inside all limits, clear.
    pub index: f64,
    /// Tool pitch range φ0 (wrist roll 0) reached at azimuth π, if any. With box
    /// obstacles only configurations clear of every box swept about the yaw axis count
    /// (an under-claim, as for the base sweep), since the range serves every azimuth
    /// behind the axis in [`Cell::reachable_at`].
    pub pitch_range: Option<(f64, f64)>,
    /// The best position manipulability over the solutions at azimuth π \[m³/rad³\].
    pub manipulability: f64,
    /// Tool-point error of one tick on every joint at that configuration \[m\].
    pub tick_error_m: f64,
}

/// What one cell holds. Angles \[rad\], lengths \[m\].
///
/// A cell stands for the ring of points at distance r from the yaw axis and height z.
/// Its index, pitch range, manipulability and tick error are those of the point at
/// azimuth 0, (r, 0, z), in front of the base; [`Cell::behind`] holds the same for the
/// point at azimuth π, (−r, 0, z); the yaw range covers every azimuth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cell {
    /// Fraction of the directions reached at azimuth 0, inside all limits, clear.
    pub index: f64,
    /// Tool pitch range φ0 (wrist roll 0) reached at azimuth 0, if any. With box
    /// obstacles only configurations clear of every box swept about the yaw axis count
    /// (an under-claim, as for the base sweep), since the range serves every azimuth in
    /// [`Cell::reachable_at`].
    pub pitch_range: Option<(f64, f64)>,
    /// The arc of base angles `(lo, hi)` of the solutions (joints 2–5 inside their limits,
    /// clear at every azimuth), `hi` may pass π; see the module notes.
    pub yaw_range: Option<(f64, f64)>,
    /// The best position manipulability over the solutions at azimuth 0 \[m³/rad³\].
    pub manipulability: f64,
    /// Tool-point error of one tick on every joint at that configuration \[m\].
    pub tick_error_m: f64,
    /// The point at azimuth π (behind the yaw axis); all zero in a map that does not
    /// hold that half-plane (see [`Map::behind`]).
    pub behind: Behind,
}

impl Cell {
    /// Whether any configuration inside the joint limits of joints 2–5 reaches the cell
    /// for some base angle (not only at azimuth 0).
    pub fn reachable(&self) -> bool {
        self.yaw_range.is_some() || self.pitch_range.is_some() || self.behind.pitch_range.is_some()
    }

    /// Whether the cell is reachable only by the position-only problem: no sampled
    /// direction and no pitch of the sweep reach it, and its arc is the one base angle of
    /// the configuration that does (see `Map::compute`).
    pub fn settled_by_position(&self) -> bool {
        self.index == 0.0
            && self.pitch_range.is_none()
            && self.behind.index == 0.0
            && self.behind.pitch_range.is_none()
            && self.yaw_range.is_some_and(|(lo, hi)| lo == hi)
    }

    /// Whether the cell is reachable at azimuth `theta` \[rad\] with base limits `yaw`.
    pub fn reachable_at(&self, theta: f64, yaw: (f64, f64)) -> bool {
        // A roll-0 pitch solution at azimuth 0 has its base at 0 (the front branch: the
        // back one, at π, lies outside any base range narrower than 2π − its width…
        // and is counted as the front one here): it serves every θ inside the limits.
        let serves = |range: Option<(f64, f64)>, base: f64| {
            range.is_some()
                && (-1..=1).any(|k| {
                    let t = base + f64::from(k) * TAU;
                    t >= yaw.0 && t <= yaw.1
                })
        };
        // A roll-0 pitch solution behind the yaw axis has its base π from the azimuth.
        let pitch = serves(self.pitch_range, theta) || serves(self.behind.pitch_range, theta - PI);
        let Some((lo, hi)) = self.yaw_range else {
            return pitch;
        };
        if pitch {
            return true;
        }
        // Some solution angle q in [lo, hi] with q + θ in the base limits (mod 2π).
        (-2..=2).any(|k| {
            let shift = theta + f64::from(k) * TAU;
            lo + shift <= yaw.1 && hi + shift >= yaw.0
        })
    }

    /// The measure of azimuths at which the cell is reachable \[rad\].
    pub fn azimuth_coverage(&self, yaw: (f64, f64)) -> f64 {
        let mut parts = Vec::new();
        if let Some((lo, hi)) = self.yaw_range {
            parts.push((yaw.0 - hi, yaw.1 - lo));
        }
        if self.pitch_range.is_some() {
            parts.push(yaw);
        }
        if self.behind.pitch_range.is_some() {
            parts.push((yaw.0 + PI, yaw.1 + PI));
        }
        circle_union(&parts)
    }
}

/// The measure of a union of intervals on the circle \[rad\], at most 2π.
fn circle_union(parts: &[(f64, f64)]) -> f64 {
    let mut pieces: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in parts {
        if b - a >= TAU {
            return TAU;
        }
        let a0 = a.rem_euclid(TAU);
        let b0 = a0 + (b - a);
        if b0 > TAU {
            pieces.push((a0, TAU));
            pieces.push((0.0, b0 - TAU));
        } else {
            pieces.push((a0, b0));
        }
    }
    pieces.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut total = 0.0;
    let mut cur: Option<(f64, f64)> = None;
    for (a, b) in pieces {
        cur = match cur {
            Some((ca, cb)) if a <= cb => Some((ca, cb.max(b))),
            Some((ca, cb)) => {
                total += cb - ca;
                Some((a, b))
            }
            None => Some((a, b)),
        };
    }
    if let Some((ca, cb)) = cur {
        total += cb - ca;
    }
    total.min(TAU)
}

/// Headline numbers of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Reachable volume, swept over the base range \[m³\].
    pub volume_m3: f64,
    /// Volume-weighted mean reachability index over the reachable volume.
    pub mean_index: f64,
    /// The largest distance from the yaw axis of a reachable cell's centre \[m\].
    pub max_reach_m: f64,
    /// Cells reachable.
    pub reachable_cells: usize,
    /// Closed-form kinematic evaluations made (IK branches, FK and Jacobian calls).
    pub evaluations: u64,
}

impl std::fmt::Display for Summary {
    /// `reachable volume: … m³; mean reachability index: …; maximum reach: … m`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "reachable volume: {:.4} m³; mean reachability index: {:.3}; maximum reach: {:.4} m",
            self.volume_m3, self.mean_index, self.max_reach_m
        )
    }
}

/// The map over (r, z).
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// What was computed.
    pub spec: MapSpec,
    /// r of the first column's centre \[m\] (columns advance by the resolution).
    pub r0_m: f64,
    /// z of the first row's centre \[m\].
    pub z0_m: f64,
    /// Columns (r).
    pub nr: usize,
    /// Rows (z).
    pub nz: usize,
    /// The cells, row-major from (r0, z0): index `iz * nr + ir`.
    pub cells: Vec<Cell>,
    /// Base limits of the arm it was computed for \[rad\].
    pub yaw_limits: (f64, f64),
    /// Kinematic evaluations made.
    pub evaluations: u64,
    /// Whether the cells hold the half-plane behind the yaw axis ([`Cell::behind`]):
    /// every map computed here does; one read from a version 1 map file does not.
    pub behind: bool,
}

/// Per-thread scratch for one cell.
struct Scratch {
    sols: IkSolutions,
}

/// Joints 2–5 inside their limits (the base is swept).
pub(super) fn inside_but_base(arm: &Arm, q: &JointAngles) -> bool {
    (1..JOINT_COUNT).all(|i| {
        let (lo, hi) = arm.all_limits()[i];
        q[i] >= lo - 1e-12 && q[i] <= hi + 1e-12
    })
}

pub(crate) fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// `points` (base frame) turned by π about the yaw axis.
fn turned_back(points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    points
        .iter()
        .map(|p| Vector3::new(-p.x, -p.y, p.z))
        .collect()
}

/// The best solution so far at one azimuth: manipulability and configuration.
type Best = Option<(f64, JointAngles)>;

/// Keeps `q` in `best` when its manipulability `m` is higher.
fn keep_best(best: &mut Best, m: f64, q: JointAngles) {
    if best.is_none_or(|(bm, _)| m > bm) {
        *best = Some((m, q));
    }
}

/// The manipulability of `best` and the tool-point error of one tick on every joint there
/// \[m\]: (0, 0) when there is none.
fn best_numbers(arm: &Arm, best: Best, evals: &mut u64) -> (f64, f64) {
    let Some((m, q)) = best else {
        return (0.0, 0.0);
    };
    *evals += 1;
    let j = arm.jacobian(&q);
    let e = (0..JOINT_COUNT)
        .map(|i| j.position.column(i).norm() * arm.joints[i].rad_per_tick())
        .sum();
    (m, e)
}

/// `range` widened to hold `phi`.
fn widen(range: Option<(f64, f64)>, phi: f64) -> Option<(f64, f64)> {
    Some(match range {
        None => (phi, phi),
        Some((lo, hi)) => (lo.min(phi), hi.max(phi)),
    })
}

/// The circular arc of base angles \[rad\] that stands for a cell's solution angles in the
/// sweep: `(lo, hi)` with `lo` in (−π, π] and `hi − lo` < 2π, the complement of the
/// largest gap between the sorted angles. With base limits `width` wide, a point at
/// azimuth θ is reachable when some angle q has q + θ inside the limits; two angles
/// closer than `width` give overlapping azimuth intervals, so the arc is exact when every
/// other gap is at most `width` (always, for limits at least π wide: two gaps wider than
/// π cannot both exist). Otherwise the arc keeps the cluster with the most angles (an
/// under-claim, never an over-claim).
fn base_arc(samples: &mut [f64], width: f64) -> Option<(f64, f64)> {
    if samples.is_empty() {
        return None;
    }
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    // gap(i): from samples[i] to the next one round the circle.
    let gap = |i: usize| {
        if i + 1 < n {
            samples[i + 1] - samples[i]
        } else {
            samples[0] + TAU - samples[n - 1]
        }
    };
    let widest = (0..n)
        .max_by(|&x, &y| gap(x).total_cmp(&gap(y)))
        .unwrap_or(0);
    // The angles unrolled from just after the widest gap: increasing, spanning < 2π.
    let s0 = (widest + 1) % n;
    let unrolled: Vec<f64> = (0..n)
        .map(|k| {
            let i = (s0 + k) % n;
            samples[i] + if i < s0 { TAU } else { 0.0 }
        })
        .collect();
    // Clusters separated by gaps wider than the limits; the one with the most angles.
    let mut best = (0usize, unrolled[0], unrolled[0]);
    let mut start = 0usize;
    for k in 0..n {
        let ends = k + 1 == n || unrolled[k + 1] - unrolled[k] > width;
        if ends {
            if k + 1 - start > best.0 {
                best = (k + 1 - start, unrolled[start], unrolled[k]);
            }
            start = k + 1;
        }
    }
    let (_, lo, hi) = best;
    let shift = wrap(lo) - lo;
    Some((lo + shift, hi + shift))
}

fn compute_cell(
    arm: &Arm,
    spec: &MapSpec,
    dirs: &[Unit<Vector3<f64>>],
    r: f64,
    z: f64,
    scratch: &mut Scratch,
) -> (Cell, u64) {
    let g = &arm.geometry;
    let target = Vector3::new(r, 0.0, z);
    let mut evals = 0u64;
    // Out of reach whatever the direction: skip.
    let to_shoulder = ((r - g.r_sk1).powi(2) + (z - g.h_sk1).powi(2)).sqrt();
    if to_shoulder - g.hand() > g.l_cl1 + g.forearm() + 1e-9 {
        return (Cell::default(), 0);
    }
    let yaw = arm.all_limits()[0];
    let in_base = |q1: f64| q1 >= yaw.0 && q1 <= yaw.1;
    let mut cell = Cell::default();
    // Directions reached at azimuth 0 (in front) and at azimuth π (behind: the same
    // solutions with the base turned by π, which reach (−r, 0, z) along the turned
    // direction, so the index behind is over the turned direction sample).
    let (mut hits, mut hits_behind) = (0usize, 0usize);
    let (mut best, mut best_behind): (Best, Best) = (None, None);
    // Base angles of the solutions that stay valid at every azimuth (for the sweep).
    let mut samples: Vec<f64> = Vec::new();
    let symmetric = spec.obstacles.boxes.is_empty();
    // Clear at azimuth π (`clear`: at azimuth 0): the same when nothing but the plane
    // is in the way.
    let clear_behind = |points: &[Vector3<f64>], clear: bool| {
        if symmetric {
            clear
        } else {
            spec.obstacles.clear(&turned_back(points))
        }
    };
    for a in dirs {
        arm.ik_approach_into(&target, a, &mut scratch.sols);
        evals += scratch.sols.len() as u64;
        let (mut hit, mut hit_behind) = (false, false);
        for s in scratch.sols.iter() {
            if !inside_but_base(arm, &s.q) {
                continue;
            }
            evals += 1;
            let points = arm.joint_points(&s.q);
            let q1 = wrap(s.q[0]);
            let clear = spec.obstacles.clear(&points);
            if clear && (symmetric || spec.obstacles.clear_at_every_azimuth(&points)) {
                samples.push(q1);
            }
            let front = clear && in_base(q1);
            let q_behind = wrap(q1 - PI);
            let behind = in_base(q_behind) && clear_behind(&points, clear);
            if front || behind {
                // The same for the base turned: the base does not change the position
                // Jacobian's singular values.
                evals += 1;
                let m = arm.jacobian(&s.q).position_manipulability();
                if front {
                    hit = true;
                    keep_best(&mut best, m, s.q);
                }
                if behind {
                    hit_behind = true;
                    let mut q = s.q;
                    q[0] = q_behind;
                    keep_best(&mut best_behind, m, q);
                }
            }
        }
        hits += usize::from(hit);
        hits_behind += usize::from(hit_behind);
    }
    cell.index = hits as f64 / dirs.len() as f64;
    cell.behind.index = hits_behind as f64 / dirs.len() as f64;
    // The pitch sweep with the wrist roll at 0, in front and behind.
    let steps = (TAU / spec.pitch_step_rad).round().max(1.0) as usize;
    for k in 0..steps {
        let phi = -PI + k as f64 * spec.pitch_step_rad;
        arm.ik_pitch_into(&target, phi, &mut scratch.sols);
        evals += scratch.sols.len() as u64;
        let (mut ok, mut ok_behind) = (false, false);
        for s in scratch.sols.iter() {
            if !inside_but_base(arm, &s.q) {
                continue;
            }
            evals += 1;
            let points = arm.joint_points(&s.q);
            let q1 = wrap(s.q[0]);
            // The ranges serve the sweep ([`Cell::reachable_at`]): with boxes only
            // configurations clear at every azimuth count, as for the base samples.
            let clear = spec.obstacles.clear(&points)
                && (symmetric || spec.obstacles.clear_at_every_azimuth(&points));
            ok |= s.is_valid() && clear;
            ok_behind |= in_base(wrap(q1 - PI)) && clear;
        }
        if ok {
            cell.pitch_range = widen(cell.pitch_range, phi);
        }
        if ok_behind {
            cell.behind.pitch_range = widen(cell.behind.pitch_range, phi);
        }
    }
    cell.yaw_range = base_arc(&mut samples, yaw.1 - yaw.0);
    (cell.manipulability, cell.tick_error_m) = best_numbers(arm, best, &mut evals);
    (cell.behind.manipulability, cell.behind.tick_error_m) =
        best_numbers(arm, best_behind, &mut evals);
    (cell, evals)
}

impl Map {
    /// Computes the map for `arm`, in parallel over the cells (rayon); the result is the
    /// same, bit for bit, for any number of threads.
    pub fn compute(arm: &Arm, spec: &MapSpec) -> Result<Map, MapError> {
        Map::compute_with_progress(arm, spec, &|| {})
    }

    /// [`Map::compute`], calling `tick` once per cell done (from any thread), for a
    /// progress bar.
    pub fn compute_with_progress(
        arm: &Arm,
        spec: &MapSpec,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Map, MapError> {
        let Grid { r0, z0, nr, nz } = spec.checked_grid(arm)?;
        let res = spec.resolution_m;
        let dirs = fibonacci_sphere(spec.directions);
        let results: Vec<(Cell, u64)> = (0..nr * nz)
            .into_par_iter()
            .map_init(
                || Scratch {
                    sols: IkSolutions::new(),
                },
                |scratch, idx| {
                    let (ir, iz) = (idx % nr, idx / nr);
                    let r = r0 + ir as f64 * res;
                    let z = z0 + iz as f64 * res;
                    let out = compute_cell(arm, spec, &dirs, r, z, scratch);
                    tick();
                    out
                },
            )
            .collect();
        let evaluations = results.iter().map(|(_, e)| *e).sum();
        let mut map = Map {
            spec: spec.clone(),
            r0_m: r0,
            z0_m: z0,
            nr,
            nz,
            cells: results.into_iter().map(|(c, _)| c).collect(),
            yaw_limits: arm.all_limits()[0],
            evaluations,
            behind: true,
        };
        map.settle_edges(arm);
        Ok(map)
    }

    /// Settles the cells just outside the sampled region by the position-only problem:
    /// a cell that no sampled direction and no pitch of the sweep reaches, next to one
    /// that is reached, is solved for ([`reach_point_with`], the base free, clear at every
    /// azimuth where there are boxes); one that some orientation reaches takes the base
    /// angle of that configuration into its arc, and its own neighbours are tried in
    /// turn, until no cell changes. The cells' reachability is then that of the
    /// position-only problem (its index stays the sampled fraction, 0).
    fn settle_edges(&mut self, arm: &Arm) {
        let (nr, nz) = (self.nr, self.nz);
        let clearance = if self.spec.obstacles.boxes.is_empty() {
            Clearance::Here
        } else {
            Clearance::EveryAzimuth
        };
        let neighbours = |idx: usize| {
            let (ir, iz) = ((idx % nr) as i64, (idx / nr) as i64);
            (-1..=1i64)
                .flat_map(move |dz| (-1..=1i64).map(move |dr| (ir + dr, iz + dz)))
                .filter(move |&(r, z)| {
                    (r, z) != (ir, iz) && r >= 0 && z >= 0 && r < nr as i64 && z < nz as i64
                })
                .map(move |(r, z)| z as usize * nr + r as usize)
        };
        let mut tried = vec![false; self.cells.len()];
        let mut frontier: Vec<usize> = (0..self.cells.len())
            .filter(|&i| {
                !self.cells[i].reachable() && neighbours(i).any(|n| self.cells[n].reachable())
            })
            .collect();
        while !frontier.is_empty() {
            for &i in &frontier {
                tried[i] = true;
            }
            let found: Vec<(usize, Option<f64>)> = frontier
                .par_iter()
                .map(|&i| {
                    let (r, z) = self.center(i % nr, i / nr);
                    let answer = reach_point_with(
                        arm,
                        &self.spec.obstacles,
                        &Vector3::new(r, 0.0, z),
                        Base::Free,
                        clearance,
                        Effort::CELL,
                    );
                    (i, answer.witness.map(|q| wrap(q[0])))
                })
                .collect();
            // A position solve is about a thousand kinematic evaluations.
            self.evaluations += 1000 * found.len() as u64;
            let mut next = Vec::new();
            for (i, q1) in found {
                if let Some(q1) = q1 {
                    self.cells[i].yaw_range = Some((q1, q1));
                    next.extend(neighbours(i).filter(|&n| !tried[n] && !self.cells[n].reachable()));
                }
            }
            next.sort_unstable();
            next.dedup();
            frontier = next;
        }
    }

    /// The cell at column `ir`, row `iz`.
    pub fn cell(&self, ir: usize, iz: usize) -> Option<&Cell> {
        (ir < self.nr && iz < self.nz).then(|| &self.cells[iz * self.nr + ir])
    }

    /// The centre (r, z) of a cell \[m\].
    pub fn center(&self, ir: usize, iz: usize) -> (f64, f64) {
        let res = self.spec.resolution_m;
        (self.r0_m + ir as f64 * res, self.z0_m + iz as f64 * res)
    }

    /// The cell holding (r, z), if inside the grid.
    pub fn locate(&self, r: f64, z: f64) -> Option<(usize, usize)> {
        let res = self.spec.resolution_m;
        let ir = ((r - self.r0_m) / res).round();
        let iz = ((z - self.z0_m) / res).round();
        (ir >= 0.0 && iz >= 0.0 && (ir as usize) < self.nr && (iz as usize) < self.nz)
            .then_some((ir as usize, iz as usize))
    }

    /// What the map holds for the point `p` of the base frame: its cell in the arm's
    /// plane (r the distance from the yaw axis), with the numbers of the side of the yaw
    /// axis the point is on — in front (x ≥ 0, azimuth 0), or behind it (azimuth π)
    /// where the map holds that half.
    pub fn at_point(&self, p: &Vector3<f64>) -> MapPoint {
        let r = p.x.hypot(p.y);
        let at = self.locate(r, p.z);
        let cell = at.and_then(|(ir, iz)| self.cell(ir, iz).copied());
        let behind = self.behind && p.x < 0.0;
        let (index, pitch_range) = match cell {
            Some(c) if behind => (c.behind.index, c.behind.pitch_range),
            Some(c) => (c.index, c.pitch_range),
            None => (0.0, None),
        };
        MapPoint {
            r,
            cell: at.map(|(ir, iz)| self.center(ir, iz)),
            behind,
            index,
            pitch_range,
        }
    }

    /// The volume the cell at column `ir`, row `iz` stands for \[m³\]: its area swept
    /// about the yaw axis over the azimuths it is reachable at (Pappus), 0 when it is not
    /// reachable or outside the grid.
    pub fn cell_volume(&self, ir: usize, iz: usize) -> f64 {
        let res = self.spec.resolution_m;
        match self.cell(ir, iz) {
            Some(c) if c.reachable() => {
                let (r, _) = self.center(ir, iz);
                r * res * res * c.azimuth_coverage(self.yaw_limits)
            }
            _ => 0.0,
        }
    }

    /// Volume, mean index, maximum reach.
    pub fn summary(&self) -> Summary {
        let mut volume = 0.0;
        let mut weighted = 0.0;
        let mut max_reach = 0.0f64;
        let mut count = 0;
        for iz in 0..self.nz {
            for ir in 0..self.nr {
                let c = &self.cells[iz * self.nr + ir];
                if !c.reachable() {
                    continue;
                }
                let (r, _) = self.center(ir, iz);
                let v = self.cell_volume(ir, iz);
                volume += v;
                weighted += v * c.index;
                max_reach = max_reach.max(r);
                count += 1;
            }
        }
        Summary {
            volume_m3: volume,
            mean_index: if volume > 0.0 { weighted / volume } else { 0.0 },
            max_reach_m: max_reach,
            reachable_cells: count,
            evaluations: self.evaluations,
        }
    }
}
