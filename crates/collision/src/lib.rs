//! Collisions of the Pioneer Arm: its solids from forward kinematics (the same ones the
//! animation draws; a chain arm's are its links' boxes, [`chain_solids`]), the distance between convex solids (GJK), the state of the blocks a
//! task moves and the rules each pair keeps (a clearance margin, or no contact), the
//! bounded sweep of the commanded motion between keyframes, and the check of a whole servo
//! program.
//!
//! ```
//! use collision::{Environment, Shape, World};
//! let arm = arm::Arm::nominal();
//! let env = Environment { mounting_plane: true, fixed: Vec::new() };
//! let world = World::new(&env, &[]);
//! // Straight up, nothing is near.
//! assert!(world.violation(&arm, &[0.0; 5], 0.02).is_none());
//! ```

mod chain;
mod check;
mod distance;
mod links;
mod shape;
mod sweep;
mod world;

pub use chain::{chain_levers, chain_solids, chain_sweep};
pub use check::{
    CheckedArm, Checker, Contact, GRASP_DISTANCE_M, GRASP_MARGIN_M, MoveCheck, ProgramCheck,
    SUPPORT_TOLERANCE_M, check_program,
};
pub use distance::{DISTANCE_TOLERANCE_M, distance, plane_clearance};
pub use links::{
    BASE_RADIUS_M, FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M, HAND_SECTION_M, Link,
    LinkSolid, PALM_SECTION_M, SHOULDER_OFFSET_WIDTH_M, UPPER_ARM_SECTION_M, WRIST_SECTION_M,
    arm_solids,
};
pub use shape::Shape;
pub use sweep::{
    BoxProof, SWEEP_RESOLUTION_M, Swept, box_violation, lever_arms, sweep, sweep_violation,
};
pub use world::{
    Block, Body, COLLISION_DISTANCE_M, CONTACT_ALLOWANCE_M, Clearances, DEFAULT_CLEARANCE_M,
    Environment, Fixed, MAX_CLEARANCE_M, Other, Rule, Violation, World, blocks_overlap,
    describe_pair,
};
