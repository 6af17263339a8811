//! The bus: the received bytes framed into packets, the instructions dispatched to the
//! servos, the faults applied, and the model advanced in time.

use std::sync::{Arc, Mutex, MutexGuard};

use arm::chain::ChainArm;

use super::faults::Injector;
use super::frame::{BROADCAST, Framed, Framer, PING, READ, SYNC_WRITE, WRITE, checksum};
use super::gravity::{self, Sag};
use super::servo::{ERR_INSTRUCTION, Servo, WriteOutcome};
use super::{BusFaults, BusPacket, BusRecord, BusSample, SAMPLE_PERIOD_S, TRACE_CAP, bus_event};

/// What the thread shares with the handle.
#[derive(Debug, Default)]
pub(super) struct Shared {
    pub(super) presents: [u16; 6],
    pub(super) goals: [u16; 6],
    pub(super) torque: [bool; 6],
    pub(super) record: BusRecord,
}

/// The thread's handle on the shared state.
#[derive(Debug, Clone)]
pub(super) struct SharedHandle(pub(super) Arc<Mutex<Shared>>);

impl SharedHandle {
    pub(super) fn lock(&self) -> MutexGuard<'_, Shared> {
        // A panic elsewhere cannot leave the record half-written in a harmful way.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(super) fn event(&self, t: f64, text: impl Into<String>) {
        self.lock().record.events.push((t, text.into()));
    }
}

/// The bus and its servos, at time `now`.
#[derive(Debug)]
pub(super) struct Bus {
    servos: [Option<Servo>; 6],
    arm: ChainArm,
    pitch: [bool; 6],
    reach: f64,
    droop_ticks: f64,
    faults: Injector,
    framer: Framer,
    now: f64,
    samples: usize,
    cache: Option<([f64; 6], [Sag; 6])>,
    shared: SharedHandle,
    /// Status packets produced, with the time they may leave.
    pub(super) out: Vec<(f64, Vec<u8>)>,
    /// The emulator is to close its side of the line.
    pub(super) disconnect: bool,
}

impl Bus {
    pub(super) fn new(
        servos: [Option<Servo>; 6],
        arm: ChainArm,
        droop_ticks: f64,
        faults: BusFaults,
        shared: SharedHandle,
    ) -> Bus {
        let pitch = std::array::from_fn(|i| servos[i].as_ref().is_some_and(|s| s.pitch));
        let reach = gravity::reach_m(&arm);
        let mut bus = Bus {
            servos,
            arm,
            pitch,
            reach,
            droop_ticks,
            faults: Injector::new(faults),
            framer: Framer::default(),
            now: 0.0,
            samples: 0,
            cache: None,
            shared,
            out: Vec::new(),
            disconnect: false,
        };
        bus.publish();
        bus
    }

    /// Gravity at the present pose, to a quarter of a tick (cached while the pose stays
    /// within it: a falling joint moves a fraction of a tick between received bytes).
    fn sags(&mut self) -> [Sag; 6] {
        let ticks: [f64; 6] = std::array::from_fn(|i| {
            self.servos[i]
                .as_ref()
                .map_or(0.0, |s| (s.pose_tick() * 4.0).round() / 4.0)
        });
        if let Some((at, sags)) = &self.cache
            && *at == ticks
        {
            return *sags;
        }
        let sags = gravity::sags(&self.arm, &ticks, &self.pitch, self.reach);
        self.cache = Some((ticks, sags));
        sags
    }

    /// The droop of column `i` with gravity `sag` (a joint droops once it carries its
    /// load).
    fn droop(&self, i: usize, sag: &Sag) -> f64 {
        match &self.servos[i] {
            Some(s) if s.loaded => sag.droop(self.droop_ticks),
            _ => 0.0,
        }
    }

    fn presents(&mut self) -> [u16; 6] {
        let sags = self.sags();
        std::array::from_fn(|i| {
            let droop = self.droop(i, &sags[i]);
            self.servos[i].as_ref().map_or(0, |s| s.present(droop))
        })
    }

    fn publish_with(&self, presents: [u16; 6]) {
        let goals = std::array::from_fn(|i| self.servos[i].as_ref().map_or(0, Servo::goal));
        let torque = std::array::from_fn(|i| self.servos[i].as_ref().is_some_and(Servo::torque));
        let mut s = self.shared.lock();
        s.presents = presents;
        s.goals = goals;
        s.torque = torque;
    }

