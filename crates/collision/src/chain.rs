//! A chain arm's solids: each link's box from its description ([`arm::chain::LinkBody`])
//! placed by the chain's forward kinematics, the one body model of a chain arm that the
//! animation draws and the checks use.

use arm::chain::{BodyPlace, CHAIN_JOINTS, ChainAngles, ChainArm};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use program::commanded_states;

use crate::check::{CheckedArm, GRASP_DISTANCE_M};
use crate::links::{Link, LinkSolid};
use crate::shape::Shape;
use crate::sweep::{SWEEP_RESOLUTION_M, Swept};
use crate::world::{Clearances, World};

/// The solids of `arm` at the angles `q` \[rad\] with the gripper's joint at `jaw` \[rad\],
/// in the order of [`ChainArm::bodies`]: the base link's box is [`Link::Base`] (it stands
/// on the desk), the others [`Link::Body`], gripping where they are the gripper's (the
/// moving jaw's link, and the link the gripper joint hangs from).
///
/// ```
/// let text = include_str!("../../../programs/arms/so101.toml");
/// let arm = arm::chain::ChainArm::from_toml_str(text, "so101.toml").unwrap();
/// let solids = collision::chain_solids(&arm, &arm.home_angles(), 0.0);
/// assert_eq!(solids.len(), arm.bodies().len());
/// ```
pub fn chain_solids(arm: &ChainArm, q: &ChainAngles, jaw: f64) -> Vec<LinkSolid> {
    let gripper_parent = arm.gripper.as_ref().map(|g| g.parent.as_str());
    arm.body_boxes(q, jaw)
        .into_iter()
        .zip(arm.bodies())
        .enumerate()
        .map(|(i, ((r, centre), b))| LinkSolid {
            link: match arm.body_place(i) {
                Some(BodyPlace::Base) => Link::Base,
                place => Link::Body {
                    index: i as u16,
                    grips: place == Some(BodyPlace::Jaw) || Some(b.link.as_str()) == gripper_parent,
                },
            },
            shape: Shape::Box {
                centre,
                rotation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    r,
                )),
                half_extents: b.half_extents(),
            },
        })
        .collect()
}

