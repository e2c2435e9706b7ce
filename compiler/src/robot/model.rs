//! The immutable robot [`Model`], built once from the URDF (urdf-rs) and the robot config TOML.
//!
//! Topology is fixed by the THBIP-II contract (DESIGN.md): body 0 is the `pelvis` (trunk, head and
//! pelvis as one rigid body), joint `i` (in [`JOINT_NAMES`] order) moves body `i + 1`. Each leg is a
//! serial chain pelvis → hip yaw → hip roll → hip pitch (thigh) → knee (shank) → ankle pitch →
//! ankle roll (foot); each arm is one body on its shoulder pitch joint. That is the paper's
//! 15-rigid-body model. The geometry (joint origins, axes, inertias) comes from the URDF, so a
//! different URDF with the same names works; the closed-form leg IK is exact when the hip axes
//! intersect and the leg is straight in the zero pose, and Newton refinement covers the rest.

use super::JOINT_NAMES;
use super::config::RobotConfig;
use super::error::{E_CONFIG_VALUE, E_UNKNOWN_ROBOT, E_URDF_PARSE, E_URDF_PHYSICS, E_URDF_STRUCTURE, RobotError};
use super::kinematics::{Config, Data, forward_kinematics};
use crate::plan::Foothold;
use language::ir::Foot;
use nalgebra::{Isometry3, Matrix3, Rotation3, SymmetricEigen, Translation3, UnitQuaternion, Vector3};

/// Number of actuated joints.
pub const NQ: usize = 14;
/// Number of rigid bodies (pelvis + 6 per leg + 1 per arm).
pub const NB: usize = 15;
/// Standard gravity (m/s²), along world −z.
pub const GRAVITY: f64 = 9.81;
/// Smallest knee bend (rad) the IK and the standing posture accept: below it the leg Jacobian is
/// nearly singular (vertical foot velocity amplified by 1/sin(knee) > 100).
pub const STRETCHED_KNEE_MARGIN: f64 = 0.01;

/// Index range of a leg's joints in `q` (six, hip yaw first).
pub fn leg_joints(foot: Foot) -> std::ops::Range<usize> {
    match foot {
        Foot::Left => 0..6,
        Foot::Right => 6..12,
    }
}

/// Body index of a foot (the ankle-roll link).
pub fn foot_body(foot: Foot) -> usize {
    leg_joints(foot).end
}

/// A rigid body. `com` (m) and `inertia` (kg·m², about the CoM) are in the body frame, which
/// is the frame of the joint that moves it.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub name: String,
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

/// A revolute joint: `origin` places the joint (= child body) frame in the parent body frame at
/// q = 0; `axis` (unit) is in the joint frame. Limits in rad, rad/s and N·m.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: &'static str,
    /// Parent body index.
    pub parent: usize,
    pub origin: Isometry3<f64>,
    pub axis: Vector3<f64>,
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

/// Hot-path copy of the tree, indexed by body (entry 0 = pelvis, unused joint fields).
/// The joint rotation is `R(q) = r0 + sin q · k1 + (1 − cos q) · k2` (Rodrigues, with the
/// constant origin rotation folded in), so FK needs one sin/cos and no axis-angle conversion.
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    pub parent: [usize; NB],
    pub origin_pos: [Vector3<f64>; NB],
    pub r0: [Matrix3<f64>; NB],
    pub k1: [Matrix3<f64>; NB],
    pub k2: [Matrix3<f64>; NB],
    /// Joint axis in the parent frame (= r0 · axis, unchanged by the joint's own rotation).
    pub axis_parent: [Vector3<f64>; NB],
    /// Joint axis in the joint (child body) frame.
    pub axis_local: [Vector3<f64>; NB],
    /// The joint origin coincides with the parent's origin.
    pub origin_zero: [bool; NB],
    pub mass: [f64; NB],
    pub com: [Vector3<f64>; NB],
    pub inertia: [Matrix3<f64>; NB],
    /// 0: general joint; 1/2/3: origin rotation identity and axis +x/+y/+z (the fast path).
    pub kind: [u8; NB],
    /// Inertia is diagonal in the body frame (then `inertia_diag` holds it).
    pub diagonal: [bool; NB],
    pub inertia_diag: [Vector3<f64>; NB],
}

