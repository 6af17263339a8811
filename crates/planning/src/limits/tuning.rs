//! A joint-limit what-if end to end: the reach before and after the changes, how they
//! differ, and the ten curves at the changed limits (what the sensitivity reads).

use arm::Arm;

use super::change::{LimitChange, LimitError, with_limits};
use super::compare::{Comparison, compare};
use super::curves::{Curves, curves};
use super::reach::LimitMap;
use crate::workspace::{MapError, MapSpec};

/// Why a what-if cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TuningError {
    /// The changes make an invalid description.
    #[error(transparent)]
    Limits(#[from] LimitError),
    /// The grid cannot be computed.
    #[error(transparent)]
    Map(#[from] MapError),
}

/// The answers of one what-if.
#[derive(Debug, Clone)]
pub struct Tuning {
    /// The changes asked for.
    pub changes: Vec<LimitChange>,
    /// The arm with the changes applied.
    pub after_arm: Arm,
    /// The reach under the current limits.
    pub before: LimitMap,
    /// The reach under the changed limits (the same map when nothing changed).
    pub after: LimitMap,
    /// How they differ.
    pub comparison: Comparison,
    /// The ten curves at the changed limits, when asked for.
    pub curves: Option<Curves>,
}

impl Tuning {
    /// The cells a what-if visits: one pass for the current limits, one for the changed
    /// ones when there are changes, one for the curves when asked (the `tick` count of
    /// [`Tuning::run`]).
    pub fn cell_count(arm: &Arm, spec: &MapSpec, changes: bool, with_curves: bool) -> u64 {
        let passes = 1 + u64::from(changes) + u64::from(with_curves);
        passes * spec.cell_count(arm)
    }

    /// Applies `changes` to `arm`, computes the reach before and after on `spec`'s grid
    /// and, when `with_curves`, the ten curves at the changed limits; `tick` once per cell
    /// of every pass.
    pub fn run(
        arm: &Arm,
        spec: &MapSpec,
        changes: &[LimitChange],
        with_curves: bool,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Tuning, TuningError> {
        let after_arm = with_limits(arm, changes)?;
        spec.check()?;
        let before = LimitMap::compute(arm, spec, tick)?;
        let after = if changes.is_empty() {
            before.clone()
        } else {
            LimitMap::compute(&after_arm, spec, tick)?
        };
        let curves = if with_curves {
            Some(curves(&after_arm, spec, tick)?)
        } else {
            None
        };
        Ok(Tuning {
            changes: changes.to_vec(),
            comparison: compare(&before, &after),
            after_arm,
            before,
            after,
            curves,
        })
    }
}
