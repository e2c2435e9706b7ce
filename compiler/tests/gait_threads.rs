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
