//! An independent footstep-plan checker for the planner tests. It shares no code with the
//! planner's validity module: it samples the sole, the clearance band and the swing corridor on a
//! 2 mm grid of points and reads the raw map cells under them, and it checks navigate steps
//! against the transition model's placements as written in the stdlib file.
#![allow(dead_code)]

use compiler::footstep::scenarios::{map_decl, mission};
use compiler::footstep::{FootstepParams, TransitionModel};
use compiler::plan::{Action, Foothold, MotionPlan};
use compiler::world::{CellKind, GridMap};
use language::ir::{Feature, FeatureKind, Foot, Mission, Motion, Pose2};

const SAMPLE: f64 = 0.002;
/// Sample spacing of the swept sole (m): under half the finest map cell.
const SWEEP: f64 = 0.004;

fn cell(map: &GridMap, x: f64, y: f64) -> (i32, CellKind) {
    let (h, k) = map.sample(x, y);
    (h as i32, k)
}

fn rect(p: &FootstepParams, foot: Foot) -> [f64; 4] {
    match foot {
        Foot::Left => [-p.sole_heel, p.sole_toe, -p.sole_inner, p.sole_outer],
        Foot::Right => [-p.sole_heel, p.sole_toe, -p.sole_outer, p.sole_inner],
    }
}

/// Points of the rectangle `r` (foot frame) grown by `grow`, in the world.
fn points(h: &Foothold, r: [f64; 4], grow: f64) -> Vec<(f64, f64, bool)> {
    let (s, c) = h.yaw.sin_cos();
    let mut out = Vec::new();
    let nx = ((r[1] - r[0] + 2.0 * grow) / SAMPLE).ceil() as usize;
    let ny = ((r[3] - r[2] + 2.0 * grow) / SAMPLE).ceil() as usize;
    for i in 0..=nx {
        for j in 0..=ny {
            let lx = r[0] - grow + (r[1] - r[0] + 2.0 * grow) * i as f64 / nx as f64;
            let ly = r[2] - grow + (r[3] - r[2] + 2.0 * grow) * j as f64 / ny as f64;
            let inside = lx >= r[0] && lx <= r[1] && ly >= r[2] && ly <= r[3];
            out.push((h.x + c * lx - s * ly, h.y + s * lx + c * ly, inside));
        }
    }
    out
}

/// Check one foothold: on standable cells of one height equal to `z`, nothing higher nearby.
pub fn check_foothold(map: &GridMap, p: &FootstepParams, h: &Foothold) -> Result<(), String> {
    let tol = (p.flatness * 1000.0).round() as i32 + 1;
    let (mut lo, mut hi) = (i32::MAX, i32::MIN);
    let pts = points(h, rect(p, h.foot), p.clearance);
    for &(x, y, inside) in &pts {
        let (z, k) = cell(map, x, y);
        if inside {
            if k != CellKind::Standable {
                return Err(format!("sole on {k:?} at ({x:.3}, {y:.3})"));
            }
            lo = lo.min(z);
            hi = hi.max(z);
        }
    }
    if hi - lo > tol {
        return Err(format!("uneven sole: {lo}..{hi} mm"));
    }
    if ((h.z * 1000.0).round() as i32 - hi).abs() > 1 {
        return Err(format!("foothold z {} but ground {} mm", h.z, hi));
    }
    for &(x, y, inside) in &pts {
        let (z, k) = cell(map, x, y);
        if !inside && (k == CellKind::Unknown || z > hi + tol) {
            return Err(format!("{k:?} of {z} mm within the clearance at ({x:.3}, {y:.3})"));
        }
    }
    Ok(())
}

fn seg_dist(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1])
}

fn corners(p: &FootstepParams, h: &Foothold) -> Vec<[f64; 2]> {
    let r = rect(p, h.foot);
    let (s, c) = h.yaw.sin_cos();
    [[r[0], r[2]], [r[1], r[2]], [r[1], r[3]], [r[0], r[3]]]
        .iter()
        .map(|[lx, ly]| [h.x + c * lx - s * ly, h.y + s * lx + c * ly])
        .collect()
}

