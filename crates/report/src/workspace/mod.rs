//! The workspace page of a map: the side views over the arm's plane (from the map's
//! cells), the top views and the gripper-down views at chosen heights (from the answers
//! of [`planning::workspace::reachable`]), programmable accuracy, and the page linking
//! them.

mod chain;
mod chain_limits;
mod page;
mod side;
mod top;

pub use chain::{
    ChainFiles, chain_charts, chain_headline, chain_page, chain_side_view, chain_top_view,
};
pub use chain_limits::{
    chain_limits_charts, chain_limits_headline, chain_limits_page, describe_sets,
};
pub use page::{Files, Workspace, charts, page};
pub use side::{R_LABEL, accuracy_view, azimuth_view, side_overlays, side_view, side_views};
pub use top::{DOWN_VALUE, REACHED_VALUE, UNREACHED_VALUE, gripper_down_view, height_mm, top_view};
