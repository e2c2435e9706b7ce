//! Recursive Newton–Euler inverse dynamics with a floating base (paper eqs. 14–19), centre of
//! mass, momentum, energy, the multibody ZMP and the split of the ground reaction between feet.
//!
//! # Frames, units, conventions
//! World frame, SI units (see [`super::kinematics`]). Gravity is `(0, 0, −9.81)` m/s².
//! A body's joint wrench is the force/moment its parent applies to it through the joint, the
//! moment taken about the joint origin; the joint torque is that moment along the joint axis.
//!
//! # Correspondence to the paper
//! - (14) `F^{p→b} = m_b (a_b − g) + Σ_children F^{b→c}`, the children's forces entering with
//!   the sign of (16) `F^{b→c} = −F^{c→b}`.
//! - (15) the moment balance about the joint origin (rather than the paper's frame-0 origin):
//!   `M^{p→b} = J α + ω × J ω + r_c × m (a_c − g) + Σ_c (M^{b→c} + d_c × F^{b→c})`; (17) is the
//!   same sign rule for moments. [`forward_motion`] evaluates (14)/(15) in the world frame into
//!   `data.force`/`data.moment`; [`rnea`] evaluates the same equations with every vector in its
//!   body's coordinates (`super::body_frame`; cheaper: constant inertias and offsets, plane
//!   rotations between frames) and returns the torques and the external wrench.
//! - (18)/(19) the ground reaction: here the recursion ends at the free-floating pelvis, whose
//!   required external wrench (the pelvis's `force`/`moment`) is exactly the total reaction the
//!   ground must supply ([`Wrenches::external`]). [`support_wrenches`] then moves it to the feet
//!   and recomputes the leg torques, which is the paper's single/double-support formulation.
//!
//! # Double support rule
//! The total reaction is split by linear interpolation of the ZMP along the segment between the
//! two ankles' ground projections: with `s` = the ZMP's position along that segment
//! (0 at the left ankle, 1 at the right, clamped to [0, 1]), the right foot carries the share
//! `s` and the left `1 − s` of the force and of the free moment. Each foot's centre of pressure
//! is its ankle projection shifted by the ZMP's offset from the interpolated point, so the shares
//! sum exactly to the total wrench (force and moment). Each CoP must then lie inside its sole,
//! which the verifier checks.

use super::body_frame;
use super::kinematics::{
    Acceleration, Config, ContactWrench, Data, Velocity, Wrench, forward_kinematics, forward_motion,
};
use super::model::{GRAVITY, Model, NB, NQ, foot_body, leg_joints};
use crate::bundle::Support;
use language::ir::Foot;
use nalgebra::{Vector2, Vector3};

/// Result of [`rnea`]: the free-floating inverse dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrenches {
    /// Joint torques (N·m) if the whole external wrench acted on the pelvis.
    pub tau: [f64; NQ],
    /// The total external (non-gravity) wrench the robot needs for this motion: force (N) and
    /// moment about the world origin (N·m), world frame. In contact, this is the ground reaction.
    pub external: Wrench,
}

impl Wrenches {
    pub const ZERO: Wrenches = Wrenches { tau: [0.0; NQ], external: Wrench::ZERO };
}

/// Result of [`support_wrenches`]: the reaction carried by the feet and the joint torques.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportDynamics {
    /// Joint torques (N·m) with the reaction applied at the support feet.
    pub tau: [f64; NQ],
    /// Reaction on the left/right foot (zero when not in support).
    pub left: ContactWrench,
    pub right: ContactWrench,
    /// Multibody ZMP on the ground plane (m, world x/y).
    pub zmp: Vector2<f64>,
}

impl SupportDynamics {
    pub const ZERO: SupportDynamics = SupportDynamics {
        tau: [0.0; NQ],
        left: ContactWrench::ZERO,
        right: ContactWrench::ZERO,
        zmp: Vector2::new(0.0, 0.0),
    };

    pub fn foot(&self, foot: Foot) -> &ContactWrench {
        match foot {
            Foot::Left => &self.left,
            Foot::Right => &self.right,
        }
    }
}

