//! The A* heuristic: a 2D Dijkstra from the goal over the cells an ankle can pass, turned into a
//! lower bound on the remaining cost.
//!
//! An ankle only ever rests on standable cells or swings over cells no higher than the step-over
//! height above a standable surface, and every ankle position lies on a swing segment whose
//! corridor (the sole's widest half on either side) must hold no cell the swing cannot clear.
//! So its path to the goal stays in the "passable" set: points at least the corridor half-width
//! from the centre of every "tall" cell (unknown, walls, obstacles higher than the highest
//! standable surface plus the step-over height). Next to walls this is the foot's width the
//! search would otherwise try to squeeze through. The Dijkstra runs on a coarse grid (cells of
//! `max(resolution, 5 cm)`; a coarse cell is passable if any of its fine cells is) from every
//! coarse cell touching the disk the goal ankles lie in, with 8-connected moves. Its distance `D`
//! over-estimates a continuous path of length `ℓ` by at most the octile factor and two coarse
//! cells, so `(D − 2√2·c) / 1.0824 ≤ ℓ`: an admissible bound on how far each foot still has to
//! swing. Unreached cells get `+∞`: no ankle there can reach the goal.
//!
//! Cost: O(fine cells) to classify, a stamp of the corridor disk around each tall cell that
//! borders a free one, and the Dijkstra over the coarse cells.

use super::climb::ClimbBound;
use crate::world::terrain::Terrain;
use crate::world::{CellKind, GridMap, WALL_MM};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const OCTILE: f64 = 1.082_392_200_292_394; // max octile / Euclidean ratio, at 22.5°

#[derive(Clone, Debug)]
pub struct DistanceToGoal {
    bounded: bool,
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    /// Coarse grid distances to the goal disk (m), +∞ where unreachable.
    dist: Vec<f32>,
    /// Per coarse cell, the bearing of [`DistanceToGoal::descent`] (rad), NaN where none; empty
    /// until [`DistanceToGoal::with_descent`].
    descent: Vec<f32>,
    goal: [f64; 2],
    goal_radius: f64,
    /// Goal ankle positions (left, right) and how far a goal foothold may lie from them.
    feet: [[f64; 2]; 2],
    foot_radius: f64,
    /// The height costs' bound (none unless [`DistanceToGoal::with_climb`]).
    climb: ClimbBound,
}

