//! ZMP preview control on the cart-table model (Kajita et al., ICRA 2003, with Katayama's
//! integral action).
//!
//! Cart-table model per horizontal axis: state `x = [c, ċ, c̈]` (CoM position, velocity,
//! acceleration, m, m/s, m/s²), input the jerk `u`, output the ZMP `p = c - (z_c / g) c̈`.
//! The controller minimises `Σ Q (p - p_ref)² + R Δu²` over the augmented system
//! `[Σe, Δx]`; the optimal law is
//!
//! `u_k = -G_i Σ_{i≤k} (p_i - p_ref,i) - G_x x_k - Σ_{j=1..N} G_d(j) p_ref,k+j`.
//!
//! The preview sum is evaluated by a sliding-window backward recursion (the gains are the impulse
//! response of a 4-state system), so one pass costs O(samples), not O(samples × N).

use nalgebra::{Matrix3, Matrix4, RowVector3, RowVector4, Vector3, Vector4};

pub const GRAVITY: f64 = 9.80665;

/// Gains of one preview controller (period `dt`, CoM height `z_c`, `n` preview samples).
#[derive(Clone, Debug)]
pub struct PreviewGains {
    pub dt: f64,
    pub z_c: f64,
    pub n: usize,
    a: Matrix3<f64>,
    b: Vector3<f64>,
    c: RowVector3<f64>,
    gi: f64,
    gx: RowVector3<f64>,
    /// `K B̃ᵀ`: maps a preview state `S` to a feed-forward term.
    kb: RowVector4<f64>,
    /// `X_0 = -P Ĩ`.
    x0: Vector4<f64>,
    /// `A_cᵀ`.
    act: Matrix4<f64>,
    /// `(A_cᵀ)^(N-1) X_0`: the term that leaves the sliding window.
    tail: Vector4<f64>,
}

impl PreviewGains {
    /// Solves the discrete Riccati equation by iteration (converges in a few hundred steps; done
    /// once per gait). `q`, `r`: weights of the ZMP error and the jerk increment.
    pub fn new(dt: f64, z_c: f64, preview_time: f64, q: f64, r: f64) -> PreviewGains {
        let a = Matrix3::new(1.0, dt, dt * dt / 2.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let b = Vector3::new(dt * dt * dt / 6.0, dt * dt / 2.0, dt);
        let c = RowVector3::new(1.0, 0.0, -z_c / GRAVITY);
        // Augmented system [Σe; Δx].
        let ca = c * a;
        let cb = (c * b)[0];
        let mut at = Matrix4::zeros();
        at[(0, 0)] = 1.0;
        for j in 0..3 {
            at[(0, j + 1)] = ca[j];
            for i in 0..3 {
                at[(i + 1, j + 1)] = a[(i, j)];
            }
        }
        let bt = Vector4::new(cb, b[0], b[1], b[2]);
        let qt = Matrix4::from_diagonal(&Vector4::new(q, 0.0, 0.0, 0.0));
        let mut p = qt;
        for _ in 0..20_000 {
            let k = 1.0 / (r + (bt.transpose() * p * bt)[0]);
            let next = at.transpose() * p * at - at.transpose() * p * bt * k * bt.transpose() * p * at + qt;
            let diff = (next - p).abs().max();
            p = next;
            if diff < 1e-13 * p.abs().max().max(1.0) {
                break;
            }
        }
        let k = 1.0 / (r + (bt.transpose() * p * bt)[0]);
        let it = Vector4::new(1.0, 0.0, 0.0, 0.0);
        let gi = k * (bt.transpose() * p * it)[0];
        let mut ft = nalgebra::Matrix4x3::zeros();
        for j in 0..3 {
            ft[(0, j)] = ca[j];
            for i in 0..3 {
                ft[(i + 1, j)] = a[(i, j)];
            }
        }
        let gx4 = k * bt.transpose() * p * ft;
        let gx = RowVector3::new(gx4[0], gx4[1], gx4[2]);
        let ac = at - bt * k * bt.transpose() * p * at;
        let act = ac.transpose();
        let x0 = -p * it;
        let n = ((preview_time / dt).round() as usize).max(1);
        let mut tail = x0;
        for _ in 0..n - 1 {
            tail = act * tail;
        }
        PreviewGains { dt, z_c, n, a, b, c, gi, gx, kb: k * bt.transpose(), x0, act, tail }
    }

    /// The preview gains used for THBIP-II: `Q = 1`, `R = 1e-6`, as in Kajita's paper.
    pub fn standard(dt: f64, z_c: f64, preview_time: f64) -> PreviewGains {
        PreviewGains::new(dt, z_c, preview_time, 1.0, 1e-6)
    }

    /// Preview gain `G_d(j)`, `j ≥ 1` (for inspection and tests).
    pub fn gd(&self, j: usize) -> f64 {
        let mut x = self.x0;
        for _ in 1..j {
            x = self.act * x;
        }
        (self.kb * x)[0]
    }

    pub fn integral_gain(&self) -> f64 {
        self.gi
    }
}

/// Result of one preview pass along one axis: CoM position, velocity, acceleration and the
/// cart-table ZMP per sample.
#[derive(Clone, Debug, Default)]
pub struct AxisTrajectory {
    pub pos: Vec<f64>,
    pub vel: Vec<f64>,
    pub acc: Vec<f64>,
    pub zmp: Vec<f64>,
}

/// Runs the preview controller along `reference` (one value per sample). The reference is held at
/// its last value beyond the end. The initial state is at rest at `x0` (position), i.e. the CoM
/// starts still. `out` is overwritten (reuses its allocations).
pub fn track(g: &PreviewGains, reference: &[f64], x0: f64, out: &mut AxisTrajectory) {
    let m = reference.len();
    out.pos.clear();
    out.vel.clear();
    out.acc.clear();
    out.zmp.clear();
    if m == 0 {
        return;
    }
    // Work relative to the first reference value: the truncated preview gains balance the state
    // feedback only to ~1e-3 (Σ G_d ≈ −G_x[0]), which at a position of metres would start a still
    // robot drifting; relative to its start a constant reference gives exactly zero jerk.
    let origin = reference[0];
    let last = reference[m - 1] - origin;
    let at = |k: usize| if k < m { reference[k] - origin } else { last };
    // Feed-forward terms, computed backwards with the sliding window (marching forwards would
    // need (A_cᵀ)⁻¹, which is unstable).
    let mut ff = vec![0.0; m];
    // S_k = X_0 p_{k+1} + A_cᵀ (S_{k+1} - tail p_{k+1+N}); start from the far end exactly.
    let mut sk = Vector4::zeros();
    let k_end = m - 1;
    for j in (1..=g.n).rev() {
        sk = g.x0 * at(k_end + j) + g.act * sk;
    }
    ff[k_end] = (g.kb * sk)[0];
    for k in (0..k_end).rev() {
        sk = g.x0 * at(k + 1) + g.act * (sk - g.tail * at(k + 1 + g.n));
        ff[k] = (g.kb * sk)[0];
    }
    let mut x = Vector3::new(x0 - origin, 0.0, 0.0);
    let mut err_sum = 0.0;
    for (k, ffk) in ff.iter().enumerate() {
        let p = (g.c * x)[0];
        out.pos.push(x[0] + origin);
        out.vel.push(x[1]);
        out.acc.push(x[2]);
        out.zmp.push(p + origin);
        err_sum += p - (reference[k] - origin);
        let u = -g.gi * err_sum - (g.gx * x)[0] - ffk;
        x = g.a * x + g.b * u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walking-like ZMP reference: 1 s rest, five stances alternating ±5 cm every second with
    /// 0.2 s minimum-jerk transfers (as in double support), then back to the middle and rest.
    fn stepping_reference(dt: f64) -> Vec<f64> {
        let targets = [0.0, 0.05, -0.05, 0.05, -0.05, 0.05, 0.0];
        let n = (8.0 / dt) as usize;
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let i = ((t - 1.0).floor().max(-1.0) + 1.0) as usize;
                if i == 0 || i >= targets.len() {
                    return 0.0;
                }
                let phase = t - 1.0 - (i - 1) as f64;
                let q = crate::gait::spline::Quintic::rest_to_rest(0.0, targets[i - 1], 0.2, targets[i]);
                q.eval(phase).p
            })
            .collect()
    }

