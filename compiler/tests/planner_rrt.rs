//! RRT and `auto` on the narrow-passage and local-minimum maps, and the heuristic's bound next to
//! walls: plans pass the independent checker, and the per-foot bound never exceeds what a foot
//! still has to swing along a real plan.

mod common;

use compiler::footstep::heuristic::DistanceToGoal;
use compiler::footstep::lower::planning_terrain;
use compiler::footstep::navigate::{goal_footholds, goal_heuristic};
use compiler::footstep::scenarios::*;
use compiler::footstep::validity::swing_clearance_swept;
use compiler::footstep::*;
use compiler::plan::{Action, Foothold};
use compiler::world::GridMap;
use language::ir::{Feature, FeatureKind, Foot, MapDecl, PlannerChoice};

fn wall(cx: f64, cy: f64, sx: f64, sy: f64) -> Feature {
    Feature {
        kind: FeatureKind::Box { center: [cx, cy], size: [sx, sy], yaw: 0.0, height: 0.5 },
        span: Default::default(),
    }
}

/// The U of `examples/navigate_local_minimum.walk`: open toward the start, the goal behind it.
fn trap() -> MapDecl {
    map_decl(
        "trap",
        [5.0, 5.0],
        0.01,
        vec![wall(3.0, 2.5, 0.2, 1.8), wall(2.4, 1.7, 1.4, 0.2), wall(2.4, 3.3, 1.4, 0.2)],
    )
}

fn plan(decl: MapDecl, planner: PlannerChoice, deadline: f64) -> (GridMap, PlanOutcome) {
    plan_with(decl, planner, deadline, &PlanOptions::default())
}

fn plan_with(decl: MapDecl, planner: PlannerChoice, deadline: f64, options: &PlanOptions) -> (GridMap, PlanOutcome) {
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let m = mission(Some(decl), START, vec![nav(GOAL, planner, deadline)]);
    let out = plan_mission_detailed(&m, &map, &FootstepParams::default(), options);
    (map, out)
}

/// The plan passes the checker (every step a model transition: the mission is one navigate)
/// and ends side by side in the goal region.
fn assert_reaches_goal(name: &str, map: &GridMap, out: &PlanOutcome) {
    assert!(out.diagnostics.is_empty(), "{name}: {:?}", out.diagnostics);
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let end = common::check_plan(map, &FootstepParams::default(), &model, &out.plan, &|_| true)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let mid = ((end[0].x + end[1].x) / 2.0, (end[0].y + end[1].y) / 2.0);
    assert!((mid.0 - GOAL.x).hypot(mid.1 - GOAL.y) <= 0.04 + 1e-9, "{name}: ends at {mid:?}");
    // Headings are not wrapped along a plan: a plan that turned a full circle ends at 2π.
    let wrap = compiler::footstep::search::wrap;
    assert!(
        wrap(end[0].yaw - GOAL.yaw).abs() <= 0.1 + 1e-9 && (end[0].yaw - end[1].yaw).abs() < 1e-9,
        "{name}: {end:?}"
    );
}

#[test]
fn rrt_solves_the_narrow_passage_and_the_local_minima() {
    for (name, decl) in
        [("narrow", scenario("narrow").unwrap()), ("minimum", scenario("minimum").unwrap()), ("trap", trap())]
    {
        // 0.6 s = 60 000 expansions at the rated 100 000/s (the default seed needs 45 k on
        // `narrow` without the bridge test's targets, 5.1 k with them).
        let (map, out) = plan(decl, PlannerChoice::Rrt, 0.6);
        assert_reaches_goal(name, &map, &out);
        let report = &out.plan.navigation[0];
        assert_eq!(report.planner, "RRT", "{name}");
        // The budget, and a twentieth more for polishing the finish.
        assert!(report.expansions <= 60_000 + 3_000, "{name}: {} expansions over the budget", report.expansions);
        // The route goes around the obstacles: well over the 4 m straight line, each foot's
        // swings add up to the path it walks.
        assert!(report.steps >= 25, "{name}: {} steps", report.steps);
    }
}

