//! The weld path on the tick lattice: the arm executes integer ticks, so what is welded is
//! the chain of tick vectors the servos are commanded through, and that chain is planned
//! directly.
//!
//! **The model of the commanded path** (stated once, here; `program::commanded_states`
//! implements it): between two keyframes every servo's command moves linearly, all
//! arriving together, rounded to the nearest tick. When no servo changes by more than one
//! tick between two keyframes (a *step*), the commanded states between them are the two
//! keyframes themselves. A path of steps is therefore exactly what the servos are
//! commanded through, row by row, and the planner writes every state of the path as a
//! keyframe.
//!
//! **The search.** A tick vector is judged on a stretch of a curve (a piece of the seam,
//! or an approach line): its wire tip's distance from the stretch, and its wire's angle
//! from the reference direction at the nearest point, which must lie inside the cone (or,
//! without one, weighs [`WIRE_WEIGHT_M_PER_RAD`]). A path starts within its error of the
//! stretch's first point (or at a given vector) and ends within it of the last point (or
//! at a given vector); its error is the largest over its states. The path of least error
//! (the minimax, by a bottleneck Dijkstra search that evaluates vectors as it reaches
//! them), then of least summed error among those, each state charged the least error
//! more (no detour through states nearer the seam pays), is taken. The search is exact over the
//! vectors linked by steps to the start's: the start's candidates are flooded out to at
//! least the error found.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, VecDeque};
use std::hash::{BuildHasherDefault, Hasher};

use arm::JOINT_COUNT;
use arm::ticks::TickFk;
use nalgebra::Vector3;

use super::seam::Seam;

/// Ticks of servos 1–5.
pub type Joints = [u8; JOINT_COUNT];

/// Without a cone, one millimetre of tip error weighs as much as 0.1 rad of wire angle
/// (as the keyframe quantisation has always weighed them).
pub const WIRE_WEIGHT_M_PER_RAD: f64 = 0.01;

/// The 3⁵ − 1 steps: every servo by at most one tick.
fn steps() -> Vec<[i8; JOINT_COUNT]> {
    (1..3usize.pow(JOINT_COUNT as u32))
        .map(|code| {
            let mut c = code;
            std::array::from_fn(|_| {
                let v = (c % 3) as i8;
                c /= 3;
                // 0, 1, 2 → 0, 1, −1 (code 0, all zero, is left out).
                if v == 2 { -1 } else { v }
            })
        })
        .collect()
}

/// The direction the wire should have along a stretch.
#[derive(Debug, Clone, Copy)]
pub enum Reference<'a> {
    /// The job's torch direction at the nearest seam point.
    Torch(&'a super::job::WeldJob),
    /// One direction (an approach or a retreat along the wire).
    Fixed(Vector3<f64>),
}

/// A stretch of a curve and how a tick vector is judged on it.
#[derive(Debug, Clone, Copy)]
pub struct Stretch<'a> {
    /// The curve (the seam, or an approach line).
    pub curve: &'a Seam,
    /// The stretch runs from this arc length ...
    pub s0: f64,
    /// ... to this one, in the direction of travel (`s1 ≥ s0`).
    pub s1: f64,
    /// The wire's direction.
    pub reference: Reference<'a>,
    /// The wire may deviate this far from it \[rad\]; 0: no cone, the angle is weighed.
    pub cone_rad: f64,
    /// Grip point → wire tip \[m\].
    pub stick_out_m: f64,
    /// No path with a larger error is looked for \[m\]: the bound on the search's work
    /// when the end is not linked to the start at all.
    pub max_error_m: f64,
}

/// The default [`Stretch::max_error_m`] \[m\]: ten times what the servos' ticks allow on
/// the examples, far beyond any useful weld.
pub const MAX_ERROR_M: f64 = 0.02;

/// A tick vector as judged on a stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judged {
    /// The error a path is minimised by: the tip distance, plus the weighed wire angle
    /// without a cone \[m\].
    pub cost: f64,
    /// The wire tip's distance from the stretch \[m\].
    pub distance_m: f64,
    /// The wire's angle from the reference direction \[rad\].
    pub wire_rad: f64,
    /// The arc length of the nearest point \[m\].
    pub s_m: f64,
    /// The wire tip \[m\].
    pub tip: Vector3<f64>,
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