/// Leg geometry for the closed-form IK, from the zero pose.
#[derive(Clone, Debug, PartialEq)]
pub struct LegGeometry {
    /// Hip centre (roll/pitch axes' intersection) in the pelvis frame, m.
    pub hip: Vector3<f64>,
    /// Hip centre → knee axis, m.
    pub thigh: f64,
    /// Knee axis → ankle axes, m.
    pub shank: f64,
    /// The closed form is exact for this URDF (axes intersect, straight zero pose); otherwise it
    /// is only the start of the Newton refinement.
    pub closed_form_exact: bool,
}

/// The robot: bodies, joints, limits, configuration. Immutable; build once, share freely.
#[derive(Clone, Debug)]
pub struct Model {
    /// URDF robot name.
    pub name: String,
    pub bodies: Vec<Body>,
    /// In [`JOINT_NAMES`] order; joint `i` moves body `i + 1`.
    pub joints: Vec<Joint>,
    pub config: RobotConfig,
    /// kg.
    pub total_mass: f64,
    /// World gravity vector (m/s²), `(0, 0, −GRAVITY)`.
    pub gravity: Vector3<f64>,
    /// Left, right.
    pub legs: [LegGeometry; 2],
    pub(crate) tree: Tree,
    sha256: String,
}

fn vec3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::from(vec3(&p.xyz)), UnitQuaternion::from_rotation_matrix(&r))
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl Model {
    /// THBIP-II from the embedded standard library.
    pub fn thbip2() -> Result<Model, RobotError> {
        Model::load("thbip2")
    }

    /// A robot of the standard library by name (`stdlib/robots/<name>/<name>.{urdf,toml}`).
    pub fn load(name: &str) -> Result<Model, RobotError> {
        let ok_name = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        let urdf = ok_name.then(|| language::stdlib::file(&format!("robots/{name}/{name}.urdf"))).flatten();
        let toml = ok_name.then(|| language::stdlib::file(&format!("robots/{name}/{name}.toml"))).flatten();
        match (urdf, toml) {
            (Some(u), Some(t)) => Model::from_named_strs(u, t, &format!("{name}.urdf"), &format!("{name}.toml")),
            _ => Err(RobotError::new(
                E_UNKNOWN_ROBOT,
                name,
                "robot",
                format!("no robot `{name}` in the standard library"),
            )),
        }
    }

    /// A model from URDF text and robot config text.
    pub fn from_strs(urdf: &str, toml: &str) -> Result<Model, RobotError> {
        Model::from_named_strs(urdf, toml, "robot.urdf", "robot.toml")
    }

    /// Like [`Model::from_strs`]; the file names are used in errors.
    pub fn from_named_strs(urdf: &str, toml: &str, urdf_file: &str, toml_file: &str) -> Result<Model, RobotError> {
        let robot = urdf_rs::read_from_string(urdf)
            .map_err(|e| RobotError::new(E_URDF_PARSE, urdf_file, "(file)", e.to_string()))?;
        let config = RobotConfig::parse(toml, toml_file)?;
        let (bodies, joints) = tree_from_urdf(&robot, urdf_file)?;
        let tree = hot_tree(&bodies, &joints);
        let total_mass: f64 = bodies.iter().map(|b| b.mass).sum();
        if total_mass.is_nan() || total_mass <= 0.0 {
            return Err(RobotError::new(E_URDF_PHYSICS, urdf_file, "mass", "the robot has no mass"));
        }
        let zero_leg = LegGeometry { hip: Vector3::zeros(), thigh: 0.0, shank: 0.0, closed_form_exact: false };
        let mut model = Model {
            name: robot.name.clone(),
            bodies,
            joints,
            config,
            total_mass,
            gravity: Vector3::new(0.0, 0.0, -GRAVITY),
            legs: [zero_leg.clone(), zero_leg],
            tree,
            sha256: crate::bundle::sha256_hex(&[urdf.as_bytes(), toml.as_bytes()]),
        };
        model.legs = [leg_geometry(&model, Foot::Left, urdf_file)?, leg_geometry(&model, Foot::Right, urdf_file)?];
        validate_against_urdf(&model, toml_file)?;
        Ok(model)
    }

    /// SHA-256 (lowercase hex) of the URDF bytes followed by the TOML bytes.
    pub fn description_sha256(&self) -> &str {
        &self.sha256
    }

    /// Index of joint `name` in `q`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        JOINT_NAMES.iter().position(|n| *n == name)
    }

    /// Index of body (URDF link) `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Leg geometry of `foot`'s leg.
    pub fn leg(&self, foot: Foot) -> &LegGeometry {
        match foot {
            Foot::Left => &self.legs[0],
            Foot::Right => &self.legs[1],
        }
    }

    /// Maximum hip-centre-to-ankle distance (m), legs straight.
    pub fn leg_length(&self, foot: Foot) -> f64 {
        let l = self.leg(foot);
        l.thigh + l.shank
    }

    /// The standing configuration: pelvis level at `standing.pelvis_height` above the origin.
    pub fn standing_config(&self) -> Config {
        Config { base: Isometry3::translation(0.0, 0.0, self.config.standing.pelvis_height), q: self.config.standing.q }
    }

    /// The ankle (foot-link) frame of a foothold: the ankle is `sole.ankle_height` above the sole
    /// underside at `(x, y, z)`, the sole level with heading `yaw`.
    pub fn ankle_pose(&self, f: &Foothold) -> Isometry3<f64> {
        Isometry3::new(Vector3::new(f.x, f.y, f.z + self.config.sole.ankle_height), Vector3::z() * f.yaw)
    }
}

