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

use super::facing::FacingBound;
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
    /// The open-floor guide toward the same goal region.
    open_floor: OpenFloorGuide,
    /// The facing bound for the same model and costs.
    facing: FacingBound,
}

impl ApproachTable {
    /// The table for `model` and `costs`, with the goal region of `tolerance` (m, stance
    /// midpoint) and `yaw_tolerance` (rad).
    pub fn new(model: &TransitionModel, costs: &StepCosts, tolerance: f64, yaw_tolerance: f64) -> ApproachTable {
        // The open-floor guide takes about half the table's time and shares nothing with it: it
        // is built beside it (A* asks it at its first expansion whether the start faces away).
        let near_goal = 2.0 * model.max_reach() + tolerance;
        // The facing bound takes about as long as the guide: it is built beside the table too.
        let beside =
            || (OpenFloorGuide::new(model, costs, tolerance, yaw_tolerance, near_goal), FacingBound::new(model, costs));
        let parallel = std::thread::available_parallelism().map_or(1, |p| p.get()) >= 2;
        std::thread::scope(|s| {
            let other = parallel.then(|| s.spawn(beside));
            let mut table = ApproachTable::without_guide(model, costs, tolerance, yaw_tolerance);
            (table.open_floor, table.facing) = match other {
                Some(h) => h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
                None => beside(),
            };
            table
        })
    }

    /// The table with an empty open-floor guide.
    fn without_guide(model: &TransitionModel, costs: &StepCosts, tolerance: f64, yaw_tolerance: f64) -> ApproachTable {
        let n = (2.0 * RADIUS / CELL).round() as usize;
        let bins = model.heading_bins as usize;
        let bin = model.bin_angle();
        let places = model.placements.len();
        let mut table = ApproachTable {
            n,
            bins,
            bin,
            tolerance,
            yaw_tolerance,
            cost: vec![u32::MAX; bins * n * n],
            open_floor: OpenFloorGuide::placeholder(),
            facing: FacingBound::placeholder(),
        };
        // Offsets of the left foot from a right support at each heading, in the goal frame;
        // the lattice rounds each one (in the frame of the root it grew from) by up to `slack`.
        let slack = model.position * std::f64::consts::FRAC_1_SQRT_2 + 1e-9;
        let offsets = rotated_offsets(model, places);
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
        cell_index(self.n, k, ix, iy)
    }

