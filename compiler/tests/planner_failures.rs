//! Each failure names its blocking constraint with its own code.

use compiler::footstep::scenarios::*;
use compiler::footstep::*;
use compiler::world::GridMap;
use language::ir::{Feature, FeatureKind, Motion, PlannerChoice, Pose2};

fn feature(kind: FeatureKind) -> Feature {
    Feature { kind, span: Default::default() }
}

fn bx(cx: f64, cy: f64, sx: f64, sy: f64, h: f64) -> Feature {
    feature(FeatureKind::Box { center: [cx, cy], size: [sx, sy], yaw: 0.0, height: h })
}

fn run(features: Vec<Feature>, start: Pose2, motions: Vec<Motion>) -> PlanOutcome {
    let decl = map_decl("m", [5.0, 5.0], 0.01, features);
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    plan_mission_detailed(
        &mission(Some(decl), start, motions),
        &map,
        &FootstepParams::default(),
        &PlanOptions::default(),
    )
}

/// Plans `motions` from [`START`] on the bench scenario `name`.
fn on_scenario(name: &str, motions: Vec<Motion>, options: &PlanOptions) -> PlanOutcome {
    let decl = scenario(name).unwrap();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    plan_mission_detailed(&mission(Some(decl), START, motions), &map, &FootstepParams::default(), options)
}

fn code(out: &PlanOutcome) -> &'static str {
    out.diagnostics.first().map(|d| d.code).unwrap_or("none")
}

#[test]
fn start_pose_invalid() {
    let out = run(vec![bx(0.5, 2.5, 0.4, 0.4, 0.5)], START, vec![nav(GOAL, PlannerChoice::AStar, 0.2)]);
    assert_eq!(code(&out), "E0403");
    assert!(out.diagnostics[0].message.contains("obstacle"), "{}", out.diagnostics[0].message);
}

#[test]
fn goal_in_collision() {
    let out = run(vec![bx(4.5, 2.5, 0.3, 0.3, 0.5)], START, vec![nav(GOAL, PlannerChoice::AStar, 0.2)]);
    assert_eq!(code(&out), "E0404");
    assert_eq!(out.diagnostics[0].primary.span.start, 0, "points at the navigate statement");
}

#[test]
fn rise_too_high() {
    // The goal stands on a 10 cm platform; the step height is 4 cm.
    let plat = feature(FeatureKind::Platform { center: [4.2, 2.5], size: [1.2, 1.2], yaw: 0.0, height: 0.10 });
    let out = run(vec![plat], START, vec![nav(GOAL, PlannerChoice::AStar, 0.02)]);
    assert_eq!(code(&out), "E0405", "{:?}", out.diagnostics);
    assert!(out.diagnostics[0].message.contains("10.0 cm"), "{}", out.diagnostics[0].message);
}

#[test]
fn a_start_on_a_platform_a_little_above_the_step_height_names_the_rise_not_the_deadline() {
    // 4.3 cm against the 4 cm step height: within the map's 5 mm flatness tolerance, which the
    // map-level blocker search allows, but not a step the planner takes. The search runs out
    // of budget on the platform top.
    let height = FootstepParams::default().step_height + 0.003;
    let plat = feature(FeatureKind::Platform { center: [0.6, 2.5], size: [0.6, 0.6], yaw: 0.0, height });
    let out = run(vec![plat], START, vec![nav(GOAL, PlannerChoice::AStar, 0.05)]);
    assert_eq!(code(&out), "E0405", "{:?}", out.diagnostics);
    let message = &out.diagnostics[0].message;
    assert!(message.contains("rise of 4.3 cm at (0.91 m, 2.50 m)"), "the edge toward the goal: {message}");
}

#[test]
fn no_passage_wider_than_the_stance() {
    // A wall across the map with a 10 cm slot.
    let walls = vec![bx(2.5, 1.2, 0.2, 2.6, 0.5), bx(2.5, 3.8, 0.2, 2.4, 0.5)];
    let out = run(walls, START, vec![nav(GOAL, PlannerChoice::AStar, 0.02)]);
    assert_eq!(code(&out), "E0406", "{:?}", out.diagnostics);
    assert!(out.diagnostics[0].message.contains("no passage wider than the stance"), "{}", out.diagnostics[0].message);
}

#[test]
fn deadline_returns_the_partial_plan() {
    let decl = scenario("strips").unwrap();
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let m = mission(Some(decl), START, vec![nav(GOAL, PlannerChoice::AStar, 0.0002)]);
    let out = plan_mission_detailed(&m, &map, &FootstepParams::default(), &PlanOptions::default());
    assert_eq!(code(&out), "E0407");
    assert!(!out.plan.actions.is_empty(), "the partial plan is kept");
    assert!(out.navigations[0].1.stuck.is_some());
    assert!(plan_mission(&m, &map, &FootstepParams::default(), &PlanOptions::default()).is_err());
}

