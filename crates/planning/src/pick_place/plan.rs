//! The pick-and-place planner.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::sync::{Arc, Mutex};

use arm::ticks::{DirectionTerm, TickBox, TickObjective, TipLine, ToolAxis};
use arm::{Arm, IkStatus, JOINT_COUNT, JointAngles, Reach, Servo, Ticks};
use collision::{Block, Checker, Environment, World};
use nalgebra::Vector3;
use program::{Constraint, Keyframe, Program};

use super::order::Order;
use super::search::OrderSearch;
use super::summary::Verdict;
use super::task::Task;
use super::transfer::{MAX_SAMPLES, plan_path, segment_violation};
use crate::path::{max_deviation_from_line, min_height};
use crate::timing::{ceil_ms, joint_move_time};

/// Steps of the scan for the highest reachable approach height \[m\].
const HEIGHT_SCAN_STEP_M: f64 = 0.001;
/// Bisections of the last scan step (0.001 m / 2¹⁰ ≈ 1 µm).
const HEIGHT_BISECTIONS: u32 = 10;
/// The seed of the transfers' random samples (each transfer adds its index).
const TRANSFER_SEED: u64 = 0x005e_ed0f_7a5c;

/// Deepest bisection of one move before the planner gives up on a tolerance.
const MAX_DEPTH: u32 = 12;

/// What set the duration of a move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Limiter {
    /// This servo's speed limit.
    Servo(Servo),
    /// The task's vertical speed.
    VerticalSpeed,
    /// The gripper dwell time.
    Dwell,
}

impl fmt::Display for Limiter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Limiter::Servo(s) => write!(f, "{s} speed"),
            Limiter::VerticalSpeed => f.write_str("vertical speed"),
            Limiter::Dwell => f.write_str("gripper dwell"),
        }
    }
}

/// The smallest distance of one servo from its limits over the program.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// The servo.
    pub servo: Servo,
    /// The distance to the nearer of min and max \[ticks\].
    pub ticks: u8,
    /// The label of the keyframe where it is smallest.
    pub at: String,
}

/// The quantisation error at one pick or place point.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantisationError {
    /// The object.
    pub object: String,
    /// "pick" or "place".
    pub point: &'static str,
    /// Distance between the target and the tool point of the written ticks \[m\].
    pub error_m: f64,
    /// The approach's angle from straight down, from FK of the ticks \[rad\].
    pub approach_from_vertical_rad: f64,
    /// The grasp (or release) pitch its descent and lift keep \[rad\] (0: vertical).
    pub pitch_rad: f64,
}

/// What a plan reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Duration of the whole program \[s\].
    pub cycle_time_s: f64,
    /// Number of keyframes.
    pub keyframes: usize,
    /// What set the pace, with the time it set \[s\], longest first.
    pub pace: Vec<(Limiter, f64)>,
    /// The margin of every servo to its limits.
    pub margins: Vec<Margin>,
    /// The quantisation error at every pick and place point.
    pub quantisation: Vec<QuantisationError>,
    /// The largest distance from a requested straight line during the descents and lifts
    /// (joint-interpolated motion of the written ticks) \[m\].
    pub max_line_deviation_m: f64,
    /// The lowest tool height during the transfer moves \[m\].
    pub min_transfer_height_m: f64,
    /// The objects in the order they are moved.
    pub order: Vec<String>,
    /// Where each descent starts and each lift ends: per object, pick then place.
    pub approach: Vec<ApproachHeight>,
    /// Every transfer: how it was found and how many waypoints it has.
    pub transfers: Vec<TransferPath>,
    /// The smallest clearance of every move, from the check of the written program.
    pub moves: Vec<MoveClearance>,
    /// The smallest clearance between the arm (and the carried object) and each object
    /// over the program, in the task's order.
    pub objects: Vec<ObjectClearance>,
    /// Configurations the program check measured (the centres of the boxes of commanded
    /// states it swept, and of their parts).
    pub checked_configurations: usize,
    /// The clearance margin kept from scene boxes and other objects \[m\].
    pub clearance_margin_m: f64,
    /// The smallest distance at the commanded states over the pairs the margin applies
    /// to, over the program \[m\]: at least the margin.
    pub least_margin_clearance_m: f64,
    /// A proven lower bound on the same over the whole program, between the commanded
    /// states too \[m\]: at least the margin.
    pub least_margin_bound_m: f64,
    /// The smallest clearance to each scene box, in the scene's order.
    pub scene: Vec<SceneClearance>,
    /// How the order was chosen, when it was searched for ([`Order::Auto`]).
    pub search: Option<OrderSearch>,
    /// The plan against its tolerances: the pick and place points, the descents and
    /// lifts, the clearance margin.
    pub verdict: Verdict,
}

/// The height a descent starts at and its lift ends at.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproachHeight {
    /// The object.
    pub object: String,
    /// "pick" or "place".
    pub point: &'static str,
    /// The tool point's height there \[m\].
    pub height_m: f64,
    /// Why it is below the task's clearance height, if it is (the reach above it).
    pub limited_by: Option<String>,
}

/// How a transfer was found.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferPath {
    /// The move's label.
    pub label: String,
    /// Waypoints between its ends (0: the straight joint-space move).
    pub waypoints: usize,
}

