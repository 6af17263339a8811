//! Pick and place for a chain arm (the SO-101): the Pioneer's task file, planned with the
//! gripper pointing down.
//!
//! For each object, in the file's order: above its pick point with the jaws open, a
//! straight descent, the jaws closed to the object's width less the squeeze, a straight
//! lift, a transfer above its place point, a straight descent, the jaws opened, a straight
//! lift; from home and back to it. The poses come from the chain's closed-form IK with the
//! approach straight down, the wrist rolled so that the jaws close across the block's
//! faces, and the nearest ticks. The jaw ticks come from the gripper's geometry in the
//! description ([`ChainArm::jaw_gap_m`]).
//!
//! - Descents and lifts are straight vertical lines within the task's line tolerance at
//!   every commanded state and along the servos' linear path (keyframes are inserted
//!   where the motion strays; the program's `[line]` check measures the same); they start
//!   as high as the task's clearance height where the arm reaches it pointing down, and
//!   lower where it does not.
//! - A transfer is a straight move in ticks where it is clear, and otherwise goes through
//!   the home pose; if that is not clear either, the plan fails naming what strikes what.
//! - The whole program is checked by [`collision::check_program`], which knows only the
//!   program, the blocks and the scene: every commanded state exactly, and the motion
//!   between them bounded ([`collision::chain_sweep`]).

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainAngles, ChainArm};
use collision::{
    Block, Checker, Contact, Environment, GRASP_MARGIN_M, ProgramCheck, check_program,
};
use nalgebra::Vector3;
use program::{Keyframe, Program, ProgramArm, commanded_states, distance_to_segment, record_arm};

use crate::pick_place::{Task, blocks};

/// The deepest a straight line's keyframes are bisected: 2¹⁰ segments.
const MAX_LINE_DEPTH: u32 = 10;
/// The step by which an approach height is lowered when the arm cannot point down there
/// \[m\].
const HEIGHT_STEP_M: f64 = 0.002;

/// Why a chain arm's task cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainPickError {
    /// The arm has no gripper.
    #[error("{arm} has no gripper: a pick and place needs one")]
    NoGripper {
        /// The arm's name.
        arm: String,
    },
    /// The jaws cannot take an object.
    #[error("{0}")]
    Jaws(String),
    /// A pick or place point cannot be reached with the gripper down.
    #[error("{object} {point} at ({:.4}, {:.4}, {:.4}) m cannot be reached with the gripper pointing down: {why}", at[0], at[1], at[2])]
    Unreachable {
        /// The object.
        object: String,
        /// `pick` or `place`.
        point: &'static str,
        /// The point \[m\].
        at: [f64; 3],
        /// What the IK says.
        why: String,
    },
    /// A descent or lift cannot be kept within the line tolerance.
    #[error("{object}: the {what} cannot be kept within {tolerance_mm:.3} mm of a vertical line")]
    Line {
        /// The object.
        object: String,
        /// Which line.
        what: String,
        /// The tolerance \[mm\].
        tolerance_mm: f64,
    },
    /// A move strikes something, and no way round was found.
    #[error("{label}: {description}")]
    Contact {
        /// The move's label.
        label: String,
        /// What strikes what.
        description: String,
    },
}

/// A chain arm's pick-and-place plan.
#[derive(Debug, Clone)]
pub struct ChainPlan {
    /// The program (version 2), with the task's name and the arm recorded.
    pub program: Program<u16>,
    /// The check of the whole program.
    pub check: ProgramCheck,
    /// Per object: the tool point's distance from its pick and its place point at the
    /// written ticks \[m\].
    pub target_errors_m: Vec<(String, f64, f64)>,
    /// The farthest a descent or lift strays from the segment between its first and last
    /// keyframes' tool points, at its commanded states and along the servos' linear path
    /// \[m\].
    pub max_line_deviation_m: f64,
    /// The transfers that go through the home pose (their labels).
    pub via_home: Vec<String>,
    /// The jaw ticks: open, and closed on each object.
    pub jaw_open: u16,
    /// Closed on each object, in task order.
    pub jaw_closed: Vec<u16>,
}

