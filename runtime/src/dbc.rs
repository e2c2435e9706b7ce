//! Renders the protocol of a robot as a DBC file, so `candump -L` logs decode with cantools or
//! SavvyCAN. `stdlib/robots/thbip2/thbip2.dbc` is this function's output for THBIP-II; a test
//! keeps them identical (`BLESS=1 cargo test -p runtime --test dbc` rewrites the file).

use crate::protocol::{self, DSP_NODE, Layout};
use crate::robot::RobotSetup;
use std::fmt::Write;

struct Signal {
    name: String,
    start: u32,
    len: u32,
    signed: bool,
    factor: f64,
    min: f64,
    max: f64,
    unit: &'static str,
}

fn sig(name: impl Into<String>, start: u32, len: u32, signed: bool, factor: f64, unit: &'static str) -> Signal {
    let (lo, hi) = if signed {
        (-(1i64 << (len - 1)) as f64, ((1i64 << (len - 1)) - 1) as f64)
    } else {
        (0.0, ((1u64 << len) - 1) as f64)
    };
    Signal { name: name.into(), start, len, signed, factor, min: lo * factor, max: hi * factor, unit }
}

fn num(v: f64) -> String {
    let s = format!("{v}");
    if s.contains('e') { format!("{v:.6}") } else { s }
}

struct Message {
    id: u16,
    name: String,
    dlc: u8,
    sender: String,
    signals: Vec<Signal>,
    comment: String,
    cycle_ms: Option<u32>,
}

const FAULTS: &[(u8, &str)] = &[
    (0, "NONE"),
    (1, "FEEDBACK_LOST"),
    (2, "FOLLOWING_ERROR"),
    (3, "SOFT_LIMIT"),
    (4, "BUS_OFF"),
    (5, "BUS_ERRORS"),
    (6, "TX_QUEUE_FULL"),
    (7, "DRIVE_FAULT"),
    (8, "HEARTBEAT_LOST"),
    (9, "DEADLINE_MISS"),
    (10, "INTERRUPTED"),
    (11, "PRECHECK_FAILED"),
];
const STATES: &[(u8, &str)] = &[
    (0, "SWITCH_ON_DISABLED"),
    (1, "READY_TO_SWITCH_ON"),
    (2, "OPERATION_ENABLED"),
    (3, "QUICK_STOP_ACTIVE"),
    (4, "FAULT"),
];
const MASTER_STATES: &[(u8, &str)] =
    &[(0, "PRECHECK"), (1, "ENABLING"), (2, "RAMP"), (3, "PLAY"), (4, "HOLD"), (5, "STOPPING")];
const COMMANDS: &[(u8, &str)] =
    &[(0, "DISABLE_VOLTAGE"), (1, "SHUTDOWN"), (2, "ENABLE_OPERATION"), (3, "QUICK_STOP"), (4, "FAULT_RESET")];
const EVENTS: &[(u8, &str)] = &[
    (1, "PRECHECK_OK"),
    (2, "RAMP_START"),
    (3, "PLAY_START"),
    (4, "PLAY_END"),
    (5, "FAULT"),
    (6, "STOP_COMPLETE"),
    (7, "INTERRUPT"),
    (8, "DRIVES_DISABLED"),
    (9, "EMERGENCY_STOP"),
];

