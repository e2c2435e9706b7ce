//! The playback state machine (in the spirit of CiA 402):
//!
//! ```text
//! Precheck ──all nodes alive, positions near the first sample──▶ Enabling ──all enabled──▶ Ramp
//!   ──start posture reached──▶ Play ──last sample──▶ Hold ──hold time──▶ QUICK_STOP (drives hold), exit 0
//! any fault / first Ctrl-C ──▶ Stopping (decelerate every joint) ──▶ Hold ──▶ QUICK_STOP, exit 3 / 4
//! second Ctrl-C ──▶ DISABLE_VOLTAGE, exit 4
//! bus-off / transmit queue stuck ──▶ nothing can be sent: the drives quick-stop on their SYNC
//!   watchdog; exit 3
//! ```
//!
//! Each cycle runs against an absolute deadline `t0 + c·T` of the [`Clock`] (no drift): wake, read
//! everything received, check, compute the setpoint, re-check it against the soft limits, send SYNC
//! and the setpoint frames. Nothing is allocated per cycle.

use crate::candump::{CAN_ERR_BUSOFF, CandumpWriter};
use crate::clock::Clock;
use crate::inject::{FaultKind, Injection};
use crate::load::Playable;
use crate::protocol::{self, DriveCommand, DriveState, EventCode, FaultCode, Frame, FrameKind, Layout, MasterState};
use crate::robot::RobotSetup;
use crate::transport::{RxItem, Transport, TxError};
use std::fmt::{self, Write as _};
use std::io::Write;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

/// Tunables of playback and safety. Defaults are documented in `README-runtime.md`.
#[derive(Clone, Debug)]
pub struct PlayConfig {
    /// Largest joint speed of the ramp to the start posture (rad/s; also ≤ half the joint limit).
    pub ramp_velocity: f64,
    /// Precheck: largest |measured − first sample| per joint (rad).
    pub start_tolerance: f64,
    /// Precheck and enabling must finish within this (s).
    pub precheck_timeout: f64,
    /// Master-side following-error limit per joint (rad), robot joint order.
    pub following_limit: Vec<f64>,
    /// Feedback watchdog: a node's newest feedback may be this many cycles old.
    pub feedback_timeout_cycles: u32,
    /// Heartbeat watchdog (s).
    pub heartbeat_timeout: f64,
    /// Deceleration of the controlled stop (rad/s²).
    pub stop_deceleration: f64,
    /// Hold the final / stopped posture this long before handing over to the drives' hold (s).
    pub hold_time: f64,
    /// Transmit-queue-full: retries per frame and the wait between them.
    pub tx_retries: u32,
    pub tx_retry_wait: Duration,
    /// A wake-up later than this many periods is a fault (the drives' SYNC watchdog is 4 periods).
    pub deadline_miss_periods: f64,
    /// More error frames than this within one second is a fault.
    pub error_frame_limit: u32,
}

