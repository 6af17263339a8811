//! The data behind the weld figures, from a plan and its job: the paper's Fig. 11 at one
//! seam point and as a strip over the seam, the wire tip of the program as the servos
//! move, and the errors and θ along the seam. Lengths \[m\], angles \[rad\].

use std::f64::consts::{PI, TAU};

use arm::{Arm, JointAngles};
use nalgebra::{UnitVector3, Vector3};
use program::{Program, Trace};

use super::job::WeldJob;
use super::plan::{PointReport, WeldPlan};
use super::pose::wire_of;
use super::sweep::{BRANCHES, SweepBranch, l_star_curve, sweep};

/// θ samples of the Fig. 11 curve (the strip has half as many).
pub const THETA_SAMPLES: usize = 720;
/// Seam points in the strip at most (evenly chosen).
pub const STRIP_ROWS: usize = 120;

/// The θ reference: where θ = 0 points and which way θ grows.
pub const THETA_REFERENCE: &str = "θ = 0: the gripper along ŝ0 × ẑ (horizontal, ⊥ the wire ŝ0; x ⊥ ŝ0 for a vertical wire); θ grows right-handed about ŝ0 (grip → tip)";

impl WeldJob {
    /// The grip point at arc length `s` of the seam (the seam point less the stick-out
    /// along the wire) and the nominal wire direction there.
    pub fn grip_and_wire(&self, s: f64) -> (Vector3<f64>, UnitVector3<f64>) {
        let wire = self.torch_at(s);
        (
            self.seam.point(s) - wire.into_inner() * self.stick_out_m,
            wire,
        )
    }
}

/// A root of l*_ČL1(θ) = l_ČL1 on one branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fig11Root {
    /// The branch.
    pub branch: SweepBranch,
    /// θ \[rad\].
    pub theta_rad: f64,
    /// Whether the pose there is inside every joint limit.
    pub inside_limits: bool,
}

/// The data of the paper's Fig. 11 at one seam point.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig11 {
    /// The seam point.
    pub point: usize,
    /// Its arc length \[m\].
    pub s_m: f64,
    /// The real upper-arm length \[m\].
    pub l_cl1_m: f64,
    /// l*_ČL1 \[m\] per θ sample \[rad\] and branch, where the branch exists.
    pub curve: Vec<(f64, SweepBranch, f64)>,
    /// Every root of the sweep at the curve's θ step, on every branch.
    pub roots: Vec<Fig11Root>,
    /// Stage 1's chosen root: θ \[rad\] and l*_ČL1 there \[m\].
    pub stage1: (f64, f64),
    /// The fit's θ \[rad\].
    pub fitted_theta_rad: f64,
    /// Whether the point's pose is the planar one.
    pub planar: bool,
}

impl Fig11 {
    /// The data as JSON (`weld --json`'s `fig11`): the curve per branch as
    /// `[θ, l*]` pairs, every root, stage 1's root, the fit's θ and [`THETA_REFERENCE`].
    pub fn to_json(&self) -> serde_json::Value {
        let branch = |b: &SweepBranch| serde_json::json!({"yaw": format!("{:?}", b.yaw).to_lowercase(), "forearm_sign": b.forearm_sign});
        let curves: Vec<serde_json::Value> = BRANCHES
            .iter()
            .map(|b| {
                let pts: Vec<[f64; 2]> = self
                    .curve
                    .iter()
                    .filter(|(_, br, _)| br == b)
                    .map(|(t, _, l)| [*t, *l])
                    .collect();
                serde_json::json!({"branch": branch(b), "theta_rad_l_star_m": pts})
            })
            .collect();
        serde_json::json!({
            "point": self.point,
            "s_m": self.s_m,
            "l_cl1_m": self.l_cl1_m,
            "theta_reference": THETA_REFERENCE,
            "curves": curves,
            "roots": self.roots.iter().map(|r| serde_json::json!({
                "branch": branch(&r.branch),
                "theta_rad": r.theta_rad,
                "inside_limits": r.inside_limits,
            })).collect::<Vec<_>>(),
            "stage1": {"theta_rad": self.stage1.0, "l_star_m": self.stage1.1},
            "fitted": {"theta_rad": self.fitted_theta_rad},
            "planar": self.planar,
        })
    }
}