impl Stretch<'_> {
    /// `ticks` judged here; `None` when the wire leaves the cone.
    pub fn judge(&self, fk: &TickFk, ticks: &Joints) -> Option<Judged> {
        let (tip, wire) = fk.tip_and_wire(ticks, self.stick_out_m);
        let (s_m, distance_m) = self.curve.nearest_between(&tip, self.s0, self.s1);
        let reference = match self.reference {
            Reference::Torch(job) => job.torch_at(s_m).into_inner(),
            Reference::Fixed(d) => d,
        };
        let wire_rad = angle_between(&wire, &reference);
        let cost = if self.cone_rad > 0.0 {
            if wire_rad > self.cone_rad {
                return None;
            }
            distance_m
        } else {
            distance_m + WIRE_WEIGHT_M_PER_RAD * wire_rad
        };
        Some(Judged {
            cost,
            distance_m,
            wire_rad,
            s_m,
            tip,
        })
    }

    fn first_point(&self) -> Vector3<f64> {
        self.curve.point(self.s0)
    }

    fn last_point(&self) -> Vector3<f64> {
        self.curve.point(self.s1)
    }
}

/// Where a path begins.
#[derive(Debug, Clone)]
pub enum Start {
    /// Near the stretch's first point: the vectors around these (each one's 5⁵
    /// neighbourhood) begin the flood of candidates.
    Near(Vec<Joints>),
    /// At this vector.
    At(Joints),
}

/// Where a path ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// Near the stretch's last point.
    Near,
    /// At this vector.
    At(Joints),
}

/// A planned path of steps.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticePath {
    /// The tick vectors, in order; consecutive ones differ by one step.
    pub states: Vec<Joints>,
    /// How each is judged.
    pub judged: Vec<Judged>,
    /// The path's error: the largest cost over its states and of its ends from the
    /// stretch's end points \[m\].
    pub error_m: f64,
    /// Tick vectors evaluated.
    pub evaluated: usize,
}

/// Why no path was found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NoPath {
    /// No vector near the start keeps the wire inside the cone.
    #[error("no tick vector near the start keeps the wire inside the cone")]
    NoStart,
    /// The start is linked to no vector near the end (within the stretch's largest error).
    #[error("no chain of one-tick steps inside the cone links the start to the end")]
    Unlinked,
}

#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 ^= self.0 >> 32;
    }
}

fn key(t: &Joints) -> u64 {
    t.iter().fold(0u64, |k, &v| (k << 8) | u64::from(v))
}

/// The vectors met so far, each judged once.
struct Store<'a> {
    fk: &'a TickFk<'a>,
    stretch: &'a Stretch<'a>,
    lo: Joints,
    hi: Joints,
    ids: HashMap<u64, u32, BuildHasherDefault<KeyHasher>>,
    ticks: Vec<Joints>,
    judged: Vec<Option<Judged>>,
}

impl<'a> Store<'a> {
    fn new(fk: &'a TickFk<'a>, stretch: &'a Stretch<'a>) -> Store<'a> {
        let arm = fk.arm();
        Store {
            fk,
            stretch,
            lo: std::array::from_fn(|j| arm.joints[j].servo.min),
            hi: std::array::from_fn(|j| arm.joints[j].servo.max),
            ids: HashMap::default(),
            ticks: Vec::new(),
            judged: Vec::new(),
        }
    }

    fn id(&mut self, t: &Joints) -> u32 {
        let n = self.ticks.len() as u32;
        let id = *self.ids.entry(key(t)).or_insert(n);
        if id == n {
            self.ticks.push(*t);
            self.judged.push(self.stretch.judge(self.fk, t));
        }
        id
    }

    /// The neighbour of `t` by `d`, inside the servos' limits.
    fn neighbour(&self, t: &Joints, d: &[i8; JOINT_COUNT]) -> Option<Joints> {
        let mut out = *t;
        for j in 0..JOINT_COUNT {
            let v = i16::from(t[j]) + i16::from(d[j]);
            if v < i16::from(self.lo[j]) || v > i16::from(self.hi[j]) {
                return None;
            }
            out[j] = v as u8;
        }
        Some(out)
    }
}

