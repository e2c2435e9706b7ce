//! Polishing a plan's finish.
//!
//! An anytime A* stopped by its budget, and the RRT, often reach the goal region facing the
//! wrong way or beside it, and finish with a run of backward and sideways shuffle steps. Near
//! the goal the approach table ([`super::approach`]) bounds the heuristic with the turning and
//! sideways steps still to come, so a search from the plan's first stance within [`RADIUS`] of
//! the goal finds a cheaper finish in a few thousand expansions where there is one. It replaces
//! the plan's own finish only when it costs less; the steps before that stance stay. The search's
//! ε bound rests on a lower bound that holds for every plan, so it scales with the lower cost.

use super::params::PlanOptions;
use super::search::{Graph, Limits, ara_star};
use crate::plan::Foothold;
use language::ir::Foot;
use std::time::Instant;

/// The finish is planned again from the first stance whose midpoint is this close to the goal
/// (m): inside the approach table's square ([`super::approach::RADIUS`] = 1.2 m).
pub const RADIUS: f64 = 1.0;
/// Most expansions the polish spends (a navigate gives it a twentieth of its budget at most).
pub const EXPANSIONS: u64 = 4_000;
/// ε of the polish's first round, lowered by 0.5 per round to 1.
const EPSILON: f64 = 2.0;

/// What a polish did: expansions spent, and the plan cost before and after (equal when the
/// plan was kept).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polished {
    pub spent: u64,
    pub cost_before: u64,
    pub cost_after: u64,
}

/// Plan the finish of `steps` (placed after the stance `start` = [left, right]) again from its
/// first stance within [`RADIUS`] of `graph`'s goal, with at most `budget` expansions; replace
/// the finish when the new one is cheaper. `graph` is the navigate's (its map, model, options,
/// heuristic and goal region).
pub fn polish_finish(
    graph: &Graph,
    start: [Foothold; 2],
    steps: &mut Vec<(Foothold, f64)>,
    budget: u64,
    t0: Instant,
) -> Polished {
    // The stance before each step ([left, right]) and what the step costs.
    let side = |h: &Foothold| usize::from(h.foot == Foot::Right);
    let mut stance = start;
    let (mut stances, mut costs) = (Vec::with_capacity(steps.len() + 1), Vec::with_capacity(steps.len()));
    for (h, _) in steps.iter() {
        let s = side(h);
        stances.push(stance);
        costs.push(graph.step_cost(&stance[1 - s], &stance[s], h) as u64);
        stance[s] = *h;
    }
    stances.push(stance);
    let total: u64 = costs.iter().sum();
    let kept = Polished { spent: 0, cost_before: total, cost_after: total };
    let goal = graph.goal.pose;
    let near = |[l, r]: &[Foothold; 2]| ((l.x + r.x) / 2.0 - goal.x).hypot((l.y + r.y) / 2.0 - goal.y) <= RADIUS;
    // A finish of one step (into the goal region) has nothing to gain.
    let Some(k) = stances.iter().position(near).filter(|&k| k + 1 < steps.len()) else { return kept };
    if budget == 0 {
        return kept;
    }
    let options = PlanOptions { initial_epsilon: EPSILON, epsilon_step: 0.5, ..graph.options.clone() };
    let mut local = graph.with_goal(&options, graph.heuristic, graph.goal).with_approach_on();
    // The search alternates feet: after a step its foot supports; at the start either may.
    let [l, r] = stances[k];
    let roots: Vec<(Foothold, Foothold)> = match k {
        0 => vec![(r, l), (l, r)],
        _ => {
            let placed = steps[k - 1].0;
            vec![(placed, stances[k][1 - side(&placed)])]
        }
    };
    let roots: Vec<u32> = roots.into_iter().filter_map(|(s, o)| local.add_root(s, o).ok()).collect();
    let limits = Limits { max_expansions: budget, wall: None, stagnation: None, first_plan: false };
    let r = ara_star(&mut local, &roots, limits, t0);
    let spent = local.expansions;
    let old_finish: u64 = costs[k..].iter().sum();
    match r.goal {
        Some(id) if (local.nodes[id as usize].g as u64) < old_finish => {
            let new_finish = local.nodes[id as usize].g as u64;
            steps.truncate(k);
            // Headings as the navigate's own lattice writes them: the start's plus whole bins
            // below a turn (the local root's frame may add a turn).
            let (bin, bins) = (graph.model.bin_angle(), graph.model.heading_bins as i64);
            let on_lattice = |yaw: f64| {
                let k = ((yaw - start[0].yaw) / bin).round() as i64;
                start[0].yaw + k.rem_euclid(bins) as f64 * bin
            };
            steps
                .extend(local.path(id).into_iter().map(|(h, swing)| (Foothold { yaw: on_lattice(h.yaw), ..h }, swing)));
            Polished { spent, cost_before: total, cost_after: total - old_finish + new_finish }
        }
        _ => Polished { spent, ..kept },
    }
}
