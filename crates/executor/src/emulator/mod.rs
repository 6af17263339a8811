//! An emulated arm controller on a pseudo-terminal, for the end-to-end tests and for users
//! without hardware.
//!
//! [`Emulator::start`] opens a pseudo-terminal pair and runs a background thread that
//! plays the controller of the chosen [`Protocol`] (protocol notes §1 and §2): ARCOS arm
//! servers behind a Pioneer 3-AT's robot controller, or the standalone arm's Mini-SSC
//! style controller. Clients open [`Emulator::path`] like any serial port:
//!
//! ```no_run
//! use executor::emulator::{Emulator, EmulatorConfig, Protocol};
//! let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, arm::Arm::nominal()))?;
//! let port = serialport::new(emu.path(), 9600).open()?;
//! // … talk to it …
//! drop(port);
//! let record = emu.stop();
//! println!("{} servo steps", record.motions.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The line
//! A real `baud`-rate 8N1 line is modelled: each byte takes `10 / baud` s both ways
//! (received bytes are queued and become visible no faster than that; replies are queued
//! and written no faster than that). [`Faults`] act on the received bytes as they become
//! visible and on the replies.
//!
//! # ARCOS
//! - SYNC0, SYNC1, SYNC2 are echoed in order (SYNC2's echo carries the NUL-terminated
//!   strings "Emulator", "Pioneer", "p3at-arm"); a sync out of order is ignored, SYNC0
//!   always restarts. After SYNC2, command 1 is OPEN. Commands other than syncs are
//!   ignored until OPEN (they are recorded, with an [`event::IGNORED`] event).
//! - Once open every valid packet resets the watchdog; [`WATCHDOG_S`] after the last one
//!   it fires: the servers home the arm, cut power, and refuse ARM_POWER 1 until
//!   ARM_INIT. The connection stays open (status keeps flowing). CLOSE ends the
//!   connection: continuous status stops, the emulator waits for SYNC0 again.
//! - ARM_STATUS 2 sends an ARMpac at once and then every 100 ms, 1 sends one, 0 stops.
//!   The status bytes follow [`EmulatorConfig::layout`]; moving bits are the joints away
//!   from their targets; homing is set while a joint sent home (ARM_HOME, ARM_PARK,
//!   AutoPark, watchdog) is on its way.
//! - ARM_INFO → ARMINFOpac: version "emulated 1.0", 6 joints from the arm description
//!   (speed = `round(1000 / max_speed_ticks_per_s)` ms per tick clamped to 1–127, home,
//!   min, center, max, ticks per 90°).
//! - The arm starts powered off at its home positions. Each joint steps one tick toward
//!   its target every `delay` ms of its own (default: the ARMINFO speed; ARM_SPEED sets
//!   1–127, anything else is ignored); the first step is due `delay` after the command.
//!   ARM_POS moves only when powered (ignored otherwise) and is clipped to `[min, max]`.
//!   ARM_STOP (joint or 255) sets the target to the current position. ARM_HOME (joint or
//!   255) homes. ARM_PARK homes everything, then powers off. ARM_POWER 0 stops every
//!   joint where it is. ARM_INIT clears the watchdog lock-out, powers off and restores the
//!   default speeds. AutoPark (ARM_AUTOPARK n, or [`EmulatorConfig::autopark_s`]) parks a
//!   powered arm that got no ARM_POS for n s (counted from the last ARM_POS, power-on or
//!   ARM_AUTOPARK). ARM_CHECK and ARM_GRIPPARK are accepted and do nothing (GripPark is
//!   not modelled); other commands are recorded as [`event::UNKNOWN`] events.
//!
//! # SSC
//! `255 s p` moves servo `s` (0–5 = joints 1–6; 6 and 7 are accepted and ignored) toward
//! `p`, clipped to `[min, max]`, at [`SSC_MS_PER_TICK`] ms per tick (a fast servo). `255
//! 12 1/0` switches servo power; the controller starts powered **on**, as the real one
//! moves on the first command. `255 128` → `"SSC emulated 1.0\r\n"`, `255 133` →
//! `"0\r\n"`. There is no read-back, no watchdog and no AutoPark.
//!
//! # Feetech
//! The SO-101's bus of Feetech STS3215 servos has its own emulator, [`feetech`]: a
//! [`feetech::FeetechEmulator`] plays the servos of a chain arm, register by register.
//!
//! # The record
//! [`Emulator::record`] returns every servo step ([`Motion`]), every decoded command
//! ([`Received`]) and the events (see [`event`] for their names). Times are seconds since
//! [`Emulator::start`].

