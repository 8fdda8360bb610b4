//! Online contact-normal estimation, (2.46)-(2.47), with the hold-off of Section 3.2.

use crate::math::{atan2, sgn};
use crate::types::Vec2;
use core::f64::consts::PI;

/// One step of the estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NormalEstimatorOutput {
    /// The estimate θ_n after this step, rad.
    pub theta_n_rad: f64,
    /// The tangent force `t·F_m` the update used, N.
    pub force_tangent_n: f64,
    /// Whether the update (2.46) ran at this step.
    pub updating: bool,
}

/// Gains of the normal estimator, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalGains {
    /// Learning parameter K_θ, rad per newton per control period (thesis: 0.005).
    pub k_theta: f64,
    /// Tangent bias force f_bias, N (thesis: 0).
    pub f_bias_n: f64,
    /// Tangent speed in the commanded direction that ends the hold-off, m/s.
    pub holdoff_speed_m_s: f64,
    /// Whether the hold-off applies at every tick (no update while the tool is slower than the
    /// hold-off speed in the commanded direction) or only once, after [`NormalEstimator::initialise`].
    pub holdoff_every_tick: bool,
    /// With the hold-off at every tick, the speed in the commanded direction under which an
    /// open gate closes (hysteresis below `holdoff_speed_m_s`), m/s.
    pub holdoff_close_speed_m_s: f64,
}

/// Iterative contact-normal estimator (2.46), with the sign erratum corrected:
/// `θ(k+1) = sat(θ(k) + K_θ (t·F_m - sgn(v_c) f_bias), π)`.
///
/// The thesis multiplies the whole update by sgn(v_c). With `t·F_m = |F| sin(φ_F - θ)` that
/// drives θ away from the force direction φ_F when v_c < 0 (to φ_F + π): a misestimated normal
/// gives the same tangent force whichever way the tool travels, so the sign belongs on the
/// f_bias term only (friction follows the direction of travel). For v_c > 0, the only case the
/// thesis ran, both read the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalEstimator {
    /// The gains in force (they may change at any tick).
    pub gains: NormalGains,
    theta: f64,
    armed: bool,
}

impl NormalEstimator {
    /// An estimator with the given gains and θ_n = 0, in hold-off.
    pub fn new(gains: &NormalGains) -> Self {
        Self {
            gains: *gains,
            theta: 0.0,
            armed: false,
        }
    }

    /// Initial value at first contact (2.47): `θ_n = atan2(f_y, f_x)`; starts the hold-off.
    pub fn initialise(&mut self, force_n: &Vec2) {
        self.theta = atan2(force_n.y, force_n.x);
        self.armed = false;
    }

    /// The current estimate, rad.
    pub fn theta_n_rad(&self) -> f64 {
        self.theta
    }

    /// The unit inward normal of the current estimate, (cos θ_n, sin θ_n).
    pub fn normal(&self) -> Vec2 {
        let (s, c) = libm::sincos(self.theta);
        Vec2::new(c, s)
    }

    /// Turns the estimate by `d_theta_rad` (kept in [-π, π]), as the contact-loss reaction
    /// does while the tool is off the workpiece.
    pub fn turn(&mut self, d_theta_rad: f64) {
        self.theta = (self.theta + d_theta_rad).clamp(-PI, PI);
    }

    /// Whether the hold-off has ended (the gate is open).
    pub fn is_armed(&self) -> bool {
        self.armed
    }

