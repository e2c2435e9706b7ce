//! `cargo bench -p runtime --bench cycle`
//!
//! - `master_cycle`: the master's per-cycle work for THBIP-II's 14 joints — wake (virtual clock),
//!   receive and decode 14 feedback + 6 DSP frames, watchdogs and following-error checks, the
//!   soft-limit check, encode and send SYNC + 4 setpoint frames — against a loop-back transport that
//!   answers every SYNC with ready-made feedback (no firmware emulation). Reported per cycle.
//! - `sim_run_60s`: a 60 s bundle played on the full simulated robot (firmware emulation, DSP,
//!   virtual clock, no sleeping); real-time factor = 60 s / time.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use runtime::clock::VirtualClock;
use runtime::load::{Playable, from_bundle};
use runtime::player::{PlayConfig, Player};
use runtime::protocol::{self, DriveState, FrameKind, Layout};
use runtime::robot::RobotSetup;
use runtime::transport::{RxItem, Transport, TxError};
use std::collections::VecDeque;
use std::hint::black_box;
use std::sync::atomic::AtomicU32;
use std::time::Duration;

/// Answers each SYNC with every node's feedback (positions = last setpoints, enabled) and the DSP
/// frames, plus heartbeats; allocation-free after warm-up.
struct Loopback {
    layout: Layout,
    q: Vec<f64>,
    state: DriveState,
    queue: VecDeque<RxItem>,
}

impl Transport for Loopback {
    fn iface(&self) -> &str {
        "bench"
    }

    fn send(&mut self, f: &protocol::Frame, _now: Duration) -> Result<(), TxError> {
        match self.layout.kind(f.id) {
            FrameKind::Setpoint(c) => {
                protocol::decode_setpoint(&self.layout.setpoint[c as usize], f, &mut self.q);
            }
            FrameKind::DriveCmd if f.data[1] == 2 => self.state = DriveState::OperationEnabled,
            FrameKind::DriveCmd if f.data[1] == 1 => self.state = DriveState::ReadyToSwitchOn,
            FrameKind::Sync => {
                let (seq, _, _) = protocol::decode_sync(f).unwrap();
                for c in &self.layout.feedback {
                    let st = protocol::status_byte(self.state, 0);
                    self.queue.push_back(RxItem::Frame(protocol::encode_feedback(c, &self.q, seq, st)));
                }
                for id in protocol::ID_FT_LEFT_FORCE..=protocol::ID_IMU_ACCEL {
                    self.queue.push_back(RxItem::Frame(protocol::encode_triple(
                        id,
                        [0.0, 0.0, 88.0],
                        protocol::FORCE_LSB,
                    )));
                }
                if seq % 20 == 0 {
                    for n in self.layout.live_nodes() {
                        self.queue.push_back(RxItem::Frame(protocol::encode_heartbeat(n, self.state, 0)));
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn recv(&mut self, _now: Duration) -> Result<Option<RxItem>, String> {
        Ok(self.queue.pop_front())
    }
}

fn setup(seconds: f64) -> (RobotSetup, Layout, Playable) {
    let robot = RobotSetup::thbip2().unwrap();
    let layout = Layout::new(&robot).unwrap();
    let b = runtime::fixture::squat_bundle(&robot, seconds, 0.25, 0.5).unwrap();
    let p = from_bundle(b, &robot, &layout).unwrap();
    (robot, layout, p)
}

fn master_cycle(c: &mut Criterion) {
    let (robot, layout, p) = setup(10.0);
    let mut cfg = PlayConfig::for_robot(&robot);
    cfg.hold_time = 0.0;
    // Cycles of one run: precheck waits for a heartbeat round, then ramp, play, hold.
    let cycles = {
        let mut clock = VirtualClock::new();
        let mut t = Loopback {
            layout: layout.clone(),
            q: robot.standing.clone(),
            state: DriveState::SwitchOnDisabled,
            queue: VecDeque::new(),
        };
        let irq = AtomicU32::new(0);
        let s = Player::new(&robot, &layout, cfg.clone(), &mut clock, &mut t, &irq).run(&p);
        assert_eq!(s.ending.exit_code(), 0, "{s}");
        s.cycles
    };
    let mut g = c.benchmark_group("master_cycle");
    g.throughput(Throughput::Elements(cycles));
    g.sample_size(20);
    g.bench_function("14_joints_per_cycle", |b| {
        b.iter(|| {
            let mut clock = VirtualClock::new();
            let mut t = Loopback {
                layout: layout.clone(),
                q: robot.standing.clone(),
                state: DriveState::SwitchOnDisabled,
                queue: VecDeque::with_capacity(64),
            };
            let irq = AtomicU32::new(0);
            black_box(Player::new(&robot, &layout, cfg.clone(), &mut clock, &mut t, &irq).run(&p))
        })
    });
    g.finish();
    println!("master_cycle: {cycles} cycles per iteration (divide the iteration time by it, or read elem/s)");
}

fn encode_only(c: &mut Criterion) {
    let (robot, layout, p) = setup(1.0);
    let q = p.q_at(50).to_vec();
    c.bench_function("encode_sync_and_4_setpoints", |b| {
        b.iter(|| {
            let mut acc = 0u32;
            acc += protocol::encode_sync(7, protocol::MasterState::Play, 50).data[0] as u32;
            for ch in &layout.setpoint {
                acc += protocol::encode_setpoint(ch, black_box(&q)).unwrap().data[1] as u32;
            }
            black_box(acc)
        })
    });
    let _ = robot;
}

fn sim_run(c: &mut Criterion) {
    let (robot, layout, p) = setup(60.0);
    let mut g = c.benchmark_group("sim_run_60s");
    g.sample_size(10);
    g.bench_function("full_speed", |b| {
        b.iter(|| {
            let mut sim = runtime::sim::sim_transport(&robot, &layout, &p, &[], Default::default(), None);
            let mut clock = VirtualClock::new();
            let irq = AtomicU32::new(0);
            let s = Player::new(&robot, &layout, PlayConfig::for_robot(&robot), &mut clock, &mut sim, &irq).run(&p);
            assert_eq!(s.ending.exit_code(), 0);
            black_box(s)
        })
    });
    g.finish();
    println!("sim_run_60s: 60 s of bundle; real-time factor = 60 s / iteration time");
}

criterion_group!(benches, master_cycle, encode_only, sim_run);
criterion_main!(benches);
