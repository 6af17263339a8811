//! Pick and place (the paper's section 6): for each object, above it with the gripper
//! open; down and close; up; above the drop point; down and open — and up again. The
//! grasp and release are vertical (pitch φ0 = 0, within the task's pitch tolerance where
//! it gives one) and the wrist roll 0, so those poses come from the paper's closed-form IK
//! ([`arm::Arm::ik_pitch`]).
//!
//! Beyond the paper: descents and lifts are straight vertical lines within a tolerance
//! (keyframes are inserted until the joint-interpolated motion stays within it), starting
//! as high as the task's clearance height where that is reachable and as high as it is
//! reachable otherwise; the transfers between them are free in orientation, a straight
//! joint-space move where it is clear of collisions and the waypoints of a search in ticks
//! (RRT-Connect, then shortcutting) otherwise; the whole written program is checked for
//! collisions at tick resolution ([`collision::check_program`]); every keyframe's ticks
//! come from the best-tick quantisation; and the plan reports its cycle time, the servo
//! that sets the pace, the margin to every joint limit, the worst quantisation error and
//! the smallest clearance of every move and to every object.

mod order;
mod plan;
mod search;
mod summary;
mod task;
mod transfer;

pub use order::{Order, must_precede, orders};
pub use plan::{
    ApproachHeight, Limiter, Margin, MoveClearance, ObjectClearance, Plan, PlanError, PlanOptions,
    QuantisationError, SceneClearance, Summary, TransferPath, blocks, plan, plan_with,
};
pub use search::{Found, MAX_EXACT, MAX_OBJECTS, OrderSearch, PARTIAL_PLAN_BUDGET, shortest};
pub use summary::{MoveGroup, Verdict, WorstTarget, line_deviations};
pub use task::{
    DEFAULT_TARGET_TOLERANCE_M, GripperSpec, MAX_TARGET_TOLERANCE_M, Motion, Object, Task,
};
pub use transfer::MAX_SAMPLES;