impl PlayConfig {
    pub fn for_robot(robot: &RobotSetup) -> Self {
        PlayConfig {
            ramp_velocity: 0.5,
            start_tolerance: 0.35,
            precheck_timeout: 1.0,
            following_limit: vec![0.05; robot.joints.len()],
            feedback_timeout_cycles: 3,
            heartbeat_timeout: 3.5 * protocol::HEARTBEAT_PERIOD,
            stop_deceleration: 40.0,
            hold_time: 0.5,
            tx_retries: 3,
            tx_retry_wait: Duration::from_micros(100),
            deadline_miss_periods: 3.0,
            error_frame_limit: 10,
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Played to the end and holding.
    Completed,
    /// A fault stopped the run (decelerated and holding, or the drives' own watchdog hold).
    Fault(FaultCode),
    /// Ctrl-C: controlled stop, holding.
    Interrupted,
    /// Second Ctrl-C: drives disabled.
    DrivesDisabled,
}

impl Ending {
    /// 0 ok, 3 fault → controlled stop, 4 interrupted (1 and 2 are used before playback starts).
    pub fn exit_code(self) -> u8 {
        match self {
            Ending::Completed => 0,
            Ending::Fault(_) => 3,
            Ending::Interrupted | Ending::DrivesDisabled => 4,
        }
    }
}

/// Something worth telling the operator, with when it happened.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub cycle: u64,
    pub t: f64,
    pub text: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FaultRecord {
    pub cycle: u64,
    pub t: f64,
    pub code: FaultCode,
    pub detail: String,
    /// What the master did about it.
    pub action: String,
}

/// Wake-up lateness statistics (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lateness {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub ending: Ending,
    pub cycles: u64,
    pub samples_played: usize,
    pub sample_count: usize,
    pub ramp_cycles: u64,
    /// Cycles from the first fault (or Ctrl-C) to standing still.
    pub stop_cycles: Option<u64>,
    pub overruns: u64,
    pub lateness: Lateness,
    /// (joint, largest |setpoint − measured| seen, rad)
    pub max_following: Vec<(String, f64)>,
    pub faults: Vec<FaultRecord>,
    pub tx_retries: u64,
    pub error_frames: u64,
    pub frames_sent: u64,
    pub frames_received: u64,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ending = match self.ending {
            Ending::Completed => "completed, holding the final posture".to_string(),
            Ending::Fault(c @ (FaultCode::BusOff | FaultCode::TxQueueFull)) => {
                format!(
                    "FAULT ({}): nothing could be sent; the drives quick-stop and hold on their SYNC watchdog",
                    c.name()
                )
            }
            Ending::Fault(FaultCode::PrecheckFailed) => "FAULT (precheck failed): nothing moved".to_string(),
            Ending::Fault(c) => format!("FAULT ({}), controlled stop, holding", c.name()),
            Ending::Interrupted => "interrupted (Ctrl-C), controlled stop, holding".to_string(),
            Ending::DrivesDisabled => "interrupted twice: drives disabled".to_string(),
        };
        writeln!(f, "run summary: {ending}")?;
        writeln!(
            f,
            "  cycles {} (ramp {}), samples played {}/{}, overruns {}",
            self.cycles, self.ramp_cycles, self.samples_played, self.sample_count, self.overruns
        )?;
        writeln!(
            f,
            "  wake-up lateness p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
            self.lateness.p50 * 1e3,
            self.lateness.p99 * 1e3,
            self.lateness.max * 1e3
        )?;
        writeln!(
            f,
            "  frames sent {}, received {}, tx retries {}, error frames {}",
            self.frames_sent, self.frames_received, self.tx_retries, self.error_frames
        )?;
        if let Some(s) = self.stop_cycles {
            writeln!(f, "  stopped within {s} cycles of the fault")?;
        }
        write!(f, "  max following error (mrad):")?;
        for (name, e) in &self.max_following {
            write!(f, " {name} {:.2}", e * 1e3)?;
        }
        writeln!(f)?;
        if self.faults.is_empty() {
            writeln!(f, "  faults: none")?;
        }
        // Faults of one kind in one cycle (e.g. every drive reporting the same lost SYNC) print once.
        let mut i = 0;
        while i < self.faults.len() {
            let x = &self.faults[i];
            let same = self.faults[i..].iter().take_while(|y| y.cycle == x.cycle && y.code == x.code).count();
            write!(
                f,
                "  fault at t={:.3} s (cycle {}): {}: {} -> {}",
                x.t,
                x.cycle,
                x.code.name(),
                x.detail,
                x.action
            )?;
            if same > 1 {
                write!(f, " (+{} more {} in this cycle)", same - 1, x.code.name())?;
            }
            writeln!(f)?;
            i += same;
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Precheck,
    Enabling,
    Ramp { n: u64, i: u64 },
    Play { k: usize },
    Hold { left: u64 },
    Stopping,
}

const RING: usize = 16;

/// Everything one run needs; [`Player::run`] consumes it.
pub struct Player<'a> {
    robot: &'a RobotSetup,
    layout: &'a Layout,
    cfg: PlayConfig,
    clock: &'a mut dyn Clock,
    transport: &'a mut dyn Transport,
    log: Option<CandumpWriter<Box<dyn Write + 'a>>>,
    interrupts: &'a AtomicU32,
    sigints: Vec<Duration>,
    on_event: Box<dyn FnMut(&Event) + 'a>,
}

/// Per-run state (allocated once).
struct State {
    period: f64,
    cycle: u64,
    t0: Duration,
    now: Duration,
    phase: Phase,
    /// Ending to report once the hold finishes.
    ending: Ending,
    sp: Vec<f64>,
    prev_sp: Vec<f64>,
    ramp_from: Vec<f64>,
    stop_vel: Vec<f64>,
    meas: Vec<f64>,
    /// Ring of sent setpoints by cycle (`RING` deep) and whether the slot holds one.
    sp_ring: Vec<f64>,
    sp_ring_cycle: [u64; RING],
    /// Per feedback chunk: cycle of the SYNC its newest frame was sampled at, and its status byte.
    fb_cycle: Vec<Option<u64>>,
    fb_status: Vec<u8>,
    /// Per feedback chunk / joint / live node: a fault was already reported (report once).
    fb_reported: Vec<bool>,
    follow_reported: Vec<bool>,
    hb_reported: Vec<bool>,
    /// Per live node (layout.live_nodes order): last heartbeat time and state.
    hb_time: Vec<Option<Duration>>,
    hb_state: Vec<u8>,
    last_sync_cycle: Option<u64>,
    max_follow: Vec<f64>,
    lateness_us: Vec<u32>,
    overruns: u64,
    samples_played: usize,
    ramp_cycles: u64,
    stop_start: Option<u64>,
    stop_cycles: Option<u64>,
    faults: Vec<FaultRecord>,
    tx_retries: u64,
    error_frames: u64,
    error_window: (Duration, u32),
    frames_sent: u64,
    frames_received: u64,
    bus_dead: bool,
    phase_started: Duration,
    handled_interrupts: u32,
    rx_cmd_pending: Option<(u8, DriveCommand)>,
}

impl<'a> Player<'a> {
    pub fn new(
        robot: &'a RobotSetup,
        layout: &'a Layout,
        cfg: PlayConfig,
        clock: &'a mut dyn Clock,
        transport: &'a mut dyn Transport,
        interrupts: &'a AtomicU32,
    ) -> Self {
        Player {
            robot,
            layout,
            cfg,
            clock,
            transport,
            log: None,
            interrupts,
            sigints: Vec::new(),
            on_event: Box::new(|_| {}),
        }
    }

