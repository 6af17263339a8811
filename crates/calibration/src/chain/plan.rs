//! Calibration poses for a chain arm: drawn at random inside the servos' ranges, kept
//! where the arm stays clear of the desk, chosen greedily for the information they give
//! about every parameter (D-optimal), and visited by a program whose every commanded
//! state is clear too.

use arm::chain::{CHAIN_JOINTS, ChainArm};
use nalgebra::SMatrix;
use program::{Keyframe, Program, commanded_states, record_arm};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::{CHAIN_PARAMS, ChainGroups, ChainModel};
use crate::fit::PoseModel;
use crate::measurements::Pose;
use crate::plan::{PlanError, PlanOptions, pose_label};

type J3 = SMatrix<f64, 3, CHAIN_PARAMS>;
type M14 = SMatrix<f64, CHAIN_PARAMS, CHAIN_PARAMS>;

/// A chain arm's calibration plan.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPlan {
    /// Ticks of the five joints per pose, in visiting order.
    pub poses: Vec<[u16; CHAIN_JOINTS]>,
    /// log det of the information matrix of the chosen poses (typical-step units).
    pub log_det: f64,
    /// Candidate poses that were clear.
    pub clear_candidates: usize,
}

/// The typical step of each parameter, in which the information is measured: a tick of
/// zero (of that joint's servo), a millimetre of length or translation, a milliradian of
/// the frame's rotation.
fn typical_steps(arm: &ChainArm) -> [f64; CHAIN_PARAMS] {
    std::array::from_fn(|k| match k {
        0..CHAIN_JOINTS => arm.joints[k].servo.rad_per_tick(),
        _ => 1e-3,
    })
}

/// All six servos' ticks: the joints', then the gripper's home (or 0 without one).
fn with_gripper(arm: &ChainArm, t: &[u16; CHAIN_JOINTS]) -> [u16; 6] {
    let g = arm.gripper.as_ref().map_or(0, |g| g.servo.home);
    std::array::from_fn(|s| if s < CHAIN_JOINTS { t[s] } else { g })
}

/// The joints' home ticks.
fn home(arm: &ChainArm) -> [u16; CHAIN_JOINTS] {
    arm.joints.each_ref().map(|j| j.servo.home)
}

/// Whether the arm at `ticks`, with the gripper at its home tick, has every point whose
/// height changes (the joints from the elbow on, the tool point and the corners of the
/// links' bodies: [`ChainArm::lowest_point`]) at least `clearance_m` above the desk
/// (z = 0 of the base frame).
pub fn pose_clear(arm: &ChainArm, ticks: &[u16; CHAIN_JOINTS], clearance_m: f64) -> bool {
    let jaw = arm
        .gripper
        .as_ref()
        .map_or(0.0, |g| arm.jaw_angle(f64::from(g.servo.home)));
    arm.lowest_point(&arm.angles_from_ticks(ticks), jaw).0 >= clearance_m
}

/// Whether every commanded state of the move from `a` to `b` is clear (the states the
/// servos are sent, [`commanded_states`]).
pub fn move_clear(
    arm: &ChainArm,
    a: &[u16; CHAIN_JOINTS],
    b: &[u16; CHAIN_JOINTS],
    clearance_m: f64,
) -> bool {
    commanded_states(&with_gripper(arm, a), &with_gripper(arm, b))
        .iter()
        .all(|s| pose_clear(arm, &std::array::from_fn(|j| s[j]), clearance_m))
}

