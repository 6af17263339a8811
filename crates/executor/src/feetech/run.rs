//! Running a program on a chain arm's Feetech bus: check, connect, stream, read back,
//! hold.
//!
//! 1. Before the first byte: the options, and the program against the description
//!    (every tick within the description's limits, every move within its speeds).
//! 2. Connect: PING every servo of the description (IDs in joint order), read its model
//!    (an STS3215, 777), its Homing_Offset (the one the description was calibrated at,
//!    when it records one), its Min/Max_Position_Limit (the program must fit them) and
//!    its present position. Nothing has moved yet.
//! 3. Goal = present, Goal_Velocity = the description's speed of each servo (the servo
//!    itself then never moves faster than the description allows, whatever it is sent),
//!    then torque on: the arm stiffens where it is.
//! 4. A safe move to the first keyframe (or `resume_from`) at a fraction of each servo's
//!    speed, streamed like the program.
//! 5. The program, streamed: every cycle the commanded state at the program time
//!    ([`program::commanded_at`], the one model of intermediate commands) goes out in one
//!    SYNC_WRITE to Goal_Position, and every servo's Present_Position is read back. A
//!    servo farther than the tolerance from every commanded position of the last
//!    `lag_s` (it lags by its own motion) twice in a row is [`Fault::Diverged`].
//! 6. The end: once every servo is within the tolerance of the last keyframe, the hold
//!    (goal = present); then, on request, the park (a safe move to the description's
//!    rest pose, a hold, torque off) or torque off where it is.
//!
//! Every fault once connected, and an interrupt, ends in the hold: each servo's present
//! position is read and written back as its goal in one SYNC_WRITE, and the goals are
//! read back to confirm it. Torque stays on: an SO-101 without torque falls under
//! gravity. A servo that does not answer cannot be held; the stop says so, and with no
//! servo answering it is a stop that could not be sent.
//!
//! A cycle that comes late (the process was paused by SIGSTOP or starved) holds the
//! program clock, as SSC does: the servos waited at their last goal, and the stream goes
//! on from the same program time, so nothing jumps.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use arm::SERVO_COUNT;
use arm::chain::{ChainArm, TurnServo};
use program::{Keyframe, Program, ProgramArm, commanded_at};
use serialport::SerialPort;

use super::bus::{Bus, BusError};
use super::registers as reg;
use crate::log::{Log, Row};
use crate::run::{Fault, Hold, Progress, RunReport};
use crate::stop::{StopFailure, StopOutcome};

/// What a run does once the program has ended and the arm is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndAction {
    /// Hold where the program ends, torque on (the default).
    Hold,
    /// Then torque off where it ends: the arm falls if it is not resting on something.
    TorqueOff,
    /// Move to the description's rest pose (`home`), hold, then torque off.
    Park,
}

/// How a Feetech run is carried out.
#[derive(Debug, Clone)]
pub struct FeetechOptions {
    /// Line speed \[baud\], one of [`reg::BAUDS`].
    pub baud: u32,
    /// Continue from this keyframe (after a safe move to it) instead of the start.
    pub resume_from: Option<usize>,
    /// Speed of the safe moves (to the first keyframe, to the rest pose), fraction of each
    /// servo's speed.
    pub safe_speed_fraction: f64,
    /// Cycles a second: one SYNC_WRITE and a read-back of every servo each \[Hz\].
    pub rate_hz: f64,
    /// A servo may stray this far from the commanded positions before it is a fault
    /// \[ticks\]: backlash (about 1°, 11 ticks) and droop under load (20–30 ticks) inside.
    pub tolerance_ticks: f64,
    /// How far behind the command a servo may be \[s\]: it moves at its own speed, a cycle
    /// or two after it is told.
    pub lag_s: f64,
    /// How long to wait for each status packet \[s\].
    pub reply_timeout_s: f64,
    /// How many times a transaction is tried before its failure is a fault.
    pub attempts: u32,
    /// How long after its time the last keyframe may take to be reached \[s\].
    pub settle_s: f64,
    /// What to do at the end.
    pub end: EndAction,
}

impl Default for FeetechOptions {
    fn default() -> FeetechOptions {
        FeetechOptions {
            baud: reg::DEFAULT_BAUD,
            resume_from: None,
            safe_speed_fraction: 0.25,
            rate_hz: 50.0,
            tolerance_ticks: 48.0,
            lag_s: 0.3,
            reply_timeout_s: 0.02,
            attempts: 3,
            settle_s: 3.0,
            end: EndAction::Hold,
        }
    }
}