    fn unindex(&self, idx: usize) -> (usize, usize, usize) {
        cell_unindex(self.n, idx)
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
        let (rel, lx, ly) = in_goal_frame(x, y, yaw, goal, self.bin);
        let k = rel.round();
        if (rel - k).abs() > 1e-6 {
            return 0;
        }
        let (fx, fy) = ((lx + RADIUS) / CELL, (ly + RADIUS) / CELL);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.n as f64 && fy < self.n as f64) {
            return 0;
        }
        let (k, iy) = right_support(self.bins, self.n, k, fy as usize, placing_left);
        let c = self.cost[self.index(k, fx as usize, iy)];
        if c == u32::MAX { 0 } else { c }
    }

    /// The open-floor guide toward this table's goal region, for the model and costs the table
    /// was built from.
    pub fn open_floor(&self) -> &OpenFloorGuide {
        &self.open_floor
    }

    /// The facing bound for the model and costs the table was built from.
    pub fn facing(&self) -> &FacingBound {
        &self.facing
    }

    pub fn memory_bytes(&self) -> usize {
        self.cost.len() * 4 + self.open_floor.memory_bytes() + self.facing.memory_bytes()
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

/// The first `places` placements' offsets from a right support at each heading bin (goal
/// frame), with their heading changes: `[k * places + i]`.
fn rotated_offsets(model: &TransitionModel, places: usize) -> Vec<((f64, f64), i32)> {
    let bin = model.bin_angle();
    let mut offsets = Vec::with_capacity(model.heading_bins as usize * places);
    for k in 0..model.heading_bins {
        let (s, c) = (k as f64 * bin).sin_cos();
        for p in &model.placements[..places] {
            offsets.push(((c * p.x - s * p.y, s * p.x + c * p.y), p.yaw_bins));
        }
    }
    offsets
}

/// A pose in the frame of `goal` = (x, y, yaw, sin yaw, cos yaw): its heading relative to the
/// goal's in bins of `bin` (not rounded) and its position.
#[inline]
fn in_goal_frame(x: f64, y: f64, yaw: f64, goal: (f64, f64, f64, f64, f64), bin: f64) -> (f64, f64, f64) {
    let (gx, gy, gyaw, gs, gc) = goal;
    let (dx, dy) = (x - gx, y - gy);
    ((yaw - gyaw) / bin, gc * dx + gs * dy, -gs * dx + gc * dy)
}

/// The heading bin and row of the right support that stands for a support at heading bin `k`
/// (a whole number) and row `iy` of an `n`-row table: itself when it places the left foot, else
/// its mirror image (y and heading negated).
#[inline]
fn right_support(bins: usize, n: usize, k: f64, iy: usize, placing_left: bool) -> (usize, usize) {
    let k = (k as i64).rem_euclid(bins as i64) as usize;
    if placing_left { (k, iy) } else { ((bins - k) % bins, n - 1 - iy) }
}

/// A `[heading][iy][ix]` table's index of an `n` × `n` grid, and back.
#[inline]
fn cell_index(n: usize, k: usize, ix: usize, iy: usize) -> usize {
    (k * n + iy) * n + ix
}

fn cell_unindex(n: usize, idx: usize) -> (usize, usize, usize) {
    (idx / (n * n), idx % n, idx / n % n)
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The cell (column, row) of a `GUIDE_CELL` grid over the square of half-size `radius` (m)
/// around the origin that holds `(lx, ly)` clamped to the square's cell centres, and how far
/// (m) the point lies beyond them.
fn square_cell(lx: f64, ly: f64, radius: f64) -> (usize, usize, f64) {
    let edge = radius - GUIDE_CELL / 2.0;
    let (cx, cy) = (lx.clamp(-edge, edge), ly.clamp(-edge, edge));
    let last = (2.0 * radius / GUIDE_CELL).round() as usize - 1;
    let cell = |v: f64| (((v + radius) / GUIDE_CELL) as usize).min(last);
    (cell(cx), cell(cy), (lx - cx).hypot(ly - cy))
}

/// Half-size of the square the open-floor guide covers around the goal (m).
pub const GUIDE_RADIUS: f64 = 3.0;
/// Cell size of the open-floor guide (m).
pub const GUIDE_CELL: f64 = 0.05;

/// The open-floor guide: the step and turn cost of the model's own dynamic calling on an empty
/// floor, as a function of the support foot's pose relative to the goal (the goal's frame, as
/// the approach table). On open floor the search expands T_a alone (forward steps turning one
/// bin at most) unless the goal is within reach or the stance faces away from it, so a stance
/// turned a little off the way has to curve back on T_a's arcs, which neither the distance
/// bound nor the approach table (every placement everywhere) knows. The table is an estimate,
/// not a bound: each cell stands for its centre, next to obstacles or the map's edge the search
/// may expand more placements than it assumes, and it leaves out the stances facing away
/// ([`super::model::escalate`]; tabulating them would try every placement from every cell), so
/// it over-estimates those. A*'s first, guided round orders by it; no bound depends on it.
#[derive(Clone, Debug)]
pub struct OpenFloorGuide {
    n: usize,
    bins: usize,
    bin: f64,
    /// `[heading][iy][ix]` for a right support, as [`ApproachTable`]'s.
    cost: Vec<u32>,
    /// Beyond the table: the step cost per metre of T_a's longest stride.
    per_metre: f64,
    /// The cost of turning one bin on T_a's steps (a step and its turn).
    per_bin: u32,
    /// `[iy][ix]`: the least estimate over the goal headings for a right support at the origin
    /// facing +x and the goal at the cell's centre, `AIM_RADIUS` around (see
    /// [`OpenFloorGuide::toward`]); tabulated when first asked (only the RRT asks).
    any_heading: std::sync::OnceLock<Vec<u32>>,
}

/// Cells across the square of [`OpenFloorGuide::toward`]'s table, and its half-size (m, 1.6 m:
/// beyond the RRT's 1.2 m steer).
const AIM_CELLS: usize = 64;
const AIM_RADIUS: f64 = AIM_CELLS as f64 * GUIDE_CELL / 2.0;

impl OpenFloorGuide {
    /// An empty guide, held by a table until its own is built.
    fn placeholder() -> OpenFloorGuide {
        OpenFloorGuide {
            n: 0,
            bins: 0,
            bin: 1.0,
            cost: Vec::new(),
            per_metre: 0.0,
            per_bin: 0,
            any_heading: Default::default(),
        }
    }

    /// The guide for `model` and `costs`, toward the goal region of `tolerance` (m) and
    /// `yaw_tolerance` (rad); T_d applies within `near_goal` (m) of the goal, as in the search.
    pub fn new(
        model: &TransitionModel,
        costs: &StepCosts,
        tolerance: f64,
        yaw_tolerance: f64,
        near_goal: f64,
    ) -> OpenFloorGuide {
        let n = (2.0 * GUIDE_RADIUS / GUIDE_CELL).round() as usize;
        let bins = model.heading_bins as usize;
        let bin = model.bin_angle();
        let places = model.set_end[3];
        let stride = model.placements[..model.set_end[0]].iter().map(|p| p.x).fold(0.0, f64::max).max(0.01);
        let per_metre = costs.step as f64 / stride;
        let per_bin = costs.step + costs.turn;
        let cost = vec![u32::MAX; bins * n * n];
        let mut guide = OpenFloorGuide { n, bins, bin, cost, per_metre, per_bin, any_heading: Default::default() };
        let offsets = rotated_offsets(model, places);
        let centre = |i: usize| -GUIDE_RADIUS + (i as f64 + 0.5) * GUIDE_CELL;
        let step_cost = |dk: i32| costs.step + costs.turn * dk.unsigned_abs();
        let mut queue = Buckets::new(gcd(costs.step, costs.turn).max(1));
        // The last step: feet together, the stance midpoint in the goal disk, the heading
        // within the tolerance.
        for k in 0..bins {
            if wrap(k as f64 * bin).abs() > yaw_tolerance + 1e-9 {
                continue;
            }
            let ((vx, vy), _) = offsets[k * places + model.together];
            for iy in 0..n {
                for ix in 0..n {
                    let (mx, my) = (centre(ix) + vx / 2.0, centre(iy) + vy / 2.0);
                    if mx.hypot(my) <= tolerance + GUIDE_CELL / 2.0 {
                        let idx = guide.index(k, ix, iy);
                        guide.cost[idx] = costs.step;
                        queue.push(costs.step, idx as u32);
                    }
                }
            }
        }
        // Backward, as the approach table's (a right support also stands for its mirror image),
        // each cell reached from the cell holding its centre moved back by the placement: a
        // whole number of cells per heading and placement.
        let back = |v: f64| (0.5 - v / GUIDE_CELL).floor() as i64;
        let shifts: Vec<(i64, i64)> = offsets.iter().map(|&((vx, vy), _)| (back(vx), back(vy))).collect();
        let t_a = model.set_end[0];
        // Only a support within `near_goal` expands past T_a, and it lies within reach.
        let within = |ix: usize, iy: usize, r: f64| centre(ix).powi(2) + centre(iy).powi(2) <= r * r;
        let wide = near_goal + model.max_reach();
        let ni = n as i64;
        while let Some((c, idx)) = queue.pop() {
            let idx = idx as usize;
            if c > guide.cost[idx] {
                continue;
            }
            let (kb, bx, by) = guide.unindex(idx);
            let (k_mirror, my) = ((bins - kb) % bins, n - 1 - by);
            let sets = if within(bx, my, wide) { places } else { t_a };
            for i in 0..sets {
                let dk = offsets[i].1;
                let k = (k_mirror as i32 - dk).rem_euclid(bins as i32) as usize;
                let (sx, sy) = shifts[k * places + i];
                let (ax, ay) = (bx as i64 + sx, my as i64 + sy);
                if ax < 0 || ay < 0 || ax >= ni || ay >= ni {
                    continue;
                }
                let (ax, ay) = (ax as usize, ay as usize);
                if i >= t_a && !within(ax, ay, near_goal) {
                    continue; // open floor far from the goal: T_a alone
                }
                let a = guide.index(k, ax, ay);
                let nc = c.saturating_add(step_cost(dk));
                if nc < guide.cost[a] {
                    guide.cost[a] = nc;
                    queue.push(nc, a as u32);
                }
            }
        }
        guide
    }

    /// [`OpenFloorGuide::any_heading`], tabulated on first use.
    fn any_heading(&self) -> &[u32] {
        self.any_heading.get_or_init(|| {
            if self.cost.is_empty() {
                return Vec::new();
            }
            let headings: Vec<(f64, f64, f64)> = (0..self.bins)
                .map(|k| {
                    let yaw = k as f64 * self.bin;
                    let (s, c) = yaw.sin_cos();
                    (yaw, s, c)
                })
                .collect();
            let aim_centre = |i: usize| -AIM_RADIUS + (i as f64 + 0.5) * GUIDE_CELL;
            (0..AIM_CELLS * AIM_CELLS)
                .map(|i| {
                    let (tx, ty) = (aim_centre(i % AIM_CELLS), aim_centre(i / AIM_CELLS));
                    let toward =
                        |&(yaw, s, c): &(f64, f64, f64)| self.estimate(0.0, 0.0, 0.0, true, (tx, ty, yaw, s, c));
                    headings.iter().filter_map(toward).min().unwrap_or(u32::MAX)
                })
                .collect()
        })
    }

    /// The estimate for a support ankle at `(x, y)` with heading `yaw`, the next step placing
    /// the left foot when `placing_left`, to stand at `aim` in any heading (the least over the
    /// goal headings: an RRT extension's target). Beyond the table, as
    /// [`OpenFloorGuide::estimate`]. `None` for an empty guide.
    #[inline]
    pub fn toward(&self, x: f64, y: f64, yaw: f64, placing_left: bool, aim: [f64; 2]) -> Option<u32> {
        let (table, m) = (self.any_heading(), AIM_CELLS);
        if table.len() != m * m {
            return None;
        }
        let (s, c) = yaw.sin_cos();
        let (dx, dy) = (aim[0] - x, aim[1] - y);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let ly = if placing_left { ly } else { -ly };
        let (ix, iy, beyond) = square_cell(lx, ly, AIM_RADIUS);
        self.plus_beyond(table[iy * m + ix], beyond)
    }

    /// Table value `v` plus the straight way at T_a's stride over `beyond` metres; `None` for
    /// no value.
    fn plus_beyond(&self, v: u32, beyond: f64) -> Option<u32> {
        (v != u32::MAX).then(|| (v as f64 + beyond * self.per_metre).min(u32::MAX as f64 - 1.0) as u32)
    }

    /// Headings innermost: a step's successors (the heading a bin or two away, the cell a few
    /// away) share cache lines, which the 1.8 MB table's Dijkstra waits on otherwise.
    #[inline]
    fn index(&self, k: usize, ix: usize, iy: usize) -> usize {
        (iy * self.n + ix) * self.bins + k
    }

    fn unindex(&self, idx: usize) -> (usize, usize, usize) {
        let cell = idx / self.bins;
        (idx % self.bins, cell % self.n, cell / self.n)
    }

    /// The estimate for a support ankle at `(x, y)` with heading `yaw` (world, rounded to the
    /// goal's bins), the next step placing the left foot when `placing_left`, toward `goal` =
    /// (x, y, yaw, sin yaw, cos yaw). Beyond the table, the value at the nearest point of its
    /// edge plus the straight way there at T_a's stride (no ridge at the edge to hold a
    /// weighted search back).
    #[inline]
    pub fn estimate(
        &self,
        x: f64,
        y: f64,
        yaw: f64,
        placing_left: bool,
        goal: (f64, f64, f64, f64, f64),
    ) -> Option<u32> {
        let (rel, lx, ly) = in_goal_frame(x, y, yaw, goal, self.bin);
        let (ix, iy, beyond) = square_cell(lx, ly, GUIDE_RADIUS);
        let (k, iy) = right_support(self.bins, self.n, rel.round(), iy, placing_left);
        let mut c = self.cost[self.index(k, ix, iy)];
        if c == u32::MAX {
            // Turning round from here leaves the table: the best heading's value, and a T_a
            // step per bin to turn to it.
            c = (0..self.bins)
                .map(|j| {
                    let turn = (j + self.bins - k) % self.bins;
                    let bins = turn.min(self.bins - turn) as u32;
                    self.cost[self.index(j, ix, iy)].saturating_add(bins * self.per_bin)
                })
                .min()?;
        }
        self.plus_beyond(c, beyond)
    }

    /// Whether a support ankle at `(x, y)` lies inside the table around `goal` (see
    /// [`OpenFloorGuide::estimate`]): beyond it the estimate is a straight way to its edge.
    pub fn covers(&self, x: f64, y: f64, goal: (f64, f64, f64, f64, f64)) -> bool {
        let (_, lx, ly) = in_goal_frame(x, y, 0.0, goal, 1.0);
        square_cell(lx, ly, GUIDE_RADIUS).2 == 0.0
    }

    pub fn memory_bytes(&self) -> usize {
        self.cost.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guide() -> OpenFloorGuide {
        let model = TransitionModel::stdlib("thbip2").unwrap();
        let o = PlanOptions::default();
        OpenFloorGuide::new(
            &model,
            &o.costs,
            o.goal_tolerance,
            o.goal_yaw_tolerance,
            2.0 * model.max_reach() + o.goal_tolerance,
        )
    }

    const GOAL: (f64, f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0, 1.0);

    #[test]
    fn straight_at_the_goal_it_counts_t_a_strides() {
        // 1.92 m behind the goal, facing it: twelve 0.16 m steps and the feet-together step.
        let g = guide();
        assert_eq!(g.estimate(-1.92, -0.05, 0.0, true, GOAL), Some(13 * 1000));
        // The mirror image (a left support) costs the same.
        assert_eq!(g.estimate(-1.92, 0.05, 0.0, false, GOAL), Some(13 * 1000));
    }

    #[test]
    fn turning_round_on_open_floor_takes_an_arc_each_way() {
        // 1 m in front of the goal with its heading (the goal behind): T_a turns one bin per
        // step, so turning round to walk back and round again takes 30-odd steps, where the
        // distance alone needs 7.
        let g = guide();
        let away = g.estimate(1.0, -0.05, 0.0, true, GOAL).unwrap();
        assert!(away >= 30 * 1000, "{away}");
        let facing = g.estimate(1.0, -0.05, std::f64::consts::PI, true, GOAL).unwrap();
        assert!(facing < away / 2, "facing the goal {facing}, away {away}");
        // Beyond the table the straight way on adds T_a strides.
        let far = g.estimate(-3.5, -0.05, 0.0, true, GOAL).unwrap();
        assert!(far > g.estimate(-2.5, -0.05, 0.0, true, GOAL).unwrap() + 5 * 1000, "{far}");
    }

    #[test]
    fn toward_an_aim_in_any_heading_it_asks_only_the_turn_the_aim_needs() {
        let g = guide();
        // An aim 1.2 m straight ahead: seven or eight strides and the last step; the goal's
        // best heading is the one the stance walks in.
        let ahead = g.toward(2.0, 1.0, 0.0, true, [3.2, 1.0]).unwrap();
        assert!((7_000..=9_000).contains(&ahead), "{ahead}");
        assert!(ahead <= g.estimate(2.0, 1.0, 0.0, true, (3.2, 1.0, 0.0, 0.0, 1.0)).unwrap());
        // Behind: the arc round, though no heading is asked at the aim.
        let behind = g.toward(2.0, 1.0, 0.0, true, [0.8, 1.0]).unwrap();
        assert!(behind >= ahead + 10 * 1000, "ahead {ahead}, behind {behind}");
        // The same aim in the support's frame costs the same in any world heading, and a left
        // support is the mirror image.
        let yaw = 2.0_f64;
        let (s, c) = yaw.sin_cos();
        let turned = g.toward(2.0, 1.0, yaw, true, [2.0 - 1.2 * c, 1.0 - 1.2 * s]).unwrap();
        assert_eq!(turned, behind);
        let behind_left = g.toward(2.0, 1.0, 0.0, true, [0.8, 1.3]).unwrap();
        assert_eq!(g.toward(2.0, 1.0, 0.0, false, [0.8, 0.7]), Some(behind_left));
    }
}
