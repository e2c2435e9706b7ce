//! Gait generation + IK + verification of straight Tab. 1 walks of 4, 8, 16 and 32 steps, and the
//! multibody ZMP tracking error. Prints a table (median of repeated runs).
//!
//! `cargo bench -p compiler --bench gait` (`GAIT_THREADS=1` for one worker thread; default: up to 2)

#[path = "../tests/gait_common/mod.rs"]
mod gait_common;

use compiler::gait::whole_body::Motion;
use compiler::pipeline::{self, CompileOptions};
use compiler::robot::Model;
use compiler::verify::{self, bus::CycleSchedule};
use gait_common::{straight_walk, tab1};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let model = Model::thbip2().expect("robot");
    let schedule = CycleSchedule::from_config(&model.config);
    let threads: usize = std::env::var("GAIT_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    // `GAIT_PROFILE=STEPS`: one generation + verification of a STEPS-step walk and nothing else (for
    // `valgrind --tool=callgrind`, whose instruction counts the shared machine's load does not move).
    if let Some(steps) = std::env::var("GAIT_PROFILE").ok().and_then(|v| v.parse::<usize>().ok()) {
        let fx = straight_walk(steps, 0.16, tab1);
        let (tl, motion) = pipeline::generate_with_threads(&model, &fx.mission, &fx.plan, threads).expect("generates");
        let (_report, diags) =
            verify::verify_with_threads(&model, &fx.mission, &tl, &motion, &schedule, &|_, _| 0.0, threads);
        println!(
            "{} samples, {} coarse + {} full-rate passes (tracking error after each, mm: {:.3?} + {:.3?}), {} diagnostics",
            motion.len(),
            motion.coarse_history.len(),
            motion.tracking_history.len(),
            motion.coarse_history.iter().map(|e| e * 1e3).collect::<Vec<_>>(),
            motion.tracking_history.iter().map(|e| e * 1e3).collect::<Vec<_>>(),
            diags.len()
        );
        return;
    }
    println!("worker threads: {}", compiler::gait::whole_body::worker_threads(threads));
    println!("gait + IK + multibody correction + verification, Tab. 1 straight walk (median of runs)");
    println!(
        "{:>6} {:>8} {:>10} {:>10} {:>10} {:>10} {:>9} {:>12}",
        "steps", "samples", "gait ms", "verify ms", "total ms", "µs/sample", "passes", "ZMP err mm"
    );
    println!("{:>6} {:>8} {:>10} {:>10} {:>10} {:>10} {:>9} {:>12}", "", "", "", "", "", "", "20ms+5ms", "");
    for steps in [4usize, 8, 16, 32] {
        let fx = straight_walk(steps, 0.16, tab1);
        let runs = if steps <= 8 { 7 } else { 5 };
        let (mut tg, mut tv, mut tt) = (Vec::new(), Vec::new(), Vec::new());
        let mut last: Option<Motion> = None;
        for _ in 0..runs {
            let t0 = Instant::now();
            let (tl, motion) =
                pipeline::generate_with_threads(&model, &fx.mission, &fx.plan, threads).expect("generates");
            let t1 = Instant::now();
            let (_report, diags) =
                verify::verify_with_threads(&model, &fx.mission, &tl, &motion, &schedule, &|_, _| 0.0, threads);
            let t2 = Instant::now();
            // Reported, not asserted: the timing is of the full verification either way.
            if let Some(d) = diags.iter().find(|d| d.is_error()) {
                eprintln!("warning: {steps}-step walk does not verify: {}", d.message);
            }
            tg.push((t1 - t0).as_secs_f64() * 1e3);
            tv.push((t2 - t1).as_secs_f64() * 1e3);
            tt.push((t2 - t0).as_secs_f64() * 1e3);
            last = Some(motion);
        }
        let m = last.expect("ran");
        let total = median(tt);
        println!(
            "{:>6} {:>8} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>9} {:>12.3}",
            steps,
            m.len(),
            median(tg),
            median(tv),
            total,
            total * 1e3 / m.len() as f64,
            format!("{}+{}", m.coarse_history.len(), m.tracking_history.len()),
            m.max_tracking_error() * 1e3
        );
    }
    // The whole compile_plan (with bundle bytes) of the 16-step walk.
    let fx = straight_walk(16, 0.16, tab1);
    let mut t = Vec::new();
    for _ in 0..3 {
        let t0 = Instant::now();
        match pipeline::compile_plan(&fx.db, &model, &fx.mission, &fx.plan, &|_, _| 0.0, &CompileOptions::default()) {
            Ok(c) => {
                let bytes = c.bundle.to_bytes();
                t.push(t0.elapsed().as_secs_f64() * 1e3);
                assert!(!bytes.is_empty());
            }
            Err(d) => {
                eprintln!("warning: 16-step compile_plan rejected: {}", d[0].message);
                return;
            }
        }
    }
    println!("16-step compile_plan incl. bundle encoding: {:.2} ms", median(t));
}
