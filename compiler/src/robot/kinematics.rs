//! Floating-base forward kinematics, velocities and accelerations (paper eqs. 1–13).
//!
//! # Frames and units
//! - World frame: right-handed, z up, fixed (REP 103). Every quantity in [`Data`] is expressed
//!   in the world frame, like the paper's frame 0; unlike the paper, frame 0 is not glued to the
//!   support foot: the pelvis pose is a free 6-DOF base, so the world stays fixed when the
//!   support foot changes.
//! - Body `b`'s frame is its joint's frame (URDF convention); its origin lies on the joint axis.
//! - m, rad, s; linear velocity/acceleration of a body are those of its frame origin (classical
//!   derivatives of the world position, not spatial "twist" quantities).
//!
//! # Correspondence to the paper
//! - (1)–(4) direction-cosine matrices: `data.rot[b]` is `G_{0_b}`; the per-joint factor
//!   `G_{p_b}(q) = r0 + sin q·k1 + (1 − cos q)·k2` is Rodrigues' formula about the URDF axis with
//!   the constant URDF origin rotation `r0` folded in, and `rot[b] = rot[p]·G_{p_b}` is eq. (3).
//! - (5) centroid positions: `data.com[b] = pos[b] + rot[b]·c_b` with `pos[b] = pos[p] +
//!   rot[p]·l_{p_b}` accumulated down the tree; (6) `J_{0_b} = G J_b Gᵀ` is applied implicitly
//!   (the dynamics rotates ω and α into the body frame instead, which is cheaper and equal).
//! - (7)/(8) angular velocity/acceleration: `ω_b = ω_p + z_b q̇_b`, `α_b = α_p + z_b q̈_b +
//!   ω_p × z_b q̇_b` (the last term is the derivative of the rotating axis `z_b = G_{0_b} Z`,
//!   which the paper's sums leave implicit).
//! - (9)–(13) centroid velocity/acceleration: `v_c = v_b + ω_b × r`,
//!   `a_c = a_b + α_b × r + ω_b × (ω_b × r)` with `r = com[b] − pos[b]`, and the origin recursion
//!   `a_b = a_p + α_p × d + ω_p × (ω_p × d)`, `d = pos[b] − pos[p]`; the paper's Coriolis term
//!   `2ω × v` of (13) appears here through the rotating axis term of α and the origin recursion.

use super::model::{GRAVITY, Model, NB, NQ, child_rotation, inertia_mul, joint_axis};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Position: pelvis pose in the world and the joint angles (rad, [`super::JOINT_NAMES`] order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    pub base: Isometry3<f64>,
    pub q: [f64; NQ],
}

/// Velocity: pelvis origin linear velocity (m/s, world), pelvis angular velocity (rad/s, world)
/// and joint rates (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Velocity {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
    pub qd: [f64; NQ],
}

/// Acceleration: second derivative of the pelvis origin's world position (m/s²), derivative of
/// the pelvis angular velocity (rad/s², world) and joint accelerations (rad/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acceleration {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
    pub qdd: [f64; NQ],
}

impl Velocity {
    pub const ZERO: Velocity =
        Velocity { linear: Vector3::new(0.0, 0.0, 0.0), angular: Vector3::new(0.0, 0.0, 0.0), qd: [0.0; NQ] };
}

impl Acceleration {
    pub const ZERO: Acceleration =
        Acceleration { linear: Vector3::new(0.0, 0.0, 0.0), angular: Vector3::new(0.0, 0.0, 0.0), qdd: [0.0; NQ] };
}

/// One sample of the motion: position, velocity, acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub config: Config,
    pub velocity: Velocity,
    pub acceleration: Acceleration,
}

impl State {
    /// At rest in `config`.
    pub fn at_rest(config: Config) -> State {
        State { config, velocity: Velocity::ZERO, acceleration: Acceleration::ZERO }
    }
}

/// A force and a moment, world frame. `torque` is the moment about the point the owner states
/// (for [`super::dynamics::Wrenches::external`]: the world origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// N.
    pub force: Vector3<f64>,
    /// N·m.
    pub torque: Vector3<f64>,
}

impl Wrench {
    pub const ZERO: Wrench = Wrench { force: Vector3::new(0.0, 0.0, 0.0), torque: Vector3::new(0.0, 0.0, 0.0) };