#[test]
fn rrt_gets_through_with_any_seed_not_only_the_default_one() {
    // A tree whose vertices pressed against a wall keep being picked spends its budget there:
    // before failed vertices were set aside, 6 of 15 seeds found no plan through `narrow` in
    // 100 000 expansions. Here every seed has 60 000.
    for name in ["narrow", "minimum"] {
        let decl = scenario(name).unwrap();
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        for seed in (0..6u64).map(|s| s * 7919 + 1) {
            let m = mission(Some(decl.clone()), START, vec![nav(GOAL, PlannerChoice::Rrt, 0.6)]);
            let options = PlanOptions { seed, ..PlanOptions::default() };
            let out = plan_mission_detailed(&m, &map, &FootstepParams::default(), &options);
            assert_reaches_goal(&format!("{name}, seed {seed}"), &map, &out);
        }
    }
}

#[test]
fn bridge_test_finds_the_gap_and_no_corner() {
    let params = FootstepParams::default();
    let half = params.sole_inner.max(params.sole_outer);
    let points = |decl: MapDecl| {
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let terrain = planning_terrain(&map, &params);
        let h = DistanceToGoal::new(&terrain, [GOAL.x, GOAL.y], 0.1, [[GOAL.x, GOAL.y]; 2], 0.1, 0.03, half);
        (h.narrow_passages(&terrain), h)
    };
    // `narrow`: a 0.2 m thick wall at x = 2.5 m with its 0.4 m gap at y 3.3 … 3.7 m.
    let (gap, _) = points(scenario("narrow").unwrap());
    assert!(gap.len() >= 10, "{} points", gap.len());
    for p in &gap {
        assert!((2.3..=2.7).contains(&p[0]) && (3.3..=3.7).contains(&p[1]), "{p:?} is not in the gap");
    }
    // The U and the cup have corners, and passages a metre wide or more: none is narrow.
    for (name, decl) in [("minimum", scenario("minimum").unwrap()), ("trap", trap())] {
        assert_eq!(points(decl).0, Vec::<[f64; 2]>::new(), "{name}");
    }
    // A second gap 3 m beyond the goal is narrow too, but off the route: the RRT aims only at
    // the passages on a route at most 1.5 times the geodesic bound (plus 0.5 m) long.
    let mut decl = scenario("narrow").unwrap();
    decl.size = [9.0, 5.0];
    decl.features.extend([wall(7.5, 1.65, 0.2, 3.3), wall(7.5, 4.35, 0.2, 1.3)]);
    let (all, h) = points(decl);
    let stance = goal_footholds(&TransitionModel::stdlib("thbip2").unwrap(), START);
    let kept = compiler::footstep::rrt::passages_on_route(&h, &all, stance);
    assert!(all.iter().any(|p| p[0] > 7.0), "the far gap is narrow");
    assert_eq!(kept.len(), gap.len(), "{kept:?}");
    assert!(kept.iter().all(|p| p[0] < 3.0), "{kept:?}");
}

#[test]
fn auto_hands_the_local_minimum_over_to_rrt() {
    // Without the heading guide A* stagnates in the U (with it, it now rounds the arm's end).
    let unguided = PlanOptions { heading_guide: false, ..PlanOptions::default() };
    let (map, out) = plan_with(trap(), PlannerChoice::Auto, 0.3, &unguided);
    assert_reaches_goal("trap auto", &map, &out);
    assert_eq!(out.plan.navigation[0].planner, "RRT", "A* stagnates in the U and auto switches");
    // A* alone with the same budget does not get out of the U.
    let (_, astar) = plan_with(trap(), PlannerChoice::AStar, 0.3, &unguided);
    assert_eq!(astar.diagnostics.first().map(|d| d.code), Some("E0407"));
    // Guided, A* plans around it within that budget, and auto keeps A*'s plan.
    let (map, out) = plan(trap(), PlannerChoice::Auto, 0.3);
    assert_reaches_goal("trap auto, guided", &map, &out);
    assert_eq!(out.plan.navigation[0].planner, "A*");
}

