//! The climb bound: a lower bound on the height costs still to pay, from the rises and drops
//! the terrain forces on the support foot between it and the goal.
//!
//! Every step pays `height_per_cm` per centimetre (rounded up) of its landing's height above the
//! support, or below it. The landings of both feet, interleaved, start at the support's height,
//! so the rest pays at least `height_per_cm / 10` per millimetre of that sequence's total
//! variation, which is at least the total variation of the support foot's own landings (the
//! triangle inequality, on disjoint pairs of consecutive terms). That variation is `∫ N(h) dh`,
//! `N(h)` the times the foot's landings cross the level `h`; a foot moves at most the model's
//! longest swing `J` per step. Below `h` it can only chain landings within the cells lower than
//! `h` grown by `J / 2` (and the coarse cells' slack): a support below `h` whose component of
//! those holds no goal cell must climb to `h` at least once, and come back down if the goal
//! stands surely below `h`; a support at or above `h` must come down once if the goal stands
//! surely below `h`.
//!
//! A foothold's height is the highest cell under its sole (within the flatness tolerance of
//! the lowest), so the cell under its ankle lies at most the tolerance below it, and it is one
//! of the map's standable heights: the levels `h` change between consecutive ones.
//!
//! Cost, per navigate: per standable height above the lowest, a distance transform and a
//! labelling of the heuristic's coarse grid (5 cm cells), then a table of
//! `coarse cells × heights` millimetres. Maps with more than [`MAX_LEVELS`] heights, or one,
//! get no bound.

use super::heuristic::{CoarseGrid, cell_at, neighbours};
use crate::world::terrain::{Terrain, distance_transform};
use crate::world::{CellKind, GridMap};

/// Most standable heights a map may have for the bound (a staircase of 15 treads).
pub const MAX_LEVELS: usize = 16;

#[derive(Clone, Debug, Default)]
pub struct ClimbBound {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    /// The map's standable heights (mm), ascending.
    levels: Vec<i32>,
    /// `[coarse cell][level of the support]`: the least total variation (mm) still ahead.
    rest: Vec<u16>,
}

impl ClimbBound {
    /// No bound (every value 0).
    pub fn none() -> ClimbBound {
        ClimbBound::default()
    }

