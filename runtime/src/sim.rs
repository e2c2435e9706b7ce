//! Emulated motion-controller firmware and sensor DSP. The same [`Firmware`] answers in-process
//! ([`crate::transport::SimTransport`]) and on a real CAN interface (`thbip-simctl serve`).
//!
//! Each joint tracks its setpoint with a first-order lag, is measured through a quantising encoder
//! (counts per motor revolution × gear ratio, sign, zero offset), and is reported in feedback frames
//! sampled at each SYNC. Drive states follow [`DriveState`]: `DRIVE_CMD` shutdown → ready, enable →
//! operation enabled (holding the current position), quick stop → hold. In operation enabled, no
//! SYNC within `sync_timeout` makes the firmware quick-stop on its own (it holds, it does not go limp).

use crate::inject::{FaultKind, Injection};
use crate::protocol::{self, DriveCommand, DriveState, Frame, FrameKind, Layout, fault_bits};
use crate::robot::JointChannel;
use compiler::bundle::{Bundle, Support};
use std::collections::VecDeque;
use std::time::Duration;

#[derive(Clone, Debug)]
pub struct FirmwareConfig {
    /// Time constant of the position loop (s).
    pub lag: f64,
    /// Quick stop after this long without SYNC while enabled (s).
    pub sync_timeout: f64,
    /// The firmware's own following-error limit (rad): beyond it the drive faults and holds.
    pub following_limit: f64,
    /// Reply latency (bus + firmware) of feedback and sensor frames.
    pub reply_latency: Duration,
}

impl Default for FirmwareConfig {
    fn default() -> Self {
        FirmwareConfig {
            lag: 0.004,
            sync_timeout: 0.02,
            following_limit: 0.3,
            reply_latency: Duration::from_micros(300),
        }
    }
}

/// What the DSP needs to report the ground reaction forces the bundle implies.
#[derive(Clone, Debug)]
pub struct DspReference {
    pub mass: f64,
    pub period: f64,
    pub support: Vec<Support>,
    pub com: Vec<[f32; 3]>,
    pub zmp: Vec<[f32; 2]>,
    pub base: Vec<[f32; 6]>,
    /// (foot `L`/`R`, x, y, touchdown, liftoff)
    pub footsteps: Vec<(char, f64, f64, f64, f64)>,
}

pub const G: f64 = 9.80665;

impl DspReference {
    pub fn from_bundle(b: &Bundle, mass: f64) -> Self {
        DspReference {
            mass,
            period: b.header.control_period,
            support: b.samples.support.clone(),
            com: b.samples.com.clone(),
            zmp: b.samples.zmp.clone(),
            base: b.samples.base.clone(),
            footsteps: b.header.footsteps.iter().map(|f| (f.foot, f.x, f.y, f.t_touchdown, f.t_liftoff)).collect(),
        }
    }

    /// Total ground reaction force at sample k: m (g + c̈) with c̈ by central differences (N).
    pub fn total_force(&self, k: usize) -> [f64; 3] {
        let n = self.com.len();
        if n < 3 {
            return [0.0, 0.0, self.mass * G];
        }
        let k = k.clamp(1, n - 2);
        let h2 = self.period * self.period;
        let acc = |a: usize| (self.com[k + 1][a] as f64 - 2.0 * self.com[k][a] as f64 + self.com[k - 1][a] as f64) / h2;
        [self.mass * acc(0), self.mass * acc(1), self.mass * (G + acc(2))]
    }

    fn foot_position(&self, foot: char, t: f64) -> Option<(f64, f64)> {
        self.footsteps.iter().rfind(|f| f.0 == foot && f.3 <= t + 1e-9).map(|f| (f.1, f.2))
    }

    /// Share of the vertical load on the left foot at sample k: 1 or 0 in single support; in double
    /// support, the ZMP's position along the line between the feet.
    pub fn left_share(&self, k: usize) -> f64 {
        match self.support.get(k) {
            Some(Support::Left) => 1.0,
            Some(Support::Right) => 0.0,
            _ => {
                let t = k as f64 * self.period;
                match (self.foot_position('L', t), self.foot_position('R', t), self.zmp.get(k)) {
                    (Some(l), Some(r), Some(z)) => {
                        let (dx, dy) = (l.0 - r.0, l.1 - r.1);
                        let len2 = dx * dx + dy * dy;
                        if len2 < 1e-9 {
                            0.5
                        } else {
                            (((z[0] as f64 - r.0) * dx + (z[1] as f64 - r.1) * dy) / len2).clamp(0.0, 1.0)
                        }
                    }
                    _ => 0.5,
                }
            }
        }
    }

