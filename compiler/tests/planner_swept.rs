//! The swing check covers the whole area the sole sweeps when it also turns, near the ends of the
//! swing too: there a heel or toe corner at an intermediate heading reaches beyond the band along
//! the ankle's path and outside both end soles (and their clearance margins).

mod common;
mod robot_common;

use common::Posts;
use compiler::footstep::lower::swing_radius;
use compiler::footstep::scenarios::{default_gait, map_decl};
use compiler::footstep::validity::{Reject, check_radius, foothold_height, swing_clearance_swept};
use compiler::footstep::{FootstepParams, PlanOptions, plan_mission_detailed};
use compiler::gait::timeline::{Contact, Timeline, build};
use compiler::pipeline::sole_geometry;
use compiler::plan::{Action, Foothold, MotionPlan, PlannedAction};
use compiler::robot::Model;
use compiler::verify::{PENETRATION_TOLERANCE, sole_corners};
use compiler::world::GridMap;
use compiler::world::terrain::Terrain;
use language::ir::{Feature, FeatureKind, Foot};
use robot_common::Rng;

/// A 0.5 m post `[x0, x1] × [y0, y1]` on a 2 m × 2 m floor at 5 mm.
fn post_map(x0: f64, x1: f64, y0: f64, y1: f64) -> GridMap {
    let post = Feature {
        kind: FeatureKind::Box {
            center: [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
            size: [x1 - x0, y1 - y0],
            yaw: 0.0,
            height: 0.5,
        },
        span: Default::default(),
    };
    GridMap::from_decl(&map_decl("post", [2.0, 2.0], 0.005, vec![post]), &|p| std::fs::read(p)).unwrap()
}

fn hold(x: f64, y: f64, yaw: f64) -> Foothold {
    Foothold { foot: Foot::Left, x, y, z: 0.0, yaw }
}

/// The left foot swings 5.4 cm forward from (1.0, 1.0) and turns out by 33.75° (three heading
/// bins, the model's widest turn). Early in the swing the heel half of its inner edge swings out
/// over a post that lies behind the lift-off point (beyond the band's start) and 1 cm outside the
/// lift-off sole's clearance margin. The same step without the turn passes 1.5 cm from the post.
#[test]
fn a_turning_sole_that_sweeps_over_a_post_beyond_the_band_is_rejected() {
    let params = FootstepParams::default();
    let map = post_map(0.985, 0.995, 0.935, 0.950);
    let res = map.resolution;
    let terrain = Terrain::new(&map, check_radius(&params, res), swing_radius(&params, res), params.flatness);
    let from = hold(1.0, 1.0, 0.0);
    let turned = hold(1.054, 0.997, 33.75f64.to_radians());
    let straight = hold(1.054, 0.997, 0.0);
    // Both end soles and their clearance margins miss the post.
    for h in [from, turned, straight] {
        assert_eq!(foothold_height(&terrain, &params, h.foot, h.x, h.y, h.yaw), Ok(0), "{h:?}");
    }
    // The post's cells lie behind the lift-off ankle along the path, by more than the band's
    // half-cell allowance: outside the band, whatever its width.
    let len = (turned.x - from.x).hypot(turned.y - from.y);
    let (ux, uy) = ((turned.x - from.x) / len, (turned.y - from.y) / len);
    let mut cells = 0;
    for iy in 0..map.ny {
        for ix in 0..map.nx {
            if map.height_mm[iy * map.nx + ix] > 0 {
                let (cx, cy) = map.cell_center(ix, iy);
                let along = (cx - from.x) * ux + (cy - from.y) * uy;
                assert!(along < -0.5 * res * (ux.abs() + uy.abs()), "a post cell {along} m along the path");
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 6, "a 1 cm × 1.5 cm post");
    // The independent sampler (the sole swept with its heading turning linearly) meets the post on
    // the turning step only.
    assert_eq!(common::corridor_high(&map, &params, &from, &turned), 500);
    assert_eq!(common::corridor_high(&map, &params, &from, &straight), 0);
    let check = |to: &Foothold| {
        swing_clearance_swept(&terrain, &params, Foot::Left, (from.x, from.y, from.yaw), (to.x, to.y, to.yaw), 0)
    };
    match check(&turned) {
        Err(Reject::SwingBlocked { x, y, above }) => {
            assert!((0.985..=0.995).contains(&x) && (0.935..=0.950).contains(&y), "blocked at ({x}, {y})");
            assert!((above - 0.5).abs() < 1e-9);
        }
        other => panic!("the turning swing over the post was accepted: {other:?}"),
    }
    assert_eq!(check(&straight), Ok(0), "the straight swing beside the post");
}

/// The robot, its planner figures, its sole and its control period.
fn robot() -> (Model, FootstepParams, compiler::gait::timeline::SoleGeometry, f64) {
    let model = Model::thbip2().unwrap();
    let (params, sole, dt) = (FootstepParams::from_model(&model), sole_geometry(&model), model.config.control_period);
    (model, params, sole, dt)
}

/// Points of a flat sole from its four corners `c`, `nu × nv` cells apart (blends of the corners).
fn sole_points(c: &[[f64; 3]; 4], nu: usize, nv: usize, mut f: impl FnMut([f64; 3])) {
    for a in 0..=nu {
        for b in 0..=nv {
            let (u, v) = (a as f64 / nu as f64, b as f64 / nv as f64);
            f(std::array::from_fn(|k| {
                (1.0 - u) * (1.0 - v) * c[0][k] + u * (1.0 - v) * c[1][k] + u * v * c[2][k] + (1.0 - u) * v * c[3][k]
            }));
        }
    }
}

/// The gait's swing foot at every control sample of every swing's flight.
fn flight(tl: &Timeline, dt: f64, mut f: impl FnMut(&compiler::gait::timeline::SwingRecord, f64, usize)) {
    for sw in tl.swings.iter().filter(|s| !s.kick) {
        let i = if sw.foot == Foot::Left { 0 } else { 1 };
        let n = ((sw.t_touchdown - sw.t_liftoff) / dt).round() as usize;
        for k in 0..=n {
            f(sw, sw.t_liftoff + (sw.t_touchdown - sw.t_liftoff) * k as f64 / n as f64, i);
        }
    }
}

/// What the planner's swept sole assumes of the gait: the ankle moves on the straight line from
/// its lift-off to its touchdown point, and the sole's heading has turned the same fraction of
/// the turn as the ankle has of its path, also over an obstacle (where the ankle rises before it
/// moves and comes down after it stops).
#[test]
fn the_gait_turns_the_sole_in_step_with_the_ankle() {
    let model = Model::thbip2().unwrap();
    let dt = model.config.control_period;
    let turn = 30f64.to_radians();
    let at = |foot, x: f64, y: f64, yaw: f64| Foothold { foot, x, y, z: 0.0, yaw };
    let step = |to: Foothold, obstacle_height: f64| PlannedAction {
        action: Action::Step { to, obstacle_height, edge_near_lift_off: false },
        statement: 0,
    };
    let plan = MotionPlan {
        start: [at(Foot::Left, 0.0, 0.05, 0.0), at(Foot::Right, 0.0, -0.05, 0.0)],
        actions: vec![
            step(at(Foot::Left, 0.10, 0.08, turn), 0.02),
            step(at(Foot::Right, 0.14, -0.02, turn), 0.0),
            step(at(Foot::Left, 0.24, 0.09, 0.0), 0.02),
            step(at(Foot::Right, 0.26, -0.01, 0.0), 0.0),
        ],
        navigation: vec![],
    };
    let tl = build(&plan, &[&default_gait()], &sole_geometry(&model), dt).unwrap();
    let (mut lead, mut held) = ([0.0f64; 4], [0usize; 4]);
    let mut swing = 0;
    let mut last = f64::NEG_INFINITY;
    flight(&tl, dt, |sw, t, i| {
        if sw.t_liftoff != last {
            last = sw.t_liftoff;
            swing += 1;
        }
        let [s0, s1, s] = [sw.t_liftoff, sw.t_touchdown, t].map(|t| tl.feet(t)[i]);
        let (px, py) = (s1.ankle[0] - s0.ankle[0], s1.ankle[1] - s0.ankle[1]);
        let (qx, qy) = (s.ankle[0] - s0.ankle[0], s.ankle[1] - s0.ankle[1]);
        let len2 = px * px + py * py;
        assert!((px * qy - py * qx).abs() / len2.sqrt() < 1e-9, "swing {swing}: the ankle leaves its line at {t}");
        let path = (px * qx + py * qy) / len2;
        let yaw = (s.yaw - s0.yaw) / (s1.yaw - s0.yaw);
        lead[swing - 1] = lead[swing - 1].max((yaw - path).abs());
        if t > sw.t_liftoff && path.abs() < 1e-12 {
            held[swing - 1] += 1;
        }
    });
    assert_eq!(swing, 4);
    assert!(lead.iter().all(|l| *l < 1e-9), "the heading runs ahead of the ankle by {lead:?} of the turn");
    // The obstacle steps do hold the ankle while the foot rises; the others do not.
    assert!(held[0] > 10 && held[2] > 10 && held[1] == 0 && held[3] == 0, "{held:?}");
}

/// A straight swing at an angle to its sole (the robot's: a long toe, a narrow inner half): the
/// inner toe corner runs along the band's side and on beyond its end, outside the touchdown
/// sole's clearance margin. A post there is refused; 3.5 cm further out (beyond the band's side
/// too, 2 cm from the sweep of the sole lengthened by its pitch's reach) it is not.
#[test]
fn a_straight_swing_across_its_sole_is_checked_beyond_the_band_end() {
    let params = FootstepParams::from_model(&Model::thbip2().unwrap());
    let from = hold(1.0, 1.0, 0.0);
    let to = hold(1.12, 1.03, 0.0);
    for (y0, refused) in [(0.980, true), (0.945, false)] {
        let map = post_map(1.135, 1.140, y0, y0 + 0.005);
        let res = map.resolution;
        let terrain = Terrain::new(&map, check_radius(&params, res), swing_radius(&params, res), params.flatness);
        for h in [from, to] {
            assert_eq!(foothold_height(&terrain, &params, h.foot, h.x, h.y, h.yaw), Ok(0), "{h:?}");
        }
        let sampled = common::corridor_high(&map, &params.swinging(), &from, &to);
        assert_eq!(sampled == 500, refused, "the sampled sweep, post at {y0}");
        let out = swing_clearance_swept(&terrain, &params, Foot::Left, (from.x, from.y, 0.0), (to.x, to.y, 0.0), 0);
        assert_eq!(out.is_err(), refused, "post at y {y0}: {out:?}");
    }
}

/// Random single swings (turning or not, with the robot's sole), each with a post on one cell the
/// gait's sole really passes over in flight, outside both end soles' clearance margins (the
/// furthest such cell beyond the ends of the ankle's path): the planner refuses every one. The
/// gait pitches the sole, which then reaches beyond the flat sole along the foot; the posts only
/// the pitched sole reaches (the independent sampler with a flat sole misses them: ankle on the
/// footholds' line, sole flat) are refused too, through the lengthened sole the planner sweeps.
#[test]
fn every_swing_the_gait_sweeps_over_a_post_is_refused() {
    let (_, params, sole, dt) = robot();
    let mut rng = Rng(0x5157_494e);
    let (mut tested, mut pitched) = (0, 0);
    for case in 0..300 {
        let support = Foothold { foot: Foot::Right, x: 1.0, y: 0.9, z: 0.0, yaw: 0.0 };
        let g_yaw = rng.range(-0.4, 0.4);
        let g = hold(1.0 + rng.range(-0.12, 0.05), 1.0 + rng.range(-0.01, 0.02), g_yaw);
        let n_yaw = if case % 3 == 0 { g_yaw } else { rng.range(-0.4, 0.6) };
        let n = hold(1.0 + rng.range(-0.05, 0.2), 1.0 + rng.range(-0.01, 0.04), n_yaw);
        let obstacle_height = if case % 2 == 0 { 0.0 } else { 0.02 };
        let plan = MotionPlan {
            start: [g, support],
            actions: vec![PlannedAction {
                action: Action::Step { to: n, obstacle_height, edge_near_lift_off: false },
                statement: 0,
            }],
            navigation: vec![],
        };
        let tl = build(&plan, &[&default_gait()], &sole, dt).unwrap();
        // The cells the sole passes over in flight, and how far each lies beyond the path's ends.
        let (len, ux, uy) = {
            let l = (n.x - g.x).hypot(n.y - g.y);
            (l, (n.x - g.x) / l, (n.y - g.y) / l)
        };
        let mut best: Option<(f64, (f64, f64))> = None;
        flight(&tl, dt, |sw, t, i| {
            let f = tl.feet(t)[i];
            if f.contact != Contact::Air {
                return;
            }
            let c = sole_corners(&f, sw.foot, &sole);
            sole_points(&c, 26, 15, |p| {
                let cell = (((p[0] / 0.005).floor() + 0.5) * 0.005, ((p[1] / 0.005).floor() + 0.5) * 0.005);
                let along = (cell.0 - g.x) * ux + (cell.1 - g.y) * uy;
                let beyond = (-along).max(along - len);
                let outside = [g, n].iter().all(|h| {
                    let (s, co) = h.yaw.sin_cos();
                    let (dx, dy) = (cell.0 - h.x, cell.1 - h.y);
                    let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
                    let r = params.sole_rect(h.foot);
                    let m = params.clearance + 0.005;
                    lx < r[0] - m || lx > r[1] + m || ly < r[2] - m || ly > r[3] + m
                });
                if outside && best.is_none_or(|(b, _)| beyond > b) {
                    best = Some((beyond, cell));
                }
            });
        });
        let Some((_, (cx, cy))) = best else { continue };
        let map = post_map(cx - 0.002, cx + 0.002, cy - 0.002, cy + 0.002);
        let terrain = Terrain::new(&map, check_radius(&params, 0.005), swing_radius(&params, 0.005), params.flatness);
        if [g, n].iter().any(|h| foothold_height(&terrain, &params, h.foot, h.x, h.y, h.yaw).is_err()) {
            continue;
        }
        if common::corridor_high(&map, &params, &g, &n) < 500 {
            pitched += 1;
        }
        tested += 1;
        let out = swing_clearance_swept(&terrain, &params, Foot::Left, (g.x, g.y, g.yaw), (n.x, n.y, n.yaw), 0);
        assert!(
            out.is_err(),
            "case {case}: {g:?} to {n:?} swings over a post at ({cx:.4}, {cy:.4}), accepted: {out:?}"
        );
    }
    assert!(tested > 150 && pitched > 10, "{tested} swings tested ({pitched} posts only the pitched sole reaches)");
    eprintln!("{tested} swings over a post refused; {pitched} posts only the pitched sole reaches");
}

/// Turns, walks and side steps among thin tall posts on a 5 mm map, planned with the robot's own
/// sole (as `thbipc check` plans them): wherever the gait then swings a foot, no point of its
/// sole passes over a post (the gait verifier's swing clearance and penetration checks look at the
/// sole's corners; this looks at the whole sole, on a 5 mm grid of points).
#[test]
fn the_gait_never_swings_a_sole_over_a_post() {
    let (_, params, sole, dt) = robot();
    let mut rng = Rng(0x7075_7473);
    let (mut accepted, mut refused, mut swings) = (0, 0, 0);
    for case in 0..150 {
        let course =
            Posts { count: 5, spread: 0.25, size: 0.04, yaw: Some(1.5), turns: 2, sidestep: 0.15, resolution: 0.005 };
        let (m, map) = course.draw(&mut |lo, hi| rng.range(lo, hi));
        let out = plan_mission_detailed(&m, &map, &params, &PlanOptions::default());
        if out.diagnostics.iter().any(|d| d.code == "E0403") {
            continue; // a post under the start pose
        }
        if out.diagnostics.is_empty() {
            accepted += 1
        } else {
            refused += 1
        }
        let gaits: Vec<_> = m.statements.iter().map(|s| &s.gait).collect();
        let tl = build(&out.plan, &gaits, &sole, dt).unwrap();
        flight(&tl, dt, |sw, t, i| {
            let f = tl.feet(t)[i];
            if f.contact != Contact::Air {
                return;
            }
            if t == sw.t_liftoff {
                swings += 1;
            }
            let c = sole_corners(&f, sw.foot, &sole);
            let (nu, nv) = (((sole.heel + sole.toe) / 0.005) as usize, ((sole.inner + sole.outer) / 0.005) as usize);
            sole_points(&c, nu, nv, |p| {
                let ground = map.height_at(p[0], p[1]);
                assert!(
                    ground <= p[2] + PENETRATION_TOLERANCE,
                    "case {case}: the {:?} sole swinging from {:?} to {:?} passes through the map at ({:.4}, {:.4}) (t = {t:.3} s)",
                    sw.foot,
                    sw.from,
                    sw.to,
                    p[0],
                    p[1]
                );
            });
        });
    }
    // Missions that plan and missions refused among the posts both occur, and many swings flew.
    assert!(accepted > 10 && refused > 10 && swings > 200, "accepted {accepted}, refused {refused}, swings {swings}");
}
