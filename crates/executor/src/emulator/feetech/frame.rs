//! Framing: `FF FF ID LEN INSTR PARAMS… CHK` out of a byte stream, and the checksum.

/// The broadcast ID.
pub(super) const BROADCAST: u8 = 0xFE;
/// PING.
pub(super) const PING: u8 = 0x01;
/// READ.
pub(super) const READ: u8 = 0x02;
/// WRITE.
pub(super) const WRITE: u8 = 0x03;
/// SYNC_WRITE.
pub(super) const SYNC_WRITE: u8 = 0x83;
/// A packet whose bytes come further apart than this is abandoned \[s\] (as a servo's
/// receive timeout does), so a lost byte costs one packet and not the next one too.
pub(super) const PACKET_GAP_S: f64 = 0.005;

/// The packet checksum: the complement of the byte sum.
pub(super) fn checksum(bytes: &[u8]) -> u8 {
    !bytes.iter().fold(0u8, |a, &b| a.wrapping_add(b))
}

/// What the framer made of a byte.
#[derive(Debug)]
pub(super) enum Framed {
    /// A complete packet with a good checksum: `(id, instruction, params)`.
    Packet(u8, u8, Vec<u8>),
    /// A complete packet whose checksum is wrong: `(id, instruction)`.
    BadChecksum(u8, u8),
}

/// Frames `FF FF ID LEN INSTR PARAMS… CHK` from a byte stream.
#[derive(Debug, Default)]
pub(super) struct Framer {
    buf: Vec<u8>,
    last: f64,
}

impl Framer {
    pub(super) fn push(&mut self, t: f64, b: u8) -> Option<Framed> {
        if !self.buf.is_empty() && t - self.last > PACKET_GAP_S {
            self.buf.clear();
        }
        self.last = t;
        match self.buf.len() {
            0 | 1 => {
                if b == 0xFF {
                    self.buf.push(b);
                } else {
                    self.buf.clear();
                }
                None
            }
            // A third 0xFF is still the header (an ID is never 0xFF).
            2 => {
                if b != 0xFF {
                    self.buf.push(b);
                }
                None
            }
            3 => {
                if b < 2 {
                    self.buf.clear();
                } else {
                    self.buf.push(b);
                }
                None
            }
            _ => {
                self.buf.push(b);
                let len = usize::from(*self.buf.get(3)?);
                if self.buf.len() < 4 + len {
                    return None;
                }
                let packet = std::mem::take(&mut self.buf);
                let (&chk, body) = packet.split_last()?;
                let id = *body.get(2)?;
                let instruction = *body.get(4)?;
                if checksum(body.get(2..)?) != chk {
                    return Some(Framed::BadChecksum(id, instruction));
                }
                Some(Framed::Packet(id, instruction, body.get(5..)?.to_vec()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framer_finds_packets_and_resyncs() {
        let mut f = Framer::default();
        let mut got = Vec::new();
        let bytes = [
            0x00, 0xFF, 0x12, 0xFF, 0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB, 0xFF, 0xFF, 0x01, 0x02,
            0x01, 0xFA,
        ];
        for b in bytes {
            if let Some(p) = f.push(0.0, b) {
                got.push(p);
            }
        }
        assert!(matches!(got.first(), Some(Framed::Packet(1, 1, p)) if p.is_empty()));
        assert!(matches!(got.get(1), Some(Framed::BadChecksum(1, 1))));
        // A gap abandons a packet cut short.
        assert!(f.push(1.0, 0xFF).is_none());
        assert!(f.push(1.0, 0xFF).is_none());
        assert!(f.push(1.0, 0x01).is_none());
        let mut late = None;
        for b in [0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB] {
            late = f.push(2.0, b);
        }
        assert!(matches!(late, Some(Framed::Packet(1, 1, _))));
    }
}