impl FeetechOptions {
    /// Checks every value; the run refuses options that fail it before a byte is sent.
    ///
    /// # Errors
    /// The first value out of range, named by its meaning, with the range.
    pub fn validate(&self) -> Result<(), String> {
        if !reg::BAUDS.contains(&self.baud) {
            return Err(format!(
                "an STS3215 bus runs at one of {} baud, not {}",
                reg::BAUDS.map(|b| b.to_string()).join(", "),
                self.baud
            ));
        }
        let within = |what: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("{what} must lie in [{lo}, {hi}] {unit}, got {v:?}"))
            }
        };
        within(
            "the safe-move speed fraction",
            self.safe_speed_fraction,
            1e-3,
            1.0,
            "",
        )?;
        within("the streaming rate", self.rate_hz, 1.0, 500.0, "Hz")?;
        within(
            "the position tolerance",
            self.tolerance_ticks,
            1.0,
            1024.0,
            "ticks",
        )?;
        within("the lag allowed", self.lag_s, 0.0, 5.0, "s")?;
        within("the reply timeout", self.reply_timeout_s, 1e-3, 1.0, "s")?;
        within("the settling time", self.settle_s, 0.0, 60.0, "s")?;
        if !(1..=10).contains(&self.attempts) {
            return Err(format!(
                "the attempts per transaction must lie in [1, 10], got {}",
                self.attempts
            ));
        }
        Ok(())
    }

    /// A cycle this late holds the program clock \[s\]: three cycles, at least 60 ms (a
    /// read-back of six servos and the scheduler's jitter stay inside it).
    fn hold_after_s(&self) -> f64 {
        (3.0 / self.rate_hz).max(0.06)
    }
}

/// The six servos of the description in column order (five joints, the gripper).
fn servos(arm: &ChainArm) -> Result<[&TurnServo; SERVO_COUNT], Fault> {
    let g = arm.gripper.as_ref().ok_or_else(|| {
        Fault::InvalidProgram(
            "the description has no gripper servo: a program has six servos".to_string(),
        )
    })?;
    let mut out = [&g.servo; SERVO_COUNT];
    for (slot, j) in out.iter_mut().zip(&arm.joints) {
        *slot = &j.servo;
    }
    Ok(out)
}

/// The commanded state at program time `t` \[s\]: each servo's [`commanded_at`] on the
/// move `t` falls in (the first keyframe before it, the last after it).
fn commanded(program: &Program<u16>, t: f64) -> [u16; SERVO_COUNT] {
    let k = &program.keyframes;
    match k.len() {
        0 => [0; SERVO_COUNT],
        _ if t <= k[0].time_s => k[0].ticks,
        n if t >= k[n - 1].time_s => k[n - 1].ticks,
        _ => {
            let i = k.partition_point(|f| f.time_s <= t);
            let (a, b) = (&k[i - 1], &k[i]);
            commanded_at(&a.ticks, &b.ticks, (t - a.time_s) / (b.time_s - a.time_s))
        }
    }
}

/// A move of two keyframes from `from` to `to` at `fraction` of each servo's speed (at
/// least 0.1 s), labelled `label`.
fn safe_move(
    servos: &[&TurnServo; SERVO_COUNT],
    from: [u16; SERVO_COUNT],
    to: [u16; SERVO_COUNT],
    fraction: f64,
    label: &str,
) -> Program<u16> {
    let seconds = (0..SERVO_COUNT)
        .map(|j| f64::from(from[j].abs_diff(to[j])) / (servos[j].max_speed_ticks_per_s * fraction))
        .fold(0.1, f64::max);
    // Whole milliseconds, rounded up, as a program's times are.
    let t = (seconds * 1000.0).ceil() / 1000.0;
    Program {
        keyframes: vec![
            Keyframe {
                time_s: 0.0,
                ticks: from,
                label: "start".to_string(),
            },
            Keyframe {
                time_s: t,
                ticks: to,
                label: label.to_string(),
            },
        ],
        ..Program::default()
    }
}

