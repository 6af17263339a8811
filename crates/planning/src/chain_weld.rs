//! Welding for a chain arm (the SO-101): the Pioneer's weld job file, the wire held in
//! the gripper along its roll axis, sticking out of the jaws.
//!
//! A pitch–roll wrist aims its roll axis only within the arm's vertical plane, so the
//! wire can follow a torch direction exactly only where that direction lies in the plane
//! through the pan axis and the seam point. **The job's cone is what lets it weld**: at
//! each seam point the wire takes the direction of the plane nearest the torch
//! direction (the chain IK's projection of an approach onto the plane), and the plan
//! holds where that is within `cone_deg` of it. The wire tip is exactly on the seam: the
//! tool point is the tip less the stick-out along the projected direction, which depends
//! on the tool point's azimuth, found by a fixed-point iteration.
//!
//! The program: from home to the approach (the tip `approach_m` back along the wire from
//! the seam's start), a straight approach, the seam, a straight retreat, home. Seam
//! keyframes are bisected in until the wire tip at every commanded state lies within the
//! job's tolerance of the seam and the wire within the cone of the torch direction at
//! the nearest seam point; the tip travels at the job's speed (slower where a servo's
//! speed limit requires).

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainAngles, ChainArm};
use nalgebra::Vector3;
use program::{Keyframe, Program, ProgramArm, commanded_states, record_arm};

use crate::weld::WeldJob;

/// The deepest the seam's keyframes are bisected: 2¹² pieces between two initial ones.
const MAX_DEPTH: u32 = 12;
/// Initial seam keyframes: one every this much arc length \[m\].
const INITIAL_STEP_M: f64 = 0.01;
/// Fixed-point iterations of the tool point against the projected wire direction.
const FIXED_POINT_STEPS: usize = 50;

/// Why a chain arm's weld cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainWeldError {
    /// The torch direction lies too far from the arm's plane at a seam point.
    #[error(
        "at {s_mm:.1} mm along the seam the wire can come no nearer than {needed_deg:.3}° to the \
         torch direction (a pitch–roll wrist aims only within the arm's vertical plane); \
         the job's cone is {cone_deg:.2}°: widen torch.cone_deg or turn the torch toward \
         the arm's plane"
    )]
    OutsideCone {
        /// Where \[mm of arc length\].
        s_mm: f64,
        /// The least angle there \[deg\].
        needed_deg: f64,
        /// The job's cone \[deg\].
        cone_deg: f64,
    },
    /// No configuration puts the tip there.
    #[error("at {s_mm:.1} mm along the seam, ({:.4}, {:.4}, {:.4}) m: {why}", at[0], at[1], at[2])]
    Unreachable {
        /// Where \[mm of arc length\].
        s_mm: f64,
        /// The wire tip \[m\].
        at: [f64; 3],
        /// What the IK says.
        why: String,
    },
    /// The tolerance cannot be kept between two keyframes however close.
    #[error(
        "between {from_mm:.1} and {to_mm:.1} mm along the seam the wire tip cannot be kept \
         within {tolerance_mm:.3} mm of the seam and the wire within the cone at every \
         commanded state (the ticks are too coarse there)"
    )]
    Tolerance {
        /// From \[mm of arc length\].
        from_mm: f64,
        /// To \[mm\].
        to_mm: f64,
        /// The tolerance \[mm\].
        tolerance_mm: f64,
    },
    /// The arm has no servo for the gripper (it holds the wire).
    #[error("{0} has no gripper to hold the wire")]
    NoGripper(String),
}

/// A chain arm's weld plan.
#[derive(Debug, Clone)]
pub struct ChainWeldPlan {
    /// The program (version 2).
    pub program: Program<u16>,
    /// The farthest the wire tip is from the seam at a commanded state of the seam's
    /// moves \[m\].
    pub max_tip_error_m: f64,
    /// The widest angle between the wire and the torch direction (at the nearest seam
    /// point) at a commanded state of the seam's moves \[rad\].
    pub max_wire_angle_rad: f64,
    /// The widest angle the plane forces at a seam keyframe, before quantisation \[rad\].
    pub max_plane_angle_rad: f64,
    /// The keyframes on the seam.
    pub seam_keyframes: usize,
    /// The slowest and fastest wire-tip speed between seam keyframes \[m/s\].
    pub travel_speed_m_s: (f64, f64),
    /// The commanded states of the seam's moves, each as (arc length of the nearest seam
    /// point \[m\], tip error \[m\], wire angle \[rad\]): the path error along the seam.
    pub seam_states: Vec<(f64, f64, f64)>,
    /// The whole program against the desk: the arm's lowest point over every commanded
    /// state (`None` only for a program of no keyframes).
    pub desk: Option<program::DeskCheck>,
}

