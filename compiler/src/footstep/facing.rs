//! The facing bound: a lower bound on the step, stride and turn costs still to pay that knows
//! which way the support faces relative to the goal, anywhere on the map.
//!
//! The distance bounds of [`super::search`] charge the remaining distance as if every step went
//! straight for the goal; a stance that faces away first has to turn (or step sideways), and
//! turning steps make little headway. Let `u` be the unit vector from the stance midpoint `m`
//! toward the goal, `D` their distance, and `λ` twice the stride rate (the step and stride cost
//! per metre of midpoint headway on T_a's straight walk: a step moves the midpoint by half its
//! swing). Every step costs `c ≥ λ·π` where `π` is its midpoint headway along `u`, so the
//! remaining cost is `Σ c = λ·Σ π + Σ (c − λ·π)`, with `Σ π ≥ D − tolerance` (the last midpoint
//! lies within the goal tolerance) and `Σ (c − λ·π)` at least the cheapest such sum over any step
//! sequence on an empty floor from the support's heading relative to `u` to the goal stance's.
//! That minimum is tabulated: a backward Dijkstra over (support side, heading bin relative to
//! `u`, placement that put the support down) for each end heading bin, with every edge weight
//! non-negative. The headway of a step is bounded over the heading bin's width and over every
//! lattice rounding of its two placements (the exact lattice offsets at every absolute heading),
//! so the table never over-estimates, on any map.
//!
//! Cost: `2 · bins · placements²` edge weights (each the least over `bins` lattice headings),
//! then `bins` Dijkstras over `2 · bins · placements` states: ~1.6 M relaxations, once per
//! model (beside the approach table).

use super::model::TransitionModel;
use super::params::StepCosts;
use super::search::{Goal, wrap};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

#[derive(Clone, Debug)]
pub struct FacingBound {
    bins: usize,
    places: usize,
    bin: f64,
    /// Step and stride cost per metre of midpoint headway.
    lambda: f64,
    /// `[end bin][support left][heading bin][prev]`: the least `Σ (c − λ·π)` to a goal stance
    /// whose heading bin (relative to `u`) is `end bin`; `u32::MAX` where none.
    rest: Vec<u32>,
}

impl FacingBound {
    pub fn new(model: &TransitionModel, costs: &StepCosts) -> FacingBound {
        let bins = model.heading_bins as usize;
        let places = model.placements.len();
        let bin = model.bin_angle();
        let free = model.free_swing();
        let lambda = 2.0 * costs.stride_rate(free);
        let states = 2 * bins * places;
        let state = |left: bool, k: usize, prev: usize| (usize::from(left) * bins + k) * places + prev;
        // weight[state * places + next]: the least `c − λ·π` of the step `next` from `state`
        // (support side and heading bin relative to `u`, `prev`), over the bin's width and
        // every absolute lattice heading of the support's predecessor.
        let mut weight = vec![u32::MAX; states * places];
        // u's angle in the lattice frame lies within half a bin of `j·bin`, `j` the support's
        // absolute heading bin minus its bin relative to u: a swing (x, y) projects on it by at
        // most its length if its angle is within half a bin of `j·bin`, else by its projection
        // on the nearer edge, `cos(a − bin/2)` of its length with `a` its angle off `j·bin`.
        let (half_cos, half_sin) = ((bin / 2.0).cos(), (bin / 2.0).sin());
        let axes: Vec<(f64, f64)> = (0..bins).map(|j| ((j as f64 * bin).cos(), (j as f64 * bin).sin())).collect();
        let mut least = vec![f64::INFINITY; bins];
        for left in [true, false] {
            for prev in 0..places {
                for next in 0..places {
                    let dk = model.yaw_bins(!left, next);
                    let step_turn = (costs.step + costs.turn * dk.unsigned_abs()) as f64;
                    least.fill(f64::INFINITY);
                    for kg in 0..bins as i32 {
                        let (ax, ay) = model.offset(left, kg as u32, prev);
                        let ks = (kg + model.yaw_bins(left, prev)).rem_euclid(bins as i32) as usize;
                        let (bx, by) = model.offset(!left, ks as u32, next);
                        let (x, y) = ((ax + bx) as f64 * model.position, (ay + by) as f64 * model.position);
                        let r = x.hypot(y);
                        let base = step_turn + costs.stride(r, free) as f64;
                        for (j, &(c, s)) in axes.iter().enumerate() {
                            let along = x * c + y * s;
                            let projection = if along >= r * half_cos {
                                r
                            } else {
                                along * half_cos + (y * c - x * s).abs() * half_sin
                            };
                            let k = (ks + bins - j) % bins;
                            least[k] = least[k].min(base - lambda * projection / 2.0);
                        }
                    }
                    for (k, &w) in least.iter().enumerate() {
                        // Non-negative by the stride cost (c ≥ λ·π); the floor keeps a bound.
                        weight[state(left, k, prev) * places + next] = w.max(0.0).floor() as u32;
                    }
                }
            }
        }
        let mut rest = vec![u32::MAX; bins * states];
        let mut heap = BinaryHeap::new();
        for end in 0..bins {
            let table = &mut rest[end * states..(end + 1) * states];
            // The last step: feet together, landing at heading bin `end`.
            for left in [true, false] {
                let dk = model.yaw_bins(!left, model.together);
                let k = (end as i32 - dk).rem_euclid(bins as i32) as usize;
                for prev in 0..places {
                    let s = state(left, k, prev);
                    let w = weight[s * places + model.together];
                    if w < table[s] {
                        table[s] = w;
                        heap.push(Reverse((w, s as u32)));
                    }
                }
            }
            // Backward: state (left', k', next) is reached from (!left', k' − dk, any prev).
            while let Some(Reverse((c, s))) = heap.pop() {
                let s = s as usize;
                if c > table[s] {
                    continue;
                }
                let (left_to, k_to, next) = (s / (bins * places) == 1, (s / places) % bins, s % places);
                let left = !left_to;
                let dk = model.yaw_bins(left_to, next);
                let k = (k_to as i32 - dk).rem_euclid(bins as i32) as usize;
                for prev in 0..places {
                    let from = state(left, k, prev);
                    let nc = c.saturating_add(weight[from * places + next]);
                    if nc < table[from] {
                        table[from] = nc;
                        heap.push(Reverse((nc, from as u32)));
                    }
                }
            }
        }
        FacingBound { bins, places, bin, lambda, rest }
    }

