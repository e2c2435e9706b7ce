//! Playback on the simulated robot, virtual clock: the nominal run, every injected fault ending in a
//! controlled stop within the documented number of cycles (and the log showing it), Ctrl-C, and the
//! precheck.

mod common;

use common::{Options, cycle_at, play, robot, squat};
use runtime::player::Ending;
use runtime::protocol::{self, DriveState, EventCode, FaultCode, FrameKind, ID_MASTER_EVENT, ID_SYNC};
use std::time::Duration;

/// Documented bound (README-runtime.md): a controlled stop takes at most
/// `ceil(v_max / (a_stop · T)) + 1` cycles, v_max the fastest joint's velocity limit.
fn stop_bound(robot: &runtime::robot::RobotSetup) -> u64 {
    let v = robot.joints.iter().map(|j| j.velocity).fold(0.0, f64::max);
    (v / (40.0 * robot.control_period)).ceil() as u64 + 1
}

fn master_events(run: &common::Run) -> Vec<(u8, u8, u32)> {
    run.log
        .iter()
        .filter_map(|l| l.frame())
        .filter(|f| f.id == ID_MASTER_EVENT)
        .map(|f| (f.data[0], f.data[1], u32::from_le_bytes([f.data[4], f.data[5], f.data[6], f.data[7]])))
        .collect()
}

/// The first fault: its code and the cycles from `t_inject` to its detection.
fn first_fault(run: &common::Run, robot: &runtime::robot::RobotSetup, t_inject: f64) -> (FaultCode, u64) {
    let f = run.summary.faults.first().unwrap_or_else(|| panic!("no fault recorded; summary:\n{}", run.summary));
    (f.code, f.cycle.saturating_sub(cycle_at(robot, t_inject)))
}

/// Asserts: exit 3, the first fault is `code` detected within `within` cycles of the injection, a
/// controlled stop within the bound, the log's MASTER_EVENT frames name the fault, and afterwards the
/// drives hold still.
fn assert_controlled_stop(run: &common::Run, robot: &runtime::robot::RobotSetup, t: f64, code: FaultCode, within: u64) {
    let (got, latency) = first_fault(run, robot, t);
    assert_eq!(got, code, "{}", run.summary);
    assert!(latency <= within, "{code:?} detected after {latency} cycles (bound {within})\n{}", run.summary);
    assert_eq!(run.summary.ending, Ending::Fault(code));
    assert_eq!(run.summary.ending.exit_code(), 3);
    let stop = run.summary.stop_cycles.expect("a controlled stop happened");
    assert!(stop <= stop_bound(robot), "stop took {stop} cycles, bound {}", stop_bound(robot));
    let ev = master_events(run);
    assert!(ev.iter().any(|e| e.0 == EventCode::Fault as u8 && e.1 == code as u8), "no FAULT event in the log: {ev:?}");
    assert!(ev.iter().any(|e| e.0 == EventCode::StopComplete as u8), "no STOP_COMPLETE event in the log");
    assert!(run.events.iter().any(|e| e.text.starts_with("FAULT")), "fault not reported to the operator");
    assert!(run.summary.samples_played < run.summary.sample_count, "a fault mid-walk must not play to the end");
}

/// Drives hold: after the run the simulated joints do not move any more.
fn assert_holding(run: &mut common::Run) {
    let before = run.sim.firmware.positions().to_vec();
    let later = run.end + Duration::from_millis(200);
    run.sim.firmware.tick(later);
    let after = run.sim.firmware.positions().to_vec();
    for (a, b) in before.iter().zip(&after) {
        assert!((a - b).abs() < 2e-3, "a joint still moves after the stop: {a} -> {b}");
    }
}

