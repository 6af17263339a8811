//! What the arm must stay clear of, and the state of the blocks it moves.
//!
//! The arm's solids ([`crate::arm_solids`]) and the block it carries are checked against
//! every other block (where it stands at that moment), the fixed boxes of the scene and the
//! mounting plane, each pair by one of three rules ([`World::rule`]):
//! - **the clearance margin** ([`World::margin_m`]): against every scene box and every
//!   block but the ones below, the links, the fingers and the carried block keep at least
//!   the margin;
//! - **contact only** (closer than [`COLLISION_DISTANCE_M`] is a collision): the mounting
//!   plane (the fingers grasp near it), the block being picked up or let go on its descent
//!   and lift ([`World::handled`]), and what the carried block is lifted from or set on
//!   ([`World::supports`]), into which it may press by up to [`CONTACT_ALLOWANCE_M`] (its
//!   checked shape is that much smaller on every side), which covers the quantisation error
//!   of the written ticks;
//! - **not checked**: the fingers against the block they grip or hold (while only the
//!   gripper moves, and while it is carried), and the base against the plane it stands on
//!   and against a scene box whose top is that plane or below it (a deck under the base
//!   supports it; a box reaching above the plane is checked as any other).
//!
//! Nothing checks link against link: the joint limits keep the chain apart.
//!
//! A measurement may be given a slack \[m\]: the most any point of the moving bodies can be
//! from where it is in the measured configuration, over a box of configurations around it
//! ([`crate::sweep`]). Every distance recorded is then lowered by it, so it bounds the
//! whole box from below.

use arm::{Arm, JointAngles};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::distance::distance;
use crate::links::{Link, LinkSolid, arm_solids};
use crate::shape::Shape;

/// Solids closer than this touch: a collision \[m\].
pub const COLLISION_DISTANCE_M: f64 = 1e-6;
/// How far the carried block may press into what it is set on or lifted from \[m\] (see
/// the module documentation).
pub const CONTACT_ALLOWANCE_M: f64 = 0.003;
/// The clearance margin a task keeps unless it sets its own \[m\].
pub const DEFAULT_CLEARANCE_M: f64 = 0.005;
/// The largest clearance margin a task may ask for \[m\].
pub const MAX_CLEARANCE_M: f64 = 0.1;

/// A pair closer than its rule allows, in words: `body` comes `distance_m` from `other`,
/// inside the margin `required_m`, or (where the rule is no contact) strikes it.
pub fn describe_pair(body: &str, other: &str, distance_m: f64, required_m: f64) -> String {
    if required_m > COLLISION_DISTANCE_M {
        format!(
            "{body} comes {:.1} mm from {other}, inside the {:.1} mm clearance margin",
            distance_m.max(0.0) * 1e3,
            required_m * 1e3
        )
    } else {
        format!("{body} strikes {other}")
    }
}

/// A fixed obstacle with a name for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Fixed {
    /// Its name ("box 1", "deck").
    pub name: String,
    /// Its shape.
    pub shape: Shape,
}

impl Fixed {
    /// Whether the box lies at or below the mounting plane z = 0 (its top within
    /// [`COLLISION_DISTANCE_M`] of it or lower): the base, which stands on that plane,
    /// can only touch it from above.
    pub fn below_plane(&self) -> bool {
        self.shape.support(&Vector3::z()).z <= COLLISION_DISTANCE_M
    }
}

/// The fixed surroundings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Environment {
    /// Whether the mounting plane z = 0 is an obstacle (the base stands on it).
    pub mounting_plane: bool,
    /// Fixed boxes (the robot's deck, fixtures).
    pub fixed: Vec<Fixed>,
}

/// A cube the gripper moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Its name.
    pub name: String,
    /// Its edge length \[m\].
    pub size_m: f64,
    /// Its centre at the start \[m\] (axis-aligned with the base frame).
    pub start: Vector3<f64>,
}

/// What the arm can strike.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Other {
    /// A block, by its index.
    Block(usize),
    /// A fixed box, by its index in [`Environment::fixed`].
    Fixed(usize),
    /// The mounting plane.
    Plane,
}

/// A moving body: a solid of the arm or the carried block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Body {
    /// A solid of the arm.
    Link(Link),
    /// The carried block, by its index.
    Carried(usize),
}

