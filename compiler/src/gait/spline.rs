//! Piecewise-quintic Hermite curves with continuous position, velocity and acceleration.
//!
//! The paper interpolates with third-order splines; a cubic spline through knots is C² inside but
//! its end accelerations are whatever the end conditions leave. A foot at rest before lift-off has
//! zero velocity *and* acceleration, so every segment here is a quintic that matches position,
//! velocity and acceleration at both knots: interior knot velocities and accelerations come from the
//! clamped cubic spline through the knots (the paper's interpolant), the ends are at rest unless told
//! otherwise. The result is C² across every knot and across phase switches.

/// Position, velocity and acceleration of one scalar at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pva {
    pub p: f64,
    pub v: f64,
    pub a: f64,
}

impl Pva {
    pub const fn rest(p: f64) -> Pva {
        Pva { p, v: 0.0, a: 0.0 }
    }
}

/// One quintic on `[t0, t1]` in normalised time `s = (t - t0) / (t1 - t0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic {
    pub t0: f64,
    pub t1: f64,
    c: [f64; 6],
}

impl Quintic {
    /// The quintic that starts at `a` (time `t0`) and ends at `b` (time `t1 > t0`).
    pub fn new(t0: f64, a: Pva, t1: f64, b: Pva) -> Quintic {
        let h = (t1 - t0).max(1e-12);
        // Boundary values in normalised time.
        let (p0, v0, a0) = (a.p, a.v * h, a.a * h * h);
        let (p1, v1, a1) = (b.p, b.v * h, b.a * h * h);
        let c3 = 10.0 * (p1 - p0) - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
        let c4 = -15.0 * (p1 - p0) + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
        let c5 = 6.0 * (p1 - p0) - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1;
        Quintic { t0, t1: t0 + h, c: [p0, v0, 0.5 * a0, c3, c4, c5] }
    }

    /// Minimum-jerk move from rest at `p0` to rest at `p1`.
    pub fn rest_to_rest(t0: f64, p0: f64, t1: f64, p1: f64) -> Quintic {
        Quintic::new(t0, Pva::rest(p0), t1, Pva::rest(p1))
    }

    /// Value, velocity and acceleration at `t` (clamped to the segment; outside it the curve holds
    /// its end value with the end velocity and acceleration).
    pub fn eval(&self, t: f64) -> Pva {
        let h = self.t1 - self.t0;
        let s = ((t - self.t0) / h).clamp(0.0, 1.0);
        let c = &self.c;
        let p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
        let dp = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
        let ddp = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
        Pva { p, v: dp / h, a: ddp / (h * h) }
    }
}

/// A C² curve through knots `(t_i, p_i)`, piecewise quintic.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    segments: Vec<Quintic>,
}

impl Curve {
    /// Through `knots` (strictly increasing times) starting with `start` velocity/acceleration and
    /// ending with `end` (use `Pva::rest`-like zero values for rest). Interior velocities and
    /// accelerations are those of the clamped cubic spline with end slopes `start.v`, `end.v`.
    pub fn through(knots: &[(f64, f64)], start: (f64, f64), end: (f64, f64)) -> Curve {
        let n = knots.len();
        if n == 0 {
            return Curve { segments: vec![Quintic::rest_to_rest(0.0, 0.0, 1.0, 0.0)] };
        }
        if n == 1 {
            let (t, p) = knots[0];
            return Curve { segments: vec![Quintic::rest_to_rest(t, p, t + 1.0, p)] };
        }
        let (vel, acc) = clamped_cubic_derivatives(knots, start.0, end.0);
        let mut segments = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let a_i = if i == 0 { start.1 } else { acc[i] };
            let a_j = if i + 1 == n - 1 { end.1 } else { acc[i + 1] };
            segments.push(Quintic::new(
                knots[i].0,
                Pva { p: knots[i].1, v: vel[i], a: a_i },
                knots[i + 1].0,
                Pva { p: knots[i + 1].1, v: vel[i + 1], a: a_j },
            ));
        }
        Curve { segments }
    }

    /// Through knots, at rest at both ends.
    pub fn rest_through(knots: &[(f64, f64)]) -> Curve {
        Curve::through(knots, (0.0, 0.0), (0.0, 0.0))
    }

    /// Through knots, at rest at every knot: a minimum-jerk segment between each two (never
    /// beyond its knots; peak speed 1.875 · distance / duration at each segment's middle).
    pub fn rest_at_knots(knots: &[(f64, f64)]) -> Curve {
        if knots.len() < 2 {
            return Curve::rest_through(knots);
        }
        Curve { segments: knots.windows(2).map(|w| Quintic::rest_to_rest(w[0].0, w[0].1, w[1].0, w[1].1)).collect() }
    }

    pub fn eval(&self, t: f64) -> Pva {
        // Few segments per curve: a linear scan is faster than a binary search here.
        let seg = self.segments.iter().find(|s| t <= s.t1).unwrap_or_else(|| self.segments.last().expect("non-empty"));
        seg.eval(t)
    }

    pub fn t_start(&self) -> f64 {
        self.segments[0].t0
    }

    pub fn t_end(&self) -> f64 {
        self.segments.last().expect("non-empty").t1
    }
}

