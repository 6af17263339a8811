//! The charts and the per-point table of a weld plan: the paper's Fig. 11 for one point
//! and as a heat strip over the seam, the six inputs, the wire-tip path against the
//! seam, the errors and θ along the seam.

use std::path::{Path, PathBuf};

use arm::{Arm, JointAngles};
use nalgebra::Vector3;
use planning::weld::plan::WeldPlan;
use planning::weld::pose::wire_of;
use planning::weld::{WeldJob, l_star_curve};
use program::Trace;
use report::{Chart, Heatmap, Palette, Series, SeriesStyle, render, render_heatmap};

use crate::error::CliError;

/// Chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);
/// θ samples of the Fig. 11 curve and of the heat strip.
const THETA_SAMPLES: usize = 720;
/// Seam points in the heat strip at most (evenly chosen).
const STRIP_ROWS: usize = 120;

fn series(name: &str, points: Vec<(f64, f64)>, style: SeriesStyle, color: usize) -> Series {
    Series {
        name: name.to_string(),
        points,
        style,
        color,
    }
}

fn chart(title: String, x: &str, y: &str, series: Vec<Series>, equal_aspect: bool) -> Chart {
    Chart {
        title,
        x_label: x.to_string(),
        y_label: y.to_string(),
        series,
        y_range: None,
        equal_aspect,
        ..Chart::default()
    }
}

/// The grip point of seam point `i` of the plan, with the nominal wire.
fn grip_and_wire(job: &WeldJob, s: f64) -> (Vector3<f64>, nalgebra::UnitVector3<f64>) {
    let wire = job.torch_at(s);
    (
        job.seam.point(s) - wire.into_inner() * job.stick_out_m,
        wire,
    )
}

/// The θ reference, said on the charts: where θ = 0 points and which way θ grows.
pub(crate) const THETA_REFERENCE: &str = "θ = 0: the gripper along ŝ0 × ẑ (horizontal, ⊥ the wire ŝ0; x ⊥ ŝ0 for a vertical wire); θ grows right-handed about ŝ0 (grip → tip)";

/// A root of l*_ČL1(θ) = l_ČL1 on one branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Fig11Root {
    /// The branch.
    pub branch: planning::weld::SweepBranch,
    /// θ \[rad\].
    pub theta_rad: f64,
    /// Whether the pose there is inside every joint limit.
    pub inside_limits: bool,
}

/// The data of the paper's Fig. 11 at one seam point.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fig11 {
    /// The seam point.
    pub point: usize,
    /// Its arc length \[m\].
    pub s_m: f64,
    /// The real upper-arm length \[m\].
    pub l_cl1_m: f64,
    /// l*_ČL1 \[m\] per θ sample \[rad\] and branch, where the branch exists.
    pub curve: Vec<(f64, planning::weld::SweepBranch, f64)>,
    /// Every root of the sweep at the curve's θ step, on every branch.
    pub roots: Vec<Fig11Root>,
    /// Stage 1's chosen root: θ \[rad\] and l*_ČL1 there \[m\].
    pub stage1: (f64, f64),
    /// The fit's θ \[rad\].
    pub fitted_theta_rad: f64,
    /// Whether the point's pose is the planar one.
    pub planar: bool,
}

/// The Fig. 11 data at seam point `i` of the plan.
pub(crate) fn fig11_data(arm: &Arm, job: &WeldJob, plan: &WeldPlan, i: usize) -> Fig11 {
    let p = &plan.points[i];
    let (grip, wire) = grip_and_wire(job, p.s_m);
    let curve = l_star_curve(arm, &grip, &wire, THETA_SAMPLES);
    let roots = planning::weld::sweep(
        arm,
        &grip,
        &wire,
        std::f64::consts::TAU / THETA_SAMPLES as f64,
    )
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
    Fig11 {
        point: i,
        s_m: p.s_m,
        l_cl1_m: arm.geometry.l_cl1,
        curve,
        roots,
        stage1: (p.theta_rad[0], arm.geometry.l_cl1 + p.stage1.residual_m),
        fitted_theta_rad: p.theta_rad[1],
        planar: p.planar,
    }
}

