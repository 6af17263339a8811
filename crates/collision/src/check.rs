//! The collision check of a whole servo program, independent of any planner: it knows the
//! program, the blocks' start, the surroundings and the clearance margin, and infers what
//! the gripper holds from the program itself.
//!
//! Every move between two keyframes is swept ([`crate::sweep`]): its commanded states are
//! measured exactly, and the motion between them is bounded from below. The distances it
//! reports are those at the commanded states; the margin's verdict also rests on the
//! bound between them ([`MoveCheck::margin_bound_m`]).
//!
//! A block is picked up when, with the arm still (servos 1–5 unchanged), the gripper
//! closes from wider to at most the block's size plus [`GRASP_MARGIN_M`] while the tool
//! point is within [`GRASP_DISTANCE_M`] of the block's centre; from then on it moves with
//! the tool frame, and it stays where the gripper opens again. The rules of
//! [`crate::World`] then follow from the program:
//! - the block is *handled* (the arm may come as close as touching it) on its descent (the
//!   moves just before the grasp in which the gripper does not move and the tool point
//!   stays within [`GRASP_DISTANCE_M`] of the block's vertical axis), the grasp, and the
//!   lift after its release (the same, just after);
//! - while it is carried, it may press into what it stood on (a block, a scene box or the
//!   plane whose top is within [`SUPPORT_TOLERANCE_M`] of its bottom) on the lift after the
//!   grasp, and into what it is set on on the descent before the release and the release.

use std::ops::Range;

use arm::{Arm, Ticks};
use nalgebra::{Isometry3, Vector3};
use program::Program;

use crate::sweep::sweep;
use crate::world::{Block, Clearances, Environment, Other, World};

/// How much wider than a block the finger gap may be for a grasp \[m\].
pub const GRASP_MARGIN_M: f64 = 0.002;
/// How far the tool point may be from a block's centre for a grasp \[m\].
pub const GRASP_DISTANCE_M: f64 = 0.01;
/// How far below or above a block's bottom the top of what it stands on may be \[m\]: the
/// contact allowance and a millimetre for the quantisation of the ticks that set it down.
pub const SUPPORT_TOLERANCE_M: f64 = crate::world::CONTACT_ALLOWANCE_M + 0.001;

/// The clearances of one move (the segment ending at a keyframe).
#[derive(Debug, Clone, PartialEq)]
pub struct MoveCheck {
    /// The index of the keyframe that ends the move.
    pub keyframe: usize,
    /// Its label.
    pub label: String,
    /// Configurations measured (the commanded states, and the centres of the boxes between
    /// them and of their parts).
    pub samples: usize,
    /// The smallest distance to each block at the commanded states \[m\] (in task order;
    /// `None` while it is carried).
    pub block_clearance_m: Vec<Option<f64>>,
    /// The smallest distance to each scene box at the commanded states \[m\], in the
    /// scene's order.
    pub fixed_clearance_m: Vec<f64>,
    /// The smallest distance to anything at the commanded states \[m\].
    pub clearance_m: f64,
    /// The names of the nearest moving body and obstacle.
    pub nearest: (String, String),
    /// The smallest distance at the commanded states over the pairs the clearance margin
    /// applies to (scene boxes, blocks other than the one handled and what the carried
    /// block rests on) \[m\]; infinite where there are none.
    pub margin_clearance_m: f64,
    /// The names of that pair: moving body and obstacle.
    pub margin_nearest: (String, String),
    /// A lower bound on the same over the whole move, the motion between the commanded
    /// states included \[m\]: at least the margin when the move keeps it.
    pub margin_bound_m: f64,
}

/// A pair found closer than its rule allows: a contact, or a clearance inside the margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// The index of the keyframe that ends the move.
    pub keyframe: usize,
    /// Its label.
    pub label: String,
    /// The moving body.
    pub body: String,
    /// What it strikes or comes too close to.
    pub other: String,
    /// How close it comes \[m\] (a lower bound over the move).
    pub distance_m: f64,
    /// How close it may come \[m\]: the clearance margin, or touching.
    pub required_m: f64,
    /// Where \[fractional ticks of servos 1–6\]: a commanded state, or between two.
    pub ticks: [f64; 6],
    /// The whole finding in words.
    pub description: String,
}

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgramCheck {
    /// Every move, in order.
    pub moves: Vec<MoveCheck>,
    /// The first contact of each move that has one.
    pub contacts: Vec<Contact>,
    /// Every grasp: (block index, keyframe index where the gripper closed on it).
    pub grasps: Vec<(usize, usize)>,
    /// Where each block ends \[m\], base frame.
    pub final_poses: Vec<Isometry3<f64>>,
    /// Configurations measured in all.
    pub samples: usize,
    /// The clearance margin checked \[m\].
    pub margin_m: f64,
}

