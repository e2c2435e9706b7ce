//! The Newton–Euler recursion in body (link) coordinates, the hot path of [`super::rnea`] and
//! [`super::external_wrench`].
//!
//! Every vector of the world-frame recursion in [`super::kinematics`] is expressed here in its
//! body's own frame instead: the same physics, but the constant data (CoM offset, inertia, joint
//! origin, joint axis) needs no rotation, Euler's equation needs no frame change, and a joint
//! moves vectors between frames by its own rotation only, which for the usual axis-aligned joints
//! (origin rotation identity, axis ±x/y/z of the URDF) is a plane rotation: 4 multiplies instead
//! of 9. Gravity enters as a base acceleration `−g`, so `f = m a_c` directly. Per-body results
//! stay in private [`Data`] fields; the world-frame positions (`rot`, `pos`, `axis`, `com`,
//! `com_total`) are filled in the same pass with one sin/cos per joint.

use super::fastmath::sin_cos;
use super::kinematics::{Acceleration, Config, Data, Velocity};
use super::model::{GRAVITY, Model, NB, Tree, child_rotation_sc, joint_axis, joint_rotation};
use nalgebra::{Matrix3, Vector3};

pub(crate) type V3 = [f64; 3];

#[inline(always)]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn arr(v: &Vector3<f64>) -> V3 {
    [v.x, v.y, v.z]
}

#[inline(always)]
fn vec(a: V3) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

#[inline(always)]
fn mat_mul(m: &Matrix3<f64>, v: V3) -> V3 {
    arr(&(m * vec(v)))
}

#[inline(always)]
fn mat_tr_mul(m: &Matrix3<f64>, v: V3) -> V3 {
    arr(&m.tr_mul(&vec(v)))
}

/// `Eᵀ v`: parent coordinates → body coordinates (`E` = joint rotation parent ← child). `K` is
/// the joint kind ([`Tree::kind`]): 1/2/3 a plane rotation about x/y/z, 0 the general matrix.
#[inline(always)]
fn to_child<const K: u8>(e: &Matrix3<f64>, s: f64, c: f64, v: V3) -> V3 {
    match K {
        1 => [v[0], c * v[1] + s * v[2], c * v[2] - s * v[1]],
        2 => [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]],
        3 => [c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]],
        _ => mat_tr_mul(e, v),
    }
}

/// `E v`: body coordinates → parent coordinates.
#[inline(always)]
fn to_parent<const K: u8>(e: &Matrix3<f64>, s: f64, c: f64, v: V3) -> V3 {
    match K {
        1 => [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]],
        2 => [c * v[0] + s * v[2], v[1], c * v[2] - s * v[0]],
        3 => [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]],
        _ => mat_mul(e, v),
    }
}

/// `(axis · k, a × axis · k)` in body coordinates.
#[inline(always)]
fn axis_terms<const K: u8>(axis: &Vector3<f64>, a: V3, k: f64) -> (V3, V3) {
    match K {
        1 => ([k, 0.0, 0.0], [0.0, a[2] * k, -a[1] * k]),
        2 => ([0.0, k, 0.0], [-a[2] * k, 0.0, a[0] * k]),
        3 => ([0.0, 0.0, k], [a[1] * k, -a[0] * k, 0.0]),
        _ => {
            let z = scale(arr(axis), k);
            (z, cross(a, z))
        }
    }
}

/// `v · axis` (body coordinates).
#[inline(always)]
fn along_axis<const K: u8>(axis: &Vector3<f64>, v: V3) -> f64 {
    match K {
        1 => v[0],
        2 => v[1],
        3 => v[2],
        _ => axis.x * v[0] + axis.y * v[1] + axis.z * v[2],
    }
}

/// Body-frame inertia times a body-frame vector.
#[inline(always)]
fn inertia(t: &Tree, b: usize, v: V3) -> V3 {
    if t.diagonal[b] {
        let d = &t.inertia_diag[b];
        [d.x * v[0], d.y * v[1], d.z * v[2]]
    } else {
        mat_mul(&t.inertia[b], v)
    }
}

/// Per-call scratch of the body-frame recursion (private part of [`Data`]).
#[derive(Clone, Debug)]
pub(crate) struct BodyFrame {
    /// sin, cos of each body's joint angle (entry 0 unused).
    pub sc: [(f64, f64); NB],
    /// Joint rotation parent ← child for general (not axis-aligned) joints.
    pub e: [Matrix3<f64>; NB],
    /// Joint force (N) and moment about the joint origin (N·m) in body coordinates.
    pub force: [V3; NB],
    pub moment: [V3; NB],
    /// Joint torque of each body's joint (N·m; entry 0 unused).
    pub tau: [f64; NB],
}

impl BodyFrame {
    pub const ZERO: BodyFrame = BodyFrame {
        sc: [(0.0, 1.0); NB],
        e: [Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0); NB],
        force: [[0.0; 3]; NB],
        moment: [[0.0; 3]; NB],
        tau: [0.0; NB],
    };
}