/// Each foot's remaining swing length along `steps` from step `k` on (both feet's positions after
/// step `k`), to check the heuristic's per-foot bound against.
fn remaining(start: [Foothold; 2], steps: &[Foothold]) -> Vec<([Foothold; 2], [f64; 2])> {
    let mut stance = start;
    let mut states = vec![stance];
    for s in steps {
        stance[if s.foot == Foot::Left { 0 } else { 1 }] = *s;
        states.push(stance);
    }
    let mut out = Vec::new();
    for k in 0..states.len() {
        let mut left = [0.0; 2];
        for w in states[k..].windows(2) {
            for i in 0..2 {
                left[i] += (w[1][i].x - w[0][i].x).hypot(w[1][i].y - w[0][i].y);
            }
        }
        out.push((states[k], left));
    }
    out
}

#[test]
fn heuristic_bound_holds_next_to_walls_and_sees_the_foot_width() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let half = params.sole_inner.max(params.sole_outer);
    // Stances within 15 cm of a wall, over the three plans (the trap's RRT plan turns round in
    // the open and keeps wide of its walls).
    let mut near_wall = 0;
    for (name, decl, planner, deadline) in [
        ("narrow", scenario("narrow").unwrap(), PlannerChoice::Auto, 0.6),
        ("minimum", scenario("minimum").unwrap(), PlannerChoice::Rrt, 0.3),
        ("trap", trap(), PlannerChoice::Rrt, 0.3),
    ] {
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let terrain = planning_terrain(&map, &params);
        let h = goal_heuristic(&terrain, &params, &model, &options, GOAL);
        let m = mission(Some(decl), START, vec![nav(GOAL, planner, deadline)]);
        let out = plan_mission_detailed(&m, &map, &params, &options);
        assert!(out.diagnostics.is_empty(), "{name}: {:?}", out.diagnostics);
        let steps: Vec<Foothold> = out
            .plan
            .actions
            .iter()
            .filter_map(|a| match a.action {
                Action::Step { to, .. } => Some(to),
                _ => None,
            })
            .collect();
        for (stance, left) in remaining(out.plan.start, &steps) {
            for i in 0..2 {
                let f = stance[i];
                let bound = h.foot_lower_bound(f.x, f.y, f.foot == Foot::Left);
                assert!(bound <= left[i] + 1e-9, "{name}: bound {bound} over the {} m still swung", left[i]);
                if terrain.clearance(f.x, f.y) < 0.15 {
                    near_wall += 1;
                }
            }
        }
    }
    assert!(near_wall > 0, "the plans pass next to a wall");
    // A 4 cm slot in a wall is narrower than the sole's 7 cm width: no ankle fits through it, so the
    // bound from just before the slot goes around the wall's far end (1 m away), while a bound
    // that ignored the foot's width would go straight through.
    let decl = map_decl("slot", [3.0, 3.0], 0.01, vec![wall(1.5, 0.74, 0.2, 1.48), wall(1.5, 1.91, 0.2, 0.78)]);
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let terrain = planning_terrain(&map, &params);
    let goal = [2.5, 1.5];
    let bound = |w: f64| {
        DistanceToGoal::new(&terrain, goal, 0.05, [goal, goal], 0.05, params.step_over_height, w).lower_bound(1.2, 1.5)
    };
    let (blind, wide) = (bound(0.0), bound(half));
    assert!(blind < 1.4, "through the slot: {blind}");
    assert!(wide > blind + 0.5, "the foot's width closes the slot: {wide} vs {blind}");
    // And it is still a lower bound: the way around the top end is about 2 × 0.9 + 1.0 m.
    assert!(wide < 2.9, "{wide}");
}

#[test]
fn rrt_plans_repeat_exactly() {
    for decl in [trap(), scenario("narrow").unwrap()] {
        let (_, a) = plan(decl.clone(), PlannerChoice::Auto, 0.3);
        let (_, b) = plan(decl, PlannerChoice::Auto, 0.3);
        assert_eq!(a.plan.actions, b.plan.actions);
        assert_eq!(a.plan.navigation[0].expansions, b.plan.navigation[0].expansions);
        assert_eq!(a.plan.navigation[0].cost.to_bits(), b.plan.navigation[0].cost.to_bits());
    }
}

