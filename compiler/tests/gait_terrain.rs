//! The walking crouch and the swing over uneven ground: the pelvis follows a platform, comes down
//! only where the legs need it, the ankle stays inside its limits on a step up, and a stairs
//! mission verifies with the multibody ZMP within 2 mm of the reference.

mod gait_common;

use compiler::pipeline::{CompileOptions, Compiled, compile_plan};
use compiler::robot::Model;
use gait_common::{tab1, terrain_walk};
use std::sync::OnceLock;

fn model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| Model::thbip2().expect("robot"))
}

/// Platform 4 cm high from x = 0.26 m on (3.5 cm ahead of the last floor step's toe, 1.5 cm behind
/// the first platform step's heel).
const EDGE: f64 = 0.26;
const RISE: f64 = 0.04;

fn platform(x: f64, _y: f64) -> f64 {
    if x >= EDGE { RISE } else { 0.0 }
}

/// Two steps on the floor, then up onto the platform and two more steps on it.
fn onto_platform() -> &'static (gait_common::Fixture, Compiled) {
    static C: OnceLock<(gait_common::Fixture, Compiled)> = OnceLock::new();
    C.get_or_init(|| {
        let fx = terrain_walk(&[(0.08, 0.0), (0.14, 0.0), (0.32, RISE), (0.40, RISE), (0.48, RISE)], tab1);
        let c = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &platform, &CompileOptions::default())
            .unwrap_or_else(|d| panic!("step up rejected: {d:#?}"));
        (fx, c)
    })
}

fn standing_pelvis() -> f64 {
    model().standing_config().base.translation.vector.z
}

#[test]
fn pelvis_height_follows_the_platform() {
    let (_, c) = onto_platform();
    let m = &c.motion;
    let z0 = standing_pelvis();
    let first = m.base[0].translation.vector.z;
    let last = m.base[m.len() - 1].translation.vector.z;
    // At rest at both ends in the standing posture: on the floor, then on the platform.
    assert!((first - z0).abs() < 1e-9, "start pelvis {first} vs standing {z0}");
    assert!((last - (z0 + RISE)).abs() < 1e-9, "end pelvis {last} vs standing + rise {}", z0 + RISE);
    // Lowered on the way (the walking crouch), never raised above the standing height over its ground.
    let lowest = m.base.iter().map(|b| b.translation.vector.z).fold(f64::INFINITY, f64::min);
    assert!(lowest < z0 - 0.005, "the pelvis never came down ({lowest} vs {z0})");
    // The pelvis height is C²-smooth: its second difference stays physical (< 1 g).
    let dt = m.dt;
    for k in 1..m.len() - 1 {
        let z = |i: usize| m.base[i].translation.vector.z;
        let a = (z(k + 1) - 2.0 * z(k) + z(k - 1)) / (dt * dt);
        assert!(a.abs() < 9.81, "pelvis vertical acceleration {a} m/s² at t = {:.3} s", k as f64 * dt);
    }
}

#[test]
fn ankle_stays_inside_its_limits_on_a_step_up() {
    let (_, c) = onto_platform();
    let m = model();
    for name in ["l_ankle_pitch", "r_ankle_pitch", "l_hip_pitch", "r_hip_pitch", "l_knee", "r_knee"] {
        let j = m.joint_index(name).expect("joint");
        let (lo, hi) = (m.joints[j].lower, m.joints[j].upper);
        let (min, max) =
            c.motion.q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q[j]), b.max(q[j])));
        assert!(min >= lo && max <= hi, "{name} in [{min:.3}, {max:.3}] vs limits [{lo}, {hi}]");
    }
    assert!(c.report.max_tracking_error <= 0.002, "tracking {}", c.report.max_tracking_error);
}