    /// The bound on `terrain` toward the goal disk (`goal`, `goal_radius`: it holds every goal
    /// ankle), for a foot that moves at most `jump` (m) per step.
    pub fn new(terrain: &Terrain, goal: [f64; 2], goal_radius: f64, jump: f64) -> ClimbBound {
        let map = terrain.map;
        if !map.bounded {
            return ClimbBound::none();
        }
        let levels = standable_levels(map);
        if levels.len() < 2 || levels.len() > MAX_LEVELS {
            return ClimbBound::none();
        }
        let grid = CoarseGrid::of(map);
        let CoarseGrid { factor, cell, nx, ny } = grid;
        // The fine cells of coarse cell (cx, cy), as row ranges.
        let rows = |cx: usize, cy: usize| {
            let (x0, x1) = (cx * factor, ((cx + 1) * factor).min(map.nx));
            (cy * factor..((cy + 1) * factor).min(map.ny)).map(move |fy| fy * map.nx + x0..fy * map.nx + x1)
        };
        let standable = |i: usize| (map.kind[i] == CellKind::Standable).then_some(map.height_mm[i] as i32);
        // Per coarse cell: its lowest standable fine cell (mm), i32::MAX if none.
        let mut lowest = vec![i32::MAX; nx * ny];
        for (c, low) in lowest.iter_mut().enumerate() {
            *low = rows(c % nx, c / nx).flatten().filter_map(standable).min().unwrap_or(i32::MAX);
        }
        // Whether the coarse cell meets the goal disk.
        let goal_cell: Vec<bool> = (0..nx * ny).map(|i| grid.meets_disk(map, i, goal, goal_radius)).collect();
        // The highest a goal foothold can stand: a standable height at most the tolerance above
        // a standable cell in a goal cell.
        let tol = terrain.tol_mm as i32;
        let goal_top = (0..nx * ny)
            .filter(|&c| goal_cell[c])
            .flat_map(|c| rows(c % nx, c / nx).flatten().filter_map(standable))
            .map(|h| levels.iter().rev().find(|&&l| l <= h + tol).copied().unwrap_or(h))
            .max()
            .unwrap_or(i32::MIN);
        if goal_top == i32::MIN {
            return ClimbBound::none();
        }
        // Landings `J` apart in coarse cells whose centres lie at most `J + cell·√2` apart, and
        // the grid cells along the segment between those centres within `cell / √2` of it.
        let grow = (jump / 2.0 + cell * std::f64::consts::SQRT_2) / cell;
        let grow2 = (grow * grow) as f32 + 1e-3;
        let n = levels.len();
        let mut rest = vec![0u16; nx * ny * n];
        let mut label = vec![u32::MAX; nx * ny];
        let mut stack = Vec::new();
        for k in 1..n {
            let (a, b) = (levels[k - 1], levels[k]);
            // Lengths of the interval (a, b] at or below the goal's top and above it.
            let split = goal_top.clamp(a, b);
            // (Level gaps are mm of a map's heights: they fit u16; sums saturate.)
            let (below, above) = ((split - a) as u16, (b - split) as u16);
            // The coarse cells that can hold a landing lower than the levels of (a, b], grown.
            let low: Vec<bool> = lowest.iter().map(|&h| h <= a).collect();
            let grown: Vec<bool> = distance_transform(&low, nx, ny).into_iter().map(|d2| d2 <= grow2).collect();
            label.fill(u32::MAX);
            let mut reaches_goal = Vec::new();
            for seed in 0..nx * ny {
                if !grown[seed] || label[seed] != u32::MAX {
                    continue;
                }
                let id = reaches_goal.len() as u32;
                let mut goal = false;
                label[seed] = id;
                stack.push(seed);
                while let Some(i) = stack.pop() {
                    goal |= low[i] && goal_cell[i];
                    for (j, _) in neighbours(i, nx, ny) {
                        if grown[j] && label[j] == u32::MAX {
                            label[j] = id;
                            stack.push(j);
                        }
                    }
                }
                reaches_goal.push(goal);
            }
            for c in 0..nx * ny {
                for (j, t) in rest[c * n..(c + 1) * n].iter_mut().enumerate() {
                    if j >= k {
                        // A support at or above the interval: down once below the goal's top.
                        *t = t.saturating_add(above);
                    } else if low[c] && !reaches_goal[label[c] as usize] {
                        // A support below it, cut off from the goal below it: up, and down again
                        // where the goal stands surely below.
                        *t = t.saturating_add(below).saturating_add(above).saturating_add(above);
                    }
                }
            }
        }
        ClimbBound { origin: map.origin, cell, nx, ny, levels, rest }
    }

    /// The least total variation (mm) of the landing heights still ahead of a support ankle at
    /// `(x, y)` standing at `z_mm`; 0 where the bound knows nothing.
    #[inline]
    pub fn rest_mm(&self, x: f64, y: f64, z_mm: i32) -> u32 {
        if self.rest.is_empty() {
            return 0;
        }
        let Some(c) = cell_at(self.origin, self.cell, self.nx, self.ny, x, y) else { return 0 };
        let Ok(j) = self.levels.binary_search(&z_mm) else { return 0 };
        self.rest[c * self.levels.len() + j] as u32
    }

    pub fn memory_bytes(&self) -> usize {
        self.rest.len() * 2 + self.levels.len() * 4
    }
}

