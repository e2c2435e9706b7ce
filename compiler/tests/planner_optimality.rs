//! A* with ε = 1 against an exhaustive uniform-cost search over the same footstep graph.

use compiler::footstep::approach::ApproachTable;
use compiler::footstep::heuristic::DistanceToGoal;
use compiler::footstep::navigate::{goal_footholds, goal_heuristic, navigate};
use compiler::footstep::scenarios::map_decl;
use compiler::footstep::search::{Edge, Goal, Graph, Limits, ara_star};
use compiler::footstep::validity::check_radius;
use compiler::footstep::{FootstepParams, PlanOptions, TransitionModel};
use compiler::plan::Foothold;
use compiler::world::GridMap;
use compiler::world::terrain::Terrain;
use language::ir::{Feature, FeatureKind, Foot, PlannerChoice, Pose2};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

fn stance(p: Pose2) -> [Foothold; 2] {
    let (s, c) = p.yaw.sin_cos();
    [Foot::Left, Foot::Right].map(|foot| {
        let side = if foot == Foot::Left { 0.05 } else { -0.05 };
        Foothold { foot, x: p.x - s * side, y: p.y + c * side, z: 0.0, yaw: p.yaw }
    })
}

/// The cheapest plan of [`exhaustive`]: its cost and, from the root on, each state's lattice
/// key with its cost so far.
struct Optimum {
    cost: u64,
    path: Vec<(u64, u64)>,
}

/// Dijkstra (no heuristic) from both roots; the cheapest goal state's cost and path.
fn exhaustive(
    terrain: &Terrain,
    params: &FootstepParams,
    model: &TransitionModel,
    options: &PlanOptions,
    start: [Foothold; 2],
    goal: Pose2,
) -> Option<Optimum> {
    let gf = goal_footholds(model, goal);
    let h = DistanceToGoal::new(
        terrain,
        [goal.x, goal.y],
        1e3,
        [[gf[0].x, gf[0].y], [gf[1].x, gf[1].y]],
        1e3,
        params.step_over_height,
        params.sole_inner.max(params.sole_outer),
    );
    let region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    let mut g = Graph::new(terrain, params, model, options, &h, region);
    let roots = [g.add_root(start[1], start[0]).unwrap(), g.add_root(start[0], start[1]).unwrap()];
    let mut dist: Vec<u64> = Vec::new();
    let mut heap = BinaryHeap::new();
    for r in roots {
        g.nodes[r as usize].g = 0;
        heap.push(Reverse((0u64, r)));
    }
    let mut succ = Vec::new();
    while let Some(Reverse((d, id))) = heap.pop() {
        if dist.len() <= id as usize {
            dist.resize(g.nodes.len().max(id as usize + 1), u64::MAX);
        }
        if d >= dist[id as usize] && dist[id as usize] != u64::MAX {
            continue;
        }
        dist[id as usize] = d;
        if g.nodes[id as usize].goal() {
            let mut path = Vec::new();
            let mut cur = id;
            loop {
                path.push((g.nodes[cur as usize].key(), dist[cur as usize]));
                if roots.contains(&cur) {
                    break;
                }
                cur = g.nodes[cur as usize].parent;
            }
            path.reverse();
            return Some(Optimum { cost: d, path });
        }
        // Every edge checked, independently of the search's deferred swing checks.
        g.all_successors(id, &mut succ);
        for &Edge { to: s, cost: c, .. } in &succ {
            // The graph reads a state's swing foot from its parent: record the cheapest one.
            let n = &mut g.nodes[s as usize];
            let nd = d + c as u64;
            if nd < n.g as u64 {
                n.g = nd as u32;
                n.parent = id;
                heap.push(Reverse((nd, s)));
            }
        }
        assert!(g.nodes.len() < 6_000_000, "exhaustive search too large");
    }
    None
}

/// Every state of `optimum`'s path, replayed in a graph with the navigate's heuristic (and the
/// approach bound, if given), is bounded by what the optimum still pays from it: the heuristic
/// is admissible along the cheapest plan.
#[allow(clippy::too_many_arguments)]
fn assert_admissible_along(
    terrain: &Terrain,
    params: &FootstepParams,
    model: &TransitionModel,
    options: &PlanOptions,
    approach: Option<&ApproachTable>,
    start: [Foothold; 2],
    goal: Pose2,
    optimum: &Optimum,
    case: usize,
) {
    let h = goal_heuristic(terrain, params, model, options, goal);
    let region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    let mut g = Graph::new(terrain, params, model, options, &h, region);
    if let Some(table) = approach {
        g = g.with_approach(table).with_approach_on();
    }
    let roots = [g.add_root(start[1], start[0]).unwrap(), g.add_root(start[0], start[1]).unwrap()];
    let mut cur = *roots.iter().find(|&&r| g.nodes[r as usize].key() == optimum.path[0].0).expect("the root");
    let mut succ = Vec::new();
    for (i, &(key, so_far)) in optimum.path.iter().enumerate() {
        if i > 0 {
            g.all_successors(cur, &mut succ);
            let next = succ.iter().find(|e| g.nodes[e.to as usize].key() == key).expect("the optimum's edge").to;
            g.nodes[next as usize].parent = cur;
            cur = next;
        }
        let (bound, to_go) = (g.h_of(cur) as u64, optimum.cost - so_far);
        assert!(bound <= to_go, "case {case}, state {i}: h {bound} above the {to_go} the optimum still pays");
    }
}

