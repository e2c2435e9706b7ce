//! The robot configuration TOML (`thbip2.toml`): what URDF has no place for. Every key is
//! checked on load; an error names the key (`sole.heel`, `joint[3].sign`, …).
//!
//! Checks that need the URDF too (joint limits of the standing posture, sensor links, the
//! standing pelvis height against the leg kinematics) are done by [`super::Model`].

use super::JOINT_NAMES;
use super::error::{E_CONFIG_KEY, E_CONFIG_SYNTAX, E_CONFIG_VALUE, RobotError};
use toml::{Table, Value};

/// The sole rectangle in the foot (ankle) frame: origin at the ankle axes' intersection,
/// x forward along the sole, y to the robot's left, z up. Lengths in m.
#[derive(Clone, Debug, PartialEq)]
pub struct Sole {
    /// `heel + toe`.
    pub length: f64,
    /// `inner + outer`.
    pub width: f64,
    /// Ankle → heel edge, along −x.
    pub heel: f64,
    /// Ankle → toe edge, along +x.
    pub toe: f64,
    /// Ankle → inner (medial) edge: −y for the left foot, +y for the right.
    pub inner: f64,
    /// Ankle → outer (lateral) edge: +y for the left foot, −y for the right.
    pub outer: f64,
    /// Sole underside → ankle axes, along the foot's z.
    pub ankle_height: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Static Coulomb friction coefficient sole/floor.
    pub friction: f64,
}

/// What one step can do (m); used by the footstep planner's transition model.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// Largest rise or drop of the sole between two footholds.
    pub step_height: f64,
    /// Tallest obstacle the swing foot can clear.
    pub step_over_height: f64,
    /// Largest ankle-to-ankle distance along the stance foot's heading.
    pub max_step_length: f64,
    /// Largest lateral ankle-to-ankle distance.
    pub max_step_width: f64,
    /// Smallest lateral ankle-to-ankle distance (soles must not touch).
    pub min_foot_separation: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Bus {
    /// CAN bit rate, bit/s.
    pub bitrate: u32,
    /// Largest fraction of the bus a bundle may load (0..1].
    pub max_load: f64,
}

/// One motion controller on the CAN bus. Controller position (rad at the joint) =
/// `sign · (q − zero_offset)`; motor encoder counts = that · `gear_ratio · encoder_counts / 2π`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointConfig {
    /// URDF joint name.
    pub name: String,
    /// CAN node id, 1..=127, unique.
    pub can_node: u8,
    /// Encoder counts per motor revolution.
    pub encoder_counts: u32,
    /// Motor revolutions per joint revolution.
    pub gear_ratio: f64,
    /// +1 if the controller's positive direction is the URDF axis, −1 if opposite.
    pub sign: i8,
    /// URDF joint angle (rad) at which the controller reads zero.
    pub zero_offset: f64,
}

/// Default standing posture: pelvis level at `pelvis_height` (m above the floor the soles rest on),
/// joint angles `q` (rad) in [`JOINT_NAMES`] order.
#[derive(Clone, Debug, PartialEq)]
pub struct Standing {
    pub pelvis_height: f64,
    pub q: [f64; 14],
}

/// Where a sensor is mounted: a URDF link and the position in that link's frame (m).
#[derive(Clone, Debug, PartialEq)]
pub struct SensorMount {
    pub link: String,
    pub xyz: [f64; 3],
}

#[derive(Clone, Debug, PartialEq)]
pub struct Sensors {
    /// 6-axis force/torque sensor of the left foot.
    pub left_ft: SensorMount,
    /// 6-axis force/torque sensor of the right foot.
    pub right_ft: SensorMount,
    /// IMU in the torso.
    pub imu: SensorMount,
}

/// The typed robot configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotConfig {
    pub name: String,
    /// Control (and bundle sample) period, s.
    pub control_period: f64,
    pub sole: Sole,
    pub contact: Contact,
    pub reach: Reach,
    pub bus: Bus,
    /// One per joint, in [`JOINT_NAMES`] order (whatever the order in the file).
    pub joints: Vec<JointConfig>,
    pub standing: Standing,
    pub sensors: Sensors,
}

