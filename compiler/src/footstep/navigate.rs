//! Planning one `navigate` statement: A* (anytime), RRT or `auto`.
//!
//! `auto` runs A* and hands over to the RRT (a fresh tree from the start stance, half of what is
//! left of the budget: [`RRT_SHARE`]) when A* stagnates: no state closer to the goal by a fifth
//! of a step's cost for `stagnation_expansions`, or no plan after twice that many (the window is
//! at most a quarter of the budget). A* then resumes with what the RRT left: the round it handed over in runs on until
//! A* has a plan of its own, then the RRT plan's cost is the incumbent: the navigate returns the
//! cheaper of the two plans, with A*'s ε bound on it. Every expansion, of A*
//! and of the RRT's local searches, counts against the one deterministic budget.

use super::approach::ApproachTable;
use super::diagnose;
use super::heuristic::DistanceToGoal;
use super::model::TransitionModel;
use super::params::{Budget, FootstepParams, PlanOptions};
use super::polish::{self, polish_finish};
use super::rrt::rrt;
use super::search::{Goal, Graph, HandOver, Limits, Stop, ara_star_with_hand_over, wrap};
use super::validity::foothold_height;
use crate::plan::{Foothold, NavigationReport};
use crate::world::terrain::Terrain;
use language::ir::{Foot, PlannerChoice, Pose2};
use language::{Diagnostic, Span};
use std::time::Instant;

/// The share of the budget left at A*'s stagnation that auto's RRT may spend. When the RRT has no
/// plan, A* resumes with the rest: a stance facing away beside an obstacle stalls A* within the
/// window, the RRT cannot turn it round either, and A* alone needs only a little more (the
/// random campaigns, 400 navigations of seed 99 and 300 of seed 7: 348 → 350 and 266 → 268
/// built with half rather than all of it; before A*'s open-floor guide, 340 → 333).
pub const RRT_SHARE: f64 = 0.5;

/// Everything one navigate produced, for the plan and for pictures.
#[derive(Clone, Debug)]
pub struct NavOutcome {
    /// Placed footholds with the highest terrain under each swing (world z, m).
    pub steps: Vec<(Foothold, f64)>,
    pub report: NavigationReport,
    /// Expansions and seconds to the first plan; to ε = 1.
    pub first_solution: Option<(u64, f64)>,
    pub optimal_at: Option<(u64, f64)>,
    /// Set when no complete plan was found (`steps` is then the best partial plan).
    pub failure: Option<Diagnostic>,
    /// Support positions the search expanded (a sample, for pictures).
    pub explored: Vec<[f64; 2]>,
    /// Where the partial plan ends, on failure.
    pub stuck: Option<[f64; 2]>,
    /// Bytes the search held at its end.
    pub memory_bytes: usize,
}

/// The heuristic a navigate to `goal` plans with: the goal disk holds every goal stance
/// midpoint's feet (half the stance width, lattice rounding, the tolerance); a goal foothold lies
/// within the tolerance, plus what the yaw tolerance swings the ankle by (half the width times
/// the angle), plus lattice rounding, of its nominal place.
pub fn goal_heuristic(
    terrain: &Terrain,
    params: &FootstepParams,
    model: &TransitionModel,
    options: &PlanOptions,
    goal: Pose2,
) -> DistanceToGoal {
    let goal_radius = model.nominal_width / 2.0 + model.position + options.goal_tolerance;
    let gf = goal_footholds(model, goal);
    let foot_radius =
        options.goal_tolerance + model.nominal_width / 2.0 * options.goal_yaw_tolerance + 1.5 * model.position;
    DistanceToGoal::new(
        terrain,
        [goal.x, goal.y],
        goal_radius,
        [[gf[0].x, gf[0].y], [gf[1].x, gf[1].y]],
        foot_radius,
        params.step_over_height,
        params.sole_inner.max(params.sole_outer),
    )
    .with_climb(terrain, model.max_swing())
}