/// The Fig. 11 data at seam point `i` of the plan, if it has one.
pub fn fig11(arm: &Arm, job: &WeldJob, plan: &WeldPlan, i: usize) -> Option<Fig11> {
    let p = plan.points.get(i)?;
    let (grip, wire) = job.grip_and_wire(p.s_m);
    let curve = l_star_curve(arm, &grip, &wire, THETA_SAMPLES);
    let roots = sweep(arm, &grip, &wire, TAU / THETA_SAMPLES as f64)
        .into_iter()
        .map(|r| {
            let g = arm::gripper_direction(&wire, r.theta);
            let inside_limits = arm
                .weld_candidates(&grip, &wire, &g)
                .into_iter()
                .find(|c| c.yaw == r.branch.yaw && c.forearm_sign == r.branch.forearm_sign)
                .is_some_and(|c| c.violation.is_none());
            Fig11Root {
                branch: r.branch,
                theta_rad: r.theta,
                inside_limits,
            }
        })
        .collect();
    Some(Fig11 {
        point: i,
        s_m: p.s_m,
        l_cl1_m: arm.geometry.l_cl1,
        curve,
        roots,
        stage1: (p.theta_rad[0], arm.geometry.l_cl1 + p.stage1.residual_m),
        fitted_theta_rad: p.theta_rad[1],
        planar: p.planar,
    })
}

/// The strip of l*_ČL1(θ) along the seam: per row (a seam point) and θ bin, the least
/// over the branches of |l*_ČL1 − l_ČL1| \[m\] (`None` where no branch exists).
#[derive(Debug, Clone, PartialEq)]
pub struct LStarStrip {
    /// The seam points of the rows (at most [`STRIP_ROWS`], evenly chosen).
    pub rows: Vec<usize>,
    /// θ bins per row, over (−π, π].
    pub bins: usize,
    /// The values, row-major: index `row * bins + bin`.
    pub values_m: Vec<Option<f64>>,
}

/// The strip of the plan's points (see [`LStarStrip`]); empty when the plan has none.
pub fn l_star_strip(arm: &Arm, job: &WeldJob, plan: &WeldPlan) -> LStarStrip {
    let n = plan.points.len();
    let rows: Vec<usize> = if n <= STRIP_ROWS {
        (0..n).collect()
    } else {
        (0..STRIP_ROWS)
            .map(|k| k * (n - 1) / (STRIP_ROWS - 1))
            .collect()
    };
    let nx = THETA_SAMPLES / 2;
    let mut values = Vec::with_capacity(rows.len() * nx);
    for &i in &rows {
        let (grip, wire) = job.grip_and_wire(plan.points[i].s_m);
        let curve = l_star_curve(arm, &grip, &wire, nx);
        let mut best = vec![f64::INFINITY; nx];
        for (t, _, l) in curve {
            let k = (((t + PI) / TAU * nx as f64).round() as usize)
                .min(nx)
                .saturating_sub(1);
            best[k] = best[k].min((l - arm.geometry.l_cl1).abs());
        }
        values.extend(best.into_iter().map(|v| v.is_finite().then_some(v)));
    }
    LStarStrip {
        rows,
        bins: nx,
        values_m: values,
    }
}

/// Whether the program welds between keyframes `k` and `k + 1` (both on the seam).
fn welding(program: &Program, k: usize) -> bool {
    let seam = |k: usize| {
        program
            .keyframes
            .get(k)
            .is_some_and(|kf| kf.label.starts_with("seam "))
    };
    seam(k) && seam(k + 1)
}