/// The planner's terrain precomputation of `map`, as `navigate`'s callers make it.
fn terrain_of<'a>(map: &'a GridMap, params: &FootstepParams) -> Terrain<'a> {
    Terrain::new(map, check_radius(params, map.resolution), params.sole_outer + map.resolution, params.flatness)
}

fn small_map(features: Vec<FeatureKind>) -> GridMap {
    sized_map([1.0, 0.8], features)
}

fn sized_map(size: [f64; 2], features: Vec<FeatureKind>) -> GridMap {
    let f = features.into_iter().map(|kind| Feature { kind, span: Default::default() }).collect();
    GridMap::from_decl(&map_decl("small", size, 0.01, f), &|p| std::fs::read(p)).unwrap()
}

#[test]
fn astar_at_epsilon_one_matches_exhaustive_search() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions { initial_epsilon: 1.0, ..PlanOptions::default() };
    // Goals one or two strides away, so the exhaustive search stays small.
    let a = Pose2 { x: 0.3, y: 0.4, yaw: 0.0 };
    let cases = [
        (vec![], a, Pose2 { x: 0.46, y: 0.4, yaw: 0.0 }),
        (vec![], a, Pose2 { x: 0.38, y: 0.42, yaw: 0.0 }),
        // Beside the start: where the approach table's bound is tighter than the distance bound.
        (vec![], a, Pose2 { x: 0.3, y: 0.52, yaw: 0.0 }),
        (
            vec![FeatureKind::Strip { center: [0.395, 0.4], size: [0.03, 0.5], yaw: 0.0, height: 0.02 }],
            a,
            Pose2 { x: 0.5, y: 0.4, yaw: 0.0 },
        ),
        (
            vec![FeatureKind::Platform { center: [0.7, 0.4], size: [0.5, 0.6], yaw: 0.0, height: 0.03 }],
            a,
            Pose2 { x: 0.52, y: 0.4, yaw: 0.0 },
        ),
        // Over a strip, far enough for long strides (their stride cost) and short ones (a
        // swing after a short placement still pays the whole step cost): the stride bound.
        (
            vec![FeatureKind::Strip { center: [0.5, 0.4], size: [0.04, 0.6], yaw: 0.0, height: 0.02 }],
            Pose2 { x: 0.25, y: 0.4, yaw: 0.0 },
            Pose2 { x: 0.82, y: 0.4, yaw: 0.0 },
        ),
        // A wall 2 cm beside the left sole's clearance band: the heuristic keeps ankles the
        // swing corridor's half-width from it and must still never over-estimate.
        (
            vec![FeatureKind::Box { center: [0.45, 0.545], size: [0.5, 0.05], yaw: 0.0, height: 0.5 }],
            a,
            Pose2 { x: 0.46, y: 0.4, yaw: 0.0 },
        ),
    ];
    // Turning on the spot, on a map small enough for the exhaustive search: where the approach
    // table's bound is tighter than the distance bound.
    let c = Pose2 { x: 0.25, y: 0.25, yaw: 0.0 };
    let turning = [
        (vec![], c, Pose2 { x: 0.25, y: 0.25, yaw: std::f64::consts::FRAC_PI_2 }),
        (vec![], c, Pose2 { x: 0.25, y: 0.27, yaw: -std::f64::consts::FRAC_PI_4 }),
        // Facing away from a goal behind: where the facing bound is tighter.
        (vec![], Pose2 { yaw: std::f64::consts::PI, ..c }, Pose2 { x: 0.33, y: 0.25, yaw: 0.0 }),
    ];
    // A straight walk on open floor, where the stride bound is nearly the cost.
    let (from, to) = (Pose2 { x: 0.2, y: 0.4, yaw: 0.0 }, Pose2 { x: 1.2, y: 0.4, yaw: 0.0 });
    let open = (vec![], from, to);
    // The same walk over a platform from wall to wall, wider than a stride: up and down again
    // (the climb bound).
    let platform = FeatureKind::Platform { center: [0.7, 0.4], size: [0.6, 0.8], yaw: 0.0, height: 0.03 };
    let over = (vec![platform], from, to);
    let cases = cases.into_iter().map(|c| (small_map(c.0), c.1, c.2));
    let cases = cases.chain([open, over].into_iter().map(|c| (sized_map([1.4, 0.8], c.0), c.1, c.2)));
    let cases = cases.chain(turning.into_iter().map(|c| (sized_map([0.5, 0.5], c.0), c.1, c.2)));
    // The free-space approach bound must keep A* exact too.
    let approach = ApproachTable::for_options(&model, &options);
    let mut climbs = Vec::new();
    for (i, (map, start, goal)) in cases.enumerate() {
        let terrain = terrain_of(&map, &params);
        let h = goal_heuristic(&terrain, &params, &model, &options, goal);
        climbs.extend(Some(h.climb_mm(start.x, start.y, 0)).filter(|&mm| mm > 0));
        let optimum = exhaustive(&terrain, &params, &model, &options, stance(start), goal).expect("a plan exists");
        for table in [None, Some(&approach)] {
            assert_admissible_along(&terrain, &params, &model, &options, table, stance(start), goal, &optimum, i);
        }
        let want = optimum.cost;
        let run = |options: &PlanOptions, deadline: f64| {
            let (s, a) = (stance(start), Some(&approach));
            navigate(
                &terrain,
                &params,
                &model,
                a,
                options,
                s,
                goal,
                PlannerChoice::AStar,
                deadline,
                0,
                Default::default(),
            )
        };
        let got = run(&options, 30.0);
        assert!(got.failure.is_none(), "case {i}: {:?}", got.failure);
        assert_eq!(got.report.epsilon, 1.0, "case {i}");
        assert_eq!(got.report.cost as u64, want, "case {i}: A* cost vs exhaustive");
        // The anytime run from ε = 3 ends at the same optimum and its first plan respects its bound.
        let any = run(&PlanOptions::default(), 30.0);
        assert_eq!(any.report.cost as u64, want, "case {i}: anytime result");
        // A budget that ends at the first plan, in the round the heading guide orders: the
        // bound it reports still holds (cost / ε is at most the optimum).
        let first = any.first_solution.expect("a first plan").0;
        let cut = run(&PlanOptions::default(), first as f64 / 100_000.0);
        assert!(cut.failure.is_none(), "case {i}: {:?}", cut.failure);
        let lower = cut.report.cost / cut.report.epsilon;
        assert!(lower <= want as f64 + 1e-6, "case {i}: bound {lower} above the optimum {want}");
    }
    // Only the walk over the platform is sure to climb (the goal disk of the case whose goal
    // stands on one reaches the floor beside it): up 3 cm and down again.
    assert_eq!(climbs, [60], "the climb bound at the cases' starts (mm)");
}

