//! Why a `navigate` found no plan: name the blocking constraint.
//!
//! Run after a search ran out of states, or out of budget without a plan (a definite blocker
//! then beats blaming the deadline). On the map's cells, starting at the start stance:
//! 1. a flood fill over standable cells whose neighbours differ by at most the step height
//!    (crossing obstacles no higher than the step-over height). If the goal is not reached but
//!    is reached once any rise is allowed, the lowest rise on the fill's border is the blocker
//!    (E0405);
//! 2. otherwise (or if even that fails) the widest way from start to goal (a max-bottleneck path
//!    over the distance transform of impassable cells) is compared with the narrowest footprint
//!    of the stance (`min(sole length, stance width + sole width) + 2 × clearance`, E0406);
//! 3. else the search failed for a finer reason: E0408 with the rejection counts.
//!
//! The fill climbs the step height plus the map's flatness tolerance, as a foothold's height
//! may sit that far above its cells. Out of budget after refusing steps for their rise, a fill
//! that climbs the step height alone looks again (a start on a platform a few millimetres too
//! high to step off).
//!
//! Cost: O(cells · log cells), paid only on failure.

use super::params::FootstepParams;
use super::search::RejectStats;
use crate::world::terrain::{Terrain, distance_transform};
use crate::world::{CellKind, GridMap};
use language::{Diagnostic, Span};
use std::collections::{BinaryHeap, VecDeque};

pub enum Blocker {
    Rise { rise: f64, at: [f64; 2] },
    Passage { width: f64, needed: f64, at: Option<[f64; 2]> },
    Other,
}

fn passable(map: &GridMap, i: usize, base: i16, step_over_mm: i32) -> bool {
    match map.kind[i] {
        CellKind::Standable => true,
        CellKind::Obstacle => (map.height_mm[i] as i32) <= base as i32 + step_over_mm,
        CellKind::Unknown => false,
    }
}

/// The 4-neighbours of cell `i` on `map`.
fn neighbours(map: &GridMap, i: usize) -> impl Iterator<Item = usize> {
    let (ix, iy) = (i % map.nx, i / map.nx);
    [
        (ix > 0).then(|| i - 1),
        (ix + 1 < map.nx).then(|| i + 1),
        (iy > 0).then(|| i - map.nx),
        (iy + 1 < map.ny).then(|| i + map.nx),
    ]
    .into_iter()
    .flatten()
}

/// Flood fill from `start`: cells reached, and for each the surface height it was reached at.
fn fill(map: &GridMap, start: usize, max_rise_mm: i32, step_over_mm: i32) -> Vec<Option<i16>> {
    let mut base = vec![None; map.nx * map.ny];
    let mut queue = VecDeque::new();
    base[start] = Some(map.height_mm[start]);
    queue.push_back(start);
    while let Some(i) = queue.pop_front() {
        let b = base[i].unwrap_or(0);
        for j in neighbours(map, i) {
            if base[j].is_some() || !passable(map, j, b, step_over_mm) {
                continue;
            }
            let nb = if map.kind[j] == CellKind::Standable {
                let h = map.height_mm[j];
                if (h as i32 - b as i32).abs() > max_rise_mm {
                    continue;
                }
                h
            } else {
                b
            };
            base[j] = Some(nb);
            queue.push_back(j);
        }
    }
    base
}

/// The highest obstacle above its surroundings a swing crosses (mm), with the map's tolerance.
fn step_over_mm(terrain: &Terrain, params: &FootstepParams) -> i32 {
    (params.step_over_height * 1000.0).round() as i32 + terrain.tol_mm as i32
}

/// The map cells of `start` and `goal`, if both lie on the map.
fn cells(map: &GridMap, start: [f64; 2], goal: [f64; 2]) -> Option<(usize, usize)> {
    let (s, g) = (map.cell_of(start[0], start[1])?, map.cell_of(goal[0], goal[1])?);
    Some((s.1 * map.nx + s.0, g.1 * map.nx + g.0))
}