/// The wire tip and direction of `arm` at fractional ticks: the tool point plus the
/// stick-out along the approach (the roll axis, out of the wrist).
pub fn wire_tip(
    arm: &ChainArm,
    ticks: &[f64; 6],
    stick_out_m: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let q: ChainAngles = std::array::from_fn(|j| arm.joints[j].servo.angle(ticks[j]));
    let (p, a) = arm.tool_point_and_approach(&q);
    (p + a * stick_out_m, a)
}

/// The configuration that puts the wire tip at `tip` with the wire as near `d` as the
/// arm's plane allows, nearest `near`: its angles and the angle between the wire and `d`.
fn pose_at(
    arm: &ChainArm,
    tip: &Vector3<f64>,
    d: &Vector3<f64>,
    stick_out_m: f64,
    near: &ChainAngles,
) -> Result<(ChainAngles, f64), String> {
    let mut a = *d;
    let mut last = None;
    for _ in 0..FIXED_POINT_STEPS {
        let p = tip - a * stick_out_m;
        let sols = arm.ik(&p, ApproachTarget::Direction(*d), 0.0);
        let Some(q) = sols.valid().map(|s| s.q).min_by(|x, y| {
            let dist =
                |q: &ChainAngles| q.iter().zip(near).map(|(u, v)| (u - v).abs()).sum::<f64>();
            dist(x).total_cmp(&dist(y))
        }) else {
            return Err(sols.status().to_string());
        };
        let (_, approach) = arm.tool_point_and_approach(&q);
        let moved = (approach - a).norm();
        a = approach;
        last = Some(q);
        if moved < 1e-13 {
            break;
        }
    }
    let q = last.ok_or_else(|| "no configuration".to_string())?;
    Ok((q, a.dot(d).clamp(-1.0, 1.0).acos()))
}

struct Builder<'a> {
    arm: &'a ChainArm,
    keyframes: Vec<Keyframe<u16>>,
    jaw: u16,
}

impl Builder<'_> {
    fn last(&self) -> [u16; 6] {
        self.keyframes.last().map_or([0; 6], |k| k.ticks)
    }

    fn ticks(&self, q: &ChainAngles) -> [u16; 6] {
        let t = self.arm.nearest_ticks(q);
        std::array::from_fn(|j| if j < CHAIN_JOINTS { t[j] } else { self.jaw })
    }

    /// The least time for the move from the last keyframe to `t` at `fraction` of each
    /// servo's speed, and no less than `min_s` (whole milliseconds).
    fn duration(&self, t: &[u16; 6], fraction: f64, min_s: f64) -> f64 {
        let a = self.last();
        let columns = self.arm.servo_columns();
        let need = (0..6)
            .map(|j| f64::from(a[j].abs_diff(t[j])) / (fraction * columns[j].max_speed_ticks_per_s))
            .fold(0.0, f64::max);
        (need.max(min_s) * 1e3).ceil() / 1e3
    }

    fn push(&mut self, t: [u16; 6], dt: f64, label: String) {
        // A move of no length and no time is no keyframe.
        if self.keyframes.last().is_some_and(|k| k.ticks == t) && (dt * 1e3).round() <= 0.0 {
            return;
        }
        let time_s = self
            .keyframes
            .last()
            .map_or(0.0, |k| ((k.time_s + dt) * 1e3).round() / 1e3);
        self.keyframes.push(Keyframe {
            time_s,
            ticks: t,
            label,
        });
    }
}

