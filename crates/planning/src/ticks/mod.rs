//! Choosing tick vectors along a path: the per-point searches come from
//! [`arm::ticks`]; [`chain`] picks one candidate per point so that the programmed errors
//! and the tick-interpolated motion between neighbours are priced together.

pub mod chain;

pub use chain::{choose, interpolated_ticks};
