//! Applying [`BusFaults`]: the line faults per received byte, and the per-servo faults
//! from their times (counted from the first packet with a good checksum). Each kind
//! records its event the first time it acts.

use super::super::faults::SplitMix64;
use super::bus::SharedHandle;
use super::{BusFaults, bus_event};

/// Which faults have recorded their event.
#[derive(Debug, Default)]
struct Acted {
    drop: bool,
    corrupt: bool,
    silent: bool,
    stall: bool,
    wrong_id: bool,
    disconnect: bool,
}

/// The timer faults that fired.
#[derive(Debug, Default)]
pub(super) struct Due {
    /// The servo (configured ID) that stalls now.
    pub(super) stall: Option<u8>,
    /// The line hangs up now.
    pub(super) disconnect: bool,
}

/// The faults, their generator and what has acted.
#[derive(Debug)]
pub(super) struct Injector {
    faults: BusFaults,
    rng: SplitMix64,
    acted: Acted,
    /// The first packet's time: fault times count from it.
    epoch: Option<f64>,
}

impl Injector {
    pub(super) fn new(faults: BusFaults) -> Injector {
        let rng = SplitMix64::new(faults.seed);
        Injector {
            faults,
            rng,
            acted: Acted::default(),
            epoch: None,
        }
    }

    /// Notes a packet at `t`; `true` for the first (the fault clock starts).
    pub(super) fn start(&mut self, t: f64) -> bool {
        let first = self.epoch.is_none();
        self.epoch.get_or_insert(t);
        first
    }

    fn at(&self, after: f64) -> Option<f64> {
        Some(self.epoch? + after)
    }

    /// The earliest fault timer still to fire.
    pub(super) fn next_timer(&self) -> Option<f64> {
        let stall = self
            .faults
            .stall
            .and_then(|(_, a)| self.at(a))
            .filter(|_| !self.acted.stall);
        let disconnect = self
            .faults
            .disconnect_after_s
            .and_then(|a| self.at(a))
            .filter(|_| !self.acted.disconnect);
        match (stall, disconnect) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The timer faults due at `t` (each fires once), with their events.
    pub(super) fn due(&mut self, t: f64, rec: &SharedHandle) -> Due {
        let mut due = Due::default();
        if let Some((id, after)) = self.faults.stall
            && !self.acted.stall
            && self.at(after).is_some_and(|s| s <= t)
        {
            self.acted.stall = true;
            due.stall = Some(id);
            rec.event(t, format!("{} (servo {id})", bus_event::FAULT_STALL));
        }
        if let Some(after) = self.faults.disconnect_after_s
            && !self.acted.disconnect
            && self.at(after).is_some_and(|d| d <= t)
        {
            self.acted.disconnect = true;
            due.disconnect = true;
            rec.event(t, bus_event::FAULT_DISCONNECT);
        }
        due
    }

    /// A received byte after the line faults: dropped (`None`), a bit flipped, or intact.
    pub(super) fn inject(&mut self, t: f64, byte: u8, rec: &SharedHandle) -> Option<u8> {
        if self.faults.drop_rate > 0.0 && self.rng.next_f64() < self.faults.drop_rate {
            if !self.acted.drop {
                self.acted.drop = true;
                rec.event(
                    t,
                    format!("{} (first dropped byte {byte:#04x})", bus_event::FAULT_DROP),
                );
            }
            return None;
        }
        if self.faults.corrupt_rate > 0.0 && self.rng.next_f64() < self.faults.corrupt_rate {
            let bad = byte ^ (1u8 << (self.rng.next_u64() % 8));
            if !self.acted.corrupt {
                self.acted.corrupt = true;
                rec.event(
                    t,
                    format!(
                        "{} (first corrupted byte {byte:#04x} -> {bad:#04x})",
                        bus_event::FAULT_CORRUPT
                    ),
                );
            }
            return Some(bad);
        }
        Some(byte)
    }

    /// Whether the servo configured as `id` ignores a packet at `t`.
    pub(super) fn silent(&mut self, id: u8, t: f64, rec: &SharedHandle) -> bool {
        let Some((silent, after)) = self.faults.silent else {
            return false;
        };
        if silent != id || !self.at(after).is_some_and(|s| t >= s) {
            return false;
        }
        if !self.acted.silent {
            self.acted.silent = true;
            rec.event(t, format!("{} (servo {silent})", bus_event::FAULT_SILENT));
        }
        true
    }

    /// The ID the servo configured as `id` puts in a status packet at `t`, if the wrong-ID
    /// fault has it.
    pub(super) fn answer_id(&mut self, id: u8, t: f64, rec: &SharedHandle) -> Option<u8> {
        let (wrong, answers_as) = self.faults.wrong_id.filter(|&(w, _)| w == id)?;
        if !self.acted.wrong_id {
            self.acted.wrong_id = true;
            rec.event(
                t,
                format!(
                    "{} (servo {wrong} answers as {answers_as})",
                    bus_event::FAULT_WRONG_ID
                ),
            );
        }
        Some(answers_as)
    }
}
