//! A map and the library's other answers about it, as the workspace report gives them:
//! the exact volume on a voxel grid where boxes break the yaw symmetry, the programmable
//! accuracy layer, and the top and gripper-down views at chosen heights.

use arm::Arm;
use serde_json::{Value, json};

use super::accuracy::{AccuracyLayer, programmable_accuracy};
use super::azimuth::{AZIMUTH_SAMPLES, AzimuthReach};
use super::level::LevelReach;
use super::map::{Map, MapError};
use super::voxel::VoxelMap;

/// A map and what is computed from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The map.
    pub map: Map,
    /// With box obstacles, the exact volume on a 3-D grid ([`VoxelMap::for_map`]).
    pub voxels: Option<VoxelMap>,
    /// With box obstacles, the azimuths at which each ring cell is reached
    /// ([`AzimuthReach::compute`]).
    pub azimuths: Option<AzimuthReach>,
    /// The programmable accuracy layer.
    pub accuracy: AccuracyLayer,
    /// Each height's cells decided as a point is ([`LevelReach::compute`]).
    pub levels: Vec<LevelReach>,
}

impl Analysis {
    /// The answers about `map`, computed for `arm`: the voxels, the accuracy layer with
    /// the gripper down within `pitch_tolerance_rad`, and the views at `heights_m`.
    pub fn of_map(
        arm: &Arm,
        map: Map,
        heights_m: &[f64],
        pitch_tolerance_rad: f64,
    ) -> Result<Analysis, MapError> {
        let voxels = VoxelMap::for_map(arm, &map.spec)?;
        let azimuths =
            (!map.spec.obstacles.boxes.is_empty()).then(|| AzimuthReach::compute(arm, &map));
        let accuracy = programmable_accuracy(arm, &map, pitch_tolerance_rad);
        let levels = heights_m
            .iter()
            .map(|&z| LevelReach::compute(arm, &map, z, pitch_tolerance_rad))
            .collect();
        Ok(Analysis {
            map,
            voxels,
            azimuths,
            accuracy,
            levels,
        })
    }

    /// The reachable volume over the azimuths each ring cell is reached at \[m³\]: with
    /// boxes from [`AzimuthReach`], without them the map's own (the two agree there).
    pub fn volume_m3(&self) -> f64 {
        self.azimuths
            .as_ref()
            .map_or_else(|| self.map.summary().volume_m3, |a| a.volume_m3(&self.map))
    }

    /// The numbers as JSON (`workspace --json`, beside its files and times): the map's
    /// cells and summary (`volume_m3` over the azimuths each cell is reached at,
    /// `volume_every_azimuth_m3` counting only what is reached at every azimuth the base
    /// allows, the conservative answer with boxes), the voxel volume (`null` without
    /// boxes) and the accuracy layer's cells, best and median value and cells within
    /// 0.5 mm.
    pub fn to_json(&self) -> Value {
        let (map, s, a) = (&self.map, self.map.summary(), self.accuracy.summary());
        json!({
            "cells": map.nr * map.nz,
            "reachable_cells": s.reachable_cells,
            "volume_m3": self.volume_m3(),
            "volume_every_azimuth_m3": s.volume_m3,
            "azimuth_samples": self.azimuths.as_ref().map(|_| AZIMUTH_SAMPLES),
            "mean_index": s.mean_index,
            "max_reach_m": s.max_reach_m,
            "evaluations": s.evaluations,
            "voxels": self.voxels.as_ref().map(|v| {
                let (volume, mean) = v.volume_and_mean_index();
                json!({"volume_m3": volume, "mean_index": mean, "resolution_m": v.spec.resolution_m, "directions": v.spec.directions})
            }),
            "programmable_accuracy": {
                "cells": a.cells,
                "best_m": a.best_m,
                "median_m": a.median_m,
                "cells_within_0_5_mm": a.within_half_mm,
            },
        })
    }
}