#[test]
fn full_playback_reaches_the_end_and_holds() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut run = play(&robot, &layout, &p, Options::default());
    let s = &run.summary;
    assert_eq!(s.ending, Ending::Completed, "{s}");
    assert_eq!(s.ending.exit_code(), 0);
    assert_eq!(s.samples_played, p.sample_count());
    assert!(s.faults.is_empty() && s.overruns == 0 && s.stop_cycles.is_none(), "{s}");
    // Tracking on the emulated drives stays far inside the 50 mrad limit.
    for (name, e) in &s.max_following {
        assert!(*e < 0.01, "{name}: {e}");
    }
    // Ends at the last sample, held by the drives.
    let last = p.q_at(p.sample_count() - 1);
    for (j, q) in run.sim.firmware.positions().iter().enumerate() {
        assert!((q - last[j]).abs() < 1e-3, "{}: {q} vs {}", robot.joints[j].name, last[j]);
    }
    for &n in &layout.nodes {
        assert_eq!(run.sim.firmware.node_state(n), Some(DriveState::QuickStopActive));
    }
    assert_holding(&mut run);
    // Every play sample's SYNC is in the log, at exactly its absolute deadline (no drift).
    let syncs: Vec<_> = run.log.iter().filter(|l| l.can_id == ID_SYNC as u32).collect();
    for (c, l) in syncs.iter().enumerate() {
        let expect = c as f64 * robot.control_period;
        assert!((l.time - expect).abs() < 1.5e-6, "SYNC {c} at {} s, deadline {expect} s", l.time);
    }
    let played: Vec<u32> = run
        .log
        .iter()
        .filter_map(|l| l.frame())
        .filter_map(|f| protocol::decode_sync(&f))
        .filter(|s| s.1 == protocol::MasterState::Play as u8)
        .map(|s| s.2)
        .collect();
    assert_eq!(played, (0..p.sample_count() as u32).collect::<Vec<_>>());
}

#[test]
fn the_same_run_gives_the_same_log() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let a = play(&robot, &layout, &p, Options { inject: vec!["stuck:r_knee@0.6"], ..Options::default() });
    let b = play(&robot, &layout, &p, Options { inject: vec!["stuck:r_knee@0.6"], ..Options::default() });
    assert_eq!(a.log_text, b.log_text);
}

#[test]
fn lost_feedback_stops_within_five_cycles() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut run = play(&robot, &layout, &p, Options { inject: vec!["lost-feedback:l_knee@1.0"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::FeedbackLost, 5);
    assert_holding(&mut run);
    // The knee's node really went quiet in the log.
    let knee_node = robot.joints[robot.joint_index("l_knee").unwrap()].can_node;
    let fb_id = protocol::FEEDBACK_BASE as u32 + knee_node as u32;
    assert!(!run.log.iter().any(|l| l.can_id == fb_id && l.time > 1.0 + 1e-9));
}

#[test]
fn a_silent_node_is_caught_by_the_feedback_watchdog_then_the_heartbeat() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["silent:r_hip_roll@1.0"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::FeedbackLost, 5);
    assert!(run.summary.faults.iter().any(|f| f.code == FaultCode::HeartbeatLost), "{}", run.summary);
}

#[test]
fn a_stuck_joint_trips_the_following_error_limit() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["stuck:l_knee@0.5"], ..Options::default() });
    // The knee moves at up to 0.39 rad/s: 50 mrad of error builds up in about 26 cycles.
    assert_controlled_stop(&run, &robot, 0.5, FaultCode::FollowingError, 60);
    let knee = run.summary.max_following.iter().find(|(n, _)| n == "l_knee").unwrap().1;
    assert!(knee > 0.05, "{knee}");
}

#[test]
fn a_following_error_offset_stops_within_two_cycles() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut run = play(
        &robot,
        &layout,
        &p,
        Options { inject: vec!["following-error:r_ankle_pitch@1.2+0.1"], ..Options::default() },
    );
    assert_controlled_stop(&run, &robot, 1.2, FaultCode::FollowingError, 2);
    assert_holding(&mut run);
}

