//! How the reach under two sets of limits differs: in totals, per ring of the arm's
//! plane, and per point of the signed section through the base's x–z plane.

use std::f64::consts::PI;

use super::reach::LimitMap;

/// How two reaches of the same grid differ. A cell of the (r, z) plane stands for the
/// ring it sweeps about the yaw axis over the azimuths it is reachable at, so the volume
/// changes both where cells are lost or gained and where a cell that stays reachable is
/// reachable over fewer or more azimuths: `volume_lost_m3` and `volume_gained_m3` add up
/// over both kinds, and `volume_change_m3` = gained − lost.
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

/// A relative change of a ring's azimuth coverage below this is rounding, not a change.
const SAME: f64 = 1e-9;

/// Compares `after` with `before` (the same spec, the same grid).
pub fn compare(before: &LimitMap, after: &LimitMap) -> Comparison {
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
    for (i, (x, y)) in before.cells.iter().zip(&after.cells).enumerate() {
        let (vx, vy) = (before.cell_volume(i), after.cell_volume(i));
        match (x.reachable(), y.reachable()) {
            (true, false) => cmp.cells_lost += 1,
            (false, true) => cmp.cells_gained += 1,
            (true, true) if vy < vx * (1.0 - SAME) => cmp.cells_narrowed += 1,
            (true, true) if vy > vx * (1.0 + SAME) => cmp.cells_widened += 1,
            _ => {}
        }
        // The same coverage summed over other samples can differ in its last bits.
        if (vy - vx).abs() > vx.max(vy) * SAME {
            cmp.volume_lost_m3 += (vx - vy).max(0.0);
            cmp.volume_gained_m3 += (vy - vx).max(0.0);
        }
    }
    cmp
}

/// What a change does to one point of the signed section (or one ring).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointChange {
    /// Reachable before, not after.
    Lost,
    /// Reachable after, not before.
    Gained,
    /// Reachable before and after; its ring over fewer azimuths after.
    Fewer,
    /// Reachable before and after; its ring over more azimuths after.
    More,
    /// Reachable before and after, over the same azimuths.
    Same,
}

/// The change of the ring of cell `i`, by its azimuth coverage.
fn ring(before: &LimitMap, after: &LimitMap, i: usize) -> Option<PointChange> {
    let (x, y) = (before.cells[i].coverage_rad, after.cells[i].coverage_rad);
    Some(match (x > 0.0, y > 0.0) {
        (false, false) => return None,
        (true, false) => PointChange::Lost,
        (false, true) => PointChange::Gained,
        _ if y < x * (1.0 - SAME) => PointChange::Fewer,
        _ if y > x * (1.0 + SAME) => PointChange::More,
        _ => PointChange::Same,
    })
}

/// Per cell (`iz * nr + ir`), what the change does to its ring ([`compare`]'s counts);
/// `None` where neither reaches it.
pub fn ring_changes(before: &LimitMap, after: &LimitMap) -> Vec<Option<PointChange>> {
    (0..before.cells.len())
        .map(|i| ring(before, after, i))
        .collect()
}

/// The signed section through the base's x–z plane: `2·nr` columns from r = −(last
/// column's r) to +(last), row-major `iz * 2nr + c`. A column at r < 0 is the ring's
/// point at azimuth π (behind the yaw axis), one at r > 0 its point at azimuth 0. A
/// point reachable before and after shows its ring's [`PointChange::Fewer`] or
/// [`PointChange::More`]; a point reachable on neither side is blank, whatever its ring
/// does elsewhere (the ring changes show those).
pub fn section_changes(before: &LimitMap, after: &LimitMap) -> Vec<Option<PointChange>> {
    let nr = before.nr;
    let mut out = Vec::with_capacity(2 * nr * before.nz);
    for iz in 0..before.nz {
        for c in 0..2 * nr {
            let (ir, theta) = if c < nr {
                (nr - 1 - c, PI)
            } else {
                (c - nr, 0.0)
            };
            let i = iz * nr + ir;
            let (x, y) = (
                before.cells[i].reachable_at(theta),
                after.cells[i].reachable_at(theta),
            );
            out.push(match (x, y) {
                (false, false) => None,
                (true, false) => Some(PointChange::Lost),
                (false, true) => Some(PointChange::Gained),
                (true, true) => ring(before, after, i),
            });
        }
    }
    out
}
