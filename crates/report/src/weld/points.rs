//! The weld plan as numbers: every seam point as CSV, and the page's headline.

use planning::weld::WeldJob;
use planning::weld::plan::WeldPlan;

/// The per-point table as CSV. θ's reference is in the last six columns: the nominal wire
/// direction ŝ0 (θ grows right-handed about it) and the gripper direction at θ = 0, both
/// in the base frame.
pub fn points_csv(job: &WeldJob, plan: &WeldPlan) -> String {
    let mut out = String::from(
        "point,s_m,tip_x,tip_y,tip_z,theta1_rad,theta_rad,tilt_rad,planar,residual1_m,residual_m,tip_error1_m,tip_error_m,tip_error1_ticks_m,tip_error_ticks_m,torch_error1_rad,torch_error_rad,torch_error1_ticks_rad,torch_error_ticks_rad,joint_motion_rad,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,wire_x,wire_y,wire_z,theta0_x,theta0_y,theta0_z\n",
    );
    for p in &plan.points {
        let t = p.ticks;
        let (_, wire) = job.grip_and_wire(p.s_m);
        let zero = arm::gripper_direction(&wire, 0.0);
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.index, p.s_m, p.tip[0], p.tip[1], p.tip[2], p.theta_rad[0], p.theta_rad[1], p.tilt_rad, p.planar,
            p.stage1.residual_m, p.fitted.residual_m, p.stage1.tip_error_m, p.fitted.tip_error_m,
            p.stage1.tip_error_quantised_m, p.fitted.tip_error_quantised_m, p.stage1.torch_error_rad,
            p.fitted.torch_error_rad, p.stage1.torch_error_quantised_rad, p.fitted.torch_error_quantised_rad,
            p.joint_motion_rad, t[0], t[1], t[2], t[3], t[4], t[5],
            wire.x, wire.y, wire.z, zero.x, zero.y, zero.z
        ));
    }
    out
}

/// The path's states as CSV: per seam keyframe its pass, time, nearest seam point, the
/// wire tip's distance from the seam, the wire's angle and the ticks.
pub fn path_csv(plan: &WeldPlan) -> String {
    let mut out = String::from(
        "pass,time_s,s_m,distance_m,wire_rad,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper\n",
    );
    for s in &plan.path.states {
        let t = s.ticks;
        out.push_str(&format!(
            "{},{},{},{:e},{:e},{},{},{},{},{},{}\n",
            s.pass, s.time_s, s.s_m, s.distance_m, s.wire_rad, t[0], t[1], t[2], t[3], t[4], t[5]
        ));
    }
    out
}

/// What the headline's quantities are, for the text beside its table: one name for each,
/// as the rows and the charts use it.
pub const TERMS: &str = "What the weld's numbers measure (all in mm, by forward kinematics of whole ticks). Path error: the wire tip's distance from the seam curve at every state the servos are commanded through along the seam (each servo linear in ticks between keyframes, rounded to the nearest tick; the program's seam keyframes are one-tick steps, so these are its keyframes); it decides the verdict with the wire's angle from the torch direction (inside the cone, with one) and the travel speed. Best tube: the least error any chain of one-tick steps achieves over a pass, which the path has. Seam points: the fitted pose of each point alone, before and after rounding to ticks.";

/// The weld's headline numbers for its page, in mm throughout: the verdict first, the
/// path error, the best tube, the wire angle, the travel speed, the seam points' fit, the
/// residual of stage 1 and of the fit, the seam, the program's length and the fit's
/// work. [`TERMS`] says what each measures.
pub fn headline(job: &WeldJob, plan: &WeldPlan) -> Vec<(String, String)> {
    let v = &plan.verdict;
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
            "path error (every commanded state): max / rms".to_string(),
            format!(
                "{:.3} / {:.3} mm over {} states",
                mm(v.worst_between_m),
                mm(v.rms_m),
                v.states
            ),
        ),
        (
            "best tube the ticks allow (widest pass)".to_string(),
            format!("{:.3} mm", mm(plan.path.best_tube_m)),
        ),
        (
            "wire from the torch direction: max".to_string(),
            if job.cone_rad > 0.0 {
                format!(
                    "{:.2}° (cone {:.1}°, {} states outside)",
                    v.worst_wire_rad.to_degrees(),
                    job.cone_rad.to_degrees(),
                    v.states_outside_cone
                )
            } else {
                format!("{:.2}° (no cone: weighed)", v.worst_wire_rad.to_degrees())
            },
        ),
        (
            "travel speed".to_string(),
            v.travel_words()
                .trim_start_matches("travel speed ")
                .to_string(),
        ),
        (
            "seam points, the fitted angles: max".to_string(),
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
