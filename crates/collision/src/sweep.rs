//! The motion between commanded states, bounded.
//!
//! Between two keyframes the servos are commanded through the states of
//! [`program::commanded_states`]: no servo changes by more than one tick from one to the
//! next, and between two consecutive states each servo moves from its old command to its
//! new one, so the arm is inside the box of configurations the two span. A box is checked
//! at its centre c with a slack: a rotation δθ of joint i moves a point at distance ρ from
//! the joint's axis by at most |δθ|·ρ, so over the box no point of the moving bodies is
//! farther from where it is at c than
//!
//! slack = Σᵢ wᵢ·Rᵢ + w_gap / 2,
//!
//! with wᵢ the box's half-width in joint i \[rad\], Rᵢ the joint's lever arm (the farthest any
//! point of the solids beyond it, the carried block included, can be from its pivot: the
//! chain of link lengths from the pivot to the gripper base, which no configuration
//! changes, plus the farthest the palm, a finger, the carried block or a link's
//! cross-section reaches beyond it; [`lever_arms`]) and w_gap the half-width of the finger
//! gap (each finger moves half of it). A distance measured at c less the slack bounds the
//! distance over the whole box from below. Where that does not show a box to keep its
//! rules (the clearance margin, or no contact), it is split in two across the joint that
//! adds most to its slack, and so on until it is shown to keep them, a configuration in it
//! is found to break one, or the slack is down to [`SWEEP_RESOLUTION_M`] (a branch and
//! bound over the commanded motion). The commanded states themselves are measured exactly.

use arm::{Arm, JOINT_COUNT, JointAngles, SERVO_COUNT, Ticks};
use nalgebra::{Isometry3, Vector3};

use crate::links::Link;
use crate::links::{
    FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M, HAND_SECTION_M, PALM_SECTION_M,
    SHOULDER_OFFSET_WIDTH_M, UPPER_ARM_SECTION_M, WRIST_SECTION_M, arm_solids,
};
use crate::world::{Body, COLLISION_DISTANCE_M, Clearances, Violation, World};

/// Boxes whose slack is this small are not split again \[m\]: a pair whose bound is then
/// still below what its rule needs is a violation, even if no configuration was found to
/// break the rule.
pub const SWEEP_RESOLUTION_M: f64 = 1e-4;
/// The deepest a box is split (far more than the resolution needs: a guard).
const MAX_SPLITS: u32 = 64;

/// Half the diagonal of a cross-section.
fn half_diagonal(s: (f64, f64)) -> f64 {
    s.0.hypot(s.1) / 2.0
}

/// How far each arm segment's solid reaches from its axis: the shoulder offset, the
/// upper arm, the forearm, the wrist and the hand \[m\].
fn sections() -> [f64; JOINT_COUNT] {
    [
        SHOULDER_OFFSET_WIDTH_M * std::f64::consts::SQRT_2 / 2.0,
        half_diagonal(UPPER_ARM_SECTION_M),
        half_diagonal(FOREARM_SECTION_M),
        half_diagonal(WRIST_SECTION_M),
        half_diagonal(HAND_SECTION_M),
    ]
}

/// The chain's lengths in a configuration (the same in all): the segments from the yaw
/// axis to the gripper base, and how far the palm, a finger (at its widest) and the
/// carried block reach beyond the gripper base \[m\].
struct Chain {
    seg: [f64; JOINT_COUNT],
    palm: f64,
    finger: f64,
    block: f64,
}