/// Why the reaction cannot be carried by the feet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactError {
    /// The motion needs a vertical reaction of `fz` N ≤ 0: the feet would have to pull the floor
    /// (or the robot is in flight); the ZMP is undefined.
    NoVerticalLoad { fz: f64 },
}

impl std::fmt::Display for ContactError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ContactError::NoVerticalLoad { fz } => {
                write!(
                    f,
                    "the motion needs a vertical ground reaction of {fz:.3} N (<= 0): the feet would pull on the floor"
                )
            }
        }
    }
}

impl std::error::Error for ContactError {}

/// Whole-body centre of mass (m, world) in `config`.
pub fn center_of_mass(model: &Model, data: &mut Data, config: &Config) -> Vector3<f64> {
    forward_kinematics(model, data, config);
    data.com_total
}

/// Free-floating recursive Newton–Euler: joint torques and the total external wrench for the
/// motion `(config, v, a)`. Sizes: 14 joints, 15 bodies; no allocation.
///
/// The recursion runs in body coordinates (`body_frame`); of [`Data`] it fills the
/// world-frame positions (`rot`, `pos`, `axis`, `com`, `com_total`), which [`support_wrenches`]
/// uses, not the world-frame motion fields (those are [`forward_motion`]'s).
pub fn rnea<'d>(model: &Model, data: &'d mut Data, config: &Config, v: &Velocity, a: &Acceleration) -> &'d Wrenches {
    body_frame::newton_euler(model, data, config, v, a);
    for b in 1..NB {
        data.wrenches.tau[b - 1] = body_frame::joint_torque(data, b);
    }
    let (force, torque) = body_frame::external(data);
    data.wrenches.external = Wrench { force, torque };
    &data.wrenches
}

/// The total external wrench: force (N) and moment about the world origin (N·m). Equal to
/// [`rnea`]'s `external`, without the joint torques; fills the same [`Data`] fields as [`rnea`].
pub fn external_wrench(model: &Model, data: &mut Data, config: &Config, v: &Velocity, a: &Acceleration) -> Wrench {
    body_frame::newton_euler(model, data, config, v, a);
    let (force, torque) = body_frame::external(data);
    Wrench { force, torque }
}

/// The ZMP of a wrench (force, moment about the world origin) on the plane `z = ground_z`: the
/// point where the wrench's horizontal moment vanishes. `None` if the vertical force is not
/// positive (more than 1e-6 of the robot's weight).
pub fn zmp_of_wrench(model: &Model, w: &Wrench, ground_z: f64) -> Option<Vector2<f64>> {
    let (f, n) = (&w.force, &w.torque);
    if f.z.is_nan() || f.z <= 1e-6 * model.total_mass * GRAVITY {
        return None;
    }
    Some(Vector2::new((ground_z * f.x - n.y) / f.z, (n.x + ground_z * f.y) / f.z))
}

/// The full-multibody ZMP of one sample on the plane `z = ground_z` (m, world x/y); `None` when
/// the motion needs no positive vertical reaction (see [`zmp_of_wrench`]).
pub fn zmp(model: &Model, data: &mut Data, state: &super::kinematics::State, ground_z: f64) -> Option<Vector2<f64>> {
    let w = external_wrench(model, data, &state.config, &state.velocity, &state.acceleration);
    zmp_of_wrench(model, &w, ground_z)
}

/// Linear and angular momentum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Momentum {
    /// kg·m/s.
    pub linear: Vector3<f64>,
    /// About the world origin, kg·m²/s.
    pub angular: Vector3<f64>,
    /// About the whole-body CoM, kg·m²/s (the centroidal angular momentum).
    pub angular_about_com: Vector3<f64>,
    /// Whole-body CoM (m).
    pub com: Vector3<f64>,
}

