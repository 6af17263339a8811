//! What the arm must stay clear of, and the state of the blocks it moves.
//!
//! The arm's solids ([`crate::arm_solids`]) and the block it carries are checked against
//! every other block (where it stands at that moment), the fixed boxes of the scene and the
//! mounting plane. Contacts that grasping makes are not collisions: the fingers may touch
//! the block they grip (while only the gripper moves) or hold, and the carried block may
//! press into what it is set on by up to [`CONTACT_ALLOWANCE_M`] (its checked shape is that
//! much smaller on every side), which covers the quantisation error of the written ticks.
//! Nothing checks link against link: the joint limits keep the chain apart.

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

/// A fixed obstacle with a name for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Fixed {
    /// Its name ("box 1", "deck").
    pub name: String,
    /// Its shape.
    pub shape: Shape,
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
}

/// The smallest distance from the moving bodies to each [`Other`].
#[derive(Debug, Clone, PartialEq)]
pub struct Clearances {
    /// Per block, then per fixed box, then the plane: the distance \[m\] (capped at the
    /// value it started at; the carried block's true distance, 0 where it presses into its
    /// support within the allowance).
    pub distance_m: Vec<f64>,
    /// The body nearest each.
    pub nearest: Vec<Option<Body>>,
    /// The first contact measured: the body and the index of what it touches.
    pub contact: Option<(Body, usize)>,
}

impl Clearances {
    /// Every distance starting at `cap_m` (pairs farther than that are not measured).
    pub fn new(world: &World<'_>, cap_m: f64) -> Clearances {
        let n = world.others();
        Clearances {
            distance_m: vec![cap_m; n],
            nearest: vec![None; n],
            contact: None,
        }
    }

    /// The first pair measured closer than [`COLLISION_DISTANCE_M`] (for the carried
    /// block: its shape less the contact allowance), if any.
    pub fn collision(&self) -> Option<(Body, usize)> {
        self.contact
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
        }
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
    /// below the entry. Pairs whose bounding boxes are already farther apart are skipped.
    pub fn measure(&self, arm: &Arm, q: &JointAngles, gap_m: f64, out: &mut Clearances) {
        let (solids, tool) = arm_solids(arm, q, gap_m);
        self.measure_solids(&solids, &tool, out);
    }

    /// [`World::measure`] for solids already built (`tool` is their tool frame).
    pub fn measure_solids(
        &self,
        solids: &[LinkSolid; 9],
        tool: &Isometry3<f64>,
        out: &mut Clearances,
    ) {
        let nb = self.blocks.len();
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
        // `checked`: the shape contacts are judged by (the carried block's is smaller).
        let mut visit = |body: Body,
                         shape: &Shape,
                         checked: &Shape,
                         skip_block: Option<usize>,
                         plane_ok: bool| {
            let bb = bounds(shape);
            for (k, o) in obstacles.iter().enumerate() {
                let Some((s, ob)) = o else { continue };
                if k < nb && skip_block == Some(k) {
                    continue;
                }
                // Farther than the distance already found, and too far to touch.
                if bounds_gap(&bb, ob) >= out.distance_m[k].max(COLLISION_DISTANCE_M) {
                    continue;
                }
                let d = distance(shape, s);
                if d < out.distance_m[k] {
                    out.distance_m[k] = d;
                    out.nearest[k] = Some(body);
                }
                if d < COLLISION_DISTANCE_M
                    && out.contact.is_none()
                    && (checked == shape || distance(checked, s) < COLLISION_DISTANCE_M)
                {
                    out.contact = Some((body, k));
                }
            }
            if plane_ok && self.env.mounting_plane {
                let d = bb.0.z.max(0.0);
                if d < out.distance_m[plane] {
                    out.distance_m[plane] = d;
                    out.nearest[plane] = Some(body);
                }
                if checked.lowest_z() < COLLISION_DISTANCE_M && out.contact.is_none() {
                    out.contact = Some((body, plane));
                }
            }
        };
        let touching = held.map(|(h, _)| h).or(self.gripping);
        for s in solids {
            // The base stands on the mounting plane.
            let plane_ok = s.link != Link::Base;
            let skip = if s.link.is_finger() { touching } else { None };
            visit(Body::Link(s.link), &s.shape, &s.shape, skip, plane_ok);
        }
        if let Some((i, pose)) = held {
            let shape = block_shape(&self.blocks[i], &pose, 0.0);
            let checked = block_shape(&self.blocks[i], &pose, CONTACT_ALLOWANCE_M);
            visit(Body::Carried(i), &shape, &checked, None, true);
        }
    }

    /// Whether the arm at `q` with the gap `gap_m` touches nothing (every distance at
    /// least [`COLLISION_DISTANCE_M`]); the first contact otherwise.
    pub fn contact(&self, arm: &Arm, q: &JointAngles, gap_m: f64) -> Option<(Body, Other)> {
        let mut c = Clearances::new(self, COLLISION_DISTANCE_M);
        self.measure(arm, q, gap_m, &mut c);
        c.collision().map(|(b, k)| (b, self.other(k)))
    }
}