/// The two goal footholds: the feet side by side (model's nominal width) at `goal`.
pub fn goal_footholds(model: &TransitionModel, goal: Pose2) -> [Foothold; 2] {
    let (s, c) = goal.yaw.sin_cos();
    let h = model.nominal_width / 2.0;
    let at =
        |side: f64, foot| Foothold { foot, x: goal.x - s * side * h, y: goal.y + c * side * h, z: 0.0, yaw: goal.yaw };
    [at(1.0, Foot::Left), at(-1.0, Foot::Right)]
}

#[allow(clippy::too_many_arguments)]
pub fn navigate(
    terrain: &Terrain,
    params: &FootstepParams,
    model: &TransitionModel,
    approach: Option<&ApproachTable>,
    options: &PlanOptions,
    stance: [Foothold; 2],
    goal: Pose2,
    planner: PlannerChoice,
    deadline: f64,
    statement: usize,
    span: Span,
) -> NavOutcome {
    let t0 = Instant::now();
    let mut out = NavOutcome {
        steps: Vec::new(),
        report: NavigationReport {
            statement,
            planner: if planner == PlannerChoice::Rrt { "RRT" } else { "A*" },
            epsilon: f64::INFINITY,
            expansions: 0,
            seconds: 0.0,
            steps: 0,
            cost: 0.0,
            avoided: options.avoid.iter().filter(|a| a.statement == statement).count(),
            memory_capped: false,
        },
        first_solution: None,
        optimal_at: None,
        failure: None,
        explored: Vec::new(),
        stuck: None,
        memory_bytes: 0,
    };
    let [left, right] = stance;
    // The goal must be standable: both goal footholds valid.
    for hold in goal_footholds(model, goal) {
        if let Err(r) = foothold_height(terrain, params, hold.foot, hold.x, hold.y, hold.yaw) {
            let foot = if hold.foot == Foot::Left { "left" } else { "right" };
            out.failure = Some(
                Diagnostic::error(
                    "E0404",
                    format!("goal pose in collision: the {foot} foot at the goal: {}", r.describe(params)),
                    span,
                    "this goal",
                )
                .with_help("move the goal so both feet fit side by side on free, flat ground"),
            );
            out.report.seconds = t0.elapsed().as_secs_f64();
            return out;
        }
    }
    let goal_region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    // Already there, feet side by side?
    let mid = ((left.x + right.x) / 2.0, (left.y + right.y) / 2.0);
    let side_by_side = (left.x - right.x).hypot(left.y - right.y) <= model.nominal_width + 2.0 * model.position
        && wrap(left.yaw - right.yaw).abs() < 1e-6;
    if side_by_side
        && (mid.0 - goal.x).hypot(mid.1 - goal.y) <= options.goal_tolerance
        && wrap(left.yaw - goal.yaw).abs() <= options.goal_yaw_tolerance
    {
        out.report.epsilon = 1.0;
        out.report.seconds = t0.elapsed().as_secs_f64();
        return out;
    }
    let heuristic = goal_heuristic(terrain, params, model, options, goal);
    // A*'s weighted first round is ordered by the heading guide too (see `Graph::guide_heading`).
    let guide = options.heading_guide && options.initial_epsilon > 1.0 && planner != PlannerChoice::Rrt;
    let heuristic = if guide { heuristic.with_descent() } else { heuristic };
    let (max_expansions, wall) = match options.budget {
        Budget::Expansions { rate, wall_factor } => {
            (options.max_expansions.min((deadline * rate).ceil() as u64).max(1), Some((t0, deadline * wall_factor)))
        }
        Budget::WallClock => (options.max_expansions, Some((t0, deadline))),
    };
    let new_graph = || {
        let g = Graph::new(terrain, params, model, options, &heuristic, goal_region);
        if let Some(t) = approach { g.with_approach(t) } else { g }
    };
    let mut graph = new_graph();
    let mut roots = Vec::new();
    for (support, other) in [(right, left), (left, right)] {
        match graph.add_root(support, other) {
            Ok(id) => roots.push(id),
            Err(r) => {
                out.failure = Some(
                    Diagnostic::error(
                        "E0403",
                        format!("start pose invalid: {}", r.describe(params)),
                        span,
                        "planning from the stance before this statement",
                    )
                    .with_help("the stance this statement starts from does not stand on free, flat ground"),
                );
                out.report.seconds = t0.elapsed().as_secs_f64();
                return out;
            }
        }
    }
    // auto: hand over to RRT after the stagnation window without progress (at most a quarter of
    // the budget, so most of it is left for the RRT and for A* after it).
    let window = options.stagnation_expansions.min(max_expansions / 4).max(1);
    let stagnation = (planner == PlannerChoice::Auto).then_some(window);
    let stop;
    let mut partial: Vec<(Foothold, f64)>;
    let mut rrt_explored = Vec::new();
    if planner == PlannerChoice::Rrt {
        let r = run_rrt(&mut graph, &roots, max_expansions, wall, options, terrain, stance, goal, t0);
        out.report.expansions = r.expansions;
        stop = r.stop;
        partial = r.closest.clone();
        rrt_explored = r.explored.clone();
        if let Some(path) = r.path {
            out.steps = path;
            out.report.cost = r.cost as f64;
            out.first_solution = r.first_plan;
        }
    } else {
        graph.guide_heading = guide;
        graph.open_floor_after = guide.then_some(window);
        let limits = Limits { max_expansions, wall, stagnation, first_plan: false };
        // auto: on stagnation (a local minimum or a narrow passage) the RRT plans from the start
        // stance with half of what is left, then A* resumes with the rest, the RRT plan's
        // cost as the incumbent to beat: the cheaper plan of the two wins, with A*'s ε bound.
        let mut handed: Option<(super::rrt::RrtResult, (u64, f64))> = None;
        let mut hand = |left_over: u64| {
            let mut fresh = new_graph();
            let fresh_roots: Vec<u32> =
                [(right, left), (left, right)].iter().filter_map(|(s, o)| fresh.add_root(*s, *o).ok()).collect();
            let share = (left_over as f64 * RRT_SHARE) as u64;
            let r = run_rrt(&mut fresh, &fresh_roots, share, wall, options, terrain, stance, goal, t0);
            let h = HandOver { spent: r.expansions, plan_cost: r.path.as_ref().map(|_| r.cost) };
            let before = max_expansions - left_over;
            let found_at =
                r.first_plan.map_or((before + r.expansions, t0.elapsed().as_secs_f64()), |(e, s)| (before + e, s));
            handed = Some((r, found_at));
            h
        };
        let res = ara_star_with_hand_over(&mut graph, &roots, limits, t0, Some(&mut hand));
        let rrt_spent = handed.as_ref().map_or(0, |(r, _)| r.expansions);
        out.report.expansions = graph.expansions + rrt_spent;
        out.first_solution = res.first_solution;
        out.optimal_at = res.optimal_at;
        stop = res.stop;
        partial = graph.path(res.closest);
        if let Some(g) = res.goal {
            out.steps = graph.path(g);
            out.report.cost = graph.nodes[g as usize].g as f64;
            out.report.epsilon = res.epsilon;
        }
        if let Some((r, found_at)) = handed {
            rrt_explored = r.explored.clone();
            if r.closest.len() > partial.len() && res.goal.is_none() {
                partial = r.closest.clone();
            }
            if let Some(path) = r.path {
                // The RRT's plan was first; it stands unless A* found a cheaper one.
                out.first_solution = Some(found_at);
                if res.goal.is_none() {
                    out.steps = path;
                    out.report.planner = "RRT";
                    out.report.cost = r.cost as f64;
                    out.report.epsilon = res.epsilon;
                }
            }
        }
    }
    // A cheaper finish near the goal, unless the plan is proven optimal, on top of the budget
    // (a twentieth of it at most): it only ever lowers the plan's cost.
    if !out.steps.is_empty() {
        let polish = options.polish && out.report.epsilon > 1.0;
        let budget = if polish { (max_expansions / 20).min(polish::EXPANSIONS) } else { 0 };
        let p = polish_finish(&graph, stance, &mut out.steps, budget, t0);
        out.report.expansions += p.spent;
        // The plan's price step by step: after ARA* lowered an ancestor's g, the goal state's g
        // can be stale by a few units. The search's lower bound holds for every plan, so the
        // bound scales with the cost.
        let searched = out.report.cost;
        out.report.cost = p.cost_after as f64;
        if searched > 0.0 {
            out.report.epsilon = (out.report.epsilon * out.report.cost / searched).max(1.0);
        }
    }
    out.report.memory_capped = stop == Stop::Memory;
    out.memory_bytes = graph.memory_bytes() + heuristic.memory_bytes();
    let every = (graph.nodes.len() / 4000).max(1);
    out.explored = (0..graph.nodes.len() as u32).step_by(every).map(|id| graph.hold(id)).map(|h| [h.x, h.y]).collect();
    out.explored.extend(rrt_explored);
    out.report.seconds = t0.elapsed().as_secs_f64();
    out.report.steps = out.steps.len();
    if out.steps.is_empty() {
        out.stuck = partial.last().map(|(h, _)| [h.x, h.y]).or(Some([mid.0, mid.1]));
        // A budget that ran out may hide a definite blocker (a rise, a too narrow passage):
        // look at the map before blaming the deadline.
        let definite = match stop {
            Stop::Exhausted => None,
            _ if terrain.map.bounded => {
                let (from, to) = ([mid.0, mid.1], [goal.x, goal.y]);
                let blocker = match diagnose::find_blocker(terrain, params, from, to) {
                    diagnose::Blocker::Other if graph.rejects.rises() > 0 => {
                        diagnose::rise_past_step_height(terrain, params, from, to).unwrap_or(diagnose::Blocker::Other)
                    }
                    b => b,
                };
                let expansions = out.report.expansions;
                (!matches!(blocker, diagnose::Blocker::Other))
                    .then(|| diagnose::diagnostic(blocker, params, expansions, &graph.rejects, span))
            }
            _ => None,
        };
        let diag = match (definite, stop) {
            (Some(d), _) => d,
            (None, Stop::Budget | Stop::Memory | Stop::Stagnated | Stop::Optimal) => {
                let end = out.stuck.unwrap_or([mid.0, mid.1]);
                let left_m = (end[0] - goal.x).hypot(end[1] - goal.y);
                let (what, help) = if stop == Stop::Memory {
                    (
                        format!("search memory budget ({:.1} MB) reached", options.max_search_bytes as f64 / 1e6),
                        "split the route with intermediate goals, or try `planner rrt`",
                    )
                } else {
                    (
                        "deadline reached".to_string(),
                        "raise the deadline, try `planner rrt`, or split the route with intermediate goals",
                    )
                };
                Diagnostic::error(
                    "E0407",
                    format!(
                        "{what} after {} footsteps expanded: partial plan of {} steps ends {:.2} m from the goal",
                        out.report.expansions,
                        partial.len(),
                        left_m
                    ),
                    span,
                    format!("planning deadline {:.0} ms", deadline * 1000.0),
                )
                .with_help(help)
            }
            (None, Stop::Exhausted) => diagnose::exhausted(
                terrain,
                params,
                [mid.0, mid.1],
                [goal.x, goal.y],
                out.report.expansions,
                &graph.rejects,
                span,
            ),
        };
        out.steps = partial;
        out.failure = Some(diag);
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn run_rrt(
    graph: &mut Graph,
    roots: &[u32],
    max_expansions: u64,
    wall: Option<(Instant, f64)>,
    options: &PlanOptions,
    terrain: &Terrain,
    stance: [Foothold; 2],
    goal: Pose2,
    t0: Instant,
) -> super::rrt::RrtResult {
    let bounds = terrain.map.extent().unwrap_or_else(|| {
        let xs = [stance[0].x, stance[1].x, goal.x];
        let ys = [stance[0].y, stance[1].y, goal.y];
        let f = |v: &[f64; 3], m: fn(f64, f64) -> f64, init: f64| v.iter().cloned().fold(init, m);
        [
            f(&xs, f64::min, f64::INFINITY) - 2.0,
            f(&ys, f64::min, f64::INFINITY) - 2.0,
            f(&xs, f64::max, f64::NEG_INFINITY) + 2.0,
            f(&ys, f64::max, f64::NEG_INFINITY) + 2.0,
        ]
    });
    let limits = Limits { max_expansions, wall, stagnation: None, first_plan: false };
    rrt(graph, roots, limits, options.seed, bounds, t0)
}