/// The lowest rise on the border of the fill from cell `start` that climbs at most the step
/// height plus `slack_mm`, if that fill misses cell `goal` and one that climbs anything reaches
/// it.
fn lowest_rise_in_the_way(
    terrain: &Terrain,
    params: &FootstepParams,
    start: usize,
    goal: usize,
    slack_mm: i32,
) -> Option<Blocker> {
    let map = terrain.map;
    let max_rise_mm = (params.step_height * 1000.0).round() as i32 + slack_mm;
    let over_mm = step_over_mm(terrain, params);
    let limited = fill(map, start, max_rise_mm, over_mm);
    if limited[goal].is_some() {
        return None;
    }
    let free = fill(map, start, i32::MAX / 2, over_mm);
    free[goal]?;
    // The lowest rise, and of those the one nearest the goal: the way on toward it.
    let (gx, gy) = ((goal % map.nx) as i64, (goal / map.nx) as i64);
    let to_goal = |j: usize| ((j % map.nx) as i64 - gx).pow(2) + ((j / map.nx) as i64 - gy).pow(2);
    let mut best: Option<(i32, i64, usize)> = None;
    for i in 0..map.nx * map.ny {
        let Some(b) = limited[i] else { continue };
        for j in neighbours(map, i) {
            if limited[j].is_none() && free[j].is_some() && map.kind[j] == CellKind::Standable {
                let r = (map.height_mm[j] as i32 - b as i32).abs();
                let key = (r, to_goal(j), j);
                if r > max_rise_mm && best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
            }
        }
    }
    best.map(|(r, _, j)| {
        let (x, y) = map.cell_center(j % map.nx, j / map.nx);
        Blocker::Rise { rise: r as f64 / 1000.0, at: [x, y] }
    })
}

/// For a search that ran out of budget after refusing steps for their rise: the rise
/// [`find_blocker`] lets pass within the map's flatness tolerance but the planner does not (a
/// start on a 5.3 cm platform, with a 5.0 cm step height). The fill then climbs at most the step
/// height itself, as the search does between clean surfaces.
pub fn rise_past_step_height(
    terrain: &Terrain,
    params: &FootstepParams,
    start: [f64; 2],
    goal: [f64; 2],
) -> Option<Blocker> {
    let (si, gi) = cells(terrain.map, start, goal)?;
    lowest_rise_in_the_way(terrain, params, si, gi, 0)
}

pub fn find_blocker(terrain: &Terrain, params: &FootstepParams, start: [f64; 2], goal: [f64; 2]) -> Blocker {
    let map = terrain.map;
    let Some((si, gi)) = cells(map, start, goal) else { return Blocker::Other };
    if let Some(rise) = lowest_rise_in_the_way(terrain, params, si, gi, terrain.tol_mm as i32) {
        return rise;
    }
    let over_mm = step_over_mm(terrain, params);
    // Widest way: max-bottleneck path over the clearance from impassable cells.
    let seed: Vec<bool> = (0..map.nx * map.ny)
        .map(|i| {
            !(map.kind[i] == CellKind::Standable || passable(map, i, 0, over_mm) && map.kind[i] != CellKind::Unknown)
        })
        .collect();
    let dt = distance_transform(&seed, map.nx, map.ny);
    let needed = params.sole_length().min(params.stance_width + params.sole_width()) + 2.0 * params.clearance;
    let width_of = |i: usize| 2.0 * (dt[i] as f64).sqrt() * map.resolution;
    let mut best = vec![f64::NEG_INFINITY; map.nx * map.ny];
    let mut heap = BinaryHeap::new();
    let key = |w: f64| (w * 1e6) as i64;
    best[si] = width_of(si);
    heap.push((key(best[si]), std::cmp::Reverse(si)));
    let mut pinch: Vec<usize> = vec![usize::MAX; map.nx * map.ny];
    pinch[si] = si;
    while let Some((_, std::cmp::Reverse(i))) = heap.pop() {
        if i == gi {
            break;
        }
        let w = best[i];
        for j in neighbours(map, i) {
            if seed[j] {
                continue;
            }
            let wj = width_of(j);
            let nw = w.min(wj);
            if nw > best[j] {
                best[j] = nw;
                pinch[j] = if wj < w { j } else { pinch[i] };
                heap.push((key(nw), std::cmp::Reverse(j)));
            }
        }
    }
    if best[gi] == f64::NEG_INFINITY {
        return Blocker::Passage { width: 0.0, needed, at: None };
    }
    if best[gi] < needed {
        let p = pinch[gi];
        let at = (p != usize::MAX).then(|| {
            let (x, y) = map.cell_center(p % map.nx, p / map.nx);
            [x, y]
        });
        return Blocker::Passage { width: best[gi].max(0.0), needed, at };
    }
    Blocker::Other
}

