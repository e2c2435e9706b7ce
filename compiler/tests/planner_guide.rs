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
