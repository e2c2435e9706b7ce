//! The heading guide of A*'s first round: the geodesic's descent points the way a path goes,
//! and with the guide A* alone gets around the local minimum it could not leave before.

mod common;

use compiler::footstep::heuristic::DistanceToGoal;
use compiler::footstep::scenarios::*;
use compiler::footstep::validity::check_radius;
use compiler::footstep::*;
use compiler::world::GridMap;
use compiler::world::terrain::Terrain;
use language::ir::{Feature, FeatureKind, Motion, PlannerChoice};

fn angle_between(a: f64, b: f64) -> f64 {
    compiler::footstep::search::wrap(a - b).abs()
}

#[test]
fn the_descent_points_at_the_goal_in_the_open_and_along_a_wall_beside_one() {
    let params = FootstepParams::default();
    let wall = Feature {
        kind: FeatureKind::Box { center: [2.5, 2.0], size: [0.2, 3.0], yaw: 0.0, height: 0.5 },
        span: Default::default(),
    };
    let map = GridMap::from_decl(&map_decl("wall", [5.0, 5.0], 0.01, vec![wall]), &|p| std::fs::read(p)).unwrap();
    let terrain = Terrain::new(&map, check_radius(&params, 0.01), params.sole_outer + 0.01, params.flatness);
    let goal = [4.5, 2.5];
    let h = DistanceToGoal::new(&terrain, goal, 0.1, [goal, goal], 0.1, params.step_over_height, params.sole_outer)
        .with_descent();
    // In the open beyond the wall: straight at the goal.
    let d = h.descent(3.5, 1.5).expect("a descent");
    assert!(angle_between(d, (2.5f64 - 1.5).atan2(4.5 - 3.5)) < 0.2, "{d}");
    // Facing the wall's middle from the start side: along it, up toward its end at y = 3.5 m.
    let d = h.descent(2.2, 2.0).expect("a descent");
    assert!(angle_between(d, std::f64::consts::FRAC_PI_2) < 0.3, "{d}");
    // Inside the wall: nothing.
    assert!(h.descent(2.5, 2.0).is_none());
}

#[test]
fn astar_alone_gets_around_the_local_minimum_with_the_guide() {
    let decl = scenario("minimum").unwrap();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let params = FootstepParams::default();
    let m = mission(Some(decl), START, vec![nav(GOAL, PlannerChoice::AStar, 1.0)]);
    let plan =
        |heading_guide| plan_mission_detailed(&m, &map, &params, &PlanOptions { heading_guide, ..Default::default() });
    let guided = plan(true);
    assert!(guided.diagnostics.is_empty(), "{:?}", guided.diagnostics);
    let nav_steps = |i: usize| matches!(m.statements[i].motion, Motion::Navigate { .. });
    common::check_plan(&map, &params, &model, &guided.plan, &nav_steps).unwrap();
    assert!(guided.plan.navigation[0].epsilon.is_finite());
    // Without the guide the same budget ends in the U (E0407).
    let unguided = plan(false);
    assert_eq!(unguided.diagnostics.first().map(|d| d.code), Some("E0407"), "{:?}", unguided.diagnostics);
}

/// Follows the guide's bearings from `from` in 2 cm steps until within 0.2 m of `goal`: the
/// closest approach (m) to the boxes `[x0, y0, x1, y1]` on the way, `None` if it never arrives.
fn walk_descent(h: &DistanceToGoal, from: [f64; 2], goal: [f64; 2], boxes: &[[f64; 4]]) -> Option<f64> {
    let (mut p, mut closest) = (from, f64::INFINITY);
    for _ in 0..2000 {
        if (p[0] - goal[0]).hypot(p[1] - goal[1]) < 0.2 {
            return Some(closest);
        }
        for b in boxes {
            let dx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
            let dy = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
            closest = closest.min(dx.hypot(dy));
        }
        let d = h.descent(p[0], p[1])?;
        p = [p[0] + 0.02 * d.cos(), p[1] + 0.02 * d.sin()];
    }
    None
}

