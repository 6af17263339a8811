//! The exact search over a declared box of tick vectors.
//!
//! **The box** around a continuous pose q̄ and a tip target (see [`TickBox`]) is the union
//! of
//! 1. the 3⁵ tick vectors within ±1 tick of the rounded ticks of q̄ (the neighbourhood
//!    the earlier best-tick quantisation searched, so the search never does worse), and
//! 2. for every wrist tick pair (t4, t5) within `wrist_half_width` ticks of the rounded
//!    wrist ticks of q̄, the 2³ vectors of the ticks just below and just above the exact
//!    (fractional) ticks τ of the closed-form base, shoulder and elbow angles that put the tip exactly on the target
//!    with those wrist angles ([`Arm::position_ik`], the solution nearest q̄).
//!
//! Every member is inside the servo limits. **The objective** of a tick vector is the error
//! of the pose the ticks really give (FK): the tip's distance from the target (or from a
//! line, with a pull toward the target) plus a weight times the angle of a tool axis from
//! a reference direction; a member whose angle exceeds the limit is infeasible.
//!
//! **Exactness**: part 1 is evaluated whole; in part 2 a pair's 8 members are skipped only
//! when a lower bound proves none of them can enter the result. The bound: a joint change
//! Δq turns any tool axis by at most |Δq|, so every member's axis angle is at least the
//! angle at the continuous solution minus Σ_j |t_j − τ_j|·(rad per tick) over the first
//! three joints (τ the exact ticks of the continuous solution); the tip term is ≥ 0.
//! `tests/tick_search.rs` checks the result against brute force over
//! [`Arm::tick_box_members`].

use nalgebra::Vector3;

use crate::description::Arm;
use crate::joint::{JOINT_COUNT, JointAngles};

/// Which tool axis the direction term measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum ToolAxis {
    /// x_T: a welding wire held in the fingers.
    X,
    /// z_T: the approach direction of the gripper.
    Z,
}

/// The direction part of a tick objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionTerm {
    /// The tool axis measured.
    pub axis: ToolAxis,
    /// The direction it should have (unit, base frame).
    pub reference: Vector3<f64>,
    /// Cost of one radian of angle from the reference \[m/rad\].
    pub weight_m_per_rad: f64,
    /// Members whose axis is further than this from the reference are infeasible \[rad\]
    /// (`f64::INFINITY`: no limit).
    pub limit_rad: f64,
}

/// A line the tip should lie on (a straight descent or lift).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipLine {
    /// Start of the segment \[m\].
    pub from: Vector3<f64>,
    /// End of the segment \[m\].
    pub to: Vector3<f64>,
    /// Weight of the distance to the target added to the distance to the segment, so
    /// that keyframes keep their place along it.
    pub pull: f64,
}

/// What a tick vector is judged by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickObjective {
    /// Where the tip should be \[m\], base frame.
    pub target: Vector3<f64>,
    /// The tip is this far along x_T from the tool point \[m\] (0: the tool point).
    pub stick_out_m: f64,
    /// With a line, the tip term is the distance to it plus `pull` × the distance to the
    /// target; without, the distance to the target.
    pub line: Option<TipLine>,
    /// The direction term.
    pub direction: DirectionTerm,
}

impl TickObjective {
    /// The tool point at `target` with the approach z_T judged against `reference`
    /// (weight 1e-12 m/rad: a tie-break only) and no limit.
    pub fn tool_point(target: Vector3<f64>, reference: Vector3<f64>) -> TickObjective {
        TickObjective {
            target,
            stick_out_m: 0.0,
            line: None,
            direction: DirectionTerm {
                axis: ToolAxis::Z,
                reference,
                weight_m_per_rad: 1e-12,
                limit_rad: f64::INFINITY,
            },
        }
    }
}

