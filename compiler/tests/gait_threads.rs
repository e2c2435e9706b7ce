//! The per-sample IK and dynamics run on worker threads over contiguous chunks of samples: the
//! motion must be bit-for-bit the same for any thread count.

mod gait_common;

use compiler::pipeline::generate_with_threads;
use compiler::robot::Model;
use gait_common::{straight_walk, tab1};

#[test]
fn threaded_generation_is_identical_to_single_threaded() {
    let fx = straight_walk(4, 0.16, tab1);
    let model = Model::thbip2().expect("robot");
    let (_, one) = generate_with_threads(&model, &fx.mission, &fx.plan, 1).expect("generates");
    for threads in [2, 3] {
        let (_, many) = generate_with_threads(&model, &fx.mission, &fx.plan, threads).expect("generates");
        assert_eq!(one.len(), many.len());
        assert_eq!(one.tracking_history, many.tracking_history, "{threads} threads");
        assert_eq!(one.coarse_history, many.coarse_history, "{threads} threads");
        for k in 0..one.len() {
            assert_eq!(one.q[k], many.q[k], "q at sample {k}, {threads} threads");
            assert_eq!(one.qd[k], many.qd[k], "qd at sample {k}, {threads} threads");
            assert_eq!(one.qdd[k], many.qdd[k], "qdd at sample {k}, {threads} threads");
            assert_eq!(one.base[k], many.base[k], "base at sample {k}, {threads} threads");
            assert_eq!(one.zmp[k], many.zmp[k], "zmp at sample {k}, {threads} threads");
            assert_eq!(one.com[k], many.com[k], "com at sample {k}, {threads} threads");
        }
    }
}

#[test]
fn verifier_reusing_the_last_pass_dynamics_equals_recomputing_them() {
    use compiler::verify::{self, bus::CycleSchedule};
    let fx = straight_walk(4, 0.16, tab1);
    let model = Model::thbip2().expect("robot");
    let schedule = CycleSchedule::from_config(&model.config);
    let (tl, motion) = generate_with_threads(&model, &fx.mission, &fx.plan, 1).expect("generates");
    assert_eq!(motion.dynamics.len(), motion.len());
    let mut fresh = motion.clone();
    fresh.dynamics.clear();
    let (reused, d1) = verify::verify(&model, &fx.mission, &tl, &motion, &schedule, &|_, _| 0.0);
    let (recomputed, d2) = verify::verify(&model, &fx.mission, &tl, &fresh, &schedule, &|_, _| 0.0);
    assert_eq!(format!("{reused:?}"), format!("{recomputed:?}"));
    assert_eq!(d1, d2);
    // And the stored torques are those of an independent RNEA + support split of the same sample.
    let mut data = compiler::robot::Data::new(&model);
    for k in (0..motion.len()).step_by(97) {
        compiler::robot::rnea(&model, &mut data, &motion.config(k), &motion.velocity(k), &motion.acceleration(k));
        let phase = &tl.phases[tl.phase_at(k as f64 * motion.dt)];
        let surface = compiler::gait::whole_body::support_surface(&motion.feet[k]);
        let sd = compiler::robot::support_wrenches(&model, &mut data, phase.support, surface).copied();
        assert_eq!(sd, motion.dynamics[k], "sample {k}");
    }
}

#[test]
fn threaded_verification_is_identical_to_single_threaded() {
    use compiler::verify::{bus::CycleSchedule, verify_with_threads};
    // A walk whose verification finds violations (a tight ZMP margin), so the merge of the
    // chunks' worst values is exercised too.
    let fx = straight_walk(4, 0.16, tab1);
    let model = Model::thbip2().expect("robot");
    let schedule = CycleSchedule::from_config(&model.config);
    let (tl, motion) = generate_with_threads(&model, &fx.mission, &fx.plan, 1).expect("generates");
    let mut strict = fx.mission.clone();
    for s in &mut strict.statements {
        s.gait.zmp_margin = 0.05;
    }
    for mission in [&fx.mission, &strict] {
        let (r1, d1) = verify_with_threads(&model, mission, &tl, &motion, &schedule, &|_, _| 0.0, 1);
        for threads in [2, 3, 5] {
            let (r, d) = verify_with_threads(&model, mission, &tl, &motion, &schedule, &|_, _| 0.0, threads);
            assert_eq!(format!("{r1:?}"), format!("{r:?}"), "{threads} threads");
            assert_eq!(d1, d, "{threads} threads");
        }
    }
    let (_, strict_diags) = verify_with_threads(&model, &strict, &tl, &motion, &schedule, &|_, _| 0.0, 1);
    assert!(strict_diags.iter().any(|d| d.code == "E0502"), "the strict margin is violated");
}