    /// Stands in until the real bound is built (never asked).
    pub(super) fn placeholder() -> FacingBound {
        FacingBound { bins: 1, places: 1, bin: std::f64::consts::TAU, lambda: 0.0, rest: vec![u32::MAX; 2] }
    }

    /// The bound for a support `left` (or right) at heading `yaw` put down by placement `prev`,
    /// with the stance midpoint at `mid`, toward the goal region `goal`.
    #[inline]
    pub fn lower_bound(&self, left: bool, yaw: f64, prev: usize, mid: [f64; 2], goal: &Goal) -> u32 {
        let (tolerance, yaw_tolerance, goal) = (goal.tolerance, goal.yaw_tolerance, goal.pose);
        let (dx, dy) = (goal.x - mid[0], goal.y - mid[1]);
        let toward = crate::robot::fastmath::atan2(dy, dx);
        let bins = self.bins as i32;
        let k = ((wrap(yaw - toward) / self.bin).round() as i32).rem_euclid(bins);
        let states = 2 * self.bins * self.places;
        let at = (usize::from(left) * self.bins + k as usize) * self.places + prev;
        // The turns m (bins) that end within the yaw tolerance of the goal's heading.
        let to_goal = (wrap(goal.yaw - yaw) / self.bin).round() as i32;
        let spread = (yaw_tolerance / self.bin).ceil() as i32 + 1;
        let mut rest = u32::MAX;
        for m in to_goal - spread..=to_goal + spread {
            if wrap(yaw + m as f64 * self.bin - goal.yaw).abs() <= yaw_tolerance + 1e-9 {
                let end = (k + m).rem_euclid(bins) as usize;
                rest = rest.min(self.rest[end * states + at]);
            }
        }
        if rest == u32::MAX {
            return 0;
        }
        let headway = (self.lambda * (dx.hypot(dy) - tolerance)).floor();
        (headway + rest as f64).max(0.0) as u32
    }

    pub fn memory_bytes(&self) -> usize {
        self.rest.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use language::ir::Pose2;

    /// Facing the goal 3 m ahead the bound is the headway's cost and little more; facing away
    /// it adds the turning round, whichever way the goal faces.
    #[test]
    fn facing_away_costs_the_turn_round() {
        let model = TransitionModel::stdlib("thbip2").unwrap();
        let costs = crate::footstep::PlanOptions::default().costs;
        let bound = FacingBound::new(&model, &costs);
        let step = model.placements.iter().position(|p| p.name == "step").unwrap();
        let goal = |yaw| Goal { pose: Pose2 { x: 3.0, y: 0.0, yaw }, tolerance: 0.04, yaw_tolerance: 0.1 };
        let at = |yaw, goal_yaw| bound.lower_bound(false, yaw, step, [0.0, 0.0], &goal(goal_yaw)) as f64;
        let headway = bound.lambda * (3.0 - 0.04);
        let toward = at(0.0, 0.0);
        assert!(toward >= headway - 1.0 && toward < headway + costs.step as f64, "{toward} against {headway}");
        let away = at(std::f64::consts::PI, 0.0);
        assert!(away > toward + 4.0 * costs.step as f64, "{away} against {toward}");
        // Facing away from a goal that faces back: turn round once, or walk backwards.
        let back = at(std::f64::consts::PI, std::f64::consts::PI);
        assert!(back > toward && back < away, "{back}");
    }
}