fn structure(file: &str, key: impl Into<String>, msg: impl Into<String>) -> RobotError {
    RobotError::new(E_URDF_STRUCTURE, file, key, msg)
}

fn physics(file: &str, key: impl Into<String>, msg: impl Into<String>) -> RobotError {
    RobotError::new(E_URDF_PHYSICS, file, key, msg)
}

/// Parent joint (in JOINT_NAMES order) of each contract joint; `None` = pelvis.
fn contract_parent(i: usize) -> Option<usize> {
    match i {
        0 | 6 | 12 | 13 => None,
        _ => Some(i - 1),
    }
}

fn tree_from_urdf(robot: &urdf_rs::Robot, file: &str) -> Result<(Vec<Body>, Vec<Joint>), RobotError> {
    let link_named = |name: &str| robot.links.iter().find(|l| l.name == name);
    let Some(pelvis) = link_named("pelvis") else {
        return Err(structure(file, "link pelvis", "the root link must be named `pelvis`"));
    };
    for j in &robot.joints {
        if !JOINT_NAMES.contains(&j.name.as_str()) {
            return Err(structure(
                file,
                format!("joint {}", j.name),
                "not a THBIP-II joint (fixed joints and extra links are not supported; merge them into their parent link)",
            ));
        }
    }
    if let Some(j) = robot.joints.iter().find(|j| j.child.link == "pelvis") {
        return Err(structure(file, format!("joint {}", j.name), "`pelvis` must be the root link"));
    }
    let mut bodies = vec![body(pelvis, file)?];
    let mut joints = Vec::with_capacity(NQ);
    for (i, name) in JOINT_NAMES.iter().enumerate() {
        let mut found = robot.joints.iter().filter(|j| j.name == *name);
        let Some(j) = found.next() else {
            return Err(structure(file, format!("joint {name}"), "missing"));
        };
        if found.next().is_some() {
            return Err(structure(file, format!("joint {name}"), "defined twice"));
        }
        if j.joint_type != urdf_rs::JointType::Revolute {
            return Err(structure(file, format!("joint {name}"), format!("must be revolute, is {:?}", j.joint_type)));
        }
        let parent_link = match contract_parent(i) {
            None => "pelvis".to_string(),
            Some(p) => {
                robot.joints.iter().find(|x| x.name == JOINT_NAMES[p]).map(|x| x.child.link.clone()).unwrap_or_default()
            }
        };
        if j.parent.link != parent_link {
            return Err(structure(
                file,
                format!("joint {name}"),
                format!(
                    "parent link must be `{parent_link}` (the child of the previous joint), is `{}`",
                    j.parent.link
                ),
            ));
        }
        if bodies.iter().any(|b| b.name == j.child.link) {
            return Err(structure(
                file,
                format!("joint {name}"),
                format!("child link `{}` is used twice", j.child.link),
            ));
        }
        let Some(child) = link_named(&j.child.link) else {
            return Err(structure(
                file,
                format!("joint {name}"),
                format!("child link `{}` does not exist", j.child.link),
            ));
        };
        bodies.push(body(child, file)?);
        let axis = vec3(&j.axis.xyz);
        let n = axis.norm();
        if !(n.is_finite() && n > 1e-9) {
            return Err(physics(file, format!("joint {name} axis"), "must be a non-zero vector"));
        }
        let l = &j.limit;
        let finite = [l.lower, l.upper, l.velocity, l.effort].iter().all(|x| x.is_finite());
        if !finite || l.lower > l.upper || l.velocity <= 0.0 || l.effort <= 0.0 {
            return Err(physics(
                file,
                format!("joint {name} limit"),
                "needs finite lower <= upper, velocity > 0 and effort > 0",
            ));
        }
        let origin = pose(&j.origin);
        if !origin.translation.vector.iter().chain(origin.rotation.coords.iter()).all(|x| x.is_finite()) {
            return Err(physics(file, format!("joint {name} origin"), "must be finite"));
        }
        joints.push(Joint {
            name,
            parent: contract_parent(i).map_or(0, |p| p + 1),
            origin,
            axis: axis / n,
            lower: l.lower,
            upper: l.upper,
            velocity: l.velocity,
            effort: l.effort,
        });
    }
    if robot.links.len() != NB {
        let extra = robot.links.iter().find(|l| !bodies.iter().any(|b| b.name == l.name));
        let key = extra.map_or("links".to_string(), |l| format!("link {}", l.name));
        return Err(structure(file, key, format!("the robot must have exactly {NB} links, has {}", robot.links.len())));
    }
    Ok((bodies, joints))
}