impl Chain {
    fn of(arm: &Arm, q: &JointAngles, carried: Option<(f64, &Isometry3<f64>)>) -> Chain {
        let f = arm.frames(q);
        let p = |iso: &Isometry3<f64>| iso.translation.vector;
        let (s, e, w, wp, t) = (
            p(&f.base_t_shoulder),
            p(&f.base_t_elbow),
            p(&f.base_t_wrist_roll),
            p(&f.base_t_wrist_pitch),
            p(&f.base_t_tool),
        );
        let z_t = f.base_t_tool.rotation * Vector3::z();
        let g = wp + z_t * arm.geometry.l_cl4;
        // The yaw axis is the base frame's z axis: its point at the shoulder's height.
        let yaw = Vector3::new(0.0, 0.0, s.z);
        let widest = arm.gripper.gap_open_m.max(arm.gripper.gap_closed_m);
        Chain {
            seg: [
                (s - yaw).norm(),
                (e - s).norm(),
                (w - e).norm(),
                (wp - w).norm(),
                (g - wp).norm(),
            ],
            palm: Vector3::new(
                PALM_SECTION_M.0 / 2.0,
                widest / 2.0 + FINGER_THICKNESS_M,
                PALM_SECTION_M.1 / 2.0,
            )
            .norm(),
            finger: (t - g).norm()
                + (widest + FINGER_THICKNESS_M) / 2.0
                + half_diagonal((FINGER_WIDTH_M, FINGER_THICKNESS_M)),
            block: carried.map_or(0.0, |(size, tool_t_block)| {
                let centre = (f.base_t_tool * tool_t_block).translation.vector;
                (centre - g).norm() + size * 3f64.sqrt() / 2.0
            }),
        }
    }
}

/// The lever arm of each joint \[m\]: the farthest any point of the solids beyond it (and of
/// the carried block, `carried`: its edge and its pose in the tool frame) can be from the
/// joint's pivot, in any configuration. `q` is any configuration: the chain's lengths are
/// the same in all.
pub fn lever_arms(
    arm: &Arm,
    q: &JointAngles,
    carried: Option<(f64, &Isometry3<f64>)>,
) -> [f64; JOINT_COUNT] {
    let c = Chain::of(arm, q, carried);
    let beyond = [c.palm, c.finger, c.block]
        .into_iter()
        .chain(sections())
        .fold(0.0, f64::max);
    let seg = c.seg;
    std::array::from_fn(|i| seg[i..].iter().sum::<f64>() + beyond)
}

/// Per solid of [`arm_solids`] (in its order) and per joint, the lever arm \[m\]: the
/// farthest any point of that solid can be from the joint's pivot, 0 for a joint that does
/// not move it (the base turret is a solid of revolution about the yaw axis: none moves
/// it); and the same for the carried block. Each is at most [`lever_arms`]'s.
struct SolidLevers {
    solids: [[f64; JOINT_COUNT]; 9],
    carried: [f64; JOINT_COUNT],
}

fn solid_levers(
    arm: &Arm,
    q: &JointAngles,
    carried: Option<(f64, &Isometry3<f64>)>,
) -> SolidLevers {
    let c = Chain::of(arm, q, carried);
    let seg = c.seg;
    // A solid ending at segment `last` (its far end), `beyond` past that end.
    let lever = |last: usize, beyond: f64| -> [f64; JOINT_COUNT] {
        std::array::from_fn(|i| {
            if i <= last {
                seg[i..=last].iter().sum::<f64>() + beyond
            } else {
                0.0
            }
        })
    };
    let sec = sections();
    let shoulder_offset = lever(0, sec[0]);
    let upper = lever(1, sec[1]);
    let forearm = lever(2, sec[2]);
    let wrist = lever(3, sec[3]);
    let hand = lever(4, sec[4]);
    let palm = lever(4, c.palm);
    let finger = lever(4, c.finger);
    SolidLevers {
        solids: [
            [0.0; JOINT_COUNT],
            shoulder_offset,
            upper,
            forearm,
            wrist,
            hand,
            palm,
            finger,
            finger,
        ],
        carried: lever(4, c.block),
    }
}

/// A box of servo positions \[fractional ticks of servos 1–6\].
#[derive(Debug, Clone, Copy)]
struct TickBox {
    lo: [f64; SERVO_COUNT],
    hi: [f64; SERVO_COUNT],
    splits: u32,
}