fn guide_on(boxes: &[[f64; 4]], goal: [f64; 2], crowding: f32) -> DistanceToGoal {
    let params = FootstepParams::default();
    let features = boxes
        .iter()
        .map(|b| Feature {
            kind: FeatureKind::Box {
                center: [(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0],
                size: [b[2] - b[0], b[3] - b[1]],
                yaw: 0.0,
                height: 0.5,
            },
            span: Default::default(),
        })
        .collect();
    let map = GridMap::from_decl(&map_decl("walls", [5.0, 5.0], 0.01, features), &|p| std::fs::read(p)).unwrap();
    let terrain = Terrain::new(&map, check_radius(&params, 0.01), params.sole_outer + 0.01, params.flatness);
    DistanceToGoal::new(&terrain, goal, 0.1, [goal, goal], 0.1, params.step_over_height, params.sole_outer)
        .with_descent_crowding(crowding)
}

#[test]
fn the_descent_rounds_a_wall_end_wider_and_still_takes_a_narrow_gap() {
    let goal = [4.5, 2.5];
    let crowding = compiler::footstep::heuristic::GUIDE_CROWDING;
    // Beside the end of a wall (x 2.4 … 2.6 m, up to y = 3.5 m), on the start side: the exact
    // distances point at the corner the shortest ankle path grazes; with the crowding cost the
    // way goes on up along the wall and round its end with room.
    let wall = [[2.4, 0.5, 2.6, 3.5]];
    let (exact, crowded) = (guide_on(&wall, goal, 0.0), guide_on(&wall, goal, crowding));
    let north = std::f64::consts::FRAC_PI_2;
    let bearing = |h: &DistanceToGoal, x: f64, y: f64| h.descent(x, y).expect("a descent");
    // 10 cm from the wall, 30 cm below its end.
    assert!(angle_between(bearing(&exact, 2.3, 3.2), north) > 0.6, "{}", bearing(&exact, 2.3, 3.2));
    assert!(angle_between(bearing(&crowded, 2.3, 3.2), north) < 0.3, "{}", bearing(&crowded, 2.3, 3.2));
    // 20 cm from the wall, 10 cm below its end: the exact way heads at the end face.
    assert!(bearing(&exact, 2.2, 3.4).abs() < 0.2, "{}", bearing(&exact, 2.2, 3.4));
    assert!(bearing(&crowded, 2.2, 3.4) > 0.6, "{}", bearing(&crowded, 2.2, 3.4));
    // Through a 0.5 m gap, narrower than twice the berth: following the bearings still takes it.
    let walls = [[2.4, 0.0, 2.6, 3.0], [2.4, 3.5, 2.6, 5.0]];
    let closest = walk_descent(&guide_on(&walls, goal, crowding), [1.5, 2.5], goal, &walls).expect("through the gap");
    assert!(closest < 0.25, "{closest}");
}

#[test]
fn astar_alone_finds_a_first_plan_around_corners_in_few_expansions() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    // Before the bearings kept a berth: 16.7 k (narrow) and 79.6 k (minimum) expansions.
    for (name, most) in [("narrow", 3_000), ("minimum", 1_000)] {
        let map = GridMap::from_decl(&scenario(name).unwrap(), &|p| std::fs::read(p)).unwrap();
        let terrain = compiler::footstep::lower::planning_terrain(&map, &params);
        let out = compiler::footstep::navigate::navigate(
            &terrain,
            &params,
            &model,
            None,
            &options,
            compiler::footstep::navigate::goal_footholds(&model, START),
            GOAL,
            PlannerChoice::AStar,
            1.0,
            0,
            Default::default(),
        );
        assert!(out.failure.is_none(), "{name}: {:?}", out.failure);
        let (expansions, _) = out.first_solution.expect("a first plan");
        assert!(expansions <= most, "{name}: first plan after {expansions} expansions");
    }
}

