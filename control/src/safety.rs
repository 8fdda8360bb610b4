//! The safety checks of every tick, as a pure function of what was measured.

use crate::phase::{Phase, StopReason};

/// Limits the safety checks hold the arm to, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyLimits {
    /// Tip speed that stops the robot while tracking, m/s (Section 3.3.4).
    pub velocity_m_s: f64,
    /// Tip speed that stops the robot in free motion, m/s.
    pub motion_velocity_m_s: f64,
    /// Smallest allowed tip distance from the base, m.
    pub radius_min_m: f64,
    /// Largest allowed tip distance from the base, m.
    pub radius_max_m: f64,
    /// Share of the normal force reading two ticks before under which a reading counts as
    /// vanished ([`VanishWatch`]); 0: the watch is off.
    pub vanish_ratio: f64,
    /// How long the reading must stay vanished before the run stops, s.
    pub vanish_s: f64,
}

/// Watches, while tracking, for the normal force vanishing at once: the way it goes when the
/// workpiece is taken from under the tool, which the force integral would then throw into the
/// space where the surface was, faster than the filtered velocity shows (the velocity limit
/// used to stop such a tool at 45 mm/s measured with the true speed past 130 mm/s).
///
/// A fall starts at a tick whose unfiltered normal force (bias removed) is under
/// `vanish_ratio` times the reading [`VANISH_FALL_TICKS`] ticks before, when that reading was
/// at least the floor (the contact threshold) and the force had been steady: that reading and
/// the [`VANISH_STEADY_TICKS`] before it each within [`VANISH_STEADY_SHARE`] of the filtered
/// force of their tick, and half a newton. It is a vanish when every reading stays under that
/// share of the force before the fall for `vanish_s`. A fall also starts where the force
/// breaks from its trend: a reading under `vanish_ratio` times the force the last
/// [`VANISH_TREND_TICKS`] readings' line gives for this tick, when they lie on it (each within
/// the same share of the newest, and half a newton), are each at least the floor, and the line
/// stays above the floor for [`VANISH_TREND_HORIZON_TICKS`] more ticks. That is the force
/// easing off as the normal estimate turns in an inside corner, far from the filtered force
/// that lags it (the thesis piece's end corner: 4.9 to 4.1 N in 4 ms along the held θ_n,
/// 6.7 to 5.7 N filtered), and a piece taken away there halves it in one tick. In the first
/// [`VANISH_JUMP_WINDOW_S`] of tracking a fall also starts, whatever the filtered force, at a
/// jump: a reading under `vanish_ratio` times the smaller of the two readings just before,
/// which is at least the floor, the fall at least [`VANISH_JUMP_LEAD`] times what the force
/// fell by the tick before (the force rising at first contact is far from the lagging filtered
/// force; a spike that goes back to where it was is no jump). A surface that turns away at an
/// outside corner lets the force go over tens of milliseconds, and a tool that slips out of an inside
/// corner or off a wedge's tip over about ten: the reading is by then far from the filtered
/// force, which lags, so the end of such a fall is not taken for a vanish. A stale or
/// rejected reading repeats the last one and cannot fall.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VanishWatch {
    /// The unfiltered and filtered normal forces of the last ticks, newest first, N.
    recent_n: [(f64, f64); VANISH_HISTORY],
    /// Ticks seen since the watch started (up to [`VANISH_HISTORY`]).
    seen: usize,
    /// The reading before the fall under way, N (0: no fall).
    from_n: f64,
    /// How long the fall has lasted, s.
    down_s: f64,
    /// How long the watch has been armed (tracking, not searching), s.
    armed_s: f64,
}

/// Ticks within which the force must fall by the vanish ratio ([`VanishWatch`]): 2 ms, so
/// that a part released from its clamp (the 0.05 mm the contact is pressed in at 10 N, gone
/// in about 3 ms at the acceleration of gravity) is a vanish too.
pub const VANISH_FALL_TICKS: usize = 2;

