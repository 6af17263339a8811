//! The "programmable accuracy" layer: per (r, z) cell, how close to a point there the
//! tool point can be put by integer ticks with the gripper pointing down within a pitch
//! tolerance — where on the table things can be placed precisely.
//!
//! Per cell centre (r, z), at [`AZIMUTHS`] azimuths spread evenly over the base range
//! (the base tick lattice differs with azimuth): every valid pick-and-place IK solution
//! at pitch 0 (and, with a tolerance, at ±tol/2 and ±tol, for points only a tilted gripper
//! reaches) is the centre of an exact tick search ([`arm::ticks`]) for the tool point,
//! with the approach (FK of the ticks) within the tolerance of straight down when the
//! tolerance is positive (at 0 the approach is free by a tick, as in pick and place), over
//! the box of the pick-and-place planner (wrist ±1 tick at 0, ±(⌈tol / rad per tick⌉ + 2)
//! up to ±14 otherwise). The cell's value is the median over the azimuths reached of the
//! best error; `None` where no azimuth is reachable, where the map's cell is not
//! reachable, and below the mounting plane when it is an obstacle (the IK here does not
//! check the obstacles: near them the layer may over-claim).

use arm::Arm;
use arm::ticks::{TickBox, TickObjective};
use nalgebra::Vector3;
use rayon::prelude::*;

use super::map::Map;

/// Azimuths sampled per cell.
pub const AZIMUTHS: usize = 9;

/// The layer over a map's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyLayer {
    /// The pitch tolerance \[rad\].
    pub pitch_tolerance_rad: f64,
    /// Per cell (the map's order), the median best tool-point error \[m\].
    pub values_m: Vec<Option<f64>>,
}

/// The numbers of an [`AccuracyLayer`] over the cells that have a value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccuracySummary {
    /// Cells with a value.
    pub cells: usize,
    /// The smallest value \[m\].
    pub best_m: Option<f64>,
    /// The median value (the upper one of an even count) \[m\].
    pub median_m: Option<f64>,
    /// Cells whose value is at most 0.5 mm.
    pub within_half_mm: usize,
}

impl AccuracyLayer {
    /// The layer's numbers over the cells that have a value.
    pub fn summary(&self) -> AccuracySummary {
        let mut values: Vec<f64> = self.values_m.iter().flatten().copied().collect();
        values.sort_by(f64::total_cmp);
        AccuracySummary {
            cells: values.len(),
            best_m: values.first().copied(),
            median_m: values.get(values.len() / 2).copied(),
            within_half_mm: values.iter().filter(|&&e| e <= 0.0005).count(),
        }
    }
}

impl std::fmt::Display for AccuracySummary {
    /// `… cells, best … mm, median … mm, … within 0.5 mm` (`-` for a value of no cell).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mm = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.3}", v * 1e3));
        write!(
            f,
            "{} cells, best {} mm, median {} mm, {} within 0.5 mm",
            self.cells,
            mm(self.best_m),
            mm(self.median_m),
            self.within_half_mm
        )
    }
}

/// The best tool-point error reachable by ticks at `p` with the approach within `tol` of
/// straight down; `None` if no pose reaches `p` so.
pub fn best_tick_error(arm: &Arm, p: &Vector3<f64>, tol: f64) -> Option<f64> {
    let down = -Vector3::z();
    let mut objective = TickObjective::tool_point(*p, down);
    let w = if tol > 0.0 {
        objective.direction.limit_rad = tol;
        let rpt = arm.joints[3]
            .rad_per_tick()
            .min(arm.joints[4].rad_per_tick());
        ((tol / rpt).ceil() + 2.0).min(14.0) as u8 // in 3..=14
    } else {
        1
    };
    let pitches: &[f64] = if tol > 0.0 {
        &[0.0, 0.5, -0.5, 1.0, -1.0]
    } else {
        &[0.0]
    };
    for f in pitches {
        let sols = arm.ik_pitch(p, f * tol);
        let best = sols
            .valid()
            .filter_map(|s| {
                let b = TickBox {
                    centre: s.q,
                    wrist_half_width: [w, w],
                };
                arm.search_ticks(&objective, &b, 1)
                    .best
                    .first()
                    .map(|c| c.tip_error_m)
            })
            .min_by(f64::total_cmp);
        if best.is_some() {
            return best;
        }
    }
    None
}