/// The blocks at one moment: where each stands, which one is carried, which one the
/// fingers may touch.
#[derive(Debug, Clone, PartialEq)]
pub struct World<'a> {
    /// The surroundings.
    pub env: &'a Environment,
    /// The blocks.
    pub blocks: &'a [Block],
    /// Each block's pose (for the carried block, where it was picked up).
    pub poses: Vec<Isometry3<f64>>,
    /// The carried block and its pose in the tool frame, `tool_T_block`.
    pub held: Option<(usize, Isometry3<f64>)>,
    /// The block the fingers are gripping or letting go (they may touch it).
    pub gripping: Option<usize>,
    /// The block being picked up or let go, on its descent and lift: the arm may come as
    /// close as touching it (no margin).
    pub handled: Option<usize>,
    /// What the carried block is lifted from or set on: it may press into these by
    /// [`CONTACT_ALLOWANCE_M`].
    pub supports: Vec<Other>,
    /// How far the links, the fingers and the carried block keep from every scene box and
    /// every other block \[m\].
    pub margin_m: f64,
    /// A chain arm's bodies' names, by index ([`Link::Body`]), for messages.
    pub body_names: Vec<String>,
}

/// How one pair of a moving body and an obstacle is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Not at all.
    Skip,
    /// Closer than [`COLLISION_DISTANCE_M`] is a collision; `shrunk`: the carried block is
    /// checked with its shape less [`CONTACT_ALLOWANCE_M`] (it rests on this).
    Contact {
        /// Whether the allowance applies.
        shrunk: bool,
    },
    /// Closer than [`World::margin_m`] breaks the clearance margin.
    Margin,
}

/// A pair of bodies closer than their rule allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// The moving body.
    pub body: Body,
    /// What it comes too close to: the index of [`Clearances::distance_m`].
    pub other: usize,
    /// How close it comes \[m\]: a lower bound over what was swept (the carried block's
    /// checked shape where the allowance applies).
    pub distance_m: f64,
    /// How close it may come \[m\]: the margin, or [`COLLISION_DISTANCE_M`].
    pub required_m: f64,
    /// Where it was found \[fractional ticks of servos 1–6\]: a commanded state, or a
    /// configuration between two (its distance there is below `required_m` plus
    /// [`crate::SWEEP_RESOLUTION_M`]); `None` when measured from joint angles.
    pub ticks: Option<[f64; 6]>,
}

/// The smallest distance from the moving bodies to each [`Other`], and what breaks a rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearances {
    /// Per block, then per fixed box, then the plane: the distance \[m\] (the carried
    /// block's true shape; a lower bound over the configurations measured, each lowered by
    /// its slack; starting at the value given to [`Clearances::new`], and pairs farther
    /// than the value so far are not measured).
    pub distance_m: Vec<f64>,
    /// The body nearest each.
    pub nearest: Vec<Option<Body>>,
    /// The smallest distance over the pairs the margin applies to \[m\] (a lower bound,
    /// as `distance_m`; starting at the value given to [`Clearances::new`]).
    pub margin_distance_m: f64,
    /// The pair of `margin_distance_m`: the body and the index of the other.
    pub margin_nearest: Option<(Body, usize)>,
    /// The first pair found closer than its rule allows.
    pub violation: Option<Violation>,
}

impl Clearances {
    /// Every distance starting at `cap_m` (pairs farther than that are not measured).
    pub fn new(world: &World<'_>, cap_m: f64) -> Clearances {
        let n = world.others();
        Clearances {
            distance_m: vec![cap_m; n],
            nearest: vec![None; n],
            margin_distance_m: cap_m,
            margin_nearest: None,
            violation: None,
        }
    }

    /// Takes in what `other` measured: the smaller distances, the first violation.
    pub fn merge(&mut self, other: &Clearances) {
        for k in 0..self.distance_m.len().min(other.distance_m.len()) {
            if other.distance_m[k] < self.distance_m[k] {
                self.distance_m[k] = other.distance_m[k];
                self.nearest[k] = other.nearest[k];
            }
        }
        if other.margin_distance_m < self.margin_distance_m {
            self.margin_distance_m = other.margin_distance_m;
            self.margin_nearest = other.margin_nearest;
        }
        if self.violation.is_none() {
            self.violation = other.violation;
        }
    }
}

/// An axis-aligned bounding box: lowest and highest corner \[m\].
type Bounds = (Vector3<f64>, Vector3<f64>);

/// The axis-aligned bounding box of a shape.
fn bounds(shape: &Shape) -> Bounds {
    let mut lo = Vector3::zeros();
    let mut hi = Vector3::zeros();
    for i in 0..3 {
        let mut e = Vector3::zeros();
        e[i] = 1.0;
        hi[i] = shape.support(&e)[i];
        lo[i] = shape.support(&-e)[i];
    }
    (lo, hi)
}