    /// Writes every frame sent and received in `candump -L` format; timestamps are `epoch + t`.
    pub fn with_log(mut self, out: Box<dyn Write + 'a>, epoch: Duration) -> Self {
        let iface = self.transport.iface().to_string();
        self.log = Some(CandumpWriter::new(out, &iface, epoch));
        self
    }

    pub fn on_event(mut self, f: impl FnMut(&Event) + 'a) -> Self {
        self.on_event = Box::new(f);
        self
    }

    /// `sigint@t` injections become Ctrl-C presses at those playback times; others are ignored here.
    pub fn with_injections(mut self, injections: &[Injection]) -> Self {
        for i in injections {
            if i.kind == FaultKind::Sigint {
                self.sigints.push(i.at);
            }
        }
        self.sigints.sort();
        self
    }

    pub fn run(mut self, playable: &Playable) -> Summary {
        let nj = self.robot.joints.len();
        let period = playable.bundle.header.control_period;
        let n = playable.sample_count();
        let expected =
            (self.cfg.precheck_timeout / period) as usize + n + (self.cfg.hold_time / period) as usize + 4096;
        let t0 = self.clock.now();
        let mut st = State {
            period,
            cycle: 0,
            t0,
            now: t0,
            phase: Phase::Precheck,
            ending: Ending::Completed,
            sp: vec![0.0; nj],
            prev_sp: vec![0.0; nj],
            ramp_from: vec![0.0; nj],
            stop_vel: vec![0.0; nj],
            meas: vec![0.0; nj],
            sp_ring: vec![0.0; RING * nj],
            sp_ring_cycle: [u64::MAX; RING],
            fb_cycle: vec![None; self.layout.feedback.len()],
            fb_status: vec![0; self.layout.feedback.len()],
            fb_reported: vec![false; self.layout.feedback.len()],
            follow_reported: vec![false; nj],
            hb_reported: vec![false; self.layout.live_nodes().count()],
            hb_time: vec![None; self.layout.live_nodes().count()],
            hb_state: vec![0; self.layout.live_nodes().count()],
            last_sync_cycle: None,
            max_follow: vec![0.0; nj],
            lateness_us: Vec::with_capacity(expected),
            overruns: 0,
            samples_played: 0,
            ramp_cycles: 0,
            stop_start: None,
            stop_cycles: None,
            faults: Vec::new(),
            tx_retries: 0,
            error_frames: 0,
            error_window: (Duration::ZERO, 0),
            frames_sent: 0,
            frames_received: 0,
            bus_dead: false,
            phase_started: t0,
            handled_interrupts: 0,
            rx_cmd_pending: Some((0, DriveCommand::Shutdown)),
        };
        let ending = self.main_loop(&mut st, playable);
        if let Some(log) = self.log.as_mut() {
            let _ = log.flush();
        }
        let mut late = std::mem::take(&mut st.lateness_us);
        late.sort_unstable();
        let pick = |q: f64| -> f64 {
            if late.is_empty() { 0.0 } else { late[((late.len() - 1) as f64 * q).round() as usize] as f64 * 1e-6 }
        };
        Summary {
            ending,
            cycles: st.cycle,
            samples_played: st.samples_played,
            sample_count: n,
            ramp_cycles: st.ramp_cycles,
            stop_cycles: st.stop_cycles,
            overruns: st.overruns,
            lateness: Lateness { p50: pick(0.5), p99: pick(0.99), max: late.last().map_or(0.0, |&v| v as f64 * 1e-6) },
            max_following: self
                .robot
                .joints
                .iter()
                .map(|j| j.name.clone())
                .zip(st.max_follow.iter().copied())
                .collect(),
            faults: st.faults,
            tx_retries: st.tx_retries,
            error_frames: st.error_frames,
            frames_sent: st.frames_sent,
            frames_received: st.frames_received,
        }
    }

    fn event(&mut self, st: &State, text: String) {
        let e = Event { cycle: st.cycle, t: (st.now - st.t0).as_secs_f64(), text };
        (self.on_event)(&e);
    }

