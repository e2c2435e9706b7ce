//! `candump -L` log lines: `(1700000000.000000) can0 123#DEADBEEF`, one per frame, sent and received.
//! Error frames use the 8-digit form `20000040#0000000000000000` as candump writes them.

use crate::protocol::Frame;
use std::io::{self, Write};
use std::time::Duration;

/// CAN error-frame flag in a SocketCAN id.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;
/// Error class bit: the controller went bus-off.
pub const CAN_ERR_BUSOFF: u32 = 0x0000_0040;
/// Error class bit: controller problems (warning / passive levels).
pub const CAN_ERR_CRTL: u32 = 0x0000_0004;

/// Writes log lines; timestamps are `epoch + t` where `t` is the playback clock.
pub struct CandumpWriter<W: Write> {
    out: W,
    iface: String,
    epoch: Duration,
}

impl<W: Write> CandumpWriter<W> {
    pub fn new(out: W, iface: &str, epoch: Duration) -> Self {
        CandumpWriter { out, iface: iface.to_string(), epoch }
    }

    pub fn frame(&mut self, t: Duration, f: &Frame) -> io::Result<()> {
        let ts = self.epoch + t;
        write!(self.out, "({}.{:06}) {} {:03X}#", ts.as_secs(), ts.subsec_micros(), self.iface, f.id)?;
        for b in f.payload() {
            write!(self.out, "{b:02X}")?;
        }
        writeln!(self.out)
    }

    pub fn error_frame(&mut self, t: Duration, can_id: u32, data: &[u8; 8]) -> io::Result<()> {
        let ts = self.epoch + t;
        write!(self.out, "({}.{:06}) {} {:08X}#", ts.as_secs(), ts.subsec_micros(), self.iface, can_id | CAN_ERR_FLAG)?;
        for b in data {
            write!(self.out, "{b:02X}")?;
        }
        writeln!(self.out)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

/// One parsed log line.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub time: f64,
    pub iface: String,
    /// Full SocketCAN id (error flag included for error frames).
    pub can_id: u32,
    pub data: Vec<u8>,
}

impl LogLine {
    pub fn is_error(&self) -> bool {
        self.can_id & CAN_ERR_FLAG != 0
    }

    pub fn frame(&self) -> Option<Frame> {
        (!self.is_error() && self.can_id < 0x800 && self.data.len() <= 8)
            .then(|| Frame::new(self.can_id as u16, &self.data))
    }
}

/// Parses one `candump -L` line.
pub fn parse_line(line: &str) -> Option<LogLine> {
    let line = line.trim();
    let rest = line.strip_prefix('(')?;
    let (ts, rest) = rest.split_once(')')?;
    let mut parts = rest.split_whitespace();
    let iface = parts.next()?.to_string();
    let (id, data) = parts.next()?.split_once('#')?;
    let can_id = u32::from_str_radix(id, 16).ok()?;
    if data.len() % 2 != 0 {
        return None;
    }
    let data = (0..data.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&data[i..i + 2], 16))
        .collect::<Result<Vec<_>, _>>()
        .ok()?;
    Some(LogLine { time: ts.parse().ok()?, iface, can_id, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_parses_candump_lines() {
        let mut w = CandumpWriter::new(Vec::new(), "can0", Duration::from_secs(1_700_000_000));
        w.frame(Duration::from_micros(5_000), &Frame::new(0x123, &[0xDE, 0xAD, 0xBE, 0xEF])).unwrap();
        w.error_frame(Duration::from_micros(10_000), CAN_ERR_BUSOFF, &[0; 8]).unwrap();
        let text = String::from_utf8(w.into_inner()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "(1700000000.005000) can0 123#DEADBEEF");
        assert_eq!(lines[1], "(1700000000.010000) can0 20000040#0000000000000000");
        let p = parse_line(lines[0]).unwrap();
        assert_eq!(p.frame(), Some(Frame::new(0x123, &[0xDE, 0xAD, 0xBE, 0xEF])));
        assert!(parse_line(lines[1]).unwrap().is_error());
        assert_eq!(parse_line("garbage"), None);
    }
}
