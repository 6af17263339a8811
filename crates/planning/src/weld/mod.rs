//! Welding (the paper's section 7): at each seam point the wire tip lies on the seam with
//! the wire along S0; the gripper direction is free around S0 (angle θ), and only the θ
//! at which the computed upper-arm length l*_ČL1(θ) equals the real l_ČL1 are solutions.
//!
//! - [`job`]: the weld job file; [`seam`]: the seam's geometry.
//! - [`sweep`] (stage 1): the paper's own method, the discrete sweep of θ with
//!   interpolation, and an independent bracketing root finder to judge it.
//! - [`fit`] (stage 2): sequential convex programming over all points, with Clarabel.
//! - [`branch`] (stage 3): the branch choice along the seam by dynamic programming.
//! - [`figures`]: the data behind the weld charts (Fig. 11, the strip, the wire tip, the
//!   errors along the seam).
//! - [`solve`]: the three stages over a list of points; [`plan`]: densification, the
//!   program and its summary; [`lattice`]: the model of the commanded path and the
//!   search for the best chain of one-tick steps; [`path`]: a pass's seam, approach and
//!   retreat as such chains; [`verdict`]: the program measured as the arm executes it;
//!   [`notes`]: what a plan does otherwise than its job asks, in words.

pub mod branch;
pub mod figures;
pub mod fit;
pub mod job;
pub mod lattice;
pub mod notes;
pub mod path;
pub mod plan;
pub mod pose;
pub mod seam;
pub mod solve;
mod sweep;
pub mod verdict;

pub use job::{TorchSpec, WeldJob, is_weld_job};
pub use seam::Seam;
pub use sweep::{
    BRANCHES, NEAR_PLANAR, Root, SweepBranch, closest_sample, l_star_curve, refine_root, sweep,
    sweep_and_closest, sweep_near_planar,
};
