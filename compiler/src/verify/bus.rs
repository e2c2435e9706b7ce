//! The CAN bus budget: which frames one control cycle puts on the bus, and their worst-case length.
//!
//! [`CycleSchedule`] is the single place where the frame schedule is written down as data; the
//! runtime's protocol (`runtime/src/protocol.rs`) and the DBC implement exactly these frames.
//!
//! Frame length (CAN 2.0A, 11-bit identifier, `n` data bytes): SOF, identifier, RTR, IDE, r0, DLC,
//! data and CRC make `34 + 8n` bits subject to bit stuffing; CRC delimiter, ACK slot and delimiter,
//! EOF and the 3-bit intermission add 13 unstuffed bits: `47 + 8n` bits without stuffing. The
//! worst case inserts one stuff bit after every 4 bits of the stuffed region after the first
//! (`⌊(34 + 8n − 1) / 4⌋`), so an 8-byte frame is 111 bits nominal and 135 bits worst case.

use crate::robot::config::RobotConfig;

/// Nominal (unstuffed) bits of a standard data frame with `dlc` data bytes, intermission included.
pub const fn frame_bits_nominal(dlc: u32) -> u32 {
    47 + 8 * dlc
}

/// Worst-case bits of a standard data frame with `dlc` data bytes (maximal bit stuffing).
pub const fn frame_bits_worst(dlc: u32) -> u32 {
    frame_bits_nominal(dlc) + (34 + 8 * dlc - 1) / 4
}

/// Setpoints (and feedback positions) carried per frame: four 16-bit values.
pub const VALUES_PER_FRAME: usize = 4;

/// Frames sent every control cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleFrame {
    pub name: &'static str,
    pub count: u32,
    pub dlc: u32,
}

/// Frames sent at a fixed rate independent of the control cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicFrame {
    pub name: &'static str,
    pub count: u32,
    pub dlc: u32,
    pub rate_hz: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CycleSchedule {
    /// Control period (s).
    pub period: f64,
    /// Bus bit rate (bit/s).
    pub bitrate: u32,
    /// Largest permitted load (fraction).
    pub max_load: f64,
    pub per_cycle: Vec<CycleFrame>,
    pub periodic: Vec<PeriodicFrame>,
}

impl CycleSchedule {
    /// The THBIP-II schedule for a robot config, exactly the frames `runtime/src/protocol.rs` sends:
    /// - 1 SYNC (6 bytes: u16 cycle counter, u8 master state, u24 bundle sample index),
    /// - ⌈joints / 4⌉ setpoint frames, 2 bytes per joint in the group (four i16 setpoints in a full
    ///   frame, the remainder in the last),
    /// - one feedback frame per CAN node (a frame has one sender): 2 bytes per joint the node drives,
    ///   plus a SYNC-counter echo byte and a status byte,
    /// - 4 foot force/torque frames (per foot: force xyz, then torque xyz, 3 × 16 bit = 6 bytes),
    /// - 2 IMU frames (angular rate xyz, acceleration xyz, 6 bytes each),
    /// - and, independent of the cycle, a 1-byte heartbeat at 10 Hz from every controller, the DSP
    ///   and the master.
    pub fn from_config(config: &RobotConfig) -> CycleSchedule {
        let joints = config.joints.len();
        let mut nodes: Vec<u8> = config.joints.iter().map(|j| j.can_node).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let full = (joints / VALUES_PER_FRAME) as u32;
        let rest = (joints % VALUES_PER_FRAME) as u32;
        let mut per_cycle = vec![CycleFrame { name: "sync", count: 1, dlc: 6 }];
        if full > 0 {
            per_cycle.push(CycleFrame { name: "setpoint", count: full, dlc: 8 });
        }
        if rest > 0 {
            per_cycle.push(CycleFrame { name: "setpoint_last", count: 1, dlc: 2 * rest });
        }
        // Feedback rows grouped by how many joints a node drives, in ascending order.
        let joints_of = |node: u8| config.joints.iter().filter(|j| j.can_node == node).count() as u32;
        let mut per_node: Vec<u32> = nodes.iter().map(|&n| joints_of(n)).collect();
        per_node.sort_unstable();
        for group in per_node.chunk_by(|a, b| a == b) {
            per_cycle.push(CycleFrame { name: "feedback", count: group.len() as u32, dlc: 2 * group[0] + 2 });
        }
        per_cycle.push(CycleFrame { name: "foot_ft", count: 4, dlc: 6 });
        per_cycle.push(CycleFrame { name: "imu", count: 2, dlc: 6 });
        CycleSchedule {
            period: config.control_period,
            bitrate: config.bus.bitrate,
            max_load: config.bus.max_load,
            per_cycle,
            periodic: vec![PeriodicFrame { name: "heartbeat", count: nodes.len() as u32 + 2, dlc: 1, rate_hz: 10.0 }],
        }
    }

    /// Worst-case bits of the per-cycle frames.
    pub fn bits_per_cycle_worst(&self) -> u32 {
        self.per_cycle.iter().map(|f| f.count * frame_bits_worst(f.dlc)).sum()
    }