const FILE_KEYS: &[&str] = &["robot", "sole", "contact", "reach", "bus", "standing", "sensors", "joint"];

impl RobotConfig {
    /// Parses and validates a robot config. `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<RobotConfig, RobotError> {
        let root: Table = toml::from_str(text)
            .map_err(|e| RobotError::new(E_CONFIG_SYNTAX, file, "(file)", e.to_string().trim_end().to_string()))?;
        let r = Reader { file };
        r.only(&root, "", FILE_KEYS)?;

        let robot = r.table(&root, "", "robot", &["name", "control_period"])?;
        let name = r.string(robot, "robot", "name")?;
        if name.is_empty() {
            return Err(r.value("robot.name", "must not be empty"));
        }
        let control_period = r.number(robot, "robot", "control_period")?;
        if !(1e-4..=0.1).contains(&control_period) {
            return Err(r.value("robot.control_period", format!("{control_period} s is outside 0.0001..=0.1 s")));
        }

        let t = r.table(&root, "", "sole", &["length", "width", "heel", "toe", "inner", "outer", "ankle_height"])?;
        let len = |k: &str| r.length(t, "sole", k, 0.5);
        let sole = Sole {
            length: len("length")?,
            width: len("width")?,
            heel: len("heel")?,
            toe: len("toe")?,
            inner: len("inner")?,
            outer: len("outer")?,
            ankle_height: len("ankle_height")?,
        };
        if (sole.heel + sole.toe - sole.length).abs() > 1e-6 {
            return Err(
                r.value("sole.length", format!("{} m is not heel + toe = {} m", sole.length, sole.heel + sole.toe))
            );
        }
        if (sole.inner + sole.outer - sole.width).abs() > 1e-6 {
            return Err(r.value(
                "sole.width",
                format!("{} m is not inner + outer = {} m", sole.width, sole.inner + sole.outer),
            ));
        }

        let t = r.table(&root, "", "contact", &["friction"])?;
        let friction = r.number(t, "contact", "friction")?;
        if !(friction > 0.0 && friction <= 2.0) {
            return Err(r.value("contact.friction", format!("{friction} is outside (0, 2]")));
        }

        let keys = ["step_height", "step_over_height", "max_step_length", "max_step_width", "min_foot_separation"];
        let t = r.table(&root, "", "reach", &keys)?;
        let reach = Reach {
            step_height: r.length(t, "reach", "step_height", 1.0)?,
            step_over_height: r.length(t, "reach", "step_over_height", 1.0)?,
            max_step_length: r.length(t, "reach", "max_step_length", 1.0)?,
            max_step_width: r.length(t, "reach", "max_step_width", 1.0)?,
            min_foot_separation: r.length(t, "reach", "min_foot_separation", 1.0)?,
        };
        if reach.min_foot_separation >= reach.max_step_width {
            return Err(r.value("reach.min_foot_separation", "must be smaller than reach.max_step_width"));
        }
        if reach.min_foot_separation < 2.0 * sole.inner {
            return Err(r.value(
                "reach.min_foot_separation",
                format!(
                    "{} m lets the soles overlap (2 × sole.inner = {} m)",
                    reach.min_foot_separation,
                    2.0 * sole.inner
                ),
            ));
        }

        let t = r.table(&root, "", "bus", &["bitrate", "max_load"])?;
        let bitrate = r.integer(t, "bus", "bitrate")?;
        if !(10_000..=1_000_000).contains(&bitrate) {
            return Err(r.value("bus.bitrate", format!("{bitrate} bit/s is outside CAN 2.0's 10 kbit/s..=1 Mbit/s")));
        }
        let max_load = r.number(t, "bus", "max_load")?;
        if !(max_load > 0.0 && max_load <= 1.0) {
            return Err(r.value("bus.max_load", format!("{max_load} is outside (0, 1]")));
        }
        let bus = Bus { bitrate: bitrate as u32, max_load };

        let joints = r.joints(&root)?;
        let standing = r.standing(&root)?;