mod arcos;
mod faults;
pub mod feetech;
mod line;
mod servos;
mod ssc;

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

pub use faults::Faults;

use crate::arcos::{Command, StatusLayout};
use crate::ssc::SscCommand;
use faults::FaultInjector;
use line::{Line, LineTrouble};
use servos::Servos;

/// The ARCOS watchdog: this long without a packet while open, it fires \[s\].
pub const WATCHDOG_S: f64 = 2.0;
/// The ARCOS continuous status period \[s\].
pub const STATUS_PERIOD_S: f64 = 0.1;
/// How fast the SSC controller's servos move \[ms per tick\].
pub const SSC_MS_PER_TICK: f64 = 2.0;
/// The ARMINFO version string.
pub const ARM_VERSION: &str = "emulated 1.0";
/// The SSC version reply (without CR LF).
pub const SSC_VERSION: &str = "SSC emulated 1.0";
/// The robot name, type and subtype strings of the SYNC2 echo.
pub const ROBOT_NAMES: [&str; 3] = ["Emulator", "Pioneer", "p3at-arm"];

/// The names events start with (an event is a name, optionally followed by details in
/// parentheses). Match them with [`Record::event_time`] or `str::starts_with`.
pub mod event {
    /// ARCOS: a SYNC0, SYNC1 or SYNC2 echoed ("sync 0", "sync 1", "sync 2").
    pub const SYNC: &str = "sync";
    /// ARCOS: the connection opened.
    pub const OPEN: &str = "open";
    /// ARCOS: the connection closed by CLOSE.
    pub const CLOSE: &str = "close";
    /// ARCOS: the watchdog fired (home, power off, lock-out until ARM_INIT).
    pub const WATCHDOG: &str = "watchdog fired";
    /// ARCOS: AutoPark fired.
    pub const AUTOPARK: &str = "autopark";
    /// ARCOS: a park began (ARM_PARK, AutoPark or the watchdog).
    pub const PARK: &str = "park";
    /// ARCOS: a park ended: every joint home, power off.
    pub const PARKED: &str = "parked";
    /// Servo power switched on.
    pub const POWER_ON: &str = "power on";
    /// Servo power switched off.
    pub const POWER_OFF: &str = "power off";
    /// ARCOS: ARM_POWER 1 refused after the watchdog, until ARM_INIT.
    pub const POWER_REFUSED: &str = "power refused";
    /// ARCOS: ARM_INIT done.
    pub const INIT: &str = "init";
    /// A command decoded but not acted on (not open, no power, bad argument).
    pub const IGNORED: &str = "ignored";
    /// ARCOS: a packet with a good checksum but no known command.
    pub const UNKNOWN: &str = "unknown packet";
    /// ARCOS: a packet dropped for a bad checksum.
    pub const BAD_CHECKSUM: &str = "bad checksum";
    /// Fault: the first received byte dropped.
    pub const FAULT_DROP: &str = "fault: drop";
    /// Fault: the first received byte corrupted.
    pub const FAULT_CORRUPT: &str = "fault: corrupt";
    /// Fault: the first reply delayed.
    pub const FAULT_REPLY_DELAY: &str = "fault: reply delay";
    /// Fault: the controller stopped answering.
    pub const FAULT_STOP_ANSWERING: &str = "fault: stop answering";
    /// Fault: the emulator closed its side of the line.
    pub const FAULT_DISCONNECT: &str = "fault: disconnect";
    /// Fault: the first status with a position offset.
    pub const FAULT_POSITION_OFFSET: &str = "fault: position offset";
    /// Trouble on the pseudo-terminal (each kind once).
    pub const LINE: &str = "line";
    /// The emulator thread stopped.
    pub const STOPPED: &str = "stopped";
}