/// A non-negative f64 as an ordered integer (the bit patterns of non-negative floats
/// order as the floats do).
fn ord(x: f64) -> u64 {
    x.max(0.0).to_bits()
}

/// The path of least error along `stretch` from `start` to `end`.
///
/// # Errors
/// [`NoPath`] when no vector near the start is inside the cone, or none is linked to the
/// end.
pub fn search(
    fk: &TickFk,
    stretch: &Stretch,
    start: &Start,
    end: End,
) -> Result<LatticePath, NoPath> {
    let offsets = steps();
    let mut store = Store::new(fk, stretch);
    let p0 = stretch.first_point();
    let p1 = stretch.last_point();
    let start_key = |j: &Judged| j.cost.max((j.tip - p0).norm());
    let end_key = |t: &Joints, j: &Judged| match end {
        End::Near => (j.tip - p1).norm(),
        End::At(e) => {
            if *t == e {
                0.0
            } else {
                f64::INFINITY
            }
        }
    };
    // The start's candidates: flooded out to `rho`, widened until the error found lies
    // within it (then every vector that could begin a better path was a candidate).
    let mut rho = match start {
        Start::Near(_) => 0.002,
        Start::At(_) => f64::INFINITY,
    };
    loop {
        let seeds: Vec<(u32, f64)> = match start {
            Start::At(t) => {
                let id = store.id(t);
                match store.judged[id as usize] {
                    Some(j) => vec![(id, j.cost)],
                    None => Vec::new(),
                }
            }
            Start::Near(around) => flood(&mut store, around, &offsets, rho, &start_key),
        };
        if seeds.is_empty() {
            if matches!(start, Start::Near(_)) && rho < 0.05 {
                rho *= 2.0;
                continue;
            }
            return Err(NoPath::NoStart);
        }
        let Some(error_m) = bottleneck(&mut store, &seeds, &offsets, &end_key) else {
            return Err(NoPath::Unlinked);
        };
        if error_m > rho {
            rho = error_m * (1.0 + 1e-9);
            continue;
        }
        let states = least_sum(&mut store, &seeds, &offsets, &end_key, error_m);
        if states.is_empty() {
            return Err(NoPath::Unlinked);
        }
        let judged: Vec<Judged> = states
            .iter()
            .filter_map(|&id| store.judged[id as usize])
            .collect();
        return Ok(LatticePath {
            states: states.iter().map(|&id| store.ticks[id as usize]).collect(),
            judged,
            error_m,
            evaluated: store.ticks.len(),
        });
    }
}

/// Every vector linked by steps to the neighbourhoods of `around` whose start key is at
/// most `rho`, with that key.
fn flood(
    store: &mut Store,
    around: &[Joints],
    offsets: &[[i8; JOINT_COUNT]],
    rho: f64,
    start_key: &impl Fn(&Judged) -> f64,
) -> Vec<(u32, f64)> {
    let mut seen = std::collections::HashSet::new();
    let mut queue = VecDeque::new();
    let mut out = Vec::new();
    let mut visit = |store: &mut Store, t: Joints, queue: &mut VecDeque<u32>| {
        let id = store.id(&t);
        if !seen.insert(id) {
            return;
        }
        if let Some(j) = store.judged[id as usize] {
            let k = start_key(&j);
            if k <= rho {
                out.push((id, k));
                queue.push_back(id);
            }
        }
    };
    // Every vector within two ticks of each given one (5⁵ of them) may begin the flood.
    for t in around {
        for code in 0..5usize.pow(JOINT_COUNT as u32) {
            let mut c = code;
            let d: [i8; JOINT_COUNT] = std::array::from_fn(|_| {
                let v = (c % 5) as i8 - 2;
                c /= 5;
                v
            });
            if let Some(n) = store.neighbour(t, &d) {
                visit(store, n, &mut queue);
            }
        }
    }
    while let Some(id) = queue.pop_front() {
        let t = store.ticks[id as usize];
        for d in offsets {
            if let Some(n) = store.neighbour(&t, d) {
                visit(store, n, &mut queue);
            }
        }
    }
    out
}