impl ChainPlan {
    /// Whether the plan keeps everything its task asks: no contact or clearance inside
    /// the margin, every pick and place point within the target tolerance.
    pub fn holds(&self, task: &Task) -> bool {
        self.check.contacts.is_empty()
            && self
                .target_errors_m
                .iter()
                .all(|(_, p, q)| p.max(*q) <= task.motion.target_tolerance_m)
    }
}

/// The tick of the gripper's servo whose jaw gap is the widest at most `gap` (`below`)
/// or the narrowest at least `gap` (otherwise), within its range.
fn jaw_tick(arm: &ChainArm, gap: f64, below: bool) -> Option<u16> {
    let g = arm.gripper.as_ref()?.servo;
    let at = |t: u16| arm.jaw_gap_m(g.angle(f64::from(t)));
    let ticks: Vec<u16> = (g.min..=g.max).collect();
    if below {
        ticks
            .iter()
            .copied()
            .filter(|&t| at(t) <= gap)
            .max_by(|&a, &b| at(a).total_cmp(&at(b)).then(b.cmp(&a)))
    } else {
        ticks
            .iter()
            .copied()
            .filter(|&t| at(t) >= gap)
            .min_by(|&a, &b| at(a).total_cmp(&at(b)).then(a.cmp(&b)))
    }
}

/// A planner's state: the keyframes so far and the check as it grows.
struct Builder<'a> {
    arm: &'a ChainArm,
    task: &'a Task,
    keyframes: Vec<Keyframe<u16>>,
    checker: Checker<'a, ChainArm>,
    max_line_deviation_m: f64,
    via_home: Vec<String>,
}

impl<'a> Builder<'a> {
    fn last(&self) -> [u16; 6] {
        self.keyframes.last().map_or([0; 6], |k| k.ticks)
    }

    /// The time a move from the last keyframe to `ticks` takes at the task's fraction of
    /// each servo's speed, and no faster than `min_s`.
    fn duration(&self, ticks: &[u16; 6], min_s: f64) -> f64 {
        let a = self.last();
        let f = self.task.motion.joint_speed_fraction;
        let columns = self.arm.servo_columns();
        let t = (0..6)
            .map(|j| f64::from(a[j].abs_diff(ticks[j])) / (f * columns[j].max_speed_ticks_per_s))
            .fold(0.0, f64::max);
        // Whole milliseconds, as the file writes times.
        (t.max(min_s) * 1e3).ceil() / 1e3
    }

    /// Appends a keyframe after `dt_s`; returns the contact its move makes, if any.
    fn push(&mut self, ticks: [u16; 6], dt_s: f64, label: String) -> Option<Contact> {
        // A move of no length and no time (a line from a point to itself, where the arm
        // cannot point down above it) is no keyframe.
        if !self.keyframes.is_empty() && ticks == self.last() && (dt_s * 1e3).round() <= 0.0 {
            return None;
        }
        // Whole milliseconds, as the file holds them.
        let time_s = self
            .keyframes
            .last()
            .map_or(0.0, |k| ((k.time_s + dt_s) * 1e3).round() / 1e3);
        self.keyframes.push(Keyframe {
            time_s,
            ticks,
            label,
        });
        let k = self.keyframes.last()?;
        let moves = self.checker.extend([(&k.ticks, k.label.as_str())]);
        self.checker.measure(moves)
    }

    /// Appends a move to `ticks` at the joints' pace.
    fn go(&mut self, ticks: [u16; 6], label: String) -> Result<(), ChainPickError> {
        let dt = self.duration(&ticks, 0.0);
        match self.push(ticks, dt, label) {
            Some(c) => Err(contact(c)),
            None => Ok(()),
        }
    }

