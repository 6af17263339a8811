//! The ticks of the seam keyframes: per point an exact search over a declared box of
//! tick vectors ([`arm::ticks`]), then one candidate per point chosen along each pass by
//! dynamic programming ([`crate::ticks::chain`]).
//!
//! **Objective** of a tick vector at a seam point (FK of the ticks): the wire tip's
//! distance from the seam point plus a weight on the wire's angle from the torch
//! direction, 0.01 m/rad without a cone (1 mm per 5.7°, as the earlier quantisation) and
//! 0 with one (the cone is the requirement: the wire must stay inside it).
//!
//! **Box**: around the fitted pose, the 3⁵ neighbourhood of its rounded ticks plus, for
//! each wrist roll and pitch tick within ±2 of its rounded ticks (without a cone) or
//! within ±(⌈k · cone / rad per tick⌉ + 2) with k = 4 for the roll and 3 for the pitch
//! (with one, at most ±40), the bracketing ticks of the closed-form base, shoulder and
//! elbow angles that put the tip exactly on the seam point. The wire's direction depends
//! on all five joints: a wrist roll of several cone angles, made up for by the others,
//! still leaves the wire inside the cone, and the best ticks lie there (with ±(cone + 2
//! ticks) the examples' cone seams had 7 and 7 points over 0.5 mm; now 4 and 2, and a
//! brute force over ±8 ticks of base, shoulder and elbow, ±24 of roll and ±16 of pitch
//! finds nothing better at the worst points).
//! Without a cone, only candidates whose tip error is at most that of the earlier 3⁵
//! quantisation are kept, so no point is ever worse than before.
//!
//! **Along a pass** the [`KEEP`] best candidates per point enter a DP whose cost is the sum
//! of the programmed errors plus, between neighbours, the largest distance of the wire
//! tip from the seam while the servos move linearly in ticks; both are charged
//! [`OVER_TOLERANCE_WEIGHT`] times more beyond the job's tolerance, and a keyframe
//! beyond the tolerance is not taken at all where its point has a candidate within it,
//! nor one worse than the lattice bound where none is (the keyframes are the programme's
//! promise; the motion between them comes second).

use arm::ticks::{DirectionTerm, TickBox, TickCandidate, TickObjective, ToolAxis};
use arm::{Arm, JOINT_COUNT};
use nalgebra::Vector3;
use rayon::prelude::*;

use super::fit::FitNode;
use super::job::WeldJob;
use super::pose::wire_of;
use crate::ticks::{choose, interpolated_ticks};

/// Candidates per point kept for the DP.
pub const KEEP: usize = 6;

/// Extra weight on any error beyond the tolerance (so the DP first keeps within it).
pub const OVER_TOLERANCE_WEIGHT: f64 = 10.0;

/// The cost of a keyframe beyond the tolerance where another candidate of that point is
/// within it, or beyond the best candidate where none is \[m\]: more than any motion
/// between neighbours can cost, so a keyframe is never programmed beyond the tolerance
/// when its searched box holds ticks within it, and at the lattice bound when it does not.
const OUT_OF_TOLERANCE_M: f64 = 1.0;

/// Samples per keyframe segment for the tick-interpolated error.
const SEGMENT_SAMPLES: usize = 8;

/// What the ticks of one seam keyframe achieve.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ProgrammedPoint {
    /// The ticks chosen (servos 1–5).
    pub ticks: [u8; JOINT_COUNT],
    /// Wire tip to seam point for the continuous (fitted) angles \[m\].
    pub continuous_tip_error_m: f64,
    /// Wire tip to seam point for the ticks \[m\].
    pub programmed_tip_error_m: f64,
    /// Wire angle from the torch direction for the ticks \[rad\].
    pub programmed_wire_angle_rad: f64,
    /// The least tip error of any member of the searched box (the lattice bound) \[m\].
    pub lattice_bound_m: f64,
    /// Largest wire-tip distance from the seam while the servos move to the next seam
    /// keyframe of the pass, linearly in ticks \[m\] (0 at a pass's last point).
    pub interpolated_tip_error_m: f64,
    /// Members of the searched box.
    pub box_members: usize,
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The objective at `node` (see the module documentation).
pub fn objective(job: &WeldJob, node: &FitNode) -> TickObjective {
    let cone = job.cone_rad > 0.0;
    TickObjective {
        target: node.point.tip,
        stick_out_m: job.stick_out_m,
        line: None,
        direction: DirectionTerm {
            axis: ToolAxis::X,
            reference: node.point.torch.into_inner(),
            weight_m_per_rad: if cone { 0.0 } else { 0.01 },
            limit_rad: if cone { job.cone_rad } else { f64::INFINITY },
        },
    }
}

