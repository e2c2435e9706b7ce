//! Per-sample costs of the robot model on THBIP-II (floating base + 14 joints, 15 bodies):
//! RNEA, support split, multibody ZMP, one leg's IK, forward kinematics.
//! Run: `cargo bench -p compiler --bench dynamics`.
//!
//! Instruction counts (repeatable on a loaded machine; no hardware counters in this VM): with
//! `THBIPC_BENCH_CALLS=N` the binary skips criterion and calls each function N times from its
//! own `count_*` function, so `valgrind --tool=callgrind` gives the instructions per call as
//! `count_*`'s inclusive cost / N, e.g.
//! `THBIPC_BENCH_CALLS=10000 valgrind --tool=callgrind --callgrind-out-file=cg.out target/release/deps/dynamics-*`
//! then `callgrind_annotate --inclusive=yes cg.out | grep count_`.
//!
//! Two groups: `wall/…` (criterion's wall clock) and `cpu/…` (this thread's CPU time, from
//! `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`), because the shared 2-core machine is often loaded
//! several times over and wall time then measures the scheduler, not the code.
#![allow(unsafe_code)] // one libc call: clock_gettime

use compiler::bundle::Support;
use compiler::robot::*;
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, black_box, criterion_group};
use nalgebra::{Isometry3, Vector3};

fn sample(m: &Model) -> State {
    let mut s = State::at_rest(m.standing_config());
    s.config.base = Isometry3::new(Vector3::new(0.3, 0.1, 0.43), Vector3::new(0.02, -0.03, 0.4));
    for i in 0..NQ {
        let x = i as f64;
        s.config.q[i] += 0.05 * (x * 0.7).sin();
        s.velocity.qd[i] = 0.8 * (x * 1.3).cos();
        s.acceleration.qdd[i] = 3.0 * (x * 0.9).sin();
    }
    s.velocity.linear = Vector3::new(0.2, 0.05, -0.01);
    s.velocity.angular = Vector3::new(0.1, -0.2, 0.3);
    s.acceleration.linear = Vector3::new(0.5, -0.3, 0.2);
    s.acceleration.angular = Vector3::new(-0.4, 0.6, 0.1);
    s
}

/// Thread CPU time in nanoseconds.
struct ThreadCpuTime;

fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

struct Nanos;

impl ValueFormatter for Nanos {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else {
            (1e-6, "ms")
        };
        for v in values.iter_mut() {
            *v *= factor;
        }
        unit
    }
    fn scale_throughputs(&self, _typical: f64, _t: &Throughput, values: &mut [f64]) -> &'static str {
        for v in values.iter_mut() {
            *v = 1e9 / *v;
        }
        "elem/s"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanos
    }
}

fn benches<M: Measurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let m = Model::thbip2().expect("THBIP-II loads");
    let mut d = Data::new(&m);
    let s = sample(&m);

    c.bench_function(&format!("{group}/rnea (floating base + 14 joints)"), |b| {
        b.iter(|| {
            let w = rnea(&m, &mut d, black_box(&s.config), black_box(&s.velocity), black_box(&s.acceleration));
            black_box(w.tau[3])
        })
    });
    c.bench_function(&format!("{group}/rnea + double-support split"), |b| {
        b.iter(|| {
            rnea(&m, &mut d, black_box(&s.config), black_box(&s.velocity), black_box(&s.acceleration));
            black_box(support_wrenches(&m, &mut d, Support::Double, 0.0).map(|w| w.tau[3]).unwrap_or(0.0))
        })
    });
    c.bench_function(&format!("{group}/zmp (full multibody, one sample)"), |b| {
        b.iter(|| black_box(zmp(&m, &mut d, black_box(&s), 0.0)))
    });
    c.bench_function(&format!("{group}/forward_kinematics"), |b| {
        b.iter(|| {
            forward_kinematics(&m, &mut d, black_box(&s.config));
            black_box(d.com_total)
        })
    });
    let pelvis = s.config.base;
    let q6: [f64; 6] = s.config.q[0..6].try_into().expect("six leg joints");
    let ankle = leg_fk(&m, Foot::Left, &pelvis, &q6);
    c.bench_function(&format!("{group}/leg_ik (closed form, one leg)"), |b| {
        b.iter(|| black_box(leg_ik(&m, Foot::Left, black_box(&pelvis), black_box(&ankle))))
    });
}

fn wall(c: &mut Criterion) {
    benches(c, "wall");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    benches(c, "cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = cpu
}
#[inline(never)]
fn count_rnea(m: &Model, d: &mut Data, s: &State, n: usize) -> f64 {
    (0..n).map(|_| rnea(m, d, black_box(&s.config), black_box(&s.velocity), black_box(&s.acceleration)).tau[3]).sum()
}

#[inline(never)]
fn count_rnea_split(m: &Model, d: &mut Data, s: &State, n: usize) -> f64 {
    let mut acc = 0.0;
    for _ in 0..n {
        rnea(m, d, black_box(&s.config), black_box(&s.velocity), black_box(&s.acceleration));
        acc += support_wrenches(m, d, Support::Double, 0.0).map(|w| w.tau[3]).unwrap_or(0.0);
    }
    acc
}

#[inline(never)]
fn count_zmp(m: &Model, d: &mut Data, s: &State, n: usize) -> f64 {
    (0..n).map(|_| zmp(m, d, black_box(s), 0.0).map_or(0.0, |p| p.x)).sum()
}

#[inline(never)]
fn count_forward_kinematics(m: &Model, d: &mut Data, s: &State, n: usize) -> f64 {
    (0..n)
        .map(|_| {
            forward_kinematics(m, d, black_box(&s.config));
            d.com_total.x
        })
        .sum()
}

#[inline(never)]
fn count_leg_ik(m: &Model, pelvis: &Isometry3<f64>, ankle: &Isometry3<f64>, n: usize) -> f64 {
    (0..n).map(|_| leg_ik(m, Foot::Left, black_box(pelvis), black_box(ankle)).map_or(0.0, |q| q[3])).sum()
}

/// The `THBIPC_BENCH_CALLS` mode (see the module docs).
fn count_calls(n: usize) {
    let m = Model::thbip2().expect("THBIP-II loads");
    let mut d = Data::new(&m);
    let s = sample(&m);
    let q6: [f64; 6] = s.config.q[0..6].try_into().expect("six leg joints");
    let ankle = leg_fk(&m, Foot::Left, &s.config.base, &q6);
    let sum = count_rnea(&m, &mut d, &s, n)
        + count_rnea_split(&m, &mut d, &s, n)
        + count_zmp(&m, &mut d, &s, n)
        + count_forward_kinematics(&m, &mut d, &s, n)
        + count_leg_ik(&m, &s.config.base, &ankle, n);
    println!("{n} calls each (checksum {sum:.6e})");
}

fn main() {
    if let Some(n) = std::env::var("THBIPC_BENCH_CALLS").ok().and_then(|v| v.parse().ok()) {
        count_calls(n);
        return;
    }
    wall_time();
    cpu_time();
    Criterion::default().configure_from_args().final_summary();
}