/// The Fig. 11 data as JSON: the curve per branch, the roots, the chosen ones.
pub(crate) fn fig11_json(f: &Fig11) -> serde_json::Value {
    let branch = |b: &planning::weld::SweepBranch| serde_json::json!({"yaw": format!("{:?}", b.yaw).to_lowercase(), "forearm_sign": b.forearm_sign});
    let curves: Vec<serde_json::Value> = planning::weld::BRANCHES
        .iter()
        .map(|b| {
            let pts: Vec<[f64; 2]> = f
                .curve
                .iter()
                .filter(|(_, br, _)| br == b)
                .map(|(t, _, l)| [*t, *l])
                .collect();
            serde_json::json!({"branch": branch(b), "theta_rad_l_star_m": pts})
        })
        .collect();
    serde_json::json!({
        "point": f.point,
        "s_m": f.s_m,
        "l_cl1_m": f.l_cl1_m,
        "theta_reference": THETA_REFERENCE,
        "curves": curves,
        "roots": f.roots.iter().map(|r| serde_json::json!({
            "branch": branch(&r.branch),
            "theta_rad": r.theta_rad,
            "inside_limits": r.inside_limits,
        })).collect::<Vec<_>>(),
        "stage1": {"theta_rad": f.stage1.0, "l_star_m": f.stage1.1},
        "fitted": {"theta_rad": f.fitted_theta_rad},
        "planar": f.planar,
    })
}

/// One branch's curve as a line in degrees, broken (by a NaN point) where the branch
/// does not exist at a sample or jumps.
fn branch_line(f: &Fig11, b: &planning::weld::SweepBranch) -> Vec<(f64, f64)> {
    let step = 360.0 / THETA_SAMPLES as f64;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (t, _, l) in f.curve.iter().filter(|(_, br, _)| br == b) {
        let (x, y) = (t.to_degrees(), *l);
        if let Some(&(px, py)) = out.last()
            && (x - px > 1.5 * step || (y - py).abs() > 0.25 * f.l_cl1_m)
        {
            out.push((f64::NAN, f64::NAN));
        }
        out.push((x, y));
    }
    out
}

/// The paper's Fig. 11 of [`Fig11`] data: l*_ČL1 against θ per branch, the real l_ČL1,
/// every root (inside the limits or blocked by one), and the roots chosen by stage 1 and
/// by the fit.
pub(crate) fn fig11_chart(f: &Fig11) -> Chart {
    let l = f.l_cl1_m;
    let top = 3.0 * l;
    let mut out = Vec::new();
    for (n, b) in planning::weld::BRANCHES.iter().enumerate() {
        out.push(series(
            &format!(
                "l*_ČL1, {} yaw, forearm {:+}",
                format!("{:?}", b.yaw).to_lowercase(),
                b.forearm_sign
            ),
            branch_line(f, b),
            SeriesStyle::Line,
            n,
        ));
    }
    out.push(series(
        "l_ČL1 (the real upper arm)",
        vec![(-180.0, l), (180.0, l)],
        SeriesStyle::Dashed,
        7,
    ));
    let roots = |inside: bool| -> Vec<(f64, f64)> {
        f.roots
            .iter()
            .filter(|r| r.inside_limits == inside)
            .map(|r| (r.theta_rad.to_degrees(), l))
            .collect()
    };
    out.push(series(
        "root inside the joint limits",
        roots(true),
        SeriesStyle::Hollow,
        2,
    ));
    out.push(series(
        "root blocked by a joint limit",
        roots(false),
        SeriesStyle::Cross,
        7,
    ));
    out.push(series(
        "stage 1's root (sweep + interpolation)",
        vec![(f.stage1.0.to_degrees(), f.stage1.1)],
        SeriesStyle::Cross,
        3,
    ));
    out.push(series(
        "the fit's root (chosen)",
        vec![(f.fitted_theta_rad.to_degrees(), l)],
        SeriesStyle::Points,
        3,
    ));
    let mut c = chart(
        format!(
            "l*_ČL1(θ) at seam point {} (s = {:.1} mm), the paper's Fig. 11",
            f.point,
            f.s_m * 1e3
        ),
        "θ: gripper direction around the wire [deg]",
        "l*_ČL1 [m]",
        out,
        false,
    );
    c.y_range = Some((0.0, top));
    c.x_range = Some((-180.0, 180.0));
    c.notes.push(THETA_REFERENCE.to_string());
    let above = f.curve.iter().filter(|(_, _, v)| *v > top).count();
    if above > 0 {
        c.notes.push(format!(
            "Clipped: l*_ČL1 above {top:.3} m (3 l_ČL1) runs off the top ({above} of {} samples).",
            f.curve.len()
        ));
    }
    let branches_missing = planning::weld::BRANCHES
        .iter()
        .any(|b| f.curve.iter().filter(|(_, br, _)| br == b).count() < THETA_SAMPLES);
    if f.planar {
        c.notes.push("Planar point: the wire–gripper plane is the arm's vertical plane, eq. 11's cross product vanishes; the pose is solved like pick and place with the tool pitch.".to_string());
    } else if branches_missing {
        c.notes.push(
            "Gaps: where eq. 11 degenerates (the wire–gripper plane is the arm's plane, the planar case) a branch does not exist.".to_string(),
        );
    }
    c
}

