//! The THBIP-II CAN protocol: identifiers, payload layouts, scaling, and the per-cycle frame
//! schedule. `runtime/PROTOCOL.md` is the prose version; `stdlib/robots/thbip2/thbip2.dbc` is
//! rendered from this module ([`crate::dbc`]) and a test keeps the two identical.
//!
//! All multi-byte fields are little-endian (DBC `@1`). Standard 11-bit identifiers only; a lower id
//! wins arbitration, so the emergency stop is `0x000`.

use crate::robot::{RobotSetup, SetupError};

/// Joint angle scaling in setpoint and feedback frames: rad per LSB (signed 16 bit, ±3.2767 rad).
pub const ANGLE_LSB: f64 = 1e-4;
/// Foot force: N per LSB (±655 N).
pub const FORCE_LSB: f64 = 0.02;
/// Foot moment: N·m per LSB (±32.7 N·m).
pub const TORQUE_LSB: f64 = 0.001;
/// IMU angular rate: rad/s per LSB.
pub const GYRO_LSB: f64 = 0.001;
/// IMU acceleration: m/s² per LSB (±65 m/s²).
pub const ACCEL_LSB: f64 = 0.002;

pub const ID_ESTOP: u16 = 0x000;
pub const ID_DRIVE_CMD: u16 = 0x010;
pub const ID_MASTER_EVENT: u16 = 0x020;
pub const ID_SYNC: u16 = 0x080;
/// Controller emergency message: `0x080 + node` (node ≥ 1, so never equal to SYNC).
pub const EMCY_BASE: u16 = 0x080;
/// Setpoint group `g` (four joints in CAN-node order): `0x100 + g`.
pub const SETPOINT_BASE: u16 = 0x100;
/// Feedback of node `n`: `0x180 + n`.
pub const FEEDBACK_BASE: u16 = 0x180;
pub const ID_FT_LEFT_FORCE: u16 = 0x200;
pub const ID_FT_LEFT_TORQUE: u16 = 0x201;
pub const ID_FT_RIGHT_FORCE: u16 = 0x202;
pub const ID_FT_RIGHT_TORQUE: u16 = 0x203;
pub const ID_IMU_GYRO: u16 = 0x204;
pub const ID_IMU_ACCEL: u16 = 0x205;
/// Heartbeat: `0x700 + node`.
pub const HEARTBEAT_BASE: u16 = 0x700;

pub const MAX_MOTION_NODE: u8 = 126;
/// The sensor DSP's node id (heartbeat `0x77F`, EMCY `0x0FF`).
pub const DSP_NODE: u8 = 127;
pub const SETPOINTS_PER_FRAME: usize = 4;
/// A node's feedback frame carries at most this many joints (plus sequence and status bytes).
pub const FEEDBACK_PER_FRAME: usize = 3;
const MAX_SETPOINT_GROUPS: usize = 0x80;
/// Every node sends a heartbeat this often (s); nodes are staggered by one control period.
pub const HEARTBEAT_PERIOD: f64 = 0.1;
/// SYNC's sample field when no bundle sample is being played.
pub const NO_SAMPLE: u32 = 0xFF_FFFF;

/// A classic CAN data frame with an 11-bit identifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Frame {
    pub id: u16,
    pub len: u8,
    pub data: [u8; 8],
}

impl Frame {
    pub fn new(id: u16, payload: &[u8]) -> Frame {
        debug_assert!(id < 0x800 && payload.len() <= 8);
        let mut data = [0u8; 8];
        let len = payload.len().min(8);
        data[..len].copy_from_slice(&payload[..len]);
        Frame { id: id & 0x7FF, len: len as u8, data }
    }

    pub fn payload(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }

    fn i16_at(&self, k: usize) -> i16 {
        i16::from_le_bytes([self.data[2 * k], self.data[2 * k + 1]])
    }
}

/// Drive states in the spirit of CiA 402 (bits 0..2 of a status byte).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum DriveState {
    SwitchOnDisabled = 0,
    ReadyToSwitchOn = 1,
    OperationEnabled = 2,
    /// Holding the last position with damping; leaves only on a new enable.
    QuickStopActive = 3,
    Fault = 4,
}

