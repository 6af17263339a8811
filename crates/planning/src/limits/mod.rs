//! Joint-limit tuning: what changed limits do to the reach, and every limit's curve.
//!
//! The answers rest on one definition: a cell of the arm's plane is reachable at an
//! azimuth under a set of limits when some configuration of the map's sampling inside
//! those limits reaches it there. The sampling is the closed-form IK of the
//! map's approach directions and of its roll-0 pitch sweep, solved for the arm with every
//! servo over its whole range 0..255, so it does not depend on the limits; a set of limits
//! only keeps the configurations inside it. Hence:
//! - widening any bound never loses a cell, an azimuth or volume, and narrowing one never
//!   gains any (tested for every bound, from the nominal arm and from tightened ones);
//! - the curves of [`curves`], read in one pass, equal the what-ifs of
//!   [`LimitMap::compute`] tick for tick.
//!
//! The workspace map ([`crate::workspace::Map`]) also settles the cells at the edge of
//! the sampled region by the position-only problem, which searches within the limits it
//! is given; its volume can therefore move either way with a limit, and is slightly
//! larger than this one's. Joint-limit tuning reports this one's.

mod azimuths;
mod change;
mod compare;
mod curves;
mod reach;
mod safe;
mod samples;
mod tuning;
mod window;

pub use change::{Bound, LimitChange, LimitError, LimitParseError, with_limits};
pub use compare::{Comparison, PointChange, compare, ring_changes, section_changes};
pub use curves::{Curve, Curves, curves};
pub use reach::{LimitCell, LimitMap};
pub use safe::{
    Binding, Keep, Objective, PROOF_BUDGET, SafeBound, SafeError, SafeLimits, SafeSpec, safe_limits,
};
pub use tuning::{Tuning, TuningError};
pub use window::BOUNDS;

#[cfg(test)]
mod tests;
