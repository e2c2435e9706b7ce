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

/// `Eᵀ v`: parent coordinates → body `b` coordinates (`E` = joint rotation parent ← child).
#[inline(always)]
fn to_child(t: &Tree, e: &Matrix3<f64>, b: usize, s: f64, c: f64, v: V3) -> V3 {
    match t.kind[b] {
        1 => [v[0], c * v[1] + s * v[2], c * v[2] - s * v[1]],
        2 => [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]],
        3 => [c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]],
        _ => mat_tr_mul(e, v),
    }
}

/// `E v`: body `b` coordinates → parent coordinates.
#[inline(always)]
fn to_parent(t: &Tree, e: &Matrix3<f64>, b: usize, s: f64, c: f64, v: V3) -> V3 {
    match t.kind[b] {
        1 => [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]],
        2 => [c * v[0] + s * v[2], v[1], c * v[2] - s * v[0]],
        3 => [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]],
        _ => mat_mul(e, v),
    }
}

/// `v · axis` (body coordinates).
#[inline(always)]
fn along_axis(t: &Tree, b: usize, v: V3) -> f64 {
    match t.kind[b] {
        1 => v[0],
        2 => v[1],
        3 => v[2],
        _ => {
            let a = &t.axis_local[b];
            a.x * v[0] + a.y * v[1] + a.z * v[2]
        }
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
}

impl BodyFrame {
    pub const ZERO: BodyFrame = BodyFrame {
        sc: [(0.0, 1.0); NB],
        e: [Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0); NB],
        force: [[0.0; 3]; NB],
        moment: [[0.0; 3]; NB],
    };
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
    // Body-frame velocity and acceleration per body: ω, α, origin acceleration minus gravity.
    let mut w = [[0.0; 3]; NB];
    let mut al = [[0.0; 3]; NB];
    let mut acc = [[0.0; 3]; NB];
    w[0] = mat_tr_mul(&r0, arr(&v.angular));
    al[0] = mat_tr_mul(&r0, arr(&a.angular));
    acc[0] = mat_tr_mul(&r0, add(arr(&a.linear), [0.0, 0.0, GRAVITY]));
    let mut mc = Vector3::zeros();
    for b in 0..NB {
        if b > 0 {
            let p = t.parent[b];
            let (s, c) = sin_cos(config.q[b - 1]);
            data.bf.sc[b] = (s, c);
            let rp = data.rot[p];
            data.pos[b] = data.pos[p] + rp * t.origin_pos[b];
            data.axis[b] = joint_axis(t, b, &rp);
            if t.kind[b] == 0 {
                data.bf.e[b] = joint_rotation(t, b, s, c);
            }
            data.rot[b] = child_rotation_sc(t, b, &rp, s, c);
            let e = &data.bf.e[b];
            let d = arr(&t.origin_pos[b]);
            let (wp, ap) = (w[p], al[p]);
            let acc_p = add(add(acc[p], cross(ap, d)), cross(wp, cross(wp, d)));
            let wpc = to_child(t, e, b, s, c, wp);
            let apc = to_child(t, e, b, s, c, ap);
            acc[b] = to_child(t, e, b, s, c, acc_p);
            let z = arr(&t.axis_local[b]);
            let (qd, qdd) = (v.qd[b - 1], a.qdd[b - 1]);
            let zqd = scale(z, qd);
            w[b] = add(wpc, zqd);
            al[b] = add(add(apc, scale(z, qdd)), cross(wpc, zqd));
        }
        let com = data.pos[b] + data.rot[b] * t.com[b];
        data.com[b] = com;
        mc += com * t.mass[b];
        let cb = arr(&t.com[b]);
        let (wb, ab) = (w[b], al[b]);
        let a_c = add(add(acc[b], cross(ab, cb)), cross(wb, cross(wb, cb)));
        let f = scale(a_c, t.mass[b]);
        let n = add(inertia(t, b, ab), cross(wb, inertia(t, b, wb)));
        data.bf.force[b] = f;
        data.bf.moment[b] = add(n, cross(cb, f));
    }
    data.com_total = mc / model.total_mass;
    for b in (1..NB).rev() {
        let p = t.parent[b];
        let (s, c) = data.bf.sc[b];
        let e = &data.bf.e[b];
        let fp = to_parent(t, e, b, s, c, data.bf.force[b]);
        let mp = to_parent(t, e, b, s, c, data.bf.moment[b]);
        let d = arr(&t.origin_pos[b]);
        data.bf.force[p] = add(data.bf.force[p], fp);
        data.bf.moment[p] = add(add(data.bf.moment[p], mp), cross(d, fp));
    }
}

/// Joint torque of body `b`'s joint after [`newton_euler`].
#[inline(always)]
pub(crate) fn joint_torque(t: &Tree, data: &Data, b: usize) -> f64 {
    along_axis(t, b, data.bf.moment[b])
}

/// The external wrench after [`newton_euler`]: world force (N), moment about the world origin.
#[inline(always)]
pub(crate) fn external(data: &Data) -> (Vector3<f64>, Vector3<f64>) {
    let r0 = &data.rot[0];
    let f = r0 * vec(data.bf.force[0]);
    let m = r0 * vec(data.bf.moment[0]) + data.pos[0].cross(&f);
    (f, m)
}