/// The course of `examples/combined.walk` (a platform behind the start, stairs ahead), from
/// where `step off platform` leaves the robot: A* stagnates while it turns away from the goal
/// and hands over to the RRT.
fn course() -> MapDecl {
    let f = |kind| Feature { kind, span: Default::default() };
    map_decl(
        "course",
        [5.0, 5.0],
        0.01,
        vec![
            f(FeatureKind::Strip { center: [1.2, 1.0], size: [0.6, 0.05], yaw: 0.0, height: 0.03 }),
            f(FeatureKind::Box { center: [2.5, 1.0], size: [0.4, 0.4], yaw: 0.0, height: 0.5 }),
            f(FeatureKind::Platform { center: [1.0, 3.8], size: [0.6, 0.6], yaw: 0.0, height: 0.04 }),
            f(FeatureKind::Stairs {
                at: [3.4, 3.0],
                facing: std::f64::consts::FRAC_PI_2,
                steps: 3,
                rise: 0.04,
                tread: 0.18,
                width: 0.8,
            }),
        ],
    )
}

#[test]
fn auto_keeps_the_cheaper_plan_after_a_hand_over() {
    use language::ir::Pose2;
    let decl = course();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let start = Pose2 { x: 1.03, y: 4.2, yaw: std::f64::consts::FRAC_PI_2 };
    let goal = Pose2 { x: 3.4, y: 2.6, yaw: std::f64::consts::FRAC_PI_2 };
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let run = |planner| {
        let m = mission(Some(decl.clone()), start, vec![nav(goal, planner, 0.5)]);
        let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
        if !out.diagnostics.is_empty() {
            return None;
        }
        common::check_plan(&map, &params, &model, &out.plan, &|_| true).unwrap_or_else(|e| panic!("{planner:?}: {e}"));
        Some(out.plan.navigation[0].clone())
    };
    let auto = run(PlannerChoice::Auto).expect("auto plans");
    let rrt = run(PlannerChoice::Rrt).expect("RRT plans");
    let astar = run(PlannerChoice::AStar);
    eprintln!("auto {auto:?}\nastar {astar:?}\nrrt {rrt:?}");
    // A* resumed after the hand-over with what the RRT left: auto's plan is no worse than either
    // planner's alone (A* alone may not finish in the budget at all).
    assert!(auto.cost <= rrt.cost, "auto {} vs RRT {}", auto.cost, rrt.cost);
    if let Some(astar) = &astar {
        assert!(auto.cost <= astar.cost, "auto {} vs A* {}", auto.cost, astar.cost);
    }
    assert!(auto.epsilon.is_finite(), "the resumed A* bounds the plan: ε {}", auto.epsilon);
    // The budget of 0.5 s, and a twentieth more for polishing the finish.
    assert!(auto.expansions <= 50_000 + 2_500, "{} expansions over the budget", auto.expansions);
}