    fn main_loop(&mut self, st: &mut State, playable: &Playable) -> Ending {
        let period = Duration::from_secs_f64(st.period);
        let n = playable.sample_count();
        loop {
            let deadline = st.t0 + period.mul_f64(st.cycle as f64);
            self.clock.sleep_until(deadline);
            st.now = self.clock.now();
            let late = st.now.saturating_sub(deadline);
            st.lateness_us.push(late.as_micros().min(u32::MAX as u128) as u32);
            if late > period {
                st.overruns += 1;
            }
            let t_rel = st.now - st.t0;
            while self.sigints.first().is_some_and(|&t| t <= t_rel) {
                self.sigints.remove(0);
                self.interrupts.fetch_add(1, Ordering::SeqCst);
            }
            self.drain(st);

            // Ctrl-C: first → controlled stop, second → disable the drives.
            let presses = self.interrupts.load(Ordering::SeqCst);
            if presses >= 2 && st.handled_interrupts < 2 {
                st.handled_interrupts = 2;
                let _ = self.send(st, &protocol::encode_drive_cmd(0, DriveCommand::DisableVoltage));
                let _ = self.send_event(st, EventCode::DrivesDisabled, FaultCode::Interrupted, 0, 0xFF);
                self.event(st, "second Ctrl-C: DRIVE_CMD disable voltage sent to every drive".into());
                return Ending::DrivesDisabled;
            }
            if presses >= 1 && st.handled_interrupts == 0 {
                st.handled_interrupts = 1;
                let moving = !matches!(st.phase, Phase::Precheck | Phase::Enabling);
                let _ = self.send_event(st, EventCode::Interrupt, FaultCode::Interrupted, 0, 0xFF);
                if moving {
                    self.event(st, "Ctrl-C: controlled stop (press again to disable the drives)".into());
                    self.start_stop(st, Ending::Interrupted);
                } else {
                    self.event(st, "Ctrl-C before motion: drives stay disabled".into());
                    let _ = self.send(st, &protocol::encode_drive_cmd(0, DriveCommand::Shutdown));
                    return Ending::Interrupted;
                }
            }

            if late.as_secs_f64() > self.cfg.deadline_miss_periods * st.period && st.cycle > 0 {
                self.fault(
                    st,
                    FaultCode::DeadlineMiss,
                    format!("woke {:.1} ms late", late.as_secs_f64() * 1e3),
                    0,
                    None,
                );
            }
            self.check(st);
            if st.bus_dead {
                return st.ending;
            }
            if matches!(st.ending, Ending::Fault(_)) && matches!(st.phase, Phase::Precheck) {
                return self.abort_before_motion(st);
            }

            let mut state = MasterState::Precheck;
            let mut sample = protocol::NO_SAMPLE;
            let mut send_setpoints = true;
            match st.phase {
                Phase::Precheck => {
                    if let Some(ending) = self.precheck(st, playable) {
                        return ending;
                    }
                    // From the enabling cycle on, every SYNC is followed by setpoints (hold = measured).
                    send_setpoints = !matches!(st.phase, Phase::Precheck);
                }
                Phase::Enabling => {
                    state = MasterState::Enabling;
                    st.sp.copy_from_slice(&st.prev_sp);
                    if self.all_enabled(st) {
                        st.ramp_from.copy_from_slice(&st.meas);
                        let target = playable.q_at(0);
                        let mut cycles = 1u64;
                        for (j, ch) in self.robot.joints.iter().enumerate() {
                            let v = self.cfg.ramp_velocity.min(0.5 * ch.velocity);
                            let c = ((target[j] - st.ramp_from[j]).abs() / (v * st.period)).ceil() as u64;
                            cycles = cycles.max(c);
                        }
                        st.phase = Phase::Ramp { n: cycles, i: 0 };
                        let _ = self.send_event(st, EventCode::RampStart, FaultCode::None, 0, 0xFF);
                        self.event(st, format!("all drives enabled; ramping to the start posture in {cycles} cycles"));
                    } else if (st.now - st.phase_started).as_secs_f64() > self.cfg.precheck_timeout {
                        let missing = self.not_enabled(st);
                        self.fault(st, FaultCode::PrecheckFailed, format!("drives not enabled: {missing}"), 0, None);
                        return self.abort_before_motion(st);
                    }
                }
                _ => {}
            }
            match st.phase {
                Phase::Ramp { n: rn, i } => {
                    state = MasterState::Ramp;
                    let target = playable.q_at(0);
                    let s = (i + 1) as f64 / rn as f64;
                    for ((sp, &from), &to) in st.sp.iter_mut().zip(&st.ramp_from).zip(target) {
                        *sp = from + (to - from) * s;
                    }
                    st.ramp_cycles += 1;
                    st.phase = if i + 1 >= rn { Phase::Play { k: 0 } } else { Phase::Ramp { n: rn, i: i + 1 } };
                }
                Phase::Play { k } => {
                    state = MasterState::Play;
                    if k == 0 {
                        let _ = self.send_event(st, EventCode::PlayStart, FaultCode::None, 0, 0xFF);
                        self.event(st, format!("playing {n} samples ({:.3} s)", playable.duration()));
                    }
                    st.sp.copy_from_slice(playable.q_at(k));
                    sample = k as u32;
                    st.samples_played = k + 1;
                    if k + 1 >= n {
                        st.phase = Phase::Hold { left: self.hold_cycles(st) };
                        let _ = self.send_event(st, EventCode::PlayEnd, FaultCode::None, 0, 0xFF);
                        self.event(st, "last sample sent; holding the final posture".into());
                    } else {
                        st.phase = Phase::Play { k: k + 1 };
                    }
                }
                Phase::Stopping => {
                    state = MasterState::Stopping;
                    if !self.stop_step(st) {
                        let cycles = st.cycle + 1 - st.stop_start.unwrap_or(st.cycle);
                        st.stop_cycles = Some(cycles);
                        st.phase = Phase::Hold { left: self.hold_cycles(st) };
                        let _ = self.send_event(
                            st,
                            EventCode::StopComplete,
                            st.faults.first().map_or(FaultCode::Interrupted, |f| f.code),
                            0,
                            0xFF,
                        );
                        self.event(st, format!("controlled stop complete after {cycles} cycles; holding"));
                    }
                }
                Phase::Hold { left } => {
                    state = MasterState::Hold;
                    st.sp.copy_from_slice(&st.prev_sp);
                    if left == 0 {
                        let _ = self.send(st, &protocol::encode_drive_cmd(0, DriveCommand::QuickStop));
                        self.event(st, "hold handed to the drives (DRIVE_CMD quick stop: hold position)".into());
                        return st.ending;
                    }
                    st.phase = Phase::Hold { left: left - 1 };
                }
                _ => {}
            }

            if send_setpoints && let Some(bad) = self.soft_limit_violation(st) {
                let (j, why) = bad;
                let name = self.robot.joints[j].name.clone();
                self.fault(
                    st,
                    FaultCode::SoftLimit,
                    format!("{name}: {why}; setpoint not sent"),
                    self.robot.joints[j].can_node,
                    Some(j),
                );
                state = MasterState::Stopping;
                // Replace the refused setpoint by the first decelerating step.
                self.stop_step(st);
            }

            if let Some((node, cmd)) = st.rx_cmd_pending.take()
                && self.send(st, &protocol::encode_drive_cmd(node, cmd)).is_err()
            {
                return st.ending;
            }
            let hb_every = (protocol::HEARTBEAT_PERIOD / st.period).round().max(1.0) as u64;
            if st.cycle.is_multiple_of(hb_every) && self.send(st, &protocol::encode_master_heartbeat(state)).is_err() {
                return st.ending;
            }
            let seq = st.cycle as u16;
            if self.send(st, &protocol::encode_sync(seq, state, sample)).is_err() {
                return st.ending;
            }
            st.last_sync_cycle = Some(st.cycle);
            if send_setpoints {
                for c in 0..self.layout.setpoint.len() {
                    let chunk = self.layout.setpoint[c];
                    // Range was checked by the soft-limit check (limits lie inside the frame range).
                    let f = match protocol::encode_setpoint(&chunk, &st.sp) {
                        Ok(f) => f,
                        Err(e) => {
                            let name = self.robot.joints[e.joint].name.clone();
                            self.fault(
                                st,
                                FaultCode::SoftLimit,
                                format!("{name}: {} rad does not fit a frame", e.value),
                                0,
                                Some(e.joint),
                            );
                            continue;
                        }
                    };
                    if self.send(st, &f).is_err() {
                        return st.ending;
                    }
                }
                let slot = (st.cycle as usize) % RING;
                let nj = st.sp.len();
                st.sp_ring[slot * nj..(slot + 1) * nj].copy_from_slice(&st.sp);
                st.sp_ring_cycle[slot] = st.cycle;
                // Velocity of the last step, for a controlled stop.
                if !matches!(st.phase, Phase::Stopping) {
                    for j in 0..nj {
                        st.stop_vel[j] = (st.sp[j] - st.prev_sp[j]) / st.period;
                    }
                }
                st.prev_sp.copy_from_slice(&st.sp);
            }
            st.cycle += 1;
        }
    }