/// The DBC text of `robot`'s protocol.
pub fn render(robot: &RobotSetup, layout: &Layout) -> String {
    let period_ms = (robot.control_period * 1e3).round() as u32;
    let hb_ms = (protocol::HEARTBEAT_PERIOD * 1e3).round() as u32;
    let mut msgs: Vec<Message> = Vec::new();
    let master = || "MASTER".to_string();
    msgs.push(Message {
        id: protocol::ID_ESTOP,
        name: "ESTOP".into(),
        dlc: 1,
        sender: master(),
        signals: vec![sig("ESTOP_reason", 0, 8, false, 1.0, "")],
        comment: "Emergency stop, highest priority: every drive quick-stops and holds.".into(),
        cycle_ms: None,
    });
    msgs.push(Message {
        id: protocol::ID_DRIVE_CMD,
        name: "DRIVE_CMD".into(),
        dlc: 2,
        sender: master(),
        signals: vec![sig("DRIVE_CMD_node", 0, 8, false, 1.0, ""), sig("DRIVE_CMD_command", 8, 8, false, 1.0, "")],
        comment: "CiA 402-style state command to one node (node 0 = every node).".into(),
        cycle_ms: None,
    });
    msgs.push(Message {
        id: protocol::ID_MASTER_EVENT,
        name: "MASTER_EVENT".into(),
        dlc: 8,
        sender: master(),
        signals: vec![
            sig("EVENT_code", 0, 8, false, 1.0, ""),
            sig("EVENT_fault", 8, 8, false, 1.0, ""),
            sig("EVENT_node", 16, 8, false, 1.0, ""),
            sig("EVENT_joint", 24, 8, false, 1.0, ""),
            sig("EVENT_cycle", 32, 32, false, 1.0, ""),
        ],
        comment: "Playback state changes and faults, with what the master did (logged for analysis).".into(),
        cycle_ms: None,
    });
    msgs.push(Message {
        id: protocol::ID_SYNC,
        name: "SYNC".into(),
        dlc: 6,
        sender: master(),
        signals: vec![
            sig("SYNC_seq", 0, 16, false, 1.0, ""),
            sig("SYNC_state", 16, 8, false, 1.0, ""),
            sig("SYNC_sample", 24, 24, false, 1.0, ""),
        ],
        comment: "Start of a control cycle: controllers sample and reply; the setpoints that follow apply from now. SYNC_sample is the bundle sample index (16777215 = none).".into(),
        cycle_ms: Some(period_ms),
    });
    let nodes: Vec<u8> = layout.nodes.iter().copied().chain(std::iter::once(DSP_NODE)).collect();
    for &n in &nodes {
        msgs.push(Message {
            id: protocol::EMCY_BASE + n as u16,
            name: format!("EMCY_{}", protocol::node_name(n)),
            dlc: 2,
            sender: protocol::node_name(n),
            signals: vec![
                sig(format!("EMCY_{}_faults", protocol::node_name(n)), 0, 8, false, 1.0, ""),
                sig(format!("EMCY_{}_state", protocol::node_name(n)), 8, 8, false, 1.0, ""),
            ],
            comment: "Sent once when a controller's fault bits or state change for the worse.".into(),
            cycle_ms: None,
        });
    }
    for c in &layout.setpoint {
        let signals = c
            .joints()
            .iter()
            .enumerate()
            .map(|(slot, &j)| {
                sig(format!("SP_{}", robot.joints[j].name), 16 * slot as u32, 16, true, protocol::ANGLE_LSB, "rad")
            })
            .collect();
        msgs.push(Message {
            id: c.id,
            name: format!("SETPOINT_G{}", c.index),
            dlc: 2 * c.count,
            sender: master(),
            signals,
            comment: format!("Joint position setpoints (URDF convention), group {} in CAN-node order.", c.index),
            cycle_ms: Some(period_ms),
        });
    }
    for c in &layout.feedback {
        let name = protocol::node_name(c.node);
        let mut signals: Vec<Signal> = c
            .joints()
            .iter()
            .enumerate()
            .map(|(slot, &j)| {
                sig(format!("FB_{}", robot.joints[j].name), 16 * slot as u32, 16, true, protocol::ANGLE_LSB, "rad")
            })
            .collect();
        let base = 16 * c.count as u32;
        signals.push(sig(format!("FB_{name}_seq"), base, 8, false, 1.0, ""));
        signals.push(sig(format!("FB_{name}_state"), base + 8, 3, false, 1.0, ""));
        signals.push(sig(format!("FB_{name}_faults"), base + 11, 5, false, 1.0, ""));
        msgs.push(Message {
            id: c.id,
            name: format!("FEEDBACK_N{}", c.node),
            dlc: 2 * c.count + 2,
            sender: name,
            signals,
            comment: "Encoder position(s) sampled at SYNC, the low byte of that SYNC_seq, drive state and fault bits (following, setpoint missed, encoder, drive, SYNC lost).".into(),
            cycle_ms: Some(period_ms),
        });
    }
    for (id, name, prefix, lsb, unit, what) in [
        (
            protocol::ID_FT_LEFT_FORCE,
            "FT_LEFT_FORCE",
            "FT_L_F",
            protocol::FORCE_LSB,
            "N",
            "Left foot force (sensor frame).",
        ),
        (protocol::ID_FT_LEFT_TORQUE, "FT_LEFT_TORQUE", "FT_L_M", protocol::TORQUE_LSB, "N.m", "Left foot moment."),
        (
            protocol::ID_FT_RIGHT_FORCE,
            "FT_RIGHT_FORCE",
            "FT_R_F",
            protocol::FORCE_LSB,
            "N",
            "Right foot force (sensor frame).",
        ),
        (protocol::ID_FT_RIGHT_TORQUE, "FT_RIGHT_TORQUE", "FT_R_M", protocol::TORQUE_LSB, "N.m", "Right foot moment."),
        (protocol::ID_IMU_GYRO, "IMU_GYRO", "IMU_w", protocol::GYRO_LSB, "rad/s", "Torso angular rate."),
        (protocol::ID_IMU_ACCEL, "IMU_ACCEL", "IMU_a", protocol::ACCEL_LSB, "m/s^2", "Torso specific force."),
    ] {
        let signals = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(k, a)| sig(format!("{prefix}{a}"), 16 * k as u32, 16, true, lsb, unit))
            .collect();
        msgs.push(Message {
            id,
            name: name.into(),
            dlc: 6,
            sender: "DSP".into(),
            signals,
            comment: format!("{what} Sampled at SYNC."),
            cycle_ms: Some(period_ms),
        });
    }
    msgs.push(Message {
        id: protocol::HEARTBEAT_BASE,
        name: "HEARTBEAT_MASTER".into(),
        dlc: 1,
        sender: master(),
        signals: vec![sig("HB_MASTER_state", 0, 8, false, 1.0, "")],
        comment: "Master heartbeat: its playback state.".into(),
        cycle_ms: Some(hb_ms),
    });
    for &n in &nodes {
        let name = protocol::node_name(n);
        msgs.push(Message {
            id: protocol::HEARTBEAT_BASE + n as u16,
            name: format!("HEARTBEAT_{name}"),
            dlc: 1,
            sender: name.clone(),
            signals: vec![
                sig(format!("HB_{name}_state"), 0, 3, false, 1.0, ""),
                sig(format!("HB_{name}_faults"), 3, 5, false, 1.0, ""),
            ],
            comment: "Node heartbeat (nodes staggered by one control period).".into(),
            cycle_ms: Some(hb_ms),
        });
    }

    let mut out = String::new();
    let nodes_line: Vec<String> =
        std::iter::once("MASTER".to_string()).chain(nodes.iter().map(|&n| protocol::node_name(n))).collect();
    let _ = writeln!(out, "VERSION \"thbipc {} protocol 1\"\n", robot.name);
    out.push_str("NS_ :\n    CM_\n    BA_DEF_\n    BA_\n    VAL_\n    BA_DEF_DEF_\n\nBS_:\n\n");
    let _ = writeln!(out, "BU_: {}\n", nodes_line.join(" "));
    for m in &msgs {
        let _ = writeln!(out, "BO_ {} {}: {} {}", m.id, m.name, m.dlc, m.sender);
        for s in &m.signals {
            let _ = writeln!(
                out,
                " SG_ {} : {}|{}@1{} ({},0) [{}|{}] \"{}\" Vector__XXX",
                s.name,
                s.start,
                s.len,
                if s.signed { '-' } else { '+' },
                num(s.factor),
                num(s.min),
                num(s.max),
                s.unit
            );
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "CM_ \"THBIP-II CAN protocol, rendered by runtime::dbc from runtime/src/protocol.rs; see runtime/PROTOCOL.md. 11-bit ids, little-endian, 1 Mbit/s.\";"
    );
    for m in &msgs {
        let _ = writeln!(out, "CM_ BO_ {} \"{}\";", m.id, m.comment.replace('"', "'"));
    }
    out.push_str("BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\nBA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n");
    for m in &msgs {
        if let Some(ms) = m.cycle_ms {
            let _ = writeln!(out, "BA_ \"GenMsgCycleTime\" BO_ {} {};", m.id, ms);
        }
    }
    let val = |out: &mut String, id: u16, sig: &str, table: &[(u8, &str)]| {
        let _ = write!(out, "VAL_ {id} {sig}");
        for (v, n) in table.iter().rev() {
            let _ = write!(out, " {v} \"{n}\"");
        }
        out.push_str(" ;\n");
    };
    val(&mut out, protocol::ID_ESTOP, "ESTOP_reason", FAULTS);
    val(&mut out, protocol::ID_DRIVE_CMD, "DRIVE_CMD_command", COMMANDS);
    val(&mut out, protocol::ID_MASTER_EVENT, "EVENT_code", EVENTS);
    val(&mut out, protocol::ID_MASTER_EVENT, "EVENT_fault", FAULTS);
    val(&mut out, protocol::ID_SYNC, "SYNC_state", MASTER_STATES);
    val(&mut out, protocol::HEARTBEAT_BASE, "HB_MASTER_state", MASTER_STATES);
    for c in &layout.feedback {
        val(&mut out, c.id, &format!("FB_{}_state", protocol::node_name(c.node)), STATES);
    }
    for &n in &nodes {
        val(&mut out, protocol::HEARTBEAT_BASE + n as u16, &format!("HB_{}_state", protocol::node_name(n)), STATES);
    }
    out
}