    /// Updates what the handle reads.
    pub(super) fn publish(&mut self) {
        let presents = self.presents();
        self.publish_with(presents);
    }

    fn event(&self, t: f64, text: impl Into<String>) {
        self.shared.event(t, text);
    }

    fn fire_timers(&mut self, t: f64) {
        let due = self.faults.due(t, &self.shared);
        if let Some(id) = due.stall {
            for s in self.servos.iter_mut().flatten() {
                if s.config_id == id {
                    s.stalled = true;
                }
            }
        }
        self.disconnect |= due.disconnect;
    }

    /// Advances the model to `t`, taking the trace samples and firing the fault timers
    /// due on the way, each at its own time.
    pub(super) fn advance_to(&mut self, t: f64) {
        while self.now < t {
            let sample_at = if self.samples < TRACE_CAP {
                self.samples as f64 * SAMPLE_PERIOD_S
            } else {
                f64::INFINITY
            };
            let to = t
                .min(sample_at)
                .min(self.faults.next_timer().unwrap_or(f64::INFINITY))
                .max(self.now);
            self.step(to - self.now);
            self.now = to;
            self.fire_timers(to);
            if sample_at <= to {
                self.sample();
            }
        }
    }

    fn sample(&mut self) {
        let present = self.presents();
        let goal = std::array::from_fn(|i| self.servos[i].as_ref().map_or(0, Servo::goal));
        let torque = std::array::from_fn(|i| self.servos[i].as_ref().is_some_and(Servo::torque));
        let time_s = self.samples as f64 * SAMPLE_PERIOD_S;
        self.samples += 1;
        self.shared.lock().record.trace.push(BusSample {
            time_s,
            present,
            goal,
            torque,
        });
    }

    /// Moves every servo `dt` seconds: driven toward its goal with torque on; a loaded
    /// pitch joint with torque off falls.
    fn step(&mut self, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let mut falling = [false; 6];
        for (i, s) in self.servos.iter_mut().enumerate() {
            let Some(s) = s else { continue };
            if s.torque() {
                s.drive(dt);
            } else {
                s.hold();
                falling[i] = s.pitch && s.loaded && !s.resting && !s.stalled;
            }
        }
        if !falling.contains(&true) {
            return;
        }
        let before = self.sags();
        let mut undo = [None; 6];
        let mut fell = Vec::new();
        for (i, s) in self.servos.iter_mut().enumerate() {
            let Some(s) = s.as_mut().filter(|_| falling[i]) else {
                continue;
            };
            let side = before[i].side;
            let state = s.state();
            if side == 0.0 || !s.fall(dt, side) {
                s.resting = true;
                continue;
            }
            undo[i] = Some(state);
            if !s.fell {
                s.fell = true;
                let way = if side > 0.0 { "higher" } else { "lower" };
                fell.push(format!(
                    "{} (servo {}, toward {way} ticks)",
                    bus_event::FELL,
                    s.id()
                ));
            }
        }
        for text in fell {
            self.event(self.now + dt, text);
        }
        // Past the bottom of its swing the sag side turns: it hangs there.
        let after = self.sags();
        for (i, s) in self.servos.iter_mut().enumerate() {
            if let (Some(s), Some((motor, output))) = (s.as_mut(), undo[i])
                && after[i].side != before[i].side
            {
                s.undo(motor, output);
                s.resting = true;
            }
        }
    }

    /// Handles one received byte at `t` (the model is already advanced to `t`).
    pub(super) fn receive(&mut self, t: f64, byte: u8) {
        let Some(byte) = self.faults.inject(t, byte, &self.shared) else {
            return;
        };
        match self.framer.push(t, byte) {
            Some(Framed::Packet(id, instruction, params)) => {
                self.packet(t, id, instruction, params)
            }
            Some(Framed::BadChecksum(id, instruction)) => self.event(
                t,
                format!(
                    "{} (ID {id}, instruction {instruction:#04x})",
                    bus_event::BAD_CHECKSUM
                ),
            ),
            None => {}
        }
    }

    /// The column of the servo answering to `id`, unless the silent fault has it.
    fn addressed(&mut self, t: f64, id: u8) -> Option<usize> {
        let i = self
            .servos
            .iter()
            .position(|s| s.as_ref().is_some_and(|s| s.id() == id))?;
        let config_id = self.servos[i].as_ref()?.config_id;
        if self.faults.silent(config_id, t, &self.shared) {
            return None;
        }
        Some(i)
    }

