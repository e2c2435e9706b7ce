//! RRT in footstep space, for narrow passages and local minima.
//!
//! The tree's vertices are footstep states (support foot, swing foot) and its edges footstep
//! sequences of the same transition model as A* (same lattice, validity, dynamic calling and
//! step-change placements). Each iteration draws a target (the goal with probability
//! `GOAL_BIAS`, else a point in a narrow passage that the bridge test found (`BRIDGE_SHARE`),
//! else a uniform point of the map that a sole could stand on), picks the tree
//! vertex whose stance midpoint is nearest to it, steers toward it by at most `STEER` metres and
//! extends with a small weighted A* (ε = 3, `EXTEND_EXPANSIONS`, straight-line heuristic, any
//! heading, ordered by the open-floor guide toward the point in any heading, so a stance facing
//! away walks T_a's arc round) toward that point: the state it gets closest to becomes a new
//! vertex when it made progress. The local search turns and side-steps where a greedy step
//! could not, so the tree crosses a narrow gap once a target falls beyond it. A vertex whose extension added nothing
//! (no progress, or only a stance the tree already has) is set aside for later targets: pressed
//! against a wall, it would otherwise be the nearest vertex to every target beyond that wall and
//! spend a local search on each. A vertex within `CONNECT_RADIUS` of the
//! goal tries to finish with an A* over the navigate's own (geodesic) heuristic (ε = 2,
//! `CONNECT_EXPANSIONS`) that lands the feet side by side in the goal region.
//!
//! Random numbers come from SplitMix64 with a fixed seed; nearest-vertex ties go to the older
//! vertex: the same input gives the same plan. Every expansion of the local searches counts
//! against the navigate's budget.

use super::heuristic::DistanceToGoal;
use super::params::PlanOptions;
use super::search::{Goal, Graph, Limits, Stop, ara_star, wrap};
use crate::plan::Foothold;
use language::ir::Pose2;
use std::time::Instant;

const GOAL_BIAS: f64 = 0.3;
/// Farthest an extension aims from its vertex (m).
const STEER: f64 = 1.2;
/// The local search stops within this distance of its target (m).
const EXTEND_TOLERANCE: f64 = 0.1;
const EXTEND_EXPANSIONS: u64 = 300;
/// A new vertex must bring the stance this much closer to the target (m).
const MIN_PROGRESS: f64 = 0.05;
const CONNECT_RADIUS: f64 = 0.8;
const CONNECT_EXPANSIONS: u64 = 3_000;
/// Budget of the guided search that shortens a found route.
const REFINE_EXPANSIONS: u64 = 20_000;
/// ε of the guided search. 2 had the fewest expansions; with the stride bound (session 18) it
/// also ended at dearer plans than 1.5 (narrow 42 steps, cost 54.4 k, against 39 steps, 50.3 k
/// after 11.0 k expansions instead of 6.3 k; minimum 52 steps, 67.7 k, against 50, 64.5 k).
const REFINE_EPSILON: f64 = 1.5;
/// Half-width of the corridor around the RRT's route that guides it (m).
const REFINE_CORRIDOR: f64 = 0.35;
/// Failed extensions after which a vertex is no longer extended (until every vertex has
/// failed). Over 31 seeds, 1 with 300-expansion extensions had the fewest expansions to the
/// first plan on `narrow` and `minimum` (medians 7.8 k and 12.4 k; 2 or 3 failures, 200 or 400
/// expansions: up to 2× more; before, 43 k and 42 k, and 6 of 15 seeds failed on `narrow`).
const MAX_FAILED_EXTENSIONS: u8 = 1;
/// A reached stance this close to a vertex's (m, rad) is that vertex again.
const DUPLICATE: f64 = 0.03;
const DUPLICATE_YAW: f64 = 0.1;
/// Draws of a free target before falling back to the goal.
const TARGET_TRIES: usize = 16;
/// Share of the non-goal targets drawn from the narrow-passage points of the bridge test
/// ([`DistanceToGoal::narrow_passages`]); 0.5 beat 0.3 and 0.8 over 30 seeds on `narrow`
/// (median expansions to the first plan 10.7 k, 11.2 k, 21.0 k).
const BRIDGE_SHARE: f64 = 0.5;
const ROUTE_SLACK: f64 = 1.5;
const ROUTE_MARGIN: f64 = 0.5;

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
    /// Expansions spent and seconds since the navigate began when the tree first reached the
    /// goal (before the refinement).
    pub first_plan: Option<(u64, f64)>,
    /// Expansions spent (all local and connecting searches).
    pub expansions: u64,
    pub stop: Stop,
    /// The path to the tree vertex nearest the goal (by the geodesic bound), for partial plans.
    pub closest: Vec<(Foothold, f64)>,
    /// Stance midpoints of the tree's vertices (for pictures).
    pub explored: Vec<[f64; 2]>,
}