        let t = r.table(&root, "", "sensors", &["left_ft", "right_ft", "imu"])?;
        let sensors =
            Sensors { left_ft: r.mount(t, "left_ft")?, right_ft: r.mount(t, "right_ft")?, imu: r.mount(t, "imu")? };

        Ok(RobotConfig {
            name,
            control_period,
            sole,
            contact: Contact { friction },
            reach,
            bus,
            joints,
            standing,
            sensors,
        })
    }

    /// The controller entry of joint `name`.
    pub fn joint(&self, name: &str) -> Option<&JointConfig> {
        self.joints.iter().find(|j| j.name == name)
    }
}

struct Reader<'f> {
    file: &'f str,
}

fn path(prefix: &str, key: &str) -> String {
    if prefix.is_empty() { key.to_string() } else { format!("{prefix}.{key}") }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

impl Reader<'_> {
    fn key(&self, key: impl Into<String>, msg: impl Into<String>) -> RobotError {
        RobotError::new(E_CONFIG_KEY, self.file, key, msg)
    }

    fn value(&self, key: impl Into<String>, msg: impl Into<String>) -> RobotError {
        RobotError::new(E_CONFIG_VALUE, self.file, key, msg)
    }

    /// Unknown keys are errors: a typo must not silently fall back to nothing.
    fn only(&self, t: &Table, prefix: &str, allowed: &[&str]) -> Result<(), RobotError> {
        for k in t.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.key(path(prefix, k), format!("unknown key; expected one of: {}", allowed.join(", "))));
            }
        }
        Ok(())
    }

    fn get<'t>(&self, t: &'t Table, prefix: &str, key: &str) -> Result<&'t Value, RobotError> {
        t.get(key).ok_or_else(|| self.key(path(prefix, key), "missing"))
    }

    fn table<'t>(&self, t: &'t Table, prefix: &str, key: &str, allowed: &[&str]) -> Result<&'t Table, RobotError> {
        let p = path(prefix, key);
        match self.get(t, prefix, key)? {
            Value::Table(inner) => {
                self.only(inner, &p, allowed)?;
                Ok(inner)
            }
            v => Err(self.key(p, format!("must be a table, found {}", type_name(v)))),
        }
    }

    fn string(&self, t: &Table, prefix: &str, key: &str) -> Result<String, RobotError> {
        match self.get(t, prefix, key)? {
            Value::String(s) => Ok(s.clone()),
            v => Err(self.key(path(prefix, key), format!("must be a string, found {}", type_name(v)))),
        }
    }

    fn number(&self, t: &Table, prefix: &str, key: &str) -> Result<f64, RobotError> {
        let x = match self.get(t, prefix, key)? {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            v => return Err(self.key(path(prefix, key), format!("must be a number, found {}", type_name(v)))),
        };
        if !x.is_finite() {
            return Err(self.value(path(prefix, key), "must be finite"));
        }
        Ok(x)
    }

    fn integer(&self, t: &Table, prefix: &str, key: &str) -> Result<i64, RobotError> {
        match self.get(t, prefix, key)? {
            Value::Integer(i) => Ok(*i),
            v => Err(self.key(path(prefix, key), format!("must be an integer, found {}", type_name(v)))),
        }
    }

    /// A length in (0, max] m.
    fn length(&self, t: &Table, prefix: &str, key: &str, max: f64) -> Result<f64, RobotError> {
        let x = self.number(t, prefix, key)?;
        if !(x > 0.0 && x <= max) {
            return Err(self.value(path(prefix, key), format!("{x} m is outside (0, {max}] m")));
        }
        Ok(x)
    }

    fn joints(&self, root: &Table) -> Result<Vec<JointConfig>, RobotError> {
        let arr = match self.get(root, "", "joint")? {
            Value::Array(a) => a,
            v => {
                return Err(
                    self.key("joint", format!("must be an array of tables `[[joint]]`, found {}", type_name(v)))
                );
            }
        };
        let mut slots: Vec<Option<JointConfig>> = vec![None; JOINT_NAMES.len()];
        for (i, v) in arr.iter().enumerate() {
            let p = format!("joint[{i}]");
            let Value::Table(t) = v else {
                return Err(self.key(p, format!("must be a table, found {}", type_name(v))));
            };
            self.only(t, &p, &["name", "can_node", "encoder_counts", "gear_ratio", "sign", "zero_offset"])?;
            let name = self.string(t, &p, "name")?;
            let Some(slot) = JOINT_NAMES.iter().position(|n| *n == name) else {
                return Err(self.value(format!("{p}.name"), format!("`{name}` is not a joint of the robot")));
            };
            if slots[slot].is_some() {
                return Err(self.value(format!("{p}.name"), format!("`{name}` is configured twice")));
            }
            let can_node = self.integer(t, &p, "can_node")?;
            if !(1..=127).contains(&can_node) {
                return Err(
                    self.value(format!("{p}.can_node"), format!("{can_node} is outside the CAN node ids 1..=127"))
                );
            }
            let encoder_counts = self.integer(t, &p, "encoder_counts")?;
            if !(1..=(1 << 24)).contains(&encoder_counts) {
                return Err(
                    self.value(format!("{p}.encoder_counts"), format!("{encoder_counts} is outside 1..=16777216"))
                );
            }
            let gear_ratio = self.number(t, &p, "gear_ratio")?;
            if !(gear_ratio > 0.0 && gear_ratio <= 10_000.0) {
                return Err(self.value(format!("{p}.gear_ratio"), format!("{gear_ratio} is outside (0, 10000]")));
            }
            let sign = self.integer(t, &p, "sign")?;
            if sign != 1 && sign != -1 {
                return Err(self.value(format!("{p}.sign"), format!("{sign} must be 1 or -1")));
            }
            let zero_offset = self.number(t, &p, "zero_offset")?;
            if zero_offset.abs() > std::f64::consts::PI {
                return Err(self.value(format!("{p}.zero_offset"), format!("{zero_offset} rad is outside [-π, π]")));
            }
            slots[slot] = Some(JointConfig {
                name,
                can_node: can_node as u8,
                encoder_counts: encoder_counts as u32,
                gear_ratio,
                sign: sign as i8,
                zero_offset,
            });
        }
        let mut out = Vec::with_capacity(JOINT_NAMES.len());
        for (slot, name) in slots.into_iter().zip(JOINT_NAMES) {
            out.push(slot.ok_or_else(|| self.key("joint", format!("no [[joint]] entry for `{name}`")))?);
        }
        for (i, a) in out.iter().enumerate() {
            if let Some(b) = out[..i].iter().find(|b| b.can_node == a.can_node) {
                return Err(self.value(
                    format!("joint {}.can_node", a.name),
                    format!("node {} is already used by `{}`", a.can_node, b.name),
                ));
            }
        }
        Ok(out)
    }

    fn standing(&self, root: &Table) -> Result<Standing, RobotError> {
        let t = self.table(root, "", "standing", &["pelvis_height", "joints"])?;
        let pelvis_height = self.length(t, "standing", "pelvis_height", 5.0)?;
        let j = self.table(t, "standing", "joints", &JOINT_NAMES)?;
        let mut q = [0.0; 14];
        for (qi, name) in q.iter_mut().zip(JOINT_NAMES) {
            *qi = self.number(j, "standing.joints", name)?;
        }
        Ok(Standing { pelvis_height, q })
    }

    fn mount(&self, sensors: &Table, key: &str) -> Result<SensorMount, RobotError> {
        let p = format!("sensors.{key}");
        let t = self.table(sensors, "sensors", key, &["link", "xyz"])?;
        let link = self.string(t, &p, "link")?;
        let xyz = match self.get(t, &p, "xyz")? {
            Value::Array(a) if a.len() == 3 => {
                let mut out = [0.0; 3];
                for (o, v) in out.iter_mut().zip(a) {
                    *o = match v {
                        Value::Float(x) if x.is_finite() => *x,
                        Value::Integer(i) => *i as f64,
                        _ => return Err(self.key(format!("{p}.xyz"), "must hold three finite numbers")),
                    };
                }
                out
            }
            _ => return Err(self.key(format!("{p}.xyz"), "must be an array of three numbers [x, y, z] (m)")),
        };
        Ok(SensorMount { link, xyz })
    }
}