/// A lower bound on the distance between two shapes from their bounding boxes \[m\].
fn bounds_gap(a: &Bounds, b: &Bounds) -> f64 {
    let mut s = 0.0;
    for i in 0..3 {
        let g = (a.0[i] - b.1[i]).max(b.0[i] - a.1[i]).max(0.0);
        s += g * g;
    }
    s.sqrt()
}

/// A block's box at `pose`, shrunk by `shrink_m` on every side.
fn block_shape(b: &Block, pose: &Isometry3<f64>, shrink_m: f64) -> Shape {
    Shape::Box {
        centre: pose.translation.vector,
        rotation: pose.rotation,
        half_extents: Vector3::repeat((b.size_m / 2.0 - shrink_m).max(b.size_m / 4.0)),
    }
}

/// Whether two blocks, cubes of edge `size_a` and `size_b` \[m\] centred at `a` and `b`
/// (axis-aligned, as a task's blocks stand), cannot both stand there: they overlap by more
/// than [`COLLISION_DISTANCE_M`] across on both horizontal axes and, up the z axis, by
/// more than a carried block may press into what it is set on or lifted from (the
/// allowance by which the check shrinks it, [`CONTACT_ALLOWANCE_M`] or a quarter of its
/// edge). Blocks that touch, side by side or one on another, can.
pub fn blocks_overlap(size_a: f64, a: &Vector3<f64>, size_b: f64, b: &Vector3<f64>) -> bool {
    let reach = (size_a + size_b) / 2.0;
    let pressed = CONTACT_ALLOWANCE_M.min(size_a.max(size_b) / 4.0);
    let depth = |k: usize| reach - (a[k] - b[k]).abs();
    depth(0) > COLLISION_DISTANCE_M && depth(1) > COLLISION_DISTANCE_M && depth(2) > pressed
}