    /// A transfer to `ticks`: straight in ticks, or through the home pose.
    fn transfer(&mut self, ticks: [u16; 6], label: String) -> Result<(), ChainPickError> {
        let before = (self.keyframes.clone(), self.checker.clone());
        let dt = self.duration(&ticks, 0.0);
        let Some(direct) = self.push(ticks, dt, label.clone()) else {
            return Ok(());
        };
        (self.keyframes, self.checker) = before;
        let mut home = home_ticks(self.arm);
        home[5] = ticks[5];
        let dt = self.duration(&home, 0.0);
        let via = format!("{label} (through home)");
        if self.push(home, dt, via.clone()).is_some() {
            return Err(contact(direct));
        }
        let dt = self.duration(&ticks, 0.0);
        if self.push(ticks, dt, label.clone()).is_some() {
            return Err(contact(direct));
        }
        self.via_home.push(label);
        Ok(())
    }

    /// The jaws to `jaw` with the joints still, then the dwell.
    fn grip(&mut self, jaw: u16, label: String) -> Result<(), ChainPickError> {
        let mut t = self.last();
        t[5] = jaw;
        self.go(t, label.clone())?;
        let dwell = self.task.gripper.dwell_s;
        if dwell > 0.0
            && let Some(c) = self.push(t, dwell, format!("{label} (dwell)"))
        {
            return Err(contact(c));
        }
        Ok(())
    }

    /// How far the arm strays from the segment `a`–`b` moving from `ta` to `tb`: at every
    /// commanded state, and along the servos' linear path between the keyframes at every
    /// eighth of a tick of the servo that moves most (what a simulation samples lies on
    /// that path).
    fn stray(&self, ta: &[u16; 6], tb: &[u16; 6], a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let at = |t: &[f64; 6]| distance_to_segment(&self.arm.tool_point(t), a, b);
        let states = commanded_states(ta, tb)
            .iter()
            .map(|s| at(&s.map(f64::from)))
            .fold(0.0, f64::max);
        let (fa, fb) = (ta.map(f64::from), tb.map(f64::from));
        let n = 8
            * (0..CHAIN_JOINTS)
                .map(|j| ta[j].abs_diff(tb[j]))
                .max()
                .unwrap_or(0)
                .max(1) as usize;
        (0..=n)
            .map(|i| {
                let f = i as f64 / n as f64;
                at(&std::array::from_fn(|j| fa[j] + (fb[j] - fa[j]) * f))
            })
            .fold(states, f64::max)
    }

    /// A straight vertical line from the last keyframe's tool point to `to`, with the
    /// jaw at the last keyframe's tick, its keyframes labelled `[line]`: keyframes on the
    /// vertical are bisected in until every commanded state, and the servos' linear path,
    /// lies within the line tolerance of the segment between the tool points of the
    /// line's first and last keyframes (the program's `[line]` check).
    fn line(&mut self, to: Vector3<f64>, roll: f64, label: String) -> Result<(), ChainPickError> {
        let a = self.last();
        let jaw = a[5];
        let from = self.arm.tool_point(&a.map(f64::from));
        let tol = self.task.motion.line_tolerance_m;
        let speed = self.task.motion.vertical_speed_m_s;
        let object = label.split(':').next().unwrap_or_default().to_string();
        let fail = || ChainPickError::Line {
            object: object.clone(),
            what: label.clone(),
            tolerance_mm: tol * 1e3,
        };
        let ticks_at = |p: Vector3<f64>, near: &[u16; 6]| -> Option<[u16; 6]> {
            let q = down_pose(self.arm, &p, roll, &angles(self.arm, near))?;
            let t = self.arm.nearest_ticks(&q);
            Some(std::array::from_fn(|j| {
                if j < CHAIN_JOINTS { t[j] } else { jaw }
            }))
        };
        let end = ticks_at(to, &a).ok_or_else(fail)?;
        let end_point = self.arm.tool_point(&end.map(f64::from));
        // The keyframes on the line (their target points and ticks): split where the
        // motion strays.
        let mut points = vec![(from, a), (to, end)];
        for _ in 0..=MAX_LINE_DEPTH {
            let mut out = vec![points[0]];
            let mut split = false;
            for w in points.windows(2) {
                let (pa, ta) = w[0];
                let (pb, tb) = w[1];
                if self.stray(&ta, &tb, &from, &end_point) > tol {
                    let mid = (pa + pb) / 2.0;
                    let tm = ticks_at(mid, &ta).ok_or_else(fail)?;
                    if tm != ta && tm != tb {
                        out.push((mid, tm));
                        split = true;
                    }
                }
                out.push(w[1]);
            }
            points = out;
            if !split {
                break;
            }
        }
        for w in points.windows(2) {
            let worst = self.stray(&w[0].1, &w[1].1, &from, &end_point);
            if worst > tol {
                return Err(fail());
            }
            self.max_line_deviation_m = self.max_line_deviation_m.max(worst);
        }
        for (p, t) in points.iter().skip(1).copied() {
            let prev = self.arm.tool_point(&self.last().map(f64::from));
            let dt = self.duration(&t, (p - prev).norm() / speed);
            if let Some(c) = self.push(t, dt, format!("{label} [line]")) {
                return Err(contact(c));
            }
        }
        Ok(())
    }
}