    /// (left force, left moment, right force, right moment) about each foot's footstep point (N, N·m).
    pub fn foot_wrenches(&self, k: usize) -> [[f64; 3]; 4] {
        let f = self.total_force(k);
        let s = self.left_share(k);
        let t = k as f64 * self.period;
        let z = self.zmp.get(k).map(|z| (z[0] as f64, z[1] as f64));
        let moment = |share: f64, foot: char| -> [f64; 3] {
            // Moment of the foot's share acting at the ZMP about the foot point: r × F.
            match (z, self.foot_position(foot, t)) {
                (Some(z), Some(p)) => {
                    let (rx, ry) = (z.0 - p.0, z.1 - p.1);
                    let (fx, fy, fz) = (share * f[0], share * f[1], share * f[2]);
                    [ry * fz, -rx * fz, rx * fy - ry * fx]
                }
                _ => [0.0; 3],
            }
        };
        [
            [s * f[0], s * f[1], s * f[2]],
            moment(s, 'L'),
            [(1.0 - s) * f[0], (1.0 - s) * f[1], (1.0 - s) * f[2]],
            moment(1.0 - s, 'R'),
        ]
    }

    /// Body rates (rad/s) and specific force in the pelvis frame (m/s²) at sample k.
    pub fn imu(&self, k: usize) -> ([f64; 3], [f64; 3]) {
        let n = self.base.len();
        if n < 3 {
            return ([0.0; 3], [0.0, 0.0, G]);
        }
        let k = k.clamp(1, n - 2);
        let h = self.period;
        let d = |a: usize| (self.base[k + 1][a] as f64 - self.base[k - 1][a] as f64) / (2.0 * h);
        let dd = |a: usize| {
            (self.base[k + 1][a] as f64 - 2.0 * self.base[k][a] as f64 + self.base[k - 1][a] as f64) / (h * h)
        };
        let (r, p, y) = (self.base[k][3] as f64, self.base[k][4] as f64, self.base[k][5] as f64);
        let rot = nalgebra::Rotation3::from_euler_angles(r, p, y);
        let acc = rot.inverse() * nalgebra::Vector3::new(dd(0), dd(1), dd(2) + G);
        ([d(3), d(4), d(5)], [acc.x, acc.y, acc.z])
    }
}

struct NodeState {
    node: u8,
    state: DriveState,
    faults: u8,
    last_sync: Option<Duration>,
    setpoint_since_sync: bool,
    next_heartbeat: Duration,
}

/// Every motion controller and the DSP of the robot, answering frames.
pub struct Firmware {
    layout: Layout,
    channels: Vec<JointChannel>,
    cfg: FirmwareConfig,
    t: Duration,
    q_true: Vec<f64>,
    setpoint: Vec<f64>,
    measured: Vec<f64>,
    nodes: Vec<NodeState>,
    injections: Vec<Injection>,
    dsp: Option<DspReference>,
    out: VecDeque<(Duration, Frame)>,
}

impl Firmware {
    /// `initial`: joint positions at power-up (rad, robot joint order).
    pub fn new(layout: Layout, channels: Vec<JointChannel>, initial: &[f64], cfg: FirmwareConfig) -> Self {
        let period = protocol::HEARTBEAT_PERIOD;
        let nodes = layout
            .live_nodes()
            .enumerate()
            .map(|(i, node)| NodeState {
                node,
                state: DriveState::SwitchOnDisabled,
                faults: 0,
                last_sync: None,
                setpoint_since_sync: false,
                // Staggered so that at most one heartbeat falls in any control period.
                next_heartbeat: Duration::from_secs_f64((i as f64 * 0.005).min(period * 0.99)),
            })
            .collect();
        let n = channels.len();
        let mut fw = Firmware {
            layout,
            channels,
            cfg,
            t: Duration::ZERO,
            q_true: initial.to_vec(),
            setpoint: initial.to_vec(),
            measured: vec![0.0; n],
            nodes,
            injections: Vec::new(),
            dsp: None,
            out: VecDeque::new(),
        };
        fw.measure();
        fw
    }