#[test]
fn a_long_deadline_ends_at_the_search_memory_budget_with_the_best_plan() {
    // 20 s of deadline is a budget of 2 M expansions; 4 MB of search memory lasts far fewer.
    let options = PlanOptions { max_search_bytes: 4_000_000, ..PlanOptions::default() };
    let out = on_scenario("strips", vec![nav(GOAL, PlannerChoice::AStar, 20.0)], &options);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    let capped = &out.navigations[0].1;
    assert!(capped.report.memory_capped, "{:?}", capped.report);
    assert!(capped.report.expansions < 200_000 && capped.report.epsilon.is_finite(), "{:?}", capped.report);
    // Checked every 64 expansions: the graph may pass the budget by what those added.
    assert!(capped.memory_bytes < 5_000_000, "{} bytes", capped.memory_bytes);
    // The default budget leaves a navigate with the default deadline alone.
    let out = on_scenario("strips", vec![nav(GOAL, PlannerChoice::AStar, 1.0)], &PlanOptions::default());
    assert!(!out.navigations[0].1.report.memory_capped && out.navigations[0].1.report.expansions >= 100_000);
}

#[test]
fn a_memory_budget_spent_before_any_plan_says_so() {
    let options = PlanOptions { max_search_bytes: 1, ..PlanOptions::default() };
    let out = on_scenario("strips", vec![nav(GOAL, PlannerChoice::AStar, 1.0)], &options);
    assert_eq!(code(&out), "E0407", "{:?}", out.diagnostics);
    let d = &out.diagnostics[0];
    assert!(d.message.starts_with("search memory budget (0.0 MB) reached after 0 footsteps"), "{}", d.message);
    assert!(!d.help.as_deref().unwrap_or("").contains("deadline"), "raising the deadline would not help");
}

#[test]
fn statement_steps_are_never_clipped() {
    // A box 0.5 m ahead: walking 1 m runs into it.
    let out = run(vec![bx(1.2, 2.5, 0.3, 0.6, 0.5)], START, vec![Motion::Walk { distance: 1.0, direction: 0.0 }]);
    assert_eq!(code(&out), "E0409", "{:?}", out.diagnostics);
    // A step length beyond the reach.
    let mut m = mission(None, START, vec![Motion::Walk { distance: 1.0, direction: 0.0 }]);
    m.statements[0].gait.step_length = 0.3;
    let out = plan_mission_detailed(&m, &GridMap::flat(), &FootstepParams::default(), &PlanOptions::default());
    assert_eq!(code(&out), "E0410");
    assert!(out.plan.actions.is_empty(), "no shortened step was emitted");
    // No stairs ahead.
    let out = run(vec![], START, vec![Motion::Stairs { up: true, steps: 2 }]);
    assert_eq!(code(&out), "E0411");
    // A platform too high to step onto.
    let plat = feature(FeatureKind::Platform { center: [1.5, 2.5], size: [0.8, 0.8], yaw: 0.0, height: 0.10 });
    let out = run(vec![plat], START, vec![Motion::Platform { up: true }]);
    assert_eq!(code(&out), "E0405", "{:?}", out.diagnostics);
}

#[test]
fn a_backward_step_too_long_says_how_far_back_the_robot_reaches() {
    let backward = |step_length: f64| {
        let mut m = mission(None, START, vec![Motion::Walk { distance: 0.5, direction: std::f64::consts::PI }]);
        m.statements[0].gait.step_length = step_length;
        plan_mission_detailed(&m, &GridMap::flat(), &FootstepParams::default(), &PlanOptions::default())
    };
    let out = backward(0.12);
    assert_eq!(code(&out), "E0410", "{:?}", out.diagnostics);
    let help = out.diagnostics[0].help.as_deref().unwrap_or("");
    assert!(help.contains("backward") && help.contains("0.08 m"), "{help}");
    // The hint's step length walks.
    let out = backward(0.08);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    assert!(!out.plan.actions.is_empty());
}

#[test]
fn map_declaration_errors() {
    let decl = map_decl("m", [5.0, 5.0], 0.0, vec![]);
    assert_eq!(GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap_err().code, "E0402");
    let decl = map_decl("m", [5.0, 5.0], 0.01, vec![bx(9.0, 9.0, 0.2, 0.2, 0.5)]);
    assert_eq!(GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap_err().code, "E0402");
}