impl TickBox {
    fn between(a: &Ticks, b: &Ticks) -> TickBox {
        TickBox {
            lo: std::array::from_fn(|i| f64::from(a[i].min(b[i]))),
            hi: std::array::from_fn(|i| f64::from(a[i].max(b[i]))),
            splits: 0,
        }
    }

    fn centre(&self) -> [f64; SERVO_COUNT] {
        std::array::from_fn(|i| (self.lo[i] + self.hi[i]) / 2.0)
    }

    /// What each servo adds to the slack \[m\].
    fn contributions(&self, arm: &Arm, levers: &[f64; JOINT_COUNT]) -> [f64; SERVO_COUNT] {
        std::array::from_fn(|i| {
            if i < JOINT_COUNT {
                (self.hi[i] - self.lo[i]) / 2.0 * arm.joints[i].rad_per_tick() * levers[i]
            } else {
                (arm.gripper.gap(self.hi[i]) - arm.gripper.gap(self.lo[i])).abs() / 4.0
            }
        })
    }

    /// The two halves across servo `i`.
    fn split(&self, i: usize) -> [TickBox; 2] {
        let mid = (self.lo[i] + self.hi[i]) / 2.0;
        let (mut a, mut b) = (*self, *self);
        a.hi[i] = mid;
        b.lo[i] = mid;
        a.splits += 1;
        b.splits += 1;
        [a, b]
    }
}

/// The joint angles and finger gap at servo positions `t`.
fn configuration(arm: &Arm, t: &[f64; SERVO_COUNT]) -> (JointAngles, f64) {
    let q = std::array::from_fn(|i| arm.joints[i].angle(t[i]));
    (q, arm.gripper.gap(t[JOINT_COUNT]))
}

/// The commanded states from `a` to `b` and the boxes between consecutive ones (one
/// degenerate box when `a == b`).
fn boxes(a: &Ticks, b: &Ticks) -> (Vec<Ticks>, Vec<TickBox>) {
    let states = program::commanded_states(a, b);
    let boxes = if states.len() == 1 {
        vec![TickBox::between(&states[0], &states[0])]
    } else {
        states
            .windows(2)
            .map(|w| TickBox::between(&w[0], &w[1]))
            .collect()
    };
    (states, boxes)
}

/// The lever arms for a move through `world` starting at `a`.
fn move_levers(arm: &Arm, world: &World<'_>, a: &Ticks) -> [f64; JOINT_COUNT] {
    let (q0, _) = configuration(arm, &a.map(f64::from));
    let carried = world.held.map(|(i, t)| (world.blocks[i].size_m, t));
    lever_arms(arm, &q0, carried.as_ref().map(|(s, t)| (*s, t)))
}

/// Measures `world` at servo positions `t` with `slack_m` into `into`.
fn measure(
    arm: &Arm,
    world: &World<'_>,
    t: &[f64; SERVO_COUNT],
    slack_m: f64,
    into: &mut Clearances,
) {
    let (q, gap) = configuration(arm, t);
    let (solids, tool) = arm_solids(arm, &q, gap);
    let before = into.violation.is_some();
    world.measure_solids(&solids, &tool, slack_m, into);
    if !before && let Some(v) = &mut into.violation {
        v.ticks = Some(*t);
    }
}

