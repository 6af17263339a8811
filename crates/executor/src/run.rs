//! Running a program on the arm: connect, check, stream, watch, stop.

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use arm::{Arm, SERVO_COUNT, Servo};
use program::Program;

use crate::arcos::{ALL_JOINTS, ArmInfo, ArmStatus, Command, Decoder, Reply, StatusLayout};
use crate::log::{Log, Row};
use crate::schedule::{self, Schedule};
use crate::ssc;
use crate::stop::{self, StopOutcome};

/// The longest wait after ARM_POWER 1 that makes sense \[s\]: the arm settles in about 2 s.
pub const MAX_POWER_UP_WAIT_S: f64 = 60.0;

/// The longest wait the runner ever sets up \[s\] (about 31 years): a bound that keeps
/// every deadline representable; the options are validated far below it.
const MAX_WAIT_S: f64 = 1e9;

/// `seconds` as a duration, for every input: NaN and negatives are zero, anything beyond
/// [`MAX_WAIT_S`] is that.
fn duration_s(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds.clamp(0.0, MAX_WAIT_S)).unwrap_or(Duration::ZERO)
}

/// Which controller is on the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// The robot's arm servers (arm on a Pioneer 3-AT).
    Arcos,
    /// The standalone arm's SSC controller.
    Ssc,
}

/// How a run is carried out.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Line speed \[baud\] (for the schedule's timing).
    pub baud: u32,
    /// ARMpac status byte layout.
    pub layout: StatusLayout,
    /// Wait after ARM_POWER 1 (the arm shakes on power-up) \[s\].
    pub power_up_wait_s: f64,
    /// Continue from this keyframe (after a safe move to it) instead of the start.
    pub resume_from: Option<usize>,
    /// Speed of the safe move to the first (or resume) keyframe, fraction of each servo's
    /// maximum.
    pub safe_speed_fraction: f64,
    /// No status for this long is a lost link \[s\].
    pub status_timeout_s: f64,
    /// A reported position may stray this far from the program before the run stops \[ticks\].
    pub position_tolerance_ticks: f64,
    /// The controller must echo a sync within this time \[s\].
    pub max_reply_latency_s: f64,
    /// Park (home and power off) at the end.
    pub park_at_end: bool,
    /// SSC streaming rate \[Hz\]; infinite (the default) streams as fast as the line carries
    /// six servos.
    pub ssc_rate_hz: f64,
}

impl RunOptions {
    /// Checks every value against what the controllers and the servo timings make
    /// sensible; the run refuses options that fail it before a byte is sent.
    ///
    /// # Errors
    /// The first value out of range, named by its field's meaning, with the range.
    pub fn validate(&self) -> Result<(), String> {
        let within = |what: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("{what} must lie in [{lo}, {hi}] {unit}, got {v:?}"))
            }
        };
        if !crate::link::BAUD_RANGE.contains(&self.baud) {
            return Err(format!(
                "the line speed must lie in [{}, {}] baud, got {}",
                crate::link::BAUD_RANGE.start(),
                crate::link::BAUD_RANGE.end(),
                self.baud
            ));
        }
        within(
            "the power-up wait",
            self.power_up_wait_s,
            0.0,
            MAX_POWER_UP_WAIT_S,
            "s",
        )?;
        within(
            "the safe-move speed fraction",
            self.safe_speed_fraction,
            1e-3,
            1.0,
            "",
        )?;
        within("the status timeout", self.status_timeout_s, 0.01, 60.0, "s")?;
        within(
            "the position tolerance",
            self.position_tolerance_ticks,
            0.0,
            255.0,
            "ticks",
        )?;
        within(
            "the reply latency limit",
            self.max_reply_latency_s,
            1e-3,
            60.0,
            "s",
        )?;
        if self.ssc_rate_hz.is_nan() || self.ssc_rate_hz < 1e-3 {
            return Err(format!(
                "the SSC streaming rate must be at least 0.001 Hz (or infinite), got {:?}",
                self.ssc_rate_hz
            ));
        }
        Ok(())
    }
}

impl Default for RunOptions {
    fn default() -> RunOptions {
        RunOptions {
            baud: crate::link::DEFAULT_BAUD,
            layout: StatusLayout::Aria,
            power_up_wait_s: 2.0,
            resume_from: None,
            safe_speed_fraction: 0.25,
            status_timeout_s: 0.5,
            position_tolerance_ticks: 4.0,
            max_reply_latency_s: 0.25,
            park_at_end: true,
            ssc_rate_hz: f64::INFINITY,
        }
    }
}

