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

use crate::links::{
    FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M, HAND_SECTION_M, PALM_SECTION_M,
    SHOULDER_OFFSET_WIDTH_M, UPPER_ARM_SECTION_M, WRIST_SECTION_M, arm_solids,
};
use crate::world::{COLLISION_DISTANCE_M, Clearances, Violation, World};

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

/// The lever arm of each joint \[m\]: the farthest any point of the solids beyond it (and of
/// the carried block, `carried`: its edge and its pose in the tool frame) can be from the
/// joint's pivot, in any configuration. `q` is any configuration: the chain's lengths are
/// the same in all.
pub fn lever_arms(
    arm: &Arm,
    q: &JointAngles,
    carried: Option<(f64, &Isometry3<f64>)>,
) -> [f64; JOINT_COUNT] {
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
    let seg = [
        (s - yaw).norm(),
        (e - s).norm(),
        (w - e).norm(),
        (wp - w).norm(),
        (g - wp).norm(),
    ];
    // Beyond the gripper base: the palm, the fingers (at their widest), the carried block.
    let widest = arm.gripper.gap_open_m.max(arm.gripper.gap_closed_m);
    let palm = Vector3::new(
        PALM_SECTION_M.0 / 2.0,
        widest / 2.0 + FINGER_THICKNESS_M,
        PALM_SECTION_M.1 / 2.0,
    )
    .norm();
    let finger = (t - g).norm()
        + (widest + FINGER_THICKNESS_M) / 2.0
        + half_diagonal((FINGER_WIDTH_M, FINGER_THICKNESS_M));
    let block = carried.map_or(0.0, |(size, tool_t_block)| {
        let centre = (f.base_t_tool * tool_t_block).translation.vector;
        (centre - g).norm() + size * 3f64.sqrt() / 2.0
    });
    let sections = [
        SHOULDER_OFFSET_WIDTH_M * std::f64::consts::SQRT_2 / 2.0,
        half_diagonal(UPPER_ARM_SECTION_M),
        half_diagonal(FOREARM_SECTION_M),
        half_diagonal(WRIST_SECTION_M),
        half_diagonal(HAND_SECTION_M),
    ];
    let beyond = [palm, finger, block]
        .into_iter()
        .chain(sections)
        .fold(0.0, f64::max);
    std::array::from_fn(|i| seg[i..].iter().sum::<f64>() + beyond)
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
/// first violation when `first_only`. Returns the configurations measured.
fn bound_boxes(
    arm: &Arm,
    world: &World<'_>,
    levers: &[f64; JOINT_COUNT],
    boxes: Vec<TickBox>,
    first_only: bool,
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
            let at_resolution = slack <= SWEEP_RESOLUTION_M || bx.splits >= MAX_SPLITS;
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
    let n = bound_boxes(arm, world, &levers, boxes, true, &mut c);
    (c.violation, n)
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
    let n = bound_boxes(arm, world, &levers, boxes, false, &mut bound);
    Swept {
        at_states,
        bound,
        measured: states.len() + n,
    }
}