#[test]
fn a_flat_walk_is_not_crouched_for_a_later_step_up() {
    // The same first steps on flat ground alone, and followed by the step up: the pelvis over
    // the floor steps (before the first swing that goes up) is the same height in both.
    let (_, up) = onto_platform();
    let flat = {
        let fx = terrain_walk(&[(0.08, 0.0), (0.14, 0.0), (0.32, 0.0), (0.40, 0.0), (0.48, 0.0)], tab1);
        compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
            .unwrap_or_else(|d| panic!("flat walk rejected: {d:#?}"))
    };
    // Lift-off of the step up (the third swing) and the end of the DS before it.
    let third = &up.timeline.swings[2];
    assert!(third.to.z > third.from.z, "the third swing steps up");
    let until = ((third.t_window_start - 0.6) / up.motion.dt) as usize;
    let deepest = |c: &Compiled| {
        c.motion.base[..until].iter().map(|b| standing_pelvis() - b.translation.vector.z).fold(0.0, f64::max)
    };
    let (d_up, d_flat) = (deepest(up), deepest(&flat));
    assert!((d_up - d_flat).abs() < 1e-3, "crouch before the step up {d_up} m vs flat {d_flat} m");
    // And the step up itself needs a deeper crouch than any flat step.
    let crouch_up = up
        .motion
        .base
        .iter()
        .zip(&up.motion.feet)
        .map(|(b, f)| {
            let ground = (f[0].foothold.z + f[1].foothold.z) / 2.0;
            standing_pelvis() + ground - b.translation.vector.z
        })
        .fold(0.0, f64::max);
    assert!(crouch_up > deepest(&flat) + 0.005, "step-up crouch {crouch_up} vs flat {}", deepest(&flat));
}

#[test]
fn stairs_mission_verifies_with_tracking_within_2_mm() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/stairs.walk");
    let (db, checked) = language::check_file(std::path::Path::new(path)).expect("reads");
    let program = checked.program.expect("checks");
    let mission = &program.missions[0];
    let c = compiler::pipeline::compile(&db, mission, &CompileOptions::default())
        .unwrap_or_else(|d| panic!("stairs rejected: {:#?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()));
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert!(c.report.max_tracking_error <= 0.002, "tracking {} m", c.report.max_tracking_error);
    // It climbs: the pelvis ends 0 m above where it starts (down the other side) and is 12 cm
    // higher on the landing than at the start.
    let z: Vec<f64> = c.motion.base.iter().map(|b| b.translation.vector.z).collect();
    let top = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(top - z[0] > 0.09, "pelvis rises {} m on the stairs", top - z[0]);
    assert!((z[z.len() - 1] - z[0]).abs() < 1e-6, "start {} end {}", z[0], z[z.len() - 1]);
}

/// The closest the planner lets a strip come to a sole: its clearance margin plus a cell.
fn planner_gap() -> f64 {
    let p = compiler::footstep::FootstepParams::from_model(model());
    p.clearance + 0.01
}

/// A 3 cm strip of `width` m under the right foot's `swing` from x = 0 to `swing` m, at an
/// angle `phi` (rad) to the path: the cells whose `s = x cos φ + y sin φ` lies in
/// `[near, near + width)`.
fn step_over(swing: f64, phi: f64, near: f64, width: f64) -> Result<Compiled, Vec<language::Diagnostic>> {
    let h = swing / 2.0;
    let mut fx = terrain_walk(&[(h, 0.0), (2.0 * h, 0.0), (3.0 * h, 0.0), (4.0 * h, 0.0)], tab1);
    if let compiler::plan::Action::Step { obstacle_height, .. } = &mut fx.plan.actions[1].action {
        *obstacle_height = 0.03;
    }
    let (sn, cs) = phi.sin_cos();
    // Under the right foot's band only (y < 0), clear of the left sole beside it.
    let strip = move |x: f64, y: f64| {
        let s = x * cs + y * sn;
        if (near..near + width).contains(&s) && y < 0.0 { 0.03 } else { 0.0 }
    };
    compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &strip, &CompileOptions::default())
}

