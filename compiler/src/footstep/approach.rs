//! The free-space approach table: a lower bound on the step and turn costs still to pay, as a
//! function of the support foot's pose relative to the goal.
//!
//! The per-foot distance bound of [`super::heuristic`] knows where the goal is but not which
//! way the robot faces: a stance beside or behind the goal, or one facing away, looks a few
//! steps from done while it needs many turning and sideways steps. This table is the exact cost
//! of a relaxed problem that does know: footsteps on an empty, unbounded floor, every placement
//! of the model (T_d and the step-change placements) allowed everywhere, each step costing the
//! step cost plus the turn cost of its heading change and nothing else, ending with the
//! feet-together step into the goal region. Every real plan is a plan of the relaxed problem
//! that costs at least as much (its steps are a subset, its costs add swing length, rises and
//! closeness to obstacles), so the table never over-estimates, on any map.
//!
//! Frame: the goal's (origin at the goal, x along its heading). A cell of the table is a box of
//! positions of the support ankle `CELL` m wide, one heading bin (relative to the goal heading)
//! and the support side; its value is a lower bound over every pose in the box. The backward
//! Dijkstra over cells keeps that: a placement moves a whole box by one vector (the rotation
//! depends on the heading only), so the boxes it can reach are those overlapping the moved box
//! grown by the lattice rounding, and the box takes the cheapest of them. The table covers
//! `RADIUS` around the goal; a step that leaves it is charged a straight-line bound on the steps
//! from where it lands. Headings must lie on the goal's bins (the goal heading minus the start
//! heading a multiple of the bin), else the table has nothing to say.
//!
//! Cost: `bins · (2·RADIUS/CELL)²` cells (right supports; left ones are their mirror images),
//! each popped once with every placement and the few cells its predecessor box overlaps.

use super::model::TransitionModel;
use super::params::{PlanOptions, StepCosts};
use super::search::wrap;

/// Half-size of the square the table covers around the goal (m).
pub const RADIUS: f64 = 1.2;
/// Cell size (m).
pub const CELL: f64 = 0.06;

#[derive(Clone, Debug)]
pub struct ApproachTable {
    n: usize,
    bins: usize,
    bin: f64,
    tolerance: f64,
    yaw_tolerance: f64,
    /// `[heading][iy][ix]` for a right support (the left foot placed next). A left support is
    /// its mirror image (y and headings negated): the model and the goal region are symmetric.
    cost: Vec<u32>,
}

impl ApproachTable {
    /// The table for `model` and `costs`, with the goal region of `tolerance` (m, stance
    /// midpoint) and `yaw_tolerance` (rad).
    pub fn new(model: &TransitionModel, costs: &StepCosts, tolerance: f64, yaw_tolerance: f64) -> ApproachTable {
        let n = (2.0 * RADIUS / CELL).round() as usize;
        let bins = model.heading_bins as usize;
        let bin = model.bin_angle();
        let places = model.placements.len();
        let mut table = ApproachTable { n, bins, bin, tolerance, yaw_tolerance, cost: vec![u32::MAX; bins * n * n] };
        // Offsets of the left foot from a right support at each heading, in the goal frame;
        // the lattice rounds each one (in the frame of the root it grew from) by up to `slack`.
        let slack = model.position * std::f64::consts::FRAC_1_SQRT_2 + 1e-9;
        let mut offsets = Vec::with_capacity(bins * places);
        for k in 0..bins {
            let (s, c) = (k as f64 * bin).sin_cos();
            for p in &model.placements {
                offsets.push(((c * p.x - s * p.y, s * p.x + c * p.y), p.yaw_bins));
            }
        }
        let offset = |k: usize, i: usize| offsets[k * places + i];
        let step_cost = |dk: i32| costs.step + costs.turn * dk.unsigned_abs();
        let lo = |i: usize| -RADIUS + i as f64 * CELL;
        let mut queue = Buckets::new(gcd(costs.step, costs.turn).max(1));
        let seed = |t: &mut ApproachTable, idx: usize, c: u32, queue: &mut Buckets| {
            if c < t.cost[idx] {
                t.cost[idx] = c;
                queue.push(c, idx as u32);
            }
        };
        let reach = model.max_reach() + slack;
        // Distance from the goal to the nearest point of a box.
        let far = |x0: f64, y0: f64, x1: f64, y1: f64| x0.max(-x1).max(0.0).hypot(y0.max(-y1).max(0.0));
        let finish = model.nominal_width / 2.0 + tolerance + slack;
        for k in 0..bins {
            let heading_ok = wrap(k as f64 * bin).abs() <= yaw_tolerance + 1e-9;
            for iy in 0..n {
                for ix in 0..n {
                    let idx = table.index(k, ix, iy);
                    let (x0, y0) = (lo(ix), lo(iy));
                    // The last step: feet together, with the stance midpoint (half the offset
                    // away) in the goal disk and the heading within the tolerance.
                    if heading_ok {
                        let ((vx, vy), _) = offset(k, model.together);
                        let (hx, hy, h) = (vx / 2.0, vy / 2.0, slack / 2.0);
                        if far(x0 + hx - h, y0 + hy - h, x0 + CELL + hx + h, y0 + CELL + hy + h) <= tolerance {
                            seed(&mut table, idx, costs.step, &mut queue);
                        }
                    }
                    // A step out of the table: at least the straight-line steps from where it
                    // lands (each step moves the support at most `reach`; the last support ends
                    // within `finish` of the goal).
                    let inner = |v: f64| v >= -RADIUS + reach && v + CELL <= RADIUS - reach;
                    if inner(x0) && inner(y0) {
                        continue;
                    }
                    for i in 0..places {
                        let ((vx, vy), dk) = offset(k, i);
                        let (a0, b0) = (x0 + vx - slack, y0 + vy - slack);
                        let (a1, b1) = (x0 + CELL + vx + slack, y0 + CELL + vy + slack);
                        if a0 >= -RADIUS && b0 >= -RADIUS && a1 <= RADIUS && b1 <= RADIUS {
                            continue;
                        }
                        let steps = ((far(a0, b0, a1, b1) - finish) / reach).ceil().max(1.0) as u32;
                        seed(&mut table, idx, step_cost(dk) + steps * costs.step, &mut queue);
                    }
                }
            }
        }
        // Backward. A popped cell B (right support, heading kb) also stands for its mirror B'
        // (left support, heading −kb, row n − 1 − by). The right supports that step to B' are
        // those whose box A, moved by the placement's offset and grown by the slack, overlaps
        // B': the cells `B' + lo ..= B' + hi` on each axis (fixed per heading and placement).
        // The left supports that step to B are their mirror images, the same cells.
        let span = |v: f64| ((-(v + slack) / CELL - 1.0).ceil() as i64, (1.0 - (v - slack) / CELL).floor() as i64);
        let spans: Vec<[i64; 4]> = offsets
            .iter()
            .map(|&((vx, vy), _)| {
                let ((x0, x1), (y0, y1)) = (span(vx), span(vy));
                [x0, x1, y0, y1]
            })
            .collect();
        let ni = n as i64;
        while let Some((c, idx)) = queue.pop() {
            let idx = idx as usize;
            if c > table.cost[idx] {
                continue;
            }
            let (kb, bx, by) = table.unindex(idx);
            let (k_mirror, by_mirror) = ((bins - kb) % bins, n - 1 - by);
            for i in 0..places {
                let dk = offset(0, i).1;
                let k = (k_mirror as i32 - dk).rem_euclid(bins as i32) as usize;
                let [x0, x1, y0, y1] = spans[k * places + i];
                let nc = c.saturating_add(step_cost(dk));
                let (fx, tx) = ((bx as i64 + x0).max(0), (bx as i64 + x1).min(ni - 1));
                let (fy, ty) = ((by_mirror as i64 + y0).max(0), (by_mirror as i64 + y1).min(ni - 1));
                for ay in fy..=ty {
                    let row = table.index(k, 0, ay as usize);
                    for ax in fx..=tx {
                        seed(&mut table, row + ax as usize, nc, &mut queue);
                    }
                }
            }
        }
        table
    }