/// The tool frame of `arm` at fractional ticks.
fn tool_frame(arm: &ChainArm, t: &[f64; 6]) -> Isometry3<f64> {
    let q: ChainAngles = std::array::from_fn(|i| arm.joints[i].servo.angle(t[i]));
    let (r, p) = arm.tool_pose(&q);
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

/// Per servo (the five joints, then the gripper), a bound on how far any point of the
/// moving bodies (the arm's boxes, the tool point and a carried block of edge up to
/// `carried_m`) can be from that servo's axis \[m\], over every configuration: the
/// offsets of the chain after it, added up, and the farthest corner of each box from its
/// link's origin.
pub fn chain_levers(arm: &ChainArm, carried_m: f64) -> [f64; 6] {
    let offset = |k: usize| Vector3::from(arm.joints[k].xyz).norm();
    // How far link k's origin can be from joint i's origin (k ≥ i): the offsets between.
    let between = |i: usize, k: usize| ((i + 1)..=k).map(offset).sum::<f64>();
    let last = CHAIN_JOINTS - 1;
    let tool = Vector3::from(arm.tool.xyz).norm();
    let carried = tool + GRASP_DISTANCE_M + carried_m * 3f64.sqrt() / 2.0;
    let corner = |b: &arm::chain::LinkBody| Vector3::from(b.xyz).norm() + b.half_extents().norm();
    let mut levers = [0.0; 6];
    for (i, lever) in levers.iter_mut().enumerate().take(CHAIN_JOINTS) {
        let mut far = between(i, last) + tool.max(carried);
        for (n, b) in arm.bodies().iter().enumerate() {
            let d = match arm.body_place(n) {
                Some(BodyPlace::Joint(k)) if k >= i => between(i, k) + corner(b),
                Some(BodyPlace::Tool) => between(i, last) + tool + corner(b),
                Some(BodyPlace::Jaw) => {
                    let g = arm.gripper.as_ref();
                    let parent = g
                        .and_then(|g| arm.joints.iter().position(|j| j.child == g.parent))
                        .unwrap_or(last);
                    let to_jaw = g.map_or(0.0, |g| Vector3::from(g.xyz).norm());
                    if parent >= i {
                        between(i, parent) + to_jaw + corner(b)
                    } else {
                        0.0
                    }
                }
                _ => 0.0,
            };
            far = far.max(d);
        }
        *lever = far;
    }
    // The gripper's joint moves the jaw's box only.
    levers[CHAIN_JOINTS] = arm
        .bodies()
        .iter()
        .enumerate()
        .filter(|&(n, _)| arm.body_place(n) == Some(BodyPlace::Jaw))
        .map(|(_, b)| corner(b))
        .fold(0.0, f64::max);
    levers
}

/// The most configurations one move's boxes may split into (a budget: beyond it, the
/// bound of the boxes left stands as it is).
const MAX_BOXES: usize = 20_000;

/// Sweeps the commanded motion of a chain arm from `a` to `b` through `world`: every
/// commanded state exactly, and between two consecutive states (each servo one tick at
/// most apart) every configuration in the box they span, bounded from below. A box's
/// slack is Σ half its width in each servo × that servo's lever arm ([`chain_levers`]):
/// no point of the moving bodies is farther than that from where it is at the box's
/// centre. A box whose bound is below what a rule needs is split in two across the servo
/// that contributes most, until its slack is under [`SWEEP_RESOLUTION_M`].
pub fn chain_sweep(arm: &ChainArm, world: &World<'_>, a: &[u16; 6], b: &[u16; 6]) -> Swept {
    let carried = world.held.map_or(0.0, |(h, _)| world.blocks[h].size_m);
    let levers = chain_levers(arm, carried);
    let rad: [f64; 6] = std::array::from_fn(|i| {
        if i < CHAIN_JOINTS {
            arm.joints[i].servo.rad_per_tick()
        } else {
            arm.gripper.as_ref().map_or(0.0, |g| g.servo.rad_per_tick())
        }
    });
    let measure = |t: &[f64; 6], slack: f64, out: &mut Clearances| {
        let q: ChainAngles = std::array::from_fn(|i| arm.joints[i].servo.angle(t[i]));
        let solids = chain_solids(arm, &q, arm.jaw_angle(t[5]));
        world.measure_solids(&solids, &tool_frame(arm, t), slack, out);
    };
    let states = commanded_states(a, b);
    let mut at_states = Clearances::new(world, f64::INFINITY);
    for s in &states {
        measure(&s.map(f64::from), 0.0, &mut at_states);
    }
    let mut bound = at_states.clone();
    let mut measured = states.len();
    let mut budget = MAX_BOXES;
    for w in states.windows(2) {
        let (lo, hi) = (w[0].map(f64::from), w[1].map(f64::from));
        let mut stack = vec![(lo, hi)];
        while let Some((lo, hi)) = stack.pop() {
            let centre: [f64; 6] = std::array::from_fn(|i| (lo[i] + hi[i]) / 2.0);
            let parts: [f64; 6] =
                std::array::from_fn(|i| (hi[i] - lo[i]).abs() / 2.0 * rad[i] * levers[i]);
            let slack: f64 = parts.iter().sum();
            let mut trial = Clearances::new(world, f64::INFINITY);
            measure(&centre, slack, &mut trial);
            measured += 1;
            let broken = trial.violation.is_some();
            if broken && slack > SWEEP_RESOLUTION_M && budget > 0 {
                budget -= 1;
                let k = (0..6)
                    .max_by(|&x, &y| parts[x].total_cmp(&parts[y]))
                    .unwrap_or(0);
                let mid = centre[k];
                let (mut hi1, mut lo2) = (hi, lo);
                hi1[k] = mid;
                lo2[k] = mid;
                stack.push((lo, hi1));
                stack.push((lo2, hi));
                continue;
            }
            merge(&mut bound, &trial, &centre);
        }
    }
    Swept {
        at_states,
        bound,
        measured,
    }
}

/// Lowers `into` by what `from` (the measurement of the box centred at `centre`) found.
fn merge(into: &mut Clearances, from: &Clearances, centre: &[f64; 6]) {
    let first = into.violation.is_none();
    into.merge(from);
    if first && let Some(v) = into.violation.as_mut() {
        v.ticks = Some(*centre);
    }
}

impl CheckedArm for ChainArm {
    type Tick = u16;

    fn tool_at(&self, t: &[u16; 6]) -> Isometry3<f64> {
        tool_frame(self, &t.map(f64::from))
    }

    fn gap_at(&self, tick: u16) -> f64 {
        self.jaw_gap_m(self.jaw_angle(f64::from(tick)))
    }

    fn sweep_move(&self, world: &World<'_>, a: &[u16; 6], b: &[u16; 6]) -> Swept {
        chain_sweep(self, world, a, b)
    }

    fn body_names(&self) -> Vec<String> {
        self.bodies().iter().map(|b| b.link.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane_clearance;

    fn so101() -> ChainArm {
        let text = include_str!("../../../programs/arms/so101.toml");
        ChainArm::from_toml_str(text, "so101.toml").expect("the shipped description")
    }

    /// Each solid is its body's box: the shape's support along ±z gives the lowest and
    /// highest corners the arm computes, and the desk clearance of the solids is the
    /// arm's lowest point where a body is lowest.
    #[test]
    fn the_solids_are_the_descriptions_boxes_where_fk_puts_them() {
        let arm = so101();
        let mut q = arm.home_angles();
        for step in 0..40 {
            let s = f64::from(step) / 40.0;
            q[1] = -1.2 + 2.4 * s;
            q[2] = 1.4 - 2.0 * s;
            q[3] = -1.0 + 2.0 * s;
            q[4] = 3.0 * s;
            let jaw = s;
            let solids = chain_solids(&arm, &q, jaw);
            let boxes = arm.body_boxes(&q, jaw);
            for (i, (solid, (r, c))) in solids.iter().zip(&boxes).enumerate() {
                let b = &arm.bodies()[i];
                let lowest = c.z
                    - (0..3)
                        .map(|k| r[(2, k)].abs() * b.half_extents()[k])
                        .sum::<f64>();
                let support = solid.shape.support(&-nalgebra::Vector3::z());
                assert!((support.z - lowest).abs() < 1e-12);
                assert!((solid.shape.centre() - c).norm() < 1e-15);
            }
            let (z, part) = arm.lowest_point(&q, jaw);
            if let arm::chain::LowestPart::Body(i) = part {
                let clear = plane_clearance(&solids[i].shape);
                assert!((clear - z).abs() < 1e-9, "{clear} vs {z}");
            }
        }
    }
}