#[test]
fn bus_off_leaves_the_stop_to_the_drive_watchdog() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut run = play(&robot, &layout, &p, Options { inject: vec!["bus-off@1.0"], ..Options::default() });
    let (code, latency) = first_fault(&run, &robot, 1.0);
    assert_eq!(code, FaultCode::BusOff);
    assert!(latency <= 1, "{latency}");
    assert_eq!(run.summary.ending.exit_code(), 3);
    assert!(run.summary.faults[0].action.contains("SYNC watchdog"), "{}", run.summary.faults[0].action);
    // The bus-off error frame is in the log.
    assert!(run.log.iter().any(|l| l.is_error() && l.can_id & runtime::candump::CAN_ERR_BUSOFF != 0));
    // Nothing was sent after the bus went off.
    assert!(!run.log.iter().any(|l| l.can_id == ID_SYNC as u32 && l.time > 1.0 + 1e-9));
    // Within the 20 ms firmware watchdog every drive has quick-stopped and holds.
    run.sim.firmware.tick(run.end + Duration::from_millis(30));
    for &n in &layout.nodes {
        assert_eq!(run.sim.firmware.node_state(n), Some(DriveState::QuickStopActive), "node {n}");
        assert_ne!(run.sim.firmware.node_faults(n).unwrap() & protocol::fault_bits::SYNC_LOST, 0);
    }
    assert_holding(&mut run);
}

#[test]
fn a_full_transmit_queue_is_retried_then_a_fault() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    // Transient: three retries of 100 µs ride it out.
    let run = play(&robot, &layout, &p, Options { inject: vec!["tx-full@1.0..1.00025"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Completed, "{}", run.summary);
    assert!(run.summary.tx_retries >= 2, "{}", run.summary.tx_retries);
    // Persistent: bounded retries, then the drives' watchdog holds the robot.
    let mut run = play(&robot, &layout, &p, Options { inject: vec!["tx-full@1.0"], ..Options::default() });
    let (code, latency) = first_fault(&run, &robot, 1.0);
    assert_eq!((code, latency), (FaultCode::TxQueueFull, 0));
    assert_eq!(run.summary.tx_retries, 3);
    assert_eq!(run.summary.ending.exit_code(), 3);
    run.sim.firmware.tick(run.end + Duration::from_millis(30));
    for &n in &layout.nodes {
        assert_eq!(run.sim.firmware.node_state(n), Some(DriveState::QuickStopActive));
    }
    assert_holding(&mut run);
}

#[test]
fn late_feedback_is_tolerated_up_to_the_watchdog() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["late:l_hip_yaw@1.0+8"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Completed, "{}", run.summary);
    let run = play(&robot, &layout, &p, Options { inject: vec!["late:l_hip_yaw@1.0+25"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::FeedbackLost, 5);
}

#[test]
fn dropped_setpoint_frames_are_reported_by_the_drives() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["drop:SETPOINT_G1@1.0..1.006"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::DriveFault, 3);
    assert!(run.summary.faults[0].detail.contains("0x10"), "{}", run.summary.faults[0].detail);
}

#[test]
fn bursts_of_error_frames_stop_the_run() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["error-frames@1.0+20"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::BusErrors, 1);
    assert!(run.summary.error_frames >= 20);
}

#[test]
fn late_wakeups_count_as_overruns_and_a_long_one_stops() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options { inject: vec!["late-wakeup@1.0+7"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Completed, "{}", run.summary);
    assert_eq!(run.summary.overruns, 1);
    assert!((run.summary.lateness.max - 0.007).abs() < 1e-6, "{:?}", run.summary.lateness);
    let run = play(&robot, &layout, &p, Options { inject: vec!["late-wakeup@1.0+30"], ..Options::default() });
    assert_controlled_stop(&run, &robot, 1.0, FaultCode::DeadlineMiss, 7);
}

#[test]
fn a_setpoint_outside_the_soft_limits_is_never_sent() {
    let (robot, layout) = robot();
    let mut b = runtime::fixture::squat_bundle(&robot, 3.0, 0.25, 0.5).unwrap();
    let knee = b.header.joint_names.iter().position(|n| n == "l_knee").unwrap();
    let upper = robot.joints[robot.joint_index("l_knee").unwrap()].upper;
    let nj = b.joint_count();
    for k in 300..310 {
        b.samples.joints[k * nj + knee] = (upper + 0.05) as f32;
    }
    let p = runtime::load::from_bundle(b, &robot, &layout).unwrap();
    let run = play(&robot, &layout, &p, Options::default());
    assert_eq!(run.summary.faults[0].code, FaultCode::SoftLimit, "{}", run.summary);
    assert_eq!(run.summary.ending.exit_code(), 3);
    // No setpoint frame in the log carries a knee angle beyond the limit.
    let chunk = layout.setpoint.iter().find(|c| c.joints().contains(&robot.joint_index("l_knee").unwrap())).unwrap();
    let mut q = vec![0.0; robot.joints.len()];
    for f in run.log.iter().filter_map(|l| l.frame()).filter(|f| f.id == chunk.id) {
        assert!(protocol::decode_setpoint(chunk, &f, &mut q));
        assert!(q[robot.joint_index("l_knee").unwrap()] <= upper + 1e-4);
    }
}

