//! Leg IK: FK → IK → FK round trips, the Newton fallback on a non-ideal geometry, error
//! reporting, and the TOML's reach figures against the kinematics.

mod robot_common;

use compiler::plan::Foothold;
use compiler::robot::*;
use nalgebra::{Isometry3, Vector3};
use robot_common::{Rng, TOML, URDF};

fn random_leg(m: &Model, foot: Foot, rng: &mut Rng) -> [f64; 6] {
    let mut q = [0.0; 6];
    for (k, j) in leg_joints(foot).enumerate() {
        let jm = &m.joints[j];
        // Stay clear of the limits and of the stretched knee so the pose is reachable.
        let lo = if k == 3 { 0.1 } else { jm.lower + 0.02 };
        q[k] = rng.range(lo, jm.upper - 0.02);
    }
    q
}

fn random_pelvis(rng: &mut Rng) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(0.2, 0.6)),
        Vector3::new(rng.range(-0.4, 0.4), rng.range(-0.4, 0.4), rng.range(-3.1, 3.1)),
    )
}

fn pose_gap(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    // Rotation gap as |log(Raᵀ Rb)| from the matrices (a quaternion dot product loses ~1e-8).
    let r = a.rotation.to_rotation_matrix().matrix().transpose() * b.rotation.to_rotation_matrix().matrix();
    ((a.translation.vector - b.translation.vector).norm(), compiler::robot::ik::rotation_log(&r).norm())
}

fn round_trips(m: &Model, n: usize, seed: u64) {
    let mut rng = Rng(seed);
    let mut d = Data::new(m);
    for foot in [Foot::Left, Foot::Right] {
        for _ in 0..n {
            let pelvis = random_pelvis(&mut rng);
            let q = random_leg(m, foot, &mut rng);
            let target = leg_fk(m, foot, &pelvis, &q);
            let sol = leg_ik(m, foot, &pelvis, &target).unwrap_or_else(|e| panic!("{foot:?} {q:?}: {e}"));
            let (dp, dr) = pose_gap(&leg_fk(m, foot, &pelvis, &sol), &target);
            assert!(dp < 1e-9 && dr < 1e-9, "FK(IK) off by {dp} m, {dr} rad");
            for k in 0..6 {
                assert!((sol[k] - q[k]).abs() < 1e-7, "{foot:?} joint {k}: {} vs {}", sol[k], q[k]);
            }
            // leg_fk agrees with the whole-body FK's foot frame.
            let mut full = Config { base: pelvis, q: [0.0; NQ] };
            full.q[leg_joints(foot)].copy_from_slice(&q);
            forward_kinematics(m, &mut d, &full);
            let b = foot_body(foot);
            assert!((d.pos[b] - target.translation.vector).norm() < 1e-12);
            assert!((d.rot[b] - target.rotation.to_rotation_matrix().matrix()).norm() < 1e-12);
        }
    }
}

#[test]
fn closed_form_round_trips_to_1e9() {
    let m = Model::thbip2().unwrap();
    assert!(m.legs.iter().all(|l| l.closed_form_exact));
    round_trips(&m, 500, 17);
}

#[test]
fn newton_fallback_round_trips_on_offset_geometry() {
    // A knee 6 mm forward of the hip-ankle line and a hip pitch axis 4 mm below the roll axis:
    // the closed form is only a guess, Newton must finish the job.
    let urdf = URDF
        .replacen("<origin xyz=\"0 0 -0.17\" rpy=\"0 0 0\"/>", "<origin xyz=\"0.006 0 -0.17\" rpy=\"0 0 0\"/>", 2)
        .replacen(
            "<child link=\"l_thigh\"/>\n    <origin xyz=\"0 0 0\"",
            "<child link=\"l_thigh\"/>\n    <origin xyz=\"0 0 -0.004\"",
            1,
        )
        .replacen(
            "<child link=\"r_thigh\"/>\n    <origin xyz=\"0 0 0\"",
            "<child link=\"r_thigh\"/>\n    <origin xyz=\"0 0 -0.004\"",
            1,
        );
    assert_ne!(urdf, URDF);
    let m = Model::from_strs(&urdf, &TOML.replace("pelvis_height = 0.434591", "pelvis_height = 0.4368")).unwrap();
    assert!(!m.legs[0].closed_form_exact && !m.legs[1].closed_form_exact);
    round_trips(&m, 200, 23);
}