/// The smallest clearance of one move (the arm's solids and the carried object against
/// the objects, the scene's boxes and the mounting plane).
#[derive(Debug, Clone, PartialEq)]
pub struct MoveClearance {
    /// The label of the keyframe that ends the move.
    pub label: String,
    /// The smallest distance \[m\].
    pub clearance_m: f64,
    /// The moving body nearest it.
    pub body: String,
    /// What it is nearest.
    pub other: String,
    /// The smallest distance to each object \[m\], in the task's order (`None` while the
    /// object is carried).
    pub objects_m: Vec<Option<f64>>,
    /// The smallest distance over the pairs the clearance margin applies to \[m\] (scene
    /// boxes, objects other than the one handled and what the carried one rests on);
    /// infinite where none is within reach.
    pub margin_clearance_m: f64,
    /// That pair: the moving body and what it is nearest (empty where none).
    pub margin_pair: (String, String),
    /// A proven lower bound on the same over the whole move, between the commanded states
    /// too \[m\]: at least the margin.
    pub margin_bound_m: f64,
}

/// The smallest clearance to one scene box over the program.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneClearance {
    /// The box's name.
    pub name: String,
    /// The smallest distance of the arm or the carried object to it \[m\].
    pub clearance_m: f64,
    /// The label of the move where it is smallest.
    pub at: String,
}

/// The smallest clearance to one object over the program.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectClearance {
    /// The object.
    pub object: String,
    /// The smallest distance of the arm or the carried object to it \[m\] (not counting
    /// the moves that carry it).
    pub clearance_m: f64,
    /// The label of the move where it is smallest.
    pub at: String,
}

impl Summary {
    /// The worst quantisation error at a pick or place point.
    pub fn worst_quantisation(&self) -> Option<&QuantisationError> {
        self.quantisation
            .iter()
            .max_by(|a, b| a.error_m.total_cmp(&b.error_m))
    }
}

/// A planned program with its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The program, valid for the arm it was planned for.
    pub program: Program,
    /// What it does, in numbers.
    pub summary: Summary,
}

/// Why a task cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A point of the task cannot be reached with the gripper vertical.
    #[error("object `{object}`: the {point} point ({:.4}, {:.4}, {:.4}) m {}", target[0], target[1], target[2], describe(status))]
    Unreachable {
        /// The object.
        object: String,
        /// Which point ("pick", "place", "above pick", …).
        point: &'static str,
        /// The tool point \[m\].
        target: [f64; 3],
        /// Why, with numbers.
        status: IkStatus,
    },
    /// The object is at least as wide as this arm's gripper opens: it could never be
    /// gripped.
    #[error(
        "object `{object}` is {:.1} mm wide, but the gripper of this arm opens {:.1} mm{}: it could never be gripped",
        width_m * 1e3, open_m * 1e3,
        if *asked { " (as wide as it goes)" } else { "" }
    )]
    TooWide {
        /// The object.
        object: String,
        /// Its width \[m\].
        width_m: f64,
        /// The widest gap the gripper opens to \[m\].
        open_m: f64,
        /// Whether the task asked for a wider gap than the arm has.
        asked: bool,
    },
    /// A straight move could not be kept within the tolerance.
    #[error(
        "object `{object}`: {step} strays {:.2} mm from the straight line (tolerance {:.2} mm) even with keyframes every {:.2} mm",
        deviation_m * 1e3, tolerance_m * 1e3, spacing_m * 1e3
    )]
    LineTolerance {
        /// The object.
        object: String,
        /// The move.
        step: String,
        /// The deviation left \[m\].
        deviation_m: f64,
        /// The tolerance \[m\].
        tolerance_m: f64,
        /// The keyframe spacing reached \[m\].
        spacing_m: f64,
    },
    /// A pose or move of the task touches an object, a scene box or the mounting plane, or
    /// comes closer to a scene box or another object than the clearance margin.
    #[error("{step}: {}", collision::describe_pair(body, other, *distance_m, *required_m))]
    Collision {
        /// The object whose step it is ("home" for the move home).
        object: String,
        /// The move (its label).
        step: String,
        /// The moving body (a link, a finger or the carried object).
        body: String,
        /// What it strikes or comes too close to.
        other: String,
        /// How close it comes \[m\] (a lower bound over the move).
        distance_m: f64,
        /// How close it may come \[m\]: the margin, or touching.
        required_m: f64,
        /// Where \[fractional ticks of servos 1–6\]: a commanded state, or between two.
        ticks: Box<[f64; 6]>,
    },
    /// The automatic order was asked for more objects than the search takes.
    #[error(
        "the task has {objects} objects; `--order auto` orders at most {max} (plan them in the file's order, or in parts)"
    )]
    TooManyToOrder {
        /// The task's objects.
        objects: usize,
        /// The most the search takes.
        max: usize,
    },
    /// No collision-free transfer was found within the search's effort.
    #[error(
        "{step}: no path keeping the {:.1} mm clearance margin found within {samples} random samples (the straight move: {straight})",
        margin_m * 1e3
    )]
    NoPath {
        /// The object whose step it is ("home" for the move home).
        object: String,
        /// The move (its label).
        step: String,
        /// What breaks a rule on the straight joint-space move, in words.
        straight: String,
        /// The clearance margin \[m\].
        margin_m: f64,
        /// The samples drawn.
        samples: usize,
        /// The transfer's start \[ticks\].
        from: Ticks,
        /// The transfer's end \[ticks\].
        to: Ticks,
    },
}