    pub fn with_dsp(mut self, dsp: DspReference) -> Self {
        self.dsp = Some(dsp);
        self
    }

    /// Firmware-side faults (`lost-feedback`, `silent`, `stuck`, `following-error`, `late`).
    pub fn inject(&mut self, inj: Injection) {
        self.injections.push(inj);
    }

    pub fn positions(&self) -> &[f64] {
        &self.q_true
    }

    pub fn node_state(&self, node: u8) -> Option<DriveState> {
        self.nodes.iter().find(|n| n.node == node).map(|n| n.state)
    }

    pub fn node_faults(&self, node: u8) -> Option<u8> {
        self.nodes.iter().find(|n| n.node == node).map(|n| n.faults)
    }

    fn joint_fault(&self, joint: usize, pred: impl Fn(&FaultKind) -> bool) -> bool {
        let node = self.channels[joint].can_node;
        self.injections.iter().any(|i| {
            i.active(self.t)
                && pred(&i.kind)
                && match i.kind {
                    FaultKind::Silent { joint: j } => self.channels[j].can_node == node,
                    FaultKind::LostFeedback { joint: j }
                    | FaultKind::Stuck { joint: j }
                    | FaultKind::FollowingError { joint: j, .. } => j == joint,
                    FaultKind::Late { joint: j, .. } => self.channels[j].can_node == node,
                    _ => false,
                }
        })
    }

    fn node_silent(&self, node: u8) -> bool {
        self.injections.iter().any(|i| {
            i.active(self.t) && matches!(i.kind, FaultKind::Silent { joint } if self.channels[joint].can_node == node)
        })
    }

    /// Moves the joint dynamics to time `t`.
    fn advance(&mut self, t: Duration) {
        if t <= self.t {
            return;
        }
        let dt = (t - self.t).as_secs_f64();
        self.t = t;
        let alpha = 1.0 - (-dt / self.cfg.lag.max(1e-6)).exp();
        for j in 0..self.q_true.len() {
            if self.joint_fault(j, |k| matches!(k, FaultKind::Stuck { .. })) {
                continue;
            }
            self.q_true[j] += (self.setpoint[j] - self.q_true[j]) * alpha;
        }
        self.measure();
    }

    /// Encoder reading in joint radians: quantised motor counts through sign, gear and zero offset.
    fn measure(&mut self) {
        for (j, ch) in self.channels.iter().enumerate() {
            let counts_per_rad = ch.encoder_counts as f64 * ch.gear_ratio / std::f64::consts::TAU;
            let counts = (ch.sign * (self.q_true[j] - ch.zero_offset) * counts_per_rad).round();
            let mut q = ch.sign * counts / counts_per_rad + ch.zero_offset;
            for i in &self.injections {
                if let FaultKind::FollowingError { joint, offset } = i.kind
                    && joint == j
                    && i.active(self.t)
                {
                    q += offset;
                }
            }
            self.measured[j] = q;
        }
    }

    fn node_index(&self, node: u8) -> Option<usize> {
        self.nodes.iter().position(|n| n.node == node)
    }

    fn set_state(&mut self, idx: usize, state: DriveState) {
        let n = &mut self.nodes[idx];
        if n.state != state {
            n.state = state;
            if state == DriveState::OperationEnabled || state == DriveState::QuickStopActive {
                // Enable and quick stop both hold the present position.
                for j in 0..self.channels.len() {
                    if self.channels[j].can_node == n.node {
                        self.setpoint[j] = self.q_true[j];
                    }
                }
            }
        }
    }

    fn emit(&mut self, at: Duration, f: Frame) {
        self.out.push_back((at, f));
    }

    fn fault(&mut self, idx: usize, bits: u8, state: DriveState) {
        let at = self.t + self.cfg.reply_latency;
        let n = &mut self.nodes[idx];
        let new = n.faults | bits;
        let changed = new != n.faults || n.state != state;
        n.faults = new;
        let node = n.node;
        self.set_state(idx, state);
        if changed && !self.node_silent(node) {
            self.emit(at, protocol::encode_emcy(node, state, new));
        }
    }