/// The RRT's extensions check a swing only when they expand the state it reached. Every state of
/// such a search, cut back to `valid_prefix`, has a path whose swings all pass the swing check and
/// clear the walls by the independent sampler; and the search did reach states over blocked
/// swings (or the test would say nothing).
#[test]
fn a_lazy_search_keeps_a_path_only_up_to_its_first_blocked_swing() {
    use compiler::footstep::search::{Goal, Graph, Limits, ara_star};
    use language::ir::Pose2;
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let decl = scenario("narrow").unwrap();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let terrain = planning_terrain(&map, &params);
    // From beside the wall toward a point straight through it (the gap is 1 m off the line).
    let start = [
        Foothold { foot: Foot::Left, x: 2.2, y: 2.55, z: 0.0, yaw: 0.0 },
        Foothold { foot: Foot::Right, x: 2.2, y: 2.45, z: 0.0, yaw: 0.0 },
    ];
    let aim = [2.9, 2.5];
    let heuristic = DistanceToGoal::straight(aim, 0.15, 0.15);
    let options = PlanOptions { initial_epsilon: 3.0, epsilon_step: 0.0, ..PlanOptions::default() };
    let region = Goal { pose: Pose2 { x: aim[0], y: aim[1], yaw: 0.0 }, tolerance: 0.1, yaw_tolerance: 4.0 };
    let mut graph = Graph::new(&terrain, &params, &model, &options, &heuristic, region);
    graph.lazy_swings = true;
    let root = graph.add_root(start[1], start[0]).unwrap();
    let limits = Limits { max_expansions: 300, wall: None, stagnation: None, first_plan: true };
    ara_star(&mut graph, &[root], limits, std::time::Instant::now());
    let mut cut = 0;
    for id in 0..graph.nodes.len() as u32 {
        let kept = graph.valid_prefix(id);
        cut += (kept != id) as usize;
        let mut stance = start;
        for (hold, _) in graph.path(kept) {
            let i = if hold.foot == Foot::Left { 0 } else { 1 };
            let (from, top) = (stance[i], compiler::world::mm(hold.z.max(stance[i].z)));
            let swing = swing_clearance_swept(
                &terrain,
                &params,
                hold.foot,
                (from.x, from.y, from.yaw),
                (hold.x, hold.y, hold.yaw),
                top,
            );
            assert!(swing.is_ok(), "state {id}: the kept path has a blocked swing to {hold:?}: {swing:?}");
            let high = common::corridor_high(&map, &params.swinging(), &from, &hold);
            assert!(high < 500, "state {id}: the kept path swings over a wall ({high} mm) to {hold:?}");
            stance[i] = hold;
        }
    }
    assert!(cut > 0, "no state of {} was reached over a blocked swing", graph.nodes.len());
}