impl ProgramCheck {
    /// The smallest distance from the arm (and carried block) to each block over the whole
    /// program \[m\], and the label of the move where it is smallest.
    pub fn block_clearances(&self) -> Vec<Option<(f64, String)>> {
        let n = self.moves.first().map_or(0, |m| m.block_clearance_m.len());
        (0..n)
            .map(|i| {
                self.moves
                    .iter()
                    .filter_map(|m| m.block_clearance_m[i].map(|d| (d, &m.label)))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(d, l)| (d, l.clone()))
            })
            .collect()
    }

    /// The smallest distance to each scene box over the program \[m\], and the label of
    /// the move where it is smallest.
    pub fn fixed_clearances(&self) -> Vec<(f64, String)> {
        let n = self.moves.first().map_or(0, |m| m.fixed_clearance_m.len());
        (0..n)
            .map(|i| {
                self.moves
                    .iter()
                    .map(|m| (m.fixed_clearance_m[i], &m.label))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or((f64::INFINITY, String::new()), |(d, l)| (d, l.clone()))
            })
            .collect()
    }

    /// The smallest distance at the commanded states over the pairs the margin applies to,
    /// over the program \[m\].
    pub fn margin_clearance_m(&self) -> f64 {
        self.moves
            .iter()
            .map(|m| m.margin_clearance_m)
            .fold(f64::INFINITY, f64::min)
    }

    /// The lower bound over the whole program, between the commanded states too \[m\].
    pub fn margin_bound_m(&self) -> f64 {
        self.moves
            .iter()
            .map(|m| m.margin_bound_m)
            .fold(f64::INFINITY, f64::min)
    }
}

/// What the gripper does on one move, inferred from the program.
#[derive(Debug, Clone, Default)]
struct Roles {
    /// The fingers grip or let go of this block (only the gripper moves).
    gripping: Option<usize>,
    /// It is picked up at the move's end.
    grasped: Option<usize>,
    /// The block handled (see the module documentation).
    handled: Option<usize>,
    /// What the carried block may press into.
    supports: Vec<Other>,
}

/// The tool point of keyframe `i`'s ticks.
fn tool_point(arm: &Arm, t: &Ticks) -> Vector3<f64> {
    arm.tool_pose_from_ticks(&[t[0], t[1], t[2], t[3], t[4]])
        .translation
        .vector
}

/// The moves next to keyframe `at` (before it when `before`, after it otherwise) in which
/// the gripper does not move and the tool point stays within [`GRASP_DISTANCE_M`] of the
/// vertical through `centre`: a descent to it or a lift from it.
fn column(
    arm: &Arm,
    program: &Program,
    at: usize,
    centre: &Vector3<f64>,
    before: bool,
) -> Range<usize> {
    let k = &program.keyframes;
    let near = |i: usize| {
        let p = tool_point(arm, &k[i].ticks);
        (p.x - centre.x).hypot(p.y - centre.y) <= GRASP_DISTANCE_M
    };
    // Move i runs from keyframe i − 1 to keyframe i.
    let fits = |i: usize| k[i - 1].ticks[5] == k[i].ticks[5] && near(i - 1) && near(i);
    if before {
        let mut first = at;
        while first > 1 && fits(first - 1) {
            first -= 1;
        }
        first..at
    } else {
        let mut end = at + 1;
        while end < k.len() && fits(end) {
            end += 1;
        }
        at + 1..end
    }
}

