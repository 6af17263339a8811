//! The exact tick search: which integer tick vector puts the tool where it should be.
//!
//! The arm executes integer ticks, and one tick moves the tool by millimetres, so the
//! accuracy of a program is decided by which tick vector each keyframe gets. This module
//! searches a declared box of tick vectors exactly (every member is accounted for, by
//! evaluation or by a proved lower bound):
//!
//! - [`position`]: closed-form positional IK of the first three joints for fixed wrist
//!   angles, the tip being a point fixed in the tool frame (the tool point, or a wire tip
//!   along x_T);
//! - [`search`]: the box around a continuous pose and the search over it;
//! - [`fk`]: FK of tick vectors from a table of every tick's (sin, cos).

pub mod fk;
pub mod position;
pub mod search;

pub use fk::TickFk;
pub use search::{
    DirectionTerm, TickBox, TickCandidate, TickObjective, TickSearch, TipLine, ToolAxis,
};
