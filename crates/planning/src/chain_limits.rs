//! What a change of a chain arm's joint limits does to its workspace: the map
//! ([`ChainMap`]) computed with the description's limits and with the changed ones, cell
//! by cell.
//!
//! Monotone by construction: a cell's IK branches do not depend on the limits (the same
//! closed form, the same Newton step for every branch within 1e-3 rad of its limits), and
//! a limit only decides whether a branch counts. So a limit widened never loses a cell
//! or a pitch, and a limit narrowed never gains one (tested).

use arm::chain::ChainArm;
use serde::Serialize;

use crate::chain_workspace::{ChainMap, ChainMapError, ChainMapSpec};

/// Which bound of a servo's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainBound {
    /// Its lowest tick.
    Min,
    /// Its highest tick.
    Max,
}

/// One changed bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainLimitSet {
    /// The joint's name.
    pub joint: String,
    /// Its index in the chain.
    #[serde(skip)]
    pub index: usize,
    /// Which bound.
    pub bound: ChainBound,
    /// The tick before.
    pub from_tick: u16,
    /// The tick after.
    pub to_tick: u16,
    /// The model's bound before and after \[rad\] (the URDF joint position).
    pub from_rad: f64,
    /// The model's bound after \[rad\].
    pub to_rad: f64,
}

/// A `--set` that cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{set:?}: {reason}")]
pub struct ChainSetError {
    /// The text as given.
    pub set: String,
    /// Why.
    pub reason: String,
}

/// Parses `JOINT.min=VALUE` or `JOINT.max=VALUE`: ticks, or with `deg` the model's bound
/// in degrees, rounded inward to a tick (the tick whose angle lies inside the bound).
pub fn parse_set(arm: &ChainArm, text: &str, deg: bool) -> Result<ChainLimitSet, ChainSetError> {
    let err = |reason: String| ChainSetError {
        set: text.to_string(),
        reason,
    };
    let names: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| err("expected JOINT.min=VALUE or JOINT.max=VALUE".into()))?;
    let (joint, bound) = key
        .trim()
        .rsplit_once('.')
        .ok_or_else(|| err("expected JOINT.min or JOINT.max before the =".into()))?;
    let index = names.iter().position(|n| *n == joint).ok_or_else(|| {
        err(format!(
            "no joint {joint:?}; the joints are {}",
            names.join(", ")
        ))
    })?;
    let bound = match bound {
        "min" => ChainBound::Min,
        "max" => ChainBound::Max,
        other => return Err(err(format!("{other:?} is not min or max"))),
    };
    let servo = &arm.joints[index].servo;
    let value = value.trim();
    let tick = if deg {
        let d: f64 = value
            .parse()
            .map_err(|_| err(format!("{value:?} is not a number of degrees")))?;
        if !d.is_finite() || d.abs() > 3600.0 {
            return Err(err(format!(
                "{d} degrees is not a joint bound (within ±3600)"
            )));
        }
        let exact = servo.tick_exact(d.to_radians());
        // Inward: the angle of the tick lies inside the bound asked for. Which way is
        // inward in ticks depends on the servo's sign.
        let lower_angle = matches!(bound, ChainBound::Min);
        let up = (lower_angle && servo.sign > 0) || (!lower_angle && servo.sign < 0);
        let t = if up { exact.ceil() } else { exact.floor() };
        if !(0.0..=4095.0).contains(&t) {
            return Err(err(format!(
                "{d}° is tick {t:e} of the servo, outside 0..4095"
            )));
        }
        t as u16
    } else {
        let t: i64 = value
            .parse()
            .map_err(|_| err(format!("{value:?} is not a whole tick")))?;
        u16::try_from(t)
            .ok()
            .filter(|t| *t <= 4095)
            .ok_or_else(|| err(format!("tick {t} is outside 0..4095")))?
    };
    let from_tick = match bound {
        ChainBound::Min => servo.min,
        ChainBound::Max => servo.max,
    };
    Ok(ChainLimitSet {
        joint: joint.to_string(),
        index,
        bound,
        from_tick,
        to_tick: tick,
        from_rad: servo.angle(f64::from(from_tick)),
        to_rad: servo.angle(f64::from(tick)),
    })
}

/// `arm` with the changed bounds; refused where a range would be empty or leave out the
/// servo's home tick.
pub fn with_limits(arm: &ChainArm, sets: &[ChainLimitSet]) -> Result<ChainArm, ChainSetError> {
    let mut joints = arm.joints.clone();
    for s in sets {
        let servo = &mut joints[s.index].servo;
        match s.bound {
            ChainBound::Min => servo.min = s.to_tick,
            ChainBound::Max => servo.max = s.to_tick,
        }
    }
    for s in sets {
        let servo = &joints[s.index].servo;
        let set = format!(
            "{}.{}={}",
            s.joint,
            match s.bound {
                ChainBound::Min => "min",
                ChainBound::Max => "max",
            },
            s.to_tick
        );
        if servo.min > servo.max {
            return Err(ChainSetError {
                set,
                reason: format!(
                    "the range would be empty: min {} > max {}",
                    servo.min, servo.max
                ),
            });
        }
        if servo.home < servo.min || servo.home > servo.max {
            return Err(ChainSetError {
                set,
                reason: format!(
                    "the range [{}, {}] would leave out the servo's home tick {}",
                    servo.min, servo.max, servo.home
                ),
            });
        }
    }
    ChainArm::new(
        arm.name.clone(),
        arm.source.clone(),
        arm.base_link.clone(),
        joints,
        arm.tool.clone(),
        arm.gripper.clone(),
    )
    .map_err(|e| ChainSetError {
        set: "the changed description".to_string(),
        reason: e.to_string(),
    })
}

