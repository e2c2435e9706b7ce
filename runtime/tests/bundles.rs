//! Bundles that must be refused before anything is sent: tampered, foreign versions, compiled for
//! another robot description, or not matching the robot's joints and control period.

mod common;

use common::robot;
use runtime::load::{self, E_BUNDLE_CONTENT, E_BUNDLE_INTEGRITY, E_BUNDLE_VERSION, E_ROBOT_MISMATCH};

fn fixture_bytes() -> Vec<u8> {
    let (robot, _) = robot();
    runtime::fixture::squat_bundle(&robot, 1.0, 0.2, 0.5).unwrap().to_bytes()
}

#[test]
fn a_good_bundle_loads_in_robot_joint_order() {
    let (robot, layout) = robot();
    let p = load::load(&fixture_bytes(), &robot, &layout).unwrap();
    assert_eq!(p.sample_count(), 200);
    assert_eq!(p.joint_count, robot.joints.len());
}

#[test]
fn a_tampered_bundle_is_refused() {
    let (robot, layout) = robot();
    let mut bytes = fixture_bytes();
    let n = bytes.len();
    bytes[n - 7] ^= 0x40; // one bit of one joint sample
    let e = load::load(&bytes, &robot, &layout).unwrap_err();
    assert_eq!((e.code, e.exit), (E_BUNDLE_INTEGRITY, 1));
    assert!(e.message.contains("hash"), "{e}");
    let e = load::load(&bytes[..n / 2], &robot, &layout).unwrap_err();
    assert_eq!(e.code, E_BUNDLE_INTEGRITY);
    let e = load::load(b"not a bundle at all", &robot, &layout).unwrap_err();
    assert_eq!(e.code, E_BUNDLE_INTEGRITY);
}

#[test]
fn an_unknown_format_version_is_refused() {
    let (robot, layout) = robot();
    let mut bytes = fixture_bytes();
    bytes[8] = 7;
    let e = load::load(&bytes, &robot, &layout).unwrap_err();
    assert_eq!((e.code, e.exit), (E_BUNDLE_VERSION, 1));
    assert!(e.message.contains('7'), "{e}");
}

#[test]
fn a_bundle_for_another_robot_description_is_refused() {
    let (robot, layout) = robot();
    let mut b = runtime::fixture::squat_bundle(&robot, 1.0, 0.2, 0.5).unwrap();
    b.header.provenance.robot_sha256 = compiler::bundle::sha256_hex(&[b"an older URDF"]);
    let e = load::load(&b.to_bytes(), &robot, &layout).unwrap_err();
    assert_eq!((e.code, e.exit), (E_ROBOT_MISMATCH, 1));
    // The robot hash is the compiler's description hash of the embedded URDF + TOML.
    let model = compiler::robot::Model::thbip2().unwrap();
    assert_eq!(robot.description_sha256, model.description_sha256());
}

#[test]
fn joint_set_and_period_must_match_the_robot() {
    let (robot, layout) = robot();
    let base = runtime::fixture::squat_bundle(&robot, 1.0, 0.2, 0.5).unwrap();
    let mut b = base.clone();
    b.header.joint_names[3] = "l_tail".into();
    let e = load::from_bundle(b, &robot, &layout).unwrap_err();
    assert_eq!(e.code, E_BUNDLE_CONTENT);
    let mut b = base.clone();
    b.header.control_period = 0.01;
    let e = load::from_bundle(b, &robot, &layout).unwrap_err();
    assert_eq!(e.code, E_BUNDLE_CONTENT);
    assert!(e.message.contains("0.01"), "{e}");
    let mut b = base;
    b.samples.joints[5] = 4.0; // beyond the ±3.2767 rad a setpoint frame carries
    let e = load::from_bundle(b, &robot, &layout).unwrap_err();
    assert_eq!(e.code, E_BUNDLE_CONTENT);
}

#[test]
fn opening_a_missing_can_interface_fails_cleanly() {
    // No machine has this interface; on this kernel there is no CAN at all. Either way: an error
    // that names the interface (the CLI exits 2), never a panic.
    let e = runtime::transport::socketcan::SocketCanTransport::open("thbipcnone0").err().expect("cannot open");
    assert!(e.contains("cannot open CAN interface thbipcnone0"), "{e}");
}
