//! One trait, three transports: SocketCAN ([`socketcan::SocketCanTransport`]), the in-process bus
//! with emulated controllers ([`SimTransport`]) and the dry-run capture ([`CaptureTransport`]).

pub mod socketcan;

use crate::candump::{CAN_ERR_BUSOFF, CAN_ERR_CRTL};
use crate::inject::{FaultKind, Injection};
use crate::protocol::Frame;
use crate::sim::Firmware;
use std::collections::VecDeque;
use std::fmt;
use std::time::Duration;

/// Something that came off the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RxItem {
    Frame(Frame),
    /// A SocketCAN error frame: class bits of the id (without the error flag) and its data.
    Error {
        class: u32,
        data: [u8; 8],
    },
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TxError {
    /// The transmit queue is full (ENOBUFS / EAGAIN): retry later.
    QueueFull,
    /// The controller is bus-off: nothing can be sent.
    BusOff,
    Io(String),
}

impl fmt::Display for TxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TxError::QueueFull => write!(f, "transmit queue full"),
            TxError::BusOff => write!(f, "bus off"),
            TxError::Io(e) => write!(f, "{e}"),
        }
    }
}

pub trait Transport {
    /// Interface name for logs (`can0`, `sim`, `dry`).
    fn iface(&self) -> &str;
    /// Queues one frame for sending at playback time `now`.
    fn send(&mut self, frame: &Frame, now: Duration) -> Result<(), TxError>;
    /// The next received item, if any, without blocking.
    fn recv(&mut self, now: Duration) -> Result<Option<RxItem>, String>;
}

/// The in-process bus: frames go straight to the emulated [`Firmware`]; bus-level faults
/// (`bus-off`, `tx-full`, `drop`, `error-frames`) are injected here.
pub struct SimTransport {
    pub firmware: Firmware,
    injections: Vec<Injection>,
    pending_errors: VecDeque<RxItem>,
    errors_sent: Vec<bool>,
    bus_off_reported: bool,
}

impl SimTransport {
    pub fn new(firmware: Firmware) -> Self {
        SimTransport {
            firmware,
            injections: Vec::new(),
            pending_errors: VecDeque::new(),
            errors_sent: Vec::new(),
            bus_off_reported: false,
        }
    }

    /// Routes each injection to the bus or the firmware; others (sigint, late-wakeup) are ignored here.
    pub fn inject(&mut self, inj: &Injection) {
        match inj.kind {
            FaultKind::BusOff | FaultKind::TxFull | FaultKind::Drop { .. } | FaultKind::ErrorFrames { .. } => {
                self.injections.push(inj.clone());
                self.errors_sent.push(false);
            }
            FaultKind::Sigint | FaultKind::LateWakeup { .. } => {}
            _ => self.firmware.inject(inj.clone()),
        }
    }

    fn bus_off(&self, now: Duration) -> bool {
        self.injections.iter().any(|i| i.kind == FaultKind::BusOff && i.active(now))
    }

    fn dropped(&self, id: u16, now: Duration) -> bool {
        self.injections.iter().any(|i| i.kind == FaultKind::Drop { id } && i.active(now))
    }

    fn raise_errors(&mut self, now: Duration) {
        for (k, inj) in self.injections.iter().enumerate() {
            if self.errors_sent[k] || !inj.active(now) {
                continue;
            }
            match inj.kind {
                FaultKind::ErrorFrames { count } => {
                    self.errors_sent[k] = true;
                    for _ in 0..count {
                        // Controller problem: rx/tx error warning (data[1] = 0x0C).
                        self.pending_errors
                            .push_back(RxItem::Error { class: CAN_ERR_CRTL, data: [0, 0x0C, 0, 0, 0, 0, 0, 0] });
                    }
                }
                FaultKind::BusOff if !self.bus_off_reported => {
                    self.bus_off_reported = true;
                    self.pending_errors.push_back(RxItem::Error { class: CAN_ERR_BUSOFF, data: [0; 8] });
                }
                _ => {}
            }
        }
    }
}

impl Transport for SimTransport {
    fn iface(&self) -> &str {
        "sim"
    }

    fn send(&mut self, frame: &Frame, now: Duration) -> Result<(), TxError> {
        if self.bus_off(now) {
            return Err(TxError::BusOff);
        }
        if self.injections.iter().any(|i| i.kind == FaultKind::TxFull && i.active(now)) {
            return Err(TxError::QueueFull);
        }
        if !self.dropped(frame.id, now) {
            self.firmware.handle(frame, now);
        }
        Ok(())
    }

    fn recv(&mut self, now: Duration) -> Result<Option<RxItem>, String> {
        self.raise_errors(now);
        if let Some(e) = self.pending_errors.pop_front() {
            return Ok(Some(e));
        }
        if self.bus_off(now) {
            // The firmware still runs (its watchdogs), but nothing reaches us.
            self.firmware.tick(now);
            while self.firmware.pop_due(now).is_some() {}
            return Ok(None);
        }
        self.firmware.tick(now);
        while let Some((_, f)) = self.firmware.pop_due(now) {
            if !self.dropped(f.id, now) {
                return Ok(Some(RxItem::Frame(f)));
            }
        }
        Ok(None)
    }
}

/// Records every frame with its send time; nothing is received (the dry run).
#[derive(Default)]
pub struct CaptureTransport {
    pub frames: Vec<(Duration, Frame)>,
}

impl Transport for CaptureTransport {
    fn iface(&self) -> &str {
        "dry"
    }

    fn send(&mut self, frame: &Frame, now: Duration) -> Result<(), TxError> {
        self.frames.push((now, *frame));
        Ok(())
    }

    fn recv(&mut self, _now: Duration) -> Result<Option<RxItem>, String> {
        Ok(None)
    }
}
