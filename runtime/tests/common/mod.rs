//! Shared fixtures of the runtime tests: the embedded THBIP-II, the knee-bend bundle, and one
//! helper that plays a bundle on the simulated robot on a virtual clock.
#![allow(dead_code)]

use runtime::candump::{LogLine, parse_line};
use runtime::clock::VirtualClock;
use runtime::inject::{self, FaultKind, Injection};
use runtime::load::{self, Playable};
use runtime::player::{Event, PlayConfig, Player, Summary};
use runtime::protocol::Layout;
use runtime::robot::RobotSetup;
use runtime::sim::FirmwareConfig;
use runtime::transport::SimTransport;
use std::cell::RefCell;
use std::sync::atomic::AtomicU32;
use std::time::Duration;

pub fn robot() -> (RobotSetup, Layout) {
    let robot = RobotSetup::thbip2().expect("embedded thbip2");
    let layout = Layout::new(&robot).expect("layout");
    (robot, layout)
}

/// 3 s of knee bends (0.25 rad) and arm swings.
pub fn squat(robot: &RobotSetup, layout: &Layout) -> Playable {
    let b = runtime::fixture::squat_bundle(robot, 3.0, 0.25, 0.5).expect("fixture");
    load::from_bundle(b, robot, layout).expect("fixture bundle loads")
}

pub struct Run {
    pub summary: Summary,
    pub events: Vec<Event>,
    pub log: Vec<LogLine>,
    pub log_text: String,
    pub sim: SimTransport,
    pub end: Duration,
}

pub struct Options {
    pub inject: Vec<&'static str>,
    pub initial: Option<Vec<f64>>,
    pub firmware: FirmwareConfig,
    pub tweak: fn(&mut PlayConfig),
}

impl Default for Options {
    fn default() -> Self {
        Options { inject: Vec::new(), initial: None, firmware: FirmwareConfig::default(), tweak: |_| {} }
    }
}

pub fn play(robot: &RobotSetup, layout: &Layout, playable: &Playable, opts: Options) -> Run {
    let injections: Vec<Injection> =
        opts.inject.iter().map(|s| inject::parse(s, robot, layout).expect("valid inject spec")).collect();
    let mut sim = runtime::sim::sim_transport(
        robot,
        layout,
        playable,
        &injections,
        opts.firmware.clone(),
        opts.initial.as_deref(),
    );
    let mut clock = VirtualClock::new();
    for i in &injections {
        if let FaultKind::LateWakeup { by } = i.kind {
            clock.late_wakeup(i.at, by);
        }
    }
    let mut cfg = PlayConfig::for_robot(robot);
    (opts.tweak)(&mut cfg);
    let interrupts = AtomicU32::new(0);
    let events = RefCell::new(Vec::new());
    let mut log_bytes: Vec<u8> = Vec::new();
    let summary = {
        let player = Player::new(robot, layout, cfg, &mut clock, &mut sim, &interrupts)
            .with_injections(&injections)
            .with_log(Box::new(&mut log_bytes), Duration::ZERO)
            .on_event(|e| events.borrow_mut().push(e.clone()));
        player.run(playable)
    };
    let log_text = String::from_utf8(log_bytes).expect("utf-8 log");
    let log = log_text.lines().map(|l| parse_line(l).unwrap_or_else(|| panic!("bad log line {l}"))).collect();
    let end = runtime::clock::Clock::now(&clock);
    Run { summary, events: events.into_inner(), log, log_text, sim, end }
}

/// Control cycles at `t` s after the start.
pub fn cycle_at(robot: &RobotSetup, t: f64) -> u64 {
    (t / robot.control_period).round() as u64
}
