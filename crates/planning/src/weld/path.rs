//! A pass's commanded path: the seam from its first point to its last, the approach down
//! the wire onto the seam's first state and the retreat up the wire from its last, each a
//! chain of one-tick steps found by [`super::lattice::search`].
//!
//! **Pieces.** A search runs over one open stretch of the seam: a pass whose seam closes
//! on itself or turns back (its chord shorter than half its length, a circle, a U) is cut
//! into the fewest equal pieces that are open, each piece starting at the state where
//! the last ended. The error of a pass is the largest of its pieces'.
//!
//! **Without a chain inside the cone** (a cone too narrow for the ticks somewhere), the
//! seam is searched again with the wire's angle weighed instead, and the pass says so.

use arm::ticks::TickFk;
use nalgebra::Vector3;

use super::job::WeldJob;
use super::lattice::{End, Joints, LatticePath, NoPath, Reference, Start, Stretch, search};
use super::seam::Seam;

/// The largest number of pieces a pass is cut into.
const MAX_PIECES: usize = 8;

/// A pass's seam path and its error.
#[derive(Debug, Clone, PartialEq)]
pub struct SeamPath {
    /// The pieces, in order; each begins with the last one's final state.
    pub pieces: Vec<LatticePath>,
    /// Whether the wire stays inside the job's cone (false: no chain did, and the
    /// wire's angle was weighed instead; always true without a cone).
    pub cone_kept: bool,
}

impl SeamPath {
    /// The path's states, in order, each once.
    pub fn states(&self) -> Vec<Joints> {
        let mut out: Vec<Joints> = Vec::new();
        for p in &self.pieces {
            let skip = usize::from(!out.is_empty());
            out.extend(p.states.iter().skip(skip));
        }
        out
    }

    /// The largest error of its pieces: the best tube the search found \[m\].
    pub fn error_m(&self) -> f64 {
        self.pieces.iter().map(|p| p.error_m).fold(0.0, f64::max)
    }

    /// Tick vectors evaluated.
    pub fn evaluated(&self) -> usize {
        self.pieces.iter().map(|p| p.evaluated).sum()
    }
}

/// The pieces `[s0, s1]` is cut into (see the module documentation).
pub fn pieces(seam: &Seam, s0: f64, s1: f64) -> Vec<(f64, f64)> {
    let open = |a: f64, b: f64| (seam.point(b) - seam.point(a)).norm() >= 0.5 * (b - a);
    let n = (1..=MAX_PIECES)
        .find(|&n| {
            (0..n).all(|k| {
                let (a, b) = cut(s0, s1, n, k);
                open(a, b)
            })
        })
        .unwrap_or(MAX_PIECES);
    (0..n).map(|k| cut(s0, s1, n, k)).collect()
}

fn cut(s0: f64, s1: f64, n: usize, k: usize) -> (f64, f64) {
    let at = |i: usize| s0 + (s1 - s0) * i as f64 / n as f64;
    (at(k), at(k + 1))
}

/// Seeds for the start of a pass: the [`START_SEEDS`] tick vectors nearest the first
/// seam point `node` by its wire tip, the wire inside the cone (or weighed), from the
/// exact search of the box around its fitted pose (3⁵ around the rounded angles, and the
/// wrist roll and pitch each over four and three cone angles, with the first three joints
/// that put the tip on the point): the vectors near the start may form separate islands
/// of the lattice, and each island gets seeds.
pub fn start_seeds(arm: &arm::Arm, job: &WeldJob, node: &super::fit::FitNode) -> Vec<Joints> {
    use arm::ticks::{DirectionTerm, TickBox, TickObjective, ToolAxis};
    let cone = job.cone_rad > 0.0;
    let objective = TickObjective {
        target: node.point.tip,
        stick_out_m: job.stick_out_m,
        line: None,
        direction: DirectionTerm {
            axis: ToolAxis::X,
            reference: node.point.torch.into_inner(),
            weight_m_per_rad: if cone {
                0.0
            } else {
                super::lattice::WIRE_WEIGHT_M_PER_RAD
            },
            limit_rad: if cone { job.cone_rad } else { f64::INFINITY },
        },
    };
    let w = |j: usize, k: f64| -> u8 {
        let t = (k * job.cone_rad / arm.joints[j].rad_per_tick()).ceil() + 2.0;
        t.min(40.0) as u8
    };
    let b = TickBox {
        centre: node.eval.q,
        wrist_half_width: [w(3, 4.0), w(4, 3.0)],
    };
    arm.search_ticks(&objective, &b, START_SEEDS)
        .best
        .iter()
        .map(|c| c.ticks)
        .collect()
}

