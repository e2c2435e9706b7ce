//! Every planned footstep is checked by the independent checker in `common`: valid on the map,
//! soles apart, rises and swings within the robot's reach, navigate steps inside the model.

mod common;

use compiler::footstep::scenarios::*;
use compiler::footstep::*;
use compiler::world::GridMap;
use language::ir::{Motion, PlannerChoice, Pose2};

fn plan(
    decl: Option<language::ir::MapDecl>,
    start: Pose2,
    motions: Vec<Motion>,
) -> (GridMap, language::ir::Mission, PlanOutcome) {
    let map = match &decl {
        Some(d) => GridMap::from_decl(d, &|p| std::fs::read(p)).unwrap(),
        None => GridMap::flat(),
    };
    let m = mission(decl, start, motions);
    let out = plan_mission_detailed(&m, &map, &FootstepParams::default(), &PlanOptions::default());
    (map, m, out)
}

fn check(map: &GridMap, m: &language::ir::Mission, out: &PlanOutcome) -> [compiler::plan::Foothold; 2] {
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let nav = |i: usize| matches!(m.statements[i].motion, Motion::Navigate { .. });
    common::check_plan(map, &FootstepParams::default(), &model, &out.plan, &nav).unwrap()
}

#[test]
fn scenario_plans_pass_the_independent_checker() {
    for name in ["strips", "platforms"] {
        let (map, m, out) = plan(scenario(name), START, vec![nav(GOAL, PlannerChoice::AStar, 0.1)]);
        assert!(out.diagnostics.is_empty(), "{name}: {:?}", out.diagnostics);
        let end = check(&map, &m, &out);
        let mid = ((end[0].x + end[1].x) / 2.0, (end[0].y + end[1].y) / 2.0);
        assert!((mid.0 - GOAL.x).hypot(mid.1 - GOAL.y) <= 0.04 + 1e-9, "{name}: ends at {mid:?}");
        assert!((end[0].yaw - end[1].yaw).abs() < 1e-9, "{name}: feet not parallel at the goal");
        assert!(common::sole_distance(&FootstepParams::default(), &end[0], &end[1]) > 0.0);
    }
}

/// The last metres need turning and sideways steps (issue 4: "gets within 0.25 m, then cannot
/// finish"): a narrow passage, a sideways goal and a diagonal goal with a new heading all plan,
/// end inside the goal region side by side, and pass the checker.
#[test]
fn goals_needing_sideways_and_turning_steps_plan() {
    let empty = || Some(map_decl("empty", [5.0, 5.0], 0.01, vec![]));
    let cases = [
        ("narrow", scenario("narrow"), GOAL),
        ("sideways", empty(), Pose2 { x: 0.5, y: 2.9, yaw: 0.0 }),
        ("diagonal", empty(), Pose2 { x: 4.5, y: 3.5, yaw: -0.6 }),
    ];
    for (name, decl, goal) in cases {
        let (map, m, out) = plan(decl, START, vec![nav(goal, PlannerChoice::AStar, 0.4)]);
        assert!(out.diagnostics.is_empty(), "{name}: {:?}", out.diagnostics);
        let end = check(&map, &m, &out);
        let mid = ((end[0].x + end[1].x) / 2.0, (end[0].y + end[1].y) / 2.0);
        assert!((mid.0 - goal.x).hypot(mid.1 - goal.y) <= 0.04 + 1e-9, "{name}: ends at {mid:?}");
        let yaw_err =
            (end[0].yaw - goal.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!(yaw_err.abs() <= 0.1 + 1e-9, "{name}: heading {} for {}", end[0].yaw, goal.yaw);
        assert!((end[0].yaw - end[1].yaw).abs() < 1e-9, "{name}: feet not parallel at the goal");
    }
}

#[test]
fn platform_plan_changes_height_within_step_height() {
    let (map, m, out) = plan(scenario("platforms"), START, vec![nav(GOAL, PlannerChoice::AStar, 0.1)]);
    check(&map, &m, &out);
    let top = out.plan.actions.iter().filter_map(|a| match a.action {
        compiler::plan::Action::Step { to, .. } => Some(to.z),
        _ => None,
    });
    let top = top.fold(0.0, f64::max);
    assert!((top - 0.08).abs() < 1e-9, "the route crosses the 8 cm platform, highest foothold {top}");
}

#[test]
fn statements_become_checked_footsteps() {
    let stairs = language::ir::Feature {
        kind: language::ir::FeatureKind::Stairs {
            at: [2.0, 1.0],
            facing: 0.0,
            steps: 3,
            rise: 0.03,
            tread: 0.18,
            width: 0.8,
        },
        span: Default::default(),
    };
    let decl = map_decl("room", [4.0, 2.0], 0.01, vec![stairs]);
    let motions = vec![
        Motion::Walk { distance: 0.64, direction: 0.0 },
        Motion::Turn { angle: std::f64::consts::FRAC_PI_2 },
        Motion::Turn { angle: -std::f64::consts::FRAC_PI_2 },
        Motion::Sidestep { distance: 0.1 },
        Motion::Sidestep { distance: -0.1 },
        Motion::Stairs { up: true, steps: 3 },
        Motion::Kick { foot: language::ir::Foot::Right, strength: 0.8, direction: 0.0 },
    ];
    let (map, m, out) = plan(Some(decl), Pose2 { x: 0.5, y: 1.0, yaw: 0.0 }, motions);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    let end = check(&map, &m, &out);
    assert!((end[0].z - 0.09).abs() < 1e-9 && (end[1].z - 0.09).abs() < 1e-9, "on the third tread: {end:?}");
    // Walk 0.64 m in 0.16 m steps: 4 strides + the closing step, exact positions.
    let walk: Vec<_> = out.plan.actions.iter().filter(|a| a.statement == 0).collect();
    assert_eq!(walk.len(), 5);
    let xs: Vec<f64> = walk
        .iter()
        .map(|a| match a.action {
            compiler::plan::Action::Step { to, .. } => to.x,
            _ => f64::NAN,
        })
        .collect();
    for (x, want) in xs.iter().zip([0.66, 0.82, 0.98, 1.14, 1.14]) {
        assert!((x - want).abs() < 1e-9, "walk footholds {xs:?}");
    }
    assert!(matches!(out.plan.actions.last().unwrap().action, compiler::plan::Action::Kick { .. }));
}

#[test]
fn turn_lands_exactly_on_the_requested_heading() {
    let (map, m, out) = plan(None, Pose2 { x: 0.0, y: 0.0, yaw: 0.3 }, vec![Motion::Turn { angle: 1.0 }]);
    assert!(out.diagnostics.is_empty());
    let end = check(&map, &m, &out);
    for f in end {
        assert!((f.yaw - 1.3).abs() < 1e-12);
    }
    // 1 rad at most 0.25 rad a step: 4 increments of two steps.
    assert_eq!(out.plan.actions.len(), 8);
}
