//! RRT in footstep space, for narrow passages and local minima.
//!
//! The tree grows over the same footstep graph as A* (same lattice, validity and all of T_d plus
//! the step-change placements): a target is drawn (the goal with probability `GOAL_BIAS`, else a
//! uniform point over the map), the tree node whose support foot is nearest to it is extended by
//! up to `EXTEND_STEPS` greedy steps toward it (each the valid successor landing closest to the
//! target, if it gets closer). A node that comes within `CONNECT_RADIUS` of the goal tries to
//! finish with a small A* (ε = 2, `CONNECT_EXPANSIONS`) that lands the feet side by side in the
//! goal region. Random numbers come from SplitMix64 with a fixed seed; nearest-node ties go to
//! the older node: the same input gives the same plan.

use super::heuristic::DistanceToGoal;
use super::params::PlanOptions;
use super::search::{Graph, Limits, NONE, Stop, ara_star};
use crate::plan::Foothold;
use std::time::Instant;

const GOAL_BIAS: f64 = 0.2;
const EXTEND_STEPS: usize = 12;
const CONNECT_RADIUS: f64 = 0.6;
const CONNECT_EXPANSIONS: u64 = 3_000;

/// SplitMix64.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub struct RrtResult {
    /// Footholds placed (with swing heights), start excluded, if the goal was reached.
    pub path: Option<Vec<(Foothold, f64)>>,
    pub cost: u64,
    /// Expansions spent (tree growth plus the connecting searches).
    pub expansions: u64,
    pub stop: Stop,
    /// The tree node nearest the goal (by the heuristic), for partial plans.
    pub closest: Vec<(Foothold, f64)>,
    /// Support positions of the tree (for pictures).
    pub explored: Vec<[f64; 2]>,
}

/// Grow the tree from `roots` until the goal is reached or the limits stop it. `bounds` is the
/// sampling box `[x0, y0, x1, y1]`.
pub fn rrt(graph: &mut Graph, roots: &[u32], limits: Limits, seed: u64, bounds: [f64; 4], t0: Instant) -> RrtResult {
    let mut rng = Rng::new(seed);
    let mut in_tree = vec![false; graph.nodes.len()];
    let mut tree: Vec<u32> = Vec::new();
    for &r in roots {
        graph.nodes[r as usize].g = 0;
        in_tree[r as usize] = true;
        tree.push(r);
    }
    let goal = graph.goal.pose;
    let mut succ = Vec::new();
    let mut connect_spent = 0u64;
    let mut closest = roots.first().copied().unwrap_or(0);
    let mut tried_connect: Vec<bool> = Vec::new();
    let stop = loop {
        if graph.expansions + connect_spent >= limits.max_expansions {
            break Stop::Budget;
        }
        if let Some((start, secs)) = limits.wall
            && start.elapsed().as_secs_f64() > secs
        {
            break Stop::Budget;
        }
        let target = if rng.unit() < GOAL_BIAS {
            [goal.x, goal.y]
        } else {
            [bounds[0] + rng.unit() * (bounds[2] - bounds[0]), bounds[1] + rng.unit() * (bounds[3] - bounds[1])]
        };
        let dist = |g: &Graph, id: u32| {
            let h = &g.nodes[id as usize].hold;
            (h.x - target[0]).hypot(h.y - target[1])
        };
        let mut cur = tree[0];
        let mut best = f64::INFINITY;
        for &id in &tree {
            let d = dist(graph, id);
            if d < best {
                best = d;
                cur = id;
            }
        }
        for _ in 0..EXTEND_STEPS {
            graph.successors(cur, &mut succ);
            if in_tree.len() < graph.nodes.len() {
                in_tree.resize(graph.nodes.len(), false);
            }
            let here = dist(graph, cur);
            let mut pick: Option<(f64, u32, u64)> = None;
            for &(s, c) in &succ {
                if in_tree[s as usize] {
                    continue;
                }
                let d = dist(graph, s);
                if d < here && pick.is_none_or(|(bd, _, _)| d < bd) {
                    pick = Some((d, s, c));
                }
            }
            let Some((_, s, c)) = pick else { break };
            let g = graph.nodes[cur as usize].g + c;
            let n = &mut graph.nodes[s as usize];
            n.parent = cur;
            n.g = g;
            in_tree[s as usize] = true;
            tree.push(s);
            if n.h < graph.nodes[closest as usize].h {
                closest = s;
            }
            if graph.nodes[s as usize].goal {
                let path = graph.path(s);
                let explored =
                    tree.iter().map(|&id| [graph.nodes[id as usize].hold.x, graph.nodes[id as usize].hold.y]).collect();
                return RrtResult {
                    path: Some(path.clone()),
                    cost: g,
                    expansions: graph.expansions + connect_spent,
                    stop: Stop::Optimal,
                    closest: path,
                    explored,
                };
            }
            let hold = graph.nodes[s as usize].hold;
            if tried_connect.len() < graph.nodes.len() {
                tried_connect.resize(graph.nodes.len(), false);
            }
            if (hold.x - goal.x).hypot(hold.y - goal.y) <= CONNECT_RADIUS && !tried_connect[s as usize] {
                tried_connect[s as usize] = true;
                let other = graph.other_foot(s);
                let (found, spent) = connect(graph, hold, other, t0);
                connect_spent += spent;
                if let Some((tail, tail_cost)) = found {
                    let mut path = graph.path(s);
                    path.extend(tail);
                    let explored = tree
                        .iter()
                        .map(|&id| [graph.nodes[id as usize].hold.x, graph.nodes[id as usize].hold.y])
                        .collect();
                    return RrtResult {
                        path: Some(path.clone()),
                        cost: g + tail_cost,
                        expansions: graph.expansions + connect_spent,
                        stop: Stop::Optimal,
                        closest: path,
                        explored,
                    };
                }
            }
            cur = s;
        }
    };
    let explored = tree.iter().map(|&id| [graph.nodes[id as usize].hold.x, graph.nodes[id as usize].hold.y]).collect();
    RrtResult {
        path: None,
        cost: 0,
        expansions: graph.expansions + connect_spent,
        stop,
        closest: if graph.nodes[closest as usize].parent == NONE { Vec::new() } else { graph.path(closest) },
        explored,
    }
}

/// Footholds with their swing heights, and the path cost.
type Tail = (Vec<(Foothold, f64)>, u64);

/// A small weighted A* from one tree node into the goal region.
fn connect(graph: &Graph, support: Foothold, other: Foothold, t0: Instant) -> (Option<Tail>, u64) {
    let options = PlanOptions { initial_epsilon: 2.0, epsilon_step: 0.0, ..graph.options.clone() };
    let heuristic: &DistanceToGoal = graph.heuristic;
    let mut local = Graph::new(graph.terrain, graph.params, graph.model, &options, heuristic, graph.goal);
    let Ok(root) = local.add_root(support, other) else { return (None, 0) };
    let limits = Limits { max_expansions: CONNECT_EXPANSIONS, wall: None, stagnation: None };
    let r = ara_star(&mut local, &[root], limits, t0);
    let spent = local.expansions;
    match r.goal {
        Some(id) => (Some((local.path(id), local.nodes[id as usize].g)), spent),
        None => (None, spent),
    }
}