/// Which controller the emulator plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// The ARCOS arm servers of a Pioneer 3-AT (protocol notes §1).
    Arcos,
    /// The standalone arm's Mini-SSC style controller (protocol notes §2).
    Ssc,
}

/// How to run an emulator.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    /// The controller to play.
    pub protocol: Protocol,
    /// The arm: limits, home, centre, ticks per 90° and default speeds of servos 1–6.
    pub arm: arm::Arm,
    /// The modelled line speed \[baud, 8N1: 10 bits per byte\].
    pub baud: u32,
    /// The ARMpac status byte layout (ARCOS).
    pub layout: StatusLayout,
    /// Faults to inject.
    pub faults: Faults,
    /// The AutoPark time at start \[s\]; 0 = off (ARCOS; ARM_AUTOPARK changes it).
    pub autopark_s: u16,
}

impl EmulatorConfig {
    /// 9600 baud, the ARIA status layout, no faults, AutoPark off.
    pub fn new(protocol: Protocol, arm: arm::Arm) -> Self {
        EmulatorConfig {
            protocol,
            arm,
            baud: 9600,
            layout: StatusLayout::Aria,
            faults: Faults::default(),
            autopark_s: 0,
        }
    }
}

/// One servo step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// When \[s since start\].
    pub time_s: f64,
    /// Servo 1–6.
    pub joint: u8,
    /// The position after the step \[ticks\].
    pub position: u8,
}

/// A decoded client command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReceivedCommand {
    /// An ARCOS command (SYNC/OPEN/CLOSE/PULSE told apart by the connection state).
    Arcos(Command),
    /// An SSC command.
    Ssc(SscCommand),
}

/// A decoded client command and when its last byte became visible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// When \[s since start\].
    pub time_s: f64,
    /// The command.
    pub command: ReceivedCommand,
}

/// Everything the emulator recorded, in time order.
#[derive(Debug, Clone, Default)]
pub struct Record {
    /// Every servo position change.
    pub motions: Vec<Motion>,
    /// Every decoded client command, acted on or not.
    pub commands: Vec<Received>,
    /// Connection, safety and fault events `(time \[s\], text)`; texts start with a name of
    /// [`event`].
    pub events: Vec<(f64, String)>,
}

impl Record {
    /// The time of the first event whose text starts with `name`.
    pub fn event_time(&self, name: &str) -> Option<f64> {
        self.events
            .iter()
            .find(|(_, e)| e.starts_with(name))
            .map(|&(t, _)| t)
    }

    /// The motions of one servo (1–6).
    pub fn motions_of(&self, joint: u8) -> Vec<Motion> {
        self.motions
            .iter()
            .filter(|m| m.joint == joint)
            .copied()
            .collect()
    }
}

/// What the thread shares with the [`Emulator`] handle.
#[derive(Debug)]
struct Shared {
    positions: [u8; 6],
    record: Record,
}

/// The thread's handle on the shared record.
#[derive(Debug, Clone)]
pub(crate) struct Recorder(Arc<Mutex<Shared>>);

impl Recorder {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        // A panic elsewhere cannot leave the record half-written in a harmful way.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Records a servo step and the positions after it.
    pub(crate) fn motion(&self, time_s: f64, joint: u8, position: u8, positions: [u8; 6]) {
        let mut s = self.lock();
        s.positions = positions;
        s.record.motions.push(Motion {
            time_s,
            joint,
            position,
        });
    }

    /// Records a decoded command.
    pub(crate) fn command(&self, time_s: f64, command: ReceivedCommand) {
        self.lock()
            .record
            .commands
            .push(Received { time_s, command });
    }

