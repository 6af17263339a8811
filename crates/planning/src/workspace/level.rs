//! The reachable area at one height, seen from above: a square grid of points at z, each
//! decided by [`super::reachable`] (the answer of `reach --point`), computed in parallel.

use arm::Arm;
use nalgebra::Vector3;
use rayon::prelude::*;

use super::map::Map;
use super::obstacles::Obstacles;
use super::reachable::{Orientation, Reacher};

/// A square grid of points at one height, centred on the yaw axis. Lengths \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// The height of every point.
    pub z_m: f64,
    /// x (and y) of the first column's (row's) centre.
    pub x0_m: f64,
    /// The distance between neighbouring centres.
    pub step_m: f64,
    /// Columns (and rows).
    pub n: usize,
    /// The largest distance from the yaw axis the grid is meant to show: a point farther
    /// out is outside the picture's disc.
    pub reach_m: f64,
}

impl Level {
    /// The grid of the top views of `map` at height `z`: the square holding the map's r
    /// range, of cells twice the map's.
    pub fn of_map(map: &Map, z: f64) -> Level {
        let res = map.spec.resolution_m;
        let (lo, hi) = map.r_span();
        let reach = lo.abs().max(hi.abs());
        let step = res * 2.0;
        let n = (2.0 * reach / step).ceil() as usize;
        Level {
            z_m: z,
            x0_m: -reach + step / 2.0,
            step_m: step,
            n,
            reach_m: hi,
        }
    }

    /// The centre of the cell at column `ix`, row `iy` (base frame).
    pub fn point(&self, ix: usize, iy: usize) -> Vector3<f64> {
        Vector3::new(
            self.x0_m + ix as f64 * self.step_m,
            self.x0_m + iy as f64 * self.step_m,
            self.z_m,
        )
    }

    /// Whether the cell at column `ix`, row `iy` lies within [`Level::reach_m`] of the
    /// yaw axis.
    pub fn within_reach(&self, ix: usize, iy: usize) -> bool {
        let p = self.point(ix, iy);
        p.x.hypot(p.y) <= self.reach_m
    }
}

/// Whether each cell centre of `level` is reachable with `orientation` (clear of
/// `obstacles`), row-major from (x0, x0): index `iy * n + ix`.
pub fn reach_level(
    arm: &Arm,
    obstacles: &Obstacles,
    level: &Level,
    orientation: Orientation,
) -> Vec<bool> {
    let reacher = Reacher::new(arm, obstacles);
    (0..level.n * level.n)
        .into_par_iter()
        .map(|i| {
            let p = level.point(i % level.n, i / level.n);
            reacher.reach(&p, orientation).is_some()
        })
        .collect()
}

/// The answers of one level for the top views: where the tool point is reached with any
/// orientation and where with the gripper pointing down within a tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelReach {
    /// The grid.
    pub level: Level,
    /// Reached with any orientation ([`Orientation::Any`]), per cell (`iy * n + ix`).
    pub any: Vec<bool>,
    /// Reached with the gripper down within `pitch_tolerance_rad`
    /// ([`Orientation::GripperDown`]), per cell.
    pub down: Vec<bool>,
    /// The tolerance of "gripper down" \[rad\].
    pub pitch_tolerance_rad: f64,
}

impl LevelReach {
    /// The answers of `map`'s top-view grid at height `z` (see [`Level::of_map`]), clear
    /// of the map's obstacles, the gripper down within `pitch_tolerance_rad`.
    pub fn compute(arm: &Arm, map: &Map, z: f64, pitch_tolerance_rad: f64) -> LevelReach {
        let level = Level::of_map(map, z);
        let obstacles = &map.spec.obstacles;
        LevelReach {
            level,
            any: reach_level(arm, obstacles, &level, Orientation::Any),
            down: reach_level(
                arm,
                obstacles,
                &level,
                Orientation::GripperDown {
                    tolerance_rad: pitch_tolerance_rad,
                },
            ),
            pitch_tolerance_rad,
        }
    }
}