#[test]
fn a_swing_clears_a_strip_just_ahead_of_the_lift_off_toe_or_behind_the_landing_heel() {
    let sole = &model().config.sole;
    let half = tab1(Default::default()).step_width / 2.0;
    let width = 0.04;
    // The right sole's corners with the ankle at `ax` (y = −half).
    let corners = |ax: f64| {
        let (x0, x1, y0, y1) = (ax - sole.heel, ax + sole.toe, -half - sole.outer, -half + sole.inner);
        [(x0, y0), (x0, y1), (x1, y0), (x1, y1)]
    };
    // Straight across the path, and at the angle of the stdlib strips example (a 22.5° foot
    // over a strip square to the map).
    let angles = [0.0, -std::f64::consts::FRAC_PI_8, std::f64::consts::FRAC_PI_8];
    for (swing, phi) in [0.32, 0.40].into_iter().flat_map(|s| angles.map(|a| (s, a))) {
        let s = |(x, y): (f64, f64)| x * phi.cos() + y * phi.sin();
        let toe = corners(0.0).into_iter().map(s).fold(f64::NEG_INFINITY, f64::max);
        let heel = corners(swing).into_iter().map(s).fold(f64::INFINITY, f64::min);
        for near in [toe + planner_gap(), heel - planner_gap() - width] {
            if let Err(d) = step_over(swing, phi, near, width) {
                let codes: Vec<String> = d.iter().map(|d| format!("{} {}", d.code, d.message)).collect();
                panic!("{swing} m swing, strip at {phi} rad from s = {near:.3} m: {codes:?}");
            }
        }
    }
}

/// Off a platform `rise` high: two steps on it, the lead foot down onto the floor `step` m ahead,
/// the trailing foot beside it. The platform's edge is as close behind the landing heel as the
/// planner lets it come (its clearance margin).
fn step_off(rise: f64, step: f64, sole_mode: language::ir::SoleMode) -> Result<Compiled, Vec<language::Diagnostic>> {
    let sole = &model().config.sole;
    let last_on = 0.16;
    let landing = last_on + step;
    let edge = landing - sole.heel - compiler::footstep::FootstepParams::from_model(model()).clearance;
    let mut fx = terrain_walk(&[(0.08, rise), (last_on, rise), (landing, 0.0)], |span| language::ir::Gait {
        sole_mode,
        ..tab1(span)
    });
    for f in &mut fx.plan.start {
        f.z = rise;
    }
    let platform = move |x: f64, _y: f64| if x < edge { rise } else { 0.0 };
    compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &platform, &CompileOptions::default())
}

#[test]
fn a_step_down_of_the_full_step_height_clears_the_edge_with_either_sole() {
    use language::ir::SoleMode;
    // The foot moves over its foothold before it comes down (`STEP_DOWN_DESCENT`) and, with
    // heel-toe soles, lands toe first (`TOE_LANDING`). Before, coming down as it moved, the lead
    // heel cut into a 4.5 cm platform's edge 2 cm behind it (E0508; 1 cm here), and from 4.6 cm on the
    // trailing swing folded its leg past the ankle's dorsiflexion (E0501). Level soles cannot land
    // toe first: a 0.20 m step down verifies from 4 cm (from 4.5 cm the trailing ankle, flat on
    // the platform while the lead leg reaches down, needs more than its 1.0 rad).
    let mut failures = Vec::new();
    let full = model().config.reach.step_height;
    for (rise, step, mode) in [
        (full, 0.16, SoleMode::HeelToe),
        (full, 0.20, SoleMode::HeelToe),
        (full, 0.16, SoleMode::Level),
        (0.04, 0.20, SoleMode::Level),
    ] {
        match step_off(rise, step, mode) {
            Err(d) => failures.push(format!(
                "{rise} m down, {step} m, {mode:?} soles: {:?}",
                d.iter().map(|d| &d.message).collect::<Vec<_>>()
            )),
            Ok(c) => {
                assert!(c.report.max_tracking_error <= 0.002, "tracking {} m", c.report.max_tracking_error);
                let last = c.motion.base[c.motion.len() - 1].translation.vector.z;
                assert!((last - standing_pelvis()).abs() < 1e-9, "ends standing on the floor: pelvis {last}");
            }
        }
    }
    assert!(failures.is_empty(), "steps off the platform rejected:\n{}", failures.join("\n"));
}