/// The heat strip: log10 of min over branches |l*_ČL1(θ) − l_ČL1| in mm, θ across, the
/// seam along.
pub(crate) fn heat_strip(arm: &Arm, job: &WeldJob, plan: &WeldPlan) -> Heatmap {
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
        let (grip, wire) = grip_and_wire(job, plan.points[i].s_m);
        let curve = l_star_curve(arm, &grip, &wire, nx);
        let mut best = vec![f64::INFINITY; nx];
        for (t, _, l) in curve {
            let k = (((t + std::f64::consts::PI) / std::f64::consts::TAU * nx as f64).round()
                as usize)
                .min(nx)
                .saturating_sub(1);
            best[k] = best[k].min((l - arm.geometry.l_cl1).abs());
        }
        values.extend(
            best.into_iter()
                .map(|v| v.is_finite().then(|| (v * 1e3).max(1e-6).log10())),
        );
    }
    let ds = if rows.len() > 1 {
        (plan.points[rows[rows.len() - 1]].s_m - plan.points[rows[0]].s_m) / (rows.len() - 1) as f64
    } else {
        1e-3
    };
    Heatmap {
        title: "l*_ČL1(θ) along the seam: log10 |l* − l_ČL1| [mm], least over the branches"
            .to_string(),
        x_label: "θ: gripper direction around the wire [deg]".to_string(),
        y_label: "s: along the seam [mm]".to_string(),
        x0: -180.0 + 180.0 / nx as f64,
        dx: 360.0 / nx as f64,
        nx,
        y0: plan.points[rows[0]].s_m * 1e3,
        dy: (ds * 1e3).max(1e-6),
        ny: rows.len(),
        values,
        value_label: "log10 |l* − l_ČL1| [mm]".to_string(),
        range: Some((-3.0, 2.0)),
        palette: Palette::Sequential,
        equal_aspect: false,
        notes: vec![THETA_REFERENCE.to_string()],
        ..Heatmap::default()
    }
}

/// Whether the program welds between keyframes `k` and `k + 1` (both on the seam).
fn welding(program: &program::Program, k: usize) -> bool {
    let seam = |k: usize| {
        program
            .keyframes
            .get(k)
            .is_some_and(|kf| kf.label.starts_with("seam "))
    };
    seam(k) && seam(k + 1)
}