impl DriveState {
    pub fn from_bits(b: u8) -> DriveState {
        match b & 0x7 {
            0 => DriveState::SwitchOnDisabled,
            1 => DriveState::ReadyToSwitchOn,
            2 => DriveState::OperationEnabled,
            3 => DriveState::QuickStopActive,
            _ => DriveState::Fault,
        }
    }
}

/// Master → controllers, `DRIVE_CMD`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum DriveCommand {
    DisableVoltage = 0,
    Shutdown = 1,
    EnableOperation = 2,
    /// Decelerate to and hold the current position (the controller's own quick stop).
    QuickStop = 3,
    FaultReset = 4,
}

impl DriveCommand {
    pub fn from_byte(b: u8) -> Option<DriveCommand> {
        Some(match b {
            0 => DriveCommand::DisableVoltage,
            1 => DriveCommand::Shutdown,
            2 => DriveCommand::EnableOperation,
            3 => DriveCommand::QuickStop,
            4 => DriveCommand::FaultReset,
            _ => return None,
        })
    }
}

/// Fault bits 3..7 of a controller status byte.
pub mod fault_bits {
    /// The controller's own following-error limit tripped.
    pub const FOLLOWING: u8 = 1 << 3;
    /// A SYNC came without a setpoint frame since the previous SYNC.
    pub const SETPOINT_MISSED: u8 = 1 << 4;
    pub const ENCODER: u8 = 1 << 5;
    /// Over-current, over-temperature or power stage.
    pub const DRIVE: u8 = 1 << 6;
    /// No SYNC within the firmware's timeout: the drive went to quick stop on its own.
    pub const SYNC_LOST: u8 = 1 << 7;
    pub const ALL: u8 = FOLLOWING | SETPOINT_MISSED | ENCODER | DRIVE | SYNC_LOST;
}

/// The master's playback state, broadcast in every SYNC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum MasterState {
    Precheck = 0,
    Enabling = 1,
    Ramp = 2,
    Play = 3,
    Hold = 4,
    Stopping = 5,
}

/// What the master reports in `MASTER_EVENT` (so a candump log says what a fault did).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum EventCode {
    PrecheckOk = 1,
    RampStart = 2,
    PlayStart = 3,
    PlayEnd = 4,
    Fault = 5,
    StopComplete = 6,
    Interrupt = 7,
    DrivesDisabled = 8,
    EmergencyStop = 9,
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum FaultCode {
    None = 0,
    FeedbackLost = 1,
    FollowingError = 2,
    SoftLimit = 3,
    BusOff = 4,
    BusErrors = 5,
    TxQueueFull = 6,
    DriveFault = 7,
    HeartbeatLost = 8,
    DeadlineMiss = 9,
    Interrupted = 10,
    PrecheckFailed = 11,
}

impl FaultCode {
    pub fn name(self) -> &'static str {
        match self {
            FaultCode::None => "none",
            FaultCode::FeedbackLost => "feedback lost",
            FaultCode::FollowingError => "following error",
            FaultCode::SoftLimit => "soft limit",
            FaultCode::BusOff => "bus off",
            FaultCode::BusErrors => "bus errors",
            FaultCode::TxQueueFull => "transmit queue full",
            FaultCode::DriveFault => "drive fault",
            FaultCode::HeartbeatLost => "heartbeat lost",
            FaultCode::DeadlineMiss => "deadline miss",
            FaultCode::Interrupted => "interrupted",
            FaultCode::PrecheckFailed => "precheck failed",
        }
    }
}

/// The joints one frame carries: up to 4 consecutive joints in CAN-node order (setpoint group),
/// or the up to 3 joints of one node (feedback).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// Feedback: the sending node. Setpoint groups: the first joint's node.
    pub node: u8,
    pub index: u8,
    pub id: u16,
    /// Robot joint indices; only the first `count` are used.
    pub joints: [usize; 4],
    pub count: u8,
}

