//! The sensor and loop monitor: what a controller board checks of its interfaces every tick,
//! before any control law sees a reading.
//!
//! It works on what the controller receives and nothing else ([`SensorReadings`]: the values,
//! the interfaces' sample counters and the drives' ready signals), so it is the same check
//! whether the readings come from the simulated rig or a real one. In the order checked:
//!
//! | what is seen | what it means | what the monitor does |
//! |---|---|---|
//! | a drive's ready signal false | the amplifier faulted or lost its motor | stop ([`StopReason::DriveFault`]), brake with the other drive |
//! | a non-finite force or joint reading | the sensor chain is broken | stop ([`StopReason::NonFinite`]) |
//! | sample counters advanced by more than one | the controller missed ticks (the drives held the last command) | ride through up to `loop_gap`: the velocity estimate and the force filter are advanced over the gap; longer: stop ([`StopReason::LoopStall`]) |
//! | an encoder counter standing still | the channel stopped updating | ride through on the held reading up to `encoder_stale`, then stop with drives off ([`StopReason::SensorStale`]) |
//! | a joint angle change no motion can make | counts lost or gained | stop ([`StopReason::EncoderJump`]); the velocity estimate restarts at the new reading so that braking is not kicked |
//! | the force counter standing still | the wrist sensor stopped updating | ride through on the held reading up to `force_stale`, then stop ([`StopReason::SensorStale`]) |
//! | a force reading at the sensor's range | saturated | ride through up to `saturation`, then stop ([`StopReason::ForceSaturated`]) |
//! | a force reading far from the last accepted one | a spike | rejected (the last accepted reading is used); `spike_ticks` in a row: stop ([`StopReason::ForceImplausible`]) |

use crate::phase::{Sensor, StopReason};
use crate::types::SensorReadings;

/// The monitor's limits, SI units (from `MonitorParams`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonitorLimits {
    /// Range of the force sensor in x and y, N.
    pub force_range_n: f64,
    /// Time at the range before a stop, s.
    pub saturation_s: f64,
    /// Change from the last accepted force reading beyond which a reading is a spike, N.
    pub force_jump_n: f64,
    /// Spikes in a row before a stop.
    pub spike_ticks: u32,
    /// Time without a new force reading before a stop, s.
    pub force_stale_s: f64,
    /// Time without a new encoder count before a stop, s.
    pub encoder_stale_s: f64,
    /// Largest plausible joint angle change per tick, rad.
    pub encoder_jump_rad: f64,
    /// Longest gap of missed ticks ridden through, s.
    pub loop_gap_s: f64,
}

/// Counts of what the monitor rode through since it was created.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MonitorCounts {
    /// Force readings rejected as spikes.
    pub spikes_rejected: u64,
    /// Control ticks missed (sample counters that advanced by more than one).
    pub missed_ticks: u64,
    /// Ticks on a held (not updated) force reading.
    pub stale_force_ticks: u64,
}

/// One tick's readings after the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checked {
    /// Joint angles to use, rad (the last good ones where a reading was not finite).
    pub q_rad: [f64; 2],
    /// Joint angles of the previous tick, rad.
    pub prev_q_rad: [f64; 2],
    /// Force reading to use, N (the last accepted one where this one was rejected).
    pub force_n: [f64; 2],
    /// Control ticks missed before this one.
    pub missed_ticks: u32,
    /// Whether this tick's force reading was rejected as a spike.
    pub force_rejected: bool,
    /// Whether an encoder jumped (the velocity estimate must restart at the new reading).
    pub encoder_jumped: bool,
    /// The fault found, if any (the first, in the order of the module's table).
    pub fault: Option<StopReason>,
}

/// The monitor's state: the last counters and accepted readings, and how long each condition
/// has lasted. Fixed size, no allocation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorMonitor {
    started: bool,
    force_sample: u32,
    encoder_sample: [u32; 2],
    force_stale: u32,
    encoder_stale: [u32; 2],
    saturated: u32,
    rejected: u32,
    q: [f64; 2],
    force: [f64; 2],
    counts: MonitorCounts,
}

/// Whole ticks in `secs` at period `dt_secs`, at least one.
fn ticks(secs: f64, dt_secs: f64) -> u32 {
    let t = libm::round(secs / dt_secs);
    if t >= 1.0 { t as u32 } else { 1 }
}

impl SensorMonitor {
    /// What was ridden through so far.
    pub fn counts(&self) -> MonitorCounts {
        self.counts
    }

