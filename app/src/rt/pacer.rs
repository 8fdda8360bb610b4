//! Pacing to absolute deadlines, with the clock injectable so that the skip-ahead and the
//! overrun counting are tested without sleeping.

use std::time::Duration;
#[cfg(not(target_os = "linux"))]
use std::time::Instant;

/// A monotonic clock the loop sleeps on.
pub trait Clock {
    /// Nanoseconds since an arbitrary, fixed origin.
    fn now_ns(&self) -> u64;
    /// Sleeps until `deadline_ns` (returns at once if it has passed).
    fn sleep_until_ns(&mut self, deadline_ns: u64);
}

/// The system's monotonic clock. On Linux it sleeps with `clock_nanosleep(CLOCK_MONOTONIC,
/// TIMER_ABSTIME)` to the deadline itself, so a wake-up is never pushed back by the time spent
/// computing how long to sleep, and an interrupted sleep resumes to the same deadline.
#[derive(Clone, Copy, Debug)]
pub struct SystemClock {
    #[cfg(not(target_os = "linux"))]
    origin: Instant,
    #[cfg(target_os = "linux")]
    origin_ns: u64,
}

#[cfg(target_os = "linux")]
fn monotonic_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
    u64::try_from(t.tv_sec)
        .unwrap_or(0)
        .saturating_mul(1_000_000_000)
        .saturating_add(u64::try_from(t.tv_nsec).unwrap_or(0))
}

impl SystemClock {
    /// A clock whose origin is now.
    pub fn new() -> Self {
        Self {
            #[cfg(not(target_os = "linux"))]
            origin: Instant::now(),
            #[cfg(target_os = "linux")]
            origin_ns: monotonic_ns(),
        }
    }

    /// How the clock sleeps (reported by `rt-check`).
    pub fn sleep_kind() -> &'static str {
        if cfg!(target_os = "linux") {
            "clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)"
        } else {
            "thread::sleep(deadline - now)"
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    #[cfg(target_os = "linux")]
    fn now_ns(&self) -> u64 {
        monotonic_ns().saturating_sub(self.origin_ns)
    }

    #[cfg(not(target_os = "linux"))]
    fn now_ns(&self) -> u64 {
        u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    #[cfg(target_os = "linux")]
    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        let at = self.origin_ns.saturating_add(deadline_ns);
        let request = rustix::time::Timespec {
            tv_sec: i64::try_from(at / 1_000_000_000).unwrap_or(i64::MAX),
            tv_nsec: i64::try_from(at % 1_000_000_000).unwrap_or(0),
        };
        // EINTR (a signal): sleep again to the same absolute deadline.
        while let Err(rustix::io::Errno::INTR) =
            rustix::thread::clock_nanosleep_absolute(rustix::time::ClockId::Monotonic, &request)
        {
        }
    }

    #[cfg(not(target_os = "linux"))]
    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        let now = self.now_ns();
        if deadline_ns > now {
            std::thread::sleep(Duration::from_nanos(deadline_ns - now));
        }
    }
}

/// What the end of a wake found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WakeEnd {
    /// The work did not fit: the next deadline had already passed.
    pub overrun: bool,
    /// Whole periods skipped to catch up (rather than bursting through them).
    pub skipped: u64,
}

/// Absolute deadlines `next += period`: lateness never accumulates, and a loop that falls
/// behind skips the deadlines it missed and says how many.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pacer {
    period_ns: u64,
    next_ns: u64,
}

impl Pacer {
    /// A pacer whose first deadline is one `period` after `now_ns`.
    pub fn new(period: Duration, now_ns: u64) -> Self {
        let period_ns = period_ns(period);
        Self {
            period_ns,
            next_ns: now_ns.saturating_add(period_ns),
        }
    }

    /// The period, from the deadline after the next one on.
    pub fn set_period(&mut self, period: Duration) {
        self.period_ns = period_ns(period);
    }

    /// The period in force.
    pub fn period(&self) -> Duration {
        Duration::from_nanos(self.period_ns)
    }

    /// The next deadline, ns on the clock.
    pub fn next_deadline_ns(&self) -> u64 {
        self.next_ns
    }