/// The frame of a view on the seam: the seam's extent in `x` and `y` with a margin of a
/// quarter of it, at least 10 mm \[m\].
fn seam_frame(seam: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let span = |pick: fn(&(f64, f64)) -> f64| {
        let lo = seam.iter().map(pick).fold(f64::INFINITY, f64::min);
        let hi = seam.iter().map(pick).fold(f64::NEG_INFINITY, f64::max);
        let pad = (0.25 * (hi - lo)).max(0.01);
        (lo - pad, hi + pad)
    };
    (span(|p| p.0), span(|p| p.1))
}

/// The wire tip of the program as the servos move, in top and side views, with the seam:
/// framed on the seam, the tip coloured along the seam and grey in the air.
pub(crate) fn path_views(arm: &Arm, job: &WeldJob, plan: &WeldPlan) -> [Chart; 2] {
    let trace = Trace::sample(&plan.program, arm, 100.0);
    let kf = &plan.program.keyframes;
    let mut k = 0usize;
    let tips: Vec<(Vector3<f64>, bool)> = trace
        .samples
        .iter()
        .map(|s| {
            while k + 1 < kf.len() && kf[k + 1].time_s <= s.time_s {
                k += 1;
            }
            // A sample at a keyframe closes the segment before it.
            let on = welding(&plan.program, k)
                || (k > 0
                    && (kf[k].time_s - s.time_s).abs() < 1e-9
                    && welding(&plan.program, k - 1));
            let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(s.ticks[j]));
            (wire_of(arm, &q, job.stick_out_m).0, on)
        })
        .collect();
    let n = 400;
    let seam: Vec<Vector3<f64>> = (0..=n)
        .map(|k| job.seam.point(job.seam.length() * k as f64 / n as f64))
        .collect();
    let view = |name: &str,
                x: fn(&Vector3<f64>) -> f64,
                y: fn(&Vector3<f64>) -> f64,
                xl: &str,
                yl: &str| {
        let seam_xy: Vec<(f64, f64)> = seam.iter().map(|p| (x(p), y(p))).collect();
        let (fx, fy) = seam_frame(&seam_xy);
        // Each part as a line broken (NaN) where the other part runs; the samples at the
        // switch belong to both, so the two lines meet.
        let part = |along: bool| -> Vec<(f64, f64)> {
            tips.iter()
                .enumerate()
                .map(|(i, (p, on))| {
                    let near = |j: usize| tips.get(j).is_some_and(|t| t.1 == along);
                    if *on == along || near(i + 1) || (i > 0 && near(i - 1)) {
                        (x(p), y(p))
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                })
                .collect()
        };
        let outside = tips.iter().any(|(p, _)| {
            let (a, b) = (x(p), y(p));
            a < fx.0 || a > fx.1 || b < fy.0 || b > fy.1
        });
        let mut c = chart(
            format!("{}: wire tip as programmed, {name}", job.name),
            xl,
            yl,
            vec![
                series("seam", seam_xy, SeriesStyle::Line, 0),
                series(
                    "wire tip between passes (approach, retreat)",
                    part(false),
                    SeriesStyle::Line,
                    7,
                ),
                series(
                    "wire tip along the seam (ticks, servo motion)",
                    part(true),
                    SeriesStyle::Line,
                    1,
                ),
            ],
            true,
        );
        c.x_range = Some(fx);
        c.y_range = Some(fy);
        if outside {
            c.notes.push(
                "Framed on the seam: the approach from home and the retreat run out of the frame."
                    .to_string(),
            );
        }
        c
    };
    [
        view("top view", |p| p.x, |p| p.y, "x [m]", "y [m]"),
        view(
            "side view",
            |p| p.x.hypot(p.y),
            |p| p.z,
            "r: from the yaw axis [m]",
            "z [m]",
        ),
    ]
}