/// How far the wire tip may fall back along the stretch behind the furthest point it has
/// reached \[m\] (that furthest point taken on a grid of [`PROGRESS_GRID_M`]): a path
/// advances along the seam, welding no part of it twice.
pub const FALL_BACK_M: f64 = 0.003;

/// The grid the furthest point reached is taken on \[m\].
pub const PROGRESS_GRID_M: f64 = 0.00025;

/// Search states: a vector (its store id) with the furthest point reached so far, in
/// grid steps from the stretch's start.
#[derive(Default)]
struct Walk {
    ids: HashMap<u64, u32, BuildHasherDefault<KeyHasher>>,
    vector: Vec<u32>,
    reached: Vec<u32>,
}

impl Walk {
    fn id(&mut self, vector: u32, reached: u32) -> u32 {
        let n = self.vector.len() as u32;
        let id = *self
            .ids
            .entry((u64::from(vector) << 32) | u64::from(reached))
            .or_insert(n);
        if id == n {
            self.vector.push(vector);
            self.reached.push(reached);
        }
        id
    }
}

/// Per vector, the least furthest point of its states expanded so far: a state is
/// dominated by an expanded one of the same vector reached no further on (states are
/// expanded in order of their error, and falling back is judged from the furthest point).
#[derive(Default)]
struct Expanded(HashMap<u32, u32, BuildHasherDefault<KeyHasher>>);

impl Expanded {
    /// Whether a state of `vector` reached to `reached` is not dominated; it is then
    /// recorded.
    fn first_at(&mut self, vector: u32, reached: u32) -> bool {
        let least = self.0.entry(vector).or_insert(u32::MAX);
        if reached >= *least {
            return false;
        }
        *least = reached;
        true
    }
}

/// The grid step of arc length `s` on `stretch`.
fn grid(stretch: &Stretch, s: f64) -> u32 {
    ((s - stretch.s0).max(0.0) / PROGRESS_GRID_M).floor() as u32
}

/// The furthest point after moving onto a vector at arc length `s` from `reached`, or
/// `None` when that falls back too far.
fn advance(stretch: &Stretch, reached: u32, s: f64) -> Option<u32> {
    let furthest = stretch.s0 + f64::from(reached) * PROGRESS_GRID_M;
    (s >= furthest - FALL_BACK_M).then(|| reached.max(grid(stretch, s)))
}

/// Calls `f` with every successor of the walk's state (`t`, reached to `reached`): each
/// neighbour by a step, inside the cone, its tip not falling back too far, as its walk
/// state, its judgement and the number of walk states so far.
fn successors(
    store: &mut Store,
    walk: &mut Walk,
    offsets: &[[i8; JOINT_COUNT]],
    t: &Joints,
    reached: u32,
    mut f: impl FnMut(u32, Judged, usize),
) {
    let stretch = *store.stretch;
    for d in offsets {
        let Some(n) = store.neighbour(t, d) else {
            continue;
        };
        let nid = store.id(&n);
        let Some(j) = store.judged[nid as usize] else {
            continue;
        };
        let Some(r) = advance(&stretch, reached, j.s_m) else {
            continue;
        };
        let nw = walk.id(nid, r);
        f(nw, j, walk.vector.len());
    }
}