impl<'a> World<'a> {
    /// Every block at its start, nothing carried.
    pub fn new(env: &'a Environment, blocks: &'a [Block]) -> World<'a> {
        World {
            env,
            blocks,
            poses: blocks
                .iter()
                .map(|b| {
                    Isometry3::from_parts(Translation3::from(b.start), UnitQuaternion::identity())
                })
                .collect(),
            held: None,
            gripping: None,
            handled: None,
            supports: Vec::new(),
            margin_m: DEFAULT_CLEARANCE_M,
            body_names: Vec::new(),
        }
    }

    /// The same world naming a chain arm's bodies (by index) in messages.
    pub fn with_body_names(mut self, names: Vec<String>) -> World<'a> {
        self.body_names = names;
        self
    }

    /// The same world keeping `margin_m` from scene boxes and other blocks.
    pub fn with_margin(mut self, margin_m: f64) -> World<'a> {
        self.margin_m = margin_m;
        self
    }

    /// How the pair of `body` and the [`Other`] at index `k` is checked (the module
    /// documentation gives the rules).
    pub fn rule(&self, body: Body, k: usize) -> Rule {
        let held = self.held.map(|(h, _)| h);
        let carried = matches!(body, Body::Carried(_));
        let resting = |o: Other| carried && self.supports.contains(&o);
        match self.other(k) {
            Other::Plane => match body {
                Body::Link(Link::Base) => Rule::Skip,
                _ => Rule::Contact {
                    shrunk: resting(Other::Plane),
                },
            },
            Other::Block(i) => {
                let finger = matches!(body, Body::Link(l) if l.is_finger());
                if held == Some(i) || (finger && self.gripping == Some(i)) {
                    Rule::Skip
                } else if resting(Other::Block(i)) {
                    Rule::Contact { shrunk: true }
                } else if self.handled == Some(i) {
                    Rule::Contact { shrunk: false }
                } else {
                    Rule::Margin
                }
            }
            Other::Fixed(i) => {
                if matches!(body, Body::Link(Link::Base)) && self.env.fixed[i].below_plane() {
                    // The base stands on the mounting plane: a box whose top is that plane
                    // (a deck) or below it supports it, touching from below.
                    Rule::Skip
                } else if resting(Other::Fixed(i)) {
                    Rule::Contact { shrunk: true }
                } else {
                    Rule::Margin
                }
            }
        }
    }

    /// What the block `i` stands on at `pose`: every other block, fixed box or the plane
    /// whose top is within `tolerance_m` of its bottom face and under it.
    pub fn supports_of(&self, i: usize, pose: &Isometry3<f64>, tolerance_m: f64) -> Vec<Other> {
        let me = block_shape(&self.blocks[i], pose, 0.0);
        let (lo, hi) = bounds(&me);
        let under = |s: &Shape| {
            let (slo, shi) = bounds(s);
            (shi.z - lo.z).abs() <= tolerance_m
                && slo.x < hi.x
                && shi.x > lo.x
                && slo.y < hi.y
                && shi.y > lo.y
        };
        let mut out = Vec::new();
        for (k, b) in self.blocks.iter().enumerate() {
            if k != i
                && self.held.is_none_or(|(h, _)| h != k)
                && under(&block_shape(b, &self.poses[k], 0.0))
            {
                out.push(Other::Block(k));
            }
        }
        for (k, f) in self.env.fixed.iter().enumerate() {
            if under(&f.shape) {
                out.push(Other::Fixed(k));
            }
        }
        if self.env.mounting_plane && lo.z.abs() <= tolerance_m {
            out.push(Other::Plane);
        }
        out
    }

    /// How many [`Other`]s there are (blocks, fixed boxes, the plane).
    pub fn others(&self) -> usize {
        self.blocks.len() + self.env.fixed.len() + 1
    }

    /// The [`Other`] at index `k` of [`Clearances::distance_m`].
    pub fn other(&self, k: usize) -> Other {
        let nb = self.blocks.len();
        if k < nb {
            Other::Block(k)
        } else if k < nb + self.env.fixed.len() {
            Other::Fixed(k - nb)
        } else {
            Other::Plane
        }
    }

    /// The name of an [`Other`] or a [`Body`] in messages.
    pub fn other_name(&self, o: Other) -> String {
        match o {
            Other::Block(i) => format!("object `{}`", self.blocks[i].name),
            Other::Fixed(i) => format!("scene box `{}`", self.env.fixed[i].name),
            Other::Plane => "the mounting plane".to_string(),
        }
    }

    /// The name of a moving body in messages.
    pub fn body_name(&self, b: Body) -> String {
        match b {
            Body::Link(Link::Body { index, .. }) => self
                .body_names
                .get(usize::from(index))
                .map_or_else(|| format!("body {index}"), |n| format!("the {n} body")),
            Body::Link(l) => format!("the {}", l.name()),
            Body::Carried(i) => format!("the carried object `{}`", self.blocks[i].name),
        }
    }

    /// The block the tool picks up when it closes at `base_t_tool`: the free block whose
    /// centre is within `reach_m` of the tool point (the nearest).
    pub fn block_at(&self, base_t_tool: &Isometry3<f64>, reach_m: f64) -> Option<usize> {
        let p = base_t_tool.translation.vector;
        self.poses
            .iter()
            .enumerate()
            .filter(|(i, _)| self.held.is_none_or(|(h, _)| h != *i))
            .map(|(i, pose)| (i, (pose.translation.vector - p).norm()))
            .filter(|(_, d)| *d <= reach_m)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Takes block `i` into the gripper at the tool pose `base_t_tool`.
    pub fn grasp(&mut self, i: usize, base_t_tool: &Isometry3<f64>) {
        self.held = Some((i, base_t_tool.inverse() * self.poses[i]));
    }

    /// Lets the carried block go at the tool pose `base_t_tool`: it stays there.
    pub fn release(&mut self, base_t_tool: &Isometry3<f64>) {
        if let Some((i, tool_t_block)) = self.held.take() {
            self.poses[i] = base_t_tool * tool_t_block;
        }
    }

    /// Lowers every entry of `out` to the distance from the arm at `q` \[rad\] with the
    /// finger gap `gap_m` \[m\] (and the carried block) to that [`Other`], where it is
    /// below the entry, and records the first pair closer than its rule allows.
    pub fn measure(&self, arm: &Arm, q: &JointAngles, gap_m: f64, out: &mut Clearances) {
        let (solids, tool) = arm_solids(arm, q, gap_m);
        self.measure_solids(&solids, &tool, 0.0, out);
    }

    /// [`World::measure`] for solids already built (`tool` is their tool frame), every
    /// distance lowered by `slack_m` \[m\]. Pairs whose bounding boxes are farther apart
    /// than both the entry so far and what their rule needs (plus the slack) are skipped:
    /// they can lower nothing and break nothing.
    pub fn measure_solids(
        &self,
        solids: &[LinkSolid],
        tool: &Isometry3<f64>,
        slack_m: f64,
        out: &mut Clearances,
    ) {
        let slacks = vec![slack_m; solids.len()];
        self.measure_solids_each(solids, tool, &slacks, slack_m, out);
    }

    /// [`World::measure_solids`] with a slack of its own for each solid (in the order of
    /// `solids`) and for the carried block \[m\].
    pub fn measure_solids_each(
        &self,
        solids: &[LinkSolid],
        tool: &Isometry3<f64>,
        slacks: &[f64],
        carried_slack_m: f64,
        out: &mut Clearances,
    ) {
        let plane = self.others() - 1;
        let held = self.held.map(|(i, t)| (i, tool * t));
        // The obstacles' shapes and bounds.
        let mut obstacles: Vec<Option<(Shape, Bounds)>> = Vec::with_capacity(plane);
        for (i, b) in self.blocks.iter().enumerate() {
            if held.is_some_and(|(h, _)| h == i) {
                obstacles.push(None);
            } else {
                let s = block_shape(b, &self.poses[i], 0.0);
                obstacles.push(Some((s, bounds(&s))));
            }
        }
        for f in &self.env.fixed {
            obstacles.push(Some((f.shape, bounds(&f.shape))));
        }
        let record = |out: &mut Clearances, body: Body, k: usize, d: f64, checked: f64| {
            let rule = self.rule(body, k);
            if d < out.distance_m[k] {
                out.distance_m[k] = d;
                out.nearest[k] = Some(body);
            }
            let required = match rule {
                Rule::Skip => return,
                Rule::Margin => {
                    if d < out.margin_distance_m {
                        out.margin_distance_m = d;
                        out.margin_nearest = Some((body, k));
                    }
                    // A margin of 0 still forbids touching.
                    self.margin_m.max(COLLISION_DISTANCE_M)
                }
                Rule::Contact { .. } => COLLISION_DISTANCE_M,
            };
            if checked < required && out.violation.is_none() {
                out.violation = Some(Violation {
                    body,
                    other: k,
                    distance_m: checked,
                    required_m: required,
                    ticks: None,
                });
            }
        };
        // `checked`: the carried block's shape less the allowance, for what it rests on.
        let mut visit = |body: Body, shape: &Shape, checked: Option<&Shape>, slack_m: f64| {
            let bb = bounds(shape);
            for (k, o) in obstacles.iter().enumerate() {
                let Some((s, ob)) = o else { continue };
                let rule = self.rule(body, k);
                if rule == Rule::Skip {
                    continue;
                }
                // Nothing to lower, nothing to break.
                let cap = match rule {
                    Rule::Margin => self.margin_m.max(out.margin_distance_m),
                    _ => COLLISION_DISTANCE_M,
                };
                if bounds_gap(&bb, ob) - slack_m >= out.distance_m[k].max(cap) {
                    continue;
                }
                let d = distance(shape, s) - slack_m;
                let c = match (rule, checked) {
                    (Rule::Contact { shrunk: true }, Some(c)) => distance(c, s) - slack_m,
                    _ => d,
                };
                record(out, body, k, d, c);
            }
            if self.env.mounting_plane && self.rule(body, plane) != Rule::Skip {
                let d = bb.0.z.max(0.0) - slack_m;
                let c = match (self.rule(body, plane), checked) {
                    (Rule::Contact { shrunk: true }, Some(c)) => c.lowest_z() - slack_m,
                    _ => shape.lowest_z() - slack_m,
                };
                record(out, body, plane, d, c);
            }
        };
        for (s, &slack_m) in solids.iter().zip(slacks) {
            visit(Body::Link(s.link), &s.shape, None, slack_m);
        }
        if let Some((i, pose)) = held {
            let shape = block_shape(&self.blocks[i], &pose, 0.0);
            let checked = block_shape(&self.blocks[i], &pose, CONTACT_ALLOWANCE_M);
            visit(Body::Carried(i), &shape, Some(&checked), carried_slack_m);
        }
    }

    /// Whether the arm at `q` with the gap `gap_m` keeps every rule (the margin where it
    /// applies, no contact elsewhere); the first pair that does not otherwise.
    pub fn violation(&self, arm: &Arm, q: &JointAngles, gap_m: f64) -> Option<Violation> {
        let mut c = Clearances::new(self, self.margin_m.max(COLLISION_DISTANCE_M));
        self.measure(arm, q, gap_m, &mut c);
        c.violation
    }

    /// A violation in words: "the carried object `red` comes 1.2 mm from scene box `wall`,
    /// inside the 5.0 mm clearance margin", or "the forearm strikes object `green`".
    pub fn describe(&self, v: &Violation) -> String {
        describe_pair(
            &self.body_name(v.body),
            &self.other_name(self.other(v.other)),
            v.distance_m,
            v.required_m,
        )
    }
}