/// Bounds the boxes from below into `out`: each box whose bound might break a rule is split
/// until it is shown to keep it, is found to break it at a configuration, or reaches the
/// resolution (then its bound stands: a violation unless it keeps the rule). Stops at the
/// first violation when `first_only`. After `budget` configurations measured a box is not
/// split again: its bound stands as at the resolution (never a false "clear"). Returns the
/// configurations measured.
fn bound_boxes(
    arm: &Arm,
    world: &World<'_>,
    levers: &[f64; JOINT_COUNT],
    boxes: Vec<TickBox>,
    first_only: bool,
    budget: usize,
    out: &mut Clearances,
) -> usize {
    let mut measured = 0;
    for first in boxes {
        let mut stack = vec![first];
        while let Some(bx) = stack.pop() {
            let parts = bx.contributions(arm, levers);
            let slack: f64 = parts.iter().sum();
            let mut probe = out.clone();
            probe.violation = None;
            measure(arm, world, &bx.centre(), slack, &mut probe);
            measured += 1;
            let at_resolution =
                slack <= SWEEP_RESOLUTION_M || bx.splits >= MAX_SPLITS || measured >= budget;
            // A rule broken at the centre is broken: no split can mend it.
            let broken_here = probe
                .violation
                .is_some_and(|v| v.distance_m + slack < v.required_m);
            if probe.violation.is_some() && !broken_here && !at_resolution {
                let widest = (0..SERVO_COUNT)
                    .max_by(|&i, &j| parts[i].total_cmp(&parts[j]))
                    .unwrap_or(0);
                stack.extend(bx.split(widest));
                continue;
            }
            if broken_here && let Some(v) = &mut probe.violation {
                // The centre's own distance: a configuration the arm passes through.
                v.distance_m += slack;
            }
            let violated = probe.violation.is_some();
            out.merge(&probe);
            if violated && first_only {
                return measured;
            }
        }
    }
    measured
}

/// The first pair that breaks a rule on the commanded motion from `a` to `b` (both
/// included; `a == b` is one state) through `world`, and the configurations measured.
pub fn sweep_violation(
    arm: &Arm,
    world: &World<'_>,
    a: &Ticks,
    b: &Ticks,
) -> (Option<Violation>, usize) {
    let (_, boxes) = boxes(a, b);
    let levers = move_levers(arm, world, a);
    let mut c = Clearances::new(world, world.margin_m.max(COLLISION_DISTANCE_M));
    let n = bound_boxes(arm, world, &levers, boxes, true, usize::MAX, &mut c);
    (c.violation, n)
}

/// The slack of each solid and of the carried block over `bx` \[m\], and what each servo
/// adds to each (the fingers also move with the gap).
fn solid_slacks(
    arm: &Arm,
    levers: &SolidLevers,
    bx: &TickBox,
) -> ([[f64; SERVO_COUNT]; 10], [f64; 9], f64) {
    let half: [f64; JOINT_COUNT] =
        std::array::from_fn(|i| (bx.hi[i] - bx.lo[i]) / 2.0 * arm.joints[i].rad_per_tick());
    let gap =
        (arm.gripper.gap(bx.hi[JOINT_COUNT]) - arm.gripper.gap(bx.lo[JOINT_COUNT])).abs() / 4.0;
    let mut parts = [[0.0; SERVO_COUNT]; 10];
    for (k, part) in parts.iter_mut().enumerate() {
        let r = if k < 9 {
            &levers.solids[k]
        } else {
            &levers.carried
        };
        for i in 0..JOINT_COUNT {
            part[i] = half[i] * r[i];
        }
        if k == 7 || k == 8 {
            part[JOINT_COUNT] = gap;
        }
    }
    let total = |k: usize| parts[k].iter().sum::<f64>();
    (parts, std::array::from_fn(total), total(9))
}

/// The index of a body in [`solid_slacks`]' parts.
fn body_index(body: Body) -> usize {
    match body {
        Body::Link(l) => Link::ALL.iter().position(|&m| m == l).unwrap_or(0),
        Body::Carried(_) => 9,
    }
}

/// A box waiting in [`bound_box_per_solid`]'s queue, by its lower bound.
struct Queued {
    /// How far below its rule the box's bound may come \[m\] (the most urgent first).
    urgency: f64,
    bx: TickBox,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Queued) -> bool {
        self.urgency == other.urgency
    }
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Queued) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Queued) -> std::cmp::Ordering {
        self.urgency.total_cmp(&other.urgency)
    }
}

