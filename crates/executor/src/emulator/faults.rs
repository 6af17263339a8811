//! Fault injection: what can go wrong on the line and in the controller, and a small seeded
//! random number generator to decide when it does.

use super::{Recorder, event};

/// Faults the emulator injects. The default is a healthy line and controller.
///
/// Rates are probabilities per received byte, in `[0, 1]`; times are seconds counted from
/// the connection's start (ARCOS: the OPEN command; SSC, which has no OPEN: the first
/// decoded command). Each kind records an event in [`super::Record::events`] the first
/// time it acts.
#[derive(Clone, Debug, Default)]
pub struct Faults {
    /// Seed of the random number generator that decides which bytes are dropped or
    /// corrupted (the same seed and the same bytes give the same faults).
    pub seed: u64,
    /// Probability per received byte of dropping it.
    pub drop_rate: f64,
    /// Probability per received byte of flipping one random bit of it.
    pub corrupt_rate: f64,
    /// Every reply (sync echoes, ARMINFO, status packets, SSC text) leaves this much later
    /// \[ms\].
    pub reply_delay_ms: u64,
    /// From OPEN: after this many seconds the controller sends nothing at all and ignores
    /// every command (they are still decoded and recorded, but not acted on, and they no
    /// longer feed the watchdog).
    pub stop_answering_after_s: Option<f64>,
    /// From OPEN: after this many seconds the emulator closes its side of the
    /// pseudo-terminal; the client sees EOF, EIO or a hang-up.
    pub disconnect_after_s: Option<f64>,
    /// `(joint 1–6, ticks)`: the ARCOS status reports that joint off by that many ticks
    /// (saturating at 0 and 255); the true position is unchanged. The SSC controller has
    /// no read-back, so this has no effect there.
    pub position_offset: Option<(u8, i16)>,
}

impl Faults {
    /// Checks the values: rates in `[0, 1]`, times finite and not negative, the offset's
    /// joint in 1–6. The messages say what the value means, not how the field is spelt
    /// (a command line names its own flags).
    pub(crate) fn validate(&self) -> Result<(), String> {
        for (what, rate) in [
            ("the probability of dropping a byte", self.drop_rate),
            ("the probability of corrupting a byte", self.corrupt_rate),
        ] {
            if !(0.0..=1.0).contains(&rate) {
                return Err(format!("{what} must lie in [0, 1], got {rate:?}"));
            }
        }
        for (what, time) in [
            (
                "the time after which the controller stops answering",
                self.stop_answering_after_s,
            ),
            (
                "the time after which the line hangs up",
                self.disconnect_after_s,
            ),
        ] {
            if let Some(t) = time
                && !(t.is_finite() && t >= 0.0)
            {
                return Err(format!(
                    "{what} must be a finite number of seconds ≥ 0, got {t:?}"
                ));
            }
        }
        if let Some((joint, _)) = self.position_offset
            && !(1..=6).contains(&joint)
        {
            return Err(format!(
                "the joint whose position is reported off must be 1–6, got {joint}"
            ));
        }
        Ok(())
    }
}

/// SplitMix64: a tiny, fast, seedable generator (good enough to pick faulty bytes).
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub(crate) fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)`.
    pub(crate) fn next_f64(&mut self) -> f64 {
        // 53 random bits → the f64 mantissa; exact.
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Applies [`Faults`] and remembers which kinds have acted (to record each one once).
#[derive(Debug)]
pub(crate) struct FaultInjector {
    faults: Faults,
    rng: SplitMix64,
    dropped: bool,
    corrupted: bool,
    delayed: bool,
    offset: bool,
}

impl FaultInjector {
    /// An injector for a set of faults.
    pub(crate) fn new(faults: Faults) -> FaultInjector {
        let rng = SplitMix64::new(faults.seed);
        FaultInjector {
            faults,
            rng,
            dropped: false,
            corrupted: false,
            delayed: false,
            offset: false,
        }
    }

    /// The faults injected.
    pub(crate) fn faults(&self) -> &Faults {
        &self.faults
    }

    /// A received byte as the controller sees it at time `t`: dropped (`None`), with one
    /// bit flipped, or intact.
    pub(crate) fn incoming(&mut self, t: f64, byte: u8, rec: &Recorder) -> Option<u8> {
        if self.faults.drop_rate > 0.0 && self.rng.next_f64() < self.faults.drop_rate {
            if !self.dropped {
                self.dropped = true;
                rec.event(
                    t,
                    format!("{} (first dropped byte {byte:#04x})", event::FAULT_DROP),
                );
            }
            return None;
        }
        if self.faults.corrupt_rate > 0.0 && self.rng.next_f64() < self.faults.corrupt_rate {
            let bit = self.rng.next_u64() % 8;
            let bad = byte ^ (1u8 << bit);
            if !self.corrupted {
                self.corrupted = true;
                rec.event(
                    t,
                    format!(
                        "{} (first corrupted byte {byte:#04x} -> {bad:#04x})",
                        event::FAULT_CORRUPT
                    ),
                );
            }
            return Some(bad);
        }
        Some(byte)
    }

    /// When a reply produced at time `t` leaves.
    pub(crate) fn reply_time(&mut self, t: f64, rec: &Recorder) -> f64 {
        let delay = self.faults.reply_delay_ms;
        if delay == 0 {
            return t;
        }
        if !self.delayed {
            self.delayed = true;
            rec.event(t, format!("{} ({delay} ms)", event::FAULT_REPLY_DELAY));
        }
        t + delay as f64 / 1000.0
    }

    /// The positions the status reports for the true positions.
    pub(crate) fn reported(&mut self, t: f64, positions: [u8; 6], rec: &Recorder) -> [u8; 6] {
        let Some((joint, ticks)) = self.faults.position_offset else {
            return positions;
        };
        let mut out = positions;
        let i = usize::from(joint.clamp(1, 6) - 1);
        let shifted = (i32::from(positions[i]) + i32::from(ticks)).clamp(0, 255);
        // Clamped into 0..=255 just above.
        out[i] = u8::try_from(shifted).unwrap_or(u8::MAX);
        if !self.offset {
            self.offset = true;
            rec.event(
                t,
                format!(
                    "{} (joint {joint} reported {:+} ticks off)",
                    event::FAULT_POSITION_OFFSET,
                    ticks
                ),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_is_seeded_and_uniform() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        assert_eq!(a.next_u64(), b.next_u64());
        let mut r = SplitMix64::new(1);
        let n = 10_000;
        let mean = (0..n).map(|_| r.next_f64()).sum::<f64>() / f64::from(n);
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
    }

    #[test]
    fn validate_rejects_bad_values() {
        let bad = Faults {
            drop_rate: 1.5,
            ..Faults::default()
        };
        assert!(bad.validate().is_err());
        // Messages name what the value means, never the field.
        let bad = Faults {
            stop_answering_after_s: Some(f64::INFINITY),
            ..Faults::default()
        };
        let e = bad.validate().err().unwrap_or_default();
        assert!(e.contains("stops answering") && !e.contains('_'), "{e}");
        let bad = Faults {
            position_offset: Some((7, 1)),
            ..Faults::default()
        };
        assert!(bad.validate().is_err());
        assert!(Faults::default().validate().is_ok());
    }
}
