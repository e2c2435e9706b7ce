//! Loading a bundle for playback: verify the file, match it to the configured robot, and reorder the
//! joint streams into the robot's joint order.

use crate::protocol::{self, Layout};
use crate::robot::RobotSetup;
use compiler::bundle::{Bundle, BundleError};
use std::fmt;

/// A refusal or failure with a stable code (`docs/errors/E06xx.md`) and the process exit code.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeError {
    pub code: &'static str,
    pub message: String,
    pub help: String,
    /// 1 = refused, 2 = usage / I/O.
    pub exit: u8,
}

impl RuntimeError {
    pub fn new(code: &'static str, exit: u8, message: impl Into<String>, help: impl Into<String>) -> Self {
        RuntimeError { code, message: message.into(), help: help.into(), exit }
    }
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error[{}]: {}", self.code, self.message)?;
        if !self.help.is_empty() {
            write!(f, "\n  help: {}", self.help)?;
        }
        Ok(())
    }
}

impl std::error::Error for RuntimeError {}

pub const E_BUNDLE_INTEGRITY: &str = "E0601";
pub const E_BUNDLE_VERSION: &str = "E0602";
pub const E_ROBOT_MISMATCH: &str = "E0603";
pub const E_BUNDLE_CONTENT: &str = "E0604";
pub const E_BUS_BUDGET: &str = "E0605";
pub const E_TRANSPORT: &str = "E0606";
pub const E_INJECT: &str = "E0607";
pub const E_RUN_FAULT: &str = "E0608";
pub const E_DRY_RUN: &str = "E0609";

/// A verified bundle matched to the robot.
#[derive(Clone, Debug)]
pub struct Playable {
    pub bundle: Bundle,
    /// Joint positions (rad) per sample in the robot's joint order, row-major.
    pub q: Vec<f64>,
    pub joint_count: usize,
}

impl Playable {
    pub fn sample_count(&self) -> usize {
        self.bundle.sample_count()
    }

    pub fn q_at(&self, k: usize) -> &[f64] {
        &self.q[k * self.joint_count..(k + 1) * self.joint_count]
    }

    pub fn duration(&self) -> f64 {
        self.sample_count() as f64 * self.bundle.header.control_period
    }
}

/// Decodes and checks `bytes` against `robot`: integrity (magic, hash), format version, robot
/// description hash, joint set, control period, finite values within the frame range, and the
/// bus budget of the protocol at the bundle's rate.
pub fn load(bytes: &[u8], robot: &RobotSetup, layout: &Layout) -> Result<Playable, RuntimeError> {
    let bundle = Bundle::from_bytes(bytes).map_err(|e| match e {
        BundleError::UnsupportedVersion(_) => RuntimeError::new(
            E_BUNDLE_VERSION,
            1,
            e.to_string(),
            "rebuild the bundle with this thbipc (`thbipc build`)",
        ),
        _ => RuntimeError::new(
            E_BUNDLE_INTEGRITY,
            1,
            format!("refusing the bundle: {e}"),
            "a bundle is only played exactly as the compiler verified it; rebuild it with `thbipc build`",
        ),
    })?;
    from_bundle(bundle, robot, layout)
}

pub fn from_bundle(bundle: Bundle, robot: &RobotSetup, layout: &Layout) -> Result<Playable, RuntimeError> {
    let h = &bundle.header;
    if h.provenance.robot_sha256 != robot.description_sha256 {
        return Err(RuntimeError::new(
            E_ROBOT_MISMATCH,
            1,
            format!(
                "refusing the bundle: it was compiled for robot description {} but this robot `{}` is {}",
                short(&h.provenance.robot_sha256),
                robot.name,
                short(&robot.description_sha256)
            ),
            "the URDF or robot config changed since the bundle was built; rebuild it against this robot",
        ));
    }
    let content = |m: String| {
        RuntimeError::new(
            E_BUNDLE_CONTENT,
            1,
            format!("refusing the bundle: {m}"),
            "rebuild the bundle with `thbipc build`",
        )
    };
    if (h.control_period - robot.control_period).abs() > 1e-9 {
        return Err(content(format!(
            "its control period is {} s, the robot's controllers run at {} s",
            h.control_period, robot.control_period
        )));
    }
    let nj = robot.joints.len();
    let mut map = Vec::with_capacity(nj);
    for ch in &robot.joints {
        let i = h
            .joint_names
            .iter()
            .position(|n| *n == ch.name)
            .ok_or_else(|| content(format!("it has no stream for joint {}", ch.name)))?;
        map.push(i);
    }
    if let Some(extra) = h.joint_names.iter().find(|n| robot.joint_index(n).is_none()) {
        return Err(content(format!("it drives joint `{extra}`, which this robot does not have")));
    }
    let n = bundle.sample_count();
    if n == 0 {
        return Err(content("it has no samples".into()));
    }
    let mut q = Vec::with_capacity(n * nj);
    for k in 0..n {
        let row = bundle.joints_at(k);
        for (j, &i) in map.iter().enumerate() {
            let v = row[i] as f64;
            if protocol::angle_to_lsb(v).is_none() {
                return Err(content(format!(
                    "sample {k}: joint {} = {v} rad does not fit a setpoint frame",
                    robot.joints[j].name
                )));
            }
            q.push(v);
        }
        let finite = bundle.samples.base[k].iter().chain(&bundle.samples.com[k]).all(|v| v.is_finite());
        if !finite {
            return Err(content(format!("sample {k}: non-finite base pose or centre of mass")));
        }
    }
    let load = protocol::bus_load(layout, robot.bus.bitrate, h.control_period);
    if load > robot.bus.max_load {
        return Err(RuntimeError::new(
            E_BUS_BUDGET,
            1,
            format!(
                "one control cycle needs {} bits ({:.1} % of {} bit/s at {} s), above the {:.0} % budget",
                protocol::bits_per_cycle(layout),
                load * 100.0,
                robot.bus.bitrate,
                h.control_period,
                robot.bus.max_load * 100.0
            ),
            "raise the control period or the bit rate",
        ));
    }
    Ok(Playable { bundle, q, joint_count: nj })
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}