/// The least error of a path from `seeds` (each with its start key) to a vector whose
/// end key is finite (bottleneck Dijkstra over the walk's states); `None` when no path
/// reaches one.
fn bottleneck(
    store: &mut Store,
    seeds: &[(u32, f64)],
    offsets: &[[i8; JOINT_COUNT]],
    end_key: &impl Fn(&Joints, &Judged) -> f64,
) -> Option<f64> {
    let stretch = *store.stretch;
    let mut walk = Walk::default();
    let mut best: Vec<f64> = Vec::new();
    let mut heap = BinaryHeap::new();
    let grow = |best: &mut Vec<f64>, n: usize| {
        if best.len() < n {
            best.resize(n, f64::INFINITY);
        }
    };
    for &(id, k) in seeds {
        let Some(j) = store.judged[id as usize] else {
            continue;
        };
        let w = walk.id(id, grid(&stretch, j.s_m));
        grow(&mut best, w as usize + 1);
        if k < best[w as usize] {
            best[w as usize] = k;
            heap.push(Reverse((ord(k), w)));
        }
    }
    let mut finish = f64::INFINITY;
    let mut expanded = Expanded::default();
    while let Some(Reverse((kb, w))) = heap.pop() {
        let k = f64::from_bits(kb);
        if k > best[w as usize] {
            continue;
        }
        if k >= finish {
            break;
        }
        let (id, reached) = (walk.vector[w as usize], walk.reached[w as usize]);
        // A state of the same vector reached no further on, with no more error, was
        // expanded already: everything this one leads to, that one led to.
        if !expanded.first_at(id, reached) {
            continue;
        }
        let t = store.ticks[id as usize];
        if let Some(j) = store.judged[id as usize] {
            finish = finish.min(k.max(end_key(&t, &j)));
        }
        successors(store, &mut walk, offsets, &t, reached, |nw, j, n| {
            grow(&mut best, n);
            let nk = k.max(j.cost);
            if nk <= stretch.max_error_m && nk < best[nw as usize] {
                best[nw as usize] = nk;
                heap.push(Reverse((ord(nk), nw)));
            }
        });
    }
    finish.is_finite().then_some(finish)
}

/// Among the paths of error at most `error_m`, the one of least summed cost, each state
/// charged `error_m` more (so that a detour through states nearer the seam never pays:
/// a path is at most twice as long as the shortest within the error), by Dijkstra over
/// the walk's states within it, as store ids.
fn least_sum(
    store: &mut Store,
    seeds: &[(u32, f64)],
    offsets: &[[i8; JOINT_COUNT]],
    end_key: &impl Fn(&Joints, &Judged) -> f64,
    error_m: f64,
) -> Vec<u32> {
    let stretch = *store.stretch;
    let within = |j: &Judged| j.cost <= error_m;
    let step_m = error_m;
    let mut walk = Walk::default();
    let mut dist: Vec<f64> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    let grow = |dist: &mut Vec<f64>, parent: &mut Vec<u32>, n: usize| {
        if dist.len() < n {
            dist.resize(n, f64::INFINITY);
            parent.resize(n, u32::MAX);
        }
    };
    let mut heap = BinaryHeap::new();
    for &(id, k) in seeds {
        let Some(j) = store.judged[id as usize] else {
            continue;
        };
        let w = walk.id(id, grid(&stretch, j.s_m));
        grow(&mut dist, &mut parent, walk.vector.len());
        let c = j.cost + step_m;
        if k <= error_m && within(&j) && c < dist[w as usize] {
            dist[w as usize] = c;
            heap.push(Reverse((ord(c), w)));
        }
    }
    let mut goal = None;
    let mut expanded = Expanded::default();
    while let Some(Reverse((db, w))) = heap.pop() {
        let d0 = f64::from_bits(db);
        if d0 > dist[w as usize] {
            continue;
        }
        let (id, reached) = (walk.vector[w as usize], walk.reached[w as usize]);
        if !expanded.first_at(id, reached) {
            continue;
        }
        let t = store.ticks[id as usize];
        if let Some(j) = store.judged[id as usize]
            && end_key(&t, &j) <= error_m
        {
            goal = Some(w);
            break;
        }
        successors(store, &mut walk, offsets, &t, reached, |nw, j, n| {
            if !within(&j) {
                return;
            }
            grow(&mut dist, &mut parent, n);
            let nd = d0 + j.cost + step_m;
            if nd < dist[nw as usize] {
                dist[nw as usize] = nd;
                parent[nw as usize] = w;
                heap.push(Reverse((ord(nd), nw)));
            }
        });
    }
    let mut path = Vec::new();
    let mut at = goal;
    while let Some(w) = at {
        path.push(walk.vector[w as usize]);
        at = (parent[w as usize] != u32::MAX).then_some(parent[w as usize]);
    }
    path.reverse();
    path
}
