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
    /// The THBIP-II schedule for a robot config:
    /// - 1 SYNC (1 byte: cycle counter),
    /// - ⌈joints / 4⌉ setpoint frames (four 16-bit setpoints each, 8 bytes),
    /// - ⌈joints / 4⌉ feedback frames (four 16-bit positions each, 8 bytes),
    /// - 4 foot force/torque frames (per foot: force xyz, then torque xyz, 3 × 16 bit = 6 bytes),
    /// - 2 IMU frames (angular rate xyz, acceleration xyz, 6 bytes each),
    /// - and, independent of the cycle, a 1-byte heartbeat from every controller and the master at 10 Hz.
    pub fn from_config(config: &RobotConfig) -> CycleSchedule {
        let joints = config.joints.len();
        let packed = joints.div_ceil(VALUES_PER_FRAME) as u32;
        CycleSchedule {
            period: config.control_period,
            bitrate: config.bus.bitrate,
            max_load: config.bus.max_load,
            per_cycle: vec![
                CycleFrame { name: "sync", count: 1, dlc: 1 },
                CycleFrame { name: "setpoint", count: packed, dlc: 8 },
                CycleFrame { name: "feedback", count: packed, dlc: 8 },
                CycleFrame { name: "foot_ft", count: 4, dlc: 6 },
                CycleFrame { name: "imu", count: 2, dlc: 6 },
            ],
            periodic: vec![PeriodicFrame { name: "heartbeat", count: joints as u32 + 1, dlc: 1, rate_hz: 10.0 }],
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
    fn thbip2_schedule_fits_200_hz() {
        let text = language::stdlib::file("robots/thbip2/thbip2.toml").expect("stdlib robot config");
        let config = RobotConfig::parse(text, "thbip2.toml").expect("valid config");
        let s = CycleSchedule::from_config(&config);
        // 65 + 4·135 + 4·135 + 4·115 + 2·115 bits.
        assert_eq!(s.bits_per_cycle_worst(), 65 + 540 + 540 + 460 + 230);
        let load = s.load();
        assert!(load > 0.3 && load < 0.7, "{load}");
        assert!(s.min_period() < 0.005);
    }
}