/// [`bound_boxes`] for one box with a slack per solid, first violation only, best first:
/// the box whose bound falls furthest below its rule is split first, so a configuration
/// that breaks a rule is found early, and when the budget runs out the box left standing
/// is the one most likely to hold one.
fn bound_box_per_solid(
    arm: &Arm,
    world: &World<'_>,
    levers: &SolidLevers,
    first: TickBox,
    budget: usize,
    out: &mut Clearances,
) -> usize {
    let mut measured = 0;
    let mut queue = std::collections::BinaryHeap::new();
    queue.push(Queued {
        urgency: f64::INFINITY,
        bx: first,
    });
    while let Some(Queued { bx, .. }) = queue.pop() {
        let (parts, slacks, carried) = solid_slacks(arm, levers, &bx);
        let mut probe = out.clone();
        probe.violation = None;
        let t = bx.centre();
        let (q, gap) = configuration(arm, &t);
        let (solids, tool) = arm_solids(arm, &q, gap);
        world.measure_solids_each(&solids, &tool, &slacks, carried, &mut probe);
        measured += 1;
        let Some(mut v) = probe.violation else {
            continue;
        };
        v.ticks = Some(t);
        let k = body_index(v.body);
        let slack = if k < 9 { slacks[k] } else { carried };
        let broken_here = v.distance_m + slack < v.required_m;
        let at_resolution =
            slack <= SWEEP_RESOLUTION_M || bx.splits >= MAX_SPLITS || measured >= budget;
        if !broken_here && !at_resolution {
            let widest = (0..SERVO_COUNT)
                .max_by(|&i, &j| parts[k][i].total_cmp(&parts[k][j]))
                .unwrap_or(0);
            for half in bx.split(widest) {
                queue.push(Queued {
                    urgency: v.required_m - v.distance_m,
                    bx: half,
                });
            }
            continue;
        }
        if broken_here {
            v.distance_m += slack;
        }
        probe.violation = Some(v);
        out.merge(&probe);
        return measured;
    }
    measured
}

/// What [`box_violation`] found over a box of servo positions.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxProof {
    /// The first pair found closer than its rule allows, `None` when the whole box is
    /// proved to keep every rule.
    pub violation: Option<Violation>,
    /// Whether the violation is one of a configuration in the box (its distance there
    /// breaks the rule); otherwise it is a bound the budget or the resolution left
    /// standing, at the centre of the box not split further (`violation.ticks`).
    pub proven: bool,
    /// Configurations measured.
    pub measured: usize,
}

/// Every configuration in the box of servo positions `lo`..`hi` (fractional ticks of
/// servos 1–6) through `world`, by the same branch and bound as the motion between
/// commanded states: `None` in [`BoxProof::violation`] proves the whole box keeps every
/// rule. After `budget` configurations measured, no box is split again (the answer is
/// then a violation, never a false "clear").
pub fn box_violation(
    arm: &Arm,
    world: &World<'_>,
    lo: &[f64; SERVO_COUNT],
    hi: &[f64; SERVO_COUNT],
    budget: usize,
) -> BoxProof {
    let bx = TickBox {
        lo: *lo,
        hi: *hi,
        splits: 0,
    };
    let (q, _) = configuration(arm, &bx.centre());
    let carried = world.held.map(|(i, t)| (world.blocks[i].size_m, t));
    let levers = solid_levers(arm, &q, carried.as_ref().map(|(s, t)| (*s, t)));
    let mut c = Clearances::new(world, world.margin_m.max(COLLISION_DISTANCE_M));
    let measured = bound_box_per_solid(arm, world, &levers, bx, budget, &mut c);
    // Proven when the configuration it was found at breaks a rule itself.
    let proven = c.violation.and_then(|v| v.ticks).is_some_and(|t| {
        let mut at = Clearances::new(world, world.margin_m.max(COLLISION_DISTANCE_M));
        measure(arm, world, &t, 0.0, &mut at);
        at.violation.is_some()
    });
    BoxProof {
        violation: c.violation,
        proven,
        measured,
    }
}