/// Knot velocities and accelerations of the clamped cubic spline through `knots` with end slopes
/// `v0`, `vn` (tridiagonal solve on the second derivatives, Thomas algorithm).
fn clamped_cubic_derivatives(knots: &[(f64, f64)], v0: f64, vn: f64) -> (Vec<f64>, Vec<f64>) {
    let n = knots.len();
    let h: Vec<f64> = knots.windows(2).map(|w| (w[1].0 - w[0].0).max(1e-12)).collect();
    let d: Vec<f64> = knots.windows(2).zip(&h).map(|(w, h)| (w[1].1 - w[0].1) / h).collect();
    // System for second derivatives m: rows i = 0..n.
    let mut a = vec![0.0; n]; // sub-diagonal
    let mut b = vec![0.0; n]; // diagonal
    let mut c = vec![0.0; n]; // super-diagonal
    let mut r = vec![0.0; n];
    b[0] = 2.0 * h[0];
    c[0] = h[0];
    r[0] = 6.0 * (d[0] - v0);
    for i in 1..n - 1 {
        a[i] = h[i - 1];
        b[i] = 2.0 * (h[i - 1] + h[i]);
        c[i] = h[i];
        r[i] = 6.0 * (d[i] - d[i - 1]);
    }
    a[n - 1] = h[n - 2];
    b[n - 1] = 2.0 * h[n - 2];
    r[n - 1] = 6.0 * (vn - d[n - 2]);
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = r[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (r[i] - c[i] * m[i + 1]) / b[i];
    }
    let mut v = vec![0.0; n];
    for i in 0..n - 1 {
        v[i] = d[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
    }
    v[n - 1] = vn;
    (v, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_matches_boundary_conditions() {
        let a = Pva { p: 0.1, v: -0.3, a: 2.0 };
        let b = Pva { p: -0.4, v: 0.7, a: -1.5 };
        let q = Quintic::new(1.0, a, 1.8, b);
        let s = q.eval(1.0);
        let e = q.eval(1.8);
        for (x, y) in [(s.p, a.p), (s.v, a.v), (s.a, a.a), (e.p, b.p), (e.v, b.v), (e.a, b.a)] {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let q = Quintic::new(0.0, Pva { p: 0.0, v: 1.0, a: 0.0 }, 2.0, Pva { p: 1.0, v: 0.0, a: 3.0 });
        let h = 1e-6;
        for t in [0.3, 0.9, 1.7] {
            let v_fd = (q.eval(t + h).p - q.eval(t - h).p) / (2.0 * h);
            let a_fd = (q.eval(t + h).v - q.eval(t - h).v) / (2.0 * h);
            assert!((v_fd - q.eval(t).v).abs() < 1e-6);
            assert!((a_fd - q.eval(t).a).abs() < 1e-6);
        }
    }

    #[test]
    fn curve_is_c2_at_interior_knots_and_rests_at_ends() {
        let c = Curve::rest_through(&[(0.0, 0.0), (0.4, 0.05), (1.0, 0.02), (1.4, 0.0)]);
        for t in [0.4, 1.0] {
            let l = c.eval(t - 1e-9);
            let r = c.eval(t + 1e-9);
            assert!((l.p - r.p).abs() < 1e-7 && (l.v - r.v).abs() < 1e-6 && (l.a - r.a).abs() < 1e-4);
        }
        for t in [0.0, 1.4] {
            let e = c.eval(t);
            assert!(e.v.abs() < 1e-12 && e.a.abs() < 1e-12);
        }
        assert!((c.eval(0.4).p - 0.05).abs() < 1e-12);
    }

    #[test]
    fn interior_derivatives_are_the_cubic_splines() {
        // A clamped cubic spline reproduces a cubic polynomial exactly.
        let f = |t: f64| 1.0 + 2.0 * t - t * t + 0.5 * t * t * t;
        let df = |t: f64| 2.0 - 2.0 * t + 1.5 * t * t;
        let ddf = |t: f64| -2.0 + 3.0 * t;
        let knots: Vec<(f64, f64)> = [0.0, 0.5, 1.2, 2.0].iter().map(|&t| (t, f(t))).collect();
        let (v, m) = clamped_cubic_derivatives(&knots, df(0.0), df(2.0));
        for (i, &(t, _)) in knots.iter().enumerate() {
            assert!((v[i] - df(t)).abs() < 1e-9);
            assert!((m[i] - ddf(t)).abs() < 1e-9);
        }
    }
}
