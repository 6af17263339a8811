//! An emulated bus of Feetech STS3215 servos (the SO-101's) on a pseudo-terminal: what
//! `run --protocol feetech` is tested against end to end, and what users without hardware
//! connect to.
//!
//! [`FeetechEmulator::start`] opens a pseudo-terminal pair and runs a background thread
//! that plays one servo per servo column of a [`ChainArm`] (six with a gripper, five
//! without), speaking the STS ("SCS") protocol byte for byte, so that any client (the
//! `rustypot` crate, the vendor SDK, LeRobot) works against it:
//!
//! ```no_run
//! use executor::emulator::feetech::{FeetechConfig, FeetechEmulator};
//! let text = std::fs::read_to_string("programs/arms/so101.toml")?;
//! let arm = arm::chain::ChainArm::from_toml_str(&text, "so101.toml")?;
//! let emu = FeetechEmulator::start(FeetechConfig::new(arm))?;
//! let port = serialport::new(emu.path(), 1_000_000).open()?;
//! // … talk to it …
//! drop(port);
//! let record = emu.stop();
//! println!("{} packets", record.packets.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The line and the protocol
//! - The line is paced like a real 8N1 line at [`FeetechConfig::baud`] (one of
//!   [`BAUDS`]); a status packet leaves when its request's last byte has arrived
//!   (Return_Delay_Time 0). Bytes of a packet more than 5 ms apart abandon it (as a
//!   servo's receive timeout does).
//! - Packets are `FF FF ID LEN INSTR PARAMS… CHK`, `LEN` = params + 2, `CHK` = the
//!   complement of the byte sum from `ID`; a status packet has the error byte in place of
//!   `INSTR`. Two-byte values are little-endian.
//! - PING → a status without params. READ `addr, n` → `n` bytes of the 86-byte control
//!   table (an empty read, a read past the end or a malformed one: error byte 0x08, no
//!   params). WRITE `addr, data…` → a status without params. SYNC_WRITE to the broadcast
//!   ID 0xFE (`addr, L, (id, L bytes)…`) writes each named servo and is not answered (a
//!   malformed one writes none). Other instructions, and any instruction other than
//!   SYNC_WRITE to the broadcast ID, are recorded ([`bus_event::UNKNOWN`]), not acted on
//!   and not answered. A packet to an ID no servo has is not answered. A bad checksum
//!   drops the packet ([`bus_event::BAD_CHECKSUM`]).
//! - Writes to the read-only registers (3–4, 56–70) are skipped. A write touching EEPROM
//!   (below 40) while Lock (55) is 1 writes nothing and is answered with error 0x08
//!   ([`bus_event::LOCKED`]). **Lock starts at 1**, as LeRobot leaves a servo. A goal
//!   outside `[Min_Position_Limit, Max_Position_Limit]` is clipped into it (the register
//!   keeps the clipped goal). Torque_Enable: 0 off, anything else on (stored as 1). The ID
//!   register re-addresses the servo; the baud rate register is stored but the line keeps
//!   its speed.
//! - Error byte: 0x20 (overload) while the servo is stalled ([`BusFaults::stall`]), 0x08
//!   for an instruction it could not carry out.
//!
//! # The servos
//! Column `i` of [`program::ProgramArm::servo_columns`] has bus ID `number`; its limits start at the
//! column's `min`/`max`, its homing offset at [`FeetechConfig::homing_offsets`], its
//! Present_Position at [`FeetechConfig::start_ticks`] (default: every servo's home), its
//! goal at its present, torque off (as after power-up), Goal_Velocity and Acceleration 0,
//! Present_Voltage 120 (12.0 V), Present_Temperature 30 °C.
//!
//! # The motion model
//! - With torque on, each motor moves toward its goal (plus the homing offset) at a
//!   constant speed: Goal_Velocity \[ticks/s\] if nonzero, else the servo's maximum
//!   ([`FeetechConfig::servo_speed_ticks_per_s`]), never faster than that maximum. The
//!   model is advanced exactly in time (before every received byte and on every loop
//!   turn). Acceleration and Goal_Time are ignored.
//! - Backlash ([`FeetechConfig::backlash_ticks`]): the output shaft, which the encoder
//!   reads, is dragged by the motor through a play of that width: it stays where it is
//!   until the motor is half the backlash away, then trails it by half the backlash
//!   behind the motor's direction of motion (it equals the motor before the first move).
//! - Droop ([`FeetechConfig::droop_ticks`]): a loaded pitch joint (columns 1–3,
//!   shoulder_lift, elbow_flex, wrist_flex) reads off its output shaft toward the side
//!   that lowers the tool point by `droop_ticks × lever / reach`: the lever is the
//!   horizontal lever from the joint's axis to the tool point, `|dz/dθ|` from the arm's
//!   forward kinematics ([`program::ProgramArm::tool_point`], a finite difference over one tick),
//!   and the reach is the sum of the link lengths from the shoulder-lift joint to the
//!   tool point (which bounds every lever, so the fraction lies in `[0, 1]`). The pose is
//!   the output shafts in the description's ticks: actual − the configured homing offset
//!   (writing the register later changes the readings, not the pose). The pan, roll and
//!   gripper do not droop. Present_Load reports the lever fraction × 1000 (0.1 % units)
//!   with torque on (1000 while stalled), bit 10 set when gravity pulls toward lower ticks.
//! - At power-up the arm rests where it is (supported, carrying nothing: no droop). A
//!   joint is loaded from the first time its torque is switched on.
//! - Present_Position = wrap(output + droop − Homing_Offset) rounded to a tick, mod 4096.
//! - Torque off: the motor stops driving. A loaded pitch joint then falls toward its sag
//!   side at [`FALL_TICKS_PER_S`] until it reaches its Min or Max_Position_Limit (or, past
//!   the bottom of its swing, hangs), and rests there until its torque is switched on
//!   again; [`bus_event::FELL`] the first time each servo falls. This is why a stop must
//!   hold rather than cut torque.
//! - Moving (66) is 1 while the torque is on and the motor is more than a tick from its
//!   goal (backlash and droop are standing offsets of the reading, not motion).
//! - Present_Speed (58) is the motor's speed \[ticks/s, sign in bit 15\].
//!
//! # Faults
//! [`BusFaults`]: line faults per received byte, and per-servo faults from a time counted
//! from the first packet with a good checksum. Each records an event the first time it
//! acts.
//!
//! # The record
//! [`FeetechEmulator::record`]: every packet with a good checksum ([`BusPacket`], acted on
//! or not), the events (names in [`bus_event`]) and a trace of every servo every 5 ms
//! ([`BusSample`], at most 2 million). Times are seconds since [`FeetechEmulator::start`].