/// What [`sweep`] measured over one move.
#[derive(Debug, Clone, PartialEq)]
pub struct Swept {
    /// The distances at the commanded states (exact; violations there are real).
    pub at_states: Clearances,
    /// Lower bounds over the whole motion, the states and between them (loose by up to the
    /// slack of a box where that box keeps its rules by more).
    pub bound: Clearances,
    /// Configurations measured.
    pub measured: usize,
}

/// Sweeps the commanded motion from `a` to `b` (both included; `a == b` is one state)
/// through `world`: every commanded state, and a proven lower bound over the motion
/// between them (see the module documentation).
pub fn sweep(arm: &Arm, world: &World<'_>, a: &Ticks, b: &Ticks) -> Swept {
    let (states, boxes) = boxes(a, b);
    let levers = move_levers(arm, world, a);
    let mut at_states = Clearances::new(world, f64::INFINITY);
    for s in &states {
        measure(arm, world, &s.map(f64::from), 0.0, &mut at_states);
    }
    let mut bound = Clearances::new(world, f64::INFINITY);
    let n = bound_boxes(arm, world, &levers, boxes, false, usize::MAX, &mut bound);
    Swept {
        at_states,
        bound,
        measured: states.len() + n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;

    /// A small deterministic generator (xorshift64*), uniform in [0, 1).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The corners of a box solid (the same material points in every configuration).
    fn corners(shape: &Shape) -> Vec<Vector3<f64>> {
        match *shape {
            Shape::Box {
                centre,
                rotation,
                half_extents: h,
            } => (0..8)
                .map(|k| {
                    let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    centre + rotation * Vector3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The slack of each solid bounds how far any of its corners moves from where it is at
    /// the box's centre, over random boxes of servo positions of every size and random
    /// configurations inside them (the soundness of `box_violation`'s per-solid bound).
    #[test]
    fn each_solids_slack_bounds_its_motion_over_the_box() {
        let arm = Arm::nominal();
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut tight = 0.0f64;
        for _ in 0..400 {
            let width: f64 = [1.0, 5.0, 20.0, 80.0, 210.0][(rng.next() * 5.0) as usize];
            let mut bx = TickBox {
                lo: [0.0; SERVO_COUNT],
                hi: [0.0; SERVO_COUNT],
                splits: 0,
            };
            for i in 0..SERVO_COUNT {
                let lo = 25.0 + rng.next() * (210.0 - width).max(0.0);
                bx.lo[i] = lo;
                bx.hi[i] = (lo + width).min(235.0);
            }
            let (qc, gc) = configuration(&arm, &bx.centre());
            let levers = solid_levers(&arm, &qc, None);
            let (_, slacks, _) = solid_slacks(&arm, &levers, &bx);
            let (at_centre, _) = arm_solids(&arm, &qc, gc);
            for _ in 0..20 {
                let t: [f64; SERVO_COUNT] =
                    std::array::from_fn(|i| bx.lo[i] + rng.next() * (bx.hi[i] - bx.lo[i]));
                let (q, gap) = configuration(&arm, &t);
                let (solids, _) = arm_solids(&arm, &q, gap);
                for (k, (s, c)) in solids.iter().zip(&at_centre).enumerate() {
                    for (p, p0) in corners(&s.shape).iter().zip(corners(&c.shape)) {
                        let moved = (p - p0).norm();
                        assert!(
                            moved <= slacks[k] + 1e-12,
                            "{:?} moved {moved} m, slack {} m over {bx:?}",
                            s.link,
                            slacks[k]
                        );
                        if slacks[k] > 0.0 {
                            tight = tight.max(moved / slacks[k]);
                        }
                    }
                }
            }
        }
        // The bound is not vacuous: some motion comes within a factor of two of it.
        assert!(tight > 0.5, "{tight}");
    }
}