fn inside(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let mut sign = 0.0;
    for i in 0..4 {
        let (a, b) = (poly[i], poly[(i + 1) % 4]);
        let cross = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign && cross.abs() > 1e-12 {
            return false;
        }
    }
    true
}

/// Smallest distance between two soles (0 if they overlap).
pub fn sole_distance(p: &FootstepParams, a: &Foothold, b: &Foothold) -> f64 {
    let (ca, cb) = (corners(p, a), corners(p, b));
    if ca.iter().any(|q| inside(&cb, *q)) || cb.iter().any(|q| inside(&ca, *q)) {
        return 0.0;
    }
    let mut d = f64::INFINITY;
    for i in 0..4 {
        for q in &cb {
            d = d.min(seg_dist(ca[i], ca[(i + 1) % 4], *q));
        }
        for q in &ca {
            d = d.min(seg_dist(cb[i], cb[(i + 1) % 4], *q));
        }
    }
    d
}

/// Highest terrain (mm, unknown = huge) under the sole as it swings from `a` to `b`: the ankle
/// moves straight and the heading turns linearly the short way (as the gait swings it); the
/// foot's sole rectangle is sampled every `SWEEP` along the path and over its area. The endpoint
/// soles themselves are the footholds (checked apart), so only the swept band between them is
/// looked at: the samples leave out the parts of the endpoint rectangles.
pub fn corridor_high(map: &GridMap, p: &FootstepParams, a: &Foothold, b: &Foothold) -> i32 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len = dx.hypot(dy);
    let turn = (b.yaw - a.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    let r = rect(p, a.foot);
    let (la, lb) = (p.sole_heel.max(p.sole_toe), p.sole_inner.max(p.sole_outer));
    let mut high = i32::MIN;
    let n = ((len + turn.abs() * la.hypot(lb)) / SWEEP).ceil().max(1.0) as usize;
    let (mx, my) = (((r[1] - r[0]) / SWEEP).ceil() as usize, ((r[3] - r[2]) / SWEEP).ceil() as usize);
    let inside = |f: &Foothold, x: f64, y: f64| {
        let (s, c) = f.yaw.sin_cos();
        let (lx, ly) = (c * (x - f.x) + s * (y - f.y), -s * (x - f.x) + c * (y - f.y));
        lx >= r[0] - SWEEP && lx <= r[1] + SWEEP && ly >= r[2] - SWEEP && ly <= r[3] + SWEEP
    };
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let (ax, ay, yaw) = (a.x + t * dx, a.y + t * dy, a.yaw + t * turn);
        let (s, c) = yaw.sin_cos();
        for jx in 0..=mx {
            for jy in 0..=my {
                let (ox, oy) =
                    (r[0] + (r[1] - r[0]) * jx as f64 / mx as f64, r[2] + (r[3] - r[2]) * jy as f64 / my as f64);
                let (x, y) = (ax + c * ox - s * oy, ay + s * ox + c * oy);
                if inside(a, x, y) || inside(b, x, y) {
                    continue;
                }
                let (z, k) = cell(map, x, y);
                high = high.max(if k == CellKind::Unknown { 100_000 } else { z });
            }
        }
    }
    if high == i32::MIN { (a.z.max(b.z) * 1000.0).round() as i32 } else { high }
}

