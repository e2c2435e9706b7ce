//! Physics of the generated gait, asserted against independent recomputation: the exported ZMP
//! equals the ZMP recomputed from the exported motion by finite differences, the stance foot does
//! not slip, the motion starts and ends at rest, Tab. 1 timings are in the phase table, and
//! infeasible missions are rejected at the right line. Bundles are deterministic and tamper-proof.

mod gait_common;

use compiler::bundle::{Bundle, BundleError};
use compiler::gait::timeline::Contact;
use compiler::pipeline::{CompileOptions, Compiled, compile_plan};
use compiler::robot::{self, Config, Data, Foot, Model, NQ};
use gait_common::{straight_walk, tab1};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::OnceLock;

fn model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| Model::thbip2().expect("robot"))
}

fn walk4() -> &'static (gait_common::Fixture, Compiled) {
    static C: OnceLock<(gait_common::Fixture, Compiled)> = OnceLock::new();
    C.get_or_init(|| {
        let fx = straight_walk(4, 0.16, tab1);
        let c = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
            .unwrap_or_else(|d| panic!("rejected: {d:#?}"));
        (fx, c)
    })
}

#[test]
fn exported_zmp_equals_finite_difference_recomputation() {
    let (_, c) = walk4();
    let b = Bundle::from_bytes(&c.bundle.to_bytes()).expect("round trip");
    let n = b.sample_count();
    let dt = b.header.control_period;
    let m = model();
    let mut data = Data::new(m);
    let cfg = |k: usize| {
        let s = b.samples.base[k].map(f64::from);
        let mut q = [0.0; NQ];
        for (j, v) in b.joints_at(k).iter().enumerate() {
            q[j] = f64::from(*v);
        }
        Config {
            base: Isometry3::from_parts(
                Translation3::new(s[0], s[1], s[2]),
                UnitQuaternion::from_euler_angles(s[3], s[4], s[5]),
            ),
            q,
        }
    };
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let (p, c0, nx) = (cfg(k.saturating_sub(1)), cfg(k), cfg((k + 1).min(n - 1)));
        let (bp, bc, bn) = (p.base.translation.vector, c0.base.translation.vector, nx.base.translation.vector);
        let yaw = |c: &Config| c.base.rotation.euler_angles().2;
        let mut v = robot::Velocity {
            linear: (bn - bp) / (2.0 * dt),
            angular: Vector3::new(0.0, 0.0, (yaw(&nx) - yaw(&p)) / (2.0 * dt)),
            qd: [0.0; NQ],
        };
        let mut a = robot::Acceleration {
            linear: (bn - 2.0 * bc + bp) / (dt * dt),
            angular: Vector3::new(0.0, 0.0, (yaw(&nx) - 2.0 * yaw(&c0) + yaw(&p)) / (dt * dt)),
            qdd: [0.0; NQ],
        };
        for j in 0..NQ {
            v.qd[j] = (nx.q[j] - p.q[j]) / (2.0 * dt);
            a.qdd[j] = (nx.q[j] - 2.0 * c0.q[j] + p.q[j]) / (dt * dt);
        }
        let w = robot::external_wrench(m, &mut data, &c0, &v, &a);
        let z = robot::zmp_of_wrench(m, &w, 0.0).expect("vertical load");
        let e = (z.x - f64::from(b.samples.zmp[k][0])).hypot(z.y - f64::from(b.samples.zmp[k][1]));
        worst = worst.max(e);
    }
    // f32 storage of positions (~6e-8 m) amplified by 1/dt² in the accelerations.
    assert!(worst < 1.5e-3, "recomputed ZMP differs by {worst} m");
}