/// Progress of a run, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Keyframes reached so far.
    pub reached: usize,
    /// Keyframes in the program.
    pub total: usize,
    /// Program time \[s\].
    pub program_s: f64,
    /// Program duration \[s\].
    pub duration_s: f64,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Fault {
    /// The controller did not answer the connection.
    #[error("the controller did not answer the sync ({0})")]
    NoSync(String),
    /// The controller answers, but too late to watch the arm.
    #[error("the controller answers {latency_ms:.0} ms late (at most {limit_ms:.0} ms)")]
    SlowReplies {
        /// The measured echo time \[ms\].
        latency_ms: f64,
        /// The limit \[ms\].
        limit_ms: f64,
    },
    /// The program does not fit the arm's own limits (ARMINFO).
    #[error(
        "keyframe {keyframe} ({label}): {servo} tick {tick} is outside the arm's own limits [{min}, {max}] (ARMINFO)"
    )]
    OutsideArmInfo {
        /// The keyframe.
        keyframe: usize,
        /// Its label.
        label: String,
        /// The servo.
        servo: &'static str,
        /// The tick.
        tick: u8,
        /// The arm's min.
        min: u8,
        /// The arm's max.
        max: u8,
    },
    /// The program is not valid for the arm description (nothing was sent).
    #[error("the program is invalid for this arm: {0}")]
    InvalidProgram(String),
    /// A run option is out of range (nothing was sent).
    #[error("invalid run options: {0}")]
    InvalidOptions(String),
    /// The line is too slow for the program even slowed (nothing was sent).
    #[error("{0}")]
    LineTooSlow(Box<schedule::TooSlowALine>),
    /// No ARMINFO came back.
    #[error("the arm sent no ARMINFO")]
    NoArmInfo,
    /// No status for too long.
    #[error("no arm status for {0:.2} s: link lost")]
    StatusTimeout(f64),
    /// Reading or writing the port failed.
    #[error("the serial link failed: {0}")]
    Link(String),
    /// The arm is not where the program puts it.
    #[error(
        "{servo} is at {reported}, but the program has it at {expected:.1} (tolerance {tolerance:.1} ticks)"
    )]
    Diverged {
        /// The servo.
        servo: String,
        /// Reported position \[ticks\].
        reported: u16,
        /// Expected position \[ticks\].
        expected: f64,
        /// The allowed difference \[ticks\].
        tolerance: f64,
    },
    /// The arm is within the tolerance of the program's end, but a keyframe was never
    /// seen reached (a joint still reported moving, or a keyframe passed unseen).
    #[error(
        "keyframe {keyframe} ({label}) was never seen reached, {settle_s} s after the program's end"
    )]
    NotReached {
        /// The keyframe.
        keyframe: usize,
        /// Its label.
        label: String,
        /// How long after the end the run waited \[s\].
        settle_s: f64,
    },
    /// The runner itself did not run for longer than the status timeout (the process was
    /// paused, by SIGSTOP or Ctrl-Z, or starved of the processor): the schedule slipped
    /// and the arm went unwatched. Catching up would send the late moves at once, so the
    /// run stops instead.
    #[error(
        "the run was held up for {gap_s:.2} s (paused or starved of the processor; at most {limit_s:.2} s, the status timeout): the schedule slipped, so the run stopped rather than catch up"
    )]
    HeldUp {
        /// How long the runner did not run \[s\].
        gap_s: f64,
        /// The longest gap allowed \[s\].
        limit_s: f64,
    },
    /// The user interrupted the run (Ctrl-C, SIGTERM or SIGHUP raise the stop flag).
    #[error("interrupted")]
    Interrupted,
    /// A bus servo did not answer, answered garbled, reported an error, or the port failed
    /// (Feetech).
    #[error("{servo}: {error}")]
    Bus {
        /// The servo (its joint's name).
        servo: String,
        /// What went wrong.
        error: crate::feetech::bus::BusError,
    },
    /// The hold at the rest pose did not take, so torque was left on (Feetech).
    #[error("at the rest pose the hold did not take ({0}): torque left on")]
    NotHeld(String),
    /// A bus servo is not the servo the description names (Feetech).
    #[error("{0}")]
    WrongServo(String),
    /// The program goes beyond a bus servo's own position limits (Feetech, nothing moved).
    #[error(
        "keyframe {keyframe} ({label}): {servo} tick {tick} is outside the servo's own limits [{min}, {max}] (its Min/Max_Position_Limit registers)"
    )]
    OutsideServoLimits {
        /// The keyframe.
        keyframe: usize,
        /// Its label.
        label: String,
        /// The servo.
        servo: String,
        /// The tick.
        tick: u16,
        /// The servo's min.
        min: u16,
        /// The servo's max.
        max: u16,
    },
}

/// A hold of an SSC run's program clock: the stream was held up (the process paused or
/// starved) and, rather than send the late positions at once, the program resumed where
/// it was, so every servo kept the program's speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold {
    /// When the stream went on \[s since the run started\].
    pub wall_s: f64,
    /// The program time it went on from \[s\].
    pub program_s: f64,
    /// The keyframe the next position moves toward.
    pub keyframe: usize,
    /// How long the program clock was held \[s\].
    pub held_s: f64,
}

impl std::fmt::Display for Hold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the stream was held up {:.3} s at program time {:.3} s (toward keyframe {}): the program clock was held, so every servo kept its speed",
            self.held_s, self.program_s, self.keyframe
        )
    }
}