fn contact(c: Contact) -> ChainPickError {
    ChainPickError::Contact {
        label: c.label,
        description: c.description,
    }
}

fn home_ticks(arm: &ChainArm) -> [u16; 6] {
    let mut t = [0; 6];
    for (j, joint) in arm.joints.iter().enumerate() {
        t[j] = joint.servo.home;
    }
    t[5] = arm.gripper.as_ref().map_or(0, |g| g.servo.home);
    t
}

fn angles(arm: &ChainArm, t: &[u16; 6]) -> ChainAngles {
    std::array::from_fn(|j| arm.joints[j].servo.angle(f64::from(t[j])))
}

/// The valid gripper-down configuration at `p` with the wrist at `roll`, nearest `near`.
fn down_pose(
    arm: &ChainArm,
    p: &Vector3<f64>,
    roll: f64,
    near: &ChainAngles,
) -> Option<ChainAngles> {
    let sols = arm.ik(p, ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2), roll);
    sols.valid().map(|s| s.q).min_by(|a, b| {
        let d = |q: &ChainAngles| q.iter().zip(near).map(|(x, y)| (x - y).abs()).sum::<f64>();
        d(a).total_cmp(&d(b))
    })
}

/// Why `p` has no gripper-down configuration, in words.
fn why_not(arm: &ChainArm, p: &Vector3<f64>) -> String {
    arm.ik(p, ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2), 0.0)
        .status()
        .to_string()
}

/// The wrist roll \[rad\] that turns the jaws' closing direction onto a face normal of an
/// axis-aligned block at `p`, with the gripper down: the closing direction at roll 0,
/// turned by the least angle onto the base frame's x or y axis (0 where that fails).
fn roll_for(arm: &ChainArm, p: &Vector3<f64>, near: &ChainAngles) -> f64 {
    let quarter = std::f64::consts::FRAC_PI_2;
    // The closing direction's azimuth, off the nearest multiple of 90°.
    let off = |q: &ChainAngles| {
        jaw_direction(arm, q).map(|d| {
            let a = d.y.atan2(d.x);
            a - (a / quarter).round() * quarter
        })
    };
    let Some(a0) = down_pose(arm, p, 0.0, near).and_then(|q| off(&q)) else {
        return 0.0;
    };
    for roll in [a0, -a0] {
        if let Some(q) = down_pose(arm, p, roll, near)
            && off(&q).is_some_and(|o| o.abs() < 1e-6)
        {
            return roll;
        }
    }
    0.0
}

/// The direction the jaw's tool point moves as the jaw opens, at `q` (unit, base frame).
fn jaw_direction(arm: &ChainArm, q: &ChainAngles) -> Option<Vector3<f64>> {
    let g = arm.gripper.as_ref()?;
    let f = arm.frames(q);
    let parent = arm.joints.iter().position(|j| j.child == g.parent)?;
    let (r, o) = f.links[parent];
    let origin = o + r * Vector3::from(g.xyz);
    let axis = (r * arm::chain::rpy_matrix(g.rpy) * Vector3::from(g.axis)).normalize();
    (axis.cross(&(f.tool_point() - origin))).try_normalize(1e-12)
}