impl DistanceToGoal {
    /// `goal_radius`: every goal ankle position lies within this distance of `goal` (m);
    /// `step_over`: the swing's step-over height (m); `half_width`: the half-width of the swing
    /// corridor (the sole's widest half, m), how far every ankle position stays from a cell the
    /// swing cannot clear.
    /// `feet`: the nominal goal ankle positions (left, right); a goal foothold lies within
    /// `foot_radius` of its own.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        terrain: &Terrain,
        goal: [f64; 2],
        goal_radius: f64,
        feet: [[f64; 2]; 2],
        foot_radius: f64,
        step_over: f64,
        half_width: f64,
    ) -> DistanceToGoal {
        DistanceToGoal::build(terrain, goal, goal_radius, feet, foot_radius, step_over, half_width, None)
    }

    /// As [`DistanceToGoal::new`], but only the coarse cells within `radius` of a point of
    /// `corridor` are passable: a guide along a known route (the RRT's), not a lower bound.
    #[allow(clippy::too_many_arguments)]
    pub fn along(
        terrain: &Terrain,
        goal: [f64; 2],
        goal_radius: f64,
        feet: [[f64; 2]; 2],
        foot_radius: f64,
        step_over: f64,
        half_width: f64,
        corridor: &[[f64; 2]],
        radius: f64,
    ) -> DistanceToGoal {
        let c = Some((corridor, radius));
        DistanceToGoal::build(terrain, goal, goal_radius, feet, foot_radius, step_over, half_width, c)
    }

    /// The same goal with only the cells near `corridor` passable (see [`DistanceToGoal::along`]).
    pub fn guide(
        &self,
        terrain: &Terrain,
        step_over: f64,
        half_width: f64,
        corridor: &[[f64; 2]],
        radius: f64,
    ) -> DistanceToGoal {
        let (g, gr, feet, fr) = (self.goal, self.goal_radius, self.feet, self.foot_radius);
        DistanceToGoal::along(terrain, g, gr, feet, fr, step_over, half_width, corridor, radius)
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        terrain: &Terrain,
        goal: [f64; 2],
        goal_radius: f64,
        feet: [[f64; 2]; 2],
        foot_radius: f64,
        step_over: f64,
        half_width: f64,
        corridor: Option<(&[[f64; 2]], f64)>,
    ) -> DistanceToGoal {
        let map = terrain.map;
        if !map.bounded {
            return DistanceToGoal::straight_feet(goal, goal_radius, feet, foot_radius);
        }
        let grid = CoarseGrid::of(map);
        let CoarseGrid { factor, cell, nx, ny } = grid;
        let top = (0..map.nx * map.ny)
            .filter(|&i| map.kind[i] == CellKind::Standable)
            .map(|i| map.height_mm[i] as i32)
            .max()
            .unwrap_or(0);
        let limit = top + (step_over * 1000.0).round() as i32 + terrain.tol_mm as i32;
        let (fnx, fny) = (map.nx, map.ny);
        // A "tall" cell is one no swing clears: unknown, a wall, or higher than any standable
        // surface plus the step-over height.
        let tall: Vec<bool> = (0..fnx * fny)
            .map(|i| match map.kind[i] {
                CellKind::Standable => false,
                CellKind::Obstacle => map.height_mm[i] == WALL_MM || (map.height_mm[i] as i32) > limit,
                CellKind::Unknown => true,
            })
            .collect();
        // Every ankle position lies on a swing segment, whose corridor holds every cell centre
        // closer than `half_width`: an ankle is never that close to a tall cell's centre. A fine
        // cell is blocked when even its farthest point (half a diagonal from its centre) is
        // closer. The nearest tall cell to a free cell borders a free cell, so only border
        // cells need stamping.
        let reach = half_width - map.resolution * std::f64::consts::FRAC_1_SQRT_2;
        let mut blocked = tall.clone();
        if reach > 0.0 {
            let r_cells = (reach / map.resolution).ceil() as i64;
            let r2 = (reach / map.resolution).powi(2);
            let mut stamp: Vec<(i64, i64)> = Vec::new();
            for dy in -r_cells..=r_cells {
                for dx in -r_cells..=r_cells {
                    if ((dx * dx + dy * dy) as f64) < r2 {
                        stamp.push((dx, dy));
                    }
                }
            }
            for iy in 0..fny {
                for ix in 0..fnx {
                    let i = iy * fnx + ix;
                    if !tall[i] {
                        continue;
                    }
                    let free_next = (ix > 0 && !tall[i - 1])
                        || (ix + 1 < fnx && !tall[i + 1])
                        || (iy > 0 && !tall[i - fnx])
                        || (iy + 1 < fny && !tall[i + fnx]);
                    if !free_next {
                        continue;
                    }
                    for &(dx, dy) in &stamp {
                        let (qx, qy) = (ix as i64 + dx, iy as i64 + dy);
                        if qx >= 0 && qy >= 0 && (qx as usize) < fnx && (qy as usize) < fny {
                            blocked[qy as usize * fnx + qx as usize] = true;
                        }
                    }
                }
            }
        }
        let mut passable = vec![false; nx * ny];
        // Row by row and coarse column by coarse column: no division per fine cell (it was
        // half of this function's time on a 5 m map at 1 cm).
        for iy in 0..fny {
            let row = &blocked[iy * fnx..(iy + 1) * fnx];
            let coarse = &mut passable[(iy / factor) * nx..(iy / factor + 1) * nx];
            for (c, chunk) in coarse.iter_mut().zip(row.chunks(factor)) {
                *c |= chunk.iter().any(|b| !b);
            }
        }
        if let Some((points, radius)) = corridor {
            let mut near = vec![false; nx * ny];
            let rc = (radius / cell).ceil() as i64 + 1;
            for p in points {
                let (cx, cy) =
                    (((p[0] - map.origin[0]) / cell).floor() as i64, ((p[1] - map.origin[1]) / cell).floor() as i64);
                for qy in (cy - rc).max(0)..=(cy + rc).min(ny as i64 - 1) {
                    for qx in (cx - rc).max(0)..=(cx + rc).min(nx as i64 - 1) {
                        let (x, y) =
                            (map.origin[0] + (qx as f64 + 0.5) * cell, map.origin[1] + (qy as f64 + 0.5) * cell);
                        if (x - p[0]).hypot(y - p[1]) <= radius {
                            near[qy as usize * nx + qx as usize] = true;
                        }
                    }
                }
            }
            for (p, n) in passable.iter_mut().zip(near) {
                *p &= n;
            }
        }
        let mut dist = vec![f32::INFINITY; nx * ny];
        let mut heap = BinaryHeap::new();
        for i in 0..nx * ny {
            if passable[i] && grid.meets_disk(map, i, goal, goal_radius) {
                dist[i] = 0.0;
                heap.push(Reverse((0u32, i as u32)));
            }
        }
        let step_mm = (cell * 1000.0) as f32;
        while let Some(Reverse((d_mm, i))) = heap.pop() {
            let i = i as usize;
            let d = d_mm as f32 / 1000.0;
            if d > dist[i] + 1e-6 {
                continue;
            }
            for (j, diagonal) in neighbours(i, nx, ny) {
                if !passable[j] {
                    continue;
                }
                let w = if diagonal { std::f32::consts::SQRT_2 } else { 1.0 };
                let nd_mm = d_mm + (w * step_mm).round() as u32;
                let nd = nd_mm as f32 / 1000.0;
                if nd < dist[j] {
                    dist[j] = nd;
                    heap.push(Reverse((nd_mm, j as u32)));
                }
            }
        }
        DistanceToGoal {
            bounded: true,
            origin: map.origin,
            cell,
            nx,
            ny,
            dist,
            descent: Vec::new(),
            goal,
            goal_radius,
            feet,
            foot_radius,
            climb: ClimbBound::none(),
        }
    }

    /// The straight-line bound only (as on an unbounded floor): the distance to the disk of
    /// `goal_radius` around `goal`, and for each foot to the disk of `foot_radius` around `goal`.
    /// Admissible on any map; used by the RRT's local searches toward intermediate targets.
    pub fn straight(goal: [f64; 2], goal_radius: f64, foot_radius: f64) -> DistanceToGoal {
        DistanceToGoal::straight_feet(goal, goal_radius, [goal, goal], foot_radius)
    }

    fn straight_feet(goal: [f64; 2], goal_radius: f64, feet: [[f64; 2]; 2], foot_radius: f64) -> DistanceToGoal {
        DistanceToGoal {
            bounded: false,
            origin: [0.0; 2],
            cell: 1.0,
            nx: 0,
            ny: 0,
            dist: vec![],
            descent: vec![],
            goal,
            goal_radius,
            feet,
            foot_radius,
            climb: ClimbBound::none(),
        }
    }

    /// Points in narrow passages, by the bridge test (Hsu et al., 2003): segments from every
    /// blocked coarse cell that borders a passable one, at `BRIDGE_BEARINGS` bearings and
    /// `BRIDGE_LENGTHS` lengths from `BRIDGE_MIN` to `BRIDGE_MAX`. Where the far end is blocked
    /// too, the midpoint is a flat point from which the goal is reachable, and the space is
    /// passable across the segment both ways for `BRIDGE_THROUGH` of its length (not a corner,
    /// where one way ends in the corner within half the length), the midpoint lies in a passage
    /// narrower than the segment. Row-major order; empty on an unbounded map.
    pub fn narrow_passages(&self, terrain: &Terrain) -> Vec<[f64; 2]> {
        const BRIDGE_MIN: f64 = 0.2;
        const BRIDGE_MAX: f64 = 0.8;
        const BRIDGE_LENGTHS: usize = 4;
        const BRIDGE_BEARINGS: usize = 16;
        const BRIDGE_THROUGH: f64 = 0.75;
        let nx = self.nx;
        let free = |x: usize, y: usize| self.dist[y * nx + x].is_finite();
        let passable = |p: [f64; 2]| self.lower_bound(p[0], p[1]).is_finite();
        let mut out = Vec::new();
        for y in 0..self.ny {
            for x in 0..nx {
                let borders = (x > 0 && free(x - 1, y))
                    || (x + 1 < nx && free(x + 1, y))
                    || (y > 0 && free(x, y - 1))
                    || (y + 1 < self.ny && free(x, y + 1));
                if free(x, y) || !borders {
                    continue;
                }
                let a = [self.origin[0] + (x as f64 + 0.5) * self.cell, self.origin[1] + (y as f64 + 0.5) * self.cell];
                for k in 0..BRIDGE_BEARINGS {
                    let (s, c) = (k as f64 * std::f64::consts::TAU / BRIDGE_BEARINGS as f64).sin_cos();
                    for j in 0..BRIDGE_LENGTHS {
                        let length = BRIDGE_MIN + (BRIDGE_MAX - BRIDGE_MIN) * j as f64 / (BRIDGE_LENGTHS - 1) as f64;
                        let mid = [a[0] + length / 2.0 * c, a[1] + length / 2.0 * s];
                        let across = |t: f64| [mid[0] - s * t, mid[1] + c * t];
                        let t = BRIDGE_THROUGH * length;
                        if !passable([a[0] + length * c, a[1] + length * s])
                            && [0.0, t, -t, t / 2.0, -t / 2.0].into_iter().all(|t| passable(across(t)))
                            && terrain.flat_window(mid[0], mid[1]).is_some()
                        {
                            out.push(mid);
                        }
                    }
                }
            }
        }
        out
    }

    /// The straight distance (m) from `(x, y)` into the goal disk.
    #[inline]
    fn straight_to_disk(&self, x: f64, y: f64) -> f64 {
        (((x - self.goal[0]).powi(2) + (y - self.goal[1]).powi(2)).sqrt() - self.goal_radius).max(0.0)
    }

    /// The grid's distance (m) at `(x, y)`: `+∞` outside the grid and where no path leaves.
    #[inline]
    fn grid_distance(&self, x: f64, y: f64) -> f64 {
        cell_at(self.origin, self.cell, self.nx, self.ny, x, y).map_or(f64::INFINITY, |i| self.dist[i] as f64)
    }

    /// A lower bound (m) on the length of any ankle path from `(x, y)` into the goal disk;
    /// `+∞` if none exists.
    #[inline]
    pub fn lower_bound(&self, x: f64, y: f64) -> f64 {
        let straight = self.straight_to_disk(x, y);
        if !self.bounded {
            return straight;
        }
        let d = self.grid_distance(x, y);
        if !d.is_finite() {
            return f64::INFINITY;
        }
        ((d - 2.0 * std::f64::consts::SQRT_2 * self.cell) / OCTILE).max(straight)
    }

    /// Whether the goal is in sight from `(x, y)`: the grid's distance is no longer than an
    /// unobstructed straight line into the goal disk would give it (the octile factor and two
    /// coarse cells), so the bearing to the goal is the way there; `false` outside the grid and
    /// where no path leaves.
    #[inline]
    pub fn in_sight(&self, x: f64, y: f64) -> bool {
        !self.bounded
            || self.grid_distance(x, y)
                <= self.straight_to_disk(x, y) * OCTILE + 2.0 * std::f64::consts::SQRT_2 * self.cell + 1e-6
    }

    /// A lower bound (m) on the path length of the `left` (or right) ankle from `(x, y)` to any
    /// goal foothold of that foot: the geodesic bound, or the straight distance to the foot's own
    /// goal disk, whichever is larger.
    #[inline]
    pub fn foot_lower_bound(&self, x: f64, y: f64, left: bool) -> f64 {
        let g = self.feet[if left { 0 } else { 1 }];
        let own = (((x - g[0]).powi(2) + (y - g[1]).powi(2)).sqrt() - self.foot_radius).max(0.0);
        self.lower_bound(x, y).max(own)
    }

    /// The same bound, with the bearings [`DistanceToGoal::descent`] reads (a walk of
    /// [`LOOK_AHEAD`] down the grid from every cell: only the searches that use them pay for it).
    ///
    /// The bearings follow distances that keep a berth from obstacles: the shortest ankle path
    /// hugs every corner at the swing corridor's half-width, where no stance turns, and a search
    /// ordered by it piles up there (A* alone on `minimum` spent 80 k expansions at the tip of
    /// the U's arm). A move through a cell closer than [`GUIDE_BERTH`] to anything unreachable
    /// costs more, up to `1 + GUIDE_CROWDING` times its length next to it (the inflation of a
    /// navigation cost map), so the way leads wide where there is room and still through a
    /// passage narrower than the berth.
    pub fn with_descent(self) -> DistanceToGoal {
        self.with_descent_crowding(GUIDE_CROWDING)
    }

    /// [`DistanceToGoal::with_descent`] with another crowding cost (0: the exact distances).
    pub fn with_descent_crowding(mut self, crowding: f32) -> DistanceToGoal {
        if self.bounded {
            let moves = (LOOK_AHEAD / self.cell).round().max(1.0) as usize;
            let (nx, ny) = (self.nx, self.ny);
            // Chebyshev distance (coarse cells) to the nearest unreachable cell or beyond the grid's
            // edge: a breadth-first search over 8-neighbours from them (the unreachable first).
            let mut room = vec![u32::MAX; nx * ny];
            let mut queue = std::collections::VecDeque::new();
            let edge = |i: usize| {
                let (x, y) = (i % nx, i / nx);
                x == 0 || y == 0 || x + 1 == nx || y + 1 == ny
            };
            for (i, d) in self.dist.iter().enumerate() {
                if !d.is_finite() {
                    room[i] = 0;
                    queue.push_back(i);
                }
            }
            for (i, r) in room.iter_mut().enumerate() {
                if *r > 1 && edge(i) {
                    *r = 1;
                    queue.push_back(i);
                }
            }
            while let Some(i) = queue.pop_front() {
                for (j, _) in neighbours(i, nx, ny) {
                    if room[j] > room[i] + 1 {
                        room[j] = room[i] + 1;
                        queue.push_back(j);
                    }
                }
            }
            let berth = (GUIDE_BERTH / self.cell).max(1.0) as f32;
            let weight: Vec<u32> = room
                .iter()
                .map(|&r| {
                    let short = ((berth - r as f32) / berth).max(0.0);
                    (1000.0 * (1.0 + crowding * short * short)).round() as u32
                })
                .collect();
            self.descent = descent_bearings(&inflated_distances(&self.dist, &weight, nx), nx, ny, moves);
        }
        self
    }

    /// The way (rad, world) the shortest ankle path from `(x, y)` sets off: the bearing to the
    /// point [`LOOK_AHEAD`] m down the grid's steepest descent (the bearing of one 8-connected
    /// move would only ever be a multiple of 45°); toward the goal on an unbounded floor. `None`
    /// outside the grid, where no path leaves, at the goal, and without
    /// [`DistanceToGoal::with_descent`].
    pub fn descent(&self, x: f64, y: f64) -> Option<f64> {
        if !self.bounded {
            return Some((self.goal[1] - y).atan2(self.goal[0] - x));
        }
        let i = cell_at(self.origin, self.cell, self.nx, self.ny, x, y)?;
        let d = *self.descent.get(i)?;
        (!d.is_nan()).then_some(d as f64)
    }

    /// The same bound with the climb bound on `terrain` toward the same goal disk, for a foot
    /// that moves at most `jump` (m) per step.
    pub fn with_climb(self, terrain: &Terrain, jump: f64) -> DistanceToGoal {
        let climb = ClimbBound::new(terrain, self.goal, self.goal_radius, jump);
        DistanceToGoal { climb, ..self }
    }

    /// [`ClimbBound::rest_mm`]: the least total variation (mm) of the landing heights still
    /// ahead of a support at `(x, y)` standing at `z_mm`.
    #[inline]
    pub fn climb_mm(&self, x: f64, y: f64, z_mm: i32) -> u32 {
        self.climb.rest_mm(x, y, z_mm)
    }

    pub fn memory_bytes(&self) -> usize {
        (self.dist.len() + self.descent.len()) * 4 + self.climb.memory_bytes()
    }
}

