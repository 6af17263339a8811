//! The serial line: its byte time, and opening a port.

use std::time::Duration;

/// Default line speed \[baud\] of both controllers.
pub const DEFAULT_BAUD: u32 = 9600;

/// Time to send `bytes` bytes at `baud` with 8N1 framing (10 bits a byte) \[s\].
pub fn transmit_time_s(bytes: usize, baud: u32) -> f64 {
    bytes as f64 * 10.0 / f64::from(baud.max(1))
}

/// Opens a serial port raw 8N1, no flow control, with a short read timeout.
pub fn open(path: &str, baud: u32) -> serialport::Result<Box<dyn serialport::SerialPort>> {
    serialport::new(path, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(Duration::from_millis(1))
        .open()
}

/// The line speeds the controllers can be set to \[baud\]: the robot's HOSTBAUD goes up
/// to 115 200; below 300 a six-joint update takes longer than the servers' status period
/// many times over.
pub const BAUD_RANGE: std::ops::RangeInclusive<u32> = 300..=115_200;

/// Writes `bytes` and flushes; returns how many bytes the port accepted, and why it
/// stopped accepting them if it did. A dead link accepts nothing: the count is what
/// really left this process, whatever the caller meant to send.
pub fn write_counted(port: &mut dyn std::io::Write, bytes: &[u8]) -> (usize, std::io::Result<()>) {
    let mut n = 0;
    while n < bytes.len() {
        match port.write(&bytes[n..]) {
            Ok(0) => {
                return (
                    n,
                    Err(std::io::Error::new(
                        std::io::ErrorKind::WriteZero,
                        "the port accepted no more bytes",
                    )),
                );
            }
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return (n, Err(e)),
        }
    }
    (n, port.flush())
}
