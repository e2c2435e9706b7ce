//! Kicks off the robot's heading and stairs with level soles.
//!
//! - A kick out to the kicking foot's side verifies, and at the middle of the strike the foot
//!   (recomputed by forward kinematics from the motion, independently of the timeline) moves along
//!   the requested world direction at the speed the strength sets; so does a kick ahead.
//! - A kick across the support foot is refused with E0514 on the kick's line and the hint to turn.
//! - Level soles climb (and descend) the 4 cm / 18 cm stairs: the mission verifies with the soles
//!   level on the ground, every ankle pitch inside its limits and the ZMP tracked within 2 mm.

use compiler::gait::timeline::{Contact, PhaseKind, kick_speed};
use compiler::pipeline::{CompileOptions, Compiled, compile};
use compiler::robot::{self, Data, Foot, Model};
use language::Diagnostic;
use std::sync::OnceLock;

fn model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| Model::thbip2().expect("robot"))
}

/// Checks and compiles the first mission of `source` (written to a scratch file named `name`).
fn compile_source(name: &str, source: &str) -> (language::SourceDb, Result<Compiled, Vec<Diagnostic>>) {
    let dir = std::env::temp_dir().join(format!("thbipc-gait-offaxis-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join(name);
    std::fs::write(&path, source).expect("write mission");
    let (db, checked) = language::check_file(&path).expect("reads");
    let program = checked.program.unwrap_or_else(|| panic!("{name} does not check: {:#?}", checked.diagnostics));
    let result = compile(&db, &program.missions[0], &CompileOptions::default());
    (db, result)
}

fn kick_mission(foot: &str, strength: u32, toward_deg: i32) -> String {
    format!(
        "use robot thbip2\nuse gait natural\nmission kick start (0 m, 0 m) facing 0 deg {{\n  stand 1 s\n  \
         kick {foot} strength {strength} % toward {toward_deg} deg\n  stand 1 s\n}}\n"
    )
}

/// Ankle (foot body origin) of `foot` at every sample, by forward kinematics of the motion.
fn ankle_track(c: &Compiled, foot: Foot) -> Vec<[f64; 3]> {
    let m = model();
    let mut data = Data::new(m);
    (0..c.motion.len())
        .map(|k| {
            robot::forward_kinematics(m, &mut data, &c.motion.config(k));
            let p = data.pos[robot::foot_body(foot)];
            [p.x, p.y, p.z]
        })
        .collect()
}

/// The foot's velocity (central difference of the FK ankle) at the middle of the strike.
fn strike_velocity(c: &Compiled, foot: Foot) -> [f64; 3] {
    let strike = c.timeline.phases.iter().find(|p| p.kind == PhaseKind::KickStrike).expect("a strike phase");
    let dt = c.motion.dt;
    let k = (((strike.t0 + strike.t1) / 2.0) / dt).round() as usize;
    let a = ankle_track(c, foot);
    std::array::from_fn(|i| (a[k + 1][i] - a[k - 1][i]) / (2.0 * dt))
}

fn assert_strike_along(c: &Compiled, foot: Foot, strength: f64, toward_deg: f64) {
    let v = strike_velocity(c, foot);
    let horizontal = v[0].hypot(v[1]);
    let heading = v[1].atan2(v[0]).to_degrees();
    let expected = kick_speed(strength);
    assert!(
        (heading - toward_deg).abs() < 1.0,
        "strike heads {heading:.2} deg, asked {toward_deg} deg (velocity {v:?})"
    );
    assert!(
        (horizontal - expected).abs() < 0.02 * expected,
        "strike speed {horizontal:.4} m/s, strength asks {expected:.4}"
    );
    assert!(v[2].abs() < 0.15 * horizontal, "strike rises at {:.3} m/s against {horizontal:.3} m/s", v[2]);
}

#[test]
fn a_kick_out_to_the_side_verifies_and_strikes_along_the_world_direction() {
    // Right foot, robot facing 0 deg: -90 deg is straight out to its right.
    let (_, result) = compile_source("side_kick.walk", &kick_mission("right", 80, -90));
    let c = result
        .unwrap_or_else(|d| panic!("side kick rejected: {:#?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()));
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert!(c.report.max_tracking_error <= 0.002, "tracking {} m", c.report.max_tracking_error);
    assert_strike_along(&c, Foot::Right, 0.8, -90.0);
    // The leg swings out by hip roll while the ankle roll stays inside its limits: the sole rolls
    // with the leg in the air (it is level again when it lands).
    let m = model();
    let hip_roll = m.joint_index("r_hip_roll").expect("joint");
    let ankle_roll = m.joint_index("r_ankle_roll").expect("joint");
    let joint = &m.joints[ankle_roll];
    let widest = c.motion.q.iter().map(|q| q[hip_roll]).fold(0.0, f64::min);
    assert!(widest < -0.35, "right hip roll reaches only {widest} rad");
    for (k, q) in c.motion.q.iter().enumerate() {
        assert!(q[ankle_roll] >= joint.lower && q[ankle_roll] <= joint.upper, "ankle roll {} at {k}", q[ankle_roll]);
    }
    let rolled = c.motion.feet.iter().map(|f| f[1].roll.abs()).fold(0.0, f64::max);
    assert!(rolled > 0.2, "the kicking sole rolls at most {rolled} rad");
    for f in &c.motion.feet {
        if f[1].contact != Contact::Air {
            assert_eq!(f[1].roll, 0.0, "a sole on the ground rolls");
        }
    }
}

#[test]
fn a_kick_ahead_strikes_forward_at_the_strength_speed() {
    let (_, result) = compile_source("forward_kick.walk", &kick_mission("left", 50, 0));
    let c = result.unwrap_or_else(|d| panic!("kick rejected: {:#?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()));
    assert_strike_along(&c, Foot::Left, 0.5, 0.0);
}

#[test]
fn a_kick_across_the_support_foot_is_refused_with_a_hint_to_turn() {
    // Right foot to the left and back, across the left foot.
    let (db, result) = compile_source("cross_kick.walk", &kick_mission("right", 80, 120));
    let Err(d) = result else { panic!("a kick across the support foot is accepted") };
    let first = d.iter().find(|d| d.is_error()).expect("an error");
    assert_eq!(first.code, "E0514", "{first:#?}");
    assert_eq!(db.line_col(first.primary.span).0, 5, "{first:#?}");
    assert!(first.help.as_deref().is_some_and(|h| h.contains("turn first")), "{first:#?}");
}

#[test]
fn a_kick_off_the_edge_of_the_map_is_refused_as_leaving_it() {
    // The strike carries the left sole past x = 2 m, off the map: E0515 on the kick's line, not a
    // penetration or clearance figure against the wall the map stands for there.
    let source = "use robot thbip2\nmap room 2 m x 2 m resolution 1 cm { }\n\
                  mission m on room start (1.85 m, 1 m) facing 0 deg {\n  kick left strength 80 % toward 0 deg\n}\n";
    let (db, result) = compile_source("edge_kick.walk", source);
    let Err(d) = result else { panic!("a kick off the map is accepted") };
    let codes: Vec<&str> = d.iter().filter(|d| d.is_error()).map(|d| d.code).collect();
    assert_eq!(codes, ["E0515"], "{d:#?}");
    assert_eq!(db.line_col(d[0].primary.span).0, 4, "{d:#?}");
    assert!(d[0].message.contains("Left sole leaves the map"), "{}", d[0].message);
    // The same kick from 0.3 m further in stays on the map.
    let inside = source.replace("start (1.85 m, 1 m)", "start (1.55 m, 1 m)");
    let (_, result) = compile_source("inside_kick.walk", &inside);
    assert!(result.is_ok(), "{:?}", result.err().map(|d| d.iter().map(|d| d.message.clone()).collect::<Vec<_>>()));
}

#[test]
fn level_soles_climb_the_stairs_with_the_ankles_inside_their_limits() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/stairs.walk");
    let source = std::fs::read_to_string(path).expect("stairs example").replace("use gait natural", "use gait level");
    assert!(source.contains("use gait level"));
    let (_, result) = compile_source("stairs_level.walk", &source);
    let c = result
        .unwrap_or_else(|d| panic!("level stairs rejected: {:#?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()));
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert!(c.report.max_tracking_error <= 0.002, "tracking {} m", c.report.max_tracking_error);
    // Level soles: never a heel or toe roll, never pitched.
    for f in c.motion.feet.iter().flatten() {
        assert!(matches!(f.contact, Contact::Flat | Contact::Air), "{:?}", f.contact);
        assert_eq!(f.pitch, 0.0);
    }
    let m = model();
    for name in ["l_ankle_pitch", "r_ankle_pitch"] {
        let j = m.joint_index(name).expect("joint");
        let (lo, hi) =
            c.motion.q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| (lo.min(q[j]), hi.max(q[j])));
        assert!(lo >= m.joints[j].lower && hi <= m.joints[j].upper, "{name} spans [{lo}, {hi}]");
    }
    // It climbs: the pelvis is 12 cm higher on the landing (less the crouch) than at the start.
    let z: Vec<f64> = c.motion.base.iter().map(|b| b.translation.vector.z).collect();
    let top = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(top - z[0] > 0.09, "pelvis rises {} m", top - z[0]);
}