    fn packet(&mut self, t: f64, id: u8, instruction: u8, params: Vec<u8>) {
        if self.faults.start(t) {
            self.fire_timers(t);
        }
        self.shared.lock().record.packets.push(BusPacket {
            time_s: t,
            id,
            instruction,
            params: params.clone(),
        });
        if id == BROADCAST {
            if instruction == SYNC_WRITE {
                self.sync_write(t, &params);
            } else {
                self.event(
                    t,
                    format!(
                        "{} (broadcast instruction {instruction:#04x}, not acted on)",
                        bus_event::UNKNOWN
                    ),
                );
            }
            return;
        }
        let Some(i) = self.addressed(t, id) else {
            return;
        };
        match instruction {
            PING => self.reply(t, i, 0, &[]),
            READ => {
                let data = match params.as_slice() {
                    &[addr, len] => {
                        let sags = self.sags();
                        let droop = self.droop(i, &sags[i]);
                        let load = sags[i].load();
                        self.servos[i].as_mut().and_then(|s| {
                            s.refresh(droop, load);
                            s.read(addr, len)
                        })
                    }
                    _ => None,
                };
                match data {
                    Some(d) => self.reply(t, i, 0, &d),
                    None => self.reply(t, i, ERR_INSTRUCTION, &[]),
                }
            }
            WRITE => {
                let outcome = match params.split_first() {
                    Some((&addr, data)) => self.write(t, i, addr, data),
                    None => WriteOutcome::Invalid,
                };
                let err = match outcome {
                    WriteOutcome::Done(_) => 0,
                    WriteOutcome::Locked | WriteOutcome::Invalid => ERR_INSTRUCTION,
                };
                self.reply(t, i, err, &[]);
            }
            _ => self.event(
                t,
                format!(
                    "{} (ID {id}, instruction {instruction:#04x}, not answered)",
                    bus_event::UNKNOWN
                ),
            ),
        }
    }

    /// A write to column `i`, with its events.
    fn write(&mut self, t: f64, i: usize, addr: u8, data: &[u8]) -> WriteOutcome {
        let Some(s) = self.servos[i].as_mut() else {
            return WriteOutcome::Invalid;
        };
        let outcome = s.write(addr, data);
        let id = s.id();
        match outcome {
            WriteOutcome::Done(Some(on)) => {
                let name = if on {
                    bus_event::TORQUE_ON
                } else {
                    bus_event::TORQUE_OFF
                };
                self.event(t, format!("{name} (servo {id})"));
            }
            WriteOutcome::Locked => self.event(
                t,
                format!(
                    "{} (servo {id}, EEPROM address {addr} while Lock is 1)",
                    bus_event::LOCKED
                ),
            ),
            WriteOutcome::Done(None) | WriteOutcome::Invalid => {}
        }
        outcome
    }

    /// SYNC_WRITE: `addr, L, (id, L bytes)…`; no status.
    fn sync_write(&mut self, t: f64, params: &[u8]) {
        let (&[addr, len], rest) = params.split_at(params.len().min(2)) else {
            self.event(t, format!("{} (malformed sync write)", bus_event::UNKNOWN));
            return;
        };
        let chunk = usize::from(len) + 1;
        if len == 0 || rest.len() % chunk != 0 {
            self.event(t, format!("{} (malformed sync write)", bus_event::UNKNOWN));
            return;
        }
        for part in rest.chunks_exact(chunk) {
            let Some((&id, data)) = part.split_first() else {
                continue;
            };
            if let Some(i) = self.addressed(t, id) {
                self.write(t, i, addr, data);
            }
        }
    }

    /// Queues a status packet from column `i`.
    fn reply(&mut self, t: f64, i: usize, err: u8, params: &[u8]) {
        let Some(s) = self.servos[i].as_ref() else {
            return;
        };
        let id = self
            .faults
            .answer_id(s.config_id, t, &self.shared)
            .unwrap_or(s.id());
        // A read is at most the table's 86 bytes, so the length fits.
        let len = u8::try_from(params.len() + 2).unwrap_or(u8::MAX);
        let mut bytes = vec![0xFF, 0xFF, id, len, err | s.error_bits()];
        bytes.extend_from_slice(params);
        bytes.push(checksum(bytes.get(2..).unwrap_or(&[])));
        self.out.push((t, bytes));
    }
}