/// Plans `job` for `arm`. `source` names the job in the program's metadata.
pub fn plan_chain_weld(
    arm: &ChainArm,
    job: &WeldJob,
    source: &str,
) -> Result<ChainWeldPlan, ChainWeldError> {
    let g = arm
        .gripper
        .as_ref()
        .ok_or_else(|| ChainWeldError::NoGripper(arm.name.clone()))?;
    let seam = &job.seam;
    let length = seam.length();
    let s_out = job.stick_out_m;
    let mut b = Builder {
        arm,
        keyframes: Vec::new(),
        // The jaws closed on the wire.
        jaw: g.servo.min.max(g.servo.nearest_tick(0.0)),
    };
    let home: [u16; 6] = std::array::from_fn(|j| {
        if j < CHAIN_JOINTS {
            arm.joints[j].servo.home
        } else {
            b.jaw
        }
    });
    b.push(home, 0.0, "start".into());
    let mut near = arm.home_angles();
    let pose = |s: f64, tip: Vector3<f64>, near: &ChainAngles| {
        let d = job.torch_at(s).into_inner();
        pose_at(arm, &tip, &d, s_out, near).map_err(|why| ChainWeldError::Unreachable {
            s_mm: s * 1e3,
            at: tip.into(),
            why,
        })
    };
    // The seam's keyframes: every INITIAL_STEP_M, each checked against the cone.
    let n = ((length / INITIAL_STEP_M).ceil() as usize).max(1);
    let mut seam_poses: Vec<(f64, ChainAngles)> = Vec::with_capacity(n + 1);
    let mut max_plane: f64 = 0.0;
    for k in 0..=n {
        let s = length * k as f64 / n as f64;
        let (q, angle) = pose(s, seam.point(s), &near)?;
        if angle > job.cone_rad + 1e-12 {
            return Err(ChainWeldError::OutsideCone {
                s_mm: s * 1e3,
                needed_deg: angle.to_degrees(),
                cone_deg: job.cone_rad.to_degrees(),
            });
        }
        max_plane = max_plane.max(angle);
        seam_poses.push((s, q));
        near = q;
    }
    // The approach: the tip back along the wire at the seam's start.
    let start_q = seam_poses[0].1;
    let (_, start_wire) = wire_tip(arm, &b.ticks(&start_q).map(f64::from), s_out);
    let back = seam.point(0.0) - start_wire * job.approach_m;
    let (q_back, _) = pose(0.0, back, &start_q)?;
    let t_back = b.ticks(&q_back);
    let t_start = b.ticks(&start_q);
    if t_back != t_start {
        let dt = b.duration(&t_back, job.joint_speed_fraction, 0.0);
        b.push(t_back, dt, "approach".into());
    }
    // In along the wire, at the travel speed (from home at the joints' pace without an
    // approach).
    let dt = if t_back != t_start {
        b.duration(&t_start, 1.0, job.approach_m / job.travel_speed_m_s)
    } else {
        b.duration(&t_start, job.joint_speed_fraction, 0.0)
    };
    b.push(t_start, dt, "seam start".into());
    // The seam: bisected until every commanded state keeps the tolerance and the cone.
    let within = |ta: &[u16; 6], tb: &[u16; 6], s0: f64, s1: f64| -> bool {
        commanded_states(ta, tb).iter().all(|st| {
            let (tip, wire) = wire_tip(arm, &st.map(f64::from), s_out);
            let (s, e) = seam.nearest_between(&tip, s0, s1);
            let angle = wire.dot(&job.torch_at(s)).clamp(-1.0, 1.0).acos();
            e <= job.tolerance_m && angle <= job.cone_rad + 1e-9
        })
    };
    let mut pieces: Vec<(f64, [u16; 6])> =
        seam_poses.iter().map(|(s, q)| (*s, b.ticks(q))).collect();
    for _ in 0..=MAX_DEPTH {
        let mut out = vec![pieces[0]];
        let mut split = false;
        for w in pieces.windows(2) {
            let ((s0, t0), (s1, t1)) = (w[0], w[1]);
            if !within(&t0, &t1, s0, s1) {
                let sm = (s0 + s1) / 2.0;
                let near_q: ChainAngles =
                    std::array::from_fn(|j| arm.joints[j].servo.angle(f64::from(t0[j])));
                let (qm, angle) = pose(sm, seam.point(sm), &near_q)?;
                if angle > job.cone_rad + 1e-12 {
                    return Err(ChainWeldError::OutsideCone {
                        s_mm: sm * 1e3,
                        needed_deg: angle.to_degrees(),
                        cone_deg: job.cone_rad.to_degrees(),
                    });
                }
                max_plane = max_plane.max(angle);
                let tm = b.ticks(&qm);
                if tm != t0 && tm != t1 {
                    out.push((sm, tm));
                    split = true;
                }
            }
            out.push(w[1]);
        }
        pieces = out;
        if !split {
            break;
        }
    }
    let mut seam_states = Vec::new();
    let (mut slowest, mut fastest) = (f64::INFINITY, 0.0f64);
    for w in pieces.windows(2) {
        let ((s0, t0), (s1, t1)) = (w[0], w[1]);
        if !within(&t0, &t1, s0, s1) {
            return Err(ChainWeldError::Tolerance {
                from_mm: s0 * 1e3,
                to_mm: s1 * 1e3,
                tolerance_mm: job.tolerance_m * 1e3,
            });
        }
        for st in commanded_states(&t0, &t1) {
            let (tip, wire) = wire_tip(arm, &st.map(f64::from), s_out);
            let (s, e) = seam.nearest_between(&tip, s0, s1);
            let angle = wire.dot(&job.torch_at(s)).clamp(-1.0, 1.0).acos();
            seam_states.push((s, e, angle));
        }
        let dt = b.duration(&t1, 1.0, (s1 - s0) / job.travel_speed_m_s);
        let speed = (s1 - s0) / dt;
        slowest = slowest.min(speed);
        fastest = fastest.max(speed);
        let label = if (s1 - length).abs() < 1e-12 {
            "seam end".to_string()
        } else {
            format!("seam {:.1} mm", s1 * 1e3)
        };
        b.push(t1, dt, label);
    }
    // Out along the wire, and home.
    let (_, end_wire) = wire_tip(arm, &b.last().map(f64::from), s_out);
    let away = seam.point(length) - end_wire * job.approach_m;
    let end_q: ChainAngles =
        std::array::from_fn(|j| arm.joints[j].servo.angle(f64::from(b.last()[j])));
    let (q_away, _) = pose(length, away, &end_q)?;
    let t_away = b.ticks(&q_away);
    let dt = b.duration(&t_away, 1.0, job.approach_m / job.travel_speed_m_s);
    b.push(t_away, dt, "retreat".into());
    let dt = b.duration(&home, job.joint_speed_fraction, 0.0);
    b.push(home, dt, "back home".into());
    let max_tip_error_m = seam_states.iter().map(|x| x.1).fold(0.0, f64::max);
    let max_wire_angle_rad = seam_states.iter().map(|x| x.2).fold(0.0, f64::max);
    let seam_keyframes = pieces.len();
    let mut program = Program {
        keyframes: b.keyframes,
        ..Program::default()
    };
    program.set_meta("task", &job.name);
    record_arm(&mut program, arm);
    program.set_meta("generator", &format!("pioneer-arm weld {source}"));
    let desk = program::DeskCheck::measure(&program, arm);
    Ok(ChainWeldPlan {
        desk,
        program,
        max_tip_error_m,
        max_wire_angle_rad,
        max_plane_angle_rad: max_plane,
        seam_keyframes,
        travel_speed_m_s: (slowest, fastest),
        seam_states,
    })
}