/// In front of the local minimum's cup A* soon stops getting closer and creeps along the wall a
/// few millimetres at a time: that is not progress, so the stagnation window (3 000 expansions)
/// ends the search before the no-plan limit of two windows (6 000), where it ended when any
/// closer state counted.
#[test]
fn creeping_along_a_wall_is_stagnation() {
    use compiler::footstep::search::{Goal, Graph, Limits, Stop, ara_star};
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let decl = scenario("minimum").unwrap();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let terrain = planning_terrain(&map, &params);
    let heuristic = goal_heuristic(&terrain, &params, &model, &options, GOAL).with_descent();
    let region = Goal { pose: GOAL, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    let mut graph = Graph::new(&terrain, &params, &model, &options, &heuristic, region);
    // Unguided: the guide now leads A* around the arm's end instead (`planner_guide`).
    graph.guide_heading = false;
    let start = goal_footholds(&model, START);
    let roots: Vec<u32> =
        [(start[1], start[0]), (start[0], start[1])].iter().filter_map(|(s, o)| graph.add_root(*s, *o).ok()).collect();
    let window = 3_000;
    let limits = Limits { max_expansions: 100_000, wall: None, stagnation: Some(window), first_plan: false };
    let r = ara_star(&mut graph, &roots, limits, std::time::Instant::now());
    assert_eq!(r.stop, Stop::Stagnated);
    assert!(r.goal.is_none());
    assert!(graph.expansions < 2 * window, "stagnated after {} expansions", graph.expansions);
}

/// At a wall's end with a 0.8 m corridor left to the map's edge A* stagnates
/// and hands over. The round it handed over in runs on until A* has a plan of its own, and only
/// then does the hand-over's plan become the incumbent: A*'s plan wins when it is cheaper, the
/// hand-over's when it is not.
#[test]
fn the_hand_over_round_runs_on_until_a_star_has_its_own_plan() {
    use compiler::footstep::search::{Goal, Graph, HandOver, Limits, ara_star_with_hand_over};
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let decl = map_decl("wall", [5.0, 5.0], 0.01, vec![wall(2.5, 2.1, 0.2, 4.2)]);
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let terrain = planning_terrain(&map, &params);
    let heuristic = goal_heuristic(&terrain, &params, &model, &options, GOAL).with_descent();
    let region = Goal { pose: GOAL, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    let start = goal_footholds(&model, START);
    let run = |handed_cost: u64| {
        let mut graph = Graph::new(&terrain, &params, &model, &options, &heuristic, region);
        graph.guide_heading = true;
        let roots: Vec<u32> = [(start[1], start[0]), (start[0], start[1])]
            .iter()
            .filter_map(|(s, o)| graph.add_root(*s, *o).ok())
            .collect();
        let mut calls = 0;
        let mut hand = |_left: u64| {
            calls += 1;
            HandOver { spent: 0, plan_cost: Some(handed_cost) }
        };
        let limits = Limits { max_expansions: 100_000, wall: None, stagnation: Some(3_000), first_plan: false };
        let r = ara_star_with_hand_over(&mut graph, &roots, limits, std::time::Instant::now(), Some(&mut hand));
        assert_eq!(calls, 1, "A* stagnates at the wall's end and hands over");
        let own = r.goal.map(|g| graph.nodes[g as usize].g as u64);
        (own, r.goal_cost as u64, r.epsilon)
    };
    // A hand-over plan of 60 k (the RRT's cost 66.6 k at 1 s): A*'s own is cheaper and wins.
    // Taken as the incumbent at once, it ended A*'s rounds before they reached the goal.
    let (own, cost, epsilon) = run(60_000);
    let own = own.expect("A* returns a plan of its own");
    assert!(own < 60_000 && cost == own, "A*'s plan {own}, the result's cost {cost}");
    assert!(epsilon.is_finite() && epsilon >= 1.0, "ε {epsilon}");
    // A hand-over plan cheaper than anything A* finds: it stands, A* returns no goal, and its
    // bound covers the incumbent.
    let (own, cost, epsilon) = run(50_000);
    assert_eq!((own, cost), (None, 50_000));
    assert!(epsilon.is_finite() && epsilon >= 1.0, "ε {epsilon}");
}

/// The RRT's extensions keep T_a's forward steps where a stance faces away from their aim (the
/// dynamic calling's `turn_toward_goal` is off for them): turning toward every random aim on
/// the spot spent their 300 expansions, and this goal behind a 4.4 cm strip (from seed 99's
/// random navigations; A* stagnates and auto hands over) had no plan within its 300 ms (E0407,
/// 90 steps at 1 s). With T_a in the extensions: 38 steps.
#[test]
fn rrt_extensions_reach_a_goal_behind_a_strip_within_the_deadline() {
    let text = "use robot thbip2\nuse gait natural\nmap arena 4 m x 4 m resolution 1 cm {\n  box at (3.24 m, 3.42 m) size (0.40 m, 0.30 m) height 50 cm yaw 82 deg\n  strip at (2.80 m, 1.03 m) size (0.91 m, 0.05 m) height 4.4 cm\n  stairs at (2.06 m, 3.48 m) facing 90 deg steps 4 rise 3.7 cm tread 26 cm\n  platform at (1.13 m, 0.47 m) size (0.60 m, 0.60 m) height 2.9 cm\n}\nmission m on arena start (2.44 m, 2.17 m) facing 90 deg {\n  navigate to (2.66 m, 0.81 m) facing 99 deg planner auto deadline 300 ms\n}\n";
    let mut db = language::SourceDb::new();
    let root = db.add("behind_strip.walk", text);
    let program = language::check_source(&mut db, root, &language::RealFs).program.expect("mission parses");
    let m = &program.missions[0];
    let map = GridMap::from_decl(m.map.as_ref().expect("a map"), &|p| std::fs::read(p)).unwrap();
    let model = compiler::robot::Model::thbip2().unwrap();
    let out = plan_mission_detailed(m, &map, &FootstepParams::from_model(&model), &PlanOptions::default());
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics.iter().map(|d| &d.message).collect::<Vec<_>>());
    let steps = out.plan.actions.iter().filter(|a| matches!(a.action, Action::Step { .. })).count();
    assert!(steps <= 45, "{steps} steps");
}