/// Body-frame velocity and acceleration of every body: ω, α, origin acceleration − g.
struct Motion {
    w: [V3; NB],
    al: [V3; NB],
    acc: [V3; NB],
}

/// Forward pass (world positions + body-frame Newton–Euler terms) and backward accumulation of
/// the joint wrenches in body coordinates. `data.bf.force/moment[b]` is then the wrench the
/// parent applies to body `b` (moment about `b`'s origin); for body 0 the total external wrench
/// in pelvis coordinates, moment about the pelvis origin.
#[inline(always)]
pub(crate) fn newton_euler(model: &Model, data: &mut Data, config: &Config, v: &Velocity, a: &Acceleration) {
    let t = &model.tree;
    let r0 = *config.base.rotation.to_rotation_matrix().matrix();
    data.rot[0] = r0;
    data.pos[0] = config.base.translation.vector;
    let mut m = Motion { w: [[0.0; 3]; NB], al: [[0.0; 3]; NB], acc: [[0.0; 3]; NB] };
    m.w[0] = mat_tr_mul(&r0, arr(&v.angular));
    m.al[0] = mat_tr_mul(&r0, arr(&a.angular));
    m.acc[0] = mat_tr_mul(&r0, add(arr(&a.linear), [0.0, 0.0, GRAVITY]));
    let mut mc = body_terms(t, data, &m, 0);
    for b in 1..NB {
        let (q, qd, qdd) = (config.q[b - 1], v.qd[b - 1], a.qdd[b - 1]);
        match t.kind[b] {
            1 => forward_joint::<1>(t, data, &mut m, b, q, qd, qdd),
            2 => forward_joint::<2>(t, data, &mut m, b, q, qd, qdd),
            3 => forward_joint::<3>(t, data, &mut m, b, q, qd, qdd),
            _ => forward_joint::<0>(t, data, &mut m, b, q, qd, qdd),
        }
        mc += body_terms(t, data, &m, b);
    }
    data.com_total = mc / model.total_mass;
    for b in (1..NB).rev() {
        match t.kind[b] {
            1 => backward_joint::<1>(t, data, b),
            2 => backward_joint::<2>(t, data, b),
            3 => backward_joint::<3>(t, data, b),
            _ => backward_joint::<0>(t, data, b),
        }
    }
}

/// Body `b`'s world pose and its body-frame motion from its parent's.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn forward_joint<const K: u8>(t: &Tree, data: &mut Data, m: &mut Motion, b: usize, q: f64, qd: f64, qdd: f64) {
    let p = t.parent[b];
    let (s, c) = sin_cos(q);
    data.bf.sc[b] = (s, c);
    let rp = data.rot[p];
    data.pos[b] = data.pos[p] + rp * t.origin_pos[b];
    data.axis[b] = joint_axis(t, b, &rp);
    if K == 0 {
        data.bf.e[b] = joint_rotation(t, b, s, c);
    }
    data.rot[b] = child_rotation_sc(t, b, &rp, s, c);
    let e = &data.bf.e[b];
    let d = arr(&t.origin_pos[b]);
    let (wp, ap) = (m.w[p], m.al[p]);
    // Joints at their parent's origin (hip pitch, ankle roll) skip the transport terms.
    let acc_p = if t.origin_zero[b] { m.acc[p] } else { add(add(m.acc[p], cross(ap, d)), cross(wp, cross(wp, d))) };
    let wpc = to_child::<K>(e, s, c, wp);
    let apc = to_child::<K>(e, s, c, ap);
    m.acc[b] = to_child::<K>(e, s, c, acc_p);
    let (zqd, wz) = axis_terms::<K>(&t.axis_local[b], wpc, qd);
    let (zqdd, _) = axis_terms::<K>(&t.axis_local[b], wpc, qdd);
    m.w[b] = add(wpc, zqd);
    m.al[b] = add(add(apc, zqdd), wz);
}

/// Body `b`'s world CoM (returned times its mass) and its Newton–Euler wrench about its origin.
#[inline(always)]
fn body_terms(t: &Tree, data: &mut Data, m: &Motion, b: usize) -> Vector3<f64> {
    let com = data.pos[b] + data.rot[b] * t.com[b];
    data.com[b] = com;
    let cb = arr(&t.com[b]);
    let (wb, ab) = (m.w[b], m.al[b]);
    let a_c = add(add(m.acc[b], cross(ab, cb)), cross(wb, cross(wb, cb)));
    let f = scale(a_c, t.mass[b]);
    let n = add(inertia(t, b, ab), cross(wb, inertia(t, b, wb)));
    data.bf.force[b] = f;
    data.bf.moment[b] = add(n, cross(cb, f));
    com * t.mass[b]
}