#[test]
fn first_ctrl_c_stops_and_holds_second_disables() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut run = play(&robot, &layout, &p, Options { inject: vec!["sigint@1.3"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Interrupted, "{}", run.summary);
    assert_eq!(run.summary.ending.exit_code(), 4);
    assert!(run.summary.stop_cycles.unwrap() <= stop_bound(&robot));
    assert!(run.summary.samples_played < p.sample_count());
    assert!(master_events(&run).iter().any(|e| e.0 == EventCode::Interrupt as u8));
    for &n in &layout.nodes {
        assert_eq!(run.sim.firmware.node_state(n), Some(DriveState::QuickStopActive));
    }
    assert_holding(&mut run);

    let run = play(&robot, &layout, &p, Options { inject: vec!["sigint@1.3", "sigint@1.31"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::DrivesDisabled);
    assert_eq!(run.summary.ending.exit_code(), 4);
    for &n in &layout.nodes {
        assert_eq!(run.sim.firmware.node_state(n), Some(DriveState::SwitchOnDisabled));
    }
}

#[test]
fn precheck_refuses_a_robot_far_from_the_start_posture_and_moves_nothing() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut initial = p.q_at(0).to_vec();
    let j = robot.joint_index("r_hip_pitch").unwrap();
    initial[j] += 0.5;
    let run = play(&robot, &layout, &p, Options { initial: Some(initial.clone()), ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Fault(FaultCode::PrecheckFailed), "{}", run.summary);
    assert!(run.summary.faults[0].detail.contains("r_hip_pitch"));
    assert_eq!(run.summary.samples_played, 0);
    assert!(!run.log.iter().filter_map(|l| l.frame()).any(|f| matches!(layout.kind(f.id), FrameKind::Setpoint(_))));
    for (a, b) in run.sim.firmware.positions().iter().zip(&initial) {
        assert!((a - b).abs() < 1e-12);
    }
    // A node that never answers is named.
    let run = play(&robot, &layout, &p, Options { inject: vec!["silent:l_ankle_roll@0"], ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Fault(FaultCode::PrecheckFailed));
    let node = robot.joints[robot.joint_index("l_ankle_roll").unwrap()].can_node;
    assert!(run.summary.faults[0].detail.contains(&format!("MC{node} ")), "{}", run.summary.faults[0].detail);
}

#[test]
fn the_ramp_respects_the_ramp_velocity() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let mut initial = p.q_at(0).to_vec();
    initial[robot.joint_index("l_shoulder_pitch").unwrap()] += 0.2;
    let run = play(&robot, &layout, &p, Options { initial: Some(initial), ..Options::default() });
    assert_eq!(run.summary.ending, Ending::Completed, "{}", run.summary);
    // 0.2 rad at 0.5 rad/s = 0.4 s = 80 cycles.
    assert!((79..=81).contains(&run.summary.ramp_cycles), "{}", run.summary.ramp_cycles);
}

#[test]
fn the_dsp_reports_the_weight_of_the_robot() {
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options::default());
    let mut fz = [None, None];
    let mut checked = 0;
    for f in run.log.iter().filter_map(|l| l.frame()) {
        let side = match f.id {
            protocol::ID_FT_LEFT_FORCE => 0,
            protocol::ID_FT_RIGHT_FORCE => 1,
            _ => continue,
        };
        fz[side] = protocol::decode_triple(&f, protocol::FORCE_LSB).map(|v| v[2]);
        if let [Some(l), Some(r)] = fz {
            // The fixture's CoM moves slowly: the feet carry m·g within a few percent.
            let w = robot.total_mass * runtime::sim::G;
            assert!(((l + r) - w).abs() < 0.05 * w, "{l} + {r} vs {w}");
            checked += 1;
            fz = [None, None];
        }
    }
    assert!(checked > 500, "{checked}");
}