/// How a cell changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CellChange {
    /// Reached before, not after.
    Lost,
    /// Reached before and after, at fewer pitches (side view only).
    Fewer,
    /// As before.
    Same,
    /// Reached before and after, at more pitches (side view only).
    More,
    /// Reached after, not before.
    Gained,
}

/// One top view's change.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopChange {
    /// Its height \[m\].
    pub height_m: f64,
    /// The area reached with the gripper down, before and after \[m²\].
    pub area_before_m2: f64,
    /// After \[m²\].
    pub area_after_m2: f64,
    /// Cells lost.
    pub lost: usize,
    /// Cells gained.
    pub gained: usize,
    /// Every cell's change (`None`: reached neither before nor after).
    #[serde(skip)]
    pub cells: Vec<Option<CellChange>>,
}

/// A limit change's effect on the map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainLimitsWhatIf {
    /// The bounds changed.
    pub sets: Vec<ChainLimitSet>,
    /// The map with the description's limits.
    #[serde(skip)]
    pub before: ChainMap,
    /// The map with the changed limits.
    #[serde(skip)]
    pub after: ChainMap,
    /// Side view cells reached before and after.
    pub side_reached: [usize; 2],
    /// Side view cells lost, at fewer pitches, at more pitches, gained.
    pub side_lost: usize,
    /// At fewer pitches.
    pub side_fewer: usize,
    /// At more pitches.
    pub side_more: usize,
    /// Gained.
    pub side_gained: usize,
    /// The pitches reached over the side view, summed over its cells, before and after
    /// \[cells × pitches\]: how much of the plane's orientations the change keeps.
    pub side_pitches: [u64; 2],
    /// Every side view cell's change.
    #[serde(skip)]
    pub side: Vec<Option<CellChange>>,
    /// The reach radius before and after \[m\].
    pub reach_radius_m: [f64; 2],
    /// The reach height before and after \[m\].
    pub reach_height_m: [f64; 2],
    /// The top views' changes.
    pub tops: Vec<TopChange>,
}

fn change(before: Option<u32>, after: Option<u32>) -> Option<CellChange> {
    match (before.filter(|n| *n > 0), after.filter(|n| *n > 0)) {
        (None, None) => None,
        (Some(_), None) => Some(CellChange::Lost),
        (None, Some(_)) => Some(CellChange::Gained),
        (Some(a), Some(b)) if b < a => Some(CellChange::Fewer),
        (Some(a), Some(b)) if b > a => Some(CellChange::More),
        _ => Some(CellChange::Same),
    }
}

/// Computes the maps of `arm` before and after `sets` and compares them, cell by cell.
pub fn what_if(
    arm: &ChainArm,
    sets: Vec<ChainLimitSet>,
    spec: &ChainMapSpec,
    tick: &(dyn Fn() + Sync),
) -> Result<ChainLimitsWhatIf, WhatIfError> {
    let changed = with_limits(arm, &sets).map_err(WhatIfError::Set)?;
    let before = ChainMap::compute(arm, spec, tick).map_err(WhatIfError::Map)?;
    let after = ChainMap::compute(&changed, spec, tick).map_err(WhatIfError::Map)?;
    Ok(compare(sets, before, after))
}

/// Why a what-if cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WhatIfError {
    /// A change that cannot be applied.
    #[error("{0}")]
    Set(ChainSetError),
    /// The map's spec.
    #[error("{0}")]
    Map(ChainMapError),
}

/// Compares two maps of the same spec (and the same grids: the grids depend on the
/// geometry, not on the limits).
pub fn compare(sets: Vec<ChainLimitSet>, before: ChainMap, after: ChainMap) -> ChainLimitsWhatIf {
    let pitches = |c: &Option<crate::chain_workspace::SideCell>| c.map(|c| c.pitches);
    let side: Vec<Option<CellChange>> = before
        .side
        .cells
        .iter()
        .zip(&after.side.cells)
        .map(|(a, b)| change(pitches(a), pitches(b)))
        .collect();
    let count = |k: CellChange| side.iter().filter(|c| **c == Some(k)).count();
    let reached = |m: &ChainMap| {
        m.side
            .cells
            .iter()
            .filter(|c| c.is_some_and(|c| c.pitches > 0))
            .count()
    };
    let total = |m: &ChainMap| {
        m.side
            .cells
            .iter()
            .flatten()
            .map(|c| u64::from(c.pitches))
            .sum()
    };
    let tops = before
        .tops
        .iter()
        .zip(&after.tops)
        .map(|(a, b)| {
            let cells: Vec<Option<CellChange>> = a
                .grid
                .cells
                .iter()
                .zip(&b.grid.cells)
                .map(|(x, y)| change(x.map(|_| 1), y.map(|_| 1)))
                .collect();
            TopChange {
                height_m: a.height_m,
                area_before_m2: a.area_m2,
                area_after_m2: b.area_m2,
                lost: cells
                    .iter()
                    .filter(|c| **c == Some(CellChange::Lost))
                    .count(),
                gained: cells
                    .iter()
                    .filter(|c| **c == Some(CellChange::Gained))
                    .count(),
                cells,
            }
        })
        .collect();
    ChainLimitsWhatIf {
        sets,
        side_reached: [reached(&before), reached(&after)],
        side_lost: count(CellChange::Lost),
        side_fewer: count(CellChange::Fewer),
        side_more: count(CellChange::More),
        side_gained: count(CellChange::Gained),
        side_pitches: [total(&before), total(&after)],
        side,
        reach_radius_m: [before.reach_radius_m, after.reach_radius_m],
        reach_height_m: [before.reach_height_m, after.reach_height_m],
        tops,
        before,
        after,
    }
}
