//! Motion statements become footsteps that the independent checker accepts. `climb stairs` works
//! on any tread depth the robot can stand on: treads deeper than its reach get a walk to the
//! tread's front before each step up, and no step is ever longer than the robot's reach. Turns and
//! side steps among posts never swing a sole through one.

mod common;

use common::Posts;
use compiler::footstep::scenarios::{map_decl, mission};
use compiler::footstep::*;
use compiler::plan::{Action, Foothold};
use compiler::world::GridMap;
use language::ir::{Feature, FeatureKind, Motion, Pose2};

const RISE: f64 = 0.04;
const WALK: Motion = Motion::Walk { distance: 0.8, direction: 0.0 };
const UP: Motion = Motion::Stairs { up: true, steps: 3 };

/// Three steps of `RISE` up from x = 2.0 m facing +x, then `motions` from (1.0 m, 1.0 m). With
/// `down_at`, three steps of the same tread down again ending at that x.
fn climb(tread: f64, down_at: Option<f64>, motions: Vec<Motion>) -> (PlanOutcome, Result<[Foothold; 2], String>) {
    let stairs = |x: f64, facing: f64| Feature {
        kind: FeatureKind::Stairs { at: [x, 1.0], facing, steps: 3, rise: RISE, tread, width: 0.8 },
        span: Default::default(),
    };
    let mut features = vec![stairs(2.0, 0.0)];
    features.extend(down_at.map(|x| stairs(x, std::f64::consts::PI)));
    let decl = map_decl("room", [5.0, 2.0], 0.01, features);
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    let m = mission(Some(decl), Pose2 { x: 1.0, y: 1.0, yaw: 0.0 }, motions);
    let params = FootstepParams::default();
    let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let end = common::check_plan(&map, &params, &model, &out.plan, &|_| false);
    (out, end)
}

/// The forward distance of every step from its support foot, in plan order.
fn step_lengths(out: &PlanOutcome) -> Vec<f64> {
    let mut stance = out.plan.start;
    let mut lengths = vec![];
    for a in &out.plan.actions {
        let Action::Step { to, .. } = a.action else { continue };
        let i = if to.foot == language::ir::Foot::Left { 0 } else { 1 };
        lengths.push(to.x - stance[1 - i].x);
        stance[i] = to;
    }
    lengths
}

#[test]
fn deep_treads_are_climbed_with_a_walk_on_each_tread() {
    let (out, end) = climb(0.25, None, vec![WALK, UP]);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    let end = end.expect("the independent checker accepts every step");
    for f in end {
        assert!((f.z - 3.0 * RISE).abs() < 1e-9, "both feet on the top tread: {end:?}");
        assert!(f.x > 2.5 && f.x < 2.75, "on the third tread (2.50–2.75 m): {end:?}");
    }
    let climb: Vec<f64> = step_lengths(&out).into_iter().skip(6).collect();
    let reach = TransitionModel::stdlib("thbip2").unwrap().reachable.max_forward;
    assert!(climb.iter().all(|&d| d <= reach + 1e-9), "every step within reach: {climb:?}");
    // The approach to the first edge, then per tread: two steps up and, below the top, two steps
    // walking to its front.
    let heights: Vec<f64> = out
        .plan
        .actions
        .iter()
        .filter(|a| a.statement == 1)
        .filter_map(|a| match a.action {
            Action::Step { to, .. } => Some(to.z),
            _ => None,
        })
        .collect();
    let want = [0.0, 0.0, 0.04, 0.04, 0.04, 0.04, 0.08, 0.08, 0.08, 0.08, 0.12, 0.12];
    assert_eq!(heights.len(), want.len(), "{heights:?}");
    for (z, w) in heights.iter().zip(want) {
        assert!((z - w).abs() < 1e-9, "{heights:?}");
    }
}

