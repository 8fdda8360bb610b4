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
}

/// Iterative contact-normal estimator (2.46):
/// `θ(k+1) = sat(θ(k) + sgn(v_c) K_θ (t·F_m - f_bias), π)`.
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

    /// Whether the hold-off has ended.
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
        if !self.armed && sgn(v_c_m_s) * tangent_speed_m_s > self.gains.holdoff_speed_m_s {
            self.armed = true;
        }
        let updating = self.armed && in_contact;
        if updating {
            let next = self.theta + sgn(v_c_m_s) * self.gains.k_theta * (f_t - self.gains.f_bias_n);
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