mod bus;
mod config;
mod faults;
mod frame;
mod gravity;
mod record;
mod servo;

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use arm::chain::ChainArm;

use super::line::{Line, LineTrouble};
use crate::feetech::registers::{self as reg, BAUDS};
use bus::{Bus, Shared, SharedHandle};
use config::{column_servos, validate};
use servo::{Servo, ServoSetup};

pub use record::{BusPacket, BusRecord, BusSample};

/// How fast a loaded pitch joint whose torque is off falls \[ticks/s\].
pub const FALL_TICKS_PER_S: f64 = 600.0;
/// The trace's sampling period \[s\].
pub const SAMPLE_PERIOD_S: f64 = 0.005;
/// The most samples the trace keeps (about 2.8 hours at 5 ms).
pub const TRACE_CAP: usize = 2_000_000;
/// The servo columns that carry the arm's weight: shoulder_lift, elbow_flex, wrist_flex.
pub const PITCH_COLUMNS: [usize; 3] = [1, 2, 3];

/// The names events start with (an event is a name, optionally followed by details in
/// parentheses). Match them with [`BusRecord::event_time`] or `str::starts_with`.
pub mod bus_event {
    /// A packet dropped for a bad checksum (each one).
    pub const BAD_CHECKSUM: &str = "bad checksum";
    /// A packet with a good checksum not acted on: an unknown instruction, a broadcast
    /// other than SYNC_WRITE, a malformed SYNC_WRITE (each one).
    pub const UNKNOWN: &str = "unknown packet";
    /// A write to EEPROM refused because Lock is 1 (each one).
    pub const LOCKED: &str = "locked";
    /// A servo's torque switched on ("torque on (servo 2)").
    pub const TORQUE_ON: &str = "torque on";
    /// A servo's torque switched off.
    pub const TORQUE_OFF: &str = "torque off";
    /// A loaded pitch joint began to fall with its torque off (the first time per servo).
    pub const FELL: &str = "fell";
    /// Fault: the first received byte dropped.
    pub const FAULT_DROP: &str = "fault: drop";
    /// Fault: the first received byte corrupted.
    pub const FAULT_CORRUPT: &str = "fault: corrupt";
    /// Fault: the silent servo ignored its first packet.
    pub const FAULT_SILENT: &str = "fault: silent";
    /// Fault: the servo stalled.
    pub const FAULT_STALL: &str = "fault: stall";
    /// Fault: the first status packet with the wrong ID.
    pub const FAULT_WRONG_ID: &str = "fault: wrong id";
    /// Fault: the emulator closed its side of the line.
    pub const FAULT_DISCONNECT: &str = "fault: disconnect";
    /// Trouble on the pseudo-terminal (each kind once).
    pub const LINE: &str = "line";
    /// The emulator thread stopped.
    pub const STOPPED: &str = "stopped";
}

