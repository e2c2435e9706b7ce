//! SocketCAN through the `socketcan` crate (raw CAN socket, non-blocking). On a kernel without CAN
//! support opening fails with a clear error; the caller exits 2.

use super::{RxItem, Transport, TxError};
use crate::protocol::Frame;
use socketcan::{CanFrame, EmbeddedFrame, Socket, SocketOptions, StandardId};
use std::io::ErrorKind;
use std::time::Duration;

pub struct SocketCanTransport {
    socket: socketcan::CanSocket,
    iface: String,
}

impl SocketCanTransport {
    /// Opens `iface` non-blocking with every error class reported.
    pub fn open(iface: &str) -> Result<Self, String> {
        let socket = socketcan::CanSocket::open(iface).map_err(|e| {
            let hint = if e.raw_os_error() == Some(libc_eafnosupport()) {
                " (this kernel has no CAN support: load can, can-raw, can-dev and vcan, or use --sim)"
            } else if e.kind() == ErrorKind::NotFound || e.raw_os_error() == Some(19) {
                " (no such interface: `ip link add dev vcan0 type vcan && ip link set up vcan0`)"
            } else {
                ""
            };
            format!("cannot open CAN interface {iface}: {e}{hint}")
        })?;
        socket.set_nonblocking(true).map_err(|e| format!("{iface}: cannot make the socket non-blocking: {e}"))?;
        socket.set_error_filter_accept_all().map_err(|e| format!("{iface}: cannot enable error frames: {e}"))?;
        Ok(SocketCanTransport { socket, iface: iface.to_string() })
    }

    /// Blocks up to `timeout` for the next item (used by the simulated-controller process).
    pub fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<RxItem>, String> {
        match self.socket.read_frame_timeout(timeout) {
            Ok(f) => Ok(convert(f)),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => Ok(None),
            Err(e) => Err(format!("{}: read failed: {e}", self.iface)),
        }
    }
}

fn libc_eafnosupport() -> i32 {
    97
}

fn convert(f: CanFrame) -> Option<RxItem> {
    match f {
        CanFrame::Data(d) => match d.id() {
            socketcan::Id::Standard(id) => Some(RxItem::Frame(Frame::new(id.as_raw(), d.data()))),
            socketcan::Id::Extended(_) => None,
        },
        CanFrame::Remote(_) => None,
        CanFrame::Error(e) => {
            let mut data = [0u8; 8];
            let d = e.data();
            data[..d.len().min(8)].copy_from_slice(&d[..d.len().min(8)]);
            Some(RxItem::Error { class: e.error_bits(), data })
        }
    }
}

impl Transport for SocketCanTransport {
    fn iface(&self) -> &str {
        &self.iface
    }

    fn send(&mut self, frame: &Frame, _now: Duration) -> Result<(), TxError> {
        let id = StandardId::new(frame.id).ok_or_else(|| TxError::Io(format!("bad id {:#x}", frame.id)))?;
        let f = CanFrame::new(id, frame.payload()).ok_or_else(|| TxError::Io("bad frame".into()))?;
        match self.socket.write_frame(&f) {
            Ok(()) => Ok(()),
            // ENOBUFS (105) is how a full qdisc/tx queue shows on SocketCAN.
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.raw_os_error() == Some(105) => Err(TxError::QueueFull),
            // ENETDOWN (100): the interface went down, e.g. after bus-off without auto-restart.
            Err(e) if e.raw_os_error() == Some(100) => Err(TxError::BusOff),
            Err(e) => Err(TxError::Io(format!("{}: write failed: {e}", self.iface))),
        }
    }

    fn recv(&mut self, _now: Duration) -> Result<Option<RxItem>, String> {
        loop {
            match self.socket.read_frame() {
                Ok(f) => {
                    if let Some(item) = convert(f) {
                        return Ok(Some(item));
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(None),
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(format!("{}: read failed: {e}", self.iface)),
            }
        }
    }
}