/// How many cone angles the wrist roll and pitch may turn (see the module documentation).
const WIDEN: [f64; 2] = [4.0, 3.0];

/// The box searched at `node` (see the module documentation).
pub fn tick_box(arm: &Arm, job: &WeldJob, node: &FitNode) -> TickBox {
    let w = |j: usize| -> u8 {
        if job.cone_rad > 0.0 {
            let t = (WIDEN[j - 3] * job.cone_rad / arm.joints[j].rad_per_tick()).ceil() + 2.0;
            t.min(40.0) as u8 // 25 (roll) and 19 (pitch) for 5° on the nominal arm
        } else {
            2
        }
    };
    TickBox {
        centre: node.eval.q,
        wrist_half_width: [w(3), w(4)],
    }
}

/// The earlier quantisation: the best of the 3⁵ around the rounded angles (tip distance
/// plus 0.01 m/rad on the wire angle from the fitted wire).
pub fn best_of_neighbourhood(arm: &Arm, job: &WeldJob, node: &FitNode) -> [u8; JOINT_COUNT] {
    let tip = node.point.tip;
    let wire = node.point.wire(node.x[1], node.x[2]).into_inner();
    let l = job.stick_out_m;
    arm.quantize_best_by_pose(&node.eval.q, |t| {
        let x_t = t.rotation * Vector3::x();
        let p = t.translation.vector + x_t * l;
        (p - tip).norm() + 0.01 * angle_between(&x_t, &wire)
    })
    .ticks
}

/// One point's candidates for the DP and its lattice bound.
struct PointCandidates {
    list: Vec<TickCandidate>,
    lattice_bound_m: f64,
    members: usize,
}

fn candidates(arm: &Arm, job: &WeldJob, node: &FitNode) -> PointCandidates {
    let o = objective(job, node);
    let s = arm.search_ticks(&o, &tick_box(arm, job, node), KEEP);
    // The lattice bound: the least tip error in the box. With a cone the objective is the
    // tip error itself; without, the wire's weight is dropped for a second search.
    let lattice_bound_m = if o.direction.weight_m_per_rad == 0.0 {
        s.best.first().map_or(f64::INFINITY, |c| c.tip_error_m)
    } else {
        let tip_only = TickObjective {
            direction: DirectionTerm {
                weight_m_per_rad: 0.0,
                ..o.direction
            },
            ..o
        };
        arm.search_ticks(&tip_only, &tick_box(arm, job, node), 1)
            .best
            .first()
            .map_or(f64::INFINITY, |c| c.tip_error_m)
    };
    let mut list = s.best;
    if job.cone_rad == 0.0 || list.is_empty() {
        // Never worse than the 3⁵ quantisation (and something to program when nothing
        // in the box keeps the wire inside the cone: the shortfall is then reported).
        let unlimited = TickObjective {
            direction: DirectionTerm {
                limit_rad: f64::INFINITY,
                ..o.direction
            },
            ..o
        };
        let old = best_of_neighbourhood(arm, job, node);
        if let Some(c) = arm.tick_candidate(&unlimited, &old) {
            list.retain(|d| d.tip_error_m <= c.tip_error_m && d.ticks != c.ticks);
            list.push(c);
        }
    }
    PointCandidates {
        list,
        lattice_bound_m,
        members: s.members,
    }
}

/// The largest wire-tip distance from the seam between two keyframes' ticks, moving
/// linearly in ticks.
pub fn segment_tip_error(
    arm: &Arm,
    job: &WeldJob,
    a: (&[u8; JOINT_COUNT], f64),
    b: (&[u8; JOINT_COUNT], f64),
) -> f64 {
    (1..SEGMENT_SAMPLES)
        .map(|k| {
            let q = interpolated_ticks(arm, a.0, b.0, k as f64 / SEGMENT_SAMPLES as f64);
            let (tip, _) = arm.tip_and_wire(&q, job.stick_out_m);
            job.seam.distance_between(&tip, a.1, b.1)
        })
        .fold(0.0, f64::max)
}