/// Navigates on `map` from `start` to `goal` with `planner` and `deadline` (s).
fn navigate_on(
    map: &GridMap,
    start: language::ir::Pose2,
    goal: language::ir::Pose2,
    planner: PlannerChoice,
    deadline: f64,
) -> compiler::footstep::navigate::NavOutcome {
    use compiler::footstep::approach::ApproachTable;
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let table = ApproachTable::for_options(&model, &options);
    let terrain = compiler::footstep::lower::planning_terrain(map, &params);
    compiler::footstep::navigate::navigate(
        &terrain,
        &params,
        &model,
        Some(&table),
        &options,
        compiler::footstep::navigate::goal_footholds(&model, start),
        goal,
        planner,
        deadline,
        0,
        Default::default(),
    )
}

/// A goal behind the start on open floor. The start faces away from a goal in sight, so the
/// dynamic calling expands T_b's turns and T_c's pivots and the stance turns on the spot (14–26
/// steps, the first plan after 18–26 expansions). With T_a alone there, as before session 20, it turned round on
/// forward, gently curving steps: two arcs and the walk between, 30–40 steps, after up to 500
/// expansions with the open-floor guide (A* alone had no plan after 100 k expansions for a goal
/// 1 m behind).
#[test]
fn a_goal_behind_the_start_on_open_floor_is_planned_by_a_star() {
    use language::ir::Pose2;
    let map = GridMap::from_decl(&map_decl("open", [5.0, 5.0], 0.01, vec![]), &|p| std::fs::read(p)).unwrap();
    let start = Pose2 { x: 2.5, y: 2.5, yaw: 0.0 };
    for (back, goal_yaw) in [(1.0, 0.0), (1.0, 180.0), (2.0, 0.0), (2.0, 180.0)] {
        let goal = Pose2 { x: 2.5 - back, y: 2.5, yaw: f64::to_radians(goal_yaw) };
        let case = format!("{back} m behind, facing {goal_yaw}°");
        let astar = navigate_on(&map, start, goal, PlannerChoice::AStar, 1.0);
        assert!(astar.failure.is_none(), "{case}: {:?}", astar.failure);
        let (expansions, _) = astar.first_solution.expect("a first plan");
        eprintln!("{case}: first plan after {expansions} expansions, {} steps", astar.steps.len());
        assert!(expansions <= 100, "{case}: first plan after {expansions} expansions");
        // Turning on the spot, the walk and the turn into the goal's heading: no arcs.
        assert!(astar.steps.len() <= 28, "{case}: {} steps", astar.steps.len());
        let auto = navigate_on(&map, start, goal, PlannerChoice::Auto, 0.3);
        assert!(auto.failure.is_none(), "{case}, auto: {:?}", auto.failure);
        assert_eq!(auto.report.planner, "A*", "{case}: auto keeps A*'s plan");
        assert!(auto.steps.len() <= 28, "{case}, auto: {} steps", auto.steps.len());
    }
}

/// A start facing away from its goal 0.37 m from the map's edge, which is no clear area: the
/// guided round starts with the descent guide alone, stalls once the stance has walked into the
/// open still facing away, and only then orders by the open-floor guide. Without that switch
/// auto handed over to the RRT and had no plan within 300 ms (E0407; seed 7 of the random
/// campaign).
#[test]
fn a_start_facing_away_by_the_maps_edge_takes_up_the_open_floor_guide_when_it_stalls() {
    use language::ir::Pose2;
    let strip = FeatureKind::Strip { center: [0.91, 2.31], size: [1.09, 0.05], yaw: 0.0, height: 0.05 };
    let map = four_metre_map(0.01, strip);
    let start = Pose2 { x: 3.63, y: 1.57, yaw: f64::to_radians(270.0) };
    let goal = Pose2 { x: 2.87, y: 3.12, yaw: f64::to_radians(-75.0) };
    assert_a_star_plans(&navigate_on(&map, start, goal, PlannerChoice::Auto, 0.3), 45);
}