/// The wire tip of the plan's program as the servos move (sampled at 100 Hz through the
/// servos' interpolation, in ticks), each sample with whether it is welding (between two
/// seam keyframes; a sample at a keyframe closes the segment before it).
pub fn wire_tip_path(arm: &Arm, job: &WeldJob, plan: &WeldPlan) -> Vec<(Vector3<f64>, bool)> {
    let trace = Trace::sample(&plan.program, arm, 100.0);
    let kf = &plan.program.keyframes;
    let mut k = 0usize;
    trace
        .samples
        .iter()
        .map(|s| {
            while k + 1 < kf.len() && kf[k + 1].time_s <= s.time_s {
                k += 1;
            }
            let on = welding(&plan.program, k)
                || (k > 0
                    && (kf[k].time_s - s.time_s).abs() < 1e-9
                    && welding(&plan.program, k - 1));
            let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(s.ticks[j]));
            (wire_of(arm, &q, job.stick_out_m).0, on)
        })
        .collect()
}

/// The seam at `n + 1` evenly spaced arc lengths, ends included.
pub fn seam_samples(job: &WeldJob, n: usize) -> Vec<Vector3<f64>> {
    (0..=n)
        .map(|k| {
            job.seam
                .point(job.seam.length() * k as f64 / n.max(1) as f64)
        })
        .collect()
}

/// A quantity of the plan's points along the seam: `(s_m, value)` per point.
pub fn along_seam(plan: &WeldPlan, value: impl Fn(&PointReport) -> f64) -> Vec<(f64, f64)> {
    plan.points.iter().map(|p| (p.s_m, value(p))).collect()
}

/// The errors and θ along the seam, per point `(s_m, value)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SeamSeries {
    /// Stage 1's wire-tip error in angles \[m\].
    pub stage1_tip_m: Vec<(f64, f64)>,
    /// Stage 1's wire-tip error in ticks \[m\].
    pub stage1_tip_ticks_m: Vec<(f64, f64)>,
    /// The final wire-tip error in angles \[m\].
    pub final_tip_m: Vec<(f64, f64)>,
    /// The final wire-tip error in ticks \[m\].
    pub final_tip_ticks_m: Vec<(f64, f64)>,
    /// Stage 1's θ \[rad\].
    pub stage1_theta_rad: Vec<(f64, f64)>,
    /// The final θ \[rad\].
    pub final_theta_rad: Vec<(f64, f64)>,
    /// The path error: the wire tip's distance from the seam at every commanded seam
    /// state, by the arc length of its nearest seam point \[m\].
    pub path_m: Vec<(f64, f64)>,
    /// The best tube of the pass each state belongs to \[m\].
    pub best_tube_m: Vec<(f64, f64)>,
}

impl SeamSeries {
    /// The series of `plan`.
    pub fn of(plan: &WeldPlan) -> SeamSeries {
        SeamSeries {
            stage1_tip_m: along_seam(plan, |p| p.stage1.tip_error_m),
            stage1_tip_ticks_m: along_seam(plan, |p| p.stage1.tip_error_quantised_m),
            final_tip_m: along_seam(plan, |p| p.fitted.tip_error_m),
            final_tip_ticks_m: along_seam(plan, |p| p.fitted.tip_error_quantised_m),
            stage1_theta_rad: along_seam(plan, |p| p.theta_rad[0]),
            final_theta_rad: along_seam(plan, |p| p.theta_rad[1]),
            path_m: plan
                .path
                .states
                .iter()
                .map(|s| (s.s_m, s.distance_m))
                .collect(),
            best_tube_m: plan
                .path
                .states
                .iter()
                .map(|s| {
                    let tube = plan
                        .path
                        .passes
                        .get(s.pass.saturating_sub(1))
                        .map_or(0.0, |p| p.best_tube_m);
                    (s.s_m, tube)
                })
                .collect(),
        }
    }
}