impl Chunk {
    pub fn joints(&self) -> &[usize] {
        &self.joints[..self.count as usize]
    }
}

/// What a frame id means under a [`Layout`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    Unknown,
    Estop,
    DriveCmd,
    MasterEvent,
    Sync,
    Emcy(u8),
    Setpoint(u16),
    Feedback(u16),
    FtForce(Foot),
    FtTorque(Foot),
    ImuGyro,
    ImuAccel,
    Heartbeat(u8),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Foot {
    Left,
    Right,
}

/// The frame layout of one robot: which joints go in which frame. Immutable.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Motion-controller nodes, ascending.
    pub nodes: Vec<u8>,
    pub setpoint: Vec<Chunk>,
    pub feedback: Vec<Chunk>,
    /// Per robot joint: (feedback chunk index, slot).
    pub joint_feedback: Vec<(usize, usize)>,
    kinds: Vec<FrameKind>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct EncodeError {
    pub joint: usize,
    pub value: f64,
}

impl Layout {
    /// Orders the joints by CAN node (robot joint order within a node), packs setpoints four to a
    /// frame in that order, and gives every node one feedback frame.
    pub fn new(robot: &RobotSetup) -> Result<Layout, SetupError> {
        robot.validate()?;
        let mut nodes: Vec<u8> = robot.joints.iter().map(|j| j.can_node).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let mut by_node: Vec<usize> = (0..robot.joints.len()).collect();
        by_node.sort_by_key(|&i| (robot.joints[i].can_node, i));
        if by_node.len().div_ceil(SETPOINTS_PER_FRAME) > MAX_SETPOINT_GROUPS {
            return Err(SetupError(format!(
                "{} joints do not fit {MAX_SETPOINT_GROUPS} setpoint frames",
                by_node.len()
            )));
        }
        let setpoint: Vec<Chunk> = by_node
            .chunks(SETPOINTS_PER_FRAME)
            .enumerate()
            .map(|(g, group)| make_chunk(robot.joints[group[0]].can_node, g, SETPOINT_BASE + g as u16, group))
            .collect();
        let mut feedback = Vec::new();
        let mut joint_feedback = vec![(0, 0); robot.joints.len()];
        for &node in &nodes {
            let joints: Vec<usize> = by_node.iter().copied().filter(|&i| robot.joints[i].can_node == node).collect();
            if joints.len() > FEEDBACK_PER_FRAME {
                return Err(SetupError(format!(
                    "CAN node {node} drives {} joints; its feedback frame carries at most {FEEDBACK_PER_FRAME}",
                    joints.len()
                )));
            }
            for (slot, &j) in joints.iter().enumerate() {
                joint_feedback[j] = (feedback.len(), slot);
            }
            feedback.push(make_chunk(node, 0, FEEDBACK_BASE + node as u16, &joints));
        }
        let mut kinds = vec![FrameKind::Unknown; 0x800];
        kinds[ID_ESTOP as usize] = FrameKind::Estop;
        kinds[ID_DRIVE_CMD as usize] = FrameKind::DriveCmd;
        kinds[ID_MASTER_EVENT as usize] = FrameKind::MasterEvent;
        kinds[ID_SYNC as usize] = FrameKind::Sync;
        for n in 1..=DSP_NODE {
            kinds[(EMCY_BASE + n as u16) as usize] = FrameKind::Emcy(n);
            kinds[(HEARTBEAT_BASE + n as u16) as usize] = FrameKind::Heartbeat(n);
        }
        for (i, c) in setpoint.iter().enumerate() {
            kinds[c.id as usize] = FrameKind::Setpoint(i as u16);
        }
        for (i, c) in feedback.iter().enumerate() {
            kinds[c.id as usize] = FrameKind::Feedback(i as u16);
        }
        kinds[ID_FT_LEFT_FORCE as usize] = FrameKind::FtForce(Foot::Left);
        kinds[ID_FT_LEFT_TORQUE as usize] = FrameKind::FtTorque(Foot::Left);
        kinds[ID_FT_RIGHT_FORCE as usize] = FrameKind::FtForce(Foot::Right);
        kinds[ID_FT_RIGHT_TORQUE as usize] = FrameKind::FtTorque(Foot::Right);
        kinds[ID_IMU_GYRO as usize] = FrameKind::ImuGyro;
        kinds[ID_IMU_ACCEL as usize] = FrameKind::ImuAccel;
        Ok(Layout { nodes, setpoint, feedback, joint_feedback, kinds })
    }