/// Whether the servos at `present` have reached keyframe `i` at program time `t`: its
/// time has come, and every servo is within `tol` of the span from it to the next
/// keyframe (a servo passes a keyframe without stopping when the next move takes it on).
fn reached(
    program: &Program<u16>,
    i: usize,
    present: &[u16; SERVO_COUNT],
    t: f64,
    tol: f64,
) -> bool {
    let k = &program.keyframes;
    if t < k[i].time_s {
        return false;
    }
    let next = k.get(i + 1).unwrap_or(&k[i]);
    (0..SERVO_COUNT).all(|j| {
        let (a, b) = (f64::from(k[i].ticks[j]), f64::from(next.ticks[j]));
        let p = f64::from(present[j]);
        a.min(b) - tol <= p && p <= a.max(b) + tol
    })
}

/// The lowest and highest commanded tick of servo `j` over program times `[t − lag, t]`.
fn window(program: &Program<u16>, j: usize, t: f64, lag: f64) -> (f64, f64) {
    let k = &program.keyframes;
    let mut lo = f64::from(commanded(program, t)[j]);
    let mut hi = lo;
    let mut take = |v: f64| {
        lo = lo.min(v);
        hi = hi.max(v);
    };
    take(f64::from(commanded(program, t - lag)[j]));
    // Every keyframe inside the window (the moves are linear between them).
    for f in k.iter().filter(|f| f.time_s > t - lag && f.time_s < t) {
        take(f64::from(f.ticks[j]));
    }
    (lo, hi)
}

/// How far servo `j`, reading `present` at program time `t` \[s\], strays from the
/// positions it was commanded over the last `lag_s` \[ticks\]: 0 within them, positive
/// above the highest, negative below the lowest. The run stops when this exceeds the
/// tolerance twice running; the `run` chart of a Feetech run plots it.
pub fn straying_ticks(program: &Program<u16>, j: usize, t: f64, lag_s: f64, present: u16) -> f64 {
    let (lo, hi) = window(program, j, t, lag_s);
    let p = f64::from(present);
    if p > hi {
        p - hi
    } else if p < lo {
        p - lo
    } else {
        0.0
    }
}