/// A tree vertex: a footstep state and the steps from its parent vertex.
struct Vertex {
    support: Foothold,
    other: Foothold,
    parent: usize,
    steps: Vec<(Foothold, f64)>,
    cost: u64,
}

impl Vertex {
    fn mid(&self) -> [f64; 2] {
        [(self.support.x + self.other.x) / 2.0, (self.support.y + self.other.y) / 2.0]
    }
}

/// Grow the tree from the start stance until the goal is reached or the limits stop it.
/// `graph` supplies the map, model and goal (its nodes are not used); `roots` are its start
/// states (support, swing foot pairs); `bounds` is the sampling box `[x0, y0, x1, y1]`.
pub fn rrt(graph: &mut Graph, roots: &[u32], limits: Limits, seed: u64, bounds: [f64; 4], t0: Instant) -> RrtResult {
    let mut rng = Rng::new(seed);
    // Uniform targets almost never fall inside a narrow gap; these do, so an extension aims into
    // the gap instead of at the wall beside it.
    let narrow = graph.heuristic.narrow_passages(graph.terrain);
    let narrow = passages_on_route(graph.heuristic, &narrow, [graph.hold(roots[0]), graph.other_foot(roots[0])]);
    let mut tree: Vec<Vertex> = roots
        .iter()
        .map(|&r| Vertex {
            support: graph.hold(r),
            other: graph.other_foot(r),
            parent: usize::MAX,
            steps: vec![],
            cost: 0,
        })
        .collect();
    let goal = graph.goal.pose;
    let mut spent = 0u64;
    let mut closest = 0usize;
    let mut closest_d = f64::INFINITY;
    let mut tried_connect: Vec<bool> = vec![false; tree.len()];
    // Extensions from each vertex that added nothing: a vertex pressed against an obstacle
    // stops being picked (`MAX_FAILED_EXTENSIONS`), instead of spending a local search on every target
    // beyond that obstacle.
    let mut failed: Vec<u8> = vec![0; tree.len()];
    let mut result: Option<(usize, Tail)> = None;
    let extend_options = PlanOptions { initial_epsilon: 3.0, epsilon_step: 0.0, ..graph.options.clone() };
    // Vertices to try connecting from: the roots first.
    let mut pending: Vec<usize> = (0..tree.len()).collect();
    let stop = 'grow: loop {
        for v in pending.drain(..) {
            let d = geodesic(graph.heuristic, tree[v].mid());
            if d < closest_d {
                closest_d = d;
                closest = v;
            }
            let m = tree[v].mid();
            if !tried_connect[v] && (m[0] - goal.x).hypot(m[1] - goal.y) <= CONNECT_RADIUS {
                tried_connect[v] = true;
                let budget = CONNECT_EXPANSIONS.min(limits.max_expansions.saturating_sub(spent));
                let (found, n) = connect(graph, tree[v].support, tree[v].other, budget, t0);
                spent += n;
                if let Some((tail, tail_cost)) = found {
                    result = Some((v, (tail, tail_cost)));
                    break 'grow Stop::Optimal;
                }
            }
        }
        if spent >= limits.max_expansions {
            break Stop::Budget;
        }
        if let Some((start, secs)) = limits.wall
            && start.elapsed().as_secs_f64() > secs
        {
            break Stop::Budget;
        }
        let target = sample(graph, &mut rng, bounds, &narrow, [goal.x, goal.y]);
        let mut near = 0usize;
        let mut best = f64::INFINITY;
        for (i, v) in tree.iter().enumerate() {
            if failed[i] >= MAX_FAILED_EXTENSIONS {
                continue;
            }
            let m = v.mid();
            let d = (m[0] - target[0]).hypot(m[1] - target[1]);
            if d < best {
                best = d;
                near = i;
            }
        }
        if !best.is_finite() {
            // Every vertex has failed: give them all another chance.
            failed.iter_mut().for_each(|f| *f = 0);
            continue;
        }
        let m = tree[near].mid();
        let scale = if best > STEER { STEER / best } else { 1.0 };
        let aim = [m[0] + (target[0] - m[0]) * scale, m[1] + (target[1] - m[1]) * scale];
        let budget = EXTEND_EXPANSIONS.min(limits.max_expansions - spent);
        let (reached, n) = extend(graph, &extend_options, &tree[near], aim, budget, t0);
        spent += n;
        let mut grew = false;
        if let Some(mut v) = reached {
            v.parent = near;
            v.cost += tree[near].cost;
            let progress = (m[0] - aim[0]).hypot(m[1] - aim[1]) - (v.mid()[0] - aim[0]).hypot(v.mid()[1] - aim[1]);
            let known = tree.iter().any(|u| {
                let (a, b) = (u.mid(), v.mid());
                (a[0] - b[0]).hypot(a[1] - b[1]) < DUPLICATE
                    && wrap(u.support.yaw - v.support.yaw).abs() < DUPLICATE_YAW
            });
            if progress >= MIN_PROGRESS && !known {
                tree.push(v);
                tried_connect.push(false);
                failed.push(0);
                pending.push(tree.len() - 1);
                grew = true;
            }
        }
        if !grew {
            failed[near] = failed[near].saturating_add(1);
        }
    };
    let explored = tree.iter().map(Vertex::mid).collect();
    let path_to = |v: usize| {
        let mut chain = Vec::new();
        let mut cur = v;
        while cur != usize::MAX {
            chain.push(cur);
            cur = tree[cur].parent;
        }
        chain.iter().rev().flat_map(|&i| tree[i].steps.iter().copied()).collect::<Vec<_>>()
    };
    match result {
        Some((v, (tail, tail_cost))) => {
            let mut path = path_to(v);
            path.extend(tail);
            let mut cost = tree[v].cost + tail_cost;
            let first_plan = Some((spent, t0.elapsed().as_secs_f64()));
            let budget = REFINE_EXPANSIONS.min(limits.max_expansions.saturating_sub(spent));
            let (better, n) = refine(graph, &path, budget, t0);
            spent += n;
            if let Some((p, c)) = better
                && c < cost
            {
                path = p;
                cost = c;
            }
            RrtResult { path: Some(path.clone()), cost, first_plan, expansions: spent, stop, closest: path, explored }
        }
        None => RrtResult {
            path: None,
            cost: 0,
            first_plan: None,
            expansions: spent,
            stop,
            closest: path_to(closest),
            explored,
        },
    }
}

