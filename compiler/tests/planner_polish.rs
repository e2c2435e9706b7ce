//! Polishing a plan's finish: a plan's price is the sum the search charges step by step,
//! a shuffling finish is replaced by a cheaper one that the independent checker accepts, and
//! the navigates that end with budgets spent finish without backward shuffles.

mod common;

use compiler::footstep::approach::ApproachTable;
use compiler::footstep::heuristic::DistanceToGoal;
use compiler::footstep::lower::planning_terrain;
use compiler::footstep::navigate::navigate;
use compiler::footstep::polish::polish_finish;
use compiler::footstep::scenarios::{GOAL, START, map_decl, scenario};
use compiler::footstep::search::{Goal, Graph};
use compiler::footstep::{FootstepParams, PlanOptions, TransitionModel};
use compiler::plan::{Action, Foothold, MotionPlan, PlannedAction};
use compiler::world::GridMap;
use language::ir::{Foot, PlannerChoice, Pose2};
use std::time::Instant;

fn stance(x: f64, y: f64) -> [Foothold; 2] {
    let at = |foot, dy| Foothold { foot, x, y: y + dy, z: 0.0, yaw: 0.0 };
    [at(Foot::Left, 0.05), at(Foot::Right, -0.05)]
}

/// Quarter steps (4 cm) from (1.0 m, 1.5 m) to feet together at (1.6 m, 1.5 m): 16 steps where
/// four do. The polish prices it as the search would (hand-computed below) and replaces it.
#[test]
fn a_shuffling_finish_is_replaced_by_a_cheaper_valid_one() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options = PlanOptions::default();
    let map = GridMap::from_decl(&map_decl("empty", [3.0, 3.0], 0.01, vec![]), &|p| std::fs::read(p)).unwrap();
    let terrain = planning_terrain(&map, &params);
    let goal = Pose2 { x: 1.6, y: 1.5, yaw: 0.0 };
    let heuristic = DistanceToGoal::straight([goal.x, goal.y], 0.1, 0.05);
    let approach = ApproachTable::for_options(&model, &options);
    let region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
    let graph = Graph::new(&terrain, &params, &model, &options, &heuristic, region).with_approach(&approach);
    let start = stance(1.0, 1.5);
    let mut steps = Vec::new();
    let mut x = 1.0;
    for i in 0..15 {
        x += 0.04;
        let (foot, y) = if i % 2 == 0 { (Foot::Right, 1.45) } else { (Foot::Left, 1.55) };
        steps.push((Foothold { foot, x, y, z: 0.0, yaw: 0.0 }, 0.0));
    }
    steps.push((Foothold { foot: Foot::Left, x: 1.6, y: 1.55, z: 0.0, yaw: 0.0 }, 0.0));
    let p = polish_finish(&graph, start, &mut steps, 4_000, Instant::now());
    // 16 steps of 1000, swings of 40 mm (the first and the last) and 14 of 80 mm; no turns,
    // rises or obstacles.
    assert_eq!(p.cost_before, 16 * 1000 + 2 * 40 + 14 * 80);
    assert!(p.cost_after < p.cost_before && p.spent > 0 && p.spent <= 4_000, "{p:?}");
    assert!(steps.len() <= 6, "{} steps remain", steps.len());
    let mut s = start;
    for (to, _) in &steps {
        let i = usize::from(to.foot == Foot::Right);
        common::check_foothold(&map, &params, to).unwrap();
        assert!(common::in_model(&model, &s[1 - i], to), "{to:?} from {:?}", s[1 - i]);
        s[i] = *to;
    }
    let mid = ((s[0].x + s[1].x) / 2.0, (s[0].y + s[1].y) / 2.0);
    assert!((mid.0 - goal.x).hypot(mid.1 - goal.y) <= options.goal_tolerance + 1e-9, "ends at {mid:?}");
    assert!(s[0].yaw.abs() < 1e-9 && s[1].yaw.abs() < 1e-9, "feet side by side facing the goal");
    // Polishing the polished plan again finds nothing cheaper.
    let again = polish_finish(&graph, start, &mut steps.clone(), 4_000, Instant::now());
    assert_eq!(again.cost_before, p.cost_after);
    assert_eq!(again.cost_after, again.cost_before);
}

/// Navigates that end with their budgets spent, planned by A* and by the RRT: polishing keeps
/// the plan up to the last metre, lowers its cost (narrow and minimum both finish beside or
/// past the goal unpolished), and the independent checker accepts both plans.
#[test]
fn polishing_lowers_the_cost_of_budget_limited_plans_and_keeps_their_way() {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let approach = ApproachTable::for_options(&model, &PlanOptions::default());
    for (name, planner) in
        [("minimum", PlannerChoice::Auto), ("narrow", PlannerChoice::Auto), ("narrow", PlannerChoice::AStar)]
    {
        let map = GridMap::from_decl(&scenario(name).unwrap(), &|p| std::fs::read(p)).unwrap();
        let terrain = planning_terrain(&map, &params);
        let start = stance(START.x, START.y);
        let plan = |polish: bool| {
            let options = PlanOptions { polish, ..PlanOptions::default() };
            let out = navigate(
                &terrain,
                &params,
                &model,
                Some(&approach),
                &options,
                start,
                GOAL,
                planner,
                1.0,
                0,
                Default::default(),
            );
            assert!(out.failure.is_none() && out.report.epsilon > 1.0, "{name}: {:?}", out.report);
            let step = |&(to, obstacle_height): &(Foothold, f64)| PlannedAction {
                action: Action::Step { to, obstacle_height, edge_near_lift_off: false },
                statement: 0,
            };
            let plan = MotionPlan { start, actions: out.steps.iter().map(step).collect(), navigation: vec![] };
            common::check_plan(&map, &params, &model, &plan, &|_| true).unwrap_or_else(|e| panic!("{name}: {e}"));
            out
        };
        let (rough, polished) = (plan(false), plan(true));
        assert!(
            polished.report.cost < rough.report.cost,
            "{name} {planner:?}: {} vs {}",
            polished.report.cost,
            rough.report.cost
        );
        let kept = polished.steps.iter().zip(&rough.steps).take_while(|(a, b)| a.0 == b.0).count();
        let near = |h: &Foothold| (h.x - GOAL.x).hypot(h.y - GOAL.y) <= compiler::footstep::polish::RADIUS + 0.3;
        assert!(rough.steps[kept..].iter().all(|(h, _)| near(h)), "{name}: a step before the last metre changed");
    }
}