/// The grasps and releases of `program` and the rules they give each move (index i for the
/// move ending at keyframe i; index 0 unused).
fn roles(arm: &Arm, program: &Program, world: &mut World<'_>) -> Vec<Roles> {
    let k = &program.keyframes;
    let mut roles = vec![Roles::default(); k.len()];
    for i in 1..k.len() {
        let (a, b) = (k[i - 1].ticks, k[i].ticks);
        if a[..5] != b[..5] {
            continue;
        }
        let (gap_a, gap_b) = (
            arm.gripper.gap(f64::from(a[5])),
            arm.gripper.gap(f64::from(b[5])),
        );
        let tool = arm.tool_pose_from_ticks(&[b[0], b[1], b[2], b[3], b[4]]);
        match world.held {
            Some((h, tool_t_block)) => {
                let w = world.blocks[h].size_m + GRASP_MARGIN_M;
                if gap_a <= w && gap_b > w {
                    // A release: the block stays at the tool's pose.
                    let pose = tool * tool_t_block;
                    world.release(&tool);
                    let on = world.supports_of(h, &pose, SUPPORT_TOLERANCE_M);
                    let centre = pose.translation.vector;
                    roles[i].gripping = Some(h);
                    roles[i].supports = on.clone();
                    for m in column(arm, program, i, &centre, true) {
                        roles[m].supports = on.clone();
                    }
                    for m in column(arm, program, i, &centre, false) {
                        roles[m].handled = Some(h);
                    }
                }
            }
            None => {
                if let Some(j) = world.block_at(&tool, GRASP_DISTANCE_M) {
                    let w = world.blocks[j].size_m + GRASP_MARGIN_M;
                    if gap_a > w && gap_b <= w {
                        let pose = world.poses[j];
                        let on = world.supports_of(j, &pose, SUPPORT_TOLERANCE_M);
                        let centre = pose.translation.vector;
                        world.grasp(j, &tool);
                        roles[i].gripping = Some(j);
                        roles[i].grasped = Some(j);
                        roles[i].handled = Some(j);
                        for m in column(arm, program, i, &centre, true) {
                            roles[m].handled = Some(j);
                        }
                        for m in column(arm, program, i, &centre, false) {
                            roles[m].supports = on.clone();
                        }
                    }
                }
            }
        }
    }
    roles
}

/// Checks `program` on `arm` among `blocks` (at their start) and `env`, keeping
/// `margin_m` from scene boxes and other blocks: every commanded state and the motion
/// between them (see the module documentation).
pub fn check_program(
    arm: &Arm,
    program: &Program,
    env: &Environment,
    blocks: &[Block],
    margin_m: f64,
) -> ProgramCheck {
    let roles = roles(arm, program, &mut World::new(env, blocks));
    let mut world = World::new(env, blocks).with_margin(margin_m);
    let mut moves = Vec::new();
    let mut contacts = Vec::new();
    let mut grasps = Vec::new();
    let mut samples = 0;
    let k = &program.keyframes;
    let nb = blocks.len();
    for i in 1..k.len() {
        let (a, b) = (k[i - 1].ticks, k[i].ticks);
        let tool = arm.tool_pose_from_ticks(&[b[0], b[1], b[2], b[3], b[4]]);
        let r = &roles[i];
        world.gripping = r.gripping;
        world.handled = r.handled;
        world.supports.clone_from(&r.supports);
        let swept = sweep(arm, &world, &a, &b);
        samples += swept.measured;
        let c: &Clearances = &swept.at_states;
        if let Some(v) = c.violation.or(swept.bound.violation) {
            contacts.push(Contact {
                keyframe: i,
                label: k[i].label.clone(),
                body: world.body_name(v.body),
                other: world.other_name(world.other(v.other)),
                distance_m: v.distance_m,
                required_m: v.required_m,
                ticks: v.ticks.unwrap_or(a.map(f64::from)),
                description: world.describe(&v),
            });
        }
        let block_clearance_m = (0..nb)
            .map(|j| (world.held.is_none_or(|(h, _)| h != j)).then_some(c.distance_m[j]))
            .collect();
        let fixed_clearance_m = (0..env.fixed.len()).map(|f| c.distance_m[nb + f]).collect();
        let (mut best, mut nearest) = (f64::INFINITY, (String::new(), String::new()));
        for (kk, d) in c.distance_m.iter().enumerate() {
            if *d < best
                && let Some(body) = c.nearest[kk]
            {
                best = *d;
                nearest = (world.body_name(body), world.other_name(world.other(kk)));
            }
        }
        let margin_nearest = c.margin_nearest.map_or_else(
            || (String::new(), String::new()),
            |(body, kk)| (world.body_name(body), world.other_name(world.other(kk))),
        );
        moves.push(MoveCheck {
            keyframe: i,
            label: k[i].label.clone(),
            samples: swept.measured,
            block_clearance_m,
            fixed_clearance_m,
            clearance_m: best,
            nearest,
            margin_clearance_m: c.margin_distance_m,
            margin_nearest,
            margin_bound_m: swept.bound.margin_distance_m,
        });
        // The move's end changes what is carried.
        if let Some(j) = r.grasped {
            world.grasp(j, &tool);
            grasps.push((j, i));
        } else if r.gripping.is_some() {
            world.release(&tool);
        }
    }
    world.gripping = None;
    ProgramCheck {
        moves,
        contacts,
        grasps,
        final_poses: world.poses.clone(),
        samples,
        margin_m,
    }
}