/// How to plan: the surroundings and the order of the objects.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// The mounting plane and the scene's fixed boxes.
    pub env: Environment,
    /// The order the objects are moved in.
    pub order: Order,
}

impl Default for PlanOptions {
    /// The mounting plane as the only obstacle besides the objects; the file's order.
    fn default() -> PlanOptions {
        PlanOptions {
            env: Environment {
                mounting_plane: true,
                fixed: Vec::new(),
            },
            order: Order::File,
        }
    }
}

/// The task's objects as blocks for the collision checks: cubes of their width, centred on
/// their pick points.
pub fn blocks(task: &Task) -> Vec<Block> {
    task.objects
        .iter()
        .map(|o| Block {
            name: o.name.clone(),
            size_m: o.width_m,
            start: Vector3::from(o.pick),
        })
        .collect()
}

fn describe(status: &IkStatus) -> String {
    match status {
        IkStatus::OutOfReach {
            reach: Reach::TooFar { beyond_m },
        } => format!("is out of reach: {beyond_m:.4} m beyond the stretched arm"),
        IkStatus::OutOfReach {
            reach: Reach::TooNear { inside_m },
        } => format!("is out of reach: {inside_m:.4} m too close to the shoulder"),
        IkStatus::LimitBlocked { branch, least } => format!(
            "is blocked by the joint limits: the best branch ({branch}) breaks the {} limit by {:.2} deg",
            least.joint,
            least.by_rad.to_degrees()
        ),
        IkStatus::OutOfReach {
            reach: Reach::Reachable,
        }
        | IkStatus::Solved => "has no valid solution".to_string(),
    }
}

/// The keyframes of one straight move: (ticks, duration \[s\], what set it), the
/// configuration it ends in and its largest deviation from the line \[m\].
#[derive(Debug, Clone)]
struct LineMoves {
    steps: Vec<(Ticks, f64, Limiter)>,
    q: JointAngles,
    max_deviation_m: f64,
}

/// A straight move's label and the state it starts from, as raw words.
type LineKey = (String, Vec<u64>);

/// What planners of one task share when many of them plan from similar states: the
/// straight moves already planned, by their label and the state they start from (a
/// straight move does not depend on the blocks).
#[derive(Debug, Default)]
pub(super) struct Memo {
    lines: Mutex<HashMap<LineKey, Result<LineMoves, PlanError>>>,
}

/// The planner's state while it appends keyframes.
#[derive(Clone)]
pub(super) struct Planner<'a> {
    arm: &'a Arm,
    task: &'a Task,
    keyframes: Vec<Keyframe>,
    q: JointAngles,
    ticks: Ticks,
    time_ms: u64,
    pace: Vec<(Limiter, f64)>,
    max_line_dev: f64,
    min_transfer: f64,
    /// The tool pitch of the current descent and lift \[rad\] (0: straight down).
    pitch: f64,
    /// The blocks where they stand, and the one carried.
    world: World<'a>,
    /// The transfers so far.
    transfers: Vec<TransferPath>,
    /// The check of the keyframes so far, as they are written.
    checker: Checker<'a>,
    /// Every pick and place so far: object, point, target, ticks, pitch.
    targets: Vec<(String, &'static str, Vector3<f64>, Ticks, f64)>,
    /// Every approach height so far.
    approach: Vec<ApproachHeight>,
    /// The gripper tick that opens it.
    open_tick: u8,
    /// Straight moves planned before, shared with other planners of the task.
    memo: Option<Arc<Memo>>,
}

impl<'a> Planner<'a> {
    fn push(&mut self, ticks: Ticks, duration_s: f64, limiter: Limiter, label: String) {
        let d = ceil_ms(duration_s).max(0.001);
        // Saturating: an absurdly slow arm gives a time the program's validation refuses.
        self.time_ms = self.time_ms.saturating_add((d * 1000.0).round() as u64);
        match self.pace.iter_mut().find(|(l, _)| *l == limiter) {
            Some((_, t)) => *t += d,
            None => self.pace.push((limiter, d)),
        }
        self.ticks = ticks;
        self.keyframes.push(Keyframe {
            time_s: self.time_ms as f64 / 1000.0,
            ticks,
            label,
        });
    }

    /// The valid IK solution (gripper vertical) nearest the current configuration.
    fn solve(
        &self,
        object: &str,
        point: &'static str,
        p: &Vector3<f64>,
    ) -> Result<JointAngles, PlanError> {
        self.solve_near(&self.q, object, point, p)
    }

    /// The valid IK solution (gripper vertical) nearest `q`.
    fn solve_near(
        &self,
        q: &JointAngles,
        object: &str,
        point: &'static str,
        p: &Vector3<f64>,
    ) -> Result<JointAngles, PlanError> {
        let sols = self.arm.ik_pitch(p, self.pitch);
        match sols.nearest_valid(q) {
            Some(s) => Ok(s.q),
            None => Err(PlanError::Unreachable {
                object: object.to_string(),
                point,
                target: [p.x, p.y, p.z],
                status: sols.status(),
            }),
        }
    }