/// Total linear and angular momentum (world frame).
pub fn momentum(model: &Model, data: &mut Data, config: &Config, v: &Velocity) -> Momentum {
    forward_motion(model, data, config, v, &Acceleration::ZERO);
    let t = &model.tree;
    let (mut h, mut l) = (Vector3::zeros(), Vector3::zeros());
    for b in 0..NB {
        let p = data.com_vel[b] * t.mass[b];
        let jw = data.rot[b] * (t.inertia[b] * data.rot[b].tr_mul(&data.omega[b]));
        h += p;
        l += data.com[b].cross(&p) + jw;
    }
    let c = data.com_total;
    Momentum { linear: h, angular: l, angular_about_com: l - c.cross(&h), com: c }
}

/// Rates of the total momentum: (ḣ, L̇ about the world origin). By Newton–Euler they equal the
/// external wrench plus gravity: `ḣ = F + M g`, `L̇ = N + c × M g`.
pub fn momentum_rate(model: &Model, data: &mut Data, config: &Config, v: &Velocity, a: &Acceleration) -> Wrench {
    let w = external_wrench(model, data, config, v, a);
    let mg = model.gravity * model.total_mass;
    Wrench { force: w.force + mg, torque: w.torque + data.com_total.cross(&mg) }
}

/// Kinetic energy (J).
pub fn kinetic_energy(model: &Model, data: &mut Data, config: &Config, v: &Velocity) -> f64 {
    forward_motion(model, data, config, v, &Acceleration::ZERO);
    let t = &model.tree;
    (0..NB)
        .map(|b| {
            let wl = data.rot[b].tr_mul(&data.omega[b]);
            0.5 * t.mass[b] * data.com_vel[b].norm_squared() + 0.5 * wl.dot(&(t.inertia[b] * wl))
        })
        .sum()
}

/// Gravitational potential energy (J), zero at world z = 0.
pub fn potential_energy(model: &Model, data: &mut Data, config: &Config) -> f64 {
    forward_kinematics(model, data, config);
    model.total_mass * GRAVITY * data.com_total.z
}

/// Puts the reaction of the last [`rnea`] call on the support feet and recomputes the joint
/// torques. Single support: the whole reaction on the support foot, CoP = ZMP. Double support:
/// the split of the module docs. All CoPs lie on the plane `z = ground_z`.
pub fn support_wrenches<'d>(
    model: &Model,
    data: &'d mut Data,
    support: Support,
    ground_z: f64,
) -> Result<&'d SupportDynamics, ContactError> {
    let w = data.wrenches.external;
    let Some(p) = zmp_of_wrench(model, &w, ground_z) else {
        return Err(ContactError::NoVerticalLoad { fz: w.force.z });
    };
    let p3 = Vector3::new(p.x, p.y, ground_z);
    // Moment about the ZMP: vertical only (up to rounding), shared like the force.
    let n_p = w.torque - p3.cross(&w.force);
    let al = data.pos[foot_body(Foot::Left)].xy();
    let ar = data.pos[foot_body(Foot::Right)].xy();
    let s_right = match support {
        Support::Left => 0.0,
        Support::Right => 1.0,
        Support::Double => {
            let d = ar - al;
            let len2 = d.norm_squared();
            if len2 > 1e-12 { ((p - al).dot(&d) / len2).clamp(0.0, 1.0) } else { 0.5 }
        }
    };
    let mid = al * (1.0 - s_right) + ar * s_right;
    let shift = p - mid;
    let mut out = SupportDynamics { tau: data.wrenches.tau, zmp: p, ..SupportDynamics::ZERO };
    for (foot, share, a) in [(Foot::Left, 1.0 - s_right, al), (Foot::Right, s_right, ar)] {
        let q = a + shift;
        let cop = Vector3::new(q.x, q.y, ground_z);
        let force = w.force * share;
        let moment = n_p * share;
        let cw = ContactWrench { force, cop, free_moment: moment.z, share };
        if share > 0.0 {
            for j in leg_joints(foot) {
                let b = j + 1;
                // Remove the reaction from the subtree of joint j: τ_j −= z_j · (M + (cop − o_j) × F).
                out.tau[j] -= data.axis[b].dot(&(moment + (cop - data.pos[b]).cross(&force)));
            }
        }
        match foot {
            Foot::Left => out.left = cw,
            Foot::Right => out.right = cw,
        }
    }
    data.support = out;
    Ok(&data.support)
}
