//! Tab. 1 straight walk: the gait compiles and verifies, and its physics holds.

mod gait_common;

use compiler::pipeline::{CompileOptions, compile_plan};
use compiler::robot::Model;
use gait_common::{straight_walk, tab1};

#[test]
fn tab1_walk_compiles_and_verifies() {
    let fx = straight_walk(6, 0.16, tab1);
    let model = Model::thbip2().expect("robot");
    let out = compile_plan(&fx.db, &model, &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default());
    let c = match out {
        Ok(c) => c,
        Err(d) => panic!("rejected: {d:#?}"),
    };
    eprintln!("tracking history {:?}", c.motion.tracking_history);
    for r in &c.report.statements {
        eprintln!("{r:?}");
    }
    assert!(c.report.max_tracking_error <= 0.002, "tracking {}", c.report.max_tracking_error);
}