    /// One cycle of the controlled stop: every joint's speed drops by `stop_deceleration · T`,
    /// positions stay inside the joint limits. Returns whether anything still moves.
    fn stop_step(&self, st: &mut State) -> bool {
        let dv = self.cfg.stop_deceleration * st.period;
        let mut moving = false;
        for j in 0..st.sp.len() {
            let v = st.stop_vel[j];
            let v = if v.abs() <= dv { 0.0 } else { v - dv * v.signum() };
            st.stop_vel[j] = v;
            moving |= v != 0.0;
            let ch = &self.robot.joints[j];
            st.sp[j] = (st.prev_sp[j] + v * st.period).clamp(ch.lower, ch.upper);
        }
        moving
    }

    fn hold_cycles(&self, st: &State) -> u64 {
        (self.cfg.hold_time / st.period).round() as u64
    }

    /// Precheck: every node's heartbeat and fresh feedback; then the start-posture tolerance.
    fn precheck(&mut self, st: &mut State, playable: &Playable) -> Option<Ending> {
        let alive = st.hb_time.iter().all(|t| t.is_some())
            && st.fb_cycle.iter().all(|c| c.is_some_and(|c| st.last_sync_cycle.is_some_and(|s| s <= c + 1)));
        if alive {
            let first = playable.q_at(0);
            let worst = (0..first.len())
                .map(|j| (j, (st.meas[j] - first[j]).abs()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            if worst.1 > self.cfg.start_tolerance {
                let name = self.robot.joints[worst.0].name.clone();
                let (m, f) = (st.meas[worst.0], first[worst.0]);
                self.fault(
                    st,
                    FaultCode::PrecheckFailed,
                    format!(
                        "{name} is at {m:.4} rad, {:.4} rad from the first sample {f:.4} (tolerance {} rad)",
                        worst.1, self.cfg.start_tolerance
                    ),
                    self.robot.joints[worst.0].can_node,
                    Some(worst.0),
                );
                return Some(self.abort_before_motion(st));
            }
            let _ = self.send_event(st, EventCode::PrecheckOk, FaultCode::None, 0, 0xFF);
            self.event(
                st,
                format!("precheck ok: {} nodes alive, start posture within {:.4} rad", st.hb_time.len(), worst.1),
            );
            st.prev_sp.copy_from_slice(&st.meas);
            st.sp.copy_from_slice(&st.meas);
            st.phase = Phase::Enabling;
            st.phase_started = st.now;
            st.rx_cmd_pending = Some((0, DriveCommand::EnableOperation));
            return None;
        }
        if (st.now - st.phase_started).as_secs_f64() > self.cfg.precheck_timeout {
            let mut missing = String::new();
            for (i, node) in self.layout.live_nodes().enumerate() {
                if st.hb_time[i].is_none() {
                    let _ = write!(missing, " {} (no heartbeat)", protocol::node_name(node));
                }
            }
            for (c, chunk) in self.layout.feedback.iter().enumerate() {
                if st.fb_cycle[c].is_none() {
                    let _ = write!(missing, " {} (no feedback)", protocol::node_name(chunk.node));
                }
            }
            self.fault(st, FaultCode::PrecheckFailed, format!("controllers not answering:{missing}"), 0, None);
            return Some(self.abort_before_motion(st));
        }
        None
    }

    fn abort_before_motion(&mut self, st: &mut State) -> Ending {
        let _ = self.send(st, &protocol::encode_drive_cmd(0, DriveCommand::Shutdown));
        if let Some(f) = st.faults.last_mut() {
            f.action = "nothing moved; drives left disabled (DRIVE_CMD shutdown)".into();
        }
        st.ending
    }

    fn all_enabled(&self, st: &State) -> bool {
        let Some(s) = st.last_sync_cycle else { return false };
        st.fb_cycle.iter().zip(&st.fb_status).all(|(c, &status)| {
            c.is_some_and(|c| c + 1 >= s) && DriveState::from_bits(status) == DriveState::OperationEnabled
        })
    }

    fn not_enabled(&self, st: &State) -> String {
        let mut s = String::new();
        for (c, chunk) in self.layout.feedback.iter().enumerate() {
            if DriveState::from_bits(st.fb_status[c]) != DriveState::OperationEnabled {
                let _ = write!(s, " {}={:?}", protocol::node_name(chunk.node), DriveState::from_bits(st.fb_status[c]));
            }
        }
        s
    }

    /// Reads everything received so far.
    fn drain(&mut self, st: &mut State) {
        for _ in 0..4096 {
            let item = match self.transport.recv(st.now) {
                Ok(Some(i)) => i,
                Ok(None) => break,
                Err(e) => {
                    self.fault(st, FaultCode::BusErrors, format!("receive failed: {e}"), 0, None);
                    break;
                }
            };
            st.frames_received += 1;
            match item {
                RxItem::Frame(f) => {
                    if let Some(log) = self.log.as_mut() {
                        let _ = log.frame(st.now - st.t0, &f);
                    }
                    self.on_frame(st, &f);
                }
                RxItem::Error { class, data } => {
                    if let Some(log) = self.log.as_mut() {
                        let _ = log.error_frame(st.now - st.t0, class, &data);
                    }
                    st.error_frames += 1;
                    if class & CAN_ERR_BUSOFF != 0 {
                        st.bus_dead = true;
                        self.fault(st, FaultCode::BusOff, "the CAN controller reported bus-off".into(), 0, None);
                    } else {
                        if st.now > st.error_window.0 + Duration::from_secs(1) {
                            st.error_window = (st.now, 0);
                        }
                        st.error_window.1 += 1;
                        if st.error_window.1 > self.cfg.error_frame_limit {
                            let n = st.error_window.1;
                            self.fault(
                                st,
                                FaultCode::BusErrors,
                                format!("{n} error frames within 1 s (class {class:#x})"),
                                0,
                                None,
                            );
                        }
                    }
                }
            }
        }
    }

    fn node_slot(&self, node: u8) -> Option<usize> {
        self.layout.live_nodes().position(|n| n == node)
    }

    fn on_frame(&mut self, st: &mut State, f: &Frame) {
        match self.layout.kind(f.id) {
            FrameKind::Feedback(c) => {
                let c = c as usize;
                let chunk = self.layout.feedback[c];
                let Some((seq8, status)) = protocol::decode_feedback(&chunk, f, &mut st.meas) else { return };
                let Some(last) = st.last_sync_cycle else { return };
                let age = (last as u8).wrapping_sub(seq8) as u64;
                if age > last {
                    return;
                }
                let sampled = last - age;
                if st.fb_cycle[c].is_some_and(|p| p > sampled) {
                    return;
                }
                st.fb_cycle[c] = Some(sampled);
                st.fb_status[c] = status;
                // Following error: measured at SYNC `sampled` against the setpoint sent the cycle before.
                if sampled >= 1 {
                    let slot = ((sampled - 1) as usize) % RING;
                    if st.sp_ring_cycle[slot] == sampled - 1
                        && matches!(
                            st.phase,
                            Phase::Ramp { .. } | Phase::Play { .. } | Phase::Hold { .. } | Phase::Stopping
                        )
                    {
                        let nj = st.sp.len();
                        for &j in chunk.joints() {
                            let e = (st.sp_ring[slot * nj + j] - st.meas[j]).abs();
                            if e > st.max_follow[j] {
                                st.max_follow[j] = e;
                            }
                            if e > self.cfg.following_limit[j] && !st.follow_reported[j] {
                                st.follow_reported[j] = true;
                                let name = self.robot.joints[j].name.clone();
                                let lim = self.cfg.following_limit[j];
                                self.fault(
                                    st,
                                    FaultCode::FollowingError,
                                    format!("{name}: |setpoint - measured| = {e:.4} rad > {lim} rad"),
                                    chunk.node,
                                    Some(j),
                                );
                            }
                        }
                    }
                }
            }
            FrameKind::Heartbeat(node) => {
                if let Some(i) = self.node_slot(node) {
                    st.hb_time[i] = Some(st.now);
                    st.hb_state[i] = f.data[0];
                }
            }
            FrameKind::Emcy(node) if f.len >= 2 && !matches!(st.phase, Phase::Precheck) => {
                let (bits, state) = (f.data[0], f.data[1]);
                self.fault(
                    st,
                    FaultCode::DriveFault,
                    format!(
                        "{} EMCY: fault bits {bits:#04x}, state {:?}",
                        protocol::node_name(node),
                        DriveState::from_bits(state)
                    ),
                    node,
                    None,
                );
            }
            _ => {}
        }
    }

    /// Watchdogs and drive states (only once the drives are enabled).
    fn check(&mut self, st: &mut State) {
        if matches!(st.phase, Phase::Precheck) {
            return;
        }
        let Some(last) = st.last_sync_cycle else { return };
        for c in 0..self.layout.feedback.len() {
            let chunk = self.layout.feedback[c];
            let age = st.fb_cycle[c].map_or(u64::MAX, |s| last.saturating_sub(s));
            if age > self.cfg.feedback_timeout_cycles as u64 && !st.fb_reported[c] {
                st.fb_reported[c] = true;
                let detail =
                    format!("no feedback from {} for {} cycles", protocol::node_name(chunk.node), age.min(last + 1));
                self.fault(st, FaultCode::FeedbackLost, detail, chunk.node, Some(chunk.joints()[0]));
            }
            let status = st.fb_status[c];
            let drive = DriveState::from_bits(status);
            let bad = status & protocol::fault_bits::ALL != 0
                || (!matches!(st.phase, Phase::Enabling) && drive != DriveState::OperationEnabled);
            if bad && st.fb_cycle[c].is_some() && !st.fb_reported[c] {
                st.fb_reported[c] = true;
                let detail = format!(
                    "{} reports state {drive:?}, fault bits {:#04x}",
                    protocol::node_name(chunk.node),
                    status & protocol::fault_bits::ALL
                );
                self.fault(st, FaultCode::DriveFault, detail, chunk.node, Some(chunk.joints()[0]));
            }
        }
        let timeout = Duration::from_secs_f64(self.cfg.heartbeat_timeout);
        for i in 0..st.hb_time.len() {
            if let Some(t) = st.hb_time[i]
                && st.now > t + timeout
                && !st.hb_reported[i]
            {
                st.hb_reported[i] = true;
                let node = self.layout.live_nodes().nth(i).unwrap_or(0);
                self.fault(
                    st,
                    FaultCode::HeartbeatLost,
                    format!(
                        "no heartbeat from {} for {:.0} ms",
                        protocol::node_name(node),
                        (st.now - t).as_secs_f64() * 1e3
                    ),
                    node,
                    None,
                );
            }
        }
    }

    /// First problem of the setpoint about to be sent: outside the joint limits or faster than the
    /// velocity limit (both with half an LSB of quantisation slack).
    fn soft_limit_violation(&self, st: &State) -> Option<(usize, String)> {
        let slack = 0.5 * protocol::ANGLE_LSB + 1e-9;
        let first = matches!(st.phase, Phase::Enabling) || st.sp_ring_cycle.iter().all(|&c| c == u64::MAX);
        for (j, ch) in self.robot.joints.iter().enumerate() {
            let q = st.sp[j];
            if !(q >= ch.lower - slack && q <= ch.upper + slack) {
                return Some((j, format!("setpoint {q:.4} rad outside [{}, {}]", ch.lower, ch.upper)));
            }
            if !first {
                let v = (q - st.prev_sp[j]).abs() / st.period;
                if v > ch.velocity * (1.0 + 1e-6) + 2.0 * slack / st.period {
                    return Some((j, format!("setpoint step {v:.3} rad/s above the {} rad/s limit", ch.velocity)));
                }
            }
        }
        None
    }

    /// Records a fault; the first one during motion starts the controlled stop.
    fn fault(&mut self, st: &mut State, code: FaultCode, detail: String, node: u8, joint: Option<usize>) {
        let moving = matches!(st.phase, Phase::Ramp { .. } | Phase::Play { .. } | Phase::Hold { .. } | Phase::Enabling);
        let first = st.faults.is_empty() && !matches!(st.ending, Ending::Interrupted);
        let action = if st.bus_dead || matches!(code, FaultCode::BusOff | FaultCode::TxQueueFull) {
            "nothing can be sent: the drives quick-stop and hold on their SYNC watchdog".to_string()
        } else if matches!(st.phase, Phase::Stopping) || !first {
            "already stopping; recorded".to_string()
        } else if moving {
            "controlled stop: decelerate every joint, then hold".to_string()
        } else {
            "before motion".to_string()
        };
        self.event(st, format!("FAULT {}: {detail} -> {action}", code.name()));
        st.faults.push(FaultRecord { cycle: st.cycle, t: (st.now - st.t0).as_secs_f64(), code, detail, action });
        if !st.bus_dead && !matches!(code, FaultCode::TxQueueFull) {
            let _ = self.send_event(st, EventCode::Fault, code, node, joint.map_or(0xFF, |j| j as u8));
        }
        if first && !matches!(st.ending, Ending::Fault(_)) {
            st.ending = Ending::Fault(code);
        }
        if moving && first {
            self.start_stop(st, Ending::Fault(code));
        }
    }

    fn start_stop(&mut self, st: &mut State, ending: Ending) {
        if matches!(st.phase, Phase::Stopping) {
            return;
        }
        if !matches!(st.ending, Ending::Fault(_)) {
            st.ending = ending;
        }
        st.stop_start = Some(st.cycle);
        st.phase = Phase::Stopping;
    }

    fn send_event(
        &mut self,
        st: &mut State,
        ev: EventCode,
        code: FaultCode,
        node: u8,
        joint: u8,
    ) -> Result<(), TxError> {
        self.send(st, &protocol::encode_event(ev, code, node, joint, st.cycle as u32))
    }

    /// Sends one frame with the bounded transmit-queue retry.
    fn send(&mut self, st: &mut State, f: &Frame) -> Result<(), TxError> {
        if st.bus_dead {
            return Err(TxError::BusOff);
        }
        let mut tries = 0;
        loop {
            match self.transport.send(f, st.now) {
                Ok(()) => {
                    st.frames_sent += 1;
                    if let Some(log) = self.log.as_mut() {
                        let _ = log.frame(st.now - st.t0, f);
                    }
                    return Ok(());
                }
                Err(TxError::QueueFull) if tries < self.cfg.tx_retries => {
                    tries += 1;
                    st.tx_retries += 1;
                    let wait = st.now + self.cfg.tx_retry_wait;
                    self.clock.sleep_until(wait);
                    st.now = self.clock.now();
                }
                Err(e) => {
                    let code = match e {
                        TxError::QueueFull => FaultCode::TxQueueFull,
                        TxError::BusOff => FaultCode::BusOff,
                        TxError::Io(_) => FaultCode::BusErrors,
                    };
                    let detail = format!("sending {:03X} failed after {tries} retries: {e}", f.id);
                    st.bus_dead = true;
                    self.fault(st, code, detail, 0, None);
                    return Err(e);
                }
            }
        }
    }
}

/// Installs the process's Ctrl-C (SIGINT) handler: it only bumps `counter`, which the control loop
/// polls once per cycle (first press → controlled stop, second → disable the drives).
/// `ctrlc` runs the handler on its own thread, so nothing async-signal-unsafe happens in a signal context.
pub fn install_ctrlc_handler(counter: &'static AtomicU32) -> Result<(), String> {
    ctrlc::set_handler(move || {
        counter.fetch_add(1, Ordering::SeqCst);
    })
    .map_err(|e| e.to_string())
}
