//! Time for the control loop. Playback only sees a [`Clock`]: the monotonic wall clock for real
//! runs, a virtual clock for tests and as-fast-as-possible simulation (no wall-clock assertions).

use std::time::{Duration, Instant};

pub trait Clock {
    /// Time since the clock's start (monotonic).
    fn now(&self) -> Duration;
    /// Blocks until `now() >= t` (returns at once when already past).
    fn sleep_until(&mut self, t: Duration);
}

/// `Instant`-based clock; `speed` > 1 runs faster than real time (timeouts scale with it).
pub struct MonotonicClock {
    start: Instant,
    speed: f64,
}

impl MonotonicClock {
    pub fn new(speed: f64) -> Self {
        MonotonicClock { start: Instant::now(), speed: if speed > 0.0 && speed.is_finite() { speed } else { 1.0 } }
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.start.elapsed().mul_f64(self.speed)
    }

    fn sleep_until(&mut self, t: Duration) {
        let wall = t.div_f64(self.speed);
        let now = self.start.elapsed();
        if wall > now {
            std::thread::sleep(wall - now);
        }
    }
}

/// A clock that jumps to each deadline. `late_wakeups` makes chosen wake-ups late (for testing the
/// overrun counter and the deadline watchdog); `work` is added to `now` on every `advance` call.
#[derive(Clone, Debug, Default)]
pub struct VirtualClock {
    t: Duration,
    /// (from time, extra lateness): the first wake-up at or after `from` is late by that much.
    late_wakeups: Vec<(Duration, Duration)>,
}

impl VirtualClock {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn late_wakeup(&mut self, from: Duration, lateness: Duration) {
        self.late_wakeups.push((from, lateness));
        self.late_wakeups.sort();
    }

    /// Moves time forward by `d` (simulated work or a retry wait).
    pub fn advance(&mut self, d: Duration) {
        self.t += d;
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> Duration {
        self.t
    }

    fn sleep_until(&mut self, t: Duration) {
        if t > self.t {
            self.t = t;
        }
        if let Some(pos) = self.late_wakeups.iter().position(|&(from, _)| from <= self.t) {
            let (_, late) = self.late_wakeups.remove(pos);
            self.t += late;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virtual_clock_jumps_and_injects_lateness() {
        let mut c = VirtualClock::new();
        c.sleep_until(Duration::from_millis(5));
        assert_eq!(c.now(), Duration::from_millis(5));
        c.sleep_until(Duration::from_millis(1));
        assert_eq!(c.now(), Duration::from_millis(5));
        c.late_wakeup(Duration::from_millis(9), Duration::from_millis(7));
        c.sleep_until(Duration::from_millis(10));
        assert_eq!(c.now(), Duration::from_millis(17));
        c.sleep_until(Duration::from_millis(20));
        assert_eq!(c.now(), Duration::from_millis(20));
    }
}