    /// Records an event.
    pub(crate) fn event(&self, time_s: f64, text: impl Into<String>) {
        self.lock().record.events.push((time_s, text.into()));
    }
}

/// What both controllers share: the servos, the faults, the record, the replies.
#[derive(Debug)]
pub(crate) struct Base {
    /// The servos.
    pub servos: Servos,
    /// The faults.
    pub faults: FaultInjector,
    /// The record.
    pub rec: Recorder,
    /// Replies produced, with the time they may leave.
    pub out: Vec<(f64, Vec<u8>)>,
    /// When the connection started (OPEN / first SSC command) \[s\].
    epoch: Option<f64>,
    silence_logged: bool,
    /// The emulator is to close its side of the line.
    pub disconnect: bool,
}

impl Base {
    fn new(servos: Servos, faults: Faults, rec: Recorder) -> Base {
        Base {
            servos,
            faults: FaultInjector::new(faults),
            rec,
            out: Vec::new(),
            epoch: None,
            silence_logged: false,
            disconnect: false,
        }
    }

    /// Marks the start of the connection (the first call counts).
    pub(crate) fn start_epoch(&mut self, t: f64) {
        self.epoch.get_or_insert(t);
    }

    fn silence_at(&self) -> Option<f64> {
        Some(self.epoch? + self.faults.faults().stop_answering_after_s?)
    }

    fn disconnect_at(&self) -> Option<f64> {
        Some(self.epoch? + self.faults.faults().disconnect_after_s?)
    }

    /// Whether the controller has stopped answering at `t`.
    pub(crate) fn silent(&self, t: f64) -> bool {
        self.silence_at().is_some_and(|s| t >= s)
    }