    /// Checks one tick's readings against `limits` at control period `dt_secs`.
    pub fn check(&mut self, r: &SensorReadings, limits: &MonitorLimits, dt_secs: f64) -> Checked {
        let q_finite = r.q_rad.iter().all(|v| v.is_finite());
        let f_finite = r.force_n.iter().all(|v| v.is_finite());
        if !self.started {
            self.started = true;
            self.force_sample = r.force_sample;
            self.encoder_sample = r.encoder_sample;
            self.q = if q_finite { r.q_rad } else { [0.0; 2] };
            self.force = if f_finite { r.force_n } else { [0.0; 2] };
        }
        let mut fault = None;
        let mut note = |why: StopReason| {
            if fault.is_none() {
                fault = Some(why);
            }
        };
        for (i, ready) in r.drive_ready.iter().enumerate() {
            if !ready {
                note(StopReason::DriveFault { joint: i as u8 + 1 });
            }
        }
        if !f_finite {
            note(StopReason::NonFinite {
                what: "force readings",
            });
        }
        if !q_finite {
            note(StopReason::NonFinite {
                what: "joint angles",
            });
        }

        // Encoders: counters, gaps, staleness, jumps.
        let prev_q = self.q;
        let mut q = if q_finite { r.q_rad } else { self.q };
        let mut gap = 0u32;
        let mut jumped = false;
        #[allow(clippy::needless_range_loop)] // i indexes five arrays and names the joint
        for i in 0..2 {
            let advanced = r.encoder_sample[i].wrapping_sub(self.encoder_sample[i]);
            self.encoder_sample[i] = r.encoder_sample[i];
            if advanced == 0 {
                self.encoder_stale[i] += 1;
                q[i] = self.q[i];
                continue;
            }
            self.encoder_stale[i] = 0;
            gap = gap.max(advanced - 1);
            let step = libm::fabs(q[i] - self.q[i]);
            if q_finite && step > limits.encoder_jump_rad * f64::from(advanced) {
                jumped = true;
                note(StopReason::EncoderJump {
                    joint: i as u8 + 1,
                    jump_deg: step.to_degrees(),
                });
            }
        }
        self.counts.missed_ticks += u64::from(gap);
        let max_gap = libm::round(limits.loop_gap_s / dt_secs);
        if f64::from(gap) > max_gap {
            note(StopReason::LoopStall {
                missed_ms: f64::from(gap) * dt_secs * 1e3,
            });
        }
        let encoder_limit = ticks(limits.encoder_stale_s, dt_secs);
        for (i, stale) in self.encoder_stale.iter().enumerate() {
            if *stale >= encoder_limit {
                note(StopReason::SensorStale {
                    sensor: Sensor::Encoder(if i == 0 { 1 } else { 2 }),
                    ms: f64::from(*stale) * dt_secs * 1e3,
                });
            }
        }
        self.q = q;

        // Force: staleness, saturation, spikes.
        let mut force = self.force;
        let mut rejected = false;
        let force_new = r.force_sample.wrapping_sub(self.force_sample) != 0;
        self.force_sample = r.force_sample;
        if !force_new {
            self.force_stale += 1;
            self.counts.stale_force_ticks += 1;
            if self.force_stale >= ticks(limits.force_stale_s, dt_secs) {
                note(StopReason::SensorStale {
                    sensor: Sensor::Force,
                    ms: f64::from(self.force_stale) * dt_secs * 1e3,
                });
            }
        } else if f_finite {
            self.force_stale = 0;
            let at_range = r
                .force_n
                .iter()
                .any(|f| libm::fabs(*f) >= limits.force_range_n);
            self.saturated = if at_range { self.saturated + 1 } else { 0 };
            if self.saturated >= ticks(limits.saturation_s, dt_secs) {
                note(StopReason::ForceSaturated {
                    range_n: limits.force_range_n,
                });
            }
            let jump = libm::fmax(
                libm::fabs(r.force_n[0] - self.force[0]),
                libm::fabs(r.force_n[1] - self.force[1]),
            );
            if jump > limits.force_jump_n {
                rejected = true;
                self.rejected += 1;
                self.counts.spikes_rejected += 1;
                if self.rejected >= limits.spike_ticks.max(1) {
                    note(StopReason::ForceImplausible { jump_n: jump });
                }
            } else {
                self.rejected = 0;
                force = r.force_n;
            }
        }
        self.force = force;
        Checked {
            q_rad: q,
            prev_q_rad: prev_q,
            force_n: force,
            missed_ticks: gap,
            force_rejected: rejected,
            encoder_jumped: jumped,
            fault,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: MonitorLimits = MonitorLimits {
        force_range_n: 130.0,
        saturation_s: 0.003,
        force_jump_n: 100.0,
        spike_ticks: 3,
        force_stale_s: 0.005,
        encoder_stale_s: 0.005,
        encoder_jump_rad: 0.0087,
        loop_gap_s: 0.010,
    };
    const DT: f64 = 1e-3;

    fn reading(k: u32, force: f64) -> SensorReadings {
        SensorReadings::new([0.5 + 1e-5 * f64::from(k), 2.0], [force, 0.0], k)
    }

    /// Feeds ticks 1..=n through `edit` and returns the tick numbers and faults found.
    fn run(n: u32, edit: impl Fn(u32, &mut SensorReadings)) -> Vec<(u32, StopReason)> {
        let mut m = SensorMonitor::default();
        let mut found = Vec::new();
        for k in 1..=n {
            let mut r = reading(k, 10.0 + 0.1 * f64::from(k % 3));
            edit(k, &mut r);
            if let Some(f) = m.check(&r, &LIMITS, DT).fault {
                found.push((k, f));
            }
        }
        found
    }

    #[test]
    fn healthy_readings_raise_nothing() {
        assert!(run(1000, |_, _| {}).is_empty());
    }

    #[test]
    fn one_spike_is_rejected_and_three_in_a_row_stop() {
        let mut m = SensorMonitor::default();
        m.check(&reading(1, 10.0), &LIMITS, DT);
        let c = m.check(&reading(2, 510.0), &LIMITS, DT);
        assert!(c.force_rejected && c.fault.is_none());
        assert_eq!(c.force_n, [10.0, 0.0], "the last accepted reading is used");
        let c = m.check(&reading(3, 11.0), &LIMITS, DT);
        assert!(!c.force_rejected && c.force_n == [11.0, 0.0]);
        assert_eq!(m.counts().spikes_rejected, 1);
        let found = run(10, |k, r| {
            if k >= 5 {
                r.force_n[1] = -120.0;
            }
        });
        assert!(matches!(found[0], (7, StopReason::ForceImplausible { .. })));
    }

    #[test]
    fn a_stale_force_sensor_is_ridden_through_then_stops() {
        let found = run(20, |k, r| {
            if k >= 5 {
                r.force_sample = 4;
            }
        });
        assert_eq!(
            found[0],
            (
                9,
                StopReason::SensorStale {
                    sensor: Sensor::Force,
                    ms: 5.0
                }
            )
        );
    }

    #[test]
    fn saturation_stops_after_its_time() {
        let found = run(20, |k, r| {
            if k >= 10 {
                r.force_n = [130.0, -130.0];
            }
        });
        assert!(matches!(found[0], (12, StopReason::ForceSaturated { .. })));
    }

    #[test]
    fn encoder_faults_are_named_by_joint() {
        let found = run(20, |k, r| {
            if k >= 10 {
                r.q_rad[1] += 0.05;
            }
        });
        assert!(matches!(
            found[0],
            (10, StopReason::EncoderJump { joint: 2, .. })
        ));
        let found = run(20, |k, r| {
            if k >= 10 {
                r.encoder_sample[0] = 9;
            }
        });
        assert!(matches!(
            found[0],
            (
                14,
                StopReason::SensorStale {
                    sensor: Sensor::Encoder(1),
                    ..
                }
            )
        ));
    }

    #[test]
    fn short_gaps_are_ridden_through_and_long_ones_stop() {
        let mut m = SensorMonitor::default();
        m.check(&reading(1, 10.0), &LIMITS, DT);
        let c = m.check(&reading(7, 10.0), &LIMITS, DT);
        assert_eq!((c.missed_ticks, c.fault), (5, None));
        let c = m.check(&reading(30, 10.0), &LIMITS, DT);
        assert_eq!(
            c.fault,
            Some(StopReason::LoopStall { missed_ms: 22.0 }),
            "{c:?}"
        );
    }

    #[test]
    fn drive_and_non_finite_faults_come_first() {
        let found = run(5, |k, r| {
            if k == 3 {
                r.drive_ready[1] = false;
                r.force_n[0] = f64::NAN;
            }
        });
        assert_eq!(found, vec![(3, StopReason::DriveFault { joint: 2 })]);
        let found = run(5, |k, r| {
            if k == 3 {
                r.force_n[0] = f64::NAN;
            }
        });
        assert_eq!(
            found,
            vec![(
                3,
                StopReason::NonFinite {
                    what: "force readings"
                }
            )]
        );
    }
}