    pub fn kind(&self, id: u16) -> FrameKind {
        self.kinds.get(id as usize).copied().unwrap_or(FrameKind::Unknown)
    }

    /// Nodes that must answer: every motion controller and the DSP.
    pub fn live_nodes(&self) -> impl Iterator<Item = u8> + '_ {
        self.nodes.iter().copied().chain(std::iter::once(DSP_NODE))
    }
}

fn make_chunk(node: u8, index: usize, id: u16, group: &[usize]) -> Chunk {
    let mut joints = [0usize; 4];
    joints[..group.len()].copy_from_slice(group);
    Chunk { node, index: index as u8, id, joints, count: group.len() as u8 }
}

/// rad → LSB, `None` when it does not fit 16 bits.
pub fn angle_to_lsb(q: f64) -> Option<i16> {
    let v = (q / ANGLE_LSB).round();
    if v.is_finite() && v >= i16::MIN as f64 && v <= i16::MAX as f64 { Some(v as i16) } else { None }
}

fn scaled_i16(v: f64, lsb: f64) -> i16 {
    let x = (v / lsb).round();
    if x.is_nan() { 0 } else { x.clamp(i16::MIN as f64, i16::MAX as f64) as i16 }
}

pub fn encode_sync(seq: u16, state: MasterState, sample: u32) -> Frame {
    let s = seq.to_le_bytes();
    let k = sample.min(NO_SAMPLE).to_le_bytes();
    Frame::new(ID_SYNC, &[s[0], s[1], state as u8, k[0], k[1], k[2]])
}

/// (sequence counter, master state byte, sample index or [`NO_SAMPLE`]).
pub fn decode_sync(f: &Frame) -> Option<(u16, u8, u32)> {
    if f.id != ID_SYNC || f.len < 6 {
        return None;
    }
    Some((
        u16::from_le_bytes([f.data[0], f.data[1]]),
        f.data[2],
        u32::from_le_bytes([f.data[3], f.data[4], f.data[5], 0]),
    ))
}

/// Setpoint frame of `chunk` from joint positions `q` (rad, robot joint order).
pub fn encode_setpoint(chunk: &Chunk, q: &[f64]) -> Result<Frame, EncodeError> {
    let mut f = Frame { id: chunk.id, len: 2 * chunk.count, data: [0; 8] };
    for (slot, &j) in chunk.joints().iter().enumerate() {
        let v = angle_to_lsb(q[j]).ok_or(EncodeError { joint: j, value: q[j] })?;
        f.data[2 * slot..2 * slot + 2].copy_from_slice(&v.to_le_bytes());
    }
    Ok(f)
}

/// Writes the chunk's joints of `q` (rad) from a setpoint frame; false on a length mismatch.
pub fn decode_setpoint(chunk: &Chunk, f: &Frame, q: &mut [f64]) -> bool {
    if f.len != 2 * chunk.count {
        return false;
    }
    for (slot, &j) in chunk.joints().iter().enumerate() {
        q[j] = f.i16_at(slot) as f64 * ANGLE_LSB;
    }
    true
}

/// Status byte: drive state in bits 0..2, [`fault_bits`] in 3..7.
pub fn status_byte(state: DriveState, faults: u8) -> u8 {
    (state as u8 & 0x7) | (faults & fault_bits::ALL)
}