    /// The best ticks of the box around `q` (wrist ±`w` ticks) by `objective`; the 3⁵
    /// quantisation when nothing in the box is feasible.
    fn search(&self, q: &JointAngles, objective: &TickObjective, w: u8) -> [u8; JOINT_COUNT] {
        let b = TickBox {
            centre: *q,
            wrist_half_width: [w, w],
        };
        self.arm
            .search_ticks(objective, &b, 1)
            .best
            .first()
            .map_or_else(|| self.arm.quantize_best(q).ticks, |c| c.ticks)
    }

    fn ticks_for(&self, q: &JointAngles, gripper: u8) -> Ticks {
        let (p, z) = self.arm.tool_point_and_approach(q);
        let t = self.search(q, &TickObjective::tool_point(p, z), 1);
        [t[0], t[1], t[2], t[3], t[4], gripper]
    }

    /// The ticks of a grasp or release at `p` and the pitch its descent and lift keep:
    /// with a pitch tolerance, the best tick vector whose approach (FK) lies within it of
    /// straight down, searched along the family of tilted poses; without, the best ticks
    /// around the vertical pose. Falls back to vertical where the tilted pitch would leave
    /// the point above out of reach.
    fn grasp(
        &self,
        object: &str,
        point: &'static str,
        p: &Vector3<f64>,
        above: &Vector3<f64>,
    ) -> Result<([u8; JOINT_COUNT], f64), PlanError> {
        let q0 = self.solve(object, point, p)?;
        let down = -Vector3::z();
        let tol = self.task.gripper.pitch_tolerance_rad;
        let vertical = self.search(&q0, &TickObjective::tool_point(*p, down), 1);
        if tol == 0.0 {
            return Ok((vertical, 0.0));
        }
        let mut o = TickObjective::tool_point(*p, down);
        o.direction.limit_rad = tol;
        let rpt = self.arm.joints[4]
            .rad_per_tick()
            .min(self.arm.joints[3].rad_per_tick());
        let w = ((tol / rpt).ceil() + 2.0).min(14.0) as u8; // in 3..=14
        let b = TickBox {
            centre: q0,
            wrist_half_width: [w, w],
        };
        let vertical_error = self
            .arm
            .tick_candidate(&TickObjective::tool_point(*p, down), &vertical)
            .map_or(f64::INFINITY, |c| c.tip_error_m);
        // The best candidates in turn, until one whose pitch keeps the point above in
        // reach; none that is less accurate than the vertical gripper's ticks.
        for c in self.arm.search_ticks(&o, &b, 16).best {
            if c.tip_error_m > vertical_error {
                break;
            }
            let (at, z) = self
                .arm
                .tool_point_and_approach(&self.arm.angles_from_ticks(&c.ticks));
            let rho = at.x.hypot(at.y).max(1e-12);
            let radial = Vector3::new(at.x / rho, at.y / rho, 0.0);
            let pitch = z.dot(&radial).atan2(-z.z);
            let solves = |at: &Vector3<f64>| {
                self.arm
                    .ik_pitch(at, pitch)
                    .nearest_valid(&self.q)
                    .is_some()
            };
            if solves(p) && solves(above) {
                return Ok((c.ticks, pitch));
            }
        }
        Ok((vertical, 0.0))
    }

    /// Ticks for a pose on the line `from`–`to`: the neighbour whose tool point lies
    /// nearest the line, with a pull toward the target point `p` so that keyframes keep
    /// their place along it.
    fn ticks_on_line(
        &self,
        q: &JointAngles,
        gripper: u8,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        p: &Vector3<f64>,
    ) -> Ticks {
        let (_, z) = self.arm.tool_point_and_approach(q);
        let o = TickObjective {
            target: *p,
            stick_out_m: 0.0,
            line: Some(TipLine {
                from: *from,
                to: *to,
                pull: 0.25,
            }),
            direction: DirectionTerm {
                axis: ToolAxis::Z,
                reference: z,
                weight_m_per_rad: 0.0,
                limit_rad: f64::INFINITY,
            },
        };
        let t = self.search(q, &o, 1);
        [t[0], t[1], t[2], t[3], t[4], gripper]
    }

    /// A joint move to `ticks`, timed by the servo speeds.
    fn joint_move(&mut self, ticks: Ticks, label: String) {
        let (t, servo) = joint_move_time(
            self.arm,
            &self.ticks,
            &ticks,
            self.task.motion.joint_speed_fraction,
        );
        self.push(ticks, t, Limiter::Servo(servo), label);
    }

    /// A straight move of the tool point from the current pose to the pose that reaches
    /// `to`, gripper fixed (see [`Planner::line_moves`]), appended; taken from the memo
    /// when the same move was planned from the same state before.
    fn line(
        &mut self,
        object: &str,
        step: &str,
        point: &'static str,
        to: Vector3<f64>,
        end: Option<[u8; JOINT_COUNT]>,
    ) -> Result<(), PlanError> {
        let label = format!("{object}: {step} {}", Constraint::Line);
        let moves = match &self.memo {
            Some(memo) => {
                let mut key: Vec<u64> = self.q.iter().map(|v| v.to_bits()).collect();
                key.extend(self.ticks.iter().map(|&t| u64::from(t)));
                key.extend([self.pitch, to.x, to.y, to.z].map(f64::to_bits));
                key.extend(end.iter().flatten().map(|&t| u64::from(t)));
                key.push(point.len() as u64);
                let key = (label.clone(), key);
                let known = memo.lines.lock().ok().and_then(|m| m.get(&key).cloned());
                match known {
                    Some(m) => m,
                    None => {
                        let m = self.line_moves(object, step, point, to, end);
                        if let Ok(mut lines) = memo.lines.lock() {
                            lines.insert(key, m.clone());
                        }
                        m
                    }
                }
            }
            None => self.line_moves(object, step, point, to, end),
        }?;
        for (t, d, lim) in moves.steps {
            self.push(t, d, lim, label.clone());
        }
        self.q = moves.q;
        self.max_line_dev = self.max_line_dev.max(moves.max_deviation_m);
        Ok(())
    }