fn body(link: &urdf_rs::Link, file: &str) -> Result<Body, RobotError> {
    let key = format!("link {} inertial", link.name);
    let inertial = &link.inertial;
    let m = inertial.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(physics(file, key, format!("mass {m} kg must be finite and >= 0")));
    }
    let i = &inertial.inertia;
    let local = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !local.iter().all(|x| x.is_finite()) {
        return Err(physics(file, key, "inertia must be finite"));
    }
    let p = SymmetricEigen::new(local).eigenvalues;
    let tol = 1e-12 * (1.0 + p.abs().max());
    let triangle = p[0] <= p[1] + p[2] + tol && p[1] <= p[0] + p[2] + tol && p[2] <= p[0] + p[1] + tol;
    if p.min() < -tol || !triangle {
        return Err(physics(
            file,
            key,
            "inertia tensor must be positive semi-definite and satisfy the triangle inequality",
        ));
    }
    let origin = pose(&inertial.origin);
    let r = origin.rotation.to_rotation_matrix();
    Ok(Body {
        name: link.name.clone(),
        mass: m,
        com: origin.translation.vector,
        inertia: r.matrix() * local * r.matrix().transpose(),
    })
}

fn hot_tree(bodies: &[Body], joints: &[Joint]) -> Tree {
    let mut t = Tree {
        parent: [0; NB],
        origin_pos: [Vector3::zeros(); NB],
        r0: [Matrix3::identity(); NB],
        k1: [Matrix3::zeros(); NB],
        k2: [Matrix3::zeros(); NB],
        axis_parent: [Vector3::zeros(); NB],
        axis_local: [Vector3::zeros(); NB],
        origin_zero: [false; NB],
        mass: [0.0; NB],
        com: [Vector3::zeros(); NB],
        inertia: [Matrix3::zeros(); NB],
        kind: [0; NB],
        diagonal: [false; NB],
        inertia_diag: [Vector3::zeros(); NB],
    };
    for (b, body) in bodies.iter().enumerate() {
        t.mass[b] = body.mass;
        t.com[b] = body.com;
        t.inertia[b] = body.inertia;
        let i = &body.inertia;
        t.diagonal[b] = i[(0, 1)] == 0.0 && i[(0, 2)] == 0.0 && i[(1, 2)] == 0.0;
        t.inertia_diag[b] = Vector3::new(i[(0, 0)], i[(1, 1)], i[(2, 2)]);
    }
    for (i, j) in joints.iter().enumerate() {
        let b = i + 1;
        let r0 = *j.origin.rotation.to_rotation_matrix().matrix();
        let k = skew(&j.axis);
        t.parent[b] = j.parent;
        t.origin_pos[b] = j.origin.translation.vector;
        t.r0[b] = r0;
        t.k1[b] = r0 * k;
        t.k2[b] = r0 * k * k;
        t.axis_parent[b] = r0 * j.axis;
        t.axis_local[b] = j.axis;
        t.origin_zero[b] = t.origin_pos[b] == Vector3::zeros();
        if (r0 - Matrix3::identity()).norm() < 1e-15 {
            for (k, e) in [Vector3::x(), Vector3::y(), Vector3::z()].iter().enumerate() {
                if (j.axis - e).norm() < 1e-15 {
                    t.kind[b] = k as u8 + 1;
                }
            }
        }
    }
    t
}

