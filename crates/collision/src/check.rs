//! The collision check of a whole servo program, independent of any planner: it knows the
//! program, the blocks' start and the surroundings, and infers what the gripper holds from
//! the program itself.
//!
//! Every segment between two keyframes is sampled at the resolution the servos move: one
//! tick of the servo that moves most (n = max |Δticks| over the six servos, samples at
//! s = k/n of the joint-space line the servos follow). A block is picked up when, with the
//! arm still (servos 1–5 unchanged), the gripper closes from wider to at most the block's
//! size plus [`GRASP_MARGIN_M`] while the tool point is within [`GRASP_DISTANCE_M`] of the
//! block's centre; from then on it moves with the tool frame, and it stays where the
//! gripper opens again.

use arm::{Arm, JOINT_COUNT};
use nalgebra::Isometry3;
use program::Program;

use crate::links::arm_solids;
use crate::world::{Block, Clearances, Environment, World};

/// How much wider than a block the finger gap may be for a grasp \[m\].
pub const GRASP_MARGIN_M: f64 = 0.002;
/// How far the tool point may be from a block's centre for a grasp \[m\].
pub const GRASP_DISTANCE_M: f64 = 0.01;

/// The clearances of one move (the segment ending at a keyframe).
#[derive(Debug, Clone, PartialEq)]
pub struct MoveCheck {
    /// The index of the keyframe that ends the move.
    pub keyframe: usize,
    /// Its label.
    pub label: String,
    /// Configurations checked (one per tick of the servo that moves most).
    pub samples: usize,
    /// The smallest distance to each block \[m\] (in task order; `None` while it is carried).
    pub block_clearance_m: Vec<Option<f64>>,
    /// The smallest distance to anything \[m\], and what it was: (body, other) names.
    pub clearance_m: f64,
    /// The names of the nearest moving body and obstacle.
    pub nearest: (String, String),
}

/// A contact found by the check.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// The index of the keyframe that ends the move.
    pub keyframe: usize,
    /// Its label.
    pub label: String,
    /// The servo positions where it happens \[fractional ticks of servos 1–6\].
    pub ticks: [f64; 6],
    /// The moving body.
    pub body: String,
    /// What it strikes.
    pub other: String,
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
    /// Configurations checked in all.
    pub samples: usize,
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
}

/// Checks `program` on `arm` among `blocks` (at their start) and `env`: every configuration
/// the servos pass through at one-tick resolution.
pub fn check_program(
    arm: &Arm,
    program: &Program,
    env: &Environment,
    blocks: &[Block],
) -> ProgramCheck {
    let mut world = World::new(env, blocks);
    let mut moves = Vec::new();
    let mut contacts = Vec::new();
    let mut grasps = Vec::new();
    let mut samples = 0;
    let k = &program.keyframes;
    let angles = |t: &[f64; 6]| {
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| arm.joints[i].angle(t[i]));
        (q, arm.gripper.gap(t[5]))
    };
    for i in 1..k.len() {
        let (a, b) = (k[i - 1].ticks.map(f64::from), k[i].ticks.map(f64::from));
        let arm_still = k[i - 1].ticks[..5] == k[i].ticks[..5];
        let (gap_a, gap_b) = (arm.gripper.gap(a[5]), arm.gripper.gap(b[5]));
        let tool = arm.tool_pose_from_ticks(&[
            k[i].ticks[0],
            k[i].ticks[1],
            k[i].ticks[2],
            k[i].ticks[3],
            k[i].ticks[4],
        ]);
        // Gripping: the fingers may touch the block they close on or open from.
        let mut grasped = None;
        world.gripping = None;
        if arm_still {
            match world.held {
                Some((h, _)) => {
                    let w = blocks[h].size_m + GRASP_MARGIN_M;
                    if gap_a <= w && gap_b > w {
                        world.gripping = Some(h);
                    }
                }
                None => {
                    if let Some(j) = world.block_at(&tool, GRASP_DISTANCE_M) {
                        let w = blocks[j].size_m + GRASP_MARGIN_M;
                        if gap_a > w && gap_b <= w {
                            world.gripping = Some(j);
                            grasped = Some(j);
                        }
                    }
                }
            }
        }
        let n = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (y - x).abs().ceil() as usize)
            .max()
            .unwrap_or(0)
            .max(1);
        let mut c = Clearances::new(&world, f64::INFINITY);
        let mut contact = None;
        // Sample 0 is the previous move's end; the first move checks it too.
        let first = if i == 1 { 0 } else { 1 };
        for s in first..=n {
            let f = s as f64 / n as f64;
            let t: [f64; 6] = std::array::from_fn(|j| a[j] + (b[j] - a[j]) * f);
            let (q, gap) = angles(&t);
            let (solids, tool_s) = arm_solids(arm, &q, gap);
            world.measure_solids(&solids, &tool_s, &mut c);
            samples += 1;
            if contact.is_none()
                && let Some((body, kk)) = c.collision()
            {
                contact = Some(Contact {
                    keyframe: i,
                    label: k[i].label.clone(),
                    ticks: t,
                    body: world.body_name(body),
                    other: world.other_name(world.other(kk)),
                });
            }
        }
        let nb = blocks.len();
        let block_clearance_m = (0..nb)
            .map(|j| (world.held.is_none_or(|(h, _)| h != j)).then_some(c.distance_m[j]))
            .collect();
        let (mut best, mut nearest) = (f64::INFINITY, (String::new(), String::new()));
        for (kk, d) in c.distance_m.iter().enumerate() {
            if *d < best
                && let Some(body) = c.nearest[kk]
            {
                best = *d;
                nearest = (world.body_name(body), world.other_name(world.other(kk)));
            }
        }
        moves.push(MoveCheck {
            keyframe: i,
            label: k[i].label.clone(),
            samples: n + 1 - first,
            block_clearance_m,
            clearance_m: best,
            nearest,
        });
        contacts.extend(contact);
        // The move's end changes what is carried.
        if let Some(j) = grasped {
            world.grasp(j, &tool);
            grasps.push((j, i));
        } else if world.gripping.is_some() {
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
    }
}