/// Whether a relative placement matches one of the model's (mirrored for the right foot),
/// within the lattice rounding.
pub fn in_model(model: &TransitionModel, support: &Foothold, to: &Foothold) -> bool {
    let (s, c) = support.yaw.sin_cos();
    let (dx, dy) = (to.x - support.x, to.y - support.y);
    let (lx, mut ly) = (c * dx + s * dy, -s * dx + c * dy);
    let mut dyaw = to.yaw - support.yaw;
    dyaw = (dyaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if to.foot == Foot::Right {
        ly = -ly;
        dyaw = -dyaw;
    }
    let bin = std::f64::consts::TAU / model.heading_bins as f64;
    let tol = model.position * std::f64::consts::FRAC_1_SQRT_2 + 1e-6;
    model
        .placements
        .iter()
        .any(|pl| (pl.x - lx).hypot(pl.y - ly) <= tol && (pl.yaw_bins as f64 * bin - dyaw).abs() < 1e-6)
}

/// Check every step of a plan; `navigate_steps(statement)` says which statements' steps must
/// be model transitions. Returns the final stance.
pub fn check_plan(
    map: &GridMap,
    p: &FootstepParams,
    model: &TransitionModel,
    plan: &MotionPlan,
    is_navigate: &dyn Fn(usize) -> bool,
) -> Result<[Foothold; 2], String> {
    let mut stance = plan.start;
    for h in &stance {
        check_foothold(map, p, h).map_err(|e| format!("start: {e}"))?;
    }
    for (n, a) in plan.actions.iter().enumerate() {
        let Action::Step { to, obstacle_height, .. } = a.action else { continue };
        let i = if to.foot == Foot::Left { 0 } else { 1 };
        let (from, support) = (stance[i], stance[1 - i]);
        let ctx = |e: String| format!("step {n} ({:?} to {:.3},{:.3}): {e}", to.foot, to.x, to.y);
        check_foothold(map, p, &to).map_err(ctx)?;
        let gap = sole_distance(p, &support, &to);
        if gap < p.foot_gap - 1e-6 {
            return Err(ctx(format!("soles {gap:.4} m apart")));
        }
        if (to.z - support.z).abs() > p.step_height + 1e-9 {
            return Err(ctx(format!("rise {:.3} m", to.z - support.z)));
        }
        let high = corridor_high(map, p, &from, &to);
        let top = (from.z.max(to.z) * 1000.0).round() as i32;
        let tol = (p.flatness * 1000.0).round() as i32;
        if high > top + tol && (high - top) as f64 / 1000.0 > p.step_over_height + 1e-9 {
            return Err(ctx(format!("swing over {high} mm from {top} mm")));
        }
        if (obstacle_height * 1000.0).round() as i32 + 1 < high.min(30_000) {
            return Err(ctx(format!("obstacle_height {obstacle_height} below the corridor's {high} mm")));
        }
        if is_navigate(a.statement) && !in_model(model, &support, &to) {
            return Err(ctx("not a transition of the model".into()));
        }
        stance[i] = to;
    }
    Ok(stance)
}

/// A random course of thin posts (boxes 0.5 m high) around the middle of a 2 m × 2 m map, and
/// four random turns, side steps and walks from the middle among them.
pub struct Posts {
    pub count: usize,
    /// Post centres lie within this distance of the middle, along each axis (m).
    pub spread: f64,
    /// Largest post side (m; the smallest is 1 cm).
    pub size: f64,
    /// Largest post yaw (rad), `None` for posts square to the map (no draw).
    pub yaw: Option<f64>,
    /// How many times a turn is as likely as a side step or a walk.
    pub turns: u32,
    /// Largest side step (m).
    pub sidestep: f64,
    pub resolution: f64,
}

impl Posts {
    /// The mission and its map, drawing from `range(lo, hi)` (uniform in `[lo, hi)`).
    pub fn draw(&self, range: &mut impl FnMut(f64, f64) -> f64) -> (Mission, GridMap) {
        let posts: Vec<Feature> = (0..self.count)
            .map(|_| Feature {
                kind: FeatureKind::Box {
                    center: [range(1.0 - self.spread, 1.0 + self.spread), range(1.0 - self.spread, 1.0 + self.spread)],
                    size: [range(0.01, self.size), range(0.01, self.size)],
                    yaw: self.yaw.map_or(0.0, |y| range(0.0, y)),
                    height: 0.5,
                },
                span: Default::default(),
            })
            .collect();
        let motions: Vec<Motion> = (0..4)
            .map(|_| match range(0.0, (self.turns + 2) as f64) as u32 {
                t if t < self.turns => Motion::Turn { angle: range(-1.6, 1.6) },
                t if t == self.turns => Motion::Sidestep { distance: range(-self.sidestep, self.sidestep) },
                _ => Motion::Walk { distance: range(-0.2, 0.3), direction: 0.0 },
            })
            .collect();
        let decl = map_decl("posts", [2.0, 2.0], self.resolution, posts);
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        (mission(Some(decl), Pose2 { x: 1.0, y: 1.0, yaw: range(-3.1, 3.1) }, motions), map)
    }
}