#[test]
fn stance_foot_does_not_slip_and_motion_rests_at_both_ends() {
    let (_, c) = walk4();
    let m = model();
    let mut worst: f64 = 0.0;
    for k in 0..c.motion.len() {
        for (i, foot) in [Foot::Left, Foot::Right].into_iter().enumerate() {
            let f = &c.motion.feet[k][i];
            if f.contact != Contact::Flat {
                continue;
            }
            let mut leg = [0.0; 6];
            leg.copy_from_slice(&c.motion.q[k][robot::leg_joints(foot)]);
            let ankle = robot::leg_fk(m, foot, &c.motion.base[k], &leg);
            let want = Vector3::new(f.foothold.x, f.foothold.y, f.foothold.z + m.config.sole.ankle_height);
            worst = worst.max((ankle.translation.vector - want).norm());
            // Flat and level on the floor.
            let (roll, pitch, _) = ankle.rotation.euler_angles();
            assert!(roll.abs() < 1e-6 && pitch.abs() < 1e-6, "sample {k}: stance sole tilted");
        }
    }
    assert!(worst < 1e-6, "stance ankle moved by {worst} m");
    for k in [0, c.motion.len() - 1] {
        let qd = c.motion.qd[k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let bv = c.motion.base_vel[k][0].norm();
        // The first reference change sits exactly at the preview horizon, whose last gain is tiny
        // but not zero: rest to well below one encoder count (3e-5 rad) per second.
        assert!(qd < 1e-4 && bv < 1e-5, "sample {k} not at rest: qd {qd}, base {bv}");
    }
}

#[test]
fn tab1_timings_are_in_the_phase_table() {
    let (_, c) = walk4();
    let phases = &c.bundle.header.phases;
    let ss: Vec<f64> = phases.iter().filter(|p| p.kind == "single_support").map(|p| p.t_end - p.t_start).collect();
    let ds: Vec<f64> = phases.iter().filter(|p| p.kind == "double_support").map(|p| p.t_end - p.t_start).collect();
    assert_eq!(ss.len(), 5);
    assert!(ss.iter().all(|d| (d - 1.4).abs() < 1e-9), "{ss:?}");
    assert!(ds.iter().all(|d| (d - 0.6).abs() < 1e-9), "{ds:?}");
    // A walking cycle is one DS + one SS = 2 s (30 % double support).
    for w in phases.windows(2) {
        if w[0].kind == "double_support" && w[1].kind == "single_support" {
            assert!((w[1].t_end - w[0].t_start - 2.0).abs() < 1e-9);
        }
    }
    // The planning duration of each swing: DS + SS + DS = 2.6 s.
    for s in &c.timeline.swings {
        assert!((s.t_window_end - s.t_window_start - 2.6).abs() < 1e-9);
        assert!((s.t_touchdown - s.t_liftoff - 1.4).abs() < 1e-9);
    }
    // The phases point at the walk statement's line.
    let walk = phases.iter().find(|p| p.kind == "single_support").expect("ss");
    assert_eq!(walk.source.line, 4);
}

#[test]
fn bundles_are_deterministic_and_tampering_is_refused() {
    let (fx, c) = walk4();
    let again = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
        .expect("compiles");
    let bytes = c.bundle.to_bytes();
    assert_eq!(bytes, again.bundle.to_bytes());
    // Well under a few MB for 60 s: bytes per second of motion.
    let per_second = bytes.len() as f64 / (c.bundle.sample_count() as f64 * c.bundle.header.control_period);
    assert!(per_second * 60.0 < 3.0e6, "{per_second} B/s");
    let mut tampered = bytes.clone();
    let k = bytes.len() - 100;
    tampered[k] ^= 0x01;
    assert_eq!(Bundle::from_bytes(&tampered), Err(BundleError::HashMismatch));
}

#[test]
fn too_long_steps_are_rejected_on_the_walk_line() {
    let fx = straight_walk(4, 0.30, tab1);
    let d = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
        .expect_err("0.30 m steps cannot be walked");
    let first = d.iter().find(|d| d.is_error()).expect("an error");
    assert!(first.code.starts_with("E05"), "{first:?}");
    assert_eq!(fx.db.line_col(first.primary.span).0, 4, "{first:?}");
}

#[test]
fn too_short_cycle_is_rejected_on_the_walk_line() {
    let fast = |span| {
        let mut g = tab1(span);
        g.cycle = 0.5;
        g.single_support = 0.35;
        g.double_support = 0.15;
        g
    };
    let fx = straight_walk(4, 0.16, fast);
    let d = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
        .expect_err("a 0.5 s cycle is too fast");
    let codes: Vec<&str> = d.iter().filter(|d| d.is_error()).map(|d| d.code).collect();
    assert!(!codes.is_empty());
    let first = d.iter().find(|d| d.is_error()).expect("an error");
    assert_eq!(fx.db.line_col(first.primary.span).0, 4, "{d:#?}");
    assert!(first.message.contains(" at t = ") || first.code == "E0501", "{}", first.message);
}

#[test]
fn inconsistent_timing_is_an_error_not_a_rescale() {
    let odd = |span| {
        let mut g = tab1(span);
        g.cycle = 1.0;
        g
    };
    let fx = straight_walk(2, 0.16, odd);
    let d = compile_plan(&fx.db, model(), &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default())
        .expect_err("cycle 1 s with 1.4 + 0.6 s phases");
    assert_eq!(d[0].code, "E0513");
}