#[test]
fn treads_within_reach_need_no_walk_on_them() {
    let (out, end) = climb(0.18, None, vec![WALK, UP]);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    end.expect("the independent checker accepts every step");
    let climbing = out.plan.actions.iter().filter(|a| a.statement == 1).count();
    // The approach to the first edge (two steps), then two steps per tread.
    assert_eq!(climbing, 2 + 2 * 3);
}

#[test]
fn going_down_deep_treads_also_stays_within_reach() {
    // Up to a 0.50 m landing at 2.50–3.00 m, across it and down the other side.
    let (out, end) = climb(
        0.25,
        Some(3.5),
        vec![WALK, UP, Motion::Walk { distance: 0.2, direction: 0.0 }, Motion::Stairs { up: false, steps: 3 }],
    );
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    let end = end.expect("the independent checker accepts every step");
    assert!(end.iter().all(|f| f.z.abs() < 1e-9), "back on the floor: {end:?}");
    let reach = TransitionModel::stdlib("thbip2").unwrap().reachable.max_forward;
    let lengths = step_lengths(&out);
    assert!(lengths.iter().all(|d| d.abs() <= reach + 1e-9), "{lengths:?}");
}

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        lo + (hi - lo) * ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Random turns, side steps and walks among thin tall posts: every step the lowering accepts
/// passes the independent checker, which samples the whole sole along the swing (turning with
/// it), so a toe or heel never sweeps through a post even where the ankle's path stays clear.
#[test]
fn steps_among_posts_never_sweep_a_sole_through_one() {
    let mut rng = Rng(0x5eed);
    let (mut accepted, mut rejected) = (0, 0);
    for case in 0..150 {
        let course = Posts { count: 4, spread: 0.3, size: 0.03, yaw: None, turns: 1, sidestep: 0.2, resolution: 0.01 };
        let (m, map) = course.draw(&mut |lo, hi| rng.range(lo, hi));
        let params = FootstepParams::default();
        let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
        if out.diagnostics.iter().any(|d| d.code == "E0403") {
            continue; // a post under the start pose
        }
        let model = TransitionModel::stdlib("thbip2").unwrap();
        if let Err(e) = common::check_plan(&map, &params, &model, &out.plan, &|_| false) {
            panic!("case {case}: the lowering accepted a step the checker refuses: {e}");
        }
        if out.diagnostics.is_empty() { accepted += 1 } else { rejected += 1 }
    }
    // Both outcomes occur, so the property was exercised on accepted and on refused steps.
    assert!(accepted > 10 && rejected > 10, "accepted {accepted}, rejected {rejected}");
}

/// Wherever the feet stand before the stairs (any offset from the cell grid, slightly turned),
/// `climb` finds the first edge precisely enough that the walk up to it keeps the sole's
/// clearance: the edge is located to a fraction of a cell, not to the nearest cell.
#[test]
fn the_first_edge_is_found_from_any_offset() {
    for mm in [0, 3, 6, 9] {
        for yaw_deg in [-1.0f64, 0.0, 1.0] {
            let stairs = Feature {
                kind: FeatureKind::Stairs { at: [2.0, 1.0], facing: 0.0, steps: 1, rise: RISE, tread: 0.3, width: 0.8 },
                span: Default::default(),
            };
            let decl = map_decl("room", [4.0, 2.0], 0.01, vec![stairs]);
            let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
            let start = Pose2 { x: 1.5 + mm as f64 * 0.001, y: 1.0, yaw: yaw_deg.to_radians() };
            let m = mission(Some(decl), start, vec![Motion::Stairs { up: true, steps: 1 }]);
            let params = FootstepParams::default();
            let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
            assert!(out.diagnostics.is_empty(), "{mm} mm, {yaw_deg}°: {:?}", out.diagnostics);
            let model = TransitionModel::stdlib("thbip2").unwrap();
            common::check_plan(&map, &params, &model, &out.plan, &|_| false).unwrap();
        }
    }
}

