//! One side of the yaw axis of a map cell: the numbers a side view through the base's
//! x–z plane draws at +r (in front, azimuth 0) or at −r (behind, azimuth π).

use std::f64::consts::PI;

use super::map::Map;

/// One side of the yaw axis of a map cell: the cell's own numbers in front (r > 0,
/// azimuth 0) or those of [`super::Behind`] behind (r < 0, azimuth π).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Half {
    /// The cell's place in [`Map::cells`].
    pub cell: usize,
    /// Whether this is the half behind the yaw axis.
    pub behind: bool,
    /// Whether the map reaches the point on this side (some orientation, the base in its
    /// limits): [`super::Cell::reachable_at`] at azimuth 0 or π, or, where boxes make that
    /// answer conservative, some sampled direction reached there (the index above 0: a
    /// configuration inside every limit and clear at that azimuth).
    pub reached: bool,
    /// The reachability index on this side.
    pub index: f64,
    /// The roll-0 pitch range on this side \[rad\].
    pub pitch_range: Option<(f64, f64)>,
    /// The best manipulability on this side \[m³/rad³\].
    pub manipulability: f64,
    /// The tool-point error of one tick on every joint there \[m\].
    pub tick_error_m: f64,
}

impl Map {
    /// The half of cell (`ir`, `iz`) on one side of the yaw axis, if the cell exists.
    pub fn half(&self, ir: usize, iz: usize, behind: bool) -> Option<Half> {
        let c = self.cell(ir, iz)?;
        let cell = iz * self.nr + ir;
        Some(if behind {
            let b = &c.behind;
            Half {
                cell,
                behind,
                reached: c.reachable_at(PI, self.yaw_limits) || b.index > 0.0,
                index: b.index,
                pitch_range: b.pitch_range,
                manipulability: b.manipulability,
                tick_error_m: b.tick_error_m,
            }
        } else {
            Half {
                cell,
                behind,
                reached: c.reachable_at(0.0, self.yaw_limits) || c.index > 0.0,
                index: c.index,
                pitch_range: c.pitch_range,
                manipulability: c.manipulability,
                tick_error_m: c.tick_error_m,
            }
        })
    }

    /// Whether the side views have a half behind the yaw axis: the map holds it and its
    /// columns start half a cell from the axis, so that they mirror without overlap.
    pub fn mirrors(&self) -> bool {
        let res = self.spec.resolution_m;
        self.behind && (self.r0_m - res / 2.0).abs() <= 1e-9 * res
    }

    /// The r range of the grid, from the first column's inner edge to the last one's
    /// outer edge \[m\].
    pub fn r_span(&self) -> (f64, f64) {
        let res = self.spec.resolution_m;
        (
            self.r0_m - res / 2.0,
            self.r0_m + (self.nr as f64 - 0.5) * res,
        )
    }
}