/// The layer for `map` with a pitch tolerance \[rad\] (computed in parallel over cells).
pub fn programmable_accuracy(arm: &Arm, map: &Map, pitch_tolerance_rad: f64) -> AccuracyLayer {
    let (lo, hi) = map.yaw_limits;
    let values_m = (0..map.cells.len())
        .into_par_iter()
        .map(|i| {
            let (r, z) = map.center(i % map.nr, i / map.nr);
            // Only where the map reaches the point at all (clear of its obstacles), and
            // not below the mounting plane when that is one.
            if !map.cells[i].reachable() || (map.spec.obstacles.mounting_plane && z < 0.0) {
                return None;
            }
            let mut e: Vec<f64> = (0..AZIMUTHS)
                .filter_map(|k| {
                    let a = lo + (hi - lo) * (k as f64 + 0.5) / AZIMUTHS as f64;
                    let p = Vector3::new(r * a.cos(), r * a.sin(), z);
                    best_tick_error(arm, &p, pitch_tolerance_rad)
                })
                .collect();
            e.sort_by(f64::total_cmp);
            (!e.is_empty()).then(|| e[e.len() / 2])
        })
        .collect();
    AccuracyLayer {
        pitch_tolerance_rad,
        values_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_counts_the_cells_with_a_value() {
        let layer = AccuracyLayer {
            pitch_tolerance_rad: 0.0,
            values_m: vec![
                None,
                Some(0.0004),
                Some(0.002),
                None,
                Some(0.0005),
                Some(0.001),
            ],
        };
        let s = layer.summary();
        assert_eq!(s.cells, 4);
        assert_eq!(s.best_m, Some(0.0004));
        // The upper median of 0.4, 0.5, 1 and 2 mm.
        assert_eq!(s.median_m, Some(0.001));
        assert_eq!(s.within_half_mm, 2);
        assert_eq!(
            s.to_string(),
            "4 cells, best 0.400 mm, median 1.000 mm, 2 within 0.5 mm"
        );
        let empty = AccuracyLayer {
            pitch_tolerance_rad: 0.0,
            values_m: vec![None; 3],
        }
        .summary();
        assert_eq!((empty.cells, empty.best_m, empty.median_m), (0, None, None));
        assert_eq!(
            empty.to_string(),
            "0 cells, best - mm, median - mm, 0 within 0.5 mm"
        );
    }

    /// At a point of the stacking band, the error is what FK of the best ticks gives,
    /// never worse than the 3⁵ quantisation, and a tolerance only helps.
    #[test]
    fn the_best_tick_error_is_honest_and_a_tolerance_only_helps() {
        let arm = Arm::nominal();
        for p in [
            Vector3::new(0.26, 0.05, 0.01),
            Vector3::new(0.275, -0.03, 0.03),
            Vector3::new(0.22, -0.14, 0.01),
        ] {
            let e0 = best_tick_error(&arm, &p, 0.0);
            let e10 = best_tick_error(&arm, &p, 10f64.to_radians());
            let (Some(e0), Some(e10)) = (e0, e10) else {
                panic!("{p:?} is in the band");
            };
            let q = arm.ik_pitch(&p, 0.0).valid().map(|s| s.q).next();
            let old = q.map(|q| {
                let t = arm.quantize_best(&q).ticks;
                (arm.tool_point_and_approach(&arm.angles_from_ticks(&t)).0 - p).norm()
            });
            assert!(old.is_some_and(|o| e0 <= o + 1e-15), "{e0} vs {old:?}");
            assert!(e10 <= e0 + 1e-15, "{e10} vs {e0}");
        }
        // Out of reach with the gripper down: no value.
        assert_eq!(
            best_tick_error(&arm, &Vector3::new(0.6, 0.0, 0.0), 0.0),
            None
        );
    }
}