/// Faults the bus injects. The default is a healthy bus.
///
/// Rates are probabilities per received byte in `[0, 1]`; times are seconds from the
/// first packet with a good checksum; servos are named by their configured bus ID.
#[derive(Clone, Debug, Default)]
pub struct BusFaults {
    /// Seed of the generator that picks the dropped and corrupted bytes.
    pub seed: u64,
    /// Probability per received byte of dropping it.
    pub drop_rate: f64,
    /// Probability per received byte of flipping one random bit of it (its packet then
    /// fails the checksum).
    pub corrupt_rate: f64,
    /// `(id, after_s)`: from then on that servo ignores every packet (no reply, no
    /// action, its part of a SYNC_WRITE ignored).
    pub silent: Option<(u8, f64)>,
    /// `(id, after_s)`: from then on that servo's motor does not move and its status
    /// error byte has the overload bit 0x20.
    pub stall: Option<(u8, f64)>,
    /// `(id, answers_as)`: that servo's status packets carry `answers_as` in the ID field
    /// (it still acts on packets to its own ID).
    pub wrong_id: Option<(u8, u8)>,
    /// After this many seconds the emulator closes its side of the pseudo-terminal; the
    /// client sees EOF, EIO or a hang-up.
    pub disconnect_after_s: Option<f64>,
}

/// How to run a Feetech bus emulator.
#[derive(Clone, Debug)]
pub struct FeetechConfig {
    /// The arm: its servo columns give the servos' IDs, limits and homes; its kinematics
    /// the droop.
    pub arm: ChainArm,
    /// The line speed \[baud, 8N1\]: one of [`BAUDS`].
    pub baud: u32,
    /// Every servo's top speed \[ticks/s\].
    pub servo_speed_ticks_per_s: f64,
    /// The backlash of each servo's gear train \[ticks\].
    pub backlash_ticks: f64,
    /// How far a pitch joint's reading droops at full lever \[ticks\].
    pub droop_ticks: f64,
    /// Each column's Homing_Offset (−2047…2047) \[ticks\]; column 5 is ignored without a
    /// gripper.
    pub homing_offsets: [i16; 6],
    /// Each column's Present_Position at start \[ticks\]; `None`: every servo's home.
    pub start_ticks: Option<[u16; 6]>,
    /// Faults to inject.
    pub faults: BusFaults,
}

impl FeetechConfig {
    /// 1 Mbaud, 3400 ticks/s (about 0.222 s/60° at 12 V), a backlash of 11.4 ticks (1°), a
    /// droop of 25 ticks, no homing offsets, starting at home, no faults.
    pub fn new(arm: ChainArm) -> Self {
        FeetechConfig {
            arm,
            baud: reg::DEFAULT_BAUD,
            servo_speed_ticks_per_s: 3400.0,
            backlash_ticks: 11.4,
            droop_ticks: 25.0,
            homing_offsets: [0; 6],
            start_ticks: None,
            faults: BusFaults::default(),
        }
    }
}

