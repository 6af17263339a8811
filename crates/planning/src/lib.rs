//! Task planners for the Pioneer Arm and their timing.
//!
//! - [`pick_place`]: the paper's section 6 — move objects with the gripper vertical and
//!   the wrist roll at 0, in five steps per object, with straight vertical descents and
//!   lifts from per-object approach heights and collision-free transfers between them.
//! - [`timing`]: how long a move takes at a fraction of each servo's maximum speed.
//! - [`limits`]: joint-limit tuning — what-ifs, every limit's curve in one pass.
//! - [`workspace`]: reachability and orientation maps over the arm's plane, in parallel.
//! - [`weld`]: the paper's section 7, the gripper-direction sweep and its roots.
//! - [`path`]: checks of the joint-interpolated motion between keyframes against the
//!   straight lines and heights a task asks for.

pub mod chain_limits;
pub mod chain_pick_place;
pub mod chain_reach;
pub mod chain_weld;
pub mod chain_workspace;
pub mod limits;
pub mod path;
pub mod pick_place;
pub mod timing;
pub mod weld;
pub mod workspace;
