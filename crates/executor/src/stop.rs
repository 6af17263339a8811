//! Every way out of a run stops the arm: what is sent under each protocol, and a record of
//! what the port really accepted (a dead link accepts nothing, and the log says so).
//!
//! | way out | ARCOS | SSC |
//! |---|---|---|
//! | interrupt (Ctrl-C, SIGTERM, SIGHUP) | ARM_STOP all, ARM_POWER 0, CLOSE | servo power off |
//! | any other fault once connected | ARM_STOP all, CLOSE | servo power off |
//! | a program or options refused | nothing | nothing |
//!
//! A chain arm's Feetech bus never cuts torque (an SO-101 falls without it): every way out
//! holds the arm, goal = present, confirmed by reading the goals back
//! ([`crate::feetech::run`]), and reports it as a [`StopOutcome`] too.
//!
//! Once a fault is seen no further position is sent; the stop goes after the last one, so
//! the controller holds no target the program did not reach. SSC power off is `255 12 0`
//! (protocol notes §2): its first byte is the sync byte, so it is decoded whole even after
//! a position command cut short by the fault.

use crate::arcos::{ALL_JOINTS, Command};
use crate::link::write_counted;
use crate::run::Fault;
use crate::ssc;

/// One command of a stop sequence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopCommand {
    /// What it is, as the log says it.
    pub name: &'static str,
    /// Its bytes.
    pub bytes: Vec<u8>,
}

/// The ARCOS stop sequence after `fault`: ARM_STOP to every joint, ARM_POWER 0 when the
/// run was interrupted, CLOSE.
pub fn arcos_sequence(fault: &Fault) -> Vec<StopCommand> {
    let mut out = vec![StopCommand {
        name: "ARM_STOP all",
        bytes: Command::ArmStop(ALL_JOINTS).encode(),
    }];
    if matches!(fault, Fault::Interrupted) {
        out.push(StopCommand {
            name: "ARM_POWER 0",
            bytes: Command::ArmPower(false).encode(),
        });
    }
    out.push(StopCommand {
        name: "CLOSE",
        bytes: Command::Close.encode(),
    });
    out
}

/// The SSC stop sequence after any fault: servo power off (`255 12 0`).
pub fn ssc_sequence() -> Vec<StopCommand> {
    vec![StopCommand {
        name: "servo power off (255 12 0)",
        bytes: ssc::power(false).to_vec(),
    }]
}

/// A command of a stop sequence that the port did not take whole.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopFailure {
    /// The command.
    pub name: String,
    /// Bytes of it the port accepted.
    pub accepted: usize,
    /// Bytes in it.
    pub len: usize,
    /// Why the port refused the rest.
    pub reason: String,
}

/// What a stop sequence wrote.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StopOutcome {
    /// The commands the port accepted whole, in order.
    pub sent: Vec<String>,
    /// The first command the port did not take whole, if any.
    pub failed: Option<StopFailure>,
    /// The commands not tried after that failure.
    pub not_tried: Vec<String>,
    /// Bytes the port accepted in all.
    pub bytes: usize,
}

impl StopOutcome {
    /// Whether every command of the sequence was accepted whole.
    pub fn complete(&self) -> bool {
        self.failed.is_none()
    }
}

impl std::fmt::Display for StopOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.failed, self.sent.is_empty()) {
            (None, true) => f.write_str("nothing sent"),
            (None, false) => write!(
                f,
                "sent {} ({} bytes accepted by the port)",
                self.sent.join(", "),
                self.bytes
            ),
            (Some(e), _) => {
                if !self.sent.is_empty() {
                    write!(f, "sent {}; ", self.sent.join(", "))?;
                }
                if e.len == 0 {
                    // A step that is not a packet of its own (a bus hold's read-back).
                    write!(f, "could not send {}: {}", e.name, e.reason)?;
                } else {
                    write!(
                        f,
                        "could not send {} ({} of {} bytes accepted: {})",
                        e.name, e.accepted, e.len, e.reason
                    )?;
                }
                if !self.not_tried.is_empty() {
                    write!(f, "; not tried: {}", self.not_tried.join(", "))?;
                }
                if self.sent.is_empty() {
                    f.write_str("; the stop did not reach the controller")?;
                }
                Ok(())
            }
        }
    }
}

/// Writes `sequence` to `port` in order, up to the first command the port does not take
/// whole; returns what was accepted.
pub(crate) fn send(port: &mut dyn std::io::Write, sequence: Vec<StopCommand>) -> StopOutcome {
    let mut out = StopOutcome::default();
    for c in sequence {
        if out.failed.is_some() {
            out.not_tried.push(c.name.to_string());
            continue;
        }
        let (n, result) = write_counted(port, &c.bytes);
        out.bytes += n;
        match result {
            Ok(()) => out.sent.push(c.name.to_string()),
            Err(e) => {
                out.failed = Some(StopFailure {
                    name: c.name.to_string(),
                    accepted: n,
                    len: c.bytes.len(),
                    reason: e.to_string(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A port that accepts `room` bytes, then fails.
    struct Narrow {
        room: usize,
        got: Vec<u8>,
    }

    impl std::io::Write for Narrow {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.room == 0 {
                return Err(std::io::Error::other("hung up"));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            self.got.extend_from_slice(&buf[..n]);
            Ok(n)
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_dead_port_is_reported_as_not_stopped() {
        let mut port = Narrow {
            room: 0,
            got: Vec::new(),
        };
        let out = send(&mut port, arcos_sequence(&Fault::Interrupted));
        assert!(!out.complete());
        assert!(out.sent.is_empty());
        assert_eq!(out.bytes, 0);
        assert_eq!(out.not_tried, ["ARM_POWER 0", "CLOSE"]);
        let text = out.to_string();
        assert!(
            text.contains("could not send ARM_STOP all (0 of 9 bytes"),
            "{text}"
        );
        assert!(text.contains("did not reach the controller"), "{text}");
    }

    #[test]
    fn a_port_that_dies_mid_sequence_is_reported_byte_for_byte() {
        // ARM_STOP (9 bytes) whole, then 4 bytes of ARM_POWER 0.
        let mut port = Narrow {
            room: 13,
            got: Vec::new(),
        };
        let out = send(&mut port, arcos_sequence(&Fault::Interrupted));
        assert_eq!(out.sent, ["ARM_STOP all"]);
        assert_eq!(out.bytes, 13);
        assert_eq!(port.got.len(), 13);
        let e = out.failed.clone().unwrap_or_else(|| panic!("no failure"));
        assert_eq!((e.name.as_str(), e.accepted, e.len), ("ARM_POWER 0", 4, 9));
        assert_eq!(out.not_tried, ["CLOSE"]);
        let text = out.to_string();
        assert!(
            text.starts_with("sent ARM_STOP all; could not send ARM_POWER 0 (4 of 9"),
            "{text}"
        );
    }

    #[test]
    fn a_healthy_port_takes_the_whole_sequence() {
        let mut port = Narrow {
            room: usize::MAX,
            got: Vec::new(),
        };
        let out = send(&mut port, ssc_sequence());
        assert!(out.complete());
        assert_eq!(port.got, [255, 12, 0]);
        assert_eq!(out.bytes, 3);
        // A fault other than an interrupt stops the ARCOS joints without powering down.
        let names: Vec<_> = arcos_sequence(&Fault::StatusTimeout(1.0))
            .iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names, ["ARM_STOP all", "CLOSE"]);
    }
}