    /// The earliest of the base's own timers (silence, disconnect) still to fire.
    pub(crate) fn next_timer(&self) -> Option<f64> {
        let silence = self.silence_at().filter(|_| !self.silence_logged);
        let disconnect = self.disconnect_at().filter(|_| !self.disconnect);
        match (silence, disconnect) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Fires the base's timers due at `t`.
    pub(crate) fn fire_timers(&mut self, t: f64) {
        if !self.silence_logged && self.silence_at().is_some_and(|s| s <= t) {
            self.silence_logged = true;
            self.rec.event(t, event::FAULT_STOP_ANSWERING);
        }
        if !self.disconnect && self.disconnect_at().is_some_and(|d| d <= t) {
            self.disconnect = true;
            self.rec.event(t, event::FAULT_DISCONNECT);
        }
    }

    /// Sends a reply produced at `t` (nothing once silent).
    pub(crate) fn reply(&mut self, t: f64, bytes: Vec<u8>) {
        if self.silent(t) {
            return;
        }
        let at = self.faults.reply_time(t, &self.rec);
        self.out.push((at, bytes));
    }
}

/// A controller: reacts to received bytes and to its own timers.
pub(crate) trait Controller: Send {
    /// Fires every timer due up to `t` (servo steps, status, safety), in time order.
    fn advance_to(&mut self, t: f64);
    /// Handles one received byte (after faults) at `t`.
    fn receive(&mut self, t: f64, byte: u8);
    /// The shared parts.
    fn base(&mut self) -> &mut Base;
}

/// The time of the earliest of several optional timers, with its tag.
pub(crate) fn earliest<T: Copy>(timers: &[(Option<f64>, T)]) -> Option<(f64, T)> {
    timers
        .iter()
        .filter_map(|&(t, tag)| t.map(|t| (t, tag)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// The default ARCOS delay of a servo: `round(1000 / max speed)` ms, clamped to 1–127.
pub(crate) fn default_delay_ms(servo: &arm::ServoCalibration) -> u8 {
    let ms = (1000.0 / servo.max_speed_ticks_per_s).round();
    if ms.is_nan() {
        127
    } else {
        // Clamped into 1..=127 first, so the cast is exact.
        ms.clamp(1.0, 127.0) as u8
    }
}

/// A running emulator: a pseudo-terminal and the background thread behind it.
///
/// Dropping it stops the thread and closes the pseudo-terminal.
#[derive(Debug)]
pub struct Emulator {
    path: String,
    shared: Recorder,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Emulator {
    /// Opens a pseudo-terminal and starts the controller.
    ///
    /// # Errors
    /// `InvalidInput` for a bad configuration (baud 0, fault rates outside `[0, 1]`,
    /// negative fault times, an offset joint outside 1–6); any error from opening the
    /// pseudo-terminal or spawning the thread.
    pub fn start(config: EmulatorConfig) -> io::Result<Emulator> {
        let clock = Instant::now();
        if config.baud == 0 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "the line speed must be positive",
            ));
        }
        config
            .faults
            .validate()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let (line, path) = Line::open(config.baud)?;
        let servos_home = Servos::new(&config.arm, |_| 0.0).positions();
        let shared = Recorder(Arc::new(Mutex::new(Shared {
            positions: servos_home,
            record: Record::default(),
        })));
        let controller: Box<dyn Controller> = match config.protocol {
            Protocol::Arcos => Box::new(arcos::ArcosController::new(&config, shared.clone())),
            Protocol::Ssc => Box::new(ssc::SscController::new(&config, shared.clone())),
        };
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            let rec = shared.clone();
            thread::Builder::new()
                .name("arm-emulator".into())
                .spawn(move || run(line, controller, &stop, clock, &rec))?
        };
        Ok(Emulator {
            path,
            shared,
            stop,
            thread: Some(thread),
        })
    }

    /// The pseudo-terminal path to connect to (`serialport::new(path, 9600).open()`).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The servos' true current positions (servos 1–6) \[ticks\].
    pub fn positions(&self) -> [u8; 6] {
        self.shared.lock().positions
    }

    /// A snapshot of everything recorded so far.
    pub fn record(&self) -> Record {
        self.shared.lock().record.clone()
    }

    /// Stops the thread, closes the pseudo-terminal and returns the record.
    pub fn stop(mut self) -> Record {
        self.halt();
        self.record()
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            // A panicked thread has nothing more to give; the record stays readable.
            let _ = t.join();
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.halt();
    }
}

/// The background thread: read, deliver paced bytes, fire timers, write paced replies.
fn run(
    line: Line,
    mut ctl: Box<dyn Controller>,
    stop: &AtomicBool,
    clock: Instant,
    rec: &Recorder,
) {
    let mut line = Some(line);
    let mut troubles: Vec<LineTrouble> = Vec::new();
    let mut trouble = |t: f64, kind: LineTrouble| {
        if !troubles.contains(&kind) {
            troubles.push(kind);
            rec.event(t, format!("{} ({kind:?})", event::LINE));
        }
    };
    while !stop.load(Ordering::Acquire) {
        match line.as_mut() {
            Some(l) => {
                if let Err(k) = l.read(clock) {
                    trouble(clock.elapsed().as_secs_f64(), k);
                    thread::sleep(Duration::from_millis(1));
                }
            }
            None => thread::sleep(Duration::from_millis(1)),
        }
        let now = clock.elapsed().as_secs_f64();
        if let Some(l) = line.as_mut() {
            while let Some((t, b)) = l.pop_visible(now) {
                ctl.advance_to(t);
                let base = ctl.base();
                if let Some(b) = base.faults.incoming(t, b, &base.rec) {
                    ctl.receive(t, b);
                }
            }
        }
        ctl.advance_to(now);
        let base = ctl.base();
        let out = std::mem::take(&mut base.out);
        if base.disconnect {
            // Closing both ends: the client's reads see a hang-up.
            line = None;
        }
        if let Some(l) = line.as_mut() {
            for (t, bytes) in out {
                l.send(t, &bytes);
            }
            if let Err(k) = l.write_due(now) {
                trouble(now, k);
            }
        }
    }
    rec.event(clock.elapsed().as_secs_f64(), event::STOPPED);
}
