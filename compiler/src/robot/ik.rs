//! Closed-form inverse kinematics of one 6-DOF leg, with Newton refinement.
//!
//! Target frame: the **ankle frame** = the foot link's frame (origin at the intersection of the
//! ankle pitch and roll axes, axes along the sole: x forward, z up out of the sole). The sole's
//! underside is `sole.ankle_height` below it along the foot's −z ([`super::Model::ankle_pose`]
//! converts a foothold). Poses are world frame, m and rad.
//!
//! # Closed form
//! The hip yaw/roll/pitch axes meet at the hip centre, the ankle pitch/roll axes meet at the
//! ankle, and the leg is straight in the zero pose, so (Kajita et al., *Introduction to Humanoid
//! Robotics*, §2.5, adapted to the yaw–roll–pitch hip order): with `r` = hip centre − ankle in
//! the ankle frame, `D = |r|`, thigh `A`, shank `B`:
//! - knee `q4 = acos((D² − A² − B²) / 2AB)` (≥ 0, bent backwards),
//! - ankle roll `q6 = atan2(r_y, r_z)`,
//! - ankle pitch `q5 = atan2(−A sin q4, A cos q4 + B) − atan2(r_x, √(r_y² + r_z²))`,
//! - hip: `Rz(q1) Rx(q2) Ry(q3) = R_pelvisᵀ R_foot Rx(q6)ᵀ Ry(q4 + q5)ᵀ`, read off as ZXY angles.
//!
//! If the URDF geometry breaks the assumptions (offset axes), or the closed form's residual
//! exceeds 1e-12, Newton iterations on the 6-D pose error with the leg Jacobian refine it.

use super::JOINT_NAMES;
use super::fastmath::atan2;
use super::model::{Model, STRETCHED_KNEE_MARGIN, child_rotation_sc, leg_joints};
use language::ir::Foot;
use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::f64::consts::PI;

/// Why a foot pose cannot be reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkError {
    /// The ankle is `distance` m from the hip centre; the leg reaches `reach` m.
    Unreachable { distance: f64, reach: f64 },
    /// The knee would be straighter than [`STRETCHED_KNEE_MARGIN`]: the leg Jacobian is
    /// (nearly) singular there.
    StretchedKnee { knee: f64 },
    /// A joint would leave its URDF position limits (`value` in rad).
    JointLimit { joint: &'static str, value: f64 },
    /// Newton refinement did not converge (residual in m + rad).
    NotConverged { residual: f64 },
}

impl std::fmt::Display for IkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkError::Unreachable { distance, reach } => {
                write!(f, "the ankle is {distance:.4} m from the hip but the leg reaches only {reach:.4} m")
            }
            IkError::StretchedKnee { knee } => {
                write!(f, "the knee would be stretched ({knee:.4} rad < {STRETCHED_KNEE_MARGIN} rad), a singular pose")
            }
            IkError::JointLimit { joint, value } => {
                write!(f, "joint `{joint}` would be at {value:.4} rad, outside its limits")
            }
            IkError::NotConverged { residual } => write!(f, "leg IK did not converge (residual {residual:.2e})"),
        }
    }
}

impl std::error::Error for IkError {}

/// A rigid frame (world): rotation matrix and origin, as the IK's arithmetic takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

impl Frame {
    pub fn of(iso: &Isometry3<f64>) -> Frame {
        Frame { rot: *iso.rotation.to_rotation_matrix().matrix(), pos: iso.translation.vector }
    }

    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.pos),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rot)),
        )
    }
}

/// Ankle-frame rotation and position of `foot`'s leg for joint angles `q` (hip yaw first).
fn leg_chain(
    model: &Model,
    foot: Foot,
    pelvis: &Isometry3<f64>,
    q: &[f64; 6],
    each: impl FnMut(usize, &Vector3<f64>, &Vector3<f64>),
) -> (Matrix3<f64>, Vector3<f64>) {
    leg_chain_sc(model, foot, &Frame::of(pelvis), &q.map(super::fastmath::sin_cos), each)
}

/// [`leg_chain`] from the joint angles' sines and cosines.
fn leg_chain_sc(
    model: &Model,
    foot: Foot,
    pelvis: &Frame,
    sc: &[(f64, f64); 6],
    mut each: impl FnMut(usize, &Vector3<f64>, &Vector3<f64>),
) -> (Matrix3<f64>, Vector3<f64>) {
    let t = &model.tree;
    let (mut r, mut p) = (pelvis.rot, pelvis.pos);
    for (k, j) in leg_joints(foot).enumerate() {
        let b = j + 1;
        p += r * t.origin_pos[b];
        each(k, &p, &(r * t.axis_parent[b]));
        r = child_rotation_sc(t, b, &r, sc[k].0, sc[k].1);
    }
    (r, p)
}