/// Side steps, and walks with a sideways share, never widen the stance past the model's widest
/// placement nor let the feet cross, and move the stance by exactly the distance asked for.
#[test]
fn sideways_motions_keep_to_the_widest_placement_and_go_the_whole_way() {
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_6};
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let widest = model.placements.iter().map(|p| p.y).fold(0.0, f64::max);
    let params = FootstepParams::default();
    let walk = |distance: f64, direction: f64| Motion::Walk { distance, direction };
    let cases = [
        (Motion::Sidestep { distance: 0.25 }, [0.0, 0.25]),
        (Motion::Sidestep { distance: -0.13 }, [0.0, -0.13]),
        (walk(0.3, -FRAC_PI_2), [0.0, -0.3]),
        (walk(-0.2, FRAC_PI_2), [0.0, -0.2]),
        (walk(1.0, FRAC_PI_6), [FRAC_PI_6.cos(), 0.5]),
        (walk(0.6, -1.5 * FRAC_PI_2), [-0.6 * FRAC_1_SQRT_2, -0.6 * FRAC_1_SQRT_2]),
    ];
    for (motion, moved) in cases {
        let m = mission(None, Pose2 { x: 0.0, y: 0.0, yaw: 0.0 }, vec![motion.clone()]);
        let out = plan_mission_detailed(&m, &GridMap::flat(), &params, &PlanOptions::default());
        assert!(out.diagnostics.is_empty(), "{motion:?}: {:?}", out.diagnostics);
        let end = common::check_plan(&GridMap::flat(), &params, &model, &out.plan, &|_| false)
            .unwrap_or_else(|e| panic!("{motion:?}: {e}"));
        let mut stance = out.plan.start;
        for a in &out.plan.actions {
            let Action::Step { to, .. } = a.action else { continue };
            let i = if to.foot == language::ir::Foot::Left { 0 } else { 1 };
            stance[i] = to;
            // The heading stays 0: the left foot's lateral offset from the right is its y.
            let width = stance[0].y - stance[1].y;
            assert!(width > 0.0, "{motion:?}: the feet crossed");
            assert!(width <= widest + 1e-9, "{motion:?}: stance {width} m wide, widest placement {widest} m");
        }
        let mid = [(end[0].x + end[1].x) / 2.0, (end[0].y + end[1].y) / 2.0];
        assert!((mid[0] - moved[0]).hypot(mid[1] - moved[1]) < 1e-9, "{motion:?}: moved to {mid:?}, not {moved:?}");
    }
}

/// A step whose foot lifts off within `EDGE_NEAR_LIFT_OFF` of something higher says so, for the
/// gait to lift it longer before it moves; one further away does not.
#[test]
fn a_lift_off_next_to_a_higher_edge_is_marked() {
    let params = FootstepParams::from_model(&compiler::robot::Model::thbip2().unwrap());
    let toe = params.sole_toe;
    // Feet side by side at x = 1 m facing +x (toes mid-cell, at 1.085 m), a 4 cm platform from
    // `edge` on (a cell boundary); a side step along it.
    let first_step_near_edge = |gap: f64| {
        let edge = 1.0 + toe + gap;
        let platform = Feature {
            kind: FeatureKind::Platform { center: [edge + 0.5, 1.0], size: [1.0, 1.0], yaw: 0.0, height: RISE },
            span: Default::default(),
        };
        let decl = map_decl("room", [3.0, 2.0], 0.01, vec![platform]);
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let m = mission(Some(decl), Pose2 { x: 1.0, y: 1.0, yaw: 0.0 }, vec![Motion::Sidestep { distance: 0.05 }]);
        let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
        assert!(out.diagnostics.is_empty(), "gap {gap}: {:?}", out.diagnostics);
        let Action::Step { edge_near_lift_off, .. } = out.plan.actions[0].action else { panic!("a step first") };
        edge_near_lift_off
    };
    assert!(first_step_near_edge(0.015), "an edge 1.5 cm ahead of the toes is near");
    assert!(!first_step_near_edge(0.045), "one 4.5 cm ahead is not");
}