/// How far, as a share of the filtered force (plus half a newton, twice the shipped sensor's
/// noise), the readings before a fall may be from it for the fall to count: a force that was
/// steady, not one already falling (a tool sliding off a wedge's tip at 1.5 N a tick) nor a
/// one-tick spike.
pub const VANISH_STEADY_SHARE: f64 = 0.2;

/// Readings before the one a fall starts from that must have been steady too.
pub const VANISH_STEADY_TICKS: usize = 3;

const VANISH_HISTORY: usize = VANISH_FALL_TICKS + VANISH_STEADY_TICKS;

/// Readings the trend rule of [`VanishWatch`] fits its line to: the last four (3 ms).
pub const VANISH_TREND_TICKS: usize = 4;

/// Ticks a falling trend must keep the force above the floor for its break to count
/// ([`VanishWatch`]): a force already on its way to nothing within 3 ms (a tool slipping off a
/// corner, 0.8 N a tick from 2.5 N) is not taken for a vanish when it gets there.
pub const VANISH_TREND_HORIZON_TICKS: f64 = 3.0;

const _: () = assert!(VANISH_TREND_TICKS <= VANISH_HISTORY);

/// How long after tracking starts (first contact, or contact found again) a jump starts a
/// vanish ([`VanishWatch`]), s: 50 ms, while the contact's first transient (the impact's
/// peak, the force integral taking over) keeps the readings far from the lagging filtered
/// force. Later a jump is not taken for a vanish: where a surface turns away (an outside
/// corner, a wedge's tip) the contact often ends with a jump of its own from 2-5 N, and the
/// steady rule alone judges.
pub const VANISH_JUMP_WINDOW_S: f64 = 0.05;

/// How many times larger than the change of the tick before a fall within one tick must be to
/// start a vanish whatever the filtered force says ([`VanishWatch`]): a jump, not the end of a
/// slide (a tool sliding off a wedge's tip falls by the same amount tick after tick).
pub const VANISH_JUMP_LEAD: f64 = 3.0;

impl VanishWatch {
    /// One tick: the unfiltered and filtered normal forces (N, positive pressing), the
    /// smallest force a fall may start from (N), the tick's length (s), and whether a vanish
    /// may stop the run now (`armed`: while tracking; the readings of the approach before it
    /// are taken as history only, so that a workpiece gone at the first tick of tracking is
    /// seen). Returns the stop when the force has vanished.
    pub fn step(
        &mut self,
        raw_n: f64,
        filtered_n: f64,
        floor_n: f64,
        dt_secs: f64,
        armed: bool,
        limits: &SafetyLimits,
    ) -> Option<StopReason> {
        let before = self.recent_n[VANISH_FALL_TICKS - 1].0;
        let steady = self.seen >= VANISH_HISTORY
            && before >= floor_n
            && self.recent_n[VANISH_FALL_TICKS - 1..]
                .iter()
                .all(|&(r, f)| (r - f).abs() <= VANISH_STEADY_SHARE * f + 0.5);
        let trend_n = self.trend_n(floor_n);
        // A jump: more than half the force gone in one tick, from at least the floor, many
        // times faster than it was falling the tick before (the filtered force may lag far
        // behind a force that was rising at first contact or easing off at a corner). After a
        // rise, below half the force before the rise too: a one-tick spike that goes back to
        // where it was is no jump.
        let (last, second_last) = (self.recent_n[0].0, self.recent_n[1].0);
        let jump_from = last.min(second_last);
        let jump = self.seen >= 2
            && jump_from >= floor_n
            && self.armed_s + 0.5 * dt_secs < VANISH_JUMP_WINDOW_S
            && VANISH_JUMP_LEAD * (second_last - last) <= last - raw_n;
        self.recent_n.rotate_right(1);
        self.recent_n[0] = (raw_n, filtered_n);
        self.seen = (self.seen + 1).min(VANISH_HISTORY);
        let ratio = limits.vanish_ratio;
        if ratio <= 0.0 || !armed {
            self.from_n = 0.0;
            self.down_s = 0.0;
            self.armed_s = 0.0;
            return None;
        }
        self.armed_s += dt_secs;
        if self.from_n > 0.0 && raw_n < ratio * self.from_n {
            self.down_s += dt_secs;
        } else if steady && raw_n < ratio * before {
            self.from_n = before;
            self.down_s = dt_secs;
        } else if let Some(trend_n) = trend_n.filter(|&p| raw_n < ratio * p) {
            self.from_n = trend_n;
            self.down_s = dt_secs;
        } else if jump && raw_n < ratio * jump_from {
            self.from_n = jump_from;
            self.down_s = dt_secs;
        } else {
            self.from_n = 0.0;
            self.down_s = 0.0;
        }
        // Half a tick of slack, so that a time of whole ticks counts them exactly.
        (self.from_n > 0.0 && self.down_s + 0.5 * dt_secs >= limits.vanish_s).then_some(
            StopReason::ForceVanished {
                from_n: self.from_n,
                to_n: raw_n,
                ms: self.down_s * 1e3,
            },
        )
    }