/// Plans `opts.poses` poses for `arm` (`opts`: poses, candidates, seed, clearance; its
/// bounds as `calibrate --plan` checks them), informative for the parameters of `groups`.
pub fn plan_chain(
    arm: &ChainArm,
    opts: &PlanOptions,
    groups: ChainGroups,
) -> Result<ChainPlan, PlanError> {
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let home = home(arm);
    let mut candidates = Vec::with_capacity(opts.candidates);
    for _ in 0..opts.candidates {
        let ticks: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| {
            let s = &arm.joints[j].servo;
            // Informative poses lie mostly near the limits: each joint from its outer
            // sixths with probability 1/2, uniformly otherwise.
            let edge = (s.max - s.min) / 6;
            match rng.random_range(0..4) {
                0 => rng.random_range(s.min..=s.min + edge),
                1 => rng.random_range(s.max - edge..=s.max),
                _ => rng.random_range(s.min..=s.max),
            }
        });
        // Clear there, and on the way from home and back (so that a move between two
        // poses that is not clear can go through home).
        if pose_clear(arm, &ticks, opts.clearance_m)
            && move_clear(arm, &home, &ticks, opts.clearance_m)
        {
            candidates.push(ticks);
        }
    }
    if candidates.len() < opts.poses {
        return Err(PlanError::TooFewCandidates {
            clear: candidates.len(),
            drawn: opts.candidates,
            wanted: opts.poses,
        });
    }
    // Each candidate's tool-point Jacobian at the description (measured = predicted).
    let poses: Vec<Pose<u16>> = candidates
        .iter()
        .map(|t| Pose {
            line: 0,
            label: String::new(),
            ticks: *t,
            meas_p_tool: arm.tool_point_and_approach(&arm.angles_from_ticks(t)).0,
            meas_approach: None,
        })
        .collect();
    let signs = arm.joints.each_ref().map(|j| j.servo.sign);
    let model = ChainModel::new(arm, signs, &poses);
    let free = groups.free();
    let theta = [0.0; CHAIN_PARAMS];
    let full = model.jacobian(&theta, &vec![1.0; poses.len()], &free);
    let steps = typical_steps(arm);
    let jacobians: Vec<J3> = (0..poses.len())
        .map(|i| {
            let mut j = J3::zeros();
            for (c, &k) in free.iter().enumerate() {
                for r in 0..3 {
                    j[(r, k)] = full[(3 * i + r, c)] * steps[k];
                }
            }
            j
        })
        .collect();
    let mut info = M14::identity() * 1e-3;
    let mut taken = vec![false; candidates.len()];
    let mut chosen = Vec::with_capacity(opts.poses);
    for _ in 0..opts.poses {
        let Some(inverse) = info.cholesky().map(|c| c.inverse()) else {
            break;
        };
        // The matrix determinant lemma: log det grows by log det(I + J M⁻¹ Jᵀ).
        let best = jacobians
            .iter()
            .enumerate()
            .filter(|(i, _)| !taken[*i])
            .map(|(i, j)| {
                let s = nalgebra::Matrix3::identity() + j * inverse * j.transpose();
                (i, s.determinant().ln())
            })
            .filter(|(_, g)| g.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = best else { break };
        taken[i] = true;
        info += jacobians[i].transpose() * jacobians[i];
        chosen.push(candidates[i]);
    }
    let log_det = info.cholesky().map_or(f64::NEG_INFINITY, |c| {
        2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>()
    });
    Ok(ChainPlan {
        poses: visiting_order(arm, chosen),
        log_det,
        clear_candidates: candidates.len(),
    })
}

/// The time the slowest servo needs between two poses at its top speed \[s\].
fn move_time_s(arm: &ChainArm, a: &[u16; CHAIN_JOINTS], b: &[u16; CHAIN_JOINTS]) -> f64 {
    (0..CHAIN_JOINTS)
        .map(|j| f64::from(a[j].abs_diff(b[j])) / arm.joints[j].servo.max_speed_ticks_per_s)
        .fold(0.0, f64::max)
}

/// Nearest neighbour from home, by the slowest servo's travel time.
fn visiting_order(arm: &ChainArm, poses: Vec<[u16; CHAIN_JOINTS]>) -> Vec<[u16; CHAIN_JOINTS]> {
    crate::plan::nearest_neighbour_order(home(arm), poses, &|a, b| move_time_s(arm, a, b))
}

