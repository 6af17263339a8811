//! Joint-limit tuning: what-if maps for changed limits, and how much each limit costs.

use arm::{Arm, Joint};

use super::map::{Map, MapError, MapSpec};

/// Which end of a joint's tick range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bound {
    /// The servo's `min`.
    Min,
    /// The servo's `max`.
    Max,
}

impl Bound {
    /// `min` or `max`.
    pub fn name(self) -> &'static str {
        match self {
            Bound::Min => "min",
            Bound::Max => "max",
        }
    }
}

/// One changed limit \[ticks\].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LimitChange {
    /// The joint.
    pub joint: Joint,
    /// Which end.
    pub bound: Bound,
    /// The new tick.
    pub tick: u8,
}

/// Why a limit change is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// The changed description does not hold together (min > max, centre or home outside).
    #[error("the changed limits make an invalid arm: {0}")]
    Invalid(String),
}

/// `arm` with `changes` applied, checked like a description file.
pub fn with_limits(arm: &Arm, changes: &[LimitChange]) -> Result<Arm, LimitError> {
    let mut joints = arm.joints;
    for c in changes {
        let s = &mut joints[c.joint.index()].servo;
        match c.bound {
            Bound::Min => s.min = c.tick,
            Bound::Max => s.max = c.tick,
        }
    }
    let changed = Arm::new(arm.name.clone(), arm.geometry, joints, arm.gripper);
    Arm::from_toml_str(&changed.to_toml(), "<changed limits>")
        .map_err(|e| LimitError::Invalid(e.kind.to_string()))
}

/// How two maps of the same grid differ. A cell of the (r, z) plane stands for the ring
/// it sweeps about the yaw axis over the azimuths it is reachable at, so the volume
/// changes both where cells are lost or gained and where a cell that stays reachable is
/// reachable over fewer or more azimuths (a base limit, or a solution that needed a
/// limit): `volume_lost_m3` and `volume_gained_m3` add up over both kinds, and
/// `volume_change_m3` = gained − lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Cells reachable before but not after.
    pub cells_lost: usize,
    /// Cells reachable after but not before.
    pub cells_gained: usize,
    /// Cells reachable before and after, over fewer azimuths after.
    pub cells_narrowed: usize,
    /// Cells reachable before and after, over more azimuths after.
    pub cells_widened: usize,
    /// The volume reachable before and not after \[m³\].
    pub volume_lost_m3: f64,
    /// The volume reachable after and not before \[m³\].
    pub volume_gained_m3: f64,
    /// Change in reachable volume \[m³\].
    pub volume_change_m3: f64,
    /// Change in the mean reachability index.
    pub mean_index_change: f64,
}

/// Compares `after` with `before` (same spec, same grid).
pub fn compare(before: &Map, after: &Map) -> Comparison {
    let (b, a) = (before.summary(), after.summary());
    let mut cmp = Comparison {
        cells_lost: 0,
        cells_gained: 0,
        cells_narrowed: 0,
        cells_widened: 0,
        volume_lost_m3: 0.0,
        volume_gained_m3: 0.0,
        volume_change_m3: a.volume_m3 - b.volume_m3,
        mean_index_change: a.mean_index - b.mean_index,
    };
    for iz in 0..before.nz.min(after.nz) {
        for ir in 0..before.nr.min(after.nr) {
            let (Some(x), Some(y)) = (before.cell(ir, iz), after.cell(ir, iz)) else {
                continue;
            };
            let (vx, vy) = (before.cell_volume(ir, iz), after.cell_volume(ir, iz));
            match (x.reachable(), y.reachable()) {
                (true, false) => cmp.cells_lost += 1,
                (false, true) => cmp.cells_gained += 1,
                // Coverage below a millionth of the ring's is rounding, not a change.
                (true, true) if vy < vx * (1.0 - 1e-9) => cmp.cells_narrowed += 1,
                (true, true) if vy > vx * (1.0 + 1e-9) => cmp.cells_widened += 1,
                _ => {}
            }
            cmp.volume_lost_m3 += (vx - vy).max(0.0);
            cmp.volume_gained_m3 += (vy - vx).max(0.0);
        }
    }
    cmp
}

/// The reachable volume gained per tick of relaxing one limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// The joint.
    pub joint: Joint,
    /// Which end was relaxed.
    pub bound: Bound,
    /// Ticks it was relaxed by (fewer where 0 or 255 is reached; 0 = already at the end).
    pub ticks: u8,
    /// Volume gained per tick \[m³/tick\].
    pub volume_per_tick_m3: f64,
}

/// For each of the ten limits of joints 1–5, relaxes it by `step` ticks (toward 0 for a
/// min, 255 for a max), recomputes the map, and reports the volume gained per tick.
pub fn sensitivity(
    arm: &Arm,
    spec: &MapSpec,
    step: u8,
    base: &Map,
) -> Result<Vec<Sensitivity>, MapError> {
    let v0 = base.summary().volume_m3;
    let mut out = Vec::new();
    for joint in Joint::ALL {
        for bound in [Bound::Min, Bound::Max] {
            let s = arm.joints[joint.index()].servo;
            let (tick, moved) = match bound {
                Bound::Min => (
                    s.min.saturating_sub(step),
                    s.min - s.min.saturating_sub(step),
                ),
                Bound::Max => (
                    s.max.saturating_add(step),
                    s.max.saturating_add(step) - s.max,
                ),
            };
            if moved == 0 {
                out.push(Sensitivity {
                    joint,
                    bound,
                    ticks: 0,
                    volume_per_tick_m3: 0.0,
                });
                continue;
            }
            let relaxed = match with_limits(arm, &[LimitChange { joint, bound, tick }]) {
                Ok(a) => a,
                Err(_) => {
                    out.push(Sensitivity {
                        joint,
                        bound,
                        ticks: 0,
                        volume_per_tick_m3: 0.0,
                    });
                    continue;
                }
            };
            let m = Map::compute(&relaxed, spec)?;
            out.push(Sensitivity {
                joint,
                bound,
                ticks: moved,
                volume_per_tick_m3: (m.summary().volume_m3 - v0) / f64::from(moved),
            });
        }
    }
    Ok(out)
}