/// The geodesic lower bound from a stance midpoint to the goal (∞ where unreachable).
fn geodesic(h: &DistanceToGoal, p: [f64; 2]) -> f64 {
    h.lower_bound(p[0], p[1])
}

/// A target: the goal with probability [`GOAL_BIAS`], else (by [`BRIDGE_SHARE`]) one of the
/// `narrow` passage points, else a uniform point of `bounds` where the navigate's heuristic
/// says a foot can reach the goal (tried [`TARGET_TRIES`] times).
fn sample(graph: &Graph, rng: &mut Rng, bounds: [f64; 4], narrow: &[[f64; 2]], goal: [f64; 2]) -> [f64; 2] {
    if rng.unit() < GOAL_BIAS {
        return goal;
    }
    if !narrow.is_empty() && rng.unit() < BRIDGE_SHARE {
        return narrow[((rng.unit() * narrow.len() as f64) as usize).min(narrow.len() - 1)];
    }
    for _ in 0..TARGET_TRIES {
        let p = [bounds[0] + rng.unit() * (bounds[2] - bounds[0]), bounds[1] + rng.unit() * (bounds[3] - bounds[1])];
        if graph.terrain.flat_window(p[0], p[1]).is_some() && graph.heuristic.lower_bound(p[0], p[1]).is_finite() {
            return p;
        }
    }
    goal
}

/// The passage points on a route from the stance `[a, b]` at most `ROUTE_SLACK` times (plus
/// `ROUTE_MARGIN`) as long as the geodesic bound from there: a passage between a box and the far
/// edge of the map would otherwise draw the tree away from the goal as strongly as the one it
/// must go through (a random campaign, seed 99, lost 4 of 400 navigations to the deadline so).
pub fn passages_on_route(h: &DistanceToGoal, points: &[[f64; 2]], [a, b]: [Foothold; 2]) -> Vec<[f64; 2]> {
    let start = [(a.x + b.x) / 2.0, (a.y + b.y) / 2.0];
    let direct = geodesic(h, start);
    let slack = ROUTE_SLACK * direct + ROUTE_MARGIN;
    points.iter().copied().filter(|p| (p[0] - start[0]).hypot(p[1] - start[1]) + geodesic(h, *p) <= slack).collect()
}

/// Footholds with their swing heights, and the path cost.
type Tail = (Vec<(Foothold, f64)>, u64);