/// How many seeds [`start_seeds`] gives.
pub const START_SEEDS: usize = 48;

/// The seam path of a pass over `[s0, s1]`, from the tick vectors around `seeds` (near
/// its first point: [`start_seeds`]).
///
/// # Errors
/// [`NoPath`] when even with the wire weighed no chain links the pass.
pub fn seam_path(
    fk: &TickFk,
    job: &WeldJob,
    s0: f64,
    s1: f64,
    seeds: &[Joints],
) -> Result<SeamPath, NoPath> {
    let run = |cone_rad: f64| -> Result<Vec<LatticePath>, NoPath> {
        let mut out: Vec<LatticePath> = Vec::new();
        for (a, b) in pieces(&job.seam, s0, s1) {
            let stretch = Stretch {
                curve: &job.seam,
                s0: a,
                s1: b,
                reference: Reference::Torch(job),
                cone_rad,
                stick_out_m: job.stick_out_m,
                max_error_m: super::lattice::MAX_ERROR_M,
            };
            let start = match out.last().and_then(|p| p.states.last()) {
                Some(t) => Start::At(*t),
                None => Start::Near(seeds.to_vec()),
            };
            out.push(search(fk, &stretch, &start, End::Near)?);
        }
        Ok(out)
    };
    match run(job.cone_rad) {
        Ok(pieces) => Ok(SeamPath {
            pieces,
            cone_kept: true,
        }),
        Err(_) if job.cone_rad > 0.0 => Ok(SeamPath {
            pieces: run(0.0)?,
            cone_kept: false,
        }),
        Err(e) => Err(e),
    }
}

/// The approach line of a seam state: from `length_m` back up its wire down onto its
/// wire tip, as a curve to search along, with the wire's direction.
pub fn approach_line(
    fk: &TickFk,
    job: &WeldJob,
    state: &Joints,
    length_m: f64,
) -> Option<(Seam, Vector3<f64>)> {
    let (tip, wire) = fk.tip_and_wire(state, job.stick_out_m);
    Seam::polyline(vec![tip - wire * length_m, tip]).map(|s| (s, wire))
}

/// The approach onto `first` (the seam's first state) along its wire, from the tick
/// vectors around `seed`; or the retreat from `last` when `retreat` is true. `None`
/// when the length is 0, no chain is found, or the chain is the seam state alone (the
/// move is then made directly).
pub fn leg(
    fk: &TickFk,
    job: &WeldJob,
    state: &Joints,
    length_m: f64,
    seed: Joints,
    retreat: bool,
) -> Option<LatticePath> {
    if length_m <= 0.0 {
        return None;
    }
    let (line, wire) = approach_line(fk, job, state, length_m)?;
    let len = line.length();
    // The retreat runs the same line the other way: from the seam up the wire.
    let line = if retreat {
        Seam::polyline(vec![line.point(len), line.point(0.0)])?
    } else {
        line
    };
    let stretch = Stretch {
        curve: &line,
        s0: 0.0,
        s1: len,
        reference: Reference::Fixed(wire),
        cone_rad: job.cone_rad,
        stick_out_m: job.stick_out_m,
        max_error_m: super::lattice::MAX_ERROR_M,
    };
    let (start, end) = if retreat {
        (Start::At(*state), End::Near)
    } else {
        (Start::Near(vec![seed]), End::At(*state))
    };
    // A leg of one state is the seam state itself: no leg.
    search(fk, &stretch, &start, end)
        .ok()
        .filter(|p| p.states.len() >= 2)
}