/// The highest point at most `top` above `p` where the arm points down, from `near`.
fn above(arm: &ChainArm, p: Vector3<f64>, top: f64, roll: f64, near: &ChainAngles) -> Vector3<f64> {
    let mut z = top.max(p.z);
    while z > p.z {
        let c = Vector3::new(p.x, p.y, z);
        if down_pose(arm, &c, roll, near).is_some() {
            return c;
        }
        z -= HEIGHT_STEP_M;
    }
    p
}

/// Plans `task` for `arm` among `env`: the program from home through every object and
/// back, and its check. `source` names the task in the program's metadata.
pub fn plan_chain(
    arm: &ChainArm,
    task: &Task,
    env: &Environment,
    source: &str,
) -> Result<ChainPlan, ChainPickError> {
    if arm.gripper.is_none() {
        return Err(ChainPickError::NoGripper {
            arm: arm.name.clone(),
        });
    }
    let widest = task.objects.iter().map(|o| o.width_m).fold(0.0, f64::max);
    let open_gap = task.gripper.open_gap_m.unwrap_or(f64::INFINITY);
    let jaw_open = if open_gap.is_finite() {
        jaw_tick(arm, open_gap, false).ok_or_else(|| {
            ChainPickError::Jaws(format!(
                "the jaws open {:.1} mm at most, not the task's open_gap_m {:.1} mm",
                widest_gap(arm) * 1e3,
                open_gap * 1e3
            ))
        })?
    } else {
        jaw_tick(arm, widest_gap(arm), false).unwrap_or(0)
    };
    let open_m = arm.jaw_gap_m(arm.jaw_angle(f64::from(jaw_open)));
    if open_m <= widest + GRASP_MARGIN_M {
        return Err(ChainPickError::Jaws(format!(
            "the jaws open {:.1} mm, not wider than the widest object ({:.1} mm) by the \
             grasp margin {:.1} mm",
            open_m * 1e3,
            widest * 1e3,
            GRASP_MARGIN_M * 1e3
        )));
    }
    let mut jaw_closed = Vec::with_capacity(task.objects.len());
    for o in &task.objects {
        let want = o.width_m - task.gripper.squeeze_m;
        jaw_closed.push(jaw_tick(arm, want.max(0.0), true).ok_or_else(|| {
            ChainPickError::Jaws(format!(
                "the jaws cannot close to {:.1} mm on `{}` ({:.1} mm less the squeeze)",
                want * 1e3,
                o.name,
                o.width_m * 1e3
            ))
        })?);
    }
    let blocks: Vec<Block> = blocks(task);
    let mut b = Builder {
        arm,
        task,
        keyframes: Vec::new(),
        checker: Checker::new(arm, env, &blocks, task.motion.clearance_m),
        max_line_deviation_m: 0.0,
        via_home: Vec::new(),
    };
    let mut home = home_ticks(arm);
    b.push(home, 0.0, "start".into());
    let mut target_errors_m = Vec::new();
    for (o, &closed) in task.objects.iter().zip(&jaw_closed) {
        let mut errors = [0.0; 2];
        for (k, (point, name)) in [(o.pick, "pick"), (o.place, "place")]
            .into_iter()
            .enumerate()
        {
            let p = Vector3::from(point);
            let near = angles(arm, &b.last());
            if down_pose(arm, &p, 0.0, &near).is_none() {
                return Err(ChainPickError::Unreachable {
                    object: o.name.clone(),
                    point: name,
                    at: point,
                    why: why_not(arm, &p),
                });
            }
            let roll = roll_for(arm, &p, &near);
            let top = above(arm, p, task.clearance_height_m, roll, &near);
            let q_top = down_pose(arm, &top, roll, &near).unwrap_or(near);
            let t = arm.nearest_ticks(&q_top);
            let jaw = if k == 0 { jaw_open } else { closed };
            let over: [u16; 6] = std::array::from_fn(|j| if j < CHAIN_JOINTS { t[j] } else { jaw });
            let what = if k == 0 {
                "gripper open"
            } else {
                "carrying it"
            };
            b.transfer(over, format!("{}: to above {name} ({what})", o.name))?;
            b.line(p, roll, format!("{}: down to {name}", o.name))?;
            errors[k] = (arm.tool_point(&b.last().map(f64::from)) - p).norm();
            let (jaw_to, word) = if k == 0 {
                (closed, "close")
            } else {
                (jaw_open, "open")
            };
            b.grip(jaw_to, format!("{}: {word}", o.name))?;
            b.line(top, roll, format!("{}: up from {name}", o.name))?;
        }
        target_errors_m.push((o.name.clone(), errors[0], errors[1]));
    }
    home[5] = b.last()[5];
    b.transfer(home, "back home".into())?;
    let mut program = Program {
        keyframes: b.keyframes,
        ..Program::default()
    };
    program.set_meta("task", &task.name);
    record_arm(&mut program, arm);
    program.set_meta("generator", &format!("pioneer-arm pick-place {source}"));
    program.set_meta(
        "line-tolerance-m",
        &format!("{}", task.motion.line_tolerance_m),
    );
    // The check of the program as written, independent of how it was built.
    let check = check_program(arm, &program, env, &blocks, task.motion.clearance_m);
    Ok(ChainPlan {
        program,
        check,
        target_errors_m,
        max_line_deviation_m: b.max_line_deviation_m,
        via_home: b.via_home,
        jaw_open,
        jaw_closed,
    })
}

