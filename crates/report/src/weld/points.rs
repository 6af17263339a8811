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

/// What the headline's quantities are, for the text beside its table: one name for each,
/// as the rows and the charts use it.
pub const TERMS: &str = "What the weld's numbers measure (all in mm, by forward kinematics). At the seam keyframes (written ticks): the wire tip's distance from its seam point. Between seam keyframes (commanded states): the wire tip's largest distance from the seam at every state the servos are commanded through between two consecutive seam keyframes, each servo linear in ticks and rounded to the nearest tick as it is streamed; these two decide the verdict. Between seam keyframes (ticks interpolated without rounding): the same motion with fractional ticks, 8 samples a motion, the measure the planner's tick choice prices; the servos cannot execute fractional ticks, so it is not the verdict's. Lattice bound: the least tip error of any tick vector in a keyframe's searched box. Continuous fit: the fitted angles before rounding to ticks.";

/// The weld's headline numbers for its page, in mm throughout: the verdict against the
/// tolerance first, the wire tip at the seam keyframes and between them (the commanded
/// states, then the ticks interpolated without rounding), the lattice bound, the
/// continuous fit, the residual of stage 1 and of the fit, the seam, the program's
/// length and the fit's work. [`TERMS`] says what each measures.
pub fn headline(job: &WeldJob, plan: &WeldPlan) -> Vec<(String, String)> {
    let v = &plan.verdict;
    let g = &plan.programmed;
    let mm = |m: f64| m * 1e3;
    vec![
        (
            "verdict".to_string(),
            v.to_string().trim_start_matches("verdict: ").to_string(),
        ),
        (
            "tolerance".to_string(),
            format!("{:.3} mm", mm(v.tolerance_m)),
        ),
        (
            "at the seam keyframes (written ticks): keyframes over the tolerance; max / rms"
                .to_string(),
            format!(
                "{} of {}; {:.3} / {:.3} mm",
                v.points_over_tolerance,
                v.points,
                mm(v.worst_at_points_m),
                mm(g.programmed_tip_error_m.rms)
            ),
        ),
        (
            "between seam keyframes (commanded states): motions over the tolerance; max"
                .to_string(),
            format!(
                "{} of {}; {:.3} mm ({} states)",
                v.segments_over_tolerance,
                v.segments,
                mm(v.worst_between_m),
                v.states
            ),
        ),
        (
            "between seam keyframes (ticks interpolated without rounding): max / rms".to_string(),
            format!(
                "{:.3} / {:.3} mm",
                mm(g.interpolated_tip_error_m.max),
                mm(g.interpolated_tip_error_m.rms)
            ),
        ),
        (
            "lattice bound at the seam keyframes: max".to_string(),
            format!("{:.3} mm", mm(g.lattice_bound_m.max)),
        ),
        (
            "continuous fit at the seam keyframes: max".to_string(),
            format!("{:.2e} mm", mm(plan.fitted.tip_error_m.max)),
        ),
        (
            "max |l* − l_ČL1|: stage 1 → final".to_string(),
            format!(
                "{:.2e} mm → {:.2e} mm",
                mm(plan.stage1.residual_m.max),
                mm(plan.fitted.residual_m.max)
            ),
        ),
        (
            "seam".to_string(),
            format!(
                "{:.1} mm, {} points, {} pass(es)",
                mm(job.seam.length()),
                plan.points.len(),
                plan.passes.len()
            ),
        ),
        ("program".to_string(), format!("{:.2} s", plan.duration_s)),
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
