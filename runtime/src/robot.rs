//! What playback needs to know about the robot: per-joint CAN channels, soft limits, bus settings and
//! the URDF text the independent dry-run kinematics is built from.
//!
//! Built from the compiler's robot description (`compiler::robot`), or directly for tests.

use std::fmt;

/// One joint as the motion-controller firmware sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct JointChannel {
    /// URDF joint name.
    pub name: String,
    /// CAN node id of the motion controller that drives it (1..=13).
    pub can_node: u8,
    /// Encoder counts per motor revolution (after quadrature).
    pub encoder_counts: u32,
    /// Motor revolutions per joint revolution.
    pub gear_ratio: f64,
    /// +1 or -1: motor direction relative to the URDF axis.
    pub sign: f64,
    /// Joint angle (rad) at motor count zero, URDF convention.
    pub zero_offset: f64,
    /// URDF position limits (rad).
    pub lower: f64,
    pub upper: f64,
    /// URDF velocity limit (rad/s).
    pub velocity: f64,
}

impl JointChannel {
    /// Joint-angle resolution of the encoder (rad per count).
    pub fn resolution(&self) -> f64 {
        std::f64::consts::TAU / (self.encoder_counts as f64 * self.gear_ratio)
    }
}

/// CAN bus settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BusSettings {
    /// bit/s
    pub bitrate: u32,
    /// Highest allowed fraction of the bit rate per control cycle (worst-case stuffing).
    pub max_load: f64,
}

/// The sole rectangle in the foot (ankle) frame (m): x forward, y to the robot's left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoleBox {
    /// Ankle → heel edge (along −x), ankle → toe edge (along +x).
    pub heel: f64,
    pub toe: f64,
    /// Ankle → medial / lateral edge.
    pub inner: f64,
    pub outer: f64,
    /// Sole underside → ankle axes, along the foot's z.
    pub ankle_height: f64,
}

/// The robot as playback sees it. Immutable once built.
#[derive(Clone, Debug)]
pub struct RobotSetup {
    pub name: String,
    /// Channels in the robot's joint order.
    pub joints: Vec<JointChannel>,
    pub bus: BusSettings,
    /// s
    pub control_period: f64,
    /// SHA-256 (hex) of the robot description a bundle must have been compiled for.
    pub description_sha256: String,
    /// URDF text (the dry run builds its own kinematics from it).
    pub urdf: String,
    pub sole: SoleBox,
    /// kg
    pub total_mass: f64,
    /// Default standing posture (rad, robot joint order): where the simulated drives power up.
    pub standing: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SetupError(pub String);

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "robot setup: {}", self.0)
    }
}

impl std::error::Error for SetupError {}

impl RobotSetup {
    /// THBIP-II from the embedded standard library, as the compiler describes it.
    pub fn thbip2() -> Result<RobotSetup, SetupError> {
        RobotSetup::from_stdlib("thbip2")
    }

    pub fn from_stdlib(name: &str) -> Result<RobotSetup, SetupError> {
        let model = compiler::robot::Model::load(name).map_err(|e| SetupError(e.to_string()))?;
        let urdf = language::stdlib::file(&format!("robots/{name}/{name}.urdf"))
            .ok_or_else(|| SetupError(format!("no URDF for robot `{name}` in the standard library")))?;
        RobotSetup::from_model(&model, urdf)
    }

    /// From a compiler robot model and the URDF text it was built from.
    pub fn from_model(model: &compiler::robot::Model, urdf: &str) -> Result<RobotSetup, SetupError> {
        let cfg = &model.config;
        let joints = model
            .joints
            .iter()
            .map(|j| {
                let c =
                    cfg.joints.iter().find(|c| c.name == j.name).ok_or_else(|| {
                        SetupError(format!("joint {} has no CAN channel in the robot config", j.name))
                    })?;
                Ok(JointChannel {
                    name: j.name.to_string(),
                    can_node: c.can_node,
                    encoder_counts: c.encoder_counts,
                    gear_ratio: c.gear_ratio,
                    sign: c.sign as f64,
                    zero_offset: c.zero_offset,
                    lower: j.lower,
                    upper: j.upper,
                    velocity: j.velocity,
                })
            })
            .collect::<Result<Vec<_>, SetupError>>()?;
        let setup = RobotSetup {
            name: cfg.name.clone(),
            joints,
            bus: BusSettings { bitrate: cfg.bus.bitrate, max_load: cfg.bus.max_load },
            control_period: cfg.control_period,
            description_sha256: model.description_sha256().to_string(),
            urdf: urdf.to_string(),
            sole: SoleBox {
                heel: cfg.sole.heel,
                toe: cfg.sole.toe,
                inner: cfg.sole.inner,
                outer: cfg.sole.outer,
                ankle_height: cfg.sole.ankle_height,
            },
            total_mass: model.total_mass,
            standing: cfg.standing.q.to_vec(),
        };
        setup.validate()?;
        Ok(setup)
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Checks what the protocol relies on: node ids in range, sane encoder and limits.
    pub fn validate(&self) -> Result<(), SetupError> {
        if self.joints.is_empty() {
            return Err(SetupError("no joints".into()));
        }
        if !(self.control_period > 0.0 && self.control_period.is_finite()) {
            return Err(SetupError(format!("control period {} s is not positive", self.control_period)));
        }
        if self.bus.bitrate == 0 || !(self.bus.max_load > 0.0 && self.bus.max_load <= 1.0) {
            return Err(SetupError("bus bitrate must be positive and max_load in (0, 1]".into()));
        }
        for (i, j) in self.joints.iter().enumerate() {
            if !(1..=crate::protocol::MAX_MOTION_NODE).contains(&j.can_node) {
                return Err(SetupError(format!(
                    "joint {} has CAN node {}; motion controllers use nodes 1..={}",
                    j.name,
                    j.can_node,
                    crate::protocol::MAX_MOTION_NODE
                )));
            }
            if j.encoder_counts == 0 || j.gear_ratio.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Err(SetupError(format!("joint {}: encoder counts and gear ratio must be positive", j.name)));
            }
            if j.sign != 1.0 && j.sign != -1.0 {
                return Err(SetupError(format!("joint {}: sign must be +1 or -1", j.name)));
            }
            let limit = crate::protocol::ANGLE_LSB * i16::MAX as f64;
            if j.lower.partial_cmp(&j.upper) != Some(std::cmp::Ordering::Less) || j.lower < -limit || j.upper > limit {
                return Err(SetupError(format!(
                    "joint {}: limits [{}, {}] must be ordered and within the frame range ±{limit:.4} rad",
                    j.name, j.lower, j.upper
                )));
            }
            if j.velocity.is_nan() || j.velocity <= 0.0 {
                return Err(SetupError(format!("joint {}: velocity limit must be positive", j.name)));
            }
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                return Err(SetupError(format!("joint {} listed twice", j.name)));
            }
        }
        Ok(())
    }
}
