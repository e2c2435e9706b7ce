//! Plans the gait cannot walk. The planner's transition model only bounds what the legs can do:
//! a long step onto or off a platform, or one the lattice rounds past 0.20 m, can fold or
//! overstretch a leg (E0501). Where the gait rejects a `navigate`'s swing, `compile` plans again
//! without it and without every swing that asks more of the legs. Each mission here came from a
//! random campaign (the first from seed 99's 400 navigations):
//! its first plan is rejected, and the mission verifies after planning again.

use compiler::footstep::{FootstepParams, PlanOptions, plan_mission};
use compiler::pipeline::{CompileOptions, compile, compile_plan};
use compiler::robot::Model;
use compiler::world::GridMap;
use language::{RealFs, SourceDb, check_source};

/// The program of a mission on `map` (a 4 m × 4 m map's resolution and features) with `body`.
fn program(map: &str, body: &str) -> (SourceDb, language::ir::Program) {
    let text = format!("use robot thbip2\nuse gait natural\nmap arena 4 m x 4 m {map}\n{body}\n");
    let mut db = SourceDb::new();
    let root = db.add("replan.walk", &text);
    let program = check_source(&mut db, root, &RealFs).program.expect("mission parses");
    (db, program)
}

/// `map` and the mission's one `navigate` (start and goal): the first plan must be rejected with
/// `first_error`, and the compiled mission must verify without the swings it rejected.
fn check(map: &str, navigate: &str, first_error: &str) -> compiler::pipeline::Compiled {
    let (db, program) = program(map, navigate);
    let mission = &program.missions[0];
    let model = Model::thbip2().expect("robot");
    let world = GridMap::from_decl(mission.map.as_ref().expect("a map"), &|p| std::fs::read(p)).expect("map");
    let params = FootstepParams::from_model(&model);
    let first = plan_mission(mission, &world, &params, &PlanOptions::default()).expect("a first plan");
    let terrain = |x: f64, y: f64| world.height_at(x, y);
    let rejected = compile_plan(&db, &model, mission, &first, &terrain, &CompileOptions::default())
        .expect_err("the first plan is one the gait can walk: this mission no longer tests planning again");
    assert!(rejected.iter().any(|d| d.code == first_error), "first plan: {rejected:#?}");

    let c = compile(&db, mission, &CompileOptions::default()).unwrap_or_else(|d| panic!("not planned around: {d:#?}"));
    let nav = &c.plan.navigation[0];
    assert!(nav.avoided > 0, "verified without avoiding a swing: {nav:?}");
    assert_ne!(c.plan.actions, first.actions);
    c
}

#[test]
fn a_step_the_leg_cannot_reach_is_planned_again() {
    // The first plan has a step the right leg cannot follow at t = 25.6 s: its ankle would
    // pitch to −1.007 rad, past its −1.0 rad limit (seed 99's navigation 162 since session 20's
    // dynamic calling; the mission before got a first plan the gait walks).
    check(
        "resolution 5 cm {\n  platform at (2.19 m, 1.41 m) size (0.60 m, 0.60 m) height 4.8 cm\n  box at (2.85 m, 0.61 m) size (0.40 m, 0.30 m) height 50 cm yaw 78 deg\n}",
        "mission m on arena start (1.54 m, 1.96 m) facing 90 deg {\n  navigate to (3.17 m, 0.58 m) facing 110 deg planner auto deadline 300 ms\n}",
        "E0501",
    );
}

#[test]
fn an_rrt_step_a_leg_cannot_follow_is_planned_again_and_the_result_is_deterministic() {
    // The RRT's first plan takes a step at t = 7.7 s, leaving the 4.6 cm platform the start
    // stands on, that the left leg cannot follow: its ankle would pitch to −1.003 rad, past its
    // −1.0 rad limit (seed 7's navigation 50 under `planner rrt`, since session 20's
    // dynamic calling; the missions before, a step on a 5 cm map's stairs and a lattice-rounded
    // 0.202 m step up a 4.6 cm tread, got first plans the gait walks); planning again with the
    // seeded RRT is deterministic too.
    let map = "resolution 1 cm {\n  platform at (1.81 m, 3.07 m) size (0.60 m, 0.60 m) height 2.7 cm\n  platform at (2.89 m, 1.98 m) size (0.60 m, 0.60 m) height 2.3 cm\n  platform at (0.71 m, 0.63 m) size (0.60 m, 0.60 m) height 4.6 cm\n}";
    let nav = "mission m on arena start (0.56 m, 0.79 m) facing 0 deg {\n  navigate to (3.28 m, 0.52 m) facing 68 deg planner rrt deadline 300 ms\n}";
    let a = check(map, nav, "E0501");
    let b = check(map, nav, "E0501");
    assert!(a.bundle.to_bytes() == b.bundle.to_bytes(), "planning again is not deterministic");
}

/// The platform mission of the next test with a 6 cm foot lift: every rising leg stepping up
/// 5 cm folds until a level sole would need more dorsiflexion than the ankle has (E0501 on every
/// plan before the swing soles leaned toe-down); now it walks, the ankles inside their limits.
#[test]
fn a_high_foot_lift_onto_a_platform_walks_with_its_swing_soles_leaned() {
    let (db, program) = program(
        "resolution 1 cm {\n  platform at (2.00 m, 1.50 m) size (1.00 m, 1.00 m) height 5 cm\n}",
        "mission m on arena start (0.80 m, 1.50 m) facing 0 deg {\n  set foot_lift 6 cm\n  navigate to (2.00 m, 1.50 m) facing 0 deg planner astar deadline 50 ms\n}",
    );
    let c = compile(&db, &program.missions[0], &CompileOptions::default())
        .unwrap_or_else(|d| panic!("{:#?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()));
    let model = compiler::robot::Model::thbip2().unwrap();
    for name in ["l_ankle_pitch", "r_ankle_pitch"] {
        let j = model.joint_index(name).expect("joint");
        let lo = c.motion.q.iter().map(|q| q[j]).fold(f64::INFINITY, f64::min);
        assert!(lo >= model.joints[j].lower, "{name} down to {lo}");
    }
}

#[test]
fn a_navigate_the_gait_cannot_walk_whatever_the_plan_keeps_its_diagnostic() {
    // A 12 cm foot lift folds every rising leg stepping up 5 cm further than a leaned sole can
    // take (on the flat it walks): no plan onto the platform walks.
    let (db, program) = program(
        "resolution 1 cm {\n  platform at (2.00 m, 1.50 m) size (1.00 m, 1.00 m) height 5 cm\n}",
        "mission m on arena start (0.80 m, 1.50 m) facing 0 deg {\n  set foot_lift 12 cm\n  navigate to (2.00 m, 1.50 m) facing 0 deg planner astar deadline 50 ms\n}",
    );
    let errors = compile(&db, &program.missions[0], &CompileOptions::default()).expect_err("a plan walked");
    let e = errors.iter().find(|d| d.code == "E0501").unwrap_or_else(|| panic!("{errors:#?}"));
    let (line, _) = db.line_col(e.primary.span);
    assert_eq!(line, 8, "on the navigate: {e:#?}");
    let help = e.help.as_deref().unwrap_or("");
    assert!(help.contains(&format!("planned {} more time(s)", compiler::pipeline::MAX_REPLANS)), "{help}");
}