fn leg_geometry(model: &Model, foot: Foot, file: &str) -> Result<LegGeometry, RobotError> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &Config { base: Isometry3::identity(), q: [0.0; NQ] });
    let j = leg_joints(foot).start;
    let (yaw, roll, pitch, knee, ankle_p, ankle_r) = (j + 1, j + 2, j + 3, j + 4, j + 5, j + 6);
    let p = |b: usize| data.pos[b];
    let hip = p(roll);
    let thigh = (p(knee) - hip).norm();
    let shank = (p(ankle_p) - p(knee)).norm();
    if !(thigh > 1e-3 && shank > 1e-3) {
        return Err(structure(
            file,
            format!("joint {}", JOINT_NAMES[j + 3]),
            "thigh and shank must be longer than 1 mm",
        ));
    }
    let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-9;
    let xy = |a: Vector3<f64>, b: Vector3<f64>| (a.xy() - b.xy()).norm() < 1e-9;
    let axes = [Vector3::z(), Vector3::x(), Vector3::y(), Vector3::y(), Vector3::y(), Vector3::x()];
    let axes_ok = axes.iter().enumerate().all(|(k, a)| close(data.axis[j + 1 + k], *a));
    let exact = axes_ok
        && close(p(pitch), hip)
        && xy(p(yaw), hip)
        && xy(p(knee), hip)
        && xy(p(ankle_p), hip)
        && close(p(ankle_r), p(ankle_p))
        && (data.rot[ankle_r] - Matrix3::identity()).norm() < 1e-9
        && p(knee).z < hip.z
        && p(ankle_p).z < p(knee).z;
    Ok(LegGeometry { hip, thigh, shank, closed_form_exact: exact })
}