    #[test]
    fn tracks_a_stepping_reference_on_its_own_model() {
        let dt = 0.005;
        let g = PreviewGains::standard(dt, 0.30, 1.6);
        let r = stepping_reference(dt);
        let mut out = AxisTrajectory::default();
        track(&g, &r, 0.0, &mut out);
        let max_err = out.zmp.iter().zip(&r).map(|(p, r)| (p - r).abs()).fold(0.0, f64::max);
        assert!(max_err < 1.2e-3, "max ZMP tracking error {max_err}");
        // Starts and ends at rest.
        assert_eq!(out.vel[0], 0.0);
        assert!(out.vel.last().unwrap().abs() < 1e-3 && out.pos.last().unwrap().abs() < 1e-3);
    }

    #[test]
    fn sliding_window_equals_the_direct_preview_sum() {
        let dt = 0.005;
        let g = PreviewGains::standard(dt, 0.30, 1.6);
        let r = stepping_reference(dt);
        let gd: Vec<f64> = (1..=g.n).map(|j| g.gd(j)).collect();
        // Run a direct O(N) implementation and compare outputs.
        let mut x = Vector3::new(0.0, 0.0, 0.0);
        let mut e = 0.0;
        let mut out = AxisTrajectory::default();
        track(&g, &r, 0.0, &mut out);
        for k in 0..r.len() {
            let p = (g.c * x)[0];
            assert!((p - out.zmp[k]).abs() < 1e-9, "sample {k}");
            e += p - r[k];
            let pre: f64 = gd.iter().enumerate().map(|(j, gdj)| gdj * r.get(k + j + 1).copied().unwrap_or(0.0)).sum();
            let u = -g.gi * e - (g.gx * x)[0] - pre;
            x = g.a * x + g.b * u;
        }
    }

    #[test]
    fn static_gains_balance() {
        // At rest on a constant reference the state is a fixed point: the feed-forward of a
        // constant equals the state feedback at that position (steady state needs Σ G_d = -G_x[0]).
        let g = PreviewGains::standard(0.005, 0.30, 1.6);
        let sum: f64 = (1..=g.n).map(|j| g.gd(j)).sum();
        assert!((sum + g.gx[0]).abs() < 1e-3 * g.gx[0].abs(), "{sum} vs {}", g.gx[0]);
    }
}