    /// The force this tick on the trend of the last [`VANISH_TREND_TICKS`] readings (N), where
    /// they make one: every one of them at least the floor and within
    /// [`VANISH_STEADY_SHARE`] of the newest (and half a newton) of the line through the newest
    /// and the oldest, that line rising (then the newest reading stands for it), flat, or
    /// falling slowly enough to stay above the floor for [`VANISH_TREND_HORIZON_TICKS`] more
    /// ticks. `None` where they do not: too few readings, one under the floor (a contact rising
    /// through it again), scattered, or a fall that takes the force under the floor by itself
    /// (a tool slipping off a corner).
    fn trend_n(&self, floor_n: f64) -> Option<f64> {
        if self.seen < VANISH_TREND_TICKS {
            return None;
        }
        let newest = self.recent_n[0].0;
        let oldest = self.recent_n[VANISH_TREND_TICKS - 1].0;
        let per_tick = (newest - oldest) / (VANISH_TREND_TICKS - 1) as f64;
        let tolerance = VANISH_STEADY_SHARE * newest.abs() + 0.5;
        let on_line = self.recent_n[..VANISH_TREND_TICKS]
            .iter()
            .enumerate()
            .all(|(j, &(r, _))| {
                r >= floor_n && (r - (newest - per_tick * j as f64)).abs() <= tolerance
            });
        let falling = per_tick.min(0.0);
        (on_line && newest + VANISH_TREND_HORIZON_TICKS * falling >= floor_n)
            .then_some(newest + falling)
    }
}