#[test]
fn unreachable_targets_are_reported_with_distance_and_reach() {
    let m = Model::thbip2().unwrap();
    let pelvis = Isometry3::translation(0.0, 0.0, 0.45);
    let far = Isometry3::translation(0.0, 0.055, 0.45 - 0.07 - 0.40);
    match leg_ik(&m, Foot::Left, &pelvis, &far) {
        Err(IkError::Unreachable { distance, reach }) => {
            assert!((distance - 0.40).abs() < 1e-12 && (reach - 0.345).abs() < 1e-12);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // Exactly straight: the stretched-knee singularity.
    let straight = Isometry3::translation(0.0, 0.055, 0.035);
    assert!(matches!(leg_ik(&m, Foot::Left, &pelvis, &straight), Err(IkError::StretchedKnee { .. })));
    // Almost straight (knee 0.005 rad) is still refused; 0.02 rad is fine.
    for (knee, ok) in [(0.005, false), (0.02, true)] {
        let q = [0.0, 0.0, -knee / 2.0, knee, -knee / 2.0, 0.0];
        let t = leg_fk(&m, Foot::Left, &pelvis, &q);
        assert_eq!(leg_ik(&m, Foot::Left, &pelvis, &t).is_ok(), ok, "knee {knee}");
    }
    // A foot yawed beyond the hip yaw limit.
    let yawed = Isometry3::new(Vector3::new(0.0, 0.055, 0.1), Vector3::z() * 1.2);
    match leg_ik(&m, Foot::Left, &pelvis, &yawed) {
        Err(IkError::JointLimit { joint, value }) => {
            assert_eq!(joint, "l_hip_yaw");
            assert!((value - 1.2).abs() < 1e-9);
        }
        other => panic!("expected JointLimit, got {other:?}"),
    }
    // Non-finite input never panics.
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(leg_ik(&m, Foot::Left, &pelvis, &nan).is_err());
}

#[test]
fn rotation_log_is_accurate_everywhere() {
    use compiler::robot::ik::rotation_log;
    use nalgebra::Rotation3;
    let mut rng = Rng(5);
    for angle in [
        0.0,
        1e-12,
        1e-7,
        1e-3,
        0.5,
        2.0,
        3.0,
        std::f64::consts::PI - 1e-3,
        std::f64::consts::PI - 1e-9,
        std::f64::consts::PI,
    ] {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ));
        let r = Rotation3::from_axis_angle(&axis, angle);
        let v = rotation_log(r.matrix());
        assert!((v.norm() - angle).abs() < 1e-12, "angle {angle}: {}", v.norm());
        assert!((Rotation3::new(v).matrix() - r.matrix()).norm() < 1e-12, "angle {angle}");
    }
}

#[test]
fn standing_posture_is_the_ik_of_flat_feet() {
    let m = Model::thbip2().unwrap();
    let pelvis = m.standing_config().base;
    for (foot, y) in [(Foot::Left, 0.055), (Foot::Right, -0.055)] {
        let f = Foothold { foot, x: (0.170 - 0.175) * 0.3f64.sin(), y, z: 0.0, yaw: 0.0 };
        let q = leg_ik(&m, foot, &pelvis, &m.ankle_pose(&f)).unwrap();
        let expected = &m.config.standing.q[leg_joints(foot)];
        for k in 0..6 {
            assert!((q[k] - expected[k]).abs() < 1e-5, "{foot:?} {k}: {} vs {}", q[k], expected[k]);
        }
    }
}

#[test]
fn reach_figures_of_the_toml_are_kinematically_feasible() {
    // The footstep planner trusts [reach]; each extreme step must have an IK solution with the
    // pelvis 1 cm below standing height, midway between the feet, level.
    let m = Model::thbip2().unwrap();
    let r = &m.config.reach;
    let z = m.config.standing.pelvis_height - 0.01;
    let w0 = 0.11;
    let cases = [
        ("max_step_length", r.max_step_length / 2.0, w0 / 2.0, 0.0, -r.max_step_length / 2.0, -w0 / 2.0, 0.0),
        ("max_step_width", 0.0, r.max_step_width / 2.0, 0.0, 0.0, -r.max_step_width / 2.0, 0.0),
        ("min_foot_separation", 0.0, r.min_foot_separation / 2.0, 0.0, 0.0, -r.min_foot_separation / 2.0, 0.0),
        ("step_height", 0.08, w0 / 2.0, r.step_height, -0.08, -w0 / 2.0, 0.0),
        (
            "step_over_height (swing foot lifted mid-step)",
            0.0,
            w0 / 2.0,
            r.step_over_height + 0.01,
            0.0,
            -w0 / 2.0,
            0.0,
        ),
    ];
    for (name, lx, ly, lz, rx, ry, rz) in cases {
        let pelvis = Isometry3::translation((lx + rx) / 2.0, (ly + ry) / 2.0, z);
        let left = Foothold { foot: Foot::Left, x: lx, y: ly, z: lz, yaw: 0.0 };
        let right = Foothold { foot: Foot::Right, x: rx, y: ry, z: rz, yaw: 0.0 };
        for f in [left, right] {
            let res = leg_ik(&m, f.foot, &pelvis, &m.ankle_pose(&f));
            assert!(res.is_ok(), "{name}: {:?} foot: {res:?}", f.foot);
        }
    }
}