/// The diagnostic for a search that ran out of states.
pub fn exhausted(
    terrain: &Terrain,
    params: &FootstepParams,
    start: [f64; 2],
    goal: [f64; 2],
    expansions: u64,
    rejects: &RejectStats,
    span: Span,
) -> Diagnostic {
    let blocker = if terrain.map.bounded { find_blocker(terrain, params, start, goal) } else { Blocker::Other };
    diagnostic(blocker, params, expansions, rejects, span)
}

/// The diagnostic naming `blocker`, for a search that expanded `expansions` states and refused
/// the steps counted in `rejects` (E0408 for [`Blocker::Other`]).
pub fn diagnostic(
    blocker: Blocker,
    params: &FootstepParams,
    expansions: u64,
    rejects: &RejectStats,
    span: Span,
) -> Diagnostic {
    match blocker {
        Blocker::Rise { rise, at } => Diagnostic::error(
            "E0405",
            format!(
                "no footstep plan: a rise of {:.1} cm at ({:.2} m, {:.2} m) is higher than the step height {:.1} cm",
                rise * 100.0,
                at[0],
                at[1],
                params.step_height * 100.0
            ),
            span,
            "the goal is only reachable over this rise",
        )
        .with_help("add stairs or a lower platform, or choose a goal on this level"),
        Blocker::Passage { width, needed, at } => {
            let where_ = at.map(|a| format!(" at ({:.2} m, {:.2} m)", a[0], a[1])).unwrap_or_default();
            let msg = if width <= 0.0 {
                "no footstep plan: obstacles close off the goal from the start completely".to_string()
            } else {
                format!(
                    "no footstep plan: no passage wider than the stance; the widest way narrows to {:.2} m{where_}, the robot needs {:.2} m",
                    width, needed
                )
            };
            Diagnostic::error("E0406", msg, span, "no passage to this goal")
                .with_help("widen the passage or choose another goal")
        }
        Blocker::Other => {
            let names = [
                "off map",
                "on obstacle",
                "uneven",
                "too close",
                "feet overlap",
                "rise",
                "swing blocked",
                "no height change",
            ];
            let mut parts: Vec<String> = Vec::new();
            for (i, n) in names.iter().enumerate() {
                if rejects.counts[i] > 0 {
                    parts.push(format!("{n}: {}", rejects.counts[i]));
                }
            }
            let mut d = Diagnostic::error(
                "E0408",
                format!("no footstep sequence reaches the goal ({expansions} footsteps expanded)"),
                span,
                "no plan for this goal",
            );
            let most = (0..8).max_by_key(|&i| (rejects.counts[i], std::cmp::Reverse(i)));
            let help = match most.and_then(|i| rejects.first[i].map(|r| r.describe(params))) {
                Some(why) => format!("steps were refused ({}); most often because {why}", parts.join(", ")),
                None => "the transition model cannot reach the goal region; widen the goal tolerance".into(),
            };
            d = d.with_help(help);
            d
        }
    }
}
