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

/// The paper's Fig. 11 at seam point `i`: l*_ČL1 against θ per branch, the real l_ČL1,
/// and the roots of stage 1 and of the fit.
pub(crate) fn fig11(arm: &Arm, job: &WeldJob, plan: &WeldPlan, i: usize) -> Chart {
    let p = &plan.points[i];
    let (grip, wire) = grip_and_wire(job, p.s_m);
    let curve = l_star_curve(arm, &grip, &wire, THETA_SAMPLES);
    let mut out = Vec::new();
    for (n, b) in planning::weld::BRANCHES.iter().enumerate() {
        // Split each branch's curve where it does not exist or jumps.
        let pts: Vec<(f64, f64)> = curve
            .iter()
            .filter(|(_, br, l)| br == b && *l <= 3.0 * arm.geometry.l_cl1)
            .map(|(t, _, l)| (t.to_degrees(), *l))
            .collect();
        out.push(series(
            &format!("l*_ČL1, {:?} yaw, forearm {:+}", b.yaw, b.forearm_sign),
            pts,
            SeriesStyle::Points,
            n,
        ));
    }
    out.push(series(
        "l_ČL1 (the real upper arm)",
        vec![(-180.0, arm.geometry.l_cl1), (180.0, arm.geometry.l_cl1)],
        SeriesStyle::Line,
        4,
    ));
    out.push(series(
        "stage 1 root (sweep + interpolation)",
        vec![(
            p.theta_rad[0].to_degrees(),
            arm.geometry.l_cl1 + p.stage1.residual_m,
        )],
        SeriesStyle::Points,
        5,
    ));
    out.push(series(
        "chosen root after the fit",
        vec![(p.theta_rad[1].to_degrees(), arm.geometry.l_cl1)],
        SeriesStyle::Points,
        6,
    ));
    let mut c = chart(
        format!(
            "l*_ČL1(θ) at seam point {i} (s = {:.1} mm), the paper's Fig. 11",
            p.s_m * 1e3
        ),
        "θ: gripper direction around the wire [deg]",
        "l*_ČL1 [m]",
        out,
        false,
    );
    let l = arm.geometry.l_cl1;
    c.y_range = Some((0.0, 3.0 * l));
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
        ..Heatmap::default()
    }
}

/// The wire tip of the program as the servos move, in top and side views, with the seam.
pub(crate) fn path_views(arm: &Arm, job: &WeldJob, plan: &WeldPlan) -> [Chart; 2] {
    let trace = Trace::sample(&plan.program, arm, 100.0);
    let tips: Vec<Vector3<f64>> = trace
        .samples
        .iter()
        .map(|s| {
            let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(s.ticks[j]));
            wire_of(arm, &q, job.stick_out_m).0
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
        chart(
            format!("{}: wire tip as programmed, {name}", job.name),
            xl,
            yl,
            vec![
                series(
                    "seam",
                    seam.iter().map(|p| (x(p), y(p))).collect(),
                    SeriesStyle::Line,
                    0,
                ),
                series(
                    "wire tip (ticks, servo motion)",
                    tips.iter().map(|p| (x(p), y(p))).collect(),
                    SeriesStyle::Line,
                    1,
                ),
            ],
            true,
        )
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

/// Errors along the seam, stage 1 and final, before and after quantisation.
pub(crate) fn errors(job: &WeldJob, plan: &WeldPlan) -> [Chart; 2] {
    let s = |f: &dyn Fn(&planning::weld::plan::PointReport) -> f64| -> Vec<(f64, f64)> {
        plan.points.iter().map(|p| (p.s_m * 1e3, f(p))).collect()
    };
    let tip = chart(
        format!("{}: wire-tip error along the seam", job.name),
        "s: along the seam [mm]",
        "wire tip to seam point [mm]",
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
        ],
        false,
    );
    let theta = chart(
        format!("{}: gripper direction θ along the seam", job.name),
        "s: along the seam [mm]",
        "θ [deg]",
        vec![
            series(
                "stage 1",
                s(&|p| p.theta_rad[0].to_degrees()),
                SeriesStyle::Points,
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
    [tip, theta]
}

/// The programmed tip error along the seam against the tolerance, with the best the
/// searched box holds and the tick-interpolated error to the next keyframe.
pub(crate) fn programmed(job: &WeldJob, plan: &WeldPlan) -> Chart {
    let s = |f: &dyn Fn(&planning::weld::ticks::ProgrammedPoint) -> f64| -> Vec<(f64, f64)> {
        plan.points
            .iter()
            .map(|p| (p.s_m * 1e3, f(&p.programmed) * 1e3))
            .collect()
    };
    let ends = (
        plan.points.first().map_or(0.0, |p| p.s_m * 1e3),
        plan.points.last().map_or(0.0, |p| p.s_m * 1e3),
    );
    let tol = job.tolerance_m * 1e3;
    let mut c = chart(
        format!("{}: wire-tip error as programmed in ticks", job.name),
        "s: along the seam [mm]",
        "wire tip to seam [mm]",
        vec![
            series(
                "least in the searched box (lattice bound)",
                s(&|p| p.lattice_bound_m),
                SeriesStyle::Points,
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
            series(
                "tolerance",
                vec![(ends.0, tol), (ends.1, tol)],
                SeriesStyle::Line,
                2,
            ),
        ],
        false,
    );
    // Headroom above the data for the legend.
    let top = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(tol, f64::max);
    c.y_range = Some((0.0, top * 1.4));
    c
}

/// The per-point table as CSV.
fn points_csv(plan: &WeldPlan) -> String {
    let mut out = String::from(
        "point,s_m,tip_x,tip_y,tip_z,theta1_rad,theta_rad,tilt_rad,planar,residual1_m,residual_m,tip_error1_m,tip_error_m,tip_error1_ticks_m,tip_error_ticks_m,torch_error1_rad,torch_error_rad,torch_error1_ticks_rad,torch_error_ticks_rad,joint_motion_rad,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,lattice_bound_m,interpolated_tip_error_m\n",
    );
    for p in &plan.points {
        let t = p.ticks;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{:e},{:e}\n",
            p.index, p.s_m, p.tip[0], p.tip[1], p.tip[2], p.theta_rad[0], p.theta_rad[1], p.tilt_rad, p.planar,
            p.stage1.residual_m, p.fitted.residual_m, p.stage1.tip_error_m, p.fitted.tip_error_m,
            p.stage1.tip_error_quantised_m, p.fitted.tip_error_quantised_m, p.stage1.torch_error_rad,
            p.fitted.torch_error_rad, p.stage1.torch_error_quantised_rad, p.fitted.torch_error_quantised_rad,
            p.joint_motion_rad, t[0], t[1], t[2], t[3], t[4], t[5],
            p.programmed.lattice_bound_m, p.programmed.interpolated_tip_error_m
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
        &fig11(arm, job, plan, i),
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
    std::fs::write(&csv, points_csv(plan)).map_err(|source| CliError::WriteOutput {
        path: csv.clone(),
        source,
    })?;
    files.push(csv);
    Ok(files)
}