/// One seam state of the program as the arm executes it (FK of its written ticks).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PathState {
    /// The pass (from 1).
    pub pass: usize,
    /// The keyframe's time \[s\].
    pub time_s: f64,
    /// Arc length of the seam point nearest the wire tip \[m\].
    pub s_m: f64,
    /// The wire tip's distance from the seam \[m\].
    pub distance_m: f64,
    /// The wire's angle from the torch direction there \[rad\].
    pub wire_rad: f64,
    /// The written ticks, servos 1–6.
    pub ticks: arm::Ticks,
}

/// What the search did on one pass.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PassPathReport {
    /// The pass (from 1).
    pub pass: usize,
    /// The arc lengths of its first and last points \[m\].
    pub s_m: [f64; 2],
    /// The pieces it was searched in.
    pub pieces: usize,
    /// The least error of any chain of steps over the pass, which the path has: the best
    /// tube the ticks allow (the tip distance; plus the weighed wire angle without a
    /// cone) \[m\].
    pub best_tube_m: f64,
    /// Whether the wire stays inside the cone (see [`SeamPath::cone_kept`]).
    pub cone_kept: bool,
    /// Seam states.
    pub states: usize,
    /// Tick vectors evaluated, with the approach's and the retreat's.
    pub evaluated: usize,
    /// The approach's error from its line, when it is a path \[m\].
    pub approach_error_m: Option<f64>,
    /// The retreat's error from its line, when it is a path \[m\].
    pub retreat_error_m: Option<f64>,
}

/// The commanded path of a weld.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathReport {
    /// Every seam state, in order.
    pub states: Vec<PathState>,
    /// Each pass's search.
    pub passes: Vec<PassPathReport>,
    /// The wire tip's distance from the seam over the seam states \[m\].
    pub error_m: super::plan::Spread,
    /// The wire's angle from the torch direction over the seam states \[rad\].
    pub wire_rad: super::plan::Spread,
    /// The widest of the passes' best tubes \[m\].
    pub best_tube_m: f64,
    /// Time of the searches \[s\].
    pub search_s: f64,
}

impl PathReport {
    /// The seam states of `program` (its `seam N` keyframes) measured by FK of their
    /// ticks, with the passes' searches.
    pub fn of(
        arm: &arm::Arm,
        job: &WeldJob,
        program: &program::Program,
        passes: Vec<PassPathReport>,
        search_s: f64,
    ) -> PathReport {
        let mut states = Vec::new();
        let mut pass = 0;
        let mut in_seam = false;
        for k in &program.keyframes {
            if super::verdict::seam_index(&k.label).is_none() {
                in_seam = false;
                continue;
            }
            let in_seam_before = in_seam;
            if !in_seam {
                pass += 1;
                in_seam = true;
            }
            let after = in_seam_before.then(|| {
                states
                    .iter()
                    .filter(|s: &&PathState| s.pass == pass)
                    .map(|s| s.s_m)
                    .fold(f64::NEG_INFINITY, f64::max)
            });
            let m = super::verdict::measure(arm, job, &k.ticks, after);
            states.push(PathState {
                pass,
                time_s: k.time_s,
                s_m: m.s_m,
                distance_m: m.distance_m,
                wire_rad: m.wire_rad,
                ticks: k.ticks,
            });
        }
        PathReport {
            error_m: super::plan::Spread::of(states.iter().map(|s| s.distance_m)),
            wire_rad: super::plan::Spread::of(states.iter().map(|s| s.wire_rad)),
            best_tube_m: passes.iter().map(|p| p.best_tube_m).fold(0.0, f64::max),
            states,
            passes,
            search_s,
        }
    }
}
