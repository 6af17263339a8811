//! Collisions of the Pioneer Arm: its solids from forward kinematics (the same ones the
//! animation draws), the distance between convex solids (GJK), the state of the blocks a
//! task moves, and the check of a whole servo program at tick resolution.
//!
//! ```
//! use collision::{Environment, Shape, World};
//! let arm = arm::Arm::nominal();
//! let env = Environment { mounting_plane: true, fixed: Vec::new() };
//! let world = World::new(&env, &[]);
//! // Straight up, nothing is near.
//! assert!(world.contact(&arm, &[0.0; 5], 0.02).is_none());
//! ```

mod check;
mod distance;
mod links;
mod shape;
mod world;

pub use check::{
    Contact, GRASP_DISTANCE_M, GRASP_MARGIN_M, MoveCheck, ProgramCheck, check_program,
};
pub use distance::{DISTANCE_TOLERANCE_M, distance, plane_clearance};
pub use links::{
    BASE_RADIUS_M, FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M, HAND_SECTION_M, Link,
    LinkSolid, PALM_SECTION_M, SHOULDER_OFFSET_WIDTH_M, UPPER_ARM_SECTION_M, WRIST_SECTION_M,
    arm_solids,
};
pub use shape::Shape;
pub use world::{
    Block, Body, COLLISION_DISTANCE_M, CONTACT_ALLOWANCE_M, Clearances, Environment, Fixed, Other,
    World,
};
