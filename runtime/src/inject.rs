//! Fault injection specs for `--inject`, one fault per flag:
//!
//! ```text
//! KIND[:TARGET]@T[..T_END][+AMOUNT]
//! lost-feedback:l_knee@1.0        the joint's feedback frame stops from t = 1.0 s
//! silent:l_knee@1.0               the joint's whole controller node goes quiet (no feedback, no heartbeat)
//! stuck:r_hip_pitch@1.5           the joint stops moving (mechanically stuck)
//! following-error:l_knee@1.0+0.1  the measured position is off by 0.1 rad (default 0.1)
//! late:l_knee@1.0+25              the node's feedback arrives 25 ms late (default 25)
//! drop:SETPOINT_G1@1.0..1.2     frames with that name (or hex id, e.g. 0x108) are lost on the bus
//! bus-off@2.0                     the CAN controller goes bus-off
//! error-frames@1.0+20             a burst of 20 error frames (default 20)
//! tx-full@2.0..2.0004             the transmit queue refuses frames (until the end time, if given)
//! late-wakeup@1.0+30              one wake-up of the control loop is 30 ms late (default 30)
//! sigint@1.0                      as if Ctrl-C were pressed (give twice for a second press)
//! ```

use crate::protocol::{Layout, cycle_schedule};
use crate::robot::RobotSetup;
use std::fmt;
use std::time::Duration;

#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    LostFeedback { joint: usize },
    Silent { joint: usize },
    Stuck { joint: usize },
    FollowingError { joint: usize, offset: f64 },
    Late { joint: usize, delay: Duration },
    Drop { id: u16 },
    BusOff,
    ErrorFrames { count: u32 },
    TxFull,
    LateWakeup { by: Duration },
    Sigint,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Injection {
    pub at: Duration,
    /// End of the fault for interval faults (`drop`, `tx-full`); `None` = until the end of the run.
    pub until: Option<Duration>,
    pub kind: FaultKind,
    /// The spec as written (for logs).
    pub spec: String,
}

impl Injection {
    pub fn active(&self, t: Duration) -> bool {
        t >= self.at && self.until.is_none_or(|u| t < u)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct InjectError(pub String);

impl fmt::Display for InjectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "--inject: {}", self.0)
    }
}

impl std::error::Error for InjectError {}

fn seconds(s: &str, spec: &str) -> Result<Duration, InjectError> {
    let v: f64 = s.trim().parse().map_err(|_| InjectError(format!("`{spec}`: `{s}` is not a time in seconds")))?;
    if !(v >= 0.0 && v.is_finite() && v < 1e7) {
        return Err(InjectError(format!("`{spec}`: time {v} must be non-negative")));
    }
    Ok(Duration::from_secs_f64(v))
}

/// Parses one spec against the robot's joint names and frame names.
pub fn parse(spec: &str, robot: &RobotSetup, layout: &Layout) -> Result<Injection, InjectError> {
    let bad = |why: &str| InjectError(format!("`{spec}`: {why} (form: KIND[:TARGET]@T[..T_END][+AMOUNT])"));
    let (head, when) = spec.split_once('@').ok_or_else(|| bad("missing `@T`"))?;
    let (kind, target) = match head.split_once(':') {
        Some((k, t)) => (k.trim(), Some(t.trim())),
        None => (head.trim(), None),
    };
    let (when, amount) = match when.split_once('+') {
        Some((w, a)) => (w, Some(a.trim())),
        None => (when, None),
    };
    let (at, until) = match when.split_once("..") {
        Some((a, b)) => (seconds(a, spec)?, Some(seconds(b, spec)?)),
        None => (seconds(when, spec)?, None),
    };
    if until.is_some_and(|u| u <= at) {
        return Err(bad("the end time must be after the start"));
    }
    let amount_f = |default: f64| -> Result<f64, InjectError> {
        match amount {
            None => Ok(default),
            Some(a) => a.parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or_else(|| bad("bad amount")),
        }
    };
    let joint = || -> Result<usize, InjectError> {
        let t = target.ok_or_else(|| bad("this fault needs a joint name, e.g. `:l_knee`"))?;
        robot.joint_index(t).ok_or_else(|| {
            let names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
            bad(&format!("unknown joint `{t}`; joints are {}", names.join(", ")))
        })
    };
    let no_target = || if target.is_some() { Err(bad("this fault takes no target")) } else { Ok(()) };
    let kind = match kind {
        "lost-feedback" => FaultKind::LostFeedback { joint: joint()? },
        "silent" => FaultKind::Silent { joint: joint()? },
        "stuck" => FaultKind::Stuck { joint: joint()? },
        "following-error" => FaultKind::FollowingError { joint: joint()?, offset: amount_f(0.1)? },
        "late" => FaultKind::Late { joint: joint()?, delay: Duration::from_secs_f64(amount_f(25.0)? / 1e3) },
        "drop" => {
            let t = target.ok_or_else(|| bad("drop needs a frame name or hex id, e.g. `:SETPOINT_G0`"))?;
            let id = if let Some(hex) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
                u16::from_str_radix(hex, 16).ok().filter(|&v| v < 0x800).ok_or_else(|| bad("bad hex id"))?
            } else {
                cycle_schedule(layout)
                    .into_iter()
                    .find(|f| f.name == t)
                    .map(|f| f.id)
                    .ok_or_else(|| bad(&format!("unknown frame `{t}`")))?
            };
            FaultKind::Drop { id }
        }
        "bus-off" => {
            no_target()?;
            FaultKind::BusOff
        }
        "error-frames" => {
            no_target()?;
            FaultKind::ErrorFrames { count: amount_f(20.0)?.round() as u32 }
        }
        "tx-full" => {
            no_target()?;
            FaultKind::TxFull
        }
        "late-wakeup" => {
            no_target()?;
            FaultKind::LateWakeup { by: Duration::from_secs_f64(amount_f(30.0)? / 1e3) }
        }
        "sigint" => {
            no_target()?;
            FaultKind::Sigint
        }
        other => return Err(bad(&format!("unknown fault kind `{other}`"))),
    };
    Ok(Injection { at, until, kind, spec: spec.to_string() })
}