/// Feedback frame: measured positions, the low byte of the SYNC sequence they were sampled at, status.
pub fn encode_feedback(chunk: &Chunk, q: &[f64], seq: u16, status: u8) -> Frame {
    let n = chunk.count as usize;
    let mut f = Frame { id: chunk.id, len: 2 * chunk.count + 2, data: [0; 8] };
    for (slot, &j) in chunk.joints().iter().enumerate() {
        f.data[2 * slot..2 * slot + 2].copy_from_slice(&scaled_i16(q[j], ANGLE_LSB).to_le_bytes());
    }
    f.data[2 * n] = seq as u8;
    f.data[2 * n + 1] = status;
    f
}

/// Writes measured positions into `q`; returns (sequence low byte, status byte).
pub fn decode_feedback(chunk: &Chunk, f: &Frame, q: &mut [f64]) -> Option<(u8, u8)> {
    let n = chunk.count as usize;
    if f.len as usize != 2 * n + 2 {
        return None;
    }
    for (slot, &j) in chunk.joints().iter().enumerate() {
        q[j] = f.i16_at(slot) as f64 * ANGLE_LSB;
    }
    Some((f.data[2 * n], f.data[2 * n + 1]))
}

pub fn encode_heartbeat(node: u8, state: DriveState, faults: u8) -> Frame {
    Frame::new(HEARTBEAT_BASE + node as u16, &[status_byte(state, faults)])
}

pub fn encode_emcy(node: u8, state: DriveState, faults: u8) -> Frame {
    Frame::new(EMCY_BASE + node as u16, &[faults, state as u8])
}

/// `node` 0 addresses every controller.
pub fn encode_drive_cmd(node: u8, cmd: DriveCommand) -> Frame {
    Frame::new(ID_DRIVE_CMD, &[node, cmd as u8])
}

pub fn encode_estop(reason: FaultCode) -> Frame {
    Frame::new(ID_ESTOP, &[reason as u8])
}

/// `joint` 0xFF and `node` 0 when not about one joint or node.
pub fn encode_event(event: EventCode, fault: FaultCode, node: u8, joint: u8, cycle: u32) -> Frame {
    let c = cycle.to_le_bytes();
    Frame::new(ID_MASTER_EVENT, &[event as u8, fault as u8, node, joint, c[0], c[1], c[2], c[3]])
}

/// A DSP frame: three scaled axes (x, y, z), 6 bytes. Sampled at the SYNC it follows.
pub fn encode_triple(id: u16, v: [f64; 3], lsb: f64) -> Frame {
    let mut p = [0u8; 6];
    for k in 0..3 {
        p[2 * k..2 * k + 2].copy_from_slice(&scaled_i16(v[k], lsb).to_le_bytes());
    }
    Frame::new(id, &p)
}

pub fn decode_triple(f: &Frame, lsb: f64) -> Option<[f64; 3]> {
    if f.len != 6 {
        return None;
    }
    Some([f.i16_at(0) as f64 * lsb, f.i16_at(1) as f64 * lsb, f.i16_at(2) as f64 * lsb])
}

/// The master's heartbeat (`0x700`, every [`HEARTBEAT_PERIOD`]): its [`MasterState`].
pub fn encode_master_heartbeat(state: MasterState) -> Frame {
    Frame::new(HEARTBEAT_BASE, &[state as u8])
}

/// Bits on the wire of a standard data frame with `dlc` bytes under worst-case bit stuffing,
/// including the 3-bit interframe space: `47 + 8n + ⌊(34 + 8n − 1) / 4⌋` (Tindell, Burns and
/// Wellings 1995; 135 bits for 8 bytes, 111 without stuffing).
pub fn frame_bits_worst(dlc: u8) -> u32 {
    let n = dlc.min(8) as u32;
    47 + 8 * n + (34 + 8 * n - 1) / 4
}

/// One frame of the per-cycle schedule.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScheduledFrame {
    pub name: String,
    pub id: u16,
    pub dlc: u8,
    pub sender: String,
}

/// Frames sent at a fixed rate independent of the control cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicFrame {
    pub name: String,
    pub count: u32,
    pub dlc: u8,
    pub rate_hz: f64,
}

pub fn node_name(node: u8) -> String {
    if node == DSP_NODE { "DSP".into() } else { format!("MC{node}") }
}