    /// The keyframes of a straight move of the tool point from the current pose to the
    /// pose that reaches `to`, gripper fixed. The line runs between the tool points of the
    /// two written tick vectors (what the arm really does; the endpoints' own offsets from
    /// their targets are quantisation errors, reported apart); keyframes are inserted by
    /// bisection until the joint-interpolated motion stays within the line tolerance.
    fn line_moves(
        &self,
        object: &str,
        step: &str,
        point: &'static str,
        to: Vector3<f64>,
        end: Option<[u8; JOINT_COUNT]>,
    ) -> Result<LineMoves, PlanError> {
        let gripper = self.ticks[5];
        let tol = self.task.motion.line_tolerance_m;
        let q_end = self.solve(object, point, &to)?;
        let t_end = match end {
            Some(t) => [t[0], t[1], t[2], t[3], t[4], gripper],
            None => self.ticks_for(&q_end, gripper),
        };
        let from = self.tool_point(&self.ticks);
        let to = self.tool_point(&t_end);
        let mut out = LineMoves {
            steps: Vec::new(),
            q: self.q,
            max_deviation_m: 0.0,
        };
        let mut ticks = self.ticks;
        // Work list of parameter values still to reach, in order (nearest on top).
        let mut stack = vec![(1.0f64, 0u32)];
        let mut s0 = 0.0f64;
        while let Some((s1, depth)) = stack.pop() {
            let (q1, t1) = if s1 >= 1.0 {
                (q_end, t_end)
            } else {
                let p1 = from + (to - from) * s1;
                let q1 = self.solve_near(&out.q, object, point, &p1)?;
                (q1, self.ticks_on_line(&q1, gripper, &from, &to, &p1))
            };
            let dev = max_deviation_from_line(self.arm, &ticks, &t1, &from, &to);
            if dev > tol {
                if depth >= MAX_DEPTH {
                    return Err(PlanError::LineTolerance {
                        object: object.to_string(),
                        step: step.to_string(),
                        deviation_m: dev,
                        tolerance_m: tol,
                        spacing_m: (to - from).norm() * (s1 - s0),
                    });
                }
                stack.push((s1, depth + 1));
                stack.push(((s0 + s1) / 2.0, depth + 1));
                continue;
            }
            out.max_deviation_m = out.max_deviation_m.max(dev);
            let length = (to - from).norm() * (s1 - s0);
            let (tj, servo) =
                joint_move_time(self.arm, &ticks, &t1, self.task.motion.joint_speed_fraction);
            let tv = length / self.task.motion.vertical_speed_m_s;
            let (d, lim) = if tj >= tv {
                (tj, Limiter::Servo(servo))
            } else {
                (tv, Limiter::VerticalSpeed)
            };
            out.q = q1;
            out.steps.push((t1, d, lim));
            ticks = t1;
            s0 = s1;
        }
        Ok(out)
    }

    fn tool_point(&self, t: &Ticks) -> Vector3<f64> {
        let q = self.arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        self.arm.tool_point_and_approach(&q).0
    }

    /// A collision-free transfer from the current pose to `to_ticks` (pose `to_q`): the
    /// straight joint-space move where it is clear, otherwise the waypoints of the search
    /// in ticks (see `transfer.rs`). Free orientation: only the ends are fixed.
    fn transfer(
        &mut self,
        object: &str,
        label: String,
        to_q: JointAngles,
        to_ticks: Ticks,
    ) -> Result<(), PlanError> {
        if let Some(v) = segment_violation(self.arm, &self.world, &to_ticks, &to_ticks) {
            return Err(self.collision(object, format!("{label} (its end)"), &v));
        }
        let from = self.ticks;
        let seed = TRANSFER_SEED.wrapping_add(self.transfers.len() as u64);
        let Some(path) = plan_path(self.arm, &self.world, &from, &to_ticks, seed) else {
            let straight = segment_violation(self.arm, &self.world, &from, &to_ticks)
                .map_or_else(|| "clear".to_string(), |v| self.world.describe(&v));
            return Err(PlanError::NoPath {
                object: object.to_string(),
                step: label,
                straight,
                margin_m: self.world.margin_m,
                samples: MAX_SAMPLES,
                from,
                to: to_ticks,
            });
        };
        self.transfers.push(TransferPath {
            label: label.clone(),
            waypoints: path.len().saturating_sub(2),
        });
        for t in path.into_iter().skip(1) {
            let low = min_height(self.arm, &self.ticks, &t);
            self.min_transfer = self.min_transfer.min(low);
            self.joint_move(t, label.clone());
        }
        self.q = to_q;
        Ok(())
    }