    /// Handles one frame seen on the bus at time `t`.
    pub fn handle(&mut self, f: &Frame, t: Duration) {
        self.advance(t);
        match self.layout.kind(f.id) {
            FrameKind::Sync => {
                if let Some((seq, _, sample)) = protocol::decode_sync(f) {
                    self.on_sync(seq, sample);
                }
            }
            FrameKind::Setpoint(c) => {
                let chunk = self.layout.setpoint[c as usize];
                if f.len != 2 * chunk.count {
                    return;
                }
                for (slot, &j) in chunk.joints().iter().enumerate() {
                    let Some(idx) = self.node_index(self.channels[j].can_node) else { continue };
                    self.nodes[idx].setpoint_since_sync = true;
                    if self.nodes[idx].state == DriveState::OperationEnabled {
                        let raw = i16::from_le_bytes([f.data[2 * slot], f.data[2 * slot + 1]]);
                        self.setpoint[j] = raw as f64 * protocol::ANGLE_LSB;
                    }
                }
            }
            FrameKind::DriveCmd => {
                if f.len < 2 {
                    return;
                }
                let Some(cmd) = DriveCommand::from_byte(f.data[1]) else { return };
                for idx in 0..self.nodes.len() {
                    let n = &self.nodes[idx];
                    if (f.data[0] != 0 && f.data[0] != n.node) || n.node == protocol::DSP_NODE {
                        continue;
                    }
                    let next = match (cmd, n.state) {
                        (DriveCommand::DisableVoltage, _) => DriveState::SwitchOnDisabled,
                        (DriveCommand::Shutdown, DriveState::Fault) => DriveState::Fault,
                        (DriveCommand::Shutdown, _) => DriveState::ReadyToSwitchOn,
                        (DriveCommand::EnableOperation, DriveState::ReadyToSwitchOn)
                        | (DriveCommand::EnableOperation, DriveState::OperationEnabled)
                        | (DriveCommand::EnableOperation, DriveState::QuickStopActive) => DriveState::OperationEnabled,
                        (DriveCommand::EnableOperation, s) => s,
                        (DriveCommand::QuickStop, DriveState::OperationEnabled) => DriveState::QuickStopActive,
                        (DriveCommand::QuickStop, s) => s,
                        (DriveCommand::FaultReset, DriveState::Fault) => DriveState::SwitchOnDisabled,
                        (DriveCommand::FaultReset, s) => s,
                    };
                    if cmd == DriveCommand::FaultReset || next == DriveState::OperationEnabled {
                        self.nodes[idx].faults = 0;
                    }
                    // The SYNC right after an enable must not count as a missed setpoint.
                    self.nodes[idx].setpoint_since_sync = true;
                    self.nodes[idx].last_sync = Some(self.t);
                    self.set_state(idx, next);
                }
            }
            FrameKind::Estop => {
                for idx in 0..self.nodes.len() {
                    if self.nodes[idx].state == DriveState::OperationEnabled {
                        self.set_state(idx, DriveState::QuickStopActive);
                    }
                }
            }
            _ => {}
        }
    }

    fn on_sync(&mut self, seq: u16, sample: u32) {
        let at = self.t + self.cfg.reply_latency;
        for idx in 0..self.nodes.len() {
            let node = self.nodes[idx].node;
            self.nodes[idx].last_sync = Some(self.t);
            if node == protocol::DSP_NODE {
                continue;
            }
            let enabled = self.nodes[idx].state == DriveState::OperationEnabled;
            if enabled && !self.nodes[idx].setpoint_since_sync {
                self.nodes[idx].faults |= fault_bits::SETPOINT_MISSED;
            }
            self.nodes[idx].setpoint_since_sync = false;
            if enabled {
                let worst = (0..self.channels.len())
                    .filter(|&j| self.channels[j].can_node == node)
                    .map(|j| (self.setpoint[j] - self.measured[j]).abs())
                    .fold(0.0, f64::max);
                if worst > self.cfg.following_limit {
                    self.fault(idx, fault_bits::FOLLOWING, DriveState::Fault);
                }
            }
        }
        for c in 0..self.layout.feedback.len() {
            let chunk = self.layout.feedback[c];
            let Some(idx) = self.node_index(chunk.node) else { continue };
            if chunk.joints().iter().any(|&j| {
                self.joint_fault(j, |k| matches!(k, FaultKind::LostFeedback { .. } | FaultKind::Silent { .. }))
            }) {
                continue;
            }
            let delay = self
                .injections
                .iter()
                .filter(|i| i.active(self.t))
                .filter_map(|i| match i.kind {
                    FaultKind::Late { joint, delay } if self.channels[joint].can_node == chunk.node => Some(delay),
                    _ => None,
                })
                .max()
                .unwrap_or(Duration::ZERO);
            let n = &self.nodes[idx];
            let status = protocol::status_byte(n.state, n.faults);
            let f = protocol::encode_feedback(&chunk, &self.measured, seq, status);
            self.emit(at + delay, f);
        }
        if !self.node_silent(protocol::DSP_NODE) {
            self.dsp_frames(sample, at);
        }
    }

