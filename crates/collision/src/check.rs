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

use arm::Arm;
use nalgebra::{Isometry3, Vector3};
use program::{Program, Tick};

use crate::sweep::{Swept, sweep};
use crate::world::{Block, Clearances, Environment, Other, World};

/// What the check of a program needs of an arm: its tool frame and finger gap at a
/// keyframe's ticks, and the sweep of a move (every commanded state, and a bound between
/// them) through a world. The Pioneer Arm's sweep splits boxes of servo positions
/// ([`crate::sweep`]); a chain arm's bounds the motion between its states by the lever arms
/// of its joints ([`crate::chain_sweep`]).
pub trait CheckedArm: Sync {
    /// The width of its ticks.
    type Tick: Tick;
    /// The tool frame at the ticks of the joints (the gripper's aside).
    fn tool_at(&self, ticks: &[Self::Tick; 6]) -> Isometry3<f64>;
    /// The finger gap at a tick of the gripper's servo \[m\].
    fn gap_at(&self, tick: Self::Tick) -> f64;
    /// The sweep of the commanded motion from `a` to `b` through `world`.
    fn sweep_move(&self, world: &World<'_>, a: &[Self::Tick; 6], b: &[Self::Tick; 6]) -> Swept;
    /// The names of its bodies by index, for messages (none for the Pioneer's links).
    fn body_names(&self) -> Vec<String> {
        Vec::new()
    }
}

impl CheckedArm for Arm {
    type Tick = u8;

    fn tool_at(&self, t: &[u8; 6]) -> Isometry3<f64> {
        self.tool_pose_from_ticks(&[t[0], t[1], t[2], t[3], t[4]])
    }

    fn gap_at(&self, tick: u8) -> f64 {
        self.gripper.gap(f64::from(tick))
    }

    fn sweep_move(&self, world: &World<'_>, a: &[u8; 6], b: &[u8; 6]) -> Swept {
        sweep(self, world, a, b)
    }
}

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
#[derive(Debug, Clone, Default, PartialEq)]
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
fn tool_point<A: CheckedArm>(arm: &A, t: &[A::Tick; 6]) -> Vector3<f64> {
    arm.tool_at(t).translation.vector
}

/// What a grasp or release gives the moves after it that stay in its column.
#[derive(Debug, Clone, PartialEq)]
enum After {
    /// The block just let go is handled on the lift.
    Handled(usize),
    /// The carried block may press into these on the lift.
    Supports(Vec<Other>),
}

/// A column after a grasp or release still open at the program's end: the moves appended
/// next extend it while they stay in it.
#[derive(Debug, Clone, PartialEq)]
struct OpenColumn {
    /// The block's centre at the grasp or release \[m\].
    centre: Vector3<f64>,
    /// What the moves in it get.
    role: After,
}

/// The result of sweeping one move.
#[derive(Debug, Clone, PartialEq)]
struct Measured {
    check: MoveCheck,
    contact: Option<Contact>,
}

/// Where the blocks stand at the start of a move (it changes only at grasps and
/// releases).
#[derive(Debug, Clone, PartialEq)]
struct Standing {
    poses: Vec<Isometry3<f64>>,
    held: Option<(usize, Isometry3<f64>)>,
}

/// The check of a program as it grows. Keyframes are appended with [`Checker::extend`],
/// which infers the rules of the new moves; a move's rules are final once the gripper
/// moves after it (a grasp's descent reaches back only over moves in which the gripper is
/// still), and [`Checker::close`] makes the rest final at the program's end. Each move is
/// swept once, with its final rules, when [`Checker::measure`] is given it: so a planner
/// can check each step as it goes, or later, and [`Checker::finish`] always equals
/// [`check_program`] of the keyframes appended.
#[derive(Debug, Clone)]
pub struct Checker<'a, A: CheckedArm = Arm> {
    arm: &'a A,
    env: &'a Environment,
    blocks: &'a [Block],
    margin_m: f64,
    /// The tick vectors so far, and their labels.
    ticks: Vec<[A::Tick; 6]>,
    labels: Vec<String>,
    /// The rules of each move (index i for the move ending at keyframe i; 0 unused).
    roles: Vec<Roles>,
    /// The world of the rule inference, after the last move.
    inferred: World<'a>,
    /// The column after the last grasp or release, while the moves stay in it.
    open: Option<OpenColumn>,
    /// Where the blocks stand at the start of each move (index into `standing`).
    standing_at: Vec<usize>,
    standing: Vec<Standing>,
    /// The measurement of each move (index i − 1 for move i), once measured.
    measured: Vec<Option<Measured>>,
    /// The moves before this one (index i for move i) have their final rules.
    final_end: usize,
    grasps: Vec<(usize, usize)>,
}

