//! The full 3-D voxel grid, for scenes that are not symmetric about the yaw axis.
//!
//! A box obstacle (the robot's deck) breaks the base-yaw symmetry the (r, z) map relies
//! on, so with boxes the reachable volume is counted voxel by voxel: each voxel's centre
//! is tried with every approach direction, every joint (the base included) inside its
//! limits and every link clear of every obstacle, exactly.

use arm::{Arm, IkSolutions};
use nalgebra::Vector3;
use rayon::prelude::*;

use super::directions::fibonacci_sphere;
use super::map::{MapError, MapSpec};

/// Reachability over a 3-D grid.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelMap {
    /// What was computed (its resolution is the voxel edge).
    pub spec: MapSpec,
    /// Centre of the first voxel (x, y, z) \[m\].
    pub origin_m: [f64; 3],
    /// Voxels along x, y, z.
    pub dims: [usize; 3],
    /// Per voxel (index `(iz · ny + iy) · nx + ix`): the fraction of directions reached.
    pub index: Vec<f64>,
    /// Kinematic evaluations made.
    pub evaluations: u64,
}

/// The coarsest voxel the volume of a map with boxes is counted on \[m\] (a finer map's
/// voxels are this size: the grid has a dimension more).
pub const VOXEL_RESOLUTION_M: f64 = 0.02;
/// The most directions per voxel of the volume of a map with boxes.
pub const VOXEL_DIRECTIONS: usize = 100;

impl VoxelMap {
    /// The exact reachable volume that goes with a map of `spec`: where boxes break the
    /// yaw symmetry, the grid of `spec` with voxels of at least [`VOXEL_RESOLUTION_M`] and
    /// at most [`VOXEL_DIRECTIONS`] directions; `None` without boxes (the map's own
    /// volume is exact then).
    pub fn for_map(arm: &Arm, spec: &MapSpec) -> Result<Option<VoxelMap>, MapError> {
        if spec.obstacles.boxes.is_empty() {
            return Ok(None);
        }
        let vspec = MapSpec {
            resolution_m: spec.resolution_m.max(VOXEL_RESOLUTION_M),
            directions: spec.directions.min(VOXEL_DIRECTIONS),
            ..spec.clone()
        };
        VoxelMap::compute(arm, &vspec).map(Some)
    }

    /// Computes the grid in parallel (deterministic for any thread count).
    pub fn compute(arm: &Arm, spec: &MapSpec) -> Result<VoxelMap, MapError> {
        spec.check()?;
        let g = &arm.geometry;
        let arm_reach = g.l_cl1 + g.forearm() + g.hand();
        let reach = g.r_sk1 + arm_reach;
        let res = spec.resolution_m;
        let voxels = (2.0 * reach / res + 2.0).powi(2) * (2.0 * arm_reach / res + 3.0);
        spec.check_cells(voxels, reach)?;
        let n_xy = (2.0 * reach / res).ceil() as usize + 1;
        let xy0 = -reach + res / 2.0;
        let z0 = ((g.h_sk1 - arm_reach) / res).floor() * res + res / 2.0;
        let nz = ((g.h_sk1 + arm_reach - z0) / res).ceil() as usize + 1;
        let dims = [n_xy, n_xy, nz];
        let dirs = fibonacci_sphere(spec.directions);
        let total = n_xy * n_xy * nz;
        let results: Vec<(f64, u64)> = (0..total)
            .into_par_iter()
            .map_init(IkSolutions::new, |sols, i| {
                let (ix, iy, iz) = (i % n_xy, (i / n_xy) % n_xy, i / (n_xy * n_xy));
                let p = Vector3::new(
                    xy0 + ix as f64 * res,
                    xy0 + iy as f64 * res,
                    z0 + iz as f64 * res,
                );
                // Farther from the shoulder circle than the arm reaches: skip.
                let rho = p.x.hypot(p.y);
                if ((rho - g.r_sk1).powi(2) + (p.z - g.h_sk1).powi(2)).sqrt() > arm_reach + 1e-9 {
                    return (0.0, 0);
                }
                let mut evals = 0u64;
                let mut hits = 0usize;
                for a in &dirs {
                    arm.ik_approach_into(&p, a, sols);
                    evals += sols.len() as u64;
                    let hit = sols.valid().any(|s| {
                        evals += 1;
                        spec.obstacles.clear(&arm.joint_points(&s.q))
                    });
                    hits += usize::from(hit);
                }
                (hits as f64 / dirs.len() as f64, evals)
            })
            .collect();
        Ok(VoxelMap {
            spec: spec.clone(),
            origin_m: [xy0, xy0, z0],
            dims,
            evaluations: results.iter().map(|r| r.1).sum(),
            index: results.into_iter().map(|r| r.0).collect(),
        })
    }

    /// The centre of voxel (ix, iy, iz) \[m\].
    pub fn center(&self, ix: usize, iy: usize, iz: usize) -> Vector3<f64> {
        let r = self.spec.resolution_m;
        Vector3::new(
            self.origin_m[0] + ix as f64 * r,
            self.origin_m[1] + iy as f64 * r,
            self.origin_m[2] + iz as f64 * r,
        )
    }

    /// The index at voxel (ix, iy, iz).
    pub fn at(&self, ix: usize, iy: usize, iz: usize) -> f64 {
        let [nx, ny, _] = self.dims;
        self.index[(iz * ny + iy) * nx + ix]
    }

    /// The reachable volume (voxels with a positive index) \[m³\] and the mean index over it.
    pub fn volume_and_mean_index(&self) -> (f64, f64) {
        let reached: Vec<f64> = self.index.iter().copied().filter(|&v| v > 0.0).collect();
        let v = reached.len() as f64 * self.spec.resolution_m.powi(3);
        let mean = if reached.is_empty() {
            0.0
        } else {
            reached.iter().sum::<f64>() / reached.len() as f64
        };
        (v, mean)
    }
}

impl std::fmt::Display for VoxelMap {
    /// `on a 3-D grid of 20 mm voxels and 100 directions: reachable volume … m³, mean
    /// index …`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (volume, mean) = self.volume_and_mean_index();
        write!(
            f,
            "on a 3-D grid of {:.0} mm voxels and {} directions: reachable volume {volume:.4} m³, mean index {mean:.3}",
            self.spec.resolution_m * 1e3,
            self.spec.directions
        )
    }
}