/// How far down the descent [`DistanceToGoal::descent`] looks (m).
pub const LOOK_AHEAD: f64 = 0.5;

/// The berth (m) the heading guide's bearings keep from anything unreachable where there is
/// room, and how much dearer a move is in a cell with no room at all (see
/// [`DistanceToGoal::with_descent`]).
pub const GUIDE_BERTH: f64 = 0.3;
pub const GUIDE_CROWDING: f32 = 8.0;

/// The heuristic's coarse grid over a map: cells of `factor` fine cells a side (`cell` m, at
/// least 5 cm), `nx × ny` of them, from the map's origin.
#[derive(Clone, Copy, Debug)]
pub(super) struct CoarseGrid {
    pub factor: usize,
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
}

impl CoarseGrid {
    pub fn of(map: &GridMap) -> CoarseGrid {
        let factor = (0.05 / map.resolution).round().max(1.0) as usize;
        CoarseGrid {
            factor,
            cell: factor as f64 * map.resolution,
            nx: map.nx.div_ceil(factor),
            ny: map.ny.div_ceil(factor),
        }
    }

    /// Whether coarse cell `i` meets the disk of `radius` around `centre` (world, m).
    pub fn meets_disk(&self, map: &GridMap, i: usize, centre: [f64; 2], radius: f64) -> bool {
        let (x0, y0) =
            (map.origin[0] + (i % self.nx) as f64 * self.cell, map.origin[1] + (i / self.nx) as f64 * self.cell);
        let (qx, qy) = (centre[0].clamp(x0, x0 + self.cell), centre[1].clamp(y0, y0 + self.cell));
        (qx - centre[0]).hypot(qy - centre[1]) <= radius
    }
}

