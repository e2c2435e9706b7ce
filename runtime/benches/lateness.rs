//! `cargo bench -p runtime --bench lateness`: wake-up lateness of the real control loop's sleep
//! (`MonotonicClock::sleep_until` against absolute deadlines) on this machine. Measured and printed,
//! never asserted: the figures depend on the load of the machine.

use runtime::clock::{Clock, MonotonicClock};
use std::time::Duration;

fn measure(period: Duration, cycles: u32) -> (f64, f64, f64, u32) {
    let mut clock = MonotonicClock::new(1.0);
    let t0 = clock.now();
    let mut late = Vec::with_capacity(cycles as usize);
    let mut overruns = 0;
    for c in 1..=cycles {
        let deadline = t0 + period * c;
        clock.sleep_until(deadline);
        let l = clock.now().saturating_sub(deadline);
        if l > period {
            overruns += 1;
        }
        late.push(l.as_secs_f64());
    }
    late.sort_by(f64::total_cmp);
    let pick = |q: f64| late[((late.len() - 1) as f64 * q).round() as usize];
    (pick(0.5), pick(0.99), *late.last().unwrap(), overruns)
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else to parse.
    println!("wake-up lateness of MonotonicClock::sleep_until (absolute deadlines)");
    println!("{:>10} {:>8} {:>10} {:>10} {:>10} {:>9}", "period", "cycles", "p50 ms", "p99 ms", "max ms", "overruns");
    for (period_ms, cycles) in [(5.0, 2000u32), (1.0, 5000)] {
        let (p50, p99, max, over) = measure(Duration::from_secs_f64(period_ms / 1e3), cycles);
        println!(
            "{:>8} ms {:>8} {:>10.3} {:>10.3} {:>10.3} {:>9}",
            period_ms,
            cycles,
            p50 * 1e3,
            p99 * 1e3,
            max * 1e3,
            over
        );
    }
}
