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
}