    /// The highest tool height above `p`, up to the task's clearance height, from which the
    /// vertical descent to `p` is reachable all the way (scanned every
    /// [`HEIGHT_SCAN_STEP_M`] from `p` up, the last step bisected); with the reason when it
    /// is below the clearance height.
    fn approach_height(&self, p: &Vector3<f64>) -> (f64, Option<String>) {
        let top = self.task.clearance_height_m;
        let at = |z: f64| Vector3::new(p.x, p.y, z);
        let ok = |z: f64| {
            self.arm
                .ik_pitch(&at(z), 0.0)
                .nearest_valid(&self.q)
                .is_some()
        };
        let steps = ((top - p.z) / HEIGHT_SCAN_STEP_M).ceil().max(0.0) as u32;
        let mut good = p.z;
        for k in 1..=steps {
            let z = (p.z + f64::from(k) * HEIGHT_SCAN_STEP_M).min(top);
            if !ok(z) {
                let (mut lo, mut hi) = (good, z);
                for _ in 0..HEIGHT_BISECTIONS {
                    let mid = (lo + hi) / 2.0;
                    if ok(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let why = describe(&self.arm.ik_pitch(&at(hi), 0.0).status());
                return (lo, Some(format!("the point above at {:.4} m {why}", hi)));
            }
            good = z;
        }
        (top.max(p.z), None)
    }

    /// A rule broken on `step`, as a plan error.
    fn collision(&self, object: &str, step: String, v: &collision::Violation) -> PlanError {
        PlanError::Collision {
            object: object.to_string(),
            step,
            body: self.world.body_name(v.body),
            other: self.world.other_name(self.world.other(v.other)),
            distance_m: v.distance_m,
            required_m: v.required_m,
            ticks: Box::new(v.ticks.unwrap_or([f64::NAN; 6])),
        }
    }

    /// Holds the pose while the gripper moves to `gripper`, then dwells.
    fn grip(&mut self, gripper: u8, label: String) {
        let mut t = self.ticks;
        t[5] = gripper;
        let (tj, servo) = joint_move_time(
            self.arm,
            &self.ticks,
            &t,
            self.task.motion.joint_speed_fraction,
        );
        let dwell = self.task.gripper.dwell_s;
        let (d, lim) = if tj >= dwell {
            (tj, Limiter::Servo(servo))
        } else {
            (dwell, Limiter::Dwell)
        };
        self.push(t, d, lim, label);
    }
}

/// Plans a pick-and-place task for `arm` with the default options (the mounting plane as
/// the only fixed obstacle, the file's order). `source` names the task file in the
/// program's metadata. Nothing is returned unless every object can be moved.
pub fn plan(task: &Task, arm: &Arm, source: &str) -> Result<Plan, PlanError> {
    plan_with(task, arm, source, &PlanOptions::default())
}

/// Plans a pick-and-place task for `arm` among `opts.env`, in the order `opts.order` asks
/// for. With [`Order::Auto`], the feasible order with the shortest program (the first in
/// lexicographic order of the file's indices on a tie; see [`super::shortest`]); when none
/// is feasible, the file order's reason is returned.
pub fn plan_with(
    task: &Task,
    arm: &Arm,
    source: &str,
    opts: &PlanOptions,
) -> Result<Plan, PlanError> {
    let order: Vec<usize> = (0..task.objects.len()).collect();
    match opts.order {
        Order::File => plan_in_order(task, arm, source, &opts.env, &order),
        Order::Auto if task.objects.len() > super::search::MAX_OBJECTS => {
            Err(PlanError::TooManyToOrder {
                objects: task.objects.len(),
                max: super::search::MAX_OBJECTS,
            })
        }
        Order::Auto => match super::search::shortest(task, arm, &opts.env) {
            Some(found) => {
                let mut plan = plan_in_order(task, arm, source, &opts.env, &found.order)?;
                plan.summary.search = Some(found.report);
                Ok(plan)
            }
            None => plan_in_order(task, arm, source, &opts.env, &order),
        },
    }
}

/// Plans the objects of `task` in `order` (indices into `task.objects`).
pub(super) fn plan_in_order(
    task: &Task,
    arm: &Arm,
    source: &str,
    env: &Environment,
    order: &[usize],
) -> Result<Plan, PlanError> {
    let blocks = blocks(task);
    let mut p = Planner::start(task, arm, env, &blocks)?;
    for &i in order {
        let moves = p.object(i)?;
        p.measure(moves)?;
    }
    let moves = p.home()?;
    p.measure(moves)?;
    Ok(p.finish(source))
}

impl<'a> Planner<'a> {
    /// The planner at home, nothing moved yet, checking against `env` and `blocks` (the
    /// task's objects at their start, [`blocks`]).
    pub(super) fn start(
        task: &'a Task,
        arm: &'a Arm,
        env: &'a Environment,
        blocks: &'a [Block],
    ) -> Result<Planner<'a>, PlanError> {
        let open_tick = match task.gripper.open_gap_m {
            Some(g) => arm.gripper.tick_for_gap(g),
            None => arm.gripper.servo.max,
        };
        let widest = arm.gripper.gap_open_m;
        let open_m = task.gripper.open_gap_m.map_or(widest, |g| g.min(widest));
        if let Some(o) = task.objects.iter().find(|o| o.width_m >= open_m) {
            return Err(PlanError::TooWide {
                object: o.name.clone(),
                width_m: o.width_m,
                open_m,
                asked: task.gripper.open_gap_m.is_some_and(|g| g > widest),
            });
        }
        let home: Ticks = arm.home_ticks();
        let mut p = Planner {
            arm,
            task,
            keyframes: Vec::new(),
            q: arm.home_angles(),
            ticks: home,
            time_ms: 0,
            pace: Vec::new(),
            max_line_dev: 0.0,
            min_transfer: f64::INFINITY,
            pitch: 0.0,
            world: World::new(env, blocks).with_margin(task.motion.clearance_m),
            transfers: Vec::new(),
            checker: Checker::new(arm, env, blocks, task.motion.clearance_m),
            targets: Vec::new(),
            approach: Vec::new(),
            open_tick,
            memo: None,
        };
        p.keyframes.push(Keyframe {
            time_s: 0.0,
            ticks: home,
            label: "start".to_string(),
        });
        Ok(p)
    }

    /// The same planner sharing `memo` with others.
    pub(super) fn with_memo(mut self, memo: Arc<Memo>) -> Planner<'a> {
        self.memo = Some(memo);
        self
    }