/// The declared box of the search, around a continuous pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickBox {
    /// The continuous pose q̄ \[rad\].
    pub centre: JointAngles,
    /// How many ticks the wrist roll and wrist pitch may move from their rounded ticks.
    pub wrist_half_width: [u8; 2],
}

/// One tick vector and what FK of it gives.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TickCandidate {
    /// Ticks of servos 1–5.
    pub ticks: [u8; JOINT_COUNT],
    /// The objective's value \[m\].
    pub cost: f64,
    /// Tip to target \[m\].
    pub tip_error_m: f64,
    /// Angle of the measured axis from the reference \[rad\].
    pub direction_error_rad: f64,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TickSearch {
    /// The best feasible members, by ascending cost, distinct (at most `keep`).
    pub best: Vec<TickCandidate>,
    /// Members of the box (counted with multiplicity where the two parts overlap).
    pub members: usize,
    /// Members evaluated by FK (the rest were excluded by the bound).
    pub evaluated: usize,
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let s = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// The best `keep` distinct candidates seen so far.
struct Best {
    keep: usize,
    list: Vec<TickCandidate>,
}

impl Best {
    /// Costs at or above this cannot enter.
    fn threshold(&self) -> f64 {
        if self.list.len() < self.keep {
            f64::INFINITY
        } else {
            self.list.last().map_or(f64::INFINITY, |c| c.cost)
        }
    }

    fn offer(&mut self, c: TickCandidate) {
        if c.cost >= self.threshold() || self.list.iter().any(|o| o.ticks == c.ticks) {
            return;
        }
        let at = self.list.partition_point(|o| o.cost <= c.cost);
        self.list.insert(at, c);
        self.list.truncate(self.keep);
    }
}

/// Ticks within ±1 of `round` inside the servo's limits, rounded first: (ticks, count).
fn around(arm: &Arm, joint: usize, round: i64) -> ([u8; 3], usize) {
    let servo = &arm.joints[joint].servo;
    let mut out = [0u8; 3];
    let mut n = 0;
    for t in [round, round - 1, round + 1] {
        if t >= i64::from(servo.min) && t <= i64::from(servo.max) {
            out[n] = t as u8; // inside [min, max] ⊂ 0..=255
            n += 1;
        }
    }
    (out, n)
}

/// The ticks just below and just above `tau` (one if it is a whole tick), inside the
/// servo's limits: (ticks, count).
fn bracket(arm: &Arm, joint: usize, tau: f64) -> ([u8; 3], usize) {
    let servo = &arm.joints[joint].servo;
    let mut out = [0u8; 3];
    let mut n = 0;
    // Saturating casts: far outside the limits gives no tick at all.
    let (lo, hi) = (tau.floor() as i64, tau.ceil() as i64);
    for t in [lo, hi] {
        if t >= i64::from(servo.min)
            && t <= i64::from(servo.max)
            && (n == 0 || i64::from(out[0]) != t)
        {
            out[n] = t as u8; // inside [min, max] ⊂ 0..=255
            n += 1;
        }
    }
    (out, n)
}

/// Calls `f` on every combination of the per-joint candidate lists (joint 0 fastest).
fn each_combination(lists: &[([u8; 3], usize); JOINT_COUNT], mut f: impl FnMut([u8; JOINT_COUNT])) {
    if lists.iter().any(|(_, n)| *n == 0) {
        return;
    }
    let mut idx = [0usize; JOINT_COUNT];
    loop {
        f(std::array::from_fn(|i| lists[i].0[idx[i]]));
        let mut k = 0;
        while k < JOINT_COUNT {
            idx[k] += 1;
            if idx[k] < lists[k].1 {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == JOINT_COUNT {
            return;
        }
    }
}

/// (sin, cos) of each joint's angle at each tick, computed on first use.
struct TrigCache {
    values: [[(f64, f64); 256]; JOINT_COUNT],
    known: [[bool; 256]; JOINT_COUNT],
}

impl TrigCache {
    fn new() -> Box<TrigCache> {
        Box::new(TrigCache {
            values: [[(0.0, 0.0); 256]; JOINT_COUNT],
            known: [[false; 256]; JOINT_COUNT],
        })
    }

    fn of(&mut self, arm: &Arm, ticks: &[u8; JOINT_COUNT]) -> [(f64, f64); JOINT_COUNT] {
        std::array::from_fn(|j| {
            let t = usize::from(ticks[j]);
            if !self.known[j][t] {
                self.values[j][t] = arm.joints[j].angle(f64::from(ticks[j])).sin_cos();
                self.known[j][t] = true;
            }
            self.values[j][t]
        })
    }
}

/// One wrist pair of part 2: its candidate lists, and the exact ticks τ and pose of the
/// continuous solution.
struct WristPair {
    lists: [([u8; 3], usize); JOINT_COUNT],
    q: JointAngles,
    slack_rad: f64,
}

impl Arm {
    /// The point `stick_out_m` along x_T from the tool point (a wire tip) \[m\] and x_T, in
    /// the base frame: the part of the tool pose a tick search needs, without building
    /// the rotation.
    pub fn tip_and_wire(&self, q: &JointAngles, stick_out_m: f64) -> (Vector3<f64>, Vector3<f64>) {
        let c = self.chain(q);
        (c.tool + c.tool_x * stick_out_m, c.tool_x)
    }

    /// FK of `ticks` judged by `objective`; `None` when infeasible (axis beyond the limit).
    pub fn tick_candidate(
        &self,
        objective: &TickObjective,
        ticks: &[u8; JOINT_COUNT],
    ) -> Option<TickCandidate> {
        let trig = std::array::from_fn(|j| self.joints[j].angle(f64::from(ticks[j])).sin_cos());
        self.judge(objective, ticks, &trig)
    }

    /// [`Arm::tick_candidate`] with each joint's (sin, cos) from `trig` (the same numbers,
    /// bit for bit: the search caches them per tick).
    fn judge(
        &self,
        objective: &TickObjective,
        ticks: &[u8; JOINT_COUNT],
        trig: &[(f64, f64); JOINT_COUNT],
    ) -> Option<TickCandidate> {
        let [t1, (s2, c2), (s3, c3), t4, t5] = *trig;
        let t23 = (s2 * c3 + c2 * s3, c2 * c3 - s2 * s3);
        let c = self.chain_trig(t1, (s2, c2), t23, t4, t5);
        let tip = c.tool + c.tool_x * objective.stick_out_m;
        let d = &objective.direction;
        let axis = match d.axis {
            ToolAxis::X => c.tool_x,
            ToolAxis::Z => c.tool_z,
        };
        let angle = angle_between(&axis, &d.reference);
        if angle > d.limit_rad {
            return None;
        }
        let tip_error_m = (tip - objective.target).norm();
        let tip_cost = match &objective.line {
            Some(l) => distance_to_segment(&tip, &l.from, &l.to) + l.pull * tip_error_m,
            None => tip_error_m,
        };
        Some(TickCandidate {
            ticks: *ticks,
            cost: tip_cost + d.weight_m_per_rad * angle,
            tip_error_m,
            direction_error_rad: angle,
        })
    }

    fn rounded_lists(&self, q: &JointAngles) -> [([u8; 3], usize); JOINT_COUNT] {
        let round = self.nearest_ticks(q);
        std::array::from_fn(|j| around(self, j, i64::from(round[j])))
    }

    /// Part 2 of the box: calls `f` for every wrist pair with a continuous solution.
    fn wrist_pairs(&self, objective: &TickObjective, b: &TickBox, mut f: impl FnMut(&WristPair)) {
        let round = self.nearest_ticks(&b.centre);
        let (r4, r5) = (i64::from(round[3]), i64::from(round[4]));
        let range = |j: usize, r: i64, w: u8| {
            let s = &self.joints[j].servo;
            (r - i64::from(w)).max(i64::from(s.min))..=(r + i64::from(w)).min(i64::from(s.max))
        };
        for t4 in range(3, r4, b.wrist_half_width[0]) {
            for t5 in range(4, r5, b.wrist_half_width[1]) {
                let q4 = self.joints[3].angle(t4 as f64);
                let q5 = self.joints[4].angle(t5 as f64);
                let mut nearest: Option<([f64; 3], f64)> = None;
                self.position_ik_each(&objective.target, q4, q5, objective.stick_out_m, |s| {
                    let d = (0..3)
                        .map(|j| wrap(s[j] - b.centre[j]).abs())
                        .fold(0.0, f64::max);
                    if nearest.is_none_or(|(_, e)| d < e) {
                        nearest = Some((s, d));
                    }
                });
                let Some((s, _)) = nearest else {
                    continue;
                };
                let mut slack_rad = 0.0;
                let mut lists = [([0u8; 3], 0usize); JOINT_COUNT];
                for j in 0..3 {
                    let cal = &self.joints[j];
                    let tau = cal.tick_exact(s[j]);
                    // Saturating cast; the list is then cut to the servo's limits.
                    lists[j] = bracket(self, j, tau);
                    let (l, n) = lists[j];
                    let far = l[..n]
                        .iter()
                        .map(|&t| (f64::from(t) - tau).abs())
                        .fold(0.0, f64::max);
                    slack_rad += far * cal.rad_per_tick();
                }
                lists[3] = ([t4 as u8, 0, 0], 1); // inside the limits by `range`
                lists[4] = ([t5 as u8, 0, 0], 1);
                f(&WristPair {
                    lists,
                    q: [s[0], s[1], s[2], q4, q5],
                    slack_rad,
                });
            }
        }
    }

    /// Every member of the box (sorted, without duplicates): for brute-force checks.
    pub fn tick_box_members(
        &self,
        objective: &TickObjective,
        b: &TickBox,
    ) -> Vec<[u8; JOINT_COUNT]> {
        let mut out = Vec::new();
        each_combination(&self.rounded_lists(&b.centre), |t| out.push(t));
        self.wrist_pairs(objective, b, |p| {
            each_combination(&p.lists, |t| out.push(t))
        });
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The best `keep` feasible members of the box by `objective` (exact: see the module
    /// documentation). `best[0]` is the optimum; it is empty only if no member is feasible.
    pub fn search_ticks(&self, objective: &TickObjective, b: &TickBox, keep: usize) -> TickSearch {
        let mut best = Best {
            keep: keep.max(1),
            list: Vec::with_capacity(keep.max(1) + 1),
        };
        let (mut members, mut evaluated) = (0usize, 0usize);
        let mut cache = TrigCache::new();
        each_combination(&self.rounded_lists(&b.centre), |t| {
            members += 1;
            evaluated += 1;
            if let Some(c) = self.judge(objective, &t, &cache.of(self, &t)) {
                best.offer(c);
            }
        });
        let d = objective.direction;
        self.wrist_pairs(objective, b, |p| {
            let n: usize = p.lists.iter().map(|(_, n)| *n).product();
            members += n;
            let c = self.chain(&p.q);
            let axis = match d.axis {
                ToolAxis::X => c.tool_x,
                ToolAxis::Z => c.tool_z,
            };
            let least_angle = angle_between(&axis, &d.reference) - p.slack_rad;
            if least_angle > d.limit_rad
                || d.weight_m_per_rad * least_angle.max(0.0) >= best.threshold()
            {
                return;
            }
            evaluated += n;
            each_combination(&p.lists, |t| {
                if let Some(c) = self.judge(objective, &t, &cache.of(self, &t)) {
                    best.offer(c);
                }
            });
        });
        TickSearch {
            best: best.list,
            members,
            evaluated,
        }
    }
}