impl<'a, A: CheckedArm> Checker<'a, A> {
    /// A check of an empty program on `arm` among `blocks` (at their start) and `env`,
    /// keeping `margin_m` from scene boxes and other blocks.
    pub fn new(
        arm: &'a A,
        env: &'a Environment,
        blocks: &'a [Block],
        margin_m: f64,
    ) -> Checker<'a, A> {
        let world = World::new(env, blocks).with_body_names(arm.body_names());
        let standing = Standing {
            poses: world.poses.clone(),
            held: None,
        };
        Checker {
            arm,
            env,
            blocks,
            margin_m,
            ticks: Vec::new(),
            labels: Vec::new(),
            roles: Vec::new(),
            inferred: world,
            open: None,
            standing_at: Vec::new(),
            standing: vec![standing],
            measured: Vec::new(),
            final_end: 1,
            grasps: Vec::new(),
        }
    }

    /// Appends keyframes (ticks and labels) and infers their rules; returns the moves
    /// whose rules became final (to be given to [`Checker::measure`]).
    pub fn extend<'k>(
        &mut self,
        keyframes: impl IntoIterator<Item = (&'k [A::Tick; 6], &'k str)>,
    ) -> Range<usize> {
        let old = self.ticks.len();
        for (t, l) in keyframes {
            self.ticks.push(*t);
            self.labels.push(l.to_string());
            self.roles.push(Roles::default());
        }
        for i in old.max(1)..self.ticks.len() {
            self.infer(i);
            self.standing_at.push(self.standing.len() - 1);
            self.measured.push(None);
            // The move's end changes what is carried.
            let r = &self.roles[i];
            if r.grasped.is_some() || r.gripping.is_some() {
                let tool = self.arm.tool_at(&self.ticks[i]);
                let mut world = self.world_at(i);
                if let Some(j) = r.grasped {
                    world.grasp(j, &tool);
                    self.grasps.push((j, i));
                } else {
                    world.release(&tool);
                }
                self.standing.push(Standing {
                    poses: world.poses,
                    held: world.held,
                });
            }
        }
        // Up to the last move of the gripper, the rules are final.
        let last = (self.final_end..self.ticks.len())
            .rev()
            .find(|&i| self.ticks[i - 1][5] != self.ticks[i][5]);
        let from = self.final_end;
        if let Some(i) = last {
            self.final_end = i + 1;
        }
        from..self.final_end
    }

    /// The program is complete: every move's rules are final. Returns the moves that
    /// became so.
    pub fn close(&mut self) -> Range<usize> {
        let from = self.final_end;
        self.final_end = self.ticks.len().max(1);
        from..self.final_end
    }

    /// Sweeps the moves `moves` (index i for the move ending at keyframe i; their rules
    /// final) and returns the first pair closer than its rule allows among them.
    pub fn measure(&mut self, moves: Range<usize>) -> Option<Contact> {
        let mut first = None;
        for i in moves {
            let m = self.sweep_move(i);
            if first.is_none() {
                first.clone_from(&m.contact);
            }
            self.measured[i - 1] = Some(m);
        }
        first
    }

    /// Whether move `i` (from keyframe i − 1 to i) keeps the gripper still and the tool
    /// point within [`GRASP_DISTANCE_M`] of the vertical through `centre`: a descent to it
    /// or a lift from it.
    fn fits(&self, i: usize, centre: &Vector3<f64>) -> bool {
        let near = |i: usize| {
            let p = tool_point(self.arm, &self.ticks[i]);
            (p.x - centre.x).hypot(p.y - centre.y) <= GRASP_DISTANCE_M
        };
        self.ticks[i - 1][5] == self.ticks[i][5] && near(i - 1) && near(i)
    }

    /// Sets `f` on the moves before keyframe `at` in its column.
    fn column_before(&mut self, at: usize, centre: &Vector3<f64>, f: impl Fn(&mut Roles)) {
        let mut m = at;
        while m > 1 && self.fits(m - 1, centre) {
            m -= 1;
            f(&mut self.roles[m]);
        }
    }

    /// Infers the rules move `i` brings (see the module documentation).
    fn infer(&mut self, i: usize) {
        // The column of the last grasp or release goes on while the moves stay in it.
        if let Some(open) = self.open.take()
            && self.fits(i, &open.centre)
        {
            match &open.role {
                After::Handled(h) => self.roles[i].handled = Some(*h),
                After::Supports(on) => self.roles[i].supports.clone_from(on),
            }
            self.open = Some(open);
        }
        let (a, b) = (self.ticks[i - 1], self.ticks[i]);
        if a[..5] != b[..5] {
            return;
        }
        let arm = self.arm;
        let (gap_a, gap_b) = (arm.gap_at(a[5]), arm.gap_at(b[5]));
        let tool = arm.tool_at(&b);
        match self.inferred.held {
            Some((h, tool_t_block)) => {
                let w = self.blocks[h].size_m + GRASP_MARGIN_M;
                if gap_a <= w && gap_b > w {
                    // A release: the block stays at the tool's pose.
                    let pose = tool * tool_t_block;
                    self.inferred.release(&tool);
                    let on = self.inferred.supports_of(h, &pose, SUPPORT_TOLERANCE_M);
                    let centre = pose.translation.vector;
                    self.roles[i].gripping = Some(h);
                    self.roles[i].supports.clone_from(&on);
                    self.column_before(i, &centre, |r| r.supports.clone_from(&on));
                    self.open = Some(OpenColumn {
                        centre,
                        role: After::Handled(h),
                    });
                }
            }
            None => {
                if let Some(j) = self.inferred.block_at(&tool, GRASP_DISTANCE_M) {
                    let w = self.blocks[j].size_m + GRASP_MARGIN_M;
                    if gap_a > w && gap_b <= w {
                        let pose = self.inferred.poses[j];
                        let on = self.inferred.supports_of(j, &pose, SUPPORT_TOLERANCE_M);
                        let centre = pose.translation.vector;
                        self.inferred.grasp(j, &tool);
                        self.roles[i].gripping = Some(j);
                        self.roles[i].grasped = Some(j);
                        self.roles[i].handled = Some(j);
                        self.column_before(i, &centre, |r| r.handled = Some(j));
                        self.open = Some(OpenColumn {
                            centre,
                            role: After::Supports(on),
                        });
                    }
                }
            }
        }
    }

    /// The world at the start of move `i`, with its rules.
    fn world_at(&self, i: usize) -> World<'a> {
        let s = &self.standing[self.standing_at[i - 1]];
        let r = &self.roles[i];
        let mut world = World::new(self.env, self.blocks)
            .with_margin(self.margin_m)
            .with_body_names(self.inferred.body_names.clone());
        world.poses.clone_from(&s.poses);
        world.held = s.held;
        world.gripping = r.gripping;
        world.handled = r.handled;
        world.supports.clone_from(&r.supports);
        world
    }

    /// Sweeps move `i`.
    fn sweep_move(&self, i: usize) -> Measured {
        let world = self.world_at(i);
        let (a, b) = (self.ticks[i - 1], self.ticks[i]);
        let nb = self.blocks.len();
        let swept = self.arm.sweep_move(&world, &a, &b);
        let c: &Clearances = &swept.at_states;
        let label = &self.labels[i];
        let contact = c.violation.or(swept.bound.violation).map(|v| Contact {
            keyframe: i,
            label: label.clone(),
            body: world.body_name(v.body),
            other: world.other_name(world.other(v.other)),
            distance_m: v.distance_m,
            required_m: v.required_m,
            ticks: v.ticks.unwrap_or(a.map(Tick::to_f64)),
            description: world.describe(&v),
        });
        let block_clearance_m = (0..nb)
            .map(|j| (world.held.is_none_or(|(h, _)| h != j)).then_some(c.distance_m[j]))
            .collect();
        let fixed_clearance_m = (0..self.env.fixed.len())
            .map(|f| c.distance_m[nb + f])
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
        let margin_nearest = c.margin_nearest.map_or_else(
            || (String::new(), String::new()),
            |(body, kk)| (world.body_name(body), world.other_name(world.other(kk))),
        );
        Measured {
            check: MoveCheck {
                keyframe: i,
                label: label.clone(),
                samples: swept.measured,
                block_clearance_m,
                fixed_clearance_m,
                clearance_m: best,
                nearest,
                margin_clearance_m: c.margin_distance_m,
                margin_nearest,
                margin_bound_m: swept.bound.margin_distance_m,
            },
            contact,
        }
    }

    /// Configurations measured so far.
    pub fn samples(&self) -> usize {
        self.measured
            .iter()
            .flatten()
            .map(|m| m.check.samples)
            .sum()
    }

    /// What the check found: the program is closed and every move not measured yet is
    /// measured.
    pub fn finish(mut self) -> ProgramCheck {
        self.close();
        for i in 1..self.ticks.len() {
            if self.measured[i - 1].is_none() {
                self.measured[i - 1] = Some(self.sweep_move(i));
            }
        }
        let final_poses = self.standing.last().map_or_else(
            || World::new(self.env, self.blocks).poses,
            |s| s.poses.clone(),
        );
        let measured: Vec<Measured> = self.measured.into_iter().flatten().collect();
        ProgramCheck {
            samples: measured.iter().map(|m| m.check.samples).sum(),
            contacts: measured.iter().filter_map(|m| m.contact.clone()).collect(),
            moves: measured.into_iter().map(|m| m.check).collect(),
            grasps: self.grasps,
            final_poses,
            margin_m: self.margin_m,
        }
    }

    /// What the check of the keyframes still to come depends on, besides them, as raw
    /// words for comparison: where the blocks stand, the open column of the last grasp or
    /// release, and the tick vectors since the gripper last moved (a grasp's descent may
    /// reach back over them). Two checkers with equal keys check every continuation
    /// alike.
    pub fn key(&self) -> Vec<u64> {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        let mut k = Vec::new();
        if let Some(s) = self.standing.last() {
            for pose in &s.poses {
                k.extend(bits(pose.translation.vector.as_slice()));
                k.extend(bits(pose.rotation.coords.as_slice()));
            }
            match &s.held {
                Some((h, t)) => {
                    k.push(*h as u64);
                    k.extend(bits(t.translation.vector.as_slice()));
                    k.extend(bits(t.rotation.coords.as_slice()));
                }
                None => k.push(u64::MAX),
            }
        }
        match &self.open {
            Some(o) => {
                k.extend(bits(o.centre.as_slice()));
                match &o.role {
                    After::Handled(h) => k.extend([0, *h as u64]),
                    After::Supports(on) => {
                        k.push(1);
                        k.extend(on.iter().map(|x| match x {
                            Other::Block(i) => *i as u64,
                            Other::Fixed(i) => (1 << 32) + *i as u64,
                            Other::Plane => u64::MAX,
                        }));
                    }
                }
            }
            None => k.push(u64::MAX),
        }
        let n = self.ticks.len();
        let mut first = n.saturating_sub(1);
        while first > 0 && self.ticks[first - 1][5] == self.ticks[first][5] {
            first -= 1;
        }
        k.push((n - first) as u64);
        k.extend(
            self.ticks[first..]
                .iter()
                .flatten()
                .map(|&t| u64::from(t.into())),
        );
        k
    }

    /// Keyframes appended so far.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Whether no keyframe has been appended.
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }
}

/// Checks `program` on `arm` among `blocks` (at their start) and `env`, keeping
/// `margin_m` from scene boxes and other blocks: every commanded state and the motion
/// between them (see the module documentation).
pub fn check_program<A: CheckedArm>(
    arm: &A,
    program: &Program<A::Tick>,
    env: &Environment,
    blocks: &[Block],
    margin_m: f64,
) -> ProgramCheck {
    let mut c = Checker::new(arm, env, blocks, margin_m);
    c.extend(
        program
            .keyframes
            .iter()
            .map(|k| (&k.ticks, k.label.as_str())),
    );
    c.finish()
}