/// The tolerance as a dashed line over the seam's arc length \[mm\].
fn tolerance_line(job: &WeldJob, plan: &WeldPlan) -> Series {
    let ends = (
        plan.points.first().map_or(0.0, |p| p.s_m * 1e3),
        plan.points.last().map_or(0.0, |p| p.s_m * 1e3),
    );
    let tol = job.tolerance_m * 1e3;
    series(
        &format!("tolerance ({tol} mm)"),
        vec![(ends.0, tol), (ends.1, tol)],
        SeriesStyle::Dashed,
        7,
    )
}

/// The note of a log axis whose data hold zeros.
fn zeros_note(c: &Chart) -> Option<String> {
    let zeros = c
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| p.1 <= 0.0)
        .count();
    (zeros > 0).then(|| format!("Log axis: {zeros} values of exactly 0 are not drawn."))
}

/// Errors along the seam, stage 1 and final, before and after quantisation (tip errors on
/// a log axis, against the tolerance).
pub(crate) fn errors(job: &WeldJob, plan: &WeldPlan) -> [Chart; 2] {
    let s = |f: &dyn Fn(&planning::weld::plan::PointReport) -> f64| -> Vec<(f64, f64)> {
        plan.points.iter().map(|p| (p.s_m * 1e3, f(p))).collect()
    };
    let mut tip = chart(
        format!("{}: wire-tip error along the seam", job.name),
        "s: along the seam [mm]",
        "wire tip to seam point [mm] (log)",
        vec![
            series(
                "stage 1, angles",
                s(&|p| p.stage1.tip_error_m * 1e3),
                SeriesStyle::Line,
                0,
            ),
            series(
                "stage 1, ticks",
                s(&|p| p.stage1.tip_error_quantised_m * 1e3),
                SeriesStyle::Line,
                1,
            ),
            series(
                "final, angles",
                s(&|p| p.fitted.tip_error_m * 1e3),
                SeriesStyle::Line,
                2,
            ),
            series(
                "final, ticks",
                s(&|p| p.fitted.tip_error_quantised_m * 1e3),
                SeriesStyle::Line,
                3,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    tip.y_log = true;
    tip.notes.extend(zeros_note(&tip));
    let mut theta = chart(
        format!("{}: gripper direction θ along the seam", job.name),
        "s: along the seam [mm]",
        "θ [deg]",
        vec![
            series(
                "stage 1",
                s(&|p| p.theta_rad[0].to_degrees()),
                SeriesStyle::Hollow,
                0,
            ),
            series(
                "final",
                s(&|p| p.theta_rad[1].to_degrees()),
                SeriesStyle::Line,
                2,
            ),
        ],
        false,
    );
    theta.notes.push(THETA_REFERENCE.to_string());
    [tip, theta]
}

/// The programmed tip error along the seam against the tolerance (log axis), with the
/// best the searched box holds and the tick-interpolated error to the next keyframe.
pub(crate) fn programmed(job: &WeldJob, plan: &WeldPlan) -> Chart {
    let s = |f: &dyn Fn(&planning::weld::ticks::ProgrammedPoint) -> f64| -> Vec<(f64, f64)> {
        plan.points
            .iter()
            .map(|p| (p.s_m * 1e3, f(&p.programmed) * 1e3))
            .collect()
    };
    let mut c = chart(
        format!("{}: wire-tip error as programmed in ticks", job.name),
        "s: along the seam [mm]",
        "wire tip to seam [mm] (log)",
        vec![
            series(
                "least in the searched box (lattice bound)",
                s(&|p| p.lattice_bound_m),
                SeriesStyle::Hollow,
                1,
            ),
            series(
                "at the keyframes (ticks)",
                s(&|p| p.programmed_tip_error_m),
                SeriesStyle::Points,
                3,
            ),
            series(
                "to the next keyframe, tick by tick (max)",
                plan.passes
                    .iter()
                    .flat_map(|r| &plan.points[r.start..r.end.saturating_sub(1)])
                    .map(|p| (p.s_m * 1e3, p.programmed.interpolated_tip_error_m * 1e3))
                    .collect(),
                SeriesStyle::Line,
                0,
            ),
            tolerance_line(job, plan),
        ],
        false,
    );
    c.y_log = true;
    c.notes.extend(zeros_note(&c));
    c
}

/// The per-point table as CSV. θ's reference is in the last six columns: the nominal wire
/// direction ŝ0 (θ grows right-handed about it) and the gripper direction at θ = 0, both
/// in the base frame.
fn points_csv(job: &WeldJob, plan: &WeldPlan) -> String {
    let mut out = String::from(
        "point,s_m,tip_x,tip_y,tip_z,theta1_rad,theta_rad,tilt_rad,planar,residual1_m,residual_m,tip_error1_m,tip_error_m,tip_error1_ticks_m,tip_error_ticks_m,torch_error1_rad,torch_error_rad,torch_error1_ticks_rad,torch_error_ticks_rad,joint_motion_rad,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,lattice_bound_m,interpolated_tip_error_m,wire_x,wire_y,wire_z,theta0_x,theta0_y,theta0_z\n",
    );
    for p in &plan.points {
        let t = p.ticks;
        let (_, wire) = grip_and_wire(job, p.s_m);
        let zero = arm::gripper_direction(&wire, 0.0);
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{:e},{:e},{},{},{},{},{},{}\n",
            p.index, p.s_m, p.tip[0], p.tip[1], p.tip[2], p.theta_rad[0], p.theta_rad[1], p.tilt_rad, p.planar,
            p.stage1.residual_m, p.fitted.residual_m, p.stage1.tip_error_m, p.fitted.tip_error_m,
            p.stage1.tip_error_quantised_m, p.fitted.tip_error_quantised_m, p.stage1.torch_error_rad,
            p.fitted.torch_error_rad, p.stage1.torch_error_quantised_rad, p.fitted.torch_error_quantised_rad,
            p.joint_motion_rad, t[0], t[1], t[2], t[3], t[4], t[5],
            p.programmed.lattice_bound_m, p.programmed.interpolated_tip_error_m,
            wire.x, wire.y, wire.z, zero.x, zero.y, zero.z
        ));
    }
    out
}

/// Writes every chart (PNG and SVG) and points.csv into `dir`; returns the files.
pub(crate) fn write(
    arm: &Arm,
    job: &WeldJob,
    plan: &WeldPlan,
    fig11_point: Option<usize>,
    dir: &Path,
) -> Result<Vec<PathBuf>, CliError> {
    let mut files = Vec::new();
    if plan.points.is_empty() {
        return Ok(files);
    }
    let i = fig11_point.unwrap_or(plan.points.len() / 2);
    if i >= plan.points.len() {
        return Err(CliError::BadArgument {
            flag: "--fig11-point",
            reason: format!("the seam has points 0..{}, got {i}", plan.points.len() - 1),
        });
    }
    files.extend(render(
        &fig11_chart(&fig11_data(arm, job, plan, i)),
        &dir.join("fig11-l-star"),
        SIZE,
    )?);
    files.extend(render_heatmap(
        &heat_strip(arm, job, plan),
        &dir.join("l-star-strip"),
        SIZE,
    )?);
    files.extend(render(
        &report::inputs_chart(&plan.program, &job.name),
        &dir.join("inputs"),
        SIZE,
    )?);
    let [top, side] = path_views(arm, job, plan);
    files.extend(render(&top, &dir.join("wire-top"), SIZE)?);
    files.extend(render(&side, &dir.join("wire-side"), SIZE)?);
    let [tip, theta] = errors(job, plan);
    files.extend(render(&tip, &dir.join("errors"), SIZE)?);
    files.extend(render(&theta, &dir.join("theta"), SIZE)?);
    files.extend(render(
        &programmed(job, plan),
        &dir.join("programmed-error"),
        SIZE,
    )?);
    let csv = dir.join("points.csv");
    std::fs::write(&csv, points_csv(job, plan)).map_err(|source| CliError::WriteOutput {
        path: csv.clone(),
        source,
    })?;
    files.push(csv);
    Ok(files)
}