    /// The program's duration so far \[ms\].
    pub(super) fn time_ms(&self) -> u64 {
        self.time_ms
    }

    /// What the rest of the plan depends on besides the objects still to move: the
    /// configuration, where every block stands, and the state of the check (see
    /// [`Checker::key`]). Two planners with equal keys (and the same
    /// objects moved) plan every continuation alike, taking the same time.
    pub(super) fn key(&self) -> Vec<u64> {
        let mut k: Vec<u64> = self.q.iter().map(|v| v.to_bits()).collect();
        k.extend(self.ticks.iter().map(|&t| u64::from(t)));
        k.push(self.pitch.to_bits());
        k.push(self.transfers.len() as u64);
        for pose in &self.world.poses {
            k.extend(pose.translation.vector.iter().map(|v| v.to_bits()));
            k.extend(pose.rotation.coords.iter().map(|v| v.to_bits()));
        }
        k.push(self.world.held.map_or(u64::MAX, |(h, _)| h as u64));
        k.extend(self.checker.key());
        k
    }

    /// Infers the rules of the keyframes appended since the last call (with `close`, the
    /// program is complete); returns the moves whose rules became final, for
    /// [`Planner::measure`].
    fn settle(&mut self, close: bool) -> Range<usize> {
        let done = self.checker.len();
        let r = self.checker.extend(
            self.keyframes[done..]
                .iter()
                .map(|k| (&k.ticks, k.label.as_str())),
        );
        if close {
            r.start..self.checker.close().end
        } else {
            r
        }
    }

    /// Sweeps `moves` of the program as written; the first pair closer than its rule
    /// allows, as a plan error.
    pub(super) fn measure(&mut self, moves: Range<usize>) -> Result<(), PlanError> {
        match self.checker.measure(moves) {
            Some(c) => Err(PlanError::Collision {
                object: c.label.split(':').next().unwrap_or("home").to_string(),
                step: c.label.clone(),
                body: c.body.clone(),
                other: c.other.clone(),
                distance_m: c.distance_m,
                required_m: c.required_m,
                ticks: Box::new(c.ticks),
            }),
            None => Ok(()),
        }
    }

    /// Moves object `index` of the task from its pick point to its place point (paper
    /// §6). Returns the moves to check ([`Planner::measure`]): those whose rules this
    /// settled.
    pub(super) fn object(&mut self, index: usize) -> Result<Range<usize>, PlanError> {
        let (arm, task) = (self.arm, self.task);
        let o = &task.objects[index];
        let open_tick = self.open_tick;
        let pick = Vector3::from(o.pick);
        let place = Vector3::from(o.place);
        let close_tick = arm
            .gripper
            .tick_for_gap((o.width_m - task.gripper.squeeze_m).max(0.0));
        // Check both points first, so an unreachable object fails before any planning.
        self.pitch = 0.0;
        for (point, at) in [("pick", &pick), ("place", &place)] {
            self.solve(&o.name, point, at)?;
        }
        let (pick_z, pick_limit) = self.approach_height(&pick);
        let (place_z, place_limit) = self.approach_height(&place);
        let above_pick = Vector3::new(pick.x, pick.y, pick_z);
        let above_place = Vector3::new(place.x, place.y, place_z);
        self.approach.push(ApproachHeight {
            object: o.name.clone(),
            point: "pick",
            height_m: pick_z,
            limited_by: pick_limit,
        });
        self.approach.push(ApproachHeight {
            object: o.name.clone(),
            point: "place",
            height_m: place_z,
            limited_by: place_limit,
        });
        let (pick_ticks, pick_pitch) = self.grasp(&o.name, "pick", &pick, &above_pick)?;
        self.pitch = pick_pitch;
        let qa = self.solve(&o.name, "above pick", &above_pick)?;
        let ta = self.ticks_for(&qa, open_tick);
        self.transfer(
            &o.name,
            format!("{}: to above pick (gripper open)", o.name),
            qa,
            ta,
        )?;
        self.line(&o.name, "down to pick", "pick", pick, Some(pick_ticks))?;
        self.targets
            .push((o.name.clone(), "pick", pick, self.ticks, pick_pitch));
        self.grip(close_tick, format!("{}: close", o.name));
        let tool = arm.tool_pose_from_ticks(&five(&self.ticks));
        self.world.grasp(index, &tool);
        self.line(&o.name, "lift", "above pick", above_pick, None)?;
        self.pitch = 0.0;
        let (place_ticks, place_pitch) = self.grasp(&o.name, "place", &place, &above_place)?;
        self.pitch = place_pitch;
        let qb = self.solve(&o.name, "above place", &above_place)?;
        let tb = self.ticks_for(&qb, close_tick);
        self.transfer(&o.name, format!("{}: to above place", o.name), qb, tb)?;
        self.line(&o.name, "down to place", "place", place, Some(place_ticks))?;
        self.targets
            .push((o.name.clone(), "place", place, self.ticks, place_pitch));
        self.grip(open_tick, format!("{}: open", o.name));
        let tool = arm.tool_pose_from_ticks(&five(&self.ticks));
        self.world.release(&tool);
        self.line(&o.name, "lift", "above place", above_place, None)?;
        self.pitch = 0.0;
        Ok(self.settle(false))
    }

