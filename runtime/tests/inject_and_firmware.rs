//! `--inject` parsing, and the emulated firmware's encoder and state machine.

mod common;

use common::robot;
use runtime::inject::{FaultKind, parse};
use runtime::protocol::{self, DriveCommand, DriveState, MasterState};
use runtime::sim::{Firmware, FirmwareConfig};
use std::time::Duration;

#[test]
fn inject_specs_parse_with_defaults_and_intervals() {
    let (robot, layout) = robot();
    let knee = robot.joint_index("l_knee").unwrap();
    let i = parse("following-error:l_knee@1.5", &robot, &layout).unwrap();
    assert_eq!(i.kind, FaultKind::FollowingError { joint: knee, offset: 0.1 });
    assert_eq!(i.at, Duration::from_millis(1500));
    let i = parse("late:l_knee@2+12.5", &robot, &layout).unwrap();
    assert_eq!(i.kind, FaultKind::Late { joint: knee, delay: Duration::from_micros(12_500) });
    let i = parse("drop:SETPOINT_G2@1.0..1.25", &robot, &layout).unwrap();
    assert_eq!(i.kind, FaultKind::Drop { id: 0x102 });
    assert_eq!(i.until, Some(Duration::from_millis(1250)));
    assert!(i.active(Duration::from_millis(1100)) && !i.active(Duration::from_millis(1250)));
    assert_eq!(parse("drop:0x181@0", &robot, &layout).unwrap().kind, FaultKind::Drop { id: 0x181 });
    assert_eq!(parse("bus-off@3", &robot, &layout).unwrap().kind, FaultKind::BusOff);
}

#[test]
fn bad_inject_specs_say_why() {
    let (robot, layout) = robot();
    for (spec, why) in [
        ("stuck:knee@1", "unknown joint `knee`"),
        ("stuck@1", "needs a joint"),
        ("bus-off:l_knee@1", "takes no target"),
        ("teleport@1", "unknown fault kind"),
        ("bus-off", "missing `@T`"),
        ("bus-off@-1", "non-negative"),
        ("tx-full@2..1", "after the start"),
        ("drop:NOPE@1", "unknown frame"),
        ("following-error:l_knee@1+abc", "bad amount"),
    ] {
        let e = parse(spec, &robot, &layout).unwrap_err();
        assert!(e.0.contains(why), "{spec}: {e}");
    }
}

#[test]
fn encoder_quantises_through_gear_sign_and_offset() {
    let (mut robot, layout) = robot();
    // A coarse encoder on the right knee (sign −1 in thbip2.toml) with a zero offset.
    let j = robot.joint_index("r_knee").unwrap();
    robot.joints[j].encoder_counts = 100;
    robot.joints[j].gear_ratio = 10.0;
    robot.joints[j].zero_offset = 0.01;
    let res = std::f64::consts::TAU / 1000.0;
    let mut q0 = robot.standing.clone();
    q0[j] = 0.3001;
    let mut fw = Firmware::new(layout.clone(), robot.joints.clone(), &q0, FirmwareConfig::default());
    fw.handle(&protocol::encode_sync(1, MasterState::Precheck, protocol::NO_SAMPLE), Duration::from_millis(5));
    let chunk = layout.feedback[layout.joint_feedback[j].0];
    let mut q = vec![0.0; robot.joints.len()];
    let mut got = None;
    while let Some((_, f)) = fw.pop_due(Duration::from_millis(10)) {
        if f.id == chunk.id {
            got = protocol::decode_feedback(&chunk, &f, &mut q);
        }
    }
    let (seq, status) = got.expect("feedback for the knee");
    assert_eq!((seq, DriveState::from_bits(status)), (1, DriveState::SwitchOnDisabled));
    // counts = round(−1 · (0.3001 − 0.01) / res) = −46 → q = 46 · res + 0.01 = 0.29903 → frame 0.2990.
    let expect = 46.0 * res + 0.01;
    assert!((q[j] - expect).abs() <= 0.5e-4 + 1e-12, "{} vs {expect}", q[j]);
}

#[test]
fn drives_follow_the_cia402_commands_and_hold_on_a_lost_sync() {
    let (robot, layout) = robot();
    let mut fw = Firmware::new(layout.clone(), robot.joints.clone(), &robot.standing, FirmwareConfig::default());
    let n = layout.nodes[0];
    let ms = Duration::from_millis;
    fw.handle(&protocol::encode_drive_cmd(0, DriveCommand::EnableOperation), ms(1));
    assert_eq!(fw.node_state(n), Some(DriveState::SwitchOnDisabled), "enable needs ready first");
    fw.handle(&protocol::encode_drive_cmd(0, DriveCommand::Shutdown), ms(2));
    assert_eq!(fw.node_state(n), Some(DriveState::ReadyToSwitchOn));
    fw.handle(&protocol::encode_drive_cmd(n, DriveCommand::EnableOperation), ms(3));
    assert_eq!(fw.node_state(n), Some(DriveState::OperationEnabled));
    assert_eq!(fw.node_state(layout.nodes[1]), Some(DriveState::ReadyToSwitchOn), "addressed to one node");
    fw.handle(&protocol::encode_sync(0, MasterState::Play, 0), ms(5));
    fw.tick(ms(24));
    assert_eq!(fw.node_state(n), Some(DriveState::OperationEnabled));
    fw.tick(ms(26)); // 21 ms after the last SYNC: the 20 ms watchdog quick-stops the drive
    assert_eq!(fw.node_state(n), Some(DriveState::QuickStopActive));
    assert_ne!(fw.node_faults(n).unwrap() & protocol::fault_bits::SYNC_LOST, 0);
}
