//! Collision-free transfers in joint space, in servo ticks: the straight move where it is
//! clear, otherwise RRT-Connect (Kuffner and LaValle 2000) over the integer tick lattice of
//! servos 1–5, then shortcutting. Every segment is swept over its commanded states and the
//! motion between them, keeping the clearance margin, by the same sweep the program check
//! uses ([`collision::sweep`]). Deterministic: the random samples come from a seeded
//! SplitMix64.

use arm::{Arm, JOINT_COUNT, Ticks};
use collision::{Violation, World, sweep_violation};

/// The largest step of a tree edge \[ticks, per servo\].
const STEP_TICKS: i32 = 12;
/// The most random samples one transfer may draw before it gives up.
pub const MAX_SAMPLES: usize = 1500;
/// Random shortcut attempts on a found path.
const SHORTCUTS: usize = 80;

/// SplitMix64 (Steele, Lea and Flood 2014): a small seeded generator, the same sequence
/// on every machine.
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform integer in `lo..=hi`.
    fn range(&mut self, lo: i32, hi: i32) -> i32 {
        let span = (hi - lo + 1).max(1) as u64;
        lo + (self.next() % span) as i32
    }
}

/// The first pair that breaks a rule (the margin, or no contact) on the commanded motion
/// `a` → `b`, both ends included (`a == b`: that one state).
pub(crate) fn segment_violation(
    arm: &Arm,
    world: &World<'_>,
    a: &Ticks,
    b: &Ticks,
) -> Option<Violation> {
    sweep_violation(arm, world, a, b).0
}

fn clear(arm: &Arm, world: &World<'_>, a: &Ticks, b: &Ticks) -> bool {
    segment_violation(arm, world, a, b).is_none()
}

/// The tick distance between two configurations (the servo that moves most).
fn reach(a: &Ticks, b: &Ticks) -> i32 {
    (0..JOINT_COUNT)
        .map(|i| (i32::from(a[i]) - i32::from(b[i])).abs())
        .max()
        .unwrap_or(0)
}

/// One step from `from` toward `to`, at most [`STEP_TICKS`] per servo.
fn steer(from: &Ticks, to: &Ticks) -> Ticks {
    let d = reach(from, to);
    if d <= STEP_TICKS {
        return *to;
    }
    let f = f64::from(STEP_TICKS) / f64::from(d);
    let mut out = *to;
    for i in 0..JOINT_COUNT {
        let (x, y) = (f64::from(from[i]), f64::from(to[i]));
        out[i] = (x + (y - x) * f).round() as u8;
    }
    out
}

/// A tree of configurations, each with its parent.
struct Tree {
    nodes: Vec<(Ticks, usize)>,
}

impl Tree {
    fn nearest(&self, t: &Ticks) -> usize {
        let mut best = (i64::MAX, 0);
        for (i, (n, _)) in self.nodes.iter().enumerate() {
            let d: i64 = (0..JOINT_COUNT)
                .map(|j| {
                    let e = i64::from(n[j]) - i64::from(t[j]);
                    e * e
                })
                .sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Extends toward `t` by one step; the new node's index when the edge is clear.
    fn extend(&mut self, arm: &Arm, world: &World<'_>, t: &Ticks) -> Option<usize> {
        let i = self.nearest(t);
        let from = self.nodes[i].0;
        let next = steer(&from, t);
        if next == from || !clear(arm, world, &from, &next) {
            return None;
        }
        self.nodes.push((next, i));
        Some(self.nodes.len() - 1)
    }

    /// Extends toward `t` until it is reached (its index) or blocked (`None`).
    fn connect(&mut self, arm: &Arm, world: &World<'_>, t: &Ticks) -> Option<usize> {
        loop {
            let i = self.extend(arm, world, t)?;
            if self.nodes[i].0 == *t {
                return Some(i);
            }
        }
    }

    /// The configurations from the root to node `i`.
    fn path_to(&self, mut i: usize) -> Vec<Ticks> {
        let mut out = vec![self.nodes[i].0];
        while i != 0 {
            i = self.nodes[i].1;
            out.push(self.nodes[i].0);
        }
        out.reverse();
        out
    }
}

/// A collision-free path `from` → `to` (both included) whose every segment is clear, or
/// `None` within [`MAX_SAMPLES`] samples. The gripper (servo 6) stays at `to`'s value
/// after the first segment. `seed` fixes the random samples.
pub(crate) fn plan_path(
    arm: &Arm,
    world: &World<'_>,
    from: &Ticks,
    to: &Ticks,
    seed: u64,
) -> Option<Vec<Ticks>> {
    if clear(arm, world, from, to) {
        return Some(vec![*from, *to]);
    }
    let cal = arm.servos();
    let mut rng = SplitMix64::new(seed);
    let mut start_tree = Tree {
        nodes: vec![(*from, 0)],
    };
    let mut goal_tree = Tree {
        nodes: vec![(*to, 0)],
    };
    let mut found = None;
    for n in 0..MAX_SAMPLES {
        // Every new node has the goal's gripper.
        let mut sample = *to;
        for (j, c) in cal.iter().enumerate().take(JOINT_COUNT) {
            sample[j] = rng.range(i32::from(c.min), i32::from(c.max)) as u8;
        }
        // The trees take turns to grow toward the sample; the other one then tries to
        // reach the new node.
        let (grow, other) = if n % 2 == 0 {
            (&mut start_tree, &mut goal_tree)
        } else {
            (&mut goal_tree, &mut start_tree)
        };
        if let Some(i) = grow.extend(arm, world, &sample) {
            let reached = grow.nodes[i].0;
            if let Some(k) = other.connect(arm, world, &reached) {
                found = Some(if n % 2 == 0 { (i, k) } else { (k, i) });
                break;
            }
        }
    }
    let (i, k) = found?;
    let mut path = start_tree.path_to(i);
    let mut back = goal_tree.path_to(k);
    back.reverse();
    path.extend(back.into_iter().skip(1));
    Some(shortcut(arm, world, path, &mut rng))
}

/// Shortens a clear path: random pairs joined straight where that is clear, then a greedy
/// pass that joins each kept point to the farthest one it sees.
fn shortcut(
    arm: &Arm,
    world: &World<'_>,
    mut path: Vec<Ticks>,
    rng: &mut SplitMix64,
) -> Vec<Ticks> {
    for _ in 0..SHORTCUTS {
        if path.len() <= 2 {
            break;
        }
        let n = path.len() as i32;
        let i = rng.range(0, n - 3) as usize;
        let j = rng.range(i as i32 + 2, n - 1) as usize;
        if clear(arm, world, &path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !clear(arm, world, &path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j]);
        i = j;
    }
    out
}