/// An SSC position may go this late before the program clock is held \[s\]: beyond the
/// sleep's own jitter, below one six-servo update at the fastest line (1.6 ms at 115 200
/// baud would be too fine for a sleeping thread; 10 ms at 100 ticks/s is one tick).
pub const SSC_HOLD_AFTER_S: f64 = 0.010;

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// Bus transactions that needed more than one attempt (Feetech; 0 otherwise).
    pub retries: usize,
    /// The log (also written to a file if one was given).
    pub log: Log,
    /// Keyframes reached (index, program time it was due \[s\], when it was reached \[s\]).
    pub reached: Vec<(usize, f64, f64)>,
    /// Why it stopped early, if it did.
    pub fault: Option<Fault>,
    /// The last keyframe reached (to resume after).
    pub last_reached: Option<usize>,
    /// Bytes written (accepted by the port).
    pub bytes_sent: usize,
    /// What the stop after a fault wrote; `None` when the run completed or was refused
    /// before a byte was sent.
    pub stop: Option<StopOutcome>,
    /// The holds of an SSC run's program clock, in order (none over ARCOS, which stops
    /// with [`Fault::HeldUp`] instead).
    pub holds: Vec<Hold>,
    /// The factor an ARCOS run slowed the program by to fit the line and the servos
    /// ([`schedule::arcos_fitted`]); the keyframe times reached are the slowed program's.
    pub slowed_by: f64,
}

impl RunReport {
    /// The largest |reached − due| over the keyframes reached \[s\].
    pub fn max_timing_error_s(&self) -> f64 {
        self.reached
            .iter()
            .map(|(_, due, at)| (at - due).abs())
            .fold(0.0, f64::max)
    }

    /// The total time the program clock was held \[s\].
    pub fn held_s(&self) -> f64 {
        self.holds.iter().map(|h| h.held_s).sum()
    }

    /// The holds in one sentence, `None` when there were none.
    pub fn holds_summary(&self) -> Option<String> {
        let longest = self.holds.iter().map(|h| h.held_s).fold(0.0, f64::max);
        (!self.holds.is_empty()).then(|| {
            format!(
                "the stream was held up {} time(s), {:.3} s in all (longest {:.3} s): the program clock was held each time, so no servo was sent farther than the program moves it",
                self.holds.len(),
                self.held_s(),
                longest
            )
        })
    }

    /// The run as JSON (`run --json`, beside the program, the log and the protocol):
    /// every keyframe reached with when it was due and when it was reached \[s\] (program
    /// time, the holds not counted), the largest timing error, the bytes sent, the fault
    /// and the stop in words (`null` after a run that completed), the last keyframe
    /// reached, and the holds of an SSC run's program clock.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "slowed_by": self.slowed_by,
            "retries": self.retries,
            "holds": self.holds.iter().map(|h| serde_json::json!({"wall_s": h.wall_s, "program_s": h.program_s, "keyframe": h.keyframe, "held_s": h.held_s})).collect::<Vec<_>>(),
            "held_s": self.held_s(),
            "reached": self.reached.iter().map(|(i, due, at)| serde_json::json!({"keyframe": i, "due_s": due, "at_s": at})).collect::<Vec<_>>(),
            "max_timing_error_s": self.max_timing_error_s(),
            "bytes_sent": self.bytes_sent,
            "fault": self.fault.as_ref().map(ToString::to_string),
            "stop": self.stop.as_ref().map(ToString::to_string),
            "last_reached": self.last_reached,
        })
    }
}

/// A port: anything that reads and writes bytes with a short timeout.
pub trait Port: Read + Write {}
impl<T: Read + Write + ?Sized> Port for T {}

struct Session<'a> {
    port: &'a mut dyn Port,
    decoder: Decoder,
    layout: StatusLayout,
    start: Instant,
    last_write: Instant,
    last_status: Option<(Instant, ArmStatus)>,
    bytes_sent: usize,
    /// Raised by Ctrl-C, SIGTERM or SIGHUP: every wait ends with [`Fault::Interrupted`].
    stop: Option<&'a AtomicBool>,
    /// When the runner last ran its loop, and the longest gap allowed \[s\].
    awake_at: Instant,
    held_up_limit_s: f64,
}

