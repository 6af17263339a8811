//! The workspace of a chain arm (a pitch–roll wrist, such as the SO-101): where it
//! reaches and at which pitches, where it points the gripper down, and how accurately its
//! servos place the tool there.
//!
//! - **The side view**: the arm's vertical plane at zero pan, in front of (r > 0) and
//!   behind (r < 0) the pan axis. Each cell centre is solved by the closed-form IK at every
//!   sampled pitch, the roll at 0; a pitch counts when a branch lies inside every limit
//!   (and, by default, keeps every joint and the tool point above the mounting plane).
//! - **The top views**: horizontal grids at given heights, each cell centre solved with the
//!   gripper pointing down (roll 0).
//! - **The accuracy at the servos** of a reached point: the farthest the tool point moves
//!   when each servo stands anywhere within half a tick ([`ChainArm::tick_error_bound_m`]),
//!   at the best branch.
//!
//! Cells are computed in parallel (rayon), each with its own IK buffer.

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainArm, ChainIkSolutions};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

/// The finest cell \[m\] (a map of a 0.9 m square at 1 mm is 810 000 cells a view).
pub const MIN_RESOLUTION_M: f64 = 0.001;
/// The coarsest cell \[m\].
pub const MAX_RESOLUTION_M: f64 = 0.1;

/// What to compute.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainMapSpec {
    /// Cell size of every view \[m\].
    pub resolution_m: f64,
    /// Step of the pitch sweep \[rad\].
    pub pitch_step_rad: f64,
    /// Heights of the top views \[m\].
    pub heights_m: Vec<f64>,
    /// Whether the links must stay above the base frame's z = 0 (the desk).
    pub mounting_plane: bool,
}

/// Why a map cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainMapError {
    /// A value of the spec is out of its range.
    #[error("{what} must be {expected}, got {value:?}")]
    Bad {
        /// Which value.
        what: &'static str,
        /// Its range, in words.
        expected: &'static str,
        /// The value.
        value: f64,
    },
}

/// One cell of the side view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SideCell {
    /// How many of the sampled pitches it is reached at.
    pub pitches: u32,
    /// The lowest and highest pitch reached \[rad\] (the Pioneer's convention: 0 points the
    /// gripper down, π/2 horizontal away from the pan axis).
    pub pitch_range_rad: [f64; 2],
    /// Whether it is reached with the gripper pointing down.
    pub down: bool,
    /// The accuracy at the servos at its best branch over the pitches reached \[m\].
    pub accuracy_m: f64,
}

/// A square grid of cells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid<T> {
    /// The first column's centre (r, or x) \[m\].
    pub x0_m: f64,
    /// The first row's centre (z, or y) \[m\].
    pub y0_m: f64,
    /// Columns.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Cell size \[m\].
    pub step_m: f64,
    /// Row-major, `iy * nx + ix`; `None` where the arm does not reach.
    #[serde(skip)]
    pub cells: Vec<Option<T>>,
}

impl<T> Grid<T> {
    /// The centre of cell `i` \[m\].
    pub fn center(&self, i: usize) -> (f64, f64) {
        let (ix, iy) = (i % self.nx, i / self.nx);
        (
            self.x0_m + ix as f64 * self.step_m,
            self.y0_m + iy as f64 * self.step_m,
        )
    }

    /// The cell holding `(x, y)`, if inside the grid.
    pub fn locate(&self, x: f64, y: f64) -> Option<usize> {
        let ix = ((x - self.x0_m) / self.step_m).round();
        let iy = ((y - self.y0_m) / self.step_m).round();
        (ix >= 0.0 && iy >= 0.0 && (ix as usize) < self.nx && (iy as usize) < self.ny)
            .then(|| iy as usize * self.nx + ix as usize)
    }

    /// How many cells are reached.
    pub fn reached(&self) -> usize {
        self.cells.iter().filter(|c| c.is_some()).count()
    }
}

/// A top view: the gripper pointing down at one height.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopView {
    /// Its height \[m\].
    pub height_m: f64,
    /// Over x and y; each reached cell holds its accuracy at the servos \[m\].
    pub grid: Grid<f64>,
    /// The area reached \[m²\].
    pub area_m2: f64,
    /// The nearest and farthest reached cell centre from the pan axis \[m\].
    pub radius_range_m: Option<[f64; 2]>,
    /// The accuracy at the servos over the reached cells: least, median, most \[m\].
    pub accuracy_m: Option<[f64; 3]>,
}