    fn dsp_frames(&mut self, sample: u32, at: Duration) {
        let (w, imu) = match &self.dsp {
            Some(d) if sample != protocol::NO_SAMPLE && (sample as usize) < d.com.len() => {
                (d.foot_wrenches(sample as usize), d.imu(sample as usize))
            }
            Some(d) => {
                let half = d.mass * G / 2.0;
                ([[0.0, 0.0, half], [0.0; 3], [0.0, 0.0, half], [0.0; 3]], ([0.0; 3], [0.0, 0.0, G]))
            }
            None => ([[0.0; 3]; 4], ([0.0; 3], [0.0, 0.0, G])),
        };
        use protocol::*;
        let frames = [
            encode_triple(ID_FT_LEFT_FORCE, w[0], FORCE_LSB),
            encode_triple(ID_FT_LEFT_TORQUE, w[1], TORQUE_LSB),
            encode_triple(ID_FT_RIGHT_FORCE, w[2], FORCE_LSB),
            encode_triple(ID_FT_RIGHT_TORQUE, w[3], TORQUE_LSB),
            encode_triple(ID_IMU_GYRO, imu.0, GYRO_LSB),
            encode_triple(ID_IMU_ACCEL, imu.1, ACCEL_LSB),
        ];
        for f in frames {
            self.emit(at, f);
        }
    }

    /// Time-driven work up to `t`: heartbeats and the SYNC watchdog.
    pub fn tick(&mut self, t: Duration) {
        self.advance(t);
        let timeout = Duration::from_secs_f64(self.cfg.sync_timeout);
        for idx in 0..self.nodes.len() {
            let n = &self.nodes[idx];
            if n.state == DriveState::OperationEnabled && n.last_sync.is_some_and(|s| self.t > s + timeout) {
                self.fault(idx, fault_bits::SYNC_LOST, DriveState::QuickStopActive);
            }
            let n = &self.nodes[idx];
            if self.t >= n.next_heartbeat {
                let (node, state, faults) = (n.node, n.state, n.faults);
                self.nodes[idx].next_heartbeat += Duration::from_secs_f64(protocol::HEARTBEAT_PERIOD);
                if self.nodes[idx].next_heartbeat <= self.t {
                    self.nodes[idx].next_heartbeat = self.t + Duration::from_secs_f64(protocol::HEARTBEAT_PERIOD);
                }
                if !self.node_silent(node) {
                    self.emit(self.t, protocol::encode_heartbeat(node, state, faults));
                }
            }
        }
    }

    /// Next frame the firmware sends at or before `t`.
    pub fn pop_due(&mut self, t: Duration) -> Option<(Duration, Frame)> {
        // Replies are emitted in time order except for injected lateness: take the earliest due.
        let pos = self.out.iter().enumerate().filter(|(_, (at, _))| *at <= t).min_by_key(|(_, (at, _))| *at)?.0;
        self.out.remove(pos)
    }

    /// When the next queued frame is due.
    pub fn next_due(&self) -> Option<Duration> {
        self.out.iter().map(|(at, _)| *at).min()
    }
}

/// The in-process simulated robot for `bundle`: drives power up at `initial` (the robot's standing
/// posture when `None`), the DSP reports the bundle's forces, and every injection is routed to the
/// bus or the firmware.
pub fn sim_transport(
    robot: &crate::robot::RobotSetup,
    layout: &Layout,
    playable: &crate::load::Playable,
    injections: &[Injection],
    cfg: FirmwareConfig,
    initial: Option<&[f64]>,
) -> crate::transport::SimTransport {
    let init = initial.unwrap_or(&robot.standing);
    let fw = Firmware::new(layout.clone(), robot.joints.clone(), init, cfg)
        .with_dsp(DspReference::from_bundle(&playable.bundle, robot.total_mass));
    let mut t = crate::transport::SimTransport::new(fw);
    for i in injections {
        t.inject(i);
    }
    t
}