/// A small weighted A* from vertex `from` toward `aim` (any heading, straight-line heuristic,
/// ordered by the open-floor guide toward `aim` where the navigate has an approach table):
/// the state it expanded closest to `aim` as a vertex (parent unset, cost from `from`), if it
/// moved, and the expansions spent.
fn extend(
    graph: &Graph,
    options: &PlanOptions,
    from: &Vertex,
    aim: [f64; 2],
    budget: u64,
    t0: Instant,
) -> (Option<Vertex>, u64) {
    let radius = graph.model.nominal_width / 2.0 + EXTEND_TOLERANCE;
    let heuristic = DistanceToGoal::straight(aim, radius, radius);
    let region =
        Goal { pose: Pose2 { x: aim[0], y: aim[1], yaw: 0.0 }, tolerance: EXTEND_TOLERANCE, yaw_tolerance: 4.0 };
    let mut local =
        graph.with_goal(options, &heuristic, region).with_aim_guide(graph.approach_table().map(|t| t.open_floor()));
    // Most states this greedy search reaches are never expanded: their swings are checked only
    // when they are (2.4× cheaper expansions on `narrow`, ~1.5× more of them).
    local.lazy_swings = true;
    local.turn_toward_goal = false;
    let Ok(root) = local.add_root(from.support, from.other) else { return (None, 0) };
    let limits = Limits { max_expansions: budget, wall: None, stagnation: None, first_plan: true };
    let r = ara_star(&mut local, &[root], limits, t0);
    let end = local.valid_prefix(r.goal.unwrap_or(r.closest));
    let spent = local.expansions;
    if end == root {
        return (None, spent);
    }
    let v = Vertex {
        support: local.hold(end),
        other: local.other_foot(end),
        parent: usize::MAX,
        steps: local.path(end),
        cost: local.nodes[end as usize].g as u64,
    };
    (Some(v), spent)
}

/// An A* from one tree vertex into the goal region, over the navigate's own heuristic.
fn connect(graph: &Graph, support: Foothold, other: Foothold, budget: u64, t0: Instant) -> (Option<Tail>, u64) {
    if budget == 0 {
        return (None, 0);
    }
    let options = PlanOptions { initial_epsilon: 2.0, epsilon_step: 0.0, ..graph.options.clone() };
    let mut local = graph.with_goal(&options, graph.heuristic, graph.goal);
    let Ok(root) = local.add_root(support, other) else { return (None, 0) };
    let limits = Limits { max_expansions: budget, wall: None, stagnation: None, first_plan: true };
    let r = ara_star(&mut local, &[root], limits, t0);
    let spent = local.expansions;
    match r.goal {
        Some(id) => (Some((local.path(id), local.nodes[id as usize].g as u64)), spent),
        None => (None, spent),
    }
}

/// Shorten a route found by the tree: a weighted A* (the navigate's ε, goal shots) over the same
/// footstep graph, guided by the geodesic distance through a corridor around the route's
/// footholds. The random detours of the tree go, its way around the obstacles stays. The guide
/// is not a lower bound off the corridor, so the result claims no ε bound (the RRT never does).
fn refine(graph: &Graph, route: &[(Foothold, f64)], budget: u64, t0: Instant) -> (Option<Tail>, u64) {
    if budget == 0 || !graph.terrain.map.bounded || graph.nodes.len() < 2 {
        return (None, 0);
    }
    let mut corridor: Vec<[f64; 2]> = route.iter().map(|(h, _)| [h.x, h.y]).collect();
    let roots: Vec<u32> =
        (0..graph.nodes.len() as u32).filter(|&id| graph.nodes[id as usize].prev() == super::search::ROOT).collect();
    for &r in &roots {
        let h = graph.hold(r);
        corridor.push([h.x, h.y]);
    }
    let p = graph.params;
    let guide = graph.heuristic.guide(
        graph.terrain,
        p.step_over_height,
        p.sole_inner.max(p.sole_outer),
        &corridor,
        REFINE_CORRIDOR,
    );
    let options = PlanOptions { initial_epsilon: REFINE_EPSILON, epsilon_step: 0.0, ..graph.options.clone() };
    let mut local = graph.with_goal(&options, &guide, graph.goal);
    let mut starts = Vec::new();
    for &r in &roots {
        if let Ok(id) = local.add_root(graph.hold(r), graph.other_foot(r)) {
            starts.push(id);
        }
    }
    let limits = Limits { max_expansions: budget, wall: None, stagnation: None, first_plan: true };
    let res = ara_star(&mut local, &starts, limits, t0);
    let spent = local.expansions;
    match res.goal {
        Some(id) => (Some((local.path(id), local.nodes[id as usize].g as u64)), spent),
        None => (None, spent),
    }
}
