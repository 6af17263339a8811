//! The pick-and-place planner.

use std::fmt;

use arm::ticks::{DirectionTerm, TickBox, TickObjective, TipLine, ToolAxis};
use arm::{Arm, IkStatus, JOINT_COUNT, JointAngles, Reach, Servo, Ticks};
use nalgebra::Vector3;
use program::{Constraint, Keyframe, Program};

use super::task::Task;
use crate::path::{max_deviation_from_line, min_height};
use crate::timing::{ceil_ms, joint_move_time};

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
    /// A transfer could not be kept above the clearance height.
    #[error(
        "{step}: the tool dips to {:.4} m, below the clearance height {:.4} m",
        low_m,
        clearance_m
    )]
    Clearance {
        /// The move.
        step: String,
        /// The lowest height reached \[m\].
        low_m: f64,
        /// The clearance height \[m\].
        clearance_m: f64,
    },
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

/// The planner's state while it appends keyframes.
struct Planner<'a> {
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
        let sols = self.arm.ik_pitch(p, self.pitch);
        match sols.nearest_valid(&self.q) {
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
            let tilted = Planner {
                pitch,
                keyframes: Vec::new(),
                pace: Vec::new(),
                ..*self
            };
            if tilted.solve(object, point, p).is_ok() && tilted.solve(object, point, above).is_ok()
            {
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
    /// `to`, gripper fixed. The line runs between the tool points of the two written tick
    /// vectors (what the arm really does; the endpoints' own offsets from their targets
    /// are quantisation errors, reported apart); keyframes are inserted by bisection
    /// until the joint-interpolated motion stays within the line tolerance.
    fn line(
        &mut self,
        object: &str,
        step: &str,
        point: &'static str,
        to: Vector3<f64>,
        end: Option<[u8; JOINT_COUNT]>,
    ) -> Result<(), PlanError> {
        let label = format!("{object}: {step} {}", Constraint::Line);
        let gripper = self.ticks[5];
        let tol = self.task.motion.line_tolerance_m;
        let q_end = self.solve(object, point, &to)?;
        let t_end = match end {
            Some(t) => [t[0], t[1], t[2], t[3], t[4], gripper],
            None => self.ticks_for(&q_end, gripper),
        };
        let from = self.tool_point(&self.ticks);
        let to = self.tool_point(&t_end);
        // Work list of parameter values still to reach, in order (nearest on top).
        let mut stack = vec![(1.0f64, 0u32)];
        let mut s0 = 0.0f64;
        while let Some((s1, depth)) = stack.pop() {
            let (q1, t1) = if s1 >= 1.0 {
                (q_end, t_end)
            } else {
                let p1 = from + (to - from) * s1;
                let q1 = self.solve(object, point, &p1)?;
                (q1, self.ticks_on_line(&q1, gripper, &from, &to, &p1))
            };
            let dev = max_deviation_from_line(self.arm, &self.ticks, &t1, &from, &to);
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
            self.max_line_dev = self.max_line_dev.max(dev);
            let length = (to - from).norm() * (s1 - s0);
            let (tj, servo) = joint_move_time(
                self.arm,
                &self.ticks,
                &t1,
                self.task.motion.joint_speed_fraction,
            );
            let tv = length / self.task.motion.vertical_speed_m_s;
            let (d, lim) = if tj >= tv {
                (tj, Limiter::Servo(servo))
            } else {
                (tv, Limiter::VerticalSpeed)
            };
            self.q = q1;
            self.push(t1, d, lim, label.clone());
            s0 = s1;
        }
        Ok(())
    }

    fn tool_point(&self, t: &Ticks) -> Vector3<f64> {
        let q = self.arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        self.arm.tool_point_and_approach(&q).0
    }

    /// A transfer from the current pose to `ticks` (pose `q`, tool at `to`) that keeps the
    /// tool at or above the clearance height, with Cartesian waypoints where the joint
    /// motion would dip.
    fn transfer(
        &mut self,
        object: &str,
        step: &str,
        to_q: JointAngles,
        to_ticks: Ticks,
        to: Vector3<f64>,
    ) -> Result<(), PlanError> {
        let clearance = self.task.clearance_height_m;
        let transfer_z = clearance + self.task.motion.line_tolerance_m;
        let label = format!("{step} {}", Constraint::Above { z_m: clearance });
        let mut targets: Vec<(JointAngles, Ticks, Vector3<f64>, u32)> =
            vec![(to_q, to_ticks, to, 0)];
        while let Some((q, t, p, depth)) = targets.pop() {
            let low = min_height(self.arm, &self.ticks, &t);
            if low < clearance {
                if depth >= MAX_DEPTH {
                    return Err(PlanError::Clearance {
                        step: label,
                        low_m: low,
                        clearance_m: clearance,
                    });
                }
                // A waypoint halfway, lifted to the transfer height.
                let here = self.arm.tool_point_and_approach(&self.q).0;
                let mut mid = (here + p) / 2.0;
                mid.z = mid.z.max(transfer_z);
                let qm = self.solve(object, "transfer waypoint", &mid)?;
                let tm = self.ticks_for(&qm, t[5]);
                targets.push((q, t, p, depth + 1));
                targets.push((qm, tm, mid, depth + 1));
                continue;
            }
            self.min_transfer = self.min_transfer.min(low);
            self.q = q;
            self.joint_move(t, label.clone());
        }
        Ok(())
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

/// Plans a pick-and-place task for `arm`. `source` names the task file in the program's
/// metadata. Nothing is returned unless every object can be moved.
pub fn plan(task: &Task, arm: &Arm, source: &str) -> Result<Plan, PlanError> {
    let cal = arm.servos();
    let home: Ticks = arm.home_ticks();
    let home_q = arm.home_angles();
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
    let mut p = Planner {
        arm,
        task,
        keyframes: Vec::new(),
        q: home_q,
        ticks: home,
        time_ms: 0,
        pace: Vec::new(),
        max_line_dev: 0.0,
        min_transfer: f64::INFINITY,
        pitch: 0.0,
    };
    p.keyframes.push(Keyframe {
        time_s: 0.0,
        ticks: home,
        label: "start".to_string(),
    });
    let transfer_z = task.clearance_height_m + task.motion.line_tolerance_m;
    let mut targets = Vec::new();
    for o in &task.objects {
        let pick = Vector3::from(o.pick);
        let place = Vector3::from(o.place);
        let above_pick = Vector3::new(pick.x, pick.y, transfer_z);
        let above_place = Vector3::new(place.x, place.y, transfer_z);
        let close_tick = arm
            .gripper
            .tick_for_gap((o.width_m - task.gripper.squeeze_m).max(0.0));
        // Check every point first, so an unreachable object fails before any planning.
        p.pitch = 0.0;
        for (point, at) in [
            ("pick", &pick),
            ("place", &place),
            ("above pick", &above_pick),
            ("above place", &above_place),
        ] {
            p.solve(&o.name, point, at)?;
        }
        let (pick_ticks, pick_pitch) = p.grasp(&o.name, "pick", &pick, &above_pick)?;
        p.pitch = pick_pitch;
        let qa = p.solve(&o.name, "above pick", &above_pick)?;
        let ta = p.ticks_for(&qa, open_tick);
        p.transfer(
            &o.name,
            &format!("{}: to above pick (gripper open)", o.name),
            qa,
            ta,
            above_pick,
        )?;
        p.line(&o.name, "down to pick", "pick", pick, Some(pick_ticks))?;
        targets.push((o.name.clone(), "pick", pick, p.ticks, pick_pitch));
        p.grip(close_tick, format!("{}: close", o.name));
        p.line(&o.name, "lift", "above pick", above_pick, None)?;
        p.pitch = 0.0;
        let (place_ticks, place_pitch) = p.grasp(&o.name, "place", &place, &above_place)?;
        p.pitch = place_pitch;
        let qb = p.solve(&o.name, "above place", &above_place)?;
        let tb = p.ticks_for(&qb, close_tick);
        p.transfer(
            &o.name,
            &format!("{}: to above place", o.name),
            qb,
            tb,
            above_place,
        )?;
        p.line(&o.name, "down to place", "place", place, Some(place_ticks))?;
        targets.push((o.name.clone(), "place", place, p.ticks, place_pitch));
        p.grip(open_tick, format!("{}: open", o.name));
        p.line(&o.name, "lift", "above place", above_place, None)?;
        p.pitch = 0.0;
    }
    let home_point = arm.tool_point_and_approach(&home_q).0;
    p.transfer("home", "home", home_q, home, home_point)?;

    let mut program = Program {
        keyframes: p.keyframes,
        ..Program::default()
    };
    program.set_meta("task", &task.name);
    program.set_meta("arm", &arm.name);
    program.set_meta("arm-hash", &program::arm_hash(arm));
    program.set_meta("generator", &format!("pioneer-arm pick-place {source}"));
    program.set_meta(
        "line-tolerance-m",
        &format!("{}", task.motion.line_tolerance_m),
    );

    let quantisation = targets
        .into_iter()
        .map(|(object, point, target, ticks, pitch_rad)| {
            let q = arm.angles_from_ticks(&[ticks[0], ticks[1], ticks[2], ticks[3], ticks[4]]);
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
    let mut pace = p.pace;
    pace.sort_by(|a, b| b.1.total_cmp(&a.1));
    let summary = Summary {
        cycle_time_s: program.duration_s(),
        keyframes: program.keyframes.len(),
        pace,
        margins,
        quantisation,
        max_line_deviation_m: p.max_line_dev,
        min_transfer_height_m: p.min_transfer,
    };
    Ok(Plan { program, summary })
}