/// Every frame of one control cycle in the order of sending: SYNC, the setpoint groups, then the
/// replies sampled at that SYNC (one feedback frame per node, four F/T and two IMU frames).
/// Mirrors `compiler::verify::bus::CycleSchedule` (a test keeps the two equal).
pub fn cycle_schedule(layout: &Layout) -> Vec<ScheduledFrame> {
    let mut s = vec![ScheduledFrame { name: "SYNC".into(), id: ID_SYNC, dlc: 6, sender: "MASTER".into() }];
    for c in &layout.setpoint {
        s.push(ScheduledFrame {
            name: format!("SETPOINT_G{}", c.index),
            id: c.id,
            dlc: 2 * c.count,
            sender: "MASTER".into(),
        });
    }
    for c in &layout.feedback {
        s.push(ScheduledFrame {
            name: format!("FEEDBACK_N{}", c.node),
            id: c.id,
            dlc: 2 * c.count + 2,
            sender: node_name(c.node),
        });
    }
    for (name, id) in [
        ("FT_LEFT_FORCE", ID_FT_LEFT_FORCE),
        ("FT_LEFT_TORQUE", ID_FT_LEFT_TORQUE),
        ("FT_RIGHT_FORCE", ID_FT_RIGHT_FORCE),
        ("FT_RIGHT_TORQUE", ID_FT_RIGHT_TORQUE),
        ("IMU_GYRO", ID_IMU_GYRO),
        ("IMU_ACCEL", ID_IMU_ACCEL),
    ] {
        s.push(ScheduledFrame { name: name.into(), id, dlc: 6, sender: "DSP".into() });
    }
    s
}

/// Heartbeats: every motion controller, the DSP and the master, 1 byte at 1 / [`HEARTBEAT_PERIOD`].
/// (EMCY, DRIVE_CMD, MASTER_EVENT and ESTOP are sent on state changes only and are not budgeted.)
pub fn periodic_schedule(layout: &Layout) -> Vec<PeriodicFrame> {
    vec![PeriodicFrame {
        name: "HEARTBEAT".into(),
        count: layout.nodes.len() as u32 + 2,
        dlc: 1,
        rate_hz: 1.0 / HEARTBEAT_PERIOD,
    }]
}

/// Worst-case bits of one control cycle's frames.
pub fn bits_per_cycle(layout: &Layout) -> u32 {
    cycle_schedule(layout).iter().map(|f| frame_bits_worst(f.dlc)).sum()
}

/// Worst-case bus load as a fraction of the bit rate: (cycle bits / period + periodic bits per
/// second) / bit rate.
pub fn bus_load(layout: &Layout, bitrate: u32, control_period: f64) -> f64 {
    let periodic: f64 =
        periodic_schedule(layout).iter().map(|f| (f.count * frame_bits_worst(f.dlc)) as f64 * f.rate_hz).sum();
    (bits_per_cycle(layout) as f64 / control_period + periodic) / bitrate as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_bits_match_the_textbook_figures() {
        // DESIGN.md: an 8-byte standard frame is 111 bits unstuffed, 135 worst case.
        assert_eq!(frame_bits_worst(8), 135);
        assert_eq!(frame_bits_worst(0), 47 + 8);
        // 1-byte frame: 47 + 8 + floor(41/4) = 65.
        assert_eq!(frame_bits_worst(1), 65);
    }

    #[test]
    fn angle_scaling_rounds_and_refuses_overflow() {
        assert_eq!(angle_to_lsb(0.12344), Some(1234));
        assert_eq!(angle_to_lsb(-0.12346), Some(-1235));
        assert_eq!(angle_to_lsb(3.3), None);
        assert_eq!(angle_to_lsb(f64::NAN), None);
    }

    #[test]
    fn sync_round_trips() {
        let f = encode_sync(0xBEEF, MasterState::Play, 123_456);
        assert_eq!(f.payload(), &[0xEF, 0xBE, 3, 0x40, 0xE2, 0x01]);
        assert_eq!(decode_sync(&f), Some((0xBEEF, 3, 123_456)));
    }
}