    /// The table for the goal region and costs of `options`.
    pub fn for_options(model: &TransitionModel, options: &PlanOptions) -> ApproachTable {
        ApproachTable::new(model, &options.costs, options.goal_tolerance, options.goal_yaw_tolerance)
    }

    #[inline]
    fn index(&self, k: usize, ix: usize, iy: usize) -> usize {
        (k * self.n + iy) * self.n + ix
    }

    fn unindex(&self, idx: usize) -> (usize, usize, usize) {
        (idx / (self.n * self.n), idx % self.n, idx / self.n % self.n)
    }

    /// Whether the table holds for a goal region of these tolerances.
    pub fn fits(&self, tolerance: f64, yaw_tolerance: f64) -> bool {
        tolerance <= self.tolerance && yaw_tolerance <= self.yaw_tolerance
    }

    /// The bound for a support ankle at `(x, y)` with heading `yaw` (world), the next step
    /// placing the left foot when `placing_left`, toward `goal` = (x, y, yaw, sin yaw, cos yaw);
    /// 0 where the table knows nothing (outside it, or a heading off the goal's bins).
    #[inline]
    pub fn lower_bound(&self, x: f64, y: f64, yaw: f64, placing_left: bool, goal: (f64, f64, f64, f64, f64)) -> u32 {
        let (gx, gy, gyaw, gs, gc) = goal;
        let rel = (yaw - gyaw) / self.bin;
        let k = rel.round();
        if (rel - k).abs() > 1e-6 {
            return 0;
        }
        let (dx, dy) = (x - gx, y - gy);
        let (lx, ly) = (gc * dx + gs * dy, -gs * dx + gc * dy);
        let (fx, fy) = ((lx + RADIUS) / CELL, (ly + RADIUS) / CELL);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.n as f64 && fy < self.n as f64) {
            return 0;
        }
        let k = (k as i64).rem_euclid(self.bins as i64) as usize;
        let (ix, iy) = (fx as usize, fy as usize);
        let idx = if placing_left {
            self.index(k, ix, iy)
        } else {
            self.index((self.bins - k) % self.bins, ix, self.n - 1 - iy)
        };
        let c = self.cost[idx];
        if c == u32::MAX { 0 } else { c }
    }

    pub fn memory_bytes(&self) -> usize {
        self.cost.len() * 4
    }
}

/// A monotone bucket queue (Dial): every cost is a multiple of `unit`.
struct Buckets {
    unit: u32,
    buckets: Vec<Vec<u32>>,
    at: usize,
}

impl Buckets {
    fn new(unit: u32) -> Buckets {
        Buckets { unit, buckets: Vec::new(), at: 0 }
    }

    fn push(&mut self, cost: u32, item: u32) {
        let b = (cost / self.unit) as usize;
        if b >= self.buckets.len() {
            self.buckets.resize_with(b + 1, Vec::new);
        }
        self.buckets[b].push(item);
    }

    fn pop(&mut self) -> Option<(u32, u32)> {
        while self.at < self.buckets.len() {
            if let Some(item) = self.buckets[self.at].pop() {
                return Some((self.at as u32 * self.unit, item));
            }
            self.at += 1;
        }
        None
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}