/// The run in progress.
struct Runner<'p, 'a> {
    bus: Bus<'p>,
    servos: [&'a TurnServo; SERVO_COUNT],
    ids: [u8; SERVO_COUNT],
    names: [String; SERVO_COUNT],
    opts: &'a FeetechOptions,
    log: Log,
    stop: &'a AtomicBool,
    start: Instant,
    /// The last present positions read, per servo.
    present: [Option<u16>; SERVO_COUNT],
    /// The holds of the program clock.
    holds: Vec<Hold>,
    /// Keyframes reached (index, due, when).
    reached: Vec<(usize, f64, f64)>,
}

impl Runner<'_, '_> {
    fn wall(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn on(&self, j: usize, error: BusError) -> Fault {
        Fault::Bus {
            servo: format!("{} (ID {})", self.names[j], self.ids[j]),
            error,
        }
    }

    fn interrupted(&self) -> Result<(), Fault> {
        if self.stop.load(Ordering::SeqCst) {
            Err(Fault::Interrupted)
        } else {
            Ok(())
        }
    }

    /// Reads every servo's present position.
    fn read_presents(&mut self) -> Result<[u16; SERVO_COUNT], Fault> {
        let mut out = [0u16; SERVO_COUNT];
        for (j, slot) in out.iter_mut().enumerate() {
            let p = self
                .bus
                .read_u16(self.ids[j], reg::PRESENT_POSITION, "Present_Position")
                .map_err(|e| self.on(j, e))?;
            self.present[j] = Some(p);
            *slot = p;
        }
        Ok(out)
    }

    /// PING, model, limits and present position of every servo; the program checked
    /// against the limits.
    fn connect(&mut self, program: &Program<u16>) -> Result<[u16; SERVO_COUNT], Fault> {
        for j in 0..SERVO_COUNT {
            self.interrupted()?;
            let id = self.ids[j];
            self.bus.ping(id).map_err(|e| self.on(j, e))?;
            let model = self
                .bus
                .read_u16(id, reg::MODEL, "Model")
                .map_err(|e| self.on(j, e))?;
            if model != reg::STS3215_MODEL {
                return Err(Fault::WrongServo(format!(
                    "the servo at ID {id} ({}) is model {model}, not an STS3215 ({})",
                    self.names[j],
                    reg::STS3215_MODEL
                )));
            }
            let offset = reg::homing_offset_from_raw(
                self.bus
                    .read_u16(id, reg::HOMING_OFFSET, "Homing_Offset")
                    .map_err(|e| self.on(j, e))?,
            );
            if let Some(h) = self.servos[j].homing_offset
                && h != offset
            {
                let d = i32::from(offset) - i32::from(h);
                return Err(Fault::WrongServo(format!(
                    "{} (ID {id}) has been re-homed: its Homing_Offset is {offset}, the \
                     description was calibrated at {h}, so every tick is {d} ticks ({:.1}°) \
                     from where the description puts it; calibrate again (calibrate --port \
                     … --protocol feetech) and re-plan",
                    self.names[j],
                    f64::from(d) * 360.0 / f64::from(self.servos[j].ticks_per_turn)
                )));
            }
            let min = self
                .bus
                .read_u16(id, reg::MIN_POSITION_LIMIT, "Min_Position_Limit")
                .map_err(|e| self.on(j, e))?;
            let max = self
                .bus
                .read_u16(id, reg::MAX_POSITION_LIMIT, "Max_Position_Limit")
                .map_err(|e| self.on(j, e))?;
            for (i, k) in program.keyframes.iter().enumerate() {
                let t = k.ticks[j];
                if t < min || t > max {
                    return Err(Fault::OutsideServoLimits {
                        keyframe: i,
                        label: k.label.clone(),
                        servo: self.names[j].clone(),
                        tick: t,
                        min,
                        max,
                    });
                }
            }
        }
        let here = self.read_presents()?;
        let wall = self.wall();
        self.log.push(
            Row::new(wall, f64::NAN, "connect", None, "every servo answered").reported(Some(here)),
        );
        Ok(here)
    }

    /// Goal = present, the speed limits, torque on.
    fn stiffen(&mut self, here: [u16; SERVO_COUNT]) -> Result<(), Fault> {
        let bus_fault = |e: BusError| Fault::Bus {
            servo: "every servo".to_string(),
            error: e,
        };
        self.bus
            .sync_write_u16(&self.ids, reg::GOAL_POSITION, &here, "Goal_Position")
            .map_err(bus_fault)?;
        let speeds: Vec<u16> = self
            .servos
            .iter()
            // At most the register's 15 bits; the description's speeds are far below.
            .map(|s| s.max_speed_ticks_per_s.round().clamp(1.0, 32_767.0) as u16)
            .collect();
        self.bus
            .sync_write_u16(&self.ids, reg::GOAL_VELOCITY, &speeds, "Goal_Velocity")
            .map_err(bus_fault)?;
        self.bus
            .sync_write_u8(&self.ids, reg::TORQUE_ENABLE, 1, "Torque_Enable")
            .map_err(bus_fault)?;
        let wall = self.wall();
        self.log.push(
            Row::new(
                wall,
                f64::NAN,
                "torque on",
                None,
                "goal = present, Goal_Velocity = the description's speeds",
            )
            .commanded(Some(here.map(f64::from)))
            .reported(Some(here)),
        );
        Ok(())
    }

    /// Streams `program` from keyframe `first` to its end, reading back every cycle;
    /// `record` says whether its keyframes are the run's (not a safe move's).
    fn follow(
        &mut self,
        program: &Program<u16>,
        first: usize,
        record: bool,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), Fault> {
        let k = &program.keyframes;
        let end = program.duration_s();
        let tol = self.opts.tolerance_ticks;
        let period = Duration::from_secs_f64(1.0 / self.opts.rate_hz);
        let hold_after = self.opts.hold_after_s();
        let mut t = k[first].time_s;
        let mut next_key = first;
        let mut last_turn = Instant::now();
        let mut strikes = 0u32;
        let mut previous: Option<[u16; SERVO_COUNT]> = None;
        loop {
            self.interrupted()?;
            let now = Instant::now();
            let dt = now.duration_since(last_turn).as_secs_f64();
            last_turn = now;
            if dt > hold_after {
                // Held up: the servos waited at the last goal; go on from there.
                let hold = Hold {
                    wall_s: self.wall(),
                    program_s: t,
                    keyframe: next_key,
                    held_s: dt,
                };
                self.log.push(Row::new(
                    hold.wall_s,
                    hold.program_s,
                    "hold",
                    Some(hold.keyframe),
                    hold.to_string(),
                ));
                if record {
                    self.holds.push(hold);
                }
            } else {
                t += dt;
            }
            let goal = commanded(program, t);
            self.bus
                .sync_write_u16(&self.ids, reg::GOAL_POSITION, &goal, "Goal_Position")
                .map_err(|e| Fault::Bus {
                    servo: "every servo".to_string(),
                    error: e,
                })?;
            let present = self.read_presents()?;
            let wall = self.wall();
            // A safe move's rows are on its own clock, not the program's.
            let status = if record { "status" } else { "safe move status" };
            self.log.push(
                Row::new(wall, t, status, None, String::new())
                    .commanded(Some(program.ticks_at(t)))
                    .reported(Some(present)),
            );
            while next_key < k.len() && reached(program, next_key, &present, t, tol) {
                // The last keyframe once every servo has stopped (a tick of noise aside).
                let settled = next_key + 1 < k.len()
                    || previous
                        .is_some_and(|p| (0..SERVO_COUNT).all(|j| p[j].abs_diff(present[j]) <= 1));
                if !settled {
                    break;
                }
                if record {
                    self.reached.push((next_key, k[next_key].time_s, t));
                    progress(Progress {
                        reached: next_key + 1,
                        total: k.len(),
                        program_s: t,
                        duration_s: end,
                    });
                }
                let wall = self.wall();
                // A safe move's ends are not the program's keyframes.
                let event = if record { "reached" } else { "arrived" };
                self.log.push(
                    Row::new(wall, t, event, Some(next_key), k[next_key].label.clone())
                        .commanded(Some(k[next_key].ticks.map(f64::from)))
                        .reported(Some(present)),
                );
                next_key += 1;
            }
            if next_key >= k.len() {
                return Ok(());
            }
            // The servo follows within the tolerance of what it was told lately.
            let off = (0..SERVO_COUNT)
                .find(|&j| straying_ticks(program, j, t, self.opts.lag_s, present[j]).abs() > tol);
            match off {
                Some(j) => {
                    strikes += 1;
                    if strikes >= 2 {
                        return Err(Fault::Diverged {
                            servo: self.names[j].clone(),
                            reported: present[j],
                            expected: f64::from(goal[j]),
                            tolerance: tol,
                        });
                    }
                }
                None => strikes = 0,
            }
            if t > end + self.opts.settle_s {
                let last = k[k.len() - 1].ticks;
                let j = (0..SERVO_COUNT)
                    .max_by_key(|&j| present[j].abs_diff(last[j]))
                    .unwrap_or(0);
                return Err(if f64::from(present[j].abs_diff(last[j])) > tol {
                    Fault::Diverged {
                        servo: self.names[j].clone(),
                        reported: present[j],
                        expected: f64::from(last[j]),
                        tolerance: tol,
                    }
                } else {
                    Fault::NotReached {
                        keyframe: next_key,
                        label: k[next_key].label.clone(),
                        settle_s: self.opts.settle_s,
                    }
                });
            }
            previous = Some(present);
            // The rest of the cycle.
            let spent = now.elapsed();
            if let Some(rest) = period.checked_sub(spent) {
                std::thread::sleep(rest);
            }
        }
    }

    /// The hold: every servo's present position read and written back as its goal, the
    /// goals read back. A servo that does not answer is not held (it keeps its last
    /// goal); with none answering the stop could not be sent.
    fn hold(&mut self) -> StopOutcome {
        let mut out = StopOutcome::default();
        let before = self.bus.bytes_sent;
        let mut ids = Vec::new();
        let mut goals = Vec::new();
        let mut silent = Vec::new();
        for j in 0..SERVO_COUNT {
            match self
                .bus
                .read_u16(self.ids[j], reg::PRESENT_POSITION, "Present_Position")
            {
                Ok(p) => {
                    self.present[j] = Some(p);
                    ids.push(self.ids[j]);
                    goals.push(p);
                }
                // An error byte still carries the position only in words: not held.
                Err(e) => silent.push(format!("{} (ID {}): {e}", self.names[j], self.ids[j])),
            }
        }
        if ids.is_empty() {
            out.failed = Some(StopFailure {
                name: "the hold (goal = present)".to_string(),
                accepted: 0,
                len: 0,
                reason: format!(
                    "no servo sent its present position, the bus is lost ({})",
                    silent.join("; ")
                ),
            });
            out.bytes = self.bus.bytes_sent - before;
            return out;
        }
        out.sent.push(format!(
            "read present positions ({} of {SERVO_COUNT} servos)",
            ids.len()
        ));
        if let Err(e) = self
            .bus
            .sync_write_u16(&ids, reg::GOAL_POSITION, &goals, "Goal_Position")
        {
            out.failed = Some(StopFailure {
                name: "SYNC_WRITE goal = present".to_string(),
                accepted: 0,
                len: 0,
                reason: e.to_string(),
            });
            out.bytes = self.bus.bytes_sent - before;
            return out;
        }
        out.sent.push("SYNC_WRITE goal = present".to_string());
        // Confirmed only by reading the goals back.
        let mut confirmed = 0;
        for (&id, &g) in ids.iter().zip(&goals) {
            let j = self.ids.iter().position(|&x| x == id).unwrap_or(0);
            match self.bus.read_u16(id, reg::GOAL_POSITION, "Goal_Position") {
                Ok(v) if v == g => confirmed += 1,
                Ok(v) => silent.push(format!(
                    "{} (ID {id}): its goal reads {v}, not {g}",
                    self.names[j]
                )),
                Err(e) => silent.push(format!("{} (ID {id}): {e}", self.names[j])),
            }
        }
        out.sent.push(format!(
            "goals read back ({confirmed} of {SERVO_COUNT} servos hold their present position)"
        ));
        if !silent.is_empty() {
            out.failed = Some(StopFailure {
                name: "the hold of every servo".to_string(),
                accepted: 0,
                len: 0,
                reason: format!("not held: {}", silent.join("; ")),
            });
        }
        out.bytes = self.bus.bytes_sent - before;
        out
    }

    /// Torque off on every servo, each confirmed by its status packet.
    fn torque_off(&mut self) -> Result<(), Fault> {
        for j in 0..SERVO_COUNT {
            self.bus
                .write(self.ids[j], reg::TORQUE_ENABLE, &[0], "Torque_Enable")
                .map_err(|e| self.on(j, e))?;
        }
        let wall = self.wall();
        self.log
            .push(Row::new(wall, f64::NAN, "torque off", None, "every servo"));
        Ok(())
    }
}

/// Streams `program` to the Feetech bus on `port` (see the module docs for the stages,
/// the checks and the stops).
///
/// The report's `stop` is what the hold after a fault or an interrupt did (`None` when
/// the run completed or was refused before a byte was sent); its `holds` are the
/// program clock's, its `retries` the transactions that needed more than one attempt.
pub fn run_feetech(
    port: &mut dyn SerialPort,
    program: &Program<u16>,
    arm: &ChainArm,
    opts: &FeetechOptions,
    log: Log,
    stop: &Arc<AtomicBool>,
    progress: &mut dyn FnMut(Progress),
) -> RunReport {
    let refused = |log: Log, fault: Fault| -> RunReport {
        let mut log = log;
        log.push(Row::new(0.0, f64::NAN, "fault", None, fault.to_string()));
        log.push(Row::new(
            0.0,
            f64::NAN,
            "stop",
            None,
            "nothing sent: refused before the first byte",
        ));
        RunReport {
            retries: 0,
            log,
            reached: Vec::new(),
            fault: Some(fault),
            last_reached: None,
            bytes_sent: 0,
            stop: None,
            holds: Vec::new(),
            slowed_by: 1.0,
        }
    };
    if let Err(e) = opts.validate() {
        return refused(log, Fault::InvalidOptions(e));
    }
    let faults = program.validate(arm);
    if let Some(f) = faults.first() {
        return refused(
            log,
            Fault::InvalidProgram(format!("{f} ({} fault(s))", faults.len())),
        );
    }
    let servos = match servos(arm) {
        Ok(s) => s,
        Err(f) => return refused(log, f),
    };
    let columns = arm.servo_columns();
    let k = &program.keyframes;
    let first = opts.resume_from.unwrap_or(0).min(k.len().saturating_sub(1));
    let bus = match Bus::new(
        port,
        Duration::from_secs_f64(opts.reply_timeout_s),
        opts.attempts,
    ) {
        Ok(b) => b,
        Err(e) => {
            return refused(
                log,
                Fault::Bus {
                    servo: "the port".to_string(),
                    error: e,
                },
            );
        }
    };
    let mut r = Runner {
        bus,
        servos,
        ids: std::array::from_fn(|j| columns[j].number),
        names: std::array::from_fn(|j| columns[j].name.clone()),
        opts,
        log,
        stop,
        start: Instant::now(),
        present: [None; SERVO_COUNT],
        holds: Vec::new(),
        reached: Vec::new(),
    };
    let result = (|| -> Result<(), Fault> {
        let here = r.connect(program)?;
        r.interrupted()?;
        r.stiffen(here)?;
        // The safe move to the first keyframe.
        let to_first = safe_move(
            &r.servos,
            here,
            k[first].ticks,
            opts.safe_speed_fraction,
            "safe move",
        );
        r.follow(&to_first, 0, false, &mut |_| {})?;
        let wall = r.wall();
        r.log.push(
            Row::new(
                wall,
                k[first].time_s,
                "safe move",
                Some(first),
                k[first].label.clone(),
            )
            .commanded(Some(k[first].ticks.map(f64::from))),
        );
        r.follow(program, first, true, progress)?;
        Ok(())
    })();
    let mut stopped = None;
    let fault = result.err();
    match &fault {
        Some(f) => {
            let wall = r.wall();
            r.log.push(Row::new(
                wall,
                f64::NAN,
                "fault",
                r.reached.last().map(|x| x.0),
                f.to_string(),
            ));
            let outcome = r.hold();
            let wall = r.wall();
            r.log.push(
                Row::new(wall, f64::NAN, "stop", None, outcome.to_string())
                    .reported(present_or_none(&r.present)),
            );
            stopped = Some(outcome);
        }
        None => {
            let outcome = r.hold();
            let wall = r.wall();
            r.log.push(
                Row::new(
                    wall,
                    program.duration_s(),
                    "hold",
                    None,
                    outcome.to_string(),
                )
                .reported(present_or_none(&r.present)),
            );
            let end = end_of_run(&mut r, opts.end);
            let wall = r.wall();
            match end {
                Ok(()) => r.log.push(
                    Row::new(
                        wall,
                        program.duration_s(),
                        "done",
                        k.len().checked_sub(1),
                        "program complete",
                    )
                    .reported(present_or_none(&r.present)),
                ),
                Err(f) => {
                    r.log
                        .push(Row::new(wall, f64::NAN, "fault", None, f.to_string()));
                    let outcome = r.hold();
                    let wall = r.wall();
                    r.log
                        .push(Row::new(wall, f64::NAN, "stop", None, outcome.to_string()));
                    stopped = Some(outcome);
                    return report(r, Some(f), stopped);
                }
            }
        }
    }
    report(r, fault, stopped)
}

/// What the run does once the program is done and held.
fn end_of_run(r: &mut Runner, end: EndAction) -> Result<(), Fault> {
    match end {
        EndAction::Hold => Ok(()),
        EndAction::TorqueOff => r.torque_off(),
        EndAction::Park => {
            let here = r.read_presents()?;
            let home: [u16; SERVO_COUNT] = std::array::from_fn(|j| r.servos[j].home);
            let park = safe_move(
                &r.servos,
                here,
                home,
                r.opts.safe_speed_fraction,
                "rest pose",
            );
            r.follow(&park, 0, false, &mut |_| {})?;
            let outcome = r.hold();
            if !outcome.complete() {
                return Err(Fault::NotHeld(outcome.to_string()));
            }
            r.torque_off()
        }
    }
}

fn present_or_none(p: &[Option<u16>; SERVO_COUNT]) -> Option<[u16; SERVO_COUNT]> {
    p.iter()
        .all(Option::is_some)
        .then(|| p.map(|x| x.unwrap_or(0)))
}

fn report(r: Runner, fault: Option<Fault>, stop: Option<StopOutcome>) -> RunReport {
    RunReport {
        retries: r.bus.retries,
        last_reached: r.reached.last().map(|x| x.0),
        bytes_sent: r.bus.bytes_sent,
        log: r.log,
        reached: r.reached,
        fault,
        stop,
        holds: r.holds,
        slowed_by: 1.0,
    }
}