/// The first safety violation of a tick, if any, in the order they are checked: non-finite
/// readings (in any phase but idle), then, while a motion law drives the arm, a non-finite tip
/// speed, the velocity limit of the phase, and the workspace annulus.
pub fn check(
    phase: Phase,
    readings_finite: bool,
    tip_speed_m_s: f64,
    tip_radius_m: f64,
    limits: &SafetyLimits,
) -> Option<StopReason> {
    if !readings_finite && phase != Phase::Idle {
        return Some(StopReason::NonFinite {
            what: "sensor readings",
        });
    }
    if !phase.is_moving() {
        return None;
    }
    let limit = if phase == Phase::Tracking {
        limits.velocity_m_s
    } else {
        limits.motion_velocity_m_s
    };
    if !tip_speed_m_s.is_finite() {
        Some(StopReason::NonFinite {
            what: "tip velocity",
        })
    } else if tip_speed_m_s > limit {
        Some(StopReason::VelocityLimit {
            speed_mm_s: tip_speed_m_s * 1e3,
            limit_mm_s: limit * 1e3,
        })
    } else if tip_radius_m < limits.radius_min_m || tip_radius_m > limits.radius_max_m {
        Some(StopReason::Workspace {
            radius_mm: tip_radius_m * 1e3,
        })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: SafetyLimits = SafetyLimits {
        velocity_m_s: 0.045,
        motion_velocity_m_s: 0.6,
        radius_min_m: 0.08,
        radius_max_m: 0.75,
        vanish_ratio: 0.5,
        vanish_s: 0.003,
    };

    #[test]
    fn each_phase_is_held_to_its_own_velocity_limit() {
        // 50 mm/s: over the tracking limit, under the free-motion one.
        assert!(matches!(
            check(Phase::Tracking, true, 0.05, 0.5, &LIMITS),
            Some(StopReason::VelocityLimit { limit_mm_s, .. }) if (limit_mm_s - 45.0).abs() < 1e-9
        ));
        for phase in [Phase::MoveToStart, Phase::Settle, Phase::Approach] {
            assert_eq!(check(phase, true, 0.05, 0.5, &LIMITS), None, "{phase:?}");
            assert!(check(phase, true, 0.7, 0.5, &LIMITS).is_some(), "{phase:?}");
        }
        // Idle, bias capture and stopped: the drives carry no motion law, nothing to check.
        for phase in [Phase::Idle, Phase::BiasCapture, Phase::Stopped] {
            assert_eq!(check(phase, true, 10.0, 5.0, &LIMITS), None, "{phase:?}");
        }
    }

    #[test]
    fn non_finite_readings_stop_every_phase_but_idle() {
        assert_eq!(check(Phase::Idle, false, 0.0, 0.5, &LIMITS), None);
        for phase in [Phase::BiasCapture, Phase::Tracking, Phase::Stopped] {
            assert_eq!(
                check(phase, false, 0.0, 0.5, &LIMITS),
                Some(StopReason::NonFinite {
                    what: "sensor readings"
                })
            );
        }
        assert_eq!(
            check(Phase::Approach, true, f64::NAN, 0.5, &LIMITS),
            Some(StopReason::NonFinite {
                what: "tip velocity"
            })
        );
    }

    #[test]
    fn the_workspace_annulus_is_checked_after_the_speed() {
        for (radius_m, mm) in [(0.76, 760.0), (0.05, 50.0)] {
            assert!(matches!(
                check(Phase::Tracking, true, 0.003, radius_m, &LIMITS),
                Some(StopReason::Workspace { radius_mm }) if (radius_mm - mm).abs() < 1e-9
            ));
        }
        assert!(matches!(
            check(Phase::Tracking, true, 0.1, 0.05, &LIMITS),
            Some(StopReason::VelocityLimit { .. })
        ));
        assert_eq!(check(Phase::Tracking, true, 0.003, 0.5, &LIMITS), None);
    }

    /// Feeds `readings` (unfiltered, with the filtered force following them as a 20 Hz
    /// filter would, roughly) and returns the tick of the stop, if any.
    fn vanish_at(readings: &[f64]) -> Option<usize> {
        let mut w = VanishWatch::default();
        let mut filtered = readings[0];
        for (k, &r) in readings.iter().enumerate() {
            filtered += 0.12 * (r - filtered);
            if w.step(r, filtered, 2.0, 1e-3, true, &LIMITS).is_some() {
                return Some(k);
            }
        }
        None
    }

    /// A force easing off along a line (0.2 N a tick from 7 N, the filtered force lagging 1.6 N
    /// behind) that then vanishes stops on the trend rule; the same line ending in a fall the
    /// line itself takes under the floor, or a contact rising through the floor and dipping,
    /// does not stop.
    #[test]
    fn a_force_easing_off_that_vanishes_breaks_its_trend() {
        // 60 ms of steady force first: past the jump rule's window.
        let after_steady = |tail: &[f64]| {
            let mut r = vec![tail[0]; 60];
            r.extend_from_slice(tail);
            vanish_at(&r).map(|k| k - 60)
        };
        // Easing off 0.25 N a tick from 7 N to 3 N: the filtered force lags about 1.9 N behind,
        // more than 20% and half a newton of it, so the steady rule does not judge; the trend
        // does, and a reading of 0.4 N stops the run 3 ms on.
        let mut easing: Vec<f64> = (0..=16).map(|k| 7.0 - 0.25 * f64::from(k)).collect();
        easing.extend([0.4; 10]);
        assert_eq!(after_steady(&easing), Some(19));
        // The same ease ending in a slide the line takes under the floor by itself (0.8 N a
        // tick from 3 N to 0.1 N): no vanish.
        let mut slide: Vec<f64> = (0..=16).map(|k| 7.0 - 0.25 * f64::from(k)).collect();
        slide.extend([2.4, 1.6, 0.8, 0.1, 0.1, 0.1, 0.1]);
        assert_eq!(after_steady(&slide), None);
        // Re-contact: 0 to 2.4 N over 6 ms, then back to 0.5 N: under the floor at first.
        let recontact = [0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 0.5, 0.5, 0.5, 0.5];
        assert_eq!(after_steady(&recontact), None);
    }

    #[test]
    fn a_steady_force_that_vanishes_stops_in_three_ticks() {
        let mut r = vec![10.0; 20];
        r.extend([0.3; 10]);
        assert_eq!(vanish_at(&r), Some(22));
        // The tool's own inertia still read (3 N of 10) is a vanish too.
        let mut r = vec![10.0; 20];
        r.extend([3.0; 10]);
        assert_eq!(vanish_at(&r), Some(22));
    }

    /// A force still rising at first contact is far from the filtered force; it vanishes all
    /// the same.
    #[test]
    fn a_force_rising_at_first_contact_that_vanishes_stops_in_three_ticks() {
        // Free motion, first contact (4 N, then 11.5 N with the impact), gone.
        let mut r = vec![0.0; 20];
        r.extend([3.6, 4.0, 11.5]);
        r.extend([0.4; 10]);
        assert_eq!(vanish_at(&r), Some(25));
        // The same jump later in tracking (after the window) is left to the steady rule.
        let mut r = vec![0.0; 60];
        r.extend([3.6, 4.0, 11.5]);
        r.extend([0.4; 10]);
        assert_eq!(vanish_at(&r), None);
    }

    #[test]
    fn a_force_that_goes_over_milliseconds_or_a_spike_is_not_a_vanish() {
        // 1.5 N a tick from 10 N to nothing: a tool sliding off a wedge's tip.
        let mut r = vec![10.0; 20];
        r.extend((1..=7).map(|k| (10.0 - 1.5 * f64::from(k)).max(0.0)));
        r.extend([0.0; 10]);
        assert_eq!(vanish_at(&r), None);
        // One tick at twice (or four times) the force, then back: no vanish.
        for spike in [20.0, 40.0] {
            let mut r = vec![10.0; 20];
            r.push(spike);
            r.extend([10.0; 10]);
            assert_eq!(vanish_at(&r), None);
        }
        // 0.6 N a tick from 5 N to nothing: the end of a contact that eases off.
        let mut r = vec![5.0; 20];
        r.extend((1..=9).map(|k| (5.0 - 0.6 * f64::from(k)).max(0.0)));
        r.extend([0.0; 10]);
        assert_eq!(vanish_at(&r), None);
        // A force that vanishes for two ticks only.
        let mut r = vec![10.0; 20];
        r.extend([0.3, 0.3]);
        r.extend([10.0; 10]);
        assert_eq!(vanish_at(&r), None);
        // Off.
        let off = SafetyLimits {
            vanish_ratio: 0.0,
            ..LIMITS
        };
        let mut w = VanishWatch::default();
        let hits = (0..40)
            .filter(|&k| {
                let r = if k < 20 { 10.0 } else { 0.0 };
                w.step(r, 10.0, 2.0, 1e-3, true, &off).is_some()
            })
            .count();
        assert_eq!(hits, 0);
    }
}