/// The whole map and its figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainMap {
    /// What was computed.
    pub spec: ChainMapSpec,
    /// The side view.
    pub side: Grid<SideCell>,
    /// The top views, in the spec's order.
    pub tops: Vec<TopView>,
    /// The farthest side cell centre reached at any pitch, from the pan axis \[m\].
    pub reach_radius_m: f64,
    /// The highest side cell centre reached \[m\].
    pub reach_height_m: f64,
    /// One tick of the servos \[rad\] (the finest, if they differ).
    pub rad_per_tick: f64,
    /// IK calls made.
    pub evaluations: u64,
}

/// How far any point of the arm can be from the pan axis \[m\]: the shoulder's offset plus
/// the links' and the hand's lengths.
fn reach_bound(arm: &ChainArm) -> f64 {
    let s = arm.structure();
    let (fwd, _) = s.shoulder_offset_m();
    let (along, off) = s.hand_m();
    fwd.abs() + s.upper_arm().0 + s.forearm().0 + along.hypot(off) + s.lateral_offset_m().abs()
}

/// Whether a configuration keeps every joint and the tool point at z ≥ 0.
fn above_plane(arm: &ChainArm, q: &[f64; CHAIN_JOINTS]) -> bool {
    let f = arm.frames(q);
    f.joint_points().iter().all(|p| p.z >= 0.0) && f.tool_point().z >= 0.0
}

/// The best accuracy at the servos over the valid branches of `sols` (above the plane
/// when asked), if any.
fn best_accuracy(arm: &ChainArm, sols: &ChainIkSolutions, plane: bool) -> Option<f64> {
    sols.valid()
        .filter(|s| !plane || above_plane(arm, &s.q))
        .map(|s| arm.tick_error_bound_m(&s.q))
        .min_by(f64::total_cmp)
}

fn grid<T>(x0: f64, y0: f64, nx: usize, ny: usize, step: f64) -> Grid<T> {
    Grid {
        x0_m: x0,
        y0_m: y0,
        nx,
        ny,
        step_m: step,
        cells: Vec::new(),
    }
}

impl ChainMapSpec {
    fn check(&self) -> Result<(), ChainMapError> {
        let bad = |what, expected, value| {
            Err(ChainMapError::Bad {
                what,
                expected,
                value,
            })
        };
        if !(MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&self.resolution_m) {
            return bad("the resolution", "from 1 mm to 0.1 m", self.resolution_m);
        }
        let step = self.pitch_step_rad.to_degrees();
        if !(0.1..=90.0).contains(&step) {
            return bad("the pitch step", "from 0.1 to 90 degrees", step);
        }
        if let Some(&h) = self.heights_m.iter().find(|h| h.is_nan() || h.abs() > 2.0) {
            return bad("a height", "within ±2 m", h);
        }
        Ok(())
    }

    /// The IK calls a map of `arm` makes (for a progress bar or a work estimate).
    pub fn evaluations(&self, arm: &ChainArm) -> u64 {
        let (side, top) = self.cell_counts(arm);
        side * (self.pitches() as u64 + 1) + top * self.heights_m.len() as u64
    }

    /// The cells of the side view and of one top view.
    pub fn cell_counts(&self, arm: &ChainArm) -> (u64, u64) {
        let (r, z) = side_extent(arm, self);
        let n = |len: f64| (len / self.resolution_m).ceil() as u64 + 1;
        (n(2.0 * r) * n(z.1 - z.0), n(2.0 * r).pow(2))
    }

    fn pitches(&self) -> usize {
        (std::f64::consts::TAU / self.pitch_step_rad).round() as usize
    }
}

/// The side view's half-width and height range \[m\].
fn side_extent(arm: &ChainArm, spec: &ChainMapSpec) -> (f64, (f64, f64)) {
    let r = reach_bound(arm);
    let (_, shoulder_z) = arm.structure().shoulder_offset_m();
    let lo = if spec.mounting_plane {
        0.0
    } else {
        shoulder_z - r
    };
    (r, (lo, shoulder_z + r))
}