/// The program visiting the plan's poses from home and back, as the Pioneer's plan does:
/// each move at 80 % of the slowest servo's top speed (at least 0.5 s), then a dwell at
/// the pose, whose two keyframes carry its label (`measure 01`, `measure 01 done`). A
/// move whose commanded states would come lower than `clearance_m` goes through home
/// (`via home` before the pose's label); the moves from home and back are clear by the
/// choice of the candidates.
pub fn chain_program(
    arm: &ChainArm,
    plan: &ChainPlan,
    dwell_s: f64,
    clearance_m: f64,
    source: &str,
) -> Program<u16> {
    let home = home(arm);
    // Whole milliseconds; every duration here is finite and below 10⁶ s.
    let ms = |seconds: f64| (seconds * 1000.0).ceil().max(1.0) as u64;
    let mut program = Program::default();
    record_arm(&mut program, arm);
    program.set_meta(
        "generator",
        &format!("pioneer-arm calibrate --plan {source}"),
    );
    program.set_meta("poses", &plan.poses.len().to_string());
    program.set_meta("dwell-s", &format!("{dwell_s:.3}"));
    program.set_meta("clearance-m", &format!("{clearance_m}"));
    let mut t: u64 = 0;
    let push = |program: &mut Program<u16>, t: u64, ticks: &[u16; CHAIN_JOINTS], label: String| {
        program.keyframes.push(Keyframe {
            time_s: t as f64 / 1000.0,
            ticks: with_gripper(arm, ticks),
            label,
        });
    };
    push(&mut program, 0, &home, "home".to_string());
    let mut at = home;
    let leg = |from: &[u16; CHAIN_JOINTS], to: &[u16; CHAIN_JOINTS]| {
        ms((move_time_s(arm, from, to) / 0.8).max(0.5))
    };
    for (k, pose) in plan.poses.iter().enumerate() {
        if !move_clear(arm, &at, pose, clearance_m) {
            t += leg(&at, &home);
            push(
                &mut program,
                t,
                &home,
                format!("via home to {}", pose_label(k)),
            );
            at = home;
        }
        t += leg(&at, pose);
        push(&mut program, t, pose, pose_label(k));
        t += ms(dwell_s);
        push(&mut program, t, pose, format!("{} done", pose_label(k)));
        at = *pose;
    }
    t += leg(&at, &home);
    push(&mut program, t, &home, "home".to_string());
    program
}

/// The measurement template of a plan: the arm's joint names as tick columns, the ticks
/// of each pose, and x, y, z to fill in.
pub fn chain_template(arm: &ChainArm, plan: &ChainPlan, source: &str) -> String {
    let names: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
    let mut out = format!(
        "# Measurement template (pioneer-arm calibrate --plan {source}).\n\
         # Fill in x,y,z [m]: the tool point ({}) in your measurement frame at each\n\
         # pose, then run: pioneer-arm --arm ARM.toml calibrate --fit THIS_FILE -o fitted.toml\n\
         label,{},x,y,z\n",
        arm.tool.link,
        names.join(",")
    );
    for (k, p) in plan.poses.iter().enumerate() {
        let t: Vec<String> = p.iter().map(u16::to_string).collect();
        out.push_str(&format!("{},{},,,\n", pose_label(k), t.join(",")));
    }
    out
}

/// The time of a chain arm's `calibrate --plan` per candidate drawn \[s\] (its path from
/// home checked state by state, the links' boxes with the skeleton), measured on this
/// project's 2-core machine, release build, SO-101: one pose from 30 000 candidates took
/// 6.5 s (criterion: 30 from 3 000, 0.53 s).
const PLAN_S_PER_CANDIDATE: f64 = 2.2e-4;
/// … and per candidate and pose chosen \[s\]: 50 ns bounds what the scan adds (200
/// poses from 30 000 took as long as one, within the noise).
const PLAN_S_PER_CANDIDATE_POSE: f64 = 5e-8;

/// The estimated time of a chain arm's `calibrate --plan` \[s\]: each candidate's path
/// from home is checked state by state, and each pose chosen scans the candidates.
pub fn chain_plan_work_estimate_s(poses: usize, candidates: usize) -> f64 {
    let (p, c) = (poses as f64, candidates as f64);
    c * PLAN_S_PER_CANDIDATE + p * c * PLAN_S_PER_CANDIDATE_POSE
}