impl Session<'_> {
    /// Called at every turn of every loop: a gap since the last turn longer than the limit
    /// (the process was stopped or starved) is [`Fault::HeldUp`], found before anything
    /// late is sent.
    fn awake(&mut self) -> Result<(), Fault> {
        let now = Instant::now();
        let gap_s = now.duration_since(self.awake_at).as_secs_f64();
        self.awake_at = now;
        if gap_s > self.held_up_limit_s {
            return Err(Fault::HeldUp {
                gap_s,
                limit_s: self.held_up_limit_s,
            });
        }
        Ok(())
    }

    fn send(&mut self, bytes: &[u8]) -> Result<(), Fault> {
        let (n, result) = crate::link::write_counted(&mut *self.port, bytes);
        self.bytes_sent += n;
        result.map_err(|e| Fault::Link(e.to_string()))?;
        self.last_write = Instant::now();
        // A write waits for the line to drain (seconds at a low baud): time the runner
        // spent sending, not time it was held up. A pause inside it still shows as the
        // next burst's lateness.
        self.awake_at = self.last_write;
        Ok(())
    }

    fn command(&mut self, c: Command) -> Result<(), Fault> {
        self.send(&c.encode())
    }

    /// Reads what is there (a few ms at most) and returns the decoded replies.
    fn poll(&mut self) -> Result<Vec<Reply>, Fault> {
        let mut buf = [0u8; 256];
        match self.port.read(&mut buf) {
            Ok(0) => return Err(Fault::Link("the port was closed".to_string())),
            Ok(n) => self.decoder.push(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(Fault::Link(e.to_string())),
        }
        // Statuses that piled up in a pause are old: the pause is the fault, not them.
        self.awake()?;
        let mut out = Vec::new();
        while let Some(p) = self.decoder.next_packet() {
            let r = Reply::decode(&p, self.layout);
            if let Reply::ArmStatus(s) = &r {
                self.last_status = Some((Instant::now(), *s));
            }
            out.push(r);
        }
        Ok(out)
    }

    /// Waits for a reply that `want` accepts, for at most `timeout`.
    fn wait_for<T>(
        &mut self,
        timeout: Duration,
        mut want: impl FnMut(&Reply) -> Option<T>,
    ) -> Result<Option<T>, Fault> {
        let until = Instant::now() + timeout;
        while Instant::now() < until {
            if self.stop.is_some_and(|f| f.load(Ordering::SeqCst)) {
                return Err(Fault::Interrupted);
            }
            self.awake()?;
            for r in self.poll()? {
                if let Some(t) = want(&r) {
                    return Ok(Some(t));
                }
            }
        }
        Ok(None)
    }

    fn wall(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// How long after its time a target may take to be reported \[s\] (safe move, end).
const SETTLE_S: f64 = 3.0;

/// Whether a status at program time `t` shows keyframe `i` reached: its time has come
/// (less the ~100 ms a status is old), and every servo is within a tick of the keyframe or
/// already on its way from there to the next keyframe (a joint passes a keyframe without
/// stopping when the next segment moves it on). A report off by more than a tick but
/// within `tol`, the running check's tolerance (a constant reporting offset), counts once
/// the status is surely from after the keyframe's time; for the last keyframe, where the
/// run then stops the arm, only when no joint is moving any more.
fn passed(program: &Program, i: usize, st: &ArmStatus, t: f64, tol: f64) -> bool {
    let k = &program.keyframes;
    if t < k[i].time_s - 0.1 {
        return false;
    }
    let next = k.get(i + 1).unwrap_or(&k[i]);
    let within = |slack: f64| {
        (0..SERVO_COUNT).all(|j| {
            let (a, b) = (f64::from(k[i].ticks[j]), f64::from(next.ticks[j]));
            let p = f64::from(st.positions[j]);
            a.min(b) - slack <= p && p <= a.max(b) + slack
        })
    };
    let settled = i + 1 < k.len() || !st.moving.iter().any(|&m| m);
    within(1.0) || (t >= k[i].time_s + 0.1 && settled && within(tol))
}

/// The first servo whose reported position is more than `tol` ticks from `target`.
fn beyond(reported: &[u8; 6], target: &[u8; 6], tol: f64) -> Option<usize> {
    (0..SERVO_COUNT).find(|&j| f64::from(reported[j].abs_diff(target[j])) > tol)
}

/// An ARM_SPEED delay from a wanted ms per tick: rounded up into 1–127 (NaN: the slowest).
fn ms_per_tick(wanted: f64) -> u8 {
    if wanted.is_nan() {
        return 127;
    }
    // Clamped into 1..=127 first, so the cast is exact.
    wanted.ceil().clamp(1.0, 127.0) as u8
}

/// Never trusts the caller: a program that breaks the arm description is refused before
/// a byte is sent.
fn refuse_invalid(program: &Program, arm: &Arm) -> Result<(), Fault> {
    let faults = program.validate(arm);
    match faults.first() {
        Some(f) => Err(Fault::InvalidProgram(format!(
            "{f} ({} fault(s))",
            faults.len()
        ))),
        None => Ok(()),
    }
}

/// Checks the program against the arm's own limits.
fn check_arminfo(program: &Program, info: &ArmInfo) -> Result<(), Fault> {
    for (i, k) in program.keyframes.iter().enumerate() {
        for (j, servo) in Servo::ALL.iter().enumerate() {
            let Some(ji) = info.joints.get(j) else {
                continue;
            };
            let t = k.ticks[j];
            if t < ji.min || t > ji.max {
                return Err(Fault::OutsideArmInfo {
                    keyframe: i,
                    label: k.label.clone(),
                    servo: servo.name(),
                    tick: t,
                    min: ji.min,
                    max: ji.max,
                });
            }
        }
    }
    Ok(())
}

/// Connects over ARCOS: SYNC0–2 (closing an old connection first if one is open), OPEN.
/// Returns the measured echo time \[s\].
fn connect(s: &mut Session) -> Result<f64, Fault> {
    for attempt in 0..3 {
        let t0 = Instant::now();
        let mut ok = true;
        for (n, c) in [
            (0u8, Command::Sync0),
            (1, Command::Sync1),
            (2, Command::Sync2),
        ] {
            s.command(c)?;
            let got = s.wait_for(Duration::from_millis(600), |r| match r {
                Reply::Sync(m, _) if *m == n => Some(true),
                Reply::Sip(_) => Some(false),
                _ => None,
            })?;
            match got {
                Some(true) => {}
                Some(false) => {
                    // An old connection is open: close it and start again.
                    s.command(Command::Close)?;
                    std::thread::sleep(Duration::from_millis(100));
                    s.awake_at = Instant::now();
                    ok = false;
                    break;
                }
                None => {
                    if attempt == 2 {
                        return Err(Fault::NoSync(format!("no echo of SYNC{n}")));
                    }
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            let echo = t0.elapsed().as_secs_f64() / 3.0;
            s.command(Command::Open)?;
            return Ok(echo);
        }
    }
    Err(Fault::NoSync(
        "no complete handshake in three attempts".to_string(),
    ))
}

/// Connects over ARCOS and reads the arm's ARMINFO (for calibration).
pub fn read_arm_info(port: &mut dyn Port, opts: &RunOptions) -> Result<ArmInfo, Fault> {
    opts.validate().map_err(Fault::InvalidOptions)?;
    let mut s = Session {
        port,
        decoder: Decoder::new(),
        layout: opts.layout,
        start: Instant::now(),
        last_write: Instant::now(),
        last_status: None,
        bytes_sent: 0,
        stop: None,
        awake_at: Instant::now(),
        held_up_limit_s: opts.status_timeout_s,
    };
    connect(&mut s)?;
    s.command(Command::ArmInfo)?;
    let info = s.wait_for(Duration::from_secs(1), |r| match r {
        Reply::ArmInfo(i) => Some(i.clone()),
        _ => None,
    })?;
    // Leave the robot as found; a failed CLOSE changes nothing for the caller.
    let _ = s.command(Command::Close);
    info.ok_or(Fault::NoArmInfo)
}

/// Runs `program` (already validated against `arm`) over ARCOS on `port`.
///
/// Nothing of the program is sent unless it also fits the arm's own ARMINFO limits, and
/// the line and the servos can carry it: at a slow line the program runs slowed as little
/// as that needs ([`schedule::arcos_fitted`], [`RunReport::slowed_by`]), and one that no
/// slowing fits is [`Fault::LineTooSlow`]. Faults stop the arm: no POS is sent once a fault is seen, and ARM_STOP for every joint
/// follows where the link still carries it; `stop` (Ctrl-C) stops and powers down.
pub fn run_arcos(
    port: &mut dyn Port,
    program: &Program,
    arm: &Arm,
    opts: &RunOptions,
    mut log: Log,
    stop: &Arc<AtomicBool>,
    progress: &mut dyn FnMut(Progress),
) -> RunReport {
    let mut s = Session {
        port,
        decoder: Decoder::new(),
        layout: opts.layout,
        start: Instant::now(),
        last_write: Instant::now(),
        last_status: None,
        bytes_sent: 0,
        stop: Some(stop),
        awake_at: Instant::now(),
        held_up_limit_s: opts.status_timeout_s,
    };
    let mut reached = Vec::new();
    // Refused before connecting: options out of range, a program the description
    // forbids, or one the line and the servos cannot carry even slowed.
    let fitted = opts
        .validate()
        .map_err(Fault::InvalidOptions)
        .and_then(|()| refuse_invalid(program, arm))
        .and_then(|()| schedule::arcos_fitted(program, arm, opts.baud).map_err(Fault::LineTooSlow));
    let slowed_by = fitted.as_ref().map_or(1.0, |f| f.factor);
    let result = match &fitted {
        Ok(f) => execute(
            &mut s,
            &f.program,
            arm,
            opts,
            &f.schedule,
            &mut log,
            &mut reached,
            stop,
            progress,
        ),
        Err(e) => Err(e.clone()),
    };
    let fault = result.err();
    let wall = s.wall();
    let mut stopped = None;
    if let Some(f) = &fault {
        log.push(
            Row::new(
                wall,
                f64::NAN,
                "fault",
                reached.last().map(|r: &(usize, f64, f64)| r.0),
                f.to_string(),
            )
            .reported(s.last_status.map(|(_, st)| st.positions)),
        );
        // Stop every joint where the link still carries it; power down on interrupt. A
        // program or options refused before connecting send nothing at all. The log says
        // what the port accepted, not what was meant.
        if refused_before_sending(f) {
            log.push(Row::new(
                s.wall(),
                f64::NAN,
                "stop",
                None,
                "nothing sent: refused before connecting",
            ));
        } else {
            let outcome = stop::send(&mut *s.port, stop::arcos_sequence(f));
            s.bytes_sent += outcome.bytes;
            log.push(Row::new(
                s.wall(),
                f64::NAN,
                "stop",
                None,
                outcome.to_string(),
            ));
            stopped = Some(outcome);
        }
    }
    let last_reached = reached.last().map(|r| r.0);
    RunReport {
        retries: 0,
        log,
        reached,
        fault,
        last_reached,
        bytes_sent: s.bytes_sent,
        stop: stopped,
        holds: Vec::new(),
        slowed_by,
    }
}

/// Faults found before the first byte: nothing needs stopping.
fn refused_before_sending(f: &Fault) -> bool {
    matches!(
        f,
        Fault::InvalidProgram(_) | Fault::InvalidOptions(_) | Fault::LineTooSlow(_)
    )
}

#[allow(clippy::too_many_arguments)] // the run's state, threaded through once
fn execute(
    s: &mut Session,
    program: &Program,
    arm: &Arm,
    opts: &RunOptions,
    schedule: &Schedule,
    log: &mut Log,
    reached: &mut Vec<(usize, f64, f64)>,
    stop: &Arc<AtomicBool>,
    progress: &mut dyn FnMut(Progress),
) -> Result<(), Fault> {
    let k = &program.keyframes;
    opts.validate().map_err(Fault::InvalidOptions)?;
    refuse_invalid(program, arm)?;
    if stop.load(Ordering::SeqCst) {
        return Err(Fault::Interrupted);
    }
    let echo = connect(s)?;
    if echo > opts.max_reply_latency_s {
        return Err(Fault::SlowReplies {
            latency_ms: echo * 1e3,
            limit_ms: opts.max_reply_latency_s * 1e3,
        });
    }
    log.push(Row::new(
        s.wall(),
        f64::NAN,
        "connect",
        None,
        format!("echo {:.1} ms", echo * 1e3),
    ));
    s.command(Command::ArmStatus(2))?;
    s.command(Command::ArmInfo)?;
    let info = s
        .wait_for(Duration::from_secs(1), |r| match r {
            Reply::ArmInfo(i) => Some(i.clone()),
            _ => None,
        })?
        .ok_or(Fault::NoArmInfo)?;
    check_arminfo(program, &info)?;
    if stop.load(Ordering::SeqCst) {
        return Err(Fault::Interrupted);
    }
    s.command(Command::ArmPower(true))?;
    idle(s, opts.power_up_wait_s, opts, stop)?;

    // The safe move: from where the arm is to the first (or resume) keyframe, slowly.
    let first = opts.resume_from.unwrap_or(0).min(k.len().saturating_sub(1));
    let here = s
        .last_status
        .map(|(_, st)| st.positions)
        .ok_or(Fault::StatusTimeout(opts.status_timeout_s))?;
    let target = k[first].ticks;
    let mut longest = 0.0f64;
    for j in 0..SERVO_COUNT {
        if here[j] == target[j] {
            continue;
        }
        let max = if j < 5 {
            arm.joints[j].servo.max_speed_ticks_per_s
        } else {
            arm.gripper.servo.max_speed_ticks_per_s
        };
        let ms = ms_per_tick(1000.0 / (max * opts.safe_speed_fraction));
        let joint = Servo::ALL[j].number();
        s.command(Command::ArmSpeed {
            joint,
            ms_per_tick: ms,
        })?;
        s.command(Command::ArmPos {
            joint,
            position: target[j],
        })?;
        longest = longest.max(f64::from(here[j].abs_diff(target[j])) * f64::from(ms) / 1000.0);
    }
    log.push(
        Row::new(
            s.wall(),
            k[first].time_s,
            "safe move",
            Some(first),
            k[first].label.clone(),
        )
        .commanded(Some(target.map(f64::from)))
        .reported(Some(here)),
    );
    // The move is done when every servo reports its target within the tolerance the
    // running check allows (a constant reporting offset inside it is not a fault).
    let tol = opts.position_tolerance_ticks;
    let until = Instant::now() + duration_s(longest + SETTLE_S);
    let arrived = loop {
        idle(s, 0.05, opts, stop)?;
        let rep = s.last_status.map_or(here, |(_, st)| st.positions);
        let off = beyond(&rep, &target, tol);
        if off.is_none() {
            break rep;
        }
        if Instant::now() > until {
            let j = off.unwrap_or(0);
            return Err(Fault::Diverged {
                servo: Servo::ALL[j].name().to_string(),
                reported: u16::from(rep[j]),
                expected: f64::from(target[j]),
                tolerance: tol,
            });
        }
    };
    reached.push((first, k[first].time_s, k[first].time_s));
    log.push(
        Row::new(
            s.wall(),
            k[first].time_s,
            "reached",
            Some(first),
            k[first].label.clone(),
        )
        .commanded(Some(target.map(f64::from)))
        .reported(Some(arrived)),
    );

    // The program, from `first` on: program time t ↔ wall clock.
    let t_first = k[first].time_s;
    let t0 = Instant::now();
    let program_time = |now: Instant| t_first + now.duration_since(t0).as_secs_f64();
    let steps: Vec<_> = schedule.from_keyframe(first).collect();
    let mut next_step = 0usize;
    let mut next_key = first + 1;
    let mut last_status_seen = Instant::now();
    let mut strikes = 0u32;
    let end = program.duration_s();
    loop {
        if stop.load(Ordering::SeqCst) {
            return Err(Fault::Interrupted);
        }
        // Before anything due is sent: after a pause every late burst would go at once.
        s.awake()?;
        let t = program_time(Instant::now());
        // A burst later than the limit: the runner was held up (inside a write, which the
        // gap check does not count) and would send it, and every burst due since, at once.
        if let Some(st) = steps.get(next_step)
            && t - st.at_s > s.held_up_limit_s
        {
            return Err(Fault::HeldUp {
                gap_s: t - st.at_s,
                limit_s: s.held_up_limit_s,
            });
        }
        // Bursts leave a millisecond early (the loop wakes every few ms).
        while next_step < steps.len() && steps[next_step].at_s <= t + 0.001 {
            s.send(&steps[next_step].bytes)?;
            next_step += 1;
        }
        // Keep-alive, unless a burst is about to go (it would be delayed by the PULSE).
        let burst_soon = steps.get(next_step).is_some_and(|st| st.at_s < t + 0.05);
        if s.last_write.elapsed() > Duration::from_millis(500) && !burst_soon {
            s.command(Command::Pulse)?;
        }
        for r in s.poll()? {
            let Reply::ArmStatus(st) = r else { continue };
            last_status_seen = Instant::now();
            let t = program_time(last_status_seen);
            let commanded = program.ticks_at(t);
            log.push(
                Row::new(s.wall(), t, "status", None, String::new())
                    .commanded(Some(commanded))
                    .reported(Some(st.positions)),
            );
            // Keyframes whose ticks are all reached (in order).
            while next_key < k.len() && passed(program, next_key, &st, t, tol) {
                reached.push((next_key, k[next_key].time_s, t));
                log.push(
                    Row::new(
                        s.wall(),
                        t,
                        "reached",
                        Some(next_key),
                        k[next_key].label.clone(),
                    )
                    .commanded(Some(k[next_key].ticks.map(f64::from)))
                    .reported(Some(st.positions)),
                );
                next_key += 1;
                progress(Progress {
                    reached: next_key,
                    total: k.len(),
                    program_s: t,
                    duration_s: end,
                });
            }
            // Where the servers should be: within the program's positions over the last
            // 0.35 s (status age and line latency) and the next 0.1 s, plus a tolerance.
            for (j, servo) in Servo::ALL.iter().enumerate() {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for m in 0..=9 {
                    let v = program.ticks_at(t - 0.35 + 0.05 * f64::from(m))[j];
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
                let r = f64::from(st.positions[j]);
                if r < lo - tol || r > hi + tol {
                    strikes += 1;
                    if strikes >= 2 {
                        return Err(Fault::Diverged {
                            servo: servo.name().to_string(),
                            reported: u16::from(st.positions[j]),
                            expected: commanded[j],
                            tolerance: tol,
                        });
                    }
                    break;
                }
                if j == SERVO_COUNT - 1 {
                    strikes = 0;
                }
            }
        }
        let silent = last_status_seen.elapsed().as_secs_f64();
        if silent > opts.status_timeout_s {
            return Err(Fault::StatusTimeout(silent));
        }
        if next_key >= k.len() && next_step >= steps.len() {
            break;
        }
        if t > end + SETTLE_S {
            // Not every keyframe was seen passed: the first servo beyond the running
            // check's tolerance of the last keyframe, with that tolerance.
            // Within it everywhere, the keyframe was still never seen passed.
            let rep = s.last_status.map_or([0; 6], |(_, st)| st.positions);
            let last = k[k.len() - 1].ticks;
            return Err(match beyond(&rep, &last, tol) {
                Some(j) => Fault::Diverged {
                    servo: Servo::ALL[j].name().to_string(),
                    reported: u16::from(rep[j]),
                    expected: f64::from(last[j]),
                    tolerance: tol,
                },
                None => Fault::NotReached {
                    keyframe: next_key.min(k.len() - 1),
                    label: k[next_key.min(k.len() - 1)].label.clone(),
                    settle_s: SETTLE_S,
                },
            });
        }
    }
    s.command(Command::ArmStop(ALL_JOINTS))?;
    if opts.park_at_end {
        s.command(Command::ArmPark)?;
    }
    s.command(Command::Close)?;
    log.push(
        Row::new(s.wall(), end, "done", Some(k.len() - 1), "program complete")
            .reported(s.last_status.map(|(_, st)| st.positions)),
    );
    Ok(())
}

/// Keeps the link alive (PULSE, status) for `seconds`, watching for faults.
fn idle(
    s: &mut Session,
    seconds: f64,
    opts: &RunOptions,
    stop: &Arc<AtomicBool>,
) -> Result<(), Fault> {
    let until = Instant::now() + duration_s(seconds);
    let started = Instant::now();
    while Instant::now() < until {
        if stop.load(Ordering::SeqCst) {
            return Err(Fault::Interrupted);
        }
        s.awake()?;
        if s.last_write.elapsed() > Duration::from_millis(500) {
            s.command(Command::Pulse)?;
        }
        s.poll()?;
        let since = s
            .last_status
            .map_or(started.elapsed(), |(t, _)| t.elapsed())
            .as_secs_f64();
        if since > opts.status_timeout_s.max(0.3)
            && started.elapsed().as_secs_f64() > opts.status_timeout_s
        {
            return Err(Fault::StatusTimeout(since));
        }
    }
    Ok(())
}

/// Streams `program` to a standalone SSC controller on `port`.
///
/// The controller has no read-back: dropped bytes, a silent or unplugged controller and
/// servos that did not follow go undetected; the faults seen are failed writes and
/// interrupts. After either, no further position is sent and servo power off
/// (`255 12 0`) follows (see [`crate::stop`]); at the end of the program the servos hold
/// the last keyframe, powered.
///
/// A position that would go more than [`SSC_HOLD_AFTER_S`] late (the process was paused
/// or starved) holds the program clock: it is sent at once and the rest keep their
/// spacing, so no servo is ever sent farther than the program moves it in the time since
/// its last position. Each hold is a [`Hold`] in the report and a `hold` row in the log.
pub fn run_ssc(
    port: &mut dyn Port,
    program: &Program,
    arm: &Arm,
    opts: &RunOptions,
    mut log: Log,
    stop: &Arc<AtomicBool>,
    progress: &mut dyn FnMut(Progress),
) -> RunReport {
    let k = &program.keyframes;
    let first = opts.resume_from.unwrap_or(0).min(k.len().saturating_sub(1));
    let t_first = k.get(first).map_or(0.0, |f| f.time_s);
    let start = Instant::now();
    let mut bytes_sent = 0usize;
    let mut reached = Vec::new();
    let mut send = |port: &mut dyn Port, b: &[u8]| -> Result<(), Fault> {
        let (n, result) = crate::link::write_counted(port, b);
        bytes_sent += n;
        result.map_err(|e| Fault::Link(e.to_string()))
    };
    let mut next_key = first;
    let mut held = Duration::ZERO;
    let mut holds = Vec::new();
    let result = (|| -> Result<(), Fault> {
        opts.validate().map_err(Fault::InvalidOptions)?;
        refuse_invalid(program, arm)?;
        let schedule = schedule::ssc(program, opts.baud, opts.ssc_rate_hz);
        if stop.load(Ordering::SeqCst) {
            return Err(Fault::Interrupted);
        }
        send(port, &ssc::power(true))?;
        // Every burst, then the program's end (no bytes: the keyframes whose positions
        // went before it are reached once their time has come).
        let end = (program.duration_s(), k.len().saturating_sub(1), &[][..]);
        let bursts = schedule
            .steps
            .iter()
            .filter(|st| st.at_s >= t_first)
            .map(|st| (st.at_s, st.keyframe, &st.bytes[..]))
            .chain(std::iter::once(end));
        for (at_s, keyframe, bytes) in bursts {
            let due = start + held + duration_s(at_s - t_first);
            while Instant::now() < due {
                if stop.load(Ordering::SeqCst) {
                    return Err(Fault::Interrupted);
                }
                std::thread::sleep((due - Instant::now()).min(Duration::from_millis(2)));
            }
            if stop.load(Ordering::SeqCst) {
                return Err(Fault::Interrupted);
            }
            // SSC has no speed control: the stream is the speed limit. Positions sent late
            // all at once would jump the servos (after SIGSTOP and SIGCONT, keyframe 3
            // straight to 9), so a late position holds the program clock instead: it goes
            // now, and the ones after it keep their spacing.
            let late = Instant::now().saturating_duration_since(due);
            if late.as_secs_f64() > SSC_HOLD_AFTER_S {
                held += late;
                let hold = Hold {
                    wall_s: start.elapsed().as_secs_f64(),
                    program_s: at_s,
                    keyframe,
                    held_s: late.as_secs_f64(),
                };
                log.push(Row::new(
                    hold.wall_s,
                    hold.program_s,
                    "hold",
                    Some(hold.keyframe),
                    hold.to_string(),
                ));
                holds.push(hold);
            }
            if !bytes.is_empty() {
                send(port, bytes)?;
            }
            let t = t_first + start.elapsed().saturating_sub(held).as_secs_f64();
            while next_key < k.len() && k[next_key].time_s <= at_s + 1e-9 {
                reached.push((next_key, k[next_key].time_s, t));
                log.push(
                    Row::new(
                        start.elapsed().as_secs_f64(),
                        t,
                        "sent",
                        Some(next_key),
                        k[next_key].label.clone(),
                    )
                    .commanded(Some(k[next_key].ticks.map(f64::from))),
                );
                next_key += 1;
                progress(Progress {
                    reached: next_key,
                    total: k.len(),
                    program_s: t,
                    duration_s: program.duration_s(),
                });
            }
        }
        Ok(())
    })();
    let mut stopped = None;
    let fault = result.err();
    if let Some(f) = &fault {
        log.push(Row::new(
            start.elapsed().as_secs_f64(),
            f64::NAN,
            "fault",
            reached.last().map(|r: &(usize, f64, f64)| r.0),
            f.to_string(),
        ));
        let text = if refused_before_sending(f) {
            "nothing sent: refused before the first byte".to_string()
        } else {
            let outcome = stop::send(port, stop::ssc_sequence());
            bytes_sent += outcome.bytes;
            let text = outcome.to_string();
            stopped = Some(outcome);
            text
        };
        log.push(Row::new(
            start.elapsed().as_secs_f64(),
            f64::NAN,
            "stop",
            None,
            text,
        ));
    } else {
        log.push(Row::new(
            start.elapsed().as_secs_f64(),
            program.duration_s(),
            "done",
            k.len().checked_sub(1),
            "program complete",
        ));
    }
    let last_reached = reached.last().map(|r| r.0);
    RunReport {
        retries: 0,
        log,
        reached,
        fault,
        last_reached,
        bytes_sent,
        stop: stopped,
        holds,
        slowed_by: 1.0,
    }
}