/// Adds body `b`'s joint wrench to its parent's and stores the joint torque.
#[inline(always)]
fn backward_joint<const K: u8>(t: &Tree, data: &mut Data, b: usize) {
    let p = t.parent[b];
    let (s, c) = data.bf.sc[b];
    let e = &data.bf.e[b];
    let (fb, mb) = (data.bf.force[b], data.bf.moment[b]);
    data.bf.tau[b] = along_axis::<K>(&t.axis_local[b], mb);
    let fp = to_parent::<K>(e, s, c, fb);
    let mp = to_parent::<K>(e, s, c, mb);
    let d = arr(&t.origin_pos[b]);
    data.bf.force[p] = add(data.bf.force[p], fp);
    let mp = if t.origin_zero[b] { mp } else { add(mp, cross(d, fp)) };
    data.bf.moment[p] = add(data.bf.moment[p], mp);
}

/// Joint torque of body `b`'s joint after [`newton_euler`].
#[inline(always)]
pub(crate) fn joint_torque(data: &Data, b: usize) -> f64 {
    data.bf.tau[b]
}

/// The external wrench after [`newton_euler`]: world force (N), moment about the world origin.
#[inline(always)]
pub(crate) fn external(data: &Data) -> (Vector3<f64>, Vector3<f64>) {
    let r0 = &data.rot[0];
    let f = r0 * vec(data.bf.force[0]);
    let m = r0 * vec(data.bf.moment[0]) + data.pos[0].cross(&f);
    (f, m)
}

#[cfg(test)]
mod tests {
    use super::super::kinematics::{Acceleration, Config, Data, Velocity, forward_motion};
    use super::super::model::{Model, NB, NQ};
    use super::super::rnea;
    use nalgebra::{Isometry3, Vector3};

    /// THBIP-II, and a variant whose right arm has a tilted joint origin, a skew axis (the general
    /// joint path) and a non-diagonal inertia.
    fn models() -> [Model; 2] {
        let urdf = language::stdlib::file("robots/thbip2/thbip2.urdf").expect("stdlib URDF");
        let toml = language::stdlib::file("robots/thbip2/thbip2.toml").expect("stdlib TOML");
        let skew = urdf
            .replace(
                "<origin xyz=\"0 -0.095 0.125\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 1 0\"/>",
                "<origin xyz=\"0.01 -0.095 0.125\" rpy=\"0.3 -0.2 0.4\"/>\n    <axis xyz=\"0 0.6 0.8\"/>",
            )
            .replace(
                "ixx=\"4.627865e-03\" ixy=\"0\" ixz=\"0\" iyy=\"4.534806e-03\" iyz=\"0\"",
                "ixx=\"4.627865e-03\" ixy=\"1e-4\" ixz=\"-2e-4\" iyy=\"4.534806e-03\" iyz=\"3e-4\"",
            );
        assert_ne!(skew, urdf, "the variant differs");
        let general = Model::from_strs(&skew, toml).expect("variant loads");
        assert!(general.tree.kind[NQ] == 0 && !general.tree.diagonal.iter().all(|d| *d));
        [Model::thbip2().expect("THBIP-II"), general]
    }

    #[test]
    fn body_frame_recursion_equals_the_world_frame_one() {
        for m in models() {
            let (mut d, mut w) = (Data::new(&m), Data::new(&m));
            for k in 0..20 {
                let x = k as f64;
                let mut cfg = m.standing_config();
                cfg = Config {
                    base: Isometry3::new(
                        Vector3::new(0.1 * x.sin(), -0.2, 0.45),
                        Vector3::new(0.3 * (1.3 * x).cos(), 0.2 * x.sin(), 1.7 * x),
                    ),
                    q: std::array::from_fn(|i| cfg.q[i] + 0.4 * (x + 1.7 * i as f64).sin()),
                };
                let v = Velocity {
                    linear: Vector3::new(0.3, -0.1 * x, 0.2),
                    angular: Vector3::new(0.5 * x.cos(), -0.4, 0.9),
                    qd: std::array::from_fn(|i| 2.0 * (0.7 * x + i as f64).cos()),
                };
                let a = Acceleration {
                    linear: Vector3::new(-1.0, 0.5 * x.sin(), 2.0),
                    angular: Vector3::new(1.5, -0.7 * x.cos(), 0.3),
                    qdd: std::array::from_fn(|i| 9.0 * (1.1 * x - i as f64).sin()),
                };
                let r = *rnea(&m, &mut d, &cfg, &v, &a);
                forward_motion(&m, &mut w, &cfg, &v, &a);
                for b in 1..NB {
                    let tau = w.axis[b].dot(&w.moment[b]);
                    assert!((r.tau[b - 1] - tau).abs() < 1e-12 * (1.0 + tau.abs()), "joint {}", b - 1);
                    assert!((d.pos[b] - w.pos[b]).norm() < 1e-15 && (d.axis[b] - w.axis[b]).norm() < 1e-15);
                    assert!((d.com[b] - w.com[b]).norm() < 1e-15);
                }
                let torque = w.moment[0] + w.pos[0].cross(&w.force[0]);
                assert!((r.external.force - w.force[0]).norm() < 1e-11 * (1.0 + w.force[0].norm()));
                assert!((r.external.torque - torque).norm() < 1e-11 * (1.0 + torque.norm()));
                assert!((d.com_total - w.com_total).norm() < 1e-15);
            }
        }
    }
}