/// The map's standable heights (mm), ascending, without repeats; more than [`MAX_LEVELS`]
/// once there are more.
fn standable_levels(map: &GridMap) -> Vec<i32> {
    let mut levels: Vec<i32> = Vec::new();
    let mut last = None;
    for (kind, &h) in map.kind.iter().zip(&map.height_mm) {
        // Neighbouring cells mostly repeat a height: only a change is looked up.
        if *kind != CellKind::Standable || last == Some(h) {
            continue;
        }
        last = Some(h);
        if !levels.contains(&(h as i32)) {
            levels.push(h as i32);
            if levels.len() > MAX_LEVELS {
                break;
            }
        }
    }
    levels.sort_unstable();
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::footstep::scenarios::{map_decl, scenario};
    use crate::footstep::validity::check_radius;
    use crate::footstep::{FootstepParams, TransitionModel};
    use language::ir::{Feature, FeatureKind};

    fn bound_on(map: &GridMap, goal: [f64; 2]) -> ClimbBound {
        let params = FootstepParams::default();
        let model = TransitionModel::stdlib("thbip2").unwrap();
        let terrain = Terrain::new(map, check_radius(&params, map.resolution), 0.1, params.flatness);
        ClimbBound::new(&terrain, goal, 0.1, model.max_swing())
    }

    /// The platforms scenario's 4, 8 and 4 cm platforms span the corridor between two walls,
    /// each wider than a stride: every route climbs 4 cm twice and drops twice, and what is
    /// left of that along the way is what the bound says, to the millimetre.
    #[test]
    fn platforms_between_walls_force_every_rise_and_drop() {
        let map = GridMap::from_decl(&scenario("platforms").unwrap(), &|p| std::fs::read(p)).unwrap();
        let b = bound_on(&map, [4.5, 2.5]);
        for (x, z, rest) in [(0.5, 0, 160), (1.66, 40, 120), (2.49, 80, 80), (3.17, 40, 40), (3.85, 0, 0)] {
            assert_eq!(b.rest_mm(x, 2.45, z), rest, "support at x = {x} m, z = {z} mm");
        }
        // A goal on the top platform: up twice, nothing after.
        let top = bound_on(&map, [2.5, 2.5]);
        assert_eq!(top.rest_mm(0.5, 2.45, 0), 80);
        assert_eq!(top.rest_mm(3.85, 2.45, 0), 80);
        assert_eq!(top.rest_mm(2.49, 2.45, 80), 0);
    }

    /// Platforms a route can walk round, or step across within a stride, force nothing; nor
    /// does a map of one height.
    #[test]
    fn avoidable_platforms_force_nothing() {
        let platform = |cx: f64, sx: f64, sy: f64| Feature {
            kind: FeatureKind::Platform { center: [cx, 2.5], size: [sx, sy], yaw: 0.0, height: 0.04 },
            span: Default::default(),
        };
        let decl = |features| map_decl("m", [5.0, 5.0], 0.01, features);
        let from = |d| GridMap::from_decl(&d, &|p| std::fs::read(p)).unwrap();
        // Round it: 1.2 m long in a 5 m map.
        let round = from(decl(vec![platform(2.5, 0.6, 1.2)]));
        assert_eq!(bound_on(&round, [4.5, 2.5]).rest_mm(0.5, 2.5, 0), 0);
        // Across it: wall to wall, but narrower than the floor on either side grown by half a
        // swing (and the coarse cells' slack).
        let narrow = from(decl(vec![platform(2.5, 0.3, 5.0)]));
        assert_eq!(bound_on(&narrow, [4.5, 2.5]).rest_mm(0.5, 2.5, 0), 0);
        // Wider than that, it must be climbed and left.
        let wide = from(decl(vec![platform(2.5, 0.8, 5.0)]));
        assert_eq!(bound_on(&wide, [4.5, 2.5]).rest_mm(0.5, 2.5, 0), 80);
        let flat = from(decl(vec![]));
        assert!(bound_on(&flat, [4.5, 2.5]).rest.is_empty());
    }

    /// A map of more heights than the table keeps gets no bound rather than a wrong one.
    #[test]
    fn too_many_heights_give_no_bound() {
        let steps = (0..MAX_LEVELS)
            .map(|i| Feature {
                kind: FeatureKind::Platform {
                    center: [1.0 + 0.2 * i as f64, 2.5],
                    size: [0.2, 5.0],
                    yaw: 0.0,
                    height: 0.01 * (i + 1) as f64,
                },
                span: Default::default(),
            })
            .collect();
        let map = GridMap::from_decl(&map_decl("m", [5.0, 5.0], 0.01, steps), &|p| std::fs::read(p)).unwrap();
        assert_eq!(standable_levels(&map).len(), MAX_LEVELS + 1);
        assert_eq!(bound_on(&map, [4.5, 2.5]).rest_mm(0.5, 2.5, 0), 0);
    }
}
