//! The bus as the runner uses it: `rustypot`'s protocol handler (Feetech STS speaks
//! Dynamixel protocol 1) with each transaction retried, its bytes counted, its status
//! checked, and every failure named by servo and register.

use std::time::Duration;

use rustypot::{CommunicationErrorKind, DynamixelProtocolHandler};
use serialport::SerialPort;

/// What a failed bus transaction was, in words the fault and the log use.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BusError {
    /// No status packet came back in time, however often it was asked.
    #[error("servo {id} sent no status packet to {what} ({attempts} attempt(s))")]
    NoStatus {
        /// The servo's bus ID.
        id: u8,
        /// What was asked (`READ Present_Position`…).
        what: String,
        /// How many times it was asked.
        attempts: u32,
    },
    /// Status packets came back, but none that parsed: a wrong ID, a cut-short packet or
    /// a bad checksum, every time.
    #[error(
        "servo {id} answered {what} with no packet that parses ({reason}; {attempts} attempt(s)): a wrong ID or a garbled line"
    )]
    Garbled {
        /// The servo's bus ID.
        id: u8,
        /// What was asked.
        what: String,
        /// The last reason.
        reason: String,
        /// How many times it was asked.
        attempts: u32,
    },
    /// The servo answered with its error byte set.
    #[error("servo {id} reports {} (error byte {error:#04x}) to {what}", error_words(*.error))]
    Servo {
        /// The servo's bus ID.
        id: u8,
        /// What was asked.
        what: String,
        /// The error byte.
        error: u8,
    },
    /// A status packet came back for the servo, carrying another ID.
    #[error(
        "servo {id} answers as ID {answered}: two servos share an ID, or this one was renumbered"
    )]
    WrongId {
        /// The ID asked.
        id: u8,
        /// The ID its status packet carries.
        answered: u8,
    },
    /// The port itself failed: a write was refused, or the line hung up.
    #[error("the serial port failed during {what}: {reason}")]
    Port {
        /// What was being done.
        what: String,
        /// Why.
        reason: String,
    },
}

/// The STS error byte in words: bit 0 voltage, 1 the angle sensor, 2 temperature,
/// 3 current, 5 overload.
pub fn error_words(error: u8) -> String {
    let names = [
        (0x01, "an input voltage out of range"),
        (0x02, "an angle sensor fault"),
        (0x04, "overheating"),
        (0x08, "overcurrent"),
        (0x10, "error bit 4"),
        (0x20, "an overload (the servo is stalled or pushed)"),
        (0x40, "error bit 6"),
        (0x80, "error bit 7"),
    ];
    let set: Vec<&str> = names
        .iter()
        .filter(|(bit, _)| error & bit != 0)
        .map(|(_, n)| *n)
        .collect();
    if set.is_empty() {
        "no error".to_string()
    } else {
        set.join(" and ")
    }
}

/// The bytes of an instruction packet with `params` parameters: `FF FF ID LEN INSTR
/// PARAMS… CHK`.
const fn packet_len(params: usize) -> usize {
    6 + params
}

/// One failed attempt, classified.
enum Attempt {
    /// No status in time.
    Silent,
    /// A status that did not parse.
    Garbled(String),
    /// The port failed.
    Port(String),
}

fn classify(e: &(dyn std::error::Error + 'static)) -> Attempt {
    if let Some(io) = e.downcast_ref::<std::io::Error>() {
        return match io.kind() {
            std::io::ErrorKind::TimedOut
            | std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::Interrupted => Attempt::Silent,
            _ => Attempt::Port(io.to_string()),
        };
    }
    match e.downcast_ref::<CommunicationErrorKind>() {
        // rustypot's word for a write the port refused, or an input it could not flush.
        Some(CommunicationErrorKind::TimeoutError) => {
            Attempt::Port("the port refused the packet".to_string())
        }
        Some(k) => Attempt::Garbled(k.to_string()),
        None => Attempt::Garbled(e.to_string()),
    }
}

/// The bus: a serial port and the protocol handler, with the counts a run reports.
pub struct Bus<'a> {
    port: &'a mut dyn SerialPort,
    handler: DynamixelProtocolHandler,
    /// How many times a transaction is tried before its failure is a fault.
    attempts: u32,
    /// Bytes written to the port (packets the port took).
    pub bytes_sent: usize,
    /// Transactions that needed more than one attempt.
    pub retries: usize,
}

