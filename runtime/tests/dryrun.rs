//! The dry run decodes the exact frames and re-checks the motion with the independent FK: a clean
//! bundle passes; each kind of defect is found.

mod common;

use common::robot;
use runtime::dryrun::{DryRunConfig, check};
use runtime::fk::Kinematics;
use runtime::load::from_bundle;

fn report_of(b: compiler::bundle::Bundle) -> runtime::dryrun::DryRunReport {
    let (robot, layout) = robot();
    let p = from_bundle(b, &robot, &layout).unwrap();
    check(&p, &robot, &layout, &DryRunConfig::default()).unwrap()
}

fn fixture() -> compiler::bundle::Bundle {
    let (robot, _) = robot();
    runtime::fixture::squat_bundle(&robot, 2.0, 0.25, 0.5).unwrap()
}

#[test]
fn independent_fk_puts_the_standing_soles_on_the_floor() {
    // The robot config says: pelvis at `pelvis_height`, standing posture -> soles flat at z = 0.
    let (robot, _) = robot();
    let model = compiler::robot::Model::thbip2().unwrap();
    let names: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    let k = Kinematics::from_urdf(&robot.urdf, &names).unwrap();
    let base = nalgebra::Isometry3::translation(0.0, 0.0, model.config.standing.pelvis_height);
    for foot in k.foot_poses(&base, &robot.standing) {
        assert!((foot.translation.z - robot.sole.ankle_height).abs() < 1e-6, "{}", foot.translation.z);
        let up = foot.rotation * nalgebra::Vector3::z();
        assert!((up.z - 1.0).abs() < 1e-9, "sole not level: {up}");
    }
}

#[test]
fn a_clean_bundle_passes() {
    let r = report_of(fixture());
    assert!(r.ok(), "{r}");
    assert_eq!(r.frames, r.cycles * 5);
    assert!(r.max_roundtrip_error <= 0.5e-4 + 1e-7);
}

#[test]
fn joint_limit_and_velocity_violations_are_found() {
    let (robot, _) = robot();
    let mut b = fixture();
    let nj = b.joint_count();
    let j = b.header.joint_names.iter().position(|n| n == "l_shoulder_pitch").unwrap();
    let upper = robot.joints[robot.joint_index("l_shoulder_pitch").unwrap()].upper;
    b.samples.joints[100 * nj + j] = (upper + 0.01) as f32;
    let r = report_of(b);
    assert!(r.counts.get("joint limit").copied().unwrap_or(0) >= 1, "{r}");
    assert!(r.counts.get("velocity limit").copied().unwrap_or(0) >= 1, "{r}");
}

#[test]
fn a_foot_pushed_into_the_floor_is_found() {
    let mut b = fixture();
    for k in 50..60 {
        b.samples.base[k][2] -= 0.01;
    }
    let r = report_of(b);
    assert!(r.counts.get("penetration").copied().unwrap_or(0) >= 10, "{r}");
}

#[test]
fn a_sliding_stance_foot_is_found() {
    let mut b = fixture();
    for k in 100..b.sample_count() {
        b.samples.base[k][0] += 0.0001 * (k - 100) as f32; // pelvis drifts forward, feet slide with it
    }
    let r = report_of(b);
    assert!(r.counts.get("stance slip").copied().unwrap_or(0) >= 1, "{r}");
}

#[test]
fn a_lifted_supporting_foot_is_found() {
    let mut b = fixture();
    for k in 20..30 {
        b.samples.base[k][2] += 0.02;
    }
    let r = report_of(b);
    assert!(r.counts.get("stance contact").copied().unwrap_or(0) >= 10, "{r}");
}

#[test]
fn overlapping_soles_are_found() {
    let (robot, _) = robot();
    let mut b = fixture();
    let nj = b.joint_count();
    let roll = b.header.joint_names.iter().position(|n| n == "l_hip_roll").unwrap();
    let lower = robot.joints[robot.joint_index("l_hip_roll").unwrap()].lower;
    // Swing the left leg inwards as far as the limit allows, with the left foot lifted (right support).
    for k in 0..b.sample_count() {
        b.samples.support[k] = compiler::bundle::Support::Right;
        let t = (k as f32 / 100.0).min(1.0);
        b.samples.joints[k * nj + roll] = (lower as f32 * 0.999) * t;
    }
    let r = report_of(b);
    let gap_closed = r.min_foot_gap < 0.05;
    assert!(gap_closed, "the soles did not approach: {r}");
    assert!(r.counts.contains_key("foot collision") || r.counts.contains_key("penetration"), "{r}");
}