/// The widest the jaws open \[m\].
fn widest_gap(arm: &ChainArm) -> f64 {
    arm.gripper.as_ref().map_or(0.0, |g| {
        (g.servo.min..=g.servo.max)
            .map(|t| arm.jaw_gap_m(g.servo.angle(f64::from(t))))
            .fold(0.0, f64::max)
    })
}

impl ChainPlan {
    /// The cycle time \[s\].
    pub fn cycle_time_s(&self) -> f64 {
        self.program.duration_s()
    }

    /// The smallest clearance at the commanded states over the pairs the margin applies
    /// to (scene boxes, the blocks not handled), and the bound over the whole motion \[m\]
    /// (infinite where nothing is near).
    pub fn least_margin_m(&self) -> (f64, f64) {
        let states = self
            .check
            .moves
            .iter()
            .map(|m| m.margin_clearance_m)
            .fold(f64::INFINITY, f64::min);
        let bound = self
            .check
            .moves
            .iter()
            .map(|m| m.margin_bound_m)
            .fold(f64::INFINITY, f64::min);
        (states, bound)
    }

    /// The plan's numbers as JSON (`pick-place --json` for a chain arm).
    pub fn to_json(&self, task: &Task) -> serde_json::Value {
        let finite = |x: f64| x.is_finite().then_some(x);
        let (states, bound) = self.least_margin_m();
        serde_json::json!({
            "task": task.name,
            "holds": self.holds(task),
            "keyframes": self.program.keyframes.len(),
            "cycle_time_s": self.cycle_time_s(),
            "jaw_open_tick": self.jaw_open,
            "jaw_closed_ticks": self.jaw_closed,
            "max_line_deviation_m": self.max_line_deviation_m,
            "line_tolerance_m": task.motion.line_tolerance_m,
            "target_tolerance_m": task.motion.target_tolerance_m,
            "target_errors": self.target_errors_m.iter().map(|(o, p, q)| serde_json::json!({
                "object": o, "pick_m": p, "place_m": q,
            })).collect::<Vec<_>>(),
            "transfers_via_home": self.via_home,
            "clearance_margin_m": self.check.margin_m,
            "least_margin_clearance_m": finite(states),
            "least_margin_bound_m": finite(bound),
            "object_clearances": self.check.block_clearances().iter().zip(&task.objects).map(|(c, o)| serde_json::json!({
                "object": o.name,
                "clearance_m": c.as_ref().map(|(d, _)| *d).and_then(finite),
                "at": c.as_ref().map(|(_, l)| l.clone()),
            })).collect::<Vec<_>>(),
            "grasps": self.check.grasps.len(),
            "checked_configurations": self.check.samples,
            "contacts": self.check.contacts.iter().map(|c| c.description.clone()).collect::<Vec<_>>(),
        })
    }
}