impl<'a> Bus<'a> {
    /// A bus on `port`, waiting `reply_timeout` for each status packet and trying each
    /// transaction `attempts` times (at least once).
    ///
    /// # Errors
    /// The port refused the timeout.
    pub fn new(
        port: &'a mut dyn SerialPort,
        reply_timeout: Duration,
        attempts: u32,
    ) -> Result<Bus<'a>, BusError> {
        port.set_timeout(reply_timeout)
            .map_err(|e| BusError::Port {
                what: "setting the reply timeout".to_string(),
                reason: e.to_string(),
            })?;
        Ok(Bus {
            port,
            handler: DynamixelProtocolHandler::v1(),
            attempts: attempts.max(1),
            bytes_sent: 0,
            retries: 0,
        })
    }

    /// Runs `f` up to `attempts` times; the status (data, error byte) of the first that
    /// succeeds, or the failure of the last.
    fn transact<T>(
        &mut self,
        id: u8,
        what: &dyn Fn() -> String,
        len: usize,
        mut f: impl FnMut(
            &DynamixelProtocolHandler,
            &mut dyn SerialPort,
        ) -> Result<(T, u8), Box<dyn std::error::Error>>,
    ) -> Result<T, BusError> {
        let mut last = Attempt::Silent;
        for attempt in 1..=self.attempts {
            let result = f(&self.handler, &mut *self.port);
            match result {
                Ok((value, error)) => {
                    self.bytes_sent += len;
                    if attempt > 1 {
                        self.retries += 1;
                    }
                    if error != 0 {
                        return Err(BusError::Servo {
                            id,
                            what: what(),
                            error,
                        });
                    }
                    return Ok(value);
                }
                Err(e) => {
                    last = classify(e.as_ref());
                    match &last {
                        // The packet left; what came back did not do.
                        Attempt::Silent | Attempt::Garbled(_) => self.bytes_sent += len,
                        Attempt::Port(reason) => {
                            return Err(BusError::Port {
                                what: what(),
                                reason: reason.clone(),
                            });
                        }
                    }
                }
            }
        }
        Err(match last {
            Attempt::Silent => BusError::NoStatus {
                id,
                what: what(),
                attempts: self.attempts,
            },
            Attempt::Garbled(reason) => BusError::Garbled {
                id,
                what: what(),
                reason,
                attempts: self.attempts,
            },
            Attempt::Port(reason) => BusError::Port {
                what: what(),
                reason,
            },
        })
    }

    /// PING: whether servo `id` answers.
    ///
    /// # Errors
    /// Silence after every attempt, a garbled answer, or the port failing.
    pub fn ping(&mut self, id: u8) -> Result<(), BusError> {
        let result = self.transact(id, &|| "PING".to_string(), packet_len(0), |h, p| {
            // rustypot's ping says only whether a status for `id` parsed: a `false` is
            // silence, unless the probe below finds a status with another ID.
            if h.ping(p, id)? {
                Ok(((), 0))
            } else {
                Err(Box::new(std::io::Error::from(std::io::ErrorKind::TimedOut)))
            }
        });
        match result {
            Err(BusError::NoStatus { .. }) => match self.answering_id(id) {
                Some(answered) => Err(BusError::WrongId { id, answered }),
                None => result,
            },
            other => other,
        }
    }

    /// Sends one PING to `id` by hand and returns the ID of a well-formed status packet
    /// that came back carrying another ID (protocol 1 parsers, rustypot's among them,
    /// drop such a packet as unparsable).
    fn answering_id(&mut self, id: u8) -> Option<u8> {
        let packet = [0xFF, 0xFF, id, 0x02, 0x01, !id.wrapping_add(3)];
        let mut buf = [0u8; 64];
        // Stale input first, as before every instruction.
        while self.port.bytes_to_read().is_ok_and(|n| n > 0) {
            if self.port.read(&mut buf).is_err() {
                break;
            }
        }
        self.port.write_all(&packet).ok()?;
        self.bytes_sent += packet.len();
        let mut got = Vec::new();
        let until = std::time::Instant::now() + self.port.timeout();
        while std::time::Instant::now() < until && got.len() < 256 {
            if let Ok(n) = self.port.read(&mut buf) {
                got.extend_from_slice(&buf[..n]);
            }
            // FF FF ID 02 ERR CHK with its checksum right and another ID.
            if let Some(w) = got.windows(6).find(|w| {
                w[0] == 0xFF
                    && w[1] == 0xFF
                    && w[3] == 0x02
                    && w[5] == !w[2].wrapping_add(2).wrapping_add(w[4])
            }) {
                return (w[2] != id).then_some(w[2]);
            }
        }
        None
    }

    /// READ of `len` bytes at `addr` from servo `id`.
    ///
    /// # Errors
    /// As [`Bus::ping`], and the servo's error byte set; a reply of the wrong length is
    /// garbled.
    pub fn read(&mut self, id: u8, addr: u8, len: u8, name: &str) -> Result<Vec<u8>, BusError> {
        let what = || format!("READ {name} (register {addr})");
        self.transact(id, &what, packet_len(2), |h, p| {
            let (data, error) = h.read_with_error(p, id, addr, len)?;
            if data.len() != usize::from(len) {
                return Err(Box::new(CommunicationErrorKind::ParsingError));
            }
            Ok((data, error.byte()))
        })
    }

    /// A two-byte register (little-endian).
    ///
    /// # Errors
    /// As [`Bus::read`].
    pub fn read_u16(&mut self, id: u8, addr: u8, name: &str) -> Result<u16, BusError> {
        let b = self.read(id, addr, 2, name)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    /// WRITE of `data` at `addr` to servo `id`, confirmed by its status packet.
    ///
    /// # Errors
    /// As [`Bus::read`].
    pub fn write(&mut self, id: u8, addr: u8, data: &[u8], name: &str) -> Result<(), BusError> {
        let what = || format!("WRITE {name} (register {addr})");
        self.transact(id, &what, packet_len(1 + data.len()), |h, p| {
            let error = h.write_with_error(p, id, addr, data)?;
            Ok(((), error.byte()))
        })
    }

    /// SYNC_WRITE of one value of `L` bytes to each of `ids` at `addr` (no status packet
    /// comes back: what it did is seen by reading back).
    ///
    /// # Errors
    /// The port refused the packet.
    pub fn sync_write(
        &mut self,
        ids: &[u8],
        addr: u8,
        values: &[Vec<u8>],
        name: &str,
    ) -> Result<(), BusError> {
        let per = values.first().map_or(0, Vec::len);
        let len = packet_len(2 + ids.len() * (1 + per));
        if ids.is_empty() {
            return Ok(());
        }
        match self.handler.sync_write(&mut *self.port, ids, addr, values) {
            Ok(()) => {
                self.bytes_sent += len;
                Ok(())
            }
            Err(e) => Err(BusError::Port {
                what: format!("SYNC_WRITE {name} (register {addr})"),
                reason: match classify(e.as_ref()) {
                    Attempt::Port(r) | Attempt::Garbled(r) => r,
                    Attempt::Silent => "the write timed out".to_string(),
                },
            }),
        }
    }

    /// SYNC_WRITE of a two-byte value to each servo.
    ///
    /// # Errors
    /// As [`Bus::sync_write`].
    pub fn sync_write_u16(
        &mut self,
        ids: &[u8],
        addr: u8,
        values: &[u16],
        name: &str,
    ) -> Result<(), BusError> {
        let data: Vec<Vec<u8>> = values.iter().map(|v| v.to_le_bytes().to_vec()).collect();
        self.sync_write(ids, addr, &data, name)
    }

    /// SYNC_WRITE of a one-byte value to each servo.
    ///
    /// # Errors
    /// As [`Bus::sync_write`].
    pub fn sync_write_u8(
        &mut self,
        ids: &[u8],
        addr: u8,
        value: u8,
        name: &str,
    ) -> Result<(), BusError> {
        let data = vec![vec![value]; ids.len()];
        self.sync_write(ids, addr, &data, name)
    }
}
