//! The standalone arm's generic controller (Mini SSC style): raw `255 s p` bytes.

/// What a run over SSC cannot see, as `run` says it before it starts.
pub const NO_READ_BACK: &str = "SSC has no read-back: dropped bytes, a silent or \
unplugged controller and servos that do not follow go undetected; only failed writes and \
interrupts stop this run (each then sends servo power off, 255 12 0)";

/// The sync byte that starts every command.
pub const SYNC: u8 = 255;

/// `255 s p`: servo `s` (0–7) to position `p` (0–254; 255 would read as a sync byte).
pub fn position(servo: u8, position: u8) -> [u8; 3] {
    [SYNC, servo, position.min(254)]
}

/// `255 12 1` / `255 12 0`: servo power on or off.
pub fn power(on: bool) -> [u8; 3] {
    [SYNC, 12, u8::from(on)]
}

/// `255 128`: ask for the version (the reply is ASCII, then CR LF).
pub const VERSION: [u8; 2] = [SYNC, 128];

/// A command the SSC controller decodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SscCommand {
    /// Servo to position.
    Position {
        /// Servo 0–7.
        servo: u8,
        /// Position \[ticks\].
        position: u8,
    },
    /// Power on or off.
    Power(bool),
    /// Version request.
    Version,
    /// Digital inputs request.
    Inputs,
}

/// A streaming decoder of SSC commands (for the emulator); resyncs on 255.
#[derive(Debug, Default)]
pub struct SscDecoder {
    buf: Vec<u8>,
}

impl SscDecoder {
    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete command, if one is buffered.
    pub fn next_command(&mut self) -> Option<SscCommand> {
        loop {
            let start = self.buf.iter().position(|&b| b == SYNC)?;
            self.buf.drain(..start);
            let b1 = *self.buf.get(1)?;
            match b1 {
                128 => {
                    self.buf.drain(..2);
                    return Some(SscCommand::Version);
                }
                133 => {
                    self.buf.drain(..2);
                    return Some(SscCommand::Inputs);
                }
                SYNC => {
                    self.buf.drain(..1);
                }
                _ => {
                    let b2 = *self.buf.get(2)?;
                    if b2 == SYNC {
                        // A sync where an argument should be: the command was cut.
                        self.buf.drain(..2);
                        continue;
                    }
                    self.buf.drain(..3);
                    return Some(match b1 {
                        12 => SscCommand::Power(b2 != 0),
                        s if s <= 7 => SscCommand::Position {
                            servo: s,
                            position: b2,
                        },
                        _ => continue,
                    });
                }
            }
        }
    }
}