    /// Worst-case bits per second of the periodic frames.
    pub fn periodic_bits_per_second(&self) -> f64 {
        self.periodic.iter().map(|f| f64::from(f.count * frame_bits_worst(f.dlc)) * f.rate_hz).sum()
    }

    /// Worst-case bus load: (cycle bits / period + periodic bits per second) / bit rate.
    pub fn load(&self) -> f64 {
        if self.period <= 0.0 || self.bitrate == 0 {
            return f64::INFINITY;
        }
        (f64::from(self.bits_per_cycle_worst()) / self.period + self.periodic_bits_per_second())
            / f64::from(self.bitrate)
    }

    /// The shortest control period this schedule fits in at `max_load`.
    pub fn min_period(&self) -> f64 {
        let budget = self.max_load * f64::from(self.bitrate) - self.periodic_bits_per_second();
        if budget <= 0.0 { f64::INFINITY } else { f64::from(self.bits_per_cycle_worst()) / budget }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_lengths_match_can_2_0() {
        // DESIGN.md: an 8-byte standard frame is 111 bits unstuffed, 135 bits worst case.
        assert_eq!(frame_bits_nominal(8), 111);
        assert_eq!(frame_bits_worst(8), 135);
        // A 0-byte frame: 47 bits, stuffed region 34 bits → 8 stuff bits.
        assert_eq!(frame_bits_worst(0), 55);
    }

    #[test]
    fn unpacked_schedule_reproduces_the_design_figure() {
        // One frame per joint command and feedback, six sensor frames and a SYNC: ~4,650 bits.
        let bits = 28 * frame_bits_worst(8) + 6 * frame_bits_worst(8) + frame_bits_worst(0);
        assert!((4600..4700).contains(&bits), "{bits}");
        // At 70 % of 1 Mbit/s that allows at most ~150 Hz.
        let hz = 0.7e6 / f64::from(bits);
        assert!((145.0..155.0).contains(&hz), "{hz}");
    }

    #[test]
    fn stuffed_lengths_of_the_scheduled_sizes() {
        // 47 + 8n + ⌊(34 + 8n − 1)/4⌋ by hand for the DLCs the schedule uses.
        assert_eq!(frame_bits_worst(1), 47 + 8 + 10); // 65
        assert_eq!(frame_bits_worst(4), 47 + 32 + 16); // 95
        assert_eq!(frame_bits_worst(6), 47 + 48 + 20); // 115
        assert_eq!(frame_bits_worst(8), 47 + 64 + 24); // 135
    }

    #[test]
    fn thbip2_schedule_fits_200_hz() {
        let text = language::stdlib::file("robots/thbip2/thbip2.toml").expect("stdlib robot config");
        let config = RobotConfig::parse(text, "thbip2.toml").expect("valid config");
        let s = CycleSchedule::from_config(&config);
        // 14 joints on 14 nodes: SYNC (6 B), 3 full setpoint frames + 1 of 2 joints (4 B),
        // 14 one-joint feedback frames (4 B), 4 F/T + 2 IMU frames (6 B).
        assert_eq!(s.bits_per_cycle_worst(), 115 + 3 * 135 + 95 + 14 * 95 + 4 * 115 + 2 * 115);
        assert_eq!(s.bits_per_cycle_worst(), 2635);
        // Heartbeats: 14 controllers + DSP + master, 65 bits each, 10 Hz.
        assert_eq!(s.periodic_bits_per_second(), 16.0 * 65.0 * 10.0);
        // (2635 / 0.005 + 10 400) / 1e6 = 0.5374.
        assert!((s.load() - 0.5374).abs() < 1e-12, "{}", s.load());
        // 2635 / (0.7e6 − 10 400) = 3.821 ms.
        assert!((s.min_period() - 2635.0 / 689_600.0).abs() < 1e-15);
    }

    #[test]
    fn feedback_is_one_frame_per_node() {
        let text = language::stdlib::file("robots/thbip2/thbip2.toml").expect("stdlib robot config");
        let mut config = RobotConfig::parse(text, "thbip2.toml").expect("valid config");
        // Joint 1 onto the node of joint 0, joints 3 and 4 onto the node of joint 2: 14 → 11 nodes.
        let n0 = config.joints[0].can_node;
        let n2 = config.joints[2].can_node;
        config.joints[1].can_node = n0;
        for j in 3..5 {
            config.joints[j].can_node = n2;
        }
        let s = CycleSchedule::from_config(&config);
        let feedback: Vec<(u32, u32)> =
            s.per_cycle.iter().filter(|f| f.name == "feedback").map(|f| (f.count, f.dlc)).collect();
        // 9 one-joint nodes (4 B), 1 two-joint node (6 B), 1 three-joint node (8 B).
        assert_eq!(feedback, vec![(9, 4), (1, 6), (1, 8)]);
        assert_eq!(s.periodic[0].count, 13);
        assert_eq!(s.bits_per_cycle_worst(), 115 + 3 * 135 + 95 + 9 * 95 + 115 + 135 + 6 * 115);
    }
}