/// The lead foot's 0.20 m swing up by `rise` onto a platform whose edge is `gap` ahead of the
/// lift-off toes, then the trailing foot's 0.40 m swing (the longest placement pair) onto it.
fn swing_up(rise: f64, gap: f64, edge_near_lift_off: bool) -> Result<Compiled, Vec<language::Diagnostic>> {
    let edge = model().config.sole.toe + gap;
    let mut fx = terrain_walk(&[(0.20, rise), (0.40, rise)], tab1);
    // Both feet leave from the floor beside each other, toes `gap` from the edge.
    for a in &mut fx.plan.actions[..2] {
        if let compiler::plan::Action::Step { edge_near_lift_off: near, .. } = &mut a.action {
            *near = edge_near_lift_off;
        }
    }
    let platform = move |x: f64, _y: f64| if x >= edge { rise } else { 0.0 };
    compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &platform, &CompileOptions::default())
}

#[test]
fn a_long_swing_up_clears_an_edge_just_ahead_of_the_lift_off_toe() {
    // The foot rises before it moves: for a twentieth of the swing (`STEP_UP_RISE`), a tenth when
    // the planner marks the edge near (`EDGE_NEAR_LIFT_OFF`, 2 cm; it keeps its 1 cm clearance).
    // Before, a toe moving forward as it rose cut up to 14 mm into a 5 cm edge 2 cm ahead (E0508).
    let clearance = compiler::footstep::FootstepParams::from_model(model()).clearance;
    let mut failures = Vec::new();
    for rise in [0.02, 0.03, 0.04, model().config.reach.step_height] {
        for (gap, near) in [(planner_gap(), false), (0.015, true), (clearance, true)] {
            if let Err(d) = swing_up(rise, gap, near) {
                failures.push(format!(
                    "{rise} m up, edge {gap} m ahead: {:?}",
                    d.iter().map(|d| &d.message).collect::<Vec<_>>()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "swings up rejected:\n{}", failures.join("\n"));
    // Unmarked, the shorter rise cuts into the closest edge.
    let unmarked = swing_up(model().config.reach.step_height, clearance, false).err().unwrap_or_default();
    assert!(
        unmarked.iter().any(|d| d.code == "E0508"),
        "{:?}",
        unmarked.iter().map(|d| &d.message).collect::<Vec<_>>()
    );
}

/// 20 cm treads ask for 0.20 m steps up 3 cm: heel-toe soles climb them, level soles cannot
/// (the trailing foot lifts off flat), and the E0501 on the climb says to change the soles, not
/// `step_length`, which a climb does not use.
#[test]
fn deep_treads_climb_with_heel_toe_soles_and_the_level_soles_error_says_so() {
    let climb = |sole: &str| {
        let text = format!(
            "use robot thbip2\nmap m 3 m x 3 m resolution 1 cm {{\n  stairs at (1.50 m, 1.50 m) facing 0 deg steps 3 rise 3 cm \
             tread 20 cm width 80 cm\n}}\nmission t on m start (0.90 m, 1.50 m) facing 0 deg {{\n  walk 0.48 m\n  climb \
             stairs up 3 with sole {sole}\n}}\n"
        );
        let mut db = language::SourceDb::new();
        let root = db.add("climb.walk", &text);
        let program = language::check_source(&mut db, root, &language::RealFs).program.expect("checks");
        let r = compiler::pipeline::compile(&db, &program.missions[0], &CompileOptions::default());
        (db, r)
    };
    let (_, heel_toe) = climb("heel_toe");
    heel_toe.unwrap_or_else(|d| panic!("heel-toe soles: {d:#?}"));
    let (db, level) = climb("level");
    let errors = level.expect_err("level soles climbed 20 cm treads");
    let e = errors.iter().find(|d| d.code == "E0501").unwrap_or_else(|| panic!("{errors:#?}"));
    assert_eq!(db.line_col(e.primary.span).0, 7, "on the climb: {e:#?}");
    let help = e.help.as_deref().unwrap_or("");
    assert!(help.contains("heel_toe") && !help.contains("step_length"), "{help}");
}