/// What the DP along a pass works on: each point's candidates with their node costs, and
/// the tick-by-tick error of every transition between neighbours' candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct PassCosts {
    /// Per point, the candidates (best first).
    pub candidates: Vec<Vec<TickCandidate>>,
    /// Per point and candidate, the node cost (objective, plus the extra weight beyond
    /// the tolerance) \[m\].
    pub node: Vec<Vec<f64>>,
    /// `edges[i][a][b]`: the tick-by-tick tip error from candidate `a` of point `i` to
    /// candidate `b` of point `i + 1` \[m\].
    pub edges: Vec<Vec<Vec<f64>>>,
    lattice_bound_m: Vec<f64>,
    members: Vec<usize>,
}

impl PassCosts {
    /// The transition cost the DP charges for a tick-by-tick error `e` \[m\].
    pub fn priced(job: &WeldJob, e: f64) -> f64 {
        e + OVER_TOLERANCE_WEIGHT * (e - job.tolerance_m).max(0.0)
    }
}

/// The candidates and costs of one pass (the searches run in parallel over points).
pub fn pass_costs(arm: &Arm, job: &WeldJob, nodes: &[FitNode]) -> PassCosts {
    let per: Vec<PointCandidates> = nodes.par_iter().map(|n| candidates(arm, job, n)).collect();
    let tol = job.tolerance_m;
    let node_cost: Vec<Vec<f64>> = per
        .iter()
        .map(|p| {
            // No keyframe beyond the tolerance where a candidate is within it, and none
            // worse than the best where none is.
            let best = p
                .list
                .iter()
                .map(|c| c.tip_error_m)
                .fold(f64::INFINITY, f64::min);
            let limit = tol.max(best);
            p.list
                .iter()
                .map(|c| {
                    let over = (c.tip_error_m - tol).max(0.0);
                    let refused = if c.tip_error_m > limit {
                        OUT_OF_TOLERANCE_M
                    } else {
                        0.0
                    };
                    c.cost + OVER_TOLERANCE_WEIGHT * over + refused
                })
                .collect()
        })
        .collect();
    // Every transition's interpolated error, computed once (in parallel over segments).
    let edges: Vec<Vec<Vec<f64>>> = (1..nodes.len())
        .into_par_iter()
        .map(|i| {
            let (pa, pb) = (&per[i - 1], &per[i]);
            pa.list
                .iter()
                .map(|a| {
                    pb.list
                        .iter()
                        .map(|b| {
                            segment_tip_error(
                                arm,
                                job,
                                (&a.ticks, nodes[i - 1].point.s_m),
                                (&b.ticks, nodes[i].point.s_m),
                            )
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    PassCosts {
        lattice_bound_m: per.iter().map(|p| p.lattice_bound_m).collect(),
        members: per.iter().map(|p| p.members).collect(),
        candidates: per.into_iter().map(|p| p.list).collect(),
        node: node_cost,
        edges,
    }
}

/// The ticks of one pass's seam keyframes, in order, with what they achieve.
pub fn choose_pass(arm: &Arm, job: &WeldJob, nodes: &[FitNode]) -> Vec<ProgrammedPoint> {
    let PassCosts {
        candidates,
        node: node_cost,
        edges,
        lattice_bound_m,
        members,
    } = pass_costs(arm, job, nodes);
    let priced = |e: f64| PassCosts::priced(job, e);
    let (path, _) = choose(&node_cost, |i, a, b| priced(edges[i][a][b]));
    path.iter()
        .enumerate()
        .map(|(i, &k)| {
            let c = candidates[i][k];
            let (tip, _) = wire_of(arm, &nodes[i].eval.q, job.stick_out_m);
            ProgrammedPoint {
                ticks: c.ticks,
                continuous_tip_error_m: (tip - nodes[i].point.tip).norm(),
                programmed_tip_error_m: c.tip_error_m,
                programmed_wire_angle_rad: c.direction_error_rad,
                lattice_bound_m: lattice_bound_m[i],
                interpolated_tip_error_m: if i + 1 < nodes.len() {
                    edges[i][k][path[i + 1]]
                } else {
                    0.0
                },
                box_members: members[i],
            }
        })
        .collect()
}