    /// Sleeps until the next deadline; returns how late the wake-up was, ns.
    pub fn wait(&mut self, clock: &mut impl Clock) -> u64 {
        clock.sleep_until_ns(self.next_ns);
        clock.now_ns().saturating_sub(self.next_ns)
    }

    /// Ends a wake at `now_ns`: moves to the next deadline and, if that has already passed,
    /// counts an overrun and skips the whole periods missed.
    pub fn end_wake(&mut self, now_ns: u64) -> WakeEnd {
        self.next_ns = self.next_ns.saturating_add(self.period_ns);
        if now_ns <= self.next_ns {
            return WakeEnd::default();
        }
        let skipped = (now_ns - self.next_ns) / self.period_ns;
        self.next_ns = self
            .next_ns
            .saturating_add(skipped.saturating_mul(self.period_ns));
        WakeEnd {
            overrun: true,
            skipped,
        }
    }
}

fn period_ns(period: Duration) -> u64 {
    u64::try_from(period.as_nanos()).unwrap_or(u64::MAX).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clock that jumps to the deadline when asked to sleep, plus any extra delay the test
    /// injects (a late wake-up or a long tick).
    struct FakeClock {
        now: u64,
        wake_delay: u64,
    }

    impl Clock for FakeClock {
        fn now_ns(&self) -> u64 {
            self.now
        }
        fn sleep_until_ns(&mut self, deadline_ns: u64) {
            self.now = self.now.max(deadline_ns) + self.wake_delay;
        }
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn on_time_wakes_are_one_period_apart_and_never_late() {
        let mut clock = FakeClock {
            now: 5,
            wake_delay: 0,
        };
        let mut p = Pacer::new(Duration::from_millis(1), clock.now);
        for k in 1..=100u64 {
            assert_eq!(p.wait(&mut clock), 0);
            assert_eq!(clock.now, 5 + k * MS);
            clock.now += 200_000; // a 0.2 ms tick
            assert_eq!(p.end_wake(clock.now), WakeEnd::default());
        }
    }

    #[test]
    fn late_wake_ups_do_not_accumulate() {
        let mut clock = FakeClock {
            now: 0,
            wake_delay: 70_000,
        };
        let mut p = Pacer::new(Duration::from_millis(1), 0);
        for k in 1..=50u64 {
            assert_eq!(p.wait(&mut clock), 70_000, "wake {k}");
            assert_eq!(p.end_wake(clock.now), WakeEnd::default());
            // The deadlines stay on the 1 ms grid whatever the lateness.
            assert_eq!(p.next_deadline_ns(), (k + 1) * MS);
        }
    }

    #[test]
    fn a_long_tick_counts_an_overrun_and_skips_whole_periods() {
        let mut clock = FakeClock {
            now: 0,
            wake_delay: 0,
        };
        let mut p = Pacer::new(Duration::from_millis(1), 0);
        p.wait(&mut clock); // t = 1 ms
        clock.now += 3 * MS + MS / 2; // the tick took 3.5 ms: deadlines at 2, 3, 4 ms missed
        let end = p.end_wake(clock.now);
        assert_eq!(
            end,
            WakeEnd {
                overrun: true,
                skipped: 2
            }
        );
        // The next deadline is the last missed one, 4 ms: one wake at once (0.5 ms late),
        // not a burst of three catch-up wakes.
        assert_eq!(p.next_deadline_ns(), 4 * MS);
        assert_eq!(p.wait(&mut clock), MS / 2);
        // A tick that ends just past its deadline is an overrun with nothing to skip.
        clock.now = 5 * MS + 10;
        assert_eq!(
            p.end_wake(clock.now),
            WakeEnd {
                overrun: true,
                skipped: 0
            }
        );
    }

    #[test]
    fn a_new_period_applies_from_the_following_deadline() {
        let mut clock = FakeClock {
            now: 0,
            wake_delay: 0,
        };
        let mut p = Pacer::new(Duration::from_millis(1), 0);
        p.wait(&mut clock);
        p.set_period(Duration::from_millis(10));
        p.end_wake(clock.now);
        assert_eq!(p.next_deadline_ns(), 11 * MS);
    }
}
