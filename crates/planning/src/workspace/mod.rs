//! Workspace analysis: where the tool point can go, with which approach directions, at
//! what pitch, how well conditioned and how finely quantised — computed in parallel and
//! deterministically.
//!
//! The map lies in the arm's plane, over (r, z): r the horizontal distance of the tool
//! point from the yaw axis, z its height. Joints 2–5 do not care about the azimuth, so
//! the map is computed once at azimuth 0 and swept over the base range: each solution
//! keeps its base angle, and a point at azimuth θ is reachable when some solution's base
//! angle plus θ lies inside the base limits. Per cell:
//! - the reachability index: the fraction of a near-uniform set of approach directions
//!   (a Fibonacci sphere) that the closed-form 5-D IK reaches inside the limits and clear
//!   of the obstacles, at azimuth 0 (Zacharias et al.'s capability maps, Reuleaux's index);
//! - the range of tool pitch φ0 available with the wrist roll at 0 (what pick and place
//!   can use);
//! - the best manipulability of the tool point, and the tool-point error of one tick on
//!   every joint at that configuration (the quantisation limit);
//! - the range of base angles its solutions use (for the sweep);
//! - the same index, pitch range, manipulability and tick error behind the yaw axis, at
//!   azimuth π ([`Cell::behind`]): the cell's solutions with the base turned by π, where
//!   the arm reaches back over its shoulder. A side view through the base's x–z plane
//!   draws these at −r, so a cell reached only with the base turned back is drawn on
//!   the side where the tool point is.
//!
//! The sample of directions can miss a cell at the edge of the reachable region that
//! some orientation reaches. After the sweep, every unreached cell next to a reached one
//! is settled by the position-only problem ([`reach_point`]: the base free, a grid over the
//! wrist angles and a least-squares polish); one that is reached takes its configuration's
//! base angle as its arc ([`Cell::settled_by_position`]), and its neighbours are tried in
//! turn. A point in space is decided by [`reachable`] (with any orientation, by
//! [`reach_point`] itself; with an approach or the gripper down, by the closed-form IK):
//! `reach --point`, the top views ([`reach_level`]) and the gripper-down views ask it;
//! where it says no, [`nearest_reachable`] finds a point it says yes to.
//!
//! A separate layer ([`programmable_accuracy`]) gives per cell the smallest tool-point
//! error integer ticks reach with the gripper pointing down within a pitch tolerance.
//!
//! Box obstacles break the yaw symmetry: then the sweep counts only configurations clear
//! of each box swept about the axis (an under-claim), and [`VoxelMap`] counts the exact
//! reachable volume voxel by voxel.

mod accuracy;
mod analysis;
mod answer;
mod azimuth;
mod change;
mod directions;
mod file;
mod half;
mod level;
pub(crate) mod map;
mod nearest;
mod obstacles;
mod point;
mod reachable;
mod scene;
mod voxel;

pub use accuracy::{
    AZIMUTHS, AccuracyLayer, AccuracySummary, best_tick_error, programmable_accuracy,
};
pub use analysis::Analysis;
pub use answer::ReachAnswer;
pub use azimuth::{AZIMUTH_SAMPLES, AzimuthReach, CANDIDATE_DIRECTIONS, azimuth};
pub use change::{PointChange, PointKind, job_changes, task_changes, weld_changes};
pub use directions::fibonacci_sphere;
pub use file::{MAGIC as MAP_MAGIC, MapFileError};
pub use half::Half;
pub use level::{Level, LevelReach, reach_level};
pub use map::{
    Behind, Cell, EVALUATIONS_PER_CELL, EVALUATIONS_PER_CELL_DIRECTION, EVALUATIONS_PER_PITCH_STEP,
    EVALUATIONS_PER_S, MAX_CELLS, MAX_DIRECTIONS, MAX_RESOLUTION_M, MIN_PITCH_STEP_RAD,
    MIN_RESOLUTION_M, Map, MapError, MapPoint, MapSpec, Summary, VIEW_S_PER_CELL, WORK_PER_BOX,
    WorkEstimate,
};
pub use nearest::{AZIMUTH_STEP_DEG, BISECTION_M, Nearest, nearest_reachable};
pub use obstacles::{BoxObstacle, Obstacles};
pub use point::{
    Base, Clearance, Effort, PointReach, TOLERANCE as REACH_TOLERANCE, reach_point,
    reach_point_with,
};
pub use reachable::{Orientation, Reacher, cylindrical, down_pitches, reachable};
pub use scene::{Scene, SceneError};
pub use voxel::{VOXEL_DIRECTIONS, VOXEL_RESOLUTION_M, VoxelMap};