    /// The moment about `point` of a wrench whose `torque` is about `from`.
    pub fn torque_about(&self, from: &Vector3<f64>, point: &Vector3<f64>) -> Vector3<f64> {
        self.torque + (from - point).cross(&self.force)
    }
}

/// Per-contact-foot result of [`super::dynamics::support_wrenches`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactWrench {
    /// Reaction force of the floor on the foot (N, world).
    pub force: Vector3<f64>,
    /// Centre of pressure on the ground plane (m, world).
    pub cop: Vector3<f64>,
    /// Free moment about the vertical through the CoP (N·m).
    pub free_moment: f64,
    /// Share of the total reaction carried by this foot (0..=1).
    pub share: f64,
}

impl ContactWrench {
    pub const ZERO: ContactWrench = ContactWrench {
        force: Vector3::new(0.0, 0.0, 0.0),
        cop: Vector3::new(0.0, 0.0, 0.0),
        free_moment: 0.0,
        share: 0.0,
    };
}

/// Reusable workspace of the algorithms, sized for the model once ([`Data::new`]); all arrays
/// are indexed by body (0 = pelvis) and hold world-frame values of the last call that set them:
/// [`forward_kinematics`] the positions (`rot`, `pos`, `axis`, `com`, `com_total`);
/// [`forward_motion`] those and every motion and Newton–Euler field; `rnea`, `external_wrench`
/// and `zmp` the positions only (they recurse in body coordinates, kept privately).
#[derive(Clone, Debug)]
pub struct Data {
    /// Body orientation `G_{0_b}`.
    pub rot: [Matrix3<f64>; NB],
    /// Body frame origin (m).
    pub pos: [Vector3<f64>; NB],
    /// Joint axis of the body's joint (unit; entry 0 unused).
    pub axis: [Vector3<f64>; NB],
    /// Body centre of mass (m).
    pub com: [Vector3<f64>; NB],
    /// Angular velocity (rad/s) and acceleration (rad/s²).
    pub omega: [Vector3<f64>; NB],
    pub alpha: [Vector3<f64>; NB],
    /// Linear velocity (m/s) and acceleration (m/s²) of the body frame origin. The linear
    /// velocities (`vel`, `com_vel`) are set by [`forward_motion`], not by `rnea`/`zmp`.
    pub vel: [Vector3<f64>; NB],
    pub acc: [Vector3<f64>; NB],
    /// Linear velocity and acceleration of the body CoM.
    pub com_vel: [Vector3<f64>; NB],
    pub com_acc: [Vector3<f64>; NB],
    /// Net non-gravity force on the body, `m (a_c − g)` (N).
    pub f: [Vector3<f64>; NB],
    /// Rate of angular momentum about the body CoM, `J α + ω × J ω` (N·m).
    pub n: [Vector3<f64>; NB],
    /// Force transmitted by the body's joint from the parent (N) and moment about the joint
    /// origin (N·m): eqs. (14)/(15); for body 0, the external wrench on the pelvis.
    pub force: [Vector3<f64>; NB],
    pub moment: [Vector3<f64>; NB],
    /// Whole-body centre of mass (m) of the last kinematics call.
    pub com_total: Vector3<f64>,
    pub(crate) wrenches: super::dynamics::Wrenches,
    pub(crate) support: super::dynamics::SupportDynamics,
    pub(crate) bf: super::body_frame::BodyFrame,
}

impl Data {
    pub fn new(_model: &Model) -> Data {
        let z = [Vector3::zeros(); NB];
        Data {
            rot: [Matrix3::identity(); NB],
            pos: z,
            axis: z,
            com: z,
            omega: z,
            alpha: z,
            vel: z,
            acc: z,
            com_vel: z,
            com_acc: z,
            f: z,
            n: z,
            force: z,
            moment: z,
            com_total: Vector3::zeros(),
            wrenches: super::dynamics::Wrenches::ZERO,
            support: super::dynamics::SupportDynamics::ZERO,
            bf: super::body_frame::BodyFrame::ZERO,
        }
    }
}

#[inline(always)]
fn place_base(data: &mut Data, config: &Config) {
    data.rot[0] = *config.base.rotation.to_rotation_matrix().matrix();
    data.pos[0] = config.base.translation.vector;
}

