//! What the emulator records: the packets, the events, the trace, and the writes read
//! out of the packets.

use super::frame::{BROADCAST, SYNC_WRITE, WRITE};
use crate::feetech::registers as reg;

/// A packet with a good checksum, acted on or not.
#[derive(Clone, Debug, PartialEq)]
pub struct BusPacket {
    /// When its last byte arrived \[s since start\].
    pub time_s: f64,
    /// The ID it was sent to (0xFE: broadcast).
    pub id: u8,
    /// The instruction.
    pub instruction: u8,
    /// The parameters.
    pub params: Vec<u8>,
}

/// The servos at one moment, in column order (an absent servo: 0, 0, off).
#[derive(Clone, Debug, PartialEq)]
pub struct BusSample {
    /// When \[s since start\].
    pub time_s: f64,
    /// What Present_Position reads \[ticks\].
    pub present: [u16; 6],
    /// The goal registers \[ticks\].
    pub goal: [u16; 6],
    /// Whether each torque is on.
    pub torque: [bool; 6],
}

/// Everything the emulator recorded, in time order.
#[derive(Clone, Debug, Default)]
pub struct BusRecord {
    /// Every packet with a good checksum.
    pub packets: Vec<BusPacket>,
    /// Events `(time [s], text)`; texts start with a name of [`bus_event`](super::bus_event).
    pub events: Vec<(f64, String)>,
    /// The servos every [`SAMPLE_PERIOD_S`](super::SAMPLE_PERIOD_S) while the thread ran (at most [`TRACE_CAP`](super::TRACE_CAP)).
    pub trace: Vec<BusSample>,
}

/// The bytes a write of `[addr, addr + data.len())` puts at `reg`… (`width` bytes), if it
/// covers them all.
fn written(addr: u8, data: &[u8], register: u8, width: usize) -> Option<&[u8]> {
    let from = usize::from(register).checked_sub(usize::from(addr))?;
    data.get(from..from + width)
}

impl BusRecord {
    /// The time of the first event whose text starts with `name`.
    pub fn event_time(&self, name: &str) -> Option<f64> {
        self.events
            .iter()
            .find(|(_, e)| e.starts_with(name))
            .map(|&(t, _)| t)
    }

    /// Every `(addr, id, data)` written, by WRITE and SYNC_WRITE, with its time.
    fn writes(&self) -> Vec<(f64, u8, u8, &[u8])> {
        let mut out = Vec::new();
        for p in &self.packets {
            match (p.id, p.instruction, p.params.as_slice()) {
                (BROADCAST, SYNC_WRITE, [addr, len, rest @ ..]) if *len > 0 => {
                    let chunk = usize::from(*len) + 1;
                    if rest.len() % chunk != 0 {
                        continue;
                    }
                    for part in rest.chunks_exact(chunk) {
                        if let Some((&id, data)) = part.split_first() {
                            out.push((p.time_s, id, *addr, data));
                        }
                    }
                }
                (id, WRITE, [addr, data @ ..]) if id != BROADCAST => {
                    out.push((p.time_s, id, *addr, data));
                }
                _ => {}
            }
        }
        out
    }

    /// Every goal sent `(time [s], id, goal [ticks])`: WRITE and SYNC_WRITE packets that
    /// cover Goal_Position, as sent (before clipping; whether the servo took it or not).
    pub fn goal_writes(&self) -> Vec<(f64, u8, u16)> {
        self.writes()
            .into_iter()
            .filter_map(|(t, id, addr, data)| {
                let b = written(addr, data, reg::GOAL_POSITION, 2)?;
                Some((t, id, u16::from_le_bytes([*b.first()?, *b.get(1)?])))
            })
            .collect()
    }

    /// Every Torque_Enable value sent `(time [s], id, value)`, as [`Self::goal_writes`].
    pub fn torque_writes(&self) -> Vec<(f64, u8, u8)> {
        self.writes()
            .into_iter()
            .filter_map(|(t, id, addr, data)| {
                Some((t, id, *written(addr, data, reg::TORQUE_ENABLE, 1)?.first()?))
            })
            .collect()
    }
}