impl ChainWeldPlan {
    /// Whether the plan keeps its job: the tip within the tolerance and the wire within
    /// the cone at every commanded state of the seam, and the arm above the desk at every
    /// commanded state of the program.
    pub fn holds(&self, job: &WeldJob) -> bool {
        self.max_tip_error_m <= job.tolerance_m
            && self.max_wire_angle_rad <= job.cone_rad + 1e-9
            && self.desk.as_ref().is_none_or(program::DeskCheck::holds)
    }

    /// The plan's numbers as JSON (`weld --json` for a chain arm).
    pub fn to_json(&self, job: &WeldJob) -> serde_json::Value {
        serde_json::json!({
            "job": job.name,
            "holds": self.holds(job),
            "keyframes": self.program.keyframes.len(),
            "seam_keyframes": self.seam_keyframes,
            "duration_s": self.program.duration_s(),
            "max_tip_error_m": self.max_tip_error_m,
            "tolerance_m": job.tolerance_m,
            "max_wire_angle_deg": self.max_wire_angle_rad.to_degrees(),
            "max_plane_angle_deg": self.max_plane_angle_rad.to_degrees(),
            "cone_deg": job.cone_rad.to_degrees(),
            "travel_speed_m_s": [self.travel_speed_m_s.0, self.travel_speed_m_s.1],
            "seam_states": self.seam_states.len(),
            "desk": self.desk.as_ref().map(program::DeskCheck::to_json),
        })
    }
}