    /// One step. `xd_m_s` is the measured tip velocity ẋ; `in_contact` gates the update, so
    /// θ_n holds while the tool is off the workpiece (Section 3.3.3).
    pub fn step(
        &mut self,
        force_n: &Vec2,
        v_c_m_s: f64,
        xd_m_s: &Vec2,
        in_contact: bool,
    ) -> NormalEstimatorOutput {
        let (st, ct) = libm::sincos(self.theta);
        let t = Vec2::new(-st, ct);
        let tangent_speed_m_s = t.dot(xd_m_s);
        let f_t = t.dot(force_n);
        // Hold-off: blind until the tool moves in the commanded direction (Section 3.2).
        let speed = sgn(v_c_m_s) * tangent_speed_m_s;
        let moving = speed > self.gains.holdoff_speed_m_s;
        if self.gains.holdoff_every_tick {
            // Per tick, with hysteresis: open above the hold-off speed, closed again below the
            // close speed.
            let close = self
                .gains
                .holdoff_close_speed_m_s
                .min(self.gains.holdoff_speed_m_s);
            self.armed = if self.armed { speed > close } else { moving };
        } else if moving {
            self.armed = true;
        }
        let updating = self.armed && in_contact;
        if updating {
            let next = self.theta + self.gains.k_theta * (f_t - sgn(v_c_m_s) * self.gains.f_bias_n);
            self.theta = next.clamp(-PI, PI);
        }
        NormalEstimatorOutput {
            theta_n_rad: self.theta,
            force_tangent_n: f_t,
            updating,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{cos, sin};

    fn gains(holdoff_speed_m_s: f64) -> NormalGains {
        NormalGains {
            k_theta: 0.005,
            f_bias_n: 0.0,
            holdoff_speed_m_s,
            holdoff_every_tick: false,
            holdoff_close_speed_m_s: holdoff_speed_m_s,
        }
    }

    /// A tool pressed on a straight frictionless edge at an unknown angle: the measured force is
    /// along the true normal, so the update drives θ_n to it from a wrong initial value.
    #[test]
    fn converges_on_a_straight_edge_at_an_unknown_angle() {
        for &true_deg in &[20.0f64, 60.0, 95.0, 150.0, -40.0] {
            let th = true_deg.to_radians();
            let mut est = NormalEstimator::new(&gains(1e-4));
            let noisy_first = Vec2::new(cos(th + 0.3), sin(th + 0.3)) * 3.0;
            est.initialise(&noisy_first);
            let mut out = NormalEstimatorOutput::default();
            for _ in 0..2000 {
                let f = Vec2::new(cos(th), sin(th)) * 10.0;
                out = est.step(&f, 0.003, &(Vec2::new(-sin(th), cos(th)) * 0.003), true);
            }
            assert!(
                (out.theta_n_rad - th).abs() < 1e-9,
                "{true_deg}: {}",
                out.theta_n_rad
            );
        }
    }

    /// The erratum of (2.46): travelling backwards (v_c < 0) the estimate still converges to
    /// the true normal, from either side; with the whole update multiplied by sgn(v_c) it would
    /// run away from it.
    #[test]
    fn converges_when_travelling_backwards() {
        let th = 60f64.to_radians();
        for start in [-0.3, 0.3] {
            let mut est = NormalEstimator::new(&gains(1e-4));
            est.initialise(&(Vec2::new(cos(th + start), sin(th + start)) * 3.0));
            let f = Vec2::new(cos(th), sin(th)) * 10.0;
            let backwards = Vec2::new(sin(th), -cos(th)) * 0.003; // along -t
            let mut out = NormalEstimatorOutput::default();
            for _ in 0..2000 {
                out = est.step(&f, -0.003, &backwards, true);
            }
            assert!(out.updating);
            assert!((out.theta_n_rad - th).abs() < 1e-9, "{}", out.theta_n_rad);
        }
    }

    /// f_bias offsets friction, which follows the direction of travel: the estimate settles
    /// where the tangent force equals +f_bias forwards and -f_bias backwards.
    #[test]
    fn the_bias_follows_the_direction_of_travel() {
        let th = 60f64.to_radians();
        let f = Vec2::new(cos(th), sin(th)) * 10.0;
        for v_c in [0.003, -0.003] {
            let mut est = NormalEstimator::new(&NormalGains {
                k_theta: 0.005,
                f_bias_n: 0.5,
                holdoff_speed_m_s: 0.0,
                holdoff_every_tick: false,
                holdoff_close_speed_m_s: 0.0,
            });
            est.initialise(&f);
            let mut out = NormalEstimatorOutput::default();
            for _ in 0..4000 {
                let t = Vec2::new(-sin(est.theta_n_rad()), cos(est.theta_n_rad()));
                out = est.step(&f, v_c, &(t * v_c), true);
            }
            let expected = 0.5 * v_c.signum();
            assert!(
                (out.force_tangent_n - expected).abs() < 1e-6,
                "v_c {v_c}: t·F {}",
                out.force_tangent_n
            );
        }
    }

    /// With the hold-off at every tick, the estimate stops while the tool stalls and goes on
    /// when it moves again; with the hold-off once, it goes on through the stall.
    #[test]
    fn the_every_tick_hold_off_freezes_the_estimate_in_a_stall() {
        for every_tick in [false, true] {
            let mut est = NormalEstimator::new(&NormalGains {
                holdoff_every_tick: every_tick,
                ..gains(0.5e-3)
            });
            est.initialise(&Vec2::new(0.0, 1.0));
            let f = Vec2::new(-1.0, 1.0); // a tangent force component: the estimate would move
            let forward = Vec2::new(-0.003, 0.0); // t = (-1, 0) at θ = 90°
            assert!(est.step(&f, 0.003, &forward, true).updating);
            let stalled = est.step(&f, 0.003, &Vec2::zeros(), true);
            assert_eq!(stalled.updating, !every_tick, "every tick: {every_tick}");
        }
    }

    /// With hysteresis the gate opens above the hold-off speed and closes only under the
    /// close speed: a speed between the two keeps it as it was.
    #[test]
    fn the_gate_has_hysteresis() {
        let mut est = NormalEstimator::new(&NormalGains {
            holdoff_every_tick: true,
            holdoff_close_speed_m_s: 0.25e-3,
            ..gains(0.5e-3)
        });
        est.initialise(&Vec2::new(0.0, 1.0));
        let f = Vec2::new(-1.0, 1.0);
        let at = |v: f64| Vec2::new(-v, 0.0); // t = (-1, 0) at θ = 90°
        assert!(
            !est.step(&f, 0.003, &at(0.4e-3), true).updating,
            "not yet open"
        );
        assert!(est.step(&f, 0.003, &at(0.6e-3), true).updating, "opens");
        assert!(
            est.step(&f, 0.003, &at(0.4e-3), true).updating,
            "stays open"
        );
        assert!(!est.step(&f, 0.003, &at(0.2e-3), true).updating, "closes");
        assert!(
            !est.step(&f, 0.003, &at(0.4e-3), true).updating,
            "stays closed"
        );
    }

    #[test]
    fn holds_off_until_moving_in_the_commanded_direction() {
        let mut est = NormalEstimator::new(&gains(0.5e-3));
        est.initialise(&Vec2::new(0.0, 1.0));
        let f = Vec2::new(1.0, 1.0);
        let o = est.step(&f, 0.003, &Vec2::new(0.002, 0.0), true); // sliding backwards (t = -x)
        assert!(!o.updating);
        let o = est.step(&f, 0.003, &Vec2::new(-0.001, 0.0), true);
        assert!(o.updating);
    }
}