/// Forward kinematics of one leg: the ankle frame in the world for pelvis pose `pelvis` and the
/// leg's joint angles `q` (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll; rad).
pub fn leg_fk(model: &Model, foot: Foot, pelvis: &Isometry3<f64>, q: &[f64; 6]) -> Isometry3<f64> {
    let (rot, pos) = leg_chain(model, foot, pelvis, q, |_, _, _| {});
    Frame { rot, pos }.isometry()
}

fn wrap(a: f64) -> f64 {
    if a > PI {
        a - 2.0 * PI
    } else if a <= -PI {
        a + 2.0 * PI
    } else {
        a
    }
}

/// `(sin, cos)` of `atan2(y, x)` without trigonometry (also at `y = x = 0`, as `atan2` takes it).
fn unit(y: f64, x: f64) -> (f64, f64) {
    let n = (y * y + x * x).sqrt();
    if n > 0.0 { (y / n, x / n) } else { (y, if x.is_sign_negative() { -1.0 } else { 1.0 }) }
}

fn rx_sc(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn ry_sc(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Joint angles (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll; rad) that put
/// `foot`'s ankle frame at `ankle` (world) with the pelvis at `pelvis` (world). Closed form, then
/// Newton refinement if needed; the result is within the URDF limits and the knee is bent at
/// least [`STRETCHED_KNEE_MARGIN`]. No allocation.
pub fn leg_ik(model: &Model, foot: Foot, pelvis: &Isometry3<f64>, ankle: &Isometry3<f64>) -> Result<[f64; 6], IkError> {
    leg_ik_frames(model, foot, &Frame::of(pelvis), &Frame::of(ankle))
}

/// [`leg_ik`] with the pelvis and ankle frames as rotation matrices (for a caller that has them,
/// or moves the pelvis of both legs once).
pub fn leg_ik_frames(model: &Model, foot: Foot, pelvis: &Frame, ankle: &Frame) -> Result<[f64; 6], IkError> {
    let q = leg_angles(model, foot, pelvis, ankle)?;
    for (k, j) in leg_joints(foot).enumerate() {
        let jm = &model.joints[j];
        if q[k] < jm.lower - 1e-9 || q[k] > jm.upper + 1e-9 {
            return Err(IkError::JointLimit { joint: JOINT_NAMES[j], value: q[k] });
        }
    }
    Ok(q)
}

/// [`leg_ik_frames`] without the joint limits: the angles a pose asks of the leg, for a caller
/// that measures how far they are from the limits.
pub fn leg_angles(model: &Model, foot: Foot, pelvis: &Frame, ankle: &Frame) -> Result<[f64; 6], IkError> {
    let leg = model.leg(foot);
    let (a, b) = (leg.thigh, leg.shank);
    let (rp, rf, pf) = (pelvis.rot, ankle.rot, ankle.pos);
    let hip = pelvis.pos + rp * leg.hip;
    let r = rf.tr_mul(&(hip - pf));
    let d = r.norm();
    if !d.is_finite() {
        return Err(IkError::NotConverged { residual: f64::NAN });
    }
    if d > a + b {
        return Err(IkError::Unreachable { distance: d, reach: a + b });
    }
    let c4 = ((d * d - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
    let q4 = c4.acos();
    let s4 = (1.0 - c4 * c4).max(0.0).sqrt(); // q4 ∈ [0, π]
    // Ankle roll on the branch |q6| ≤ π/2; the hip may then be "below" the ankle in the
    // pitched foot frame (w_z < 0) when knee and ankle pitch are both large.
    let w = (r.y * r.y + r.z * r.z).sqrt();
    let (y6, x6, w_z) = if r.z >= 0.0 { (r.y, r.z, w) } else { (-r.y, -r.z, -w) };
    // q5 = atan2(−A s4, A c4 + B) − atan2(r_x, w_z), as one atan2 of the difference.
    let (ya, xa) = (-a * s4, a * c4 + b);
    let (y5, x5) = (ya * w_z - xa * r.x, xa * w_z + ya * r.x);
    let (s5, c5) = unit(y5, x5);
    let (s45, c45) = (s4 * c5 + c4 * s5, c4 * c5 - s4 * s5);
    let (s6, c6) = unit(y6, x6);
    let h = rp.tr_mul(&rf) * rx_sc(s6, c6).transpose() * ry_sc(s45, c45).transpose();
    let s2 = h[(2, 1)].clamp(-1.0, 1.0);
    let (y1, x1, y3, x3) = (-h[(0, 1)], h[(1, 1)], -h[(2, 0)], h[(2, 2)]);
    let (q1, q2, q3, q5, q6) = (atan2(y1, x1), s2.asin(), atan2(y3, x3), atan2(y5, x5), atan2(y6, x6));
    let mut q = [wrap(q1), wrap(q2), wrap(q3), q4, wrap(q5), wrap(q6)];
    // The residual check runs the chain on the same angles' sines and cosines.
    let sc = [unit(y1, x1), (s2, (1.0 - s2 * s2).max(0.0).sqrt()), unit(y3, x3), (s4, c4), (s5, c5), (s6, c6)];
    if !leg.closed_form_exact || pose_error_sc(model, foot, pelvis, ankle, &sc).norm() > 1e-12 {
        newton(model, foot, &pelvis.isometry(), &ankle.isometry(), &mut q)?;
    }
    if q[3] < STRETCHED_KNEE_MARGIN {
        return Err(IkError::StretchedKnee { knee: q[3] });
    }
    Ok(q)
}

/// The rotation vector (axis · angle, rad) of a rotation matrix; robust near the identity, where
/// an `acos` of the trace loses half the digits or returns NaN.
pub fn rotation_log(m: &Matrix3<f64>) -> Vector3<f64> {
    // v = sin θ · axis, c = cos θ
    let v = 0.5 * Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
    let s = v.norm();
    let c = 0.5 * (m.trace() - 1.0);
    if c > -0.5 {
        // θ < 2π/3: θ / sin θ from atan2 (series near 0, where both vanish)
        if s < 1e-6 {
            return v * (1.0 + s * s / 6.0);
        }
        return v * (atan2(s, c) / s);
    }
    // θ near π: v is tiny and inaccurate; the axis comes from the symmetric part,
    // (R + Rᵀ)/2 = c I + (1 − c) a aᵀ, its sign from v.
    let sym = (m + m.transpose()) * 0.5;
    let aat = (sym - Matrix3::identity() * c) / (1.0 - c);
    let k = (0..3).max_by(|&i, &j| aat[(i, i)].total_cmp(&aat[(j, j)])).unwrap_or(0);
    let mut axis: Vector3<f64> = aat.column(k) / aat[(k, k)].max(1e-300).sqrt();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis.normalize() * atan2(s, c)
}

/// 6-D error (position m; rotation vector rad, world) from the leg's ankle frame to the target,
/// the joint angles given by their sines and cosines.
fn pose_error_sc(model: &Model, foot: Foot, pelvis: &Frame, target: &Frame, sc: &[(f64, f64); 6]) -> Vector6<f64> {
    let (r, p) = leg_chain_sc(model, foot, pelvis, sc, |_, _, _| {});
    let e_p = target.pos - p;
    let e_r = rotation_log(&(target.rot * r.transpose()));
    Vector6::new(e_p.x, e_p.y, e_p.z, e_r.x, e_r.y, e_r.z)
}

fn newton(
    model: &Model,
    foot: Foot,
    pelvis: &Isometry3<f64>,
    target: &Isometry3<f64>,
    q: &mut [f64; 6],
) -> Result<(), IkError> {
    let mut residual = f64::INFINITY;
    for _ in 0..50 {
        let mut origins = [Vector3::zeros(); 6];
        let mut axes = [Vector3::zeros(); 6];
        let (r, p) = leg_chain(model, foot, pelvis, q, |k, o, z| {
            origins[k] = *o;
            axes[k] = *z;
        });
        let e_p = target.translation.vector - p;
        let e_r = rotation_log(&(target.rotation.to_rotation_matrix().matrix() * r.transpose()));
        residual = e_p.norm() + e_r.norm();
        if residual < 1e-13 {
            return Ok(());
        }
        let mut jac = Matrix6::zeros();
        for k in 0..6 {
            let lin = axes[k].cross(&(p - origins[k]));
            jac.fixed_view_mut::<3, 1>(0, k).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, k).copy_from(&axes[k]);
        }
        let e = Vector6::new(e_p.x, e_p.y, e_p.z, e_r.x, e_r.y, e_r.z);
        let Some(dq) = jac.lu().solve(&e) else {
            return Err(IkError::StretchedKnee { knee: q[3] });
        };
        // Damp large steps so the iteration stays on the closed form's branch.
        let step = dq.norm();
        let scale = if step > 0.5 { 0.5 / step } else { 1.0 };
        for k in 0..6 {
            q[k] = wrap(q[k] + scale * dq[k]);
        }
    }
    if residual < 1e-10 { Ok(()) } else { Err(IkError::NotConverged { residual }) }
}

#[cfg(test)]
mod tests {
    #[test]
    fn unit_is_the_sine_and_cosine_of_atan2() {
        for (y, x) in
            [(0.3, -2.0), (-1e-9, 4.0), (5.0, 0.0), (-0.7, -0.7), (0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0)]
        {
            let (s, c) = super::unit(y, x);
            let a = super::atan2(y, x);
            assert!(
                (s - a.sin()).abs() < 1e-15 && (c - a.cos()).abs() < 1e-15,
                "({y}, {x}): angle {a}, got ({s}, {c})"
            );
        }
    }
}
