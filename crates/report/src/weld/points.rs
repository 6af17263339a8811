//! The weld plan as numbers: every seam point as CSV, and the page's headline.

use planning::weld::WeldJob;
use planning::weld::plan::WeldPlan;

/// The per-point table as CSV. θ's reference is in the last six columns: the nominal wire
/// direction ŝ0 (θ grows right-handed about it) and the gripper direction at θ = 0, both
/// in the base frame.
pub fn points_csv(job: &WeldJob, plan: &WeldPlan) -> String {
    let mut out = String::from(
        "point,s_m,tip_x,tip_y,tip_z,theta1_rad,theta_rad,tilt_rad,planar,residual1_m,residual_m,tip_error1_m,tip_error_m,tip_error1_ticks_m,tip_error_ticks_m,torch_error1_rad,torch_error_rad,torch_error1_ticks_rad,torch_error_ticks_rad,joint_motion_rad,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,lattice_bound_m,interpolated_tip_error_m,wire_x,wire_y,wire_z,theta0_x,theta0_y,theta0_z\n",
    );
    for p in &plan.points {
        let t = p.ticks;
        let (_, wire) = job.grip_and_wire(p.s_m);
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

/// The weld's headline numbers for its page: the verdict against the tolerance first,
/// then the seam, the program's length, the
/// residual of stage 1 and of the fit, the wire tip off the seam, as programmed and
/// between keyframes, and the fit's work.
pub fn headline(job: &WeldJob, plan: &WeldPlan) -> Vec<(String, String)> {
    let v = &plan.verdict;
    vec![
        (
            "verdict".to_string(),
            plan.verdict
                .to_string()
                .trim_start_matches("verdict: ")
                .to_string(),
        ),
        (
            "tolerance; seam keyframes over it; motions between them over it".to_string(),
            format!(
                "{:.3} mm; {} of {} (worst {:.3} mm); {} of {} (worst {:.3} mm)",
                v.tolerance_m * 1e3,
                v.points_over_tolerance,
                v.points,
                v.worst_at_points_m * 1e3,
                v.segments_over_tolerance,
                v.segments,
                v.worst_between_m * 1e3
            ),
        ),
        (
            "seam".to_string(),
            format!(
                "{:.1} mm, {} points, {} pass(es)",
                job.seam.length() * 1e3,
                plan.points.len(),
                plan.passes.len()
            ),
        ),
        ("program".to_string(), format!("{:.2} s", plan.duration_s)),
        (
            "max |l* − l_ČL1|: stage 1 → final".to_string(),
            format!(
                "{:.2e} m → {:.2e} m",
                plan.stage1.residual_m.max, plan.fitted.residual_m.max
            ),
        ),
        (
            "wire tip off the seam, max: angles / ticks".to_string(),
            format!(
                "{:.2e} mm / {:.3} mm",
                plan.fitted.tip_error_m.max * 1e3,
                plan.fitted.tip_error_quantised_m.max * 1e3
            ),
        ),
        (
            "wire tip as programmed in ticks: max / rms (best in the searched box, max)"
                .to_string(),
            format!(
                "{:.3} / {:.3} mm ({:.3} mm)",
                plan.programmed.programmed_tip_error_m.max * 1e3,
                plan.programmed.programmed_tip_error_m.rms * 1e3,
                plan.programmed.lattice_bound_m.max * 1e3
            ),
        ),
        (
            "wire tip between keyframes, tick by tick: max / rms".to_string(),
            format!(
                "{:.3} / {:.3} mm",
                plan.programmed.interpolated_tip_error_m.max * 1e3,
                plan.programmed.interpolated_tip_error_m.rms * 1e3
            ),
        ),
        (
            "fit".to_string(),
            format!(
                "{} SCP iterations, {:.1} ms",
                plan.fit.iterations,
                plan.stage_times_s[2] * 1e3
            ),
        ),
    ]
}