/// A running bus emulator: a pseudo-terminal and the background thread behind it.
///
/// Dropping it stops the thread and closes the pseudo-terminal.
#[derive(Debug)]
pub struct FeetechEmulator {
    path: String,
    shared: SharedHandle,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl FeetechEmulator {
    /// Opens a pseudo-terminal and starts the bus.
    ///
    /// # Errors
    /// `InvalidInput` for a bad configuration (a baud rate an STS3215 cannot take, a rate
    /// outside `[0, 1]`, a negative or infinite time or speed, a fault naming an ID the arm
    /// has no servo for, a homing offset the register cannot hold); any error from opening
    /// the pseudo-terminal or spawning the thread.
    pub fn start(config: FeetechConfig) -> io::Result<FeetechEmulator> {
        let clock = Instant::now();
        validate(&config)?;
        let baud_index = BAUDS
            .iter()
            .position(|&b| b == config.baud)
            .and_then(|i| u8::try_from(i).ok())
            .unwrap_or(0);
        let servos: [Option<Servo>; 6] = {
            let turn = column_servos(&config.arm);
            std::array::from_fn(|i| {
                turn[i].map(|s| {
                    Servo::new(ServoSetup {
                        id: s.id,
                        pitch: PITCH_COLUMNS.contains(&i),
                        min: s.min,
                        max: s.max,
                        homing_offset: config.homing_offsets[i],
                        start: config.start_ticks.map_or(s.home, |st| st[i]),
                        baud_index,
                        max_speed: config.servo_speed_ticks_per_s,
                        backlash: config.backlash_ticks,
                    })
                })
            })
        };
        let (line, path) = Line::open(config.baud)?;
        let shared = SharedHandle(Arc::new(Mutex::new(Shared::default())));
        let bus = Bus::new(
            servos,
            config.arm,
            config.droop_ticks,
            config.faults,
            shared.clone(),
        );
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            let shared = shared.clone();
            thread::Builder::new()
                .name("feetech-emulator".into())
                .spawn(move || run(line, bus, &stop, clock, &shared))?
        };
        Ok(FeetechEmulator {
            path,
            shared,
            stop,
            thread: Some(thread),
        })
    }

    /// The pseudo-terminal path to connect to (`serialport::new(path, 1_000_000).open()`).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// What each servo's Present_Position reads now, in column order \[ticks\] (0 for a
    /// column without a servo).
    pub fn presents(&self) -> [u16; 6] {
        self.shared.lock().presents
    }

    /// Each servo's goal register, in column order \[ticks\].
    pub fn goals(&self) -> [u16; 6] {
        self.shared.lock().goals
    }

    /// Whether each servo's torque is on, in column order.
    pub fn torque(&self) -> [bool; 6] {
        self.shared.lock().torque
    }

    /// A snapshot of everything recorded so far.
    pub fn record(&self) -> BusRecord {
        self.shared.lock().record.clone()
    }

    /// Stops the thread, closes the pseudo-terminal and returns the record.
    pub fn stop(mut self) -> BusRecord {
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

impl Drop for FeetechEmulator {
    fn drop(&mut self) {
        self.halt();
    }
}

/// The background thread: read, deliver paced bytes, advance the model, write paced
/// status packets.
fn run(line: Line, mut bus: Bus, stop: &AtomicBool, clock: Instant, shared: &SharedHandle) {
    let mut line = Some(line);
    let mut troubles: Vec<LineTrouble> = Vec::new();
    let mut trouble = |t: f64, kind: LineTrouble| {
        if !troubles.contains(&kind) {
            troubles.push(kind);
            shared.event(t, format!("{} ({kind:?})", bus_event::LINE));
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
                bus.advance_to(t);
                bus.receive(t, b);
            }
        }
        bus.advance_to(now);
        let out = std::mem::take(&mut bus.out);
        if bus.disconnect {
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
        bus.publish();
    }
    shared.event(clock.elapsed().as_secs_f64(), bus_event::STOPPED);
}