/// A start facing away from its goal 0.2 m from a low platform (a 2 cm map, 2 m to a goal
/// behind it): A* stalls within its window and auto hands over. The RRT's extensions order by
/// the open-floor guide toward their aim in any heading, so the RRT turns the stance round too
/// (37 steps; with only its straight-line bound it had no plan at 300 ms, and on the empty map
/// none at 1 s and 100 steps at 3 s). Under auto, whose RRT spends half of what is left
/// (`navigate::RRT_SHARE`), A* plans it with the rest, cheaper.
#[test]
fn the_rrt_turns_a_stance_round_beside_a_platform_and_auto_keeps_a_stars_plan() {
    use language::ir::Pose2;
    let platform = FeatureKind::Platform { center: [3.19, 0.92], size: [0.60, 0.60], yaw: 0.0, height: 0.038 };
    let map = four_metre_map(0.02, platform);
    let start = Pose2 { x: 2.88, y: 1.42, yaw: 0.0 };
    let goal = Pose2 { x: 1.16, y: 2.39, yaw: f64::to_radians(160.0) };
    let rrt = navigate_on(&map, start, goal, PlannerChoice::Rrt, 0.3);
    assert!(rrt.failure.is_none(), "{:?}", rrt.failure);
    assert!(rrt.steps.len() <= 40, "the RRT's plan: {} steps", rrt.steps.len());
    assert_a_star_plans(&navigate_on(&map, start, goal, PlannerChoice::Auto, 0.3), 36);
}

/// A goal 25 m ahead across a hall of pillars, the start facing it on open floor: far beyond
/// the open-floor guide's table, whose straight way at T_a's stride asks more than the
/// distance bound in any heading and sees no pillars, so the start does not count as facing
/// away. When it did, the first plan came after 26.8 k expansions instead of 242.
#[test]
fn a_far_goal_straight_ahead_keeps_the_descent_guide() {
    use language::ir::Pose2;
    let pillar = |i: usize, j: usize| {
        let (x, y) = (3.0 + 2.0 * i as f64, 2.0 + 2.75 * j as f64 + 0.6 * ((i + j) % 2) as f64);
        Feature {
            kind: FeatureKind::Box { center: [x, y], size: [0.5, 0.5], yaw: 0.0, height: 0.5 },
            span: Default::default(),
        }
    };
    let pillars = (0..12).flat_map(|i| (0..5).map(move |j| pillar(i, j))).collect();
    let map = GridMap::from_decl(&map_decl("hall", [30.0, 15.0], 0.05, pillars), &|p| std::fs::read(p)).unwrap();
    let (start, goal) = (Pose2 { x: 1.0, y: 7.5, yaw: 0.0 }, Pose2 { x: 26.0, y: 7.0, yaw: 0.0 });
    let out = navigate_on(&map, start, goal, PlannerChoice::AStar, 0.1);
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let (expansions, _) = out.first_solution.expect("a first plan");
    assert!(expansions <= 1_000, "first plan after {expansions} expansions");
}

/// A 4 m × 4 m map at `resolution` (m) with one feature.
fn four_metre_map(resolution: f64, kind: FeatureKind) -> GridMap {
    let feature = Feature { kind, span: Default::default() };
    GridMap::from_decl(&map_decl("one", [4.0, 4.0], resolution, vec![feature]), &|p| std::fs::read(p)).unwrap()
}

/// The navigate planned, by A* (under auto: not the RRT's plan), in at most `most_steps` steps.
fn assert_a_star_plans(out: &compiler::footstep::navigate::NavOutcome, most_steps: usize) {
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert_eq!(out.report.planner, "A*");
    assert!(out.steps.len() <= most_steps, "{} steps", out.steps.len());
}