    /// The move home, which completes the program. Returns the moves still to check.
    pub(super) fn home(&mut self) -> Result<Range<usize>, PlanError> {
        let (home_q, home) = (self.arm.home_angles(), self.arm.home_ticks());
        self.transfer("home", "home".to_string(), home_q, home)?;
        Ok(self.settle(true))
    }

    /// The program and its summary, from a planner that has moved every object and gone
    /// home.
    pub(super) fn finish(self, source: &str) -> Plan {
        let (arm, task) = (self.arm, self.task);
        let env = self.world.env;
        let cal = arm.servos();
        let mut program = Program {
            keyframes: self.keyframes,
            ..Program::default()
        };
        program.set_meta("task", &task.name);
        program::record_arm(&mut program, arm);
        program.set_meta("generator", &format!("pioneer-arm pick-place {source}"));
        program.set_meta(
            "line-tolerance-m",
            &format!("{}", task.motion.line_tolerance_m),
        );
        let order = self
            .targets
            .iter()
            .filter(|t| t.1 == "pick")
            .map(|t| t.0.clone())
            .collect();
        // The written program as a whole at tick resolution (what the servos do), checked
        // as it was written.
        let check = self.checker.finish();
        let moves = check
            .moves
            .iter()
            .map(|m| MoveClearance {
                label: m.label.clone(),
                clearance_m: m.clearance_m,
                body: m.nearest.0.clone(),
                other: m.nearest.1.clone(),
                objects_m: m.block_clearance_m.clone(),
                margin_clearance_m: m.margin_clearance_m,
                margin_pair: m.margin_nearest.clone(),
                margin_bound_m: m.margin_bound_m,
            })
            .collect();
        let scene = check
            .fixed_clearances()
            .into_iter()
            .zip(&env.fixed)
            .map(|((clearance_m, at), f)| SceneClearance {
                name: f.name.clone(),
                clearance_m,
                at,
            })
            .collect();
        let objects = check
            .block_clearances()
            .into_iter()
            .zip(&task.objects)
            .map(|(c, o)| {
                let (clearance_m, at) = c.unwrap_or((f64::INFINITY, String::new()));
                ObjectClearance {
                    object: o.name.clone(),
                    clearance_m,
                    at,
                }
            })
            .collect();
        let quantisation: Vec<QuantisationError> = self
            .targets
            .into_iter()
            .map(|(object, point, target, ticks, pitch_rad)| {
                let q = arm.angles_from_ticks(&five(&ticks));
                let (at, z) = arm.tool_point_and_approach(&q);
                let down = -Vector3::z();
                QuantisationError {
                    object,
                    point,
                    error_m: (at - target).norm(),
                    approach_from_vertical_rad: z.cross(&down).norm().atan2(z.dot(&down)),
                    pitch_rad,
                }
            })
            .collect();
        let margins = Servo::ALL
            .iter()
            .enumerate()
            .filter_map(|(i, &servo)| {
                program
                    .keyframes
                    .iter()
                    .map(|k| {
                        let t = k.ticks[i];
                        ((t - cal[i].min).min(cal[i].max - t), &k.label)
                    })
                    .min_by_key(|(m, _)| *m)
                    .map(|(ticks, at)| Margin {
                        servo,
                        ticks,
                        at: at.clone(),
                    })
            })
            .collect();
        let mut pace = self.pace;
        pace.sort_by(|a, b| b.1.total_cmp(&a.1));
        let verdict = Verdict::measure(
            arm,
            task,
            &program,
            &quantisation,
            check.margin_clearance_m(),
            check.margin_bound_m(),
        );
        let summary = Summary {
            cycle_time_s: program.duration_s(),
            keyframes: program.keyframes.len(),
            pace,
            margins,
            quantisation,
            max_line_deviation_m: self.max_line_dev,
            min_transfer_height_m: self.min_transfer,
            order,
            approach: self.approach,
            transfers: self.transfers,
            moves,
            objects,
            checked_configurations: check.samples,
            clearance_margin_m: task.motion.clearance_m,
            least_margin_clearance_m: check.margin_clearance_m(),
            least_margin_bound_m: check.margin_bound_m(),
            scene,
            search: None,
            verdict,
        };
        Plan { program, summary }
    }
}

/// Servos 1–5 of a tick vector.
fn five(t: &Ticks) -> [u8; JOINT_COUNT] {
    [t[0], t[1], t[2], t[3], t[4]]
}