fn validate_against_urdf(model: &Model, file: &str) -> Result<(), RobotError> {
    let c = &model.config;
    let bad = |key: String, msg: String| RobotError::new(E_CONFIG_VALUE, file, key, msg);
    if c.name != model.name {
        return Err(bad(
            "robot.name".into(),
            format!("`{}` differs from the URDF robot name `{}`", c.name, model.name),
        ));
    }
    for (i, (q, j)) in c.standing.q.iter().zip(&model.joints).enumerate() {
        if *q < j.lower || *q > j.upper {
            return Err(bad(
                format!("standing.joints.{}", JOINT_NAMES[i]),
                format!("{q} rad is outside the URDF limits [{}, {}]", j.lower, j.upper),
            ));
        }
    }
    for foot in [Foot::Left, Foot::Right] {
        let k = leg_joints(foot).start + 3;
        if c.standing.q[k] < STRETCHED_KNEE_MARGIN {
            return Err(bad(
                format!("standing.joints.{}", JOINT_NAMES[k]),
                format!(
                    "the knee must be bent at least {STRETCHED_KNEE_MARGIN} rad (a stretched knee is an IK singularity)"
                ),
            ));
        }
    }
    for (key, s) in [("left_ft", &c.sensors.left_ft), ("right_ft", &c.sensors.right_ft), ("imu", &c.sensors.imu)] {
        if model.body_index(&s.link).is_none() {
            return Err(bad(format!("sensors.{key}.link"), format!("`{}` is not a link of the URDF", s.link)));
        }
    }
    // The standing pelvis height must put both soles flat on the floor (z = 0).
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.standing_config());
    for foot in [Foot::Left, Foot::Right] {
        let b = foot_body(foot);
        let sole_z = data.pos[b].z - c.sole.ankle_height;
        let tilt = (data.rot[b].column(2).into_owned() - Vector3::z()).norm();
        if sole_z.abs() > 1e-3 || tilt > 1e-3 {
            return Err(bad(
                "standing.pelvis_height".into(),
                format!(
                    "with this posture the {} sole is {:.4} m above the floor and tilted {:.4} rad; soles must rest flat at z = 0",
                    if foot == Foot::Left { "left" } else { "right" },
                    sole_z,
                    tilt
                ),
            ));
        }
    }
    Ok(())
}

/// `rp · R_joint(q)` for body `b` (eqs. 1–3): axis-aligned joints rotate two columns of `rp`,
/// others use Rodrigues' formula with the origin rotation folded in.
#[inline(always)]
pub(crate) fn child_rotation(t: &Tree, b: usize, rp: &Matrix3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = super::fastmath::sin_cos(q);
    child_rotation_sc(t, b, rp, s, c)
}

/// [`child_rotation`] from the joint angle's sine and cosine.
#[inline(always)]
pub(crate) fn child_rotation_sc(t: &Tree, b: usize, rp: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (rp.column(0), rp.column(1), rp.column(2));
    match t.kind[b] {
        1 => Matrix3::from_columns(&[c0.into_owned(), c1 * c + c2 * s, c2 * c - c1 * s]),
        2 => Matrix3::from_columns(&[c0 * c - c2 * s, c1.into_owned(), c0 * s + c2 * c]),
        3 => Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2.into_owned()]),
        _ => rp * joint_rotation(t, b, s, c),
    }
}

/// The joint's rotation parent ← child, `r0 + sin q · k1 + (1 − cos q) · k2`.
#[inline(always)]
pub(crate) fn joint_rotation(t: &Tree, b: usize, s: f64, c: f64) -> Matrix3<f64> {
    t.r0[b] + t.k1[b] * s + t.k2[b] * (1.0 - c)
}

/// World direction of body `b`'s joint axis given the parent's orientation `rp`.
#[inline(always)]
pub(crate) fn joint_axis(t: &Tree, b: usize, rp: &Matrix3<f64>) -> Vector3<f64> {
    match t.kind[b] {
        1 => rp.column(0).into_owned(),
        2 => rp.column(1).into_owned(),
        3 => rp.column(2).into_owned(),
        _ => rp * t.axis_parent[b],
    }
}

/// Body-frame inertia times a body-frame vector.
#[inline(always)]
pub(crate) fn inertia_mul(t: &Tree, b: usize, v: &Vector3<f64>) -> Vector3<f64> {
    if t.diagonal[b] { t.inertia_diag[b].component_mul(v) } else { t.inertia[b] * v }
}