/// Positions: every body's orientation, origin, joint axis and CoM, and the whole-body CoM
/// (`data.com_total`), all in the world frame. Eqs. (1)–(5).
pub fn forward_kinematics(model: &Model, data: &mut Data, config: &Config) {
    let t = &model.tree;
    place_base(data, config);
    data.com[0] = data.pos[0] + data.rot[0] * t.com[0];
    let mut mc = data.com[0] * t.mass[0];
    for b in 1..NB {
        let p = t.parent[b];
        let rp = data.rot[p];
        data.pos[b] = data.pos[p] + rp * t.origin_pos[b];
        data.axis[b] = rp * t.axis_parent[b];
        data.rot[b] = child_rotation(t, b, &rp, config.q[b - 1]);
        data.com[b] = data.pos[b] + data.rot[b] * t.com[b];
        mc += data.com[b] * t.mass[b];
    }
    data.com_total = mc / model.total_mass;
}

/// Positions, velocities and accelerations of every body (eqs. 1–13), the per-body
/// Newton–Euler terms `f = m (a_c − g)` and `n = J α + ω × J ω`, and the world-frame joint
/// wrenches `force`/`moment` (eqs. 14–17): the whole recursion in the world frame, filling every
/// field of [`Data`]. (`rnea` computes the same wrenches in body coordinates, faster.)
pub fn forward_motion(model: &Model, data: &mut Data, config: &Config, v: &Velocity, a: &Acceleration) {
    forward_pass::<true>(model, data, config, v, a);
    let t = &model.tree;
    for b in 0..NB {
        data.force[b] = data.f[b];
        data.moment[b] = data.n[b] + (data.com[b] - data.pos[b]).cross(&data.f[b]);
    }
    for b in (1..NB).rev() {
        let p = t.parent[b];
        let (fb, mb) = (data.force[b], data.moment[b]);
        data.force[p] += fb;
        data.moment[p] += mb + (data.pos[b] - data.pos[p]).cross(&fb);
    }
}

/// The world-frame forward recursion. `VEL = false` skips the linear velocities (`vel`,
/// `com_vel`), which accelerations do not need.
#[inline(always)]
pub(crate) fn forward_pass<const VEL: bool>(
    model: &Model,
    data: &mut Data,
    config: &Config,
    v: &Velocity,
    a: &Acceleration,
) {
    let t = &model.tree;
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    place_base(data, config);
    data.omega[0] = v.angular;
    data.alpha[0] = a.angular;
    data.vel[0] = v.linear;
    data.acc[0] = a.linear;
    let mut mc = Vector3::zeros();
    for b in 0..NB {
        if b > 0 {
            let p = t.parent[b];
            let rp = data.rot[p];
            let d = rp * t.origin_pos[b];
            let z = joint_axis(t, b, &rp);
            let (wp, ap) = (data.omega[p], data.alpha[p]);
            let (qd, qdd) = (v.qd[b - 1], a.qdd[b - 1]);
            data.pos[b] = data.pos[p] + d;
            data.axis[b] = z;
            data.rot[b] = child_rotation(t, b, &rp, config.q[b - 1]);
            let wpd = wp.cross(&d);
            if VEL {
                data.vel[b] = data.vel[p] + wpd;
            }
            data.acc[b] = data.acc[p] + ap.cross(&d) + wp.cross(&wpd);
            let zqd = z * qd;
            data.omega[b] = wp + zqd;
            data.alpha[b] = ap + z * qdd + wp.cross(&zqd);
        }
        let r_b = data.rot[b];
        let r = r_b * t.com[b];
        let (w, al) = (data.omega[b], data.alpha[b]);
        data.com[b] = data.pos[b] + r;
        let wr = w.cross(&r);
        if VEL {
            data.com_vel[b] = data.vel[b] + wr;
        }
        data.com_acc[b] = data.acc[b] + al.cross(&r) + w.cross(&wr);
        let m = t.mass[b];
        mc += data.com[b] * m;
        data.f[b] = (data.com_acc[b] - g) * m;
        // Euler's equation in the body frame (constant inertia), rotated back to the world.
        let wl = r_b.tr_mul(&w);
        let al_l = r_b.tr_mul(&al);
        let jw = inertia_mul(t, b, &wl);
        data.n[b] = r_b * (inertia_mul(t, b, &al_l) + wl.cross(&jw));
    }
    data.com_total = mc / model.total_mass;
}