impl ChainMap {
    /// Computes the map, calling `tick` once per cell done (from any thread).
    pub fn compute(
        arm: &ChainArm,
        spec: &ChainMapSpec,
        tick: &(dyn Fn() + Sync),
    ) -> Result<ChainMap, ChainMapError> {
        spec.check()?;
        let res = spec.resolution_m;
        let (r, (z_lo, z_hi)) = side_extent(arm, spec);
        let nx = (2.0 * r / res).ceil() as usize + 1;
        let nz = ((z_hi - z_lo) / res).ceil() as usize + 1;
        let [px, py] = arm.structure().pan_point_m();
        let pan = Vector3::new(px, py, 0.0);
        let forward = arm.structure().forward_at_zero();
        let pitches = spec.pitches();
        let mut side = grid::<SideCell>(-(nx as f64 - 1.0) / 2.0 * res, z_lo, nx, nz, res);
        side.cells = (0..nx * nz)
            .into_par_iter()
            .map_init(ChainIkSolutions::default, |sols, i| {
                let (rr, z) = side.center(i);
                let p = pan + forward * rr + Vector3::z() * z;
                let mut cell: Option<SideCell> = None;
                for k in 0..pitches {
                    let phi = -std::f64::consts::PI + k as f64 * spec.pitch_step_rad;
                    arm.ik_into(
                        &p,
                        ApproachTarget::Pitch(phi - std::f64::consts::FRAC_PI_2),
                        0.0,
                        sols,
                    );
                    if let Some(acc) = best_accuracy(arm, sols, spec.mounting_plane) {
                        let c = cell.get_or_insert(SideCell {
                            pitches: 0,
                            pitch_range_rad: [phi, phi],
                            down: false,
                            accuracy_m: acc,
                        });
                        c.pitches += 1;
                        c.pitch_range_rad[1] = phi;
                        c.accuracy_m = c.accuracy_m.min(acc);
                    }
                }
                arm.ik_into(
                    &p,
                    ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                    0.0,
                    sols,
                );
                let down = best_accuracy(arm, sols, spec.mounting_plane);
                if let Some(acc) = down {
                    let c = cell.get_or_insert(SideCell {
                        pitches: 0,
                        pitch_range_rad: [0.0, 0.0],
                        down: true,
                        accuracy_m: acc,
                    });
                    c.down = true;
                }
                tick();
                cell
            })
            .collect();
        let mut tops = Vec::with_capacity(spec.heights_m.len());
        for &h in &spec.heights_m {
            let mut g = grid::<f64>(
                -(nx as f64 - 1.0) / 2.0 * res,
                -(nx as f64 - 1.0) / 2.0 * res,
                nx,
                nx,
                res,
            );
            g.cells = (0..nx * nx)
                .into_par_iter()
                .map_init(ChainIkSolutions::default, |sols, i| {
                    let (x, y) = g.center(i);
                    let p = pan + Vector3::new(x, y, h);
                    arm.ik_into(
                        &p,
                        ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                        0.0,
                        sols,
                    );
                    tick();
                    best_accuracy(arm, sols, spec.mounting_plane)
                })
                .collect();
            tops.push(top_view(h, g));
        }
        let reached = |f: &dyn Fn((f64, f64)) -> f64| {
            side.cells
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_some_and(|c| c.pitches > 0))
                .map(|(i, _)| f(side.center(i)))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let reach_radius_m = reached(&|(r, _)| r.abs());
        let reach_height_m = reached(&|(_, z)| z);
        let rad_per_tick = arm
            .joints
            .iter()
            .map(|j| j.servo.rad_per_tick())
            .fold(f64::INFINITY, f64::min);
        Ok(ChainMap {
            spec: spec.clone(),
            evaluations: spec.evaluations(arm),
            side,
            tops,
            reach_radius_m,
            reach_height_m,
            rad_per_tick,
        })
    }
}

