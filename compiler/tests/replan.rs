//! Plans the gait cannot walk. The planner's transition model only bounds what the legs can do:
//! a long step onto or off a platform, or one the lattice rounds past 0.20 m, can fold or
//! overstretch a leg (E0501). Where the gait rejects a `navigate`'s swing, `compile` plans again
//! without it and without every swing that asks more of the legs. Each mission here came from a
//! random campaign (the first from seed 99's 400 navigations, one of the two that needed it):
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
    // The first plan has a step the left leg cannot reach at t = 42.4 s (340.1 mm from the
    // hip, 345 mm of reach: the hip would pitch to 0.50 rad, beyond its limit).
    check(
        "resolution 1 cm {\n  platform at (1.59 m, 0.41 m) size (0.60 m, 0.60 m) height 3.8 cm\n  strip at (2.27 m, 0.72 m) size (0.67 m, 0.05 m) height 0.8 cm\n  stairs at (3.55 m, 1.95 m) facing 90 deg steps 4 rise 5.9 cm tread 16 cm\n}",
        "mission m on arena start (0.98 m, 1.30 m) facing 180 deg {\n  navigate to (3.12 m, 1.29 m) facing 40 deg planner auto deadline 300 ms\n}",
        "E0501",
    );
}

#[test]
fn an_rrt_step_on_stairs_a_leg_cannot_follow_is_planned_again_and_the_result_is_deterministic() {
    // The RRT's first plan takes a step on the 5 cm map's stairs that a leg cannot follow (the
    // trailing hip would pitch to 0.50 rad, outside its limits); planning again with the
    // seeded RRT is deterministic too. (The mission before, a lattice-rounded 0.202 m step up
    // a 4.6 cm tread, got a first plan the gait walks once the RRT's extensions ordered by the
    // open-floor guide.)
    let map = "resolution 5 cm {\n  stairs at (2.0 m, 2.0 m) facing 0 deg steps 3 rise 4.0 cm tread 20 cm\n  platform at (3.2 m, 1.0 m) size (0.6 m, 0.6 m) height 4.5 cm\n}";
    let nav = "mission m on arena start (1.64 m, 0.67 m) facing 270 deg {\n  navigate to (1.53 m, 3.36 m) facing 285 deg planner rrt deadline 300 ms\n}";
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