/// Leaving a swing unchecked until its state comes up for expansion (and falling back on the
/// state's other edges when it is blocked) changes what the search checks, not what it finds:
/// ARA* from ε = 3 gives the same first plan, rounds, final plan, ε and expansions as checking
/// every swing when its edge is generated, on scenario maps whose strips, boxes and walls block
/// many swings between valid footholds.
#[test]
fn deferred_swing_checks_plan_as_checking_every_edge_at_once() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let p = |x, y, yaw| Pose2 { x, y, yaw };
    let cases = [
        ("strips", p(1.0, 2.3, 0.0), p(2.3, 2.6, 0.0)),
        ("strips", p(2.2, 1.7, 0.5), p(3.3, 2.0, 1.0)),
        ("narrow", p(1.8, 3.1, 0.0), p(3.2, 3.2, 0.0)),
        ("minimum", p(2.6, 2.2, 3.0), p(1.4, 1.8, 3.0)),
    ];
    let mut blocked = 0;
    for (i, (name, start, goal)) in cases.into_iter().enumerate() {
        let decl = compiler::footstep::scenarios::scenario(name).unwrap();
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let terrain = terrain_of(&map, &params);
        let heuristic = goal_heuristic(&terrain, &params, &model, &options, goal);
        let region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
        let run = |at_once: bool| {
            let mut g = Graph::new(&terrain, &params, &model, &options, &heuristic, region);
            g.check_swings_at_once = at_once;
            let [left, right] = stance(start);
            let roots = [g.add_root(right, left).unwrap(), g.add_root(left, right).unwrap()];
            let limits = Limits { max_expansions: 40_000, wall: None, stagnation: None, first_plan: false };
            let r = ara_star(&mut g, &roots, limits, Instant::now());
            let plan = r.goal.map(|id| g.path(id));
            ((r.goal_cost, r.epsilon, r.first_solution.map(|f| f.0), g.expansions, plan), g.deferred_blocked)
        };
        let (reference, none) = run(true);
        let (deferred, found) = run(false);
        assert!(reference.4.is_some(), "case {i}: a plan");
        assert_eq!(none, 0, "case {i}");
        assert_eq!(deferred, reference, "case {i} ({name})");
        blocked += found;
    }
    // The fallback on a blocked pending edge is exercised, not only the clear case.
    assert!(blocked > 0, "no pending edge was found blocked");
}