fn top_view(height_m: f64, grid: Grid<f64>) -> TopView {
    let cell = grid.step_m * grid.step_m;
    let mut acc: Vec<f64> = grid.cells.iter().flatten().copied().collect();
    acc.sort_by(f64::total_cmp);
    let radii = grid
        .cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_some())
        .map(|(i, _)| {
            let (x, y) = grid.center(i);
            x.hypot(y)
        });
    let radius_range_m = radii.fold(None, |r: Option<[f64; 2]>, d| {
        Some(r.map_or([d, d], |[lo, hi]| [lo.min(d), hi.max(d)]))
    });
    TopView {
        height_m,
        area_m2: acc.len() as f64 * cell,
        radius_range_m,
        accuracy_m: (!acc.is_empty()).then(|| [acc[0], acc[acc.len() / 2], acc[acc.len() - 1]]),
        grid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn so101() -> ChainArm {
        let text = include_str!("../../../programs/arms/so101.toml");
        match ChainArm::from_toml_str(text, "so101.toml") {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        }
    }

    fn spec() -> ChainMapSpec {
        ChainMapSpec {
            resolution_m: 0.02,
            pitch_step_rad: 10f64.to_radians(),
            heights_m: vec![0.02, 0.1],
            mounting_plane: true,
        }
    }

    fn map() -> (ChainArm, ChainMap) {
        let arm = so101();
        let m = ChainMap::compute(&arm, &spec(), &|| {}).expect("computes");
        (arm, m)
    }

    #[test]
    fn every_reached_cell_is_reached_by_fk_of_a_valid_branch() {
        let (arm, m) = map();
        let [px, py] = arm.structure().pan_point_m();
        let f = arm.structure().forward_at_zero();
        let mut checked = 0;
        for (i, c) in m.side.cells.iter().enumerate() {
            let Some(c) = c else { continue };
            let (r, z) = m.side.center(i);
            let p = Vector3::new(px, py, 0.0) + f * r + Vector3::z() * z;
            let phi = if c.pitches > 0 {
                c.pitch_range_rad[0]
            } else {
                0.0
            };
            let sols = arm.ik(
                &p,
                ApproachTarget::Pitch(phi - std::f64::consts::FRAC_PI_2),
                0.0,
            );
            let s = sols
                .valid()
                .find(|s| above_plane(&arm, &s.q))
                .unwrap_or_else(|| panic!("cell {i} at ({r}, {z})"));
            let (t, _) = arm.tool_point_and_approach(&s.q);
            assert!((t - p).norm() < 1e-9);
            assert!(arm.tick_error_bound_m(&s.q) >= c.accuracy_m - 1e-15);
            checked += 1;
        }
        assert!(checked > 100, "{checked}");
        for top in &m.tops {
            for (i, acc) in top.grid.cells.iter().enumerate() {
                let Some(acc) = acc else { continue };
                let (x, y) = top.grid.center(i);
                let p = Vector3::new(px + x, py + y, top.height_m);
                let sols = arm.ik(&p, ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2), 0.0);
                let best = sols
                    .valid()
                    .filter(|s| above_plane(&arm, &s.q))
                    .map(|s| {
                        let (t, a) = arm.tool_point_and_approach(&s.q);
                        assert!((t - p).norm() < 1e-9 && a.z < -1.0 + 1e-9);
                        arm.tick_error_bound_m(&s.q)
                    })
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(best, *acc);
            }
        }
    }

    #[test]
    fn configurations_drawn_at_random_land_in_reached_cells() {
        // Brute force: FK of random configurations inside the limits, above the desk, the
        // roll at 0, the wrist turned to the nearest pitch the map samples, turned into the
        // plane at zero pan: the cell (or a neighbour: the map decides cell centres) is
        // reached, and none lies beyond the reach radius.
        let (arm, m) = map();
        let step = m.spec.pitch_step_rad;
        let [px, py] = arm.structure().pan_point_m();
        let f = arm.structure().forward_at_zero();
        let mut rng = StdRng::seed_from_u64(5);
        let mut tried = 0;
        let mut farthest: f64 = 0.0;
        let mut missed = 0;
        while tried < 1500 {
            let mut q: [f64; CHAIN_JOINTS] = std::array::from_fn(|i| {
                let (lo, hi) = arm.limits()[i];
                rng.random_range(lo..=hi)
            });
            q[4] = 0.0;
            // The pitch moves one for one with the wrist (either way): snap it.
            let phi = arm.approach_pitch(&q) + std::f64::consts::FRAC_PI_2;
            let snapped = (phi / step).round() * step;
            let mut turned = q;
            turned[3] += 1e-3;
            let sign = (arm.approach_pitch(&turned) - arm.approach_pitch(&q)).signum();
            q[3] += sign * (snapped - phi);
            if !arm.within_limits(&q, 0.0) || !above_plane(&arm, &q) {
                continue;
            }
            tried += 1;
            let (t, _) = arm.tool_point_and_approach(&q);
            let h = Vector3::new(t.x - px, t.y - py, 0.0);
            // The signed distance along the arm's facing direction at this pan.
            let facing = arm.frames(&q).axes[1];
            let along = Vector3::new(facing.x, facing.y, 0.0)
                .normalize()
                .cross(&Vector3::z());
            let r = h.norm() * h.dot(&along).signum() * f.dot(&f);
            farthest = farthest.max(r.abs());
            let near = |dx: i64, dz: i64| {
                m.side
                    .locate(
                        r + dx as f64 * m.side.step_m,
                        t.z + dz as f64 * m.side.step_m,
                    )
                    .and_then(|i| m.side.cells[i])
                    .is_some()
            };
            let hit = (-1..=1).any(|dx| (-1..=1).any(|dz| near(dx, dz)));
            missed += usize::from(!hit);
        }
        // A point in a sliver narrower than a cell (reached only near the limits) may
        // have no cell centre around it that the arm reaches.
        assert!(
            missed * 100 <= tried,
            "{missed} of {tried} configurations missed"
        );
        assert!(
            farthest <= m.reach_radius_m + m.side.step_m,
            "{farthest} > {}",
            m.reach_radius_m
        );
    }

    #[test]
    fn the_gripper_down_region_is_what_random_down_poses_reach() {
        // Brute force: random shoulder and elbow, the wrist turned so the gripper points
        // exactly down, the roll at 0, inside the limits and above the desk: the side view
        // (or a neighbour) marks the point down-reachable, and the highest such point is
        // the side view's highest down cell to a cell (the SO-101's limits keep it under
        // 0.1 m: its wrist_flex stops at ±95°).
        let (arm, m) = map();
        let [px, py] = arm.structure().pan_point_m();
        let mut rng = StdRng::seed_from_u64(9);
        let (mut tried, mut missed, mut highest) = (0, 0, f64::NEG_INFINITY);
        for _ in 0..200_000 {
            let mut q: [f64; CHAIN_JOINTS] = std::array::from_fn(|i| {
                let (lo, hi) = arm.limits()[i];
                rng.random_range(lo..=hi)
            });
            q[0] = 0.0;
            q[4] = 0.0;
            let mut turned = q;
            turned[3] += 1e-3;
            let sign = (arm.approach_pitch(&turned) - arm.approach_pitch(&q)).signum();
            for _ in 0..3 {
                q[3] += sign * (-std::f64::consts::FRAC_PI_2 - arm.approach_pitch(&q));
            }
            if !arm.within_limits(&q, 0.0) || !above_plane(&arm, &q) {
                continue;
            }
            let (t, a) = arm.tool_point_and_approach(&q);
            assert!(a.z < -1.0 + 1e-6);
            tried += 1;
            highest = highest.max(t.z);
            let r = (t.x - px).hypot(t.y - py) * (t.x - px).signum();
            let near = (-1..=1).any(|dx| {
                (-1..=1).any(|dz| {
                    m.side
                        .locate(
                            r + dx as f64 * m.side.step_m,
                            t.z + dz as f64 * m.side.step_m,
                        )
                        .and_then(|i| m.side.cells[i])
                        .is_some_and(|c| c.down)
                })
            });
            missed += usize::from(!near);
        }
        assert!(tried > 500, "{tried}");
        assert!(missed * 100 <= tried, "{missed} of {tried}");
        let top = (0..m.side.cells.len())
            .filter(|&i| m.side.cells[i].is_some_and(|c| c.down))
            .map(|i| m.side.center(i).1)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((top - highest).abs() <= m.side.step_m, "{top} vs {highest}");
        assert!(highest < 0.1);
        assert!(
            m.tops[1].accuracy_m.is_none(),
            "nothing points down at 0.1 m"
        );
    }

    #[test]
    fn the_figures_are_the_so101s() {
        let (arm, m) = map();
        let s = arm.structure();
        let (along, off) = s.hand_m();
        // Stretched forward the SO-101 reaches about 0.43 m from the pan axis.
        let bound = s.shoulder_offset_m().0 + s.upper_arm().0 + s.forearm().0 + along.hypot(off);
        assert!(m.reach_radius_m <= bound + 1e-9, "{}", m.reach_radius_m);
        assert!(m.reach_radius_m > bound - 0.05, "{}", m.reach_radius_m);
        assert!((m.rad_per_tick.to_degrees() - 0.087890625).abs() < 1e-12);
        let desk = &m.tops[0];
        let [lo, med, hi] = desk.accuracy_m.expect("the desk is reached");
        // Half a tick at each of five servos, at levers of a few decimetres.
        assert!(
            lo > 0.0 && lo <= med && med <= hi && hi < 2e-3,
            "{lo} {med} {hi}"
        );
        assert!(desk.area_m2 > 0.05, "{}", desk.area_m2);
    }

    #[test]
    fn bad_specs_are_refused() {
        let arm = so101();
        for s in [
            ChainMapSpec {
                resolution_m: 0.0,
                ..spec()
            },
            ChainMapSpec {
                resolution_m: f64::NAN,
                ..spec()
            },
            ChainMapSpec {
                pitch_step_rad: 0.0,
                ..spec()
            },
            ChainMapSpec {
                heights_m: vec![1e308],
                ..spec()
            },
        ] {
            assert!(ChainMap::compute(&arm, &s, &|| {}).is_err());
        }
    }
}