/// The index of the cell holding `(x, y)` on an `nx × ny` grid of `cell` m from `origin`; `None`
/// outside it.
#[inline]
pub(super) fn cell_at(origin: [f64; 2], cell: f64, nx: usize, ny: usize, x: f64, y: f64) -> Option<usize> {
    let (fx, fy) = ((x - origin[0]) / cell, (y - origin[1]) / cell);
    if fx < 0.0 || fy < 0.0 || fx as usize >= nx || fy as usize >= ny {
        return None;
    }
    Some(fy as usize * nx + fx as usize)
}

/// The 8-connected neighbours of cell `i` on an `nx × ny` grid, with whether each is diagonal.
pub(super) fn neighbours(i: usize, nx: usize, ny: usize) -> impl Iterator<Item = (usize, bool)> {
    let (cx, cy) = ((i % nx) as i64, (i / nx) as i64);
    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)].into_iter().filter_map(move |(dx, dy)| {
        let (qx, qy) = (cx + dx, cy + dy);
        // Lazily: off the grid the index would overflow.
        let inside = qx >= 0 && qy >= 0 && (qx as usize) < nx && (qy as usize) < ny;
        inside.then(|| (qy as usize * nx + qx as usize, dx != 0 && dy != 0))
    })
}

/// Distances from the goal cells (distance 0 in `dist`) over the reachable cells, a move
/// costing its length times the mean of its two cells' `weight` (1000 = no crowding);
/// `u64::MAX` where `dist` is +∞. Integers: no floating-point ties or rounding.
fn inflated_distances(dist: &[f32], weight: &[u32], nx: usize) -> Vec<u64> {
    let ny = dist.len() / nx;
    let mut out = vec![u64::MAX; dist.len()];
    let mut heap = BinaryHeap::new();
    for (i, &d) in dist.iter().enumerate() {
        if d == 0.0 {
            out[i] = 0;
            heap.push(Reverse((0u64, i as u32)));
        }
    }
    while let Some(Reverse((d, i))) = heap.pop() {
        let i = i as usize;
        if d > out[i] {
            continue;
        }
        for (j, diagonal) in neighbours(i, nx, ny) {
            if !dist[j].is_finite() {
                continue;
            }
            // Sides 10, diagonals 14: the octile metric in integers.
            let len = if diagonal { 14 } else { 10 };
            let nd = d + len * (weight[i] + weight[j]) as u64;
            if nd < out[j] {
                out[j] = nd;
                heap.push(Reverse((nd, j as u32)));
            }
        }
    }
    out
}

/// For every cell of a distance grid (`u64::MAX`: unreachable), the bearing from it to where
/// `moves` steps of steepest descent (to the 8-neighbour of least distance, while it is less)
/// end; NaN where there is no first move.
fn descent_bearings(dist: &[u64], nx: usize, ny: usize, moves: usize) -> Vec<f32> {
    // Each cell's first move, once (every walk of `moves` steps then only follows them).
    let next: Vec<u32> = (0..nx * ny)
        .map(|i| {
            let mut best = (dist[i], i);
            for (j, _) in neighbours(i, nx, ny) {
                if dist[j] < best.0 {
                    best = (dist[j], j);
                }
            }
            best.1 as u32
        })
        .collect();
    (0..nx * ny)
        .map(|i| {
            if dist[i] == u64::MAX {
                return f32::NAN;
            }
            let mut end = i;
            for _ in 0..moves {
                end = next[end] as usize;
            }
            if end == i {
                return f32::NAN;
            }
            let (dx, dy) = ((end % nx) as f32 - (i % nx) as f32, (end / nx) as f32 - (i / nx) as f32);
            dy.atan2(dx)
        })
        .collect()
}
