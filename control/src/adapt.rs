//! The thesis's future work (Section 4.1), as switchable options: K_θ and f_bias scheduled
//! "according to online measurements", and the observer's gain lowered on chatter. Each is
//! off by default (the thesis's fixed gains), bounded and rate-limited.
//!
//! **Adaptive K_θ** ([`KThetaSchedule`]). Near the true normal φ, with `t·F_m = |F| sin(φ - θ)`,
//! (2.46) reads `e(k+1) = (1 - K_θ f_n) e(k)` for the error `e = θ - φ`: the estimate converges
//! by the loop gain `K_θ f_n` per tick, and over `v T / (K_θ f_n)` of travel. The thesis chose
//! K_θ = 0.005 at 10 N and 3 mm/s and says the choice "depends on the normal force and contour
//! tracking velocity". The schedule keeps both where they were at that point: K_θ scaled by
//! `f_ref / f̄_n` (the same loop gain at any force) and by `max(1, |v̄| / v_ref)` (no longer
//! a distance to converge at a higher speed; never slower when the tool slows at a corner),
//! where f̄_n and v̄ are the measured normal force and tangent speed low-passed at 5 Hz.
//!
//! **Adaptive f_bias** ([`BiasEstimator`]). Sliding steadily along the edge, the tool moves
//! along the true tangent, so the force along its measured direction of motion is the contact
//! friction; (2.46) settles where `t·F_m = sgn(v_c) f_bias`, which puts t on the direction of
//! motion when f_bias is that friction. The estimate is the force along the measured
//! direction of motion, low-passed, taken only while the tool moves in the commanded
//! direction at over half of v_c and touches.
//!
//! **Chatter-adaptive observer** ([`ChatterDob`]). The band energy of the tangent disturbance
//! estimate above a cut-off (its mean square over a window, after a first-order high-pass)
//! is the chatter: over its threshold, g_DOB falls; under half of it, g_DOB rises back toward
//! the set's value (its maximum).

use crate::types::Vec2;
use core::f64::consts::PI;
use serde::{Deserialize, Serialize};

/// Whether a gain is the set's (the thesis's law) or scheduled online.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainMode {
    /// The set's value, as the thesis ran it.
    #[default]
    Fixed,
    /// Scheduled online from the measurements (beyond the thesis).
    Adaptive,
}

impl GainMode {
    /// Both, in the panel's order.
    pub const ALL: [Self; 2] = [Self::Fixed, Self::Adaptive];

    /// The name parameter files write.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Adaptive => "adaptive",
        }
    }
}

/// Whether the observer's gain is the set's or lowered on chatter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DobMode {
    /// The set's g_DOB, as the thesis ran it.
    #[default]
    Fixed,
    /// Lowered while the disturbance estimate chatters, raised back when it is quiet.
    ChatterAdaptive,
}

impl DobMode {
    /// Both, in the panel's order.
    pub const ALL: [Self; 2] = [Self::Fixed, Self::ChatterAdaptive];

    /// The name parameter files write.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::ChatterAdaptive => "chatter-adaptive",
        }
    }
}

/// Cut-off of the filters on the measured force and speed the K_θ schedule reads, Hz.
pub const SCHEDULE_FILTER_HZ: f64 = 5.0;
/// Fastest relative change of an adapted gain, per second (K_θ, g_DOB falling): a factor e
/// in 0.2 s at most.
pub const ADAPT_RATE_PER_S: f64 = 5.0;

/// How far the measured direction of motion may be from the estimated tangent for the f_bias
/// estimate to take the force along it, rad (5°): steady sliding, not a corner.
pub const BIAS_ALIGNMENT_RAD: f64 = 5.0 * PI / 180.0;

/// The settings of the adaptive options, SI units (from the parameter set).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptGains {
    /// K_θ's mode.
    pub k_theta_mode: GainMode,
    /// f_bias's mode.
    pub f_bias_mode: GainMode,
    /// g_DOB's mode.
    pub g_dob_mode: DobMode,
    /// The normal force at which the set's K_θ holds, N.
    pub k_theta_ref_force_n: f64,
    /// The tangent speed up to which the set's K_θ holds, m/s.
    pub k_theta_ref_speed_m_s: f64,
    /// Exponent of the force in the K_θ schedule (-1: the same loop gain at any force).
    pub k_theta_force_exponent: f64,
    /// Exponent of the speed in the K_θ schedule (1: the same distance to converge at any
    /// speed above the reference).
    pub k_theta_speed_exponent: f64,
    /// Largest ratio of the scheduled K_θ to the set's, either way (≥ 1).
    pub k_theta_max_ratio: f64,
    /// Highest g_DOB the chatter adaptation raises it to when quiet, rad/s (at least the
    /// set's g_DOB, which it starts from).
    pub g_dob_max_rad_s: f64,
    /// Largest |f_bias| as a share of the filtered normal force (a friction coefficient).
    pub f_bias_max_ratio: f64,
    /// Cut-off of the f_bias estimate's filter, rad/s.
    pub f_bias_filter_rad_s: f64,
    /// Lowest g_DOB the chatter adaptation goes to, rad/s.
    pub g_dob_min_rad_s: f64,
    /// Cut-off of the high-pass whose output counts as chatter, rad/s.
    pub chatter_cutoff_rad_s: f64,
    /// RMS of the high-passed disturbance estimate over which g_DOB falls, N.
    pub chatter_threshold_n: f64,
    /// Window of the chatter's mean square (a first-order filter of this time constant), s.
    pub chatter_window_s: f64,
    /// Relative rate at which g_DOB rises back when quiet, 1/s.
    pub g_dob_recover_per_s: f64,
}

/// Relative rate limit: `current` moved toward `target` by at most a factor
/// `1 + rate dt` (up) or `1 / (1 + rate dt)` (down).
fn rate_limited(current: f64, target: f64, rate_per_s: f64, dt_secs: f64) -> f64 {
    let step = 1.0 + rate_per_s * dt_secs;
    target.clamp(current / step, current * step)
}

/// The adaptive K_θ schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KThetaSchedule {
    force_lpf: f64,
    speed_lpf: f64,
    k: f64,
    primed: bool,
}

impl KThetaSchedule {
    /// A schedule at the set's K_θ.
    pub fn new(k_theta: f64) -> Self {
        Self {
            force_lpf: 0.0,
            speed_lpf: 0.0,
            k: k_theta,
            primed: false,
        }
    }

    /// Restarts at the set's K_θ (a new contact).
    pub fn reset(&mut self, k_theta: f64) {
        *self = Self::new(k_theta);
    }

    /// One tick: the scheduled K_θ, from the set's `k_theta`, the measured normal force
    /// `force_normal_n` and tangent speed `speed_m_s` (only while `in_contact` do they move the
    /// schedule).
    pub fn step(
        &mut self,
        g: &AdaptGains,
        k_theta: f64,
        force_normal_n: f64,
        speed_m_s: f64,
        in_contact: bool,
        dt_secs: f64,
    ) -> f64 {
        if in_contact {
            let a = (2.0 * PI * SCHEDULE_FILTER_HZ * dt_secs).min(1.0);
            if self.primed {
                self.force_lpf += a * (force_normal_n - self.force_lpf);
                self.speed_lpf += a * (libm::fabs(speed_m_s) - self.speed_lpf);
            } else {
                self.force_lpf = force_normal_n;
                self.speed_lpf = libm::fabs(speed_m_s);
                self.primed = true;
            }
        }
        if !self.primed || k_theta <= 0.0 {
            self.k = k_theta;
            return self.k;
        }
        // The force floor: a tenth of the reference, so that a fading contact does not send
        // the gain to its bound in one step (the bound holds anyway).
        let f = self.force_lpf.max(0.1 * g.k_theta_ref_force_n);
        let force_factor = libm::pow(f / g.k_theta_ref_force_n, g.k_theta_force_exponent);
        let speed_ratio = (self.speed_lpf / g.k_theta_ref_speed_m_s.max(1e-9)).max(1.0);
        let speed_factor = libm::pow(speed_ratio, g.k_theta_speed_exponent);
        let r = g.k_theta_max_ratio.max(1.0);
        let target = (k_theta * force_factor * speed_factor).clamp(k_theta / r, k_theta * r);
        self.k = rate_limited(self.k.max(1e-12), target, ADAPT_RATE_PER_S, dt_secs);
        self.k
    }

    /// The K_θ in force.
    pub fn k_theta(&self) -> f64 {
        self.k
    }
}

/// The adaptive f_bias estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasEstimator {
    bias: f64,
    force_lpf: f64,
}

impl BiasEstimator {
    /// An estimate starting at the set's f_bias.
    pub fn new(f_bias_n: f64) -> Self {
        Self {
            bias: f_bias_n,
            force_lpf: 0.0,
        }
    }

    /// One tick. `force_n` is the measured contact force F_m, `xd_m_s` the measured tip
    /// velocity, `t` the estimated tangent, `v_c_m_s` the (ramped) command, `force_normal_n`
    /// the measured normal force. Returns the f_bias in force, N (the magnitude (2.46) offsets,
    /// signed as the set's f_bias is: the friction in the direction of travel).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        g: &AdaptGains,
        force_n: &Vec2,
        xd_m_s: &Vec2,
        t: &Vec2,
        v_c_m_s: f64,
        force_normal_n: f64,
        in_contact: bool,
        dt_secs: f64,
    ) -> f64 {
        let a = (g.f_bias_filter_rad_s * dt_secs).min(1.0);
        if in_contact {
            self.force_lpf += (2.0 * PI * SCHEDULE_FILTER_HZ * dt_secs).min(1.0)
                * (force_normal_n - self.force_lpf);
        }
        let dir = if v_c_m_s < 0.0 { -1.0 } else { 1.0 };
        let speed = xd_m_s.norm();
        // Steady sliding: in the commanded direction at over half of v_c, and along the
        // estimated tangent within BIAS_ALIGNMENT_RAD (not turning at a corner).
        let steady = in_contact
            && libm::fabs(v_c_m_s) > 0.0
            && dir * t.dot(xd_m_s) > 0.5 * libm::fabs(v_c_m_s)
            && dir * t.dot(xd_m_s) > speed * libm::cos(BIAS_ALIGNMENT_RAD);
        if steady {
            // The force along the direction of motion, signed so that friction in the direction
            // of travel is positive for either direction.
            let along = force_n.dot(&(xd_m_s / speed));
            let limit = g.f_bias_max_ratio * self.force_lpf.max(0.0);
            self.bias += a * (along - self.bias);
            self.bias = self.bias.clamp(-limit, limit);
        }
        self.bias
    }

    /// The f_bias in force, N.
    pub fn f_bias_n(&self) -> f64 {
        self.bias
    }
}

/// The chatter detector and the observer gain it sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChatterDob {
    hp_state: f64,
    mean_square: f64,
    g: f64,
    primed: bool,
}

impl ChatterDob {
    /// A detector at rest with the gain at the set's `g_dob_rad_s`.
    pub fn new(g_dob_rad_s: f64) -> Self {
        Self {
            hp_state: 0.0,
            mean_square: 0.0,
            g: g_dob_rad_s,
            primed: false,
        }
    }

    /// One tick on the tangent disturbance estimate `dis_n`; returns the g_DOB for the next
    /// tick, within `[g_dob_min, g_dob_max]` (the maximum at least `g_set`, the set's g_DOB).
    pub fn step(&mut self, g: &AdaptGains, g_set: f64, dis_n: f64, dt_secs: f64) -> f64 {
        let g_max = g.g_dob_max_rad_s.max(g_set);
        let a = (g.chatter_cutoff_rad_s * dt_secs).min(1.0);
        if !self.primed {
            self.hp_state = dis_n;
            self.primed = true;
        }
        self.hp_state += a * (dis_n - self.hp_state);
        let hp = dis_n - self.hp_state;
        let w = (dt_secs / g.chatter_window_s.max(dt_secs)).min(1.0);
        self.mean_square += w * (hp * hp - self.mean_square);
        let rms = libm::sqrt(self.mean_square);
        let g_min = g.g_dob_min_rad_s.min(g_set);
        let target = if rms > g.chatter_threshold_n {
            g_min
        } else if rms < 0.5 * g.chatter_threshold_n {
            g_max
        } else {
            self.g
        };
        let rate = if target < self.g {
            ADAPT_RATE_PER_S
        } else {
            g.g_dob_recover_per_s
        };
        self.g = rate_limited(self.g.max(1e-9), target, rate, dt_secs).clamp(g_min, g_max);
        self.g
    }

    /// The RMS of the high-passed disturbance estimate over the window, N.
    pub fn chatter_rms_n(&self) -> f64 {
        libm::sqrt(self.mean_square)
    }

    /// The g_DOB in force, rad/s.
    pub fn g_dob_rad_s(&self) -> f64 {
        self.g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> AdaptGains {
        AdaptGains {
            k_theta_mode: GainMode::Adaptive,
            f_bias_mode: GainMode::Adaptive,
            g_dob_mode: DobMode::ChatterAdaptive,
            k_theta_ref_force_n: 10.0,
            k_theta_ref_speed_m_s: 0.003,
            k_theta_force_exponent: -1.0,
            k_theta_speed_exponent: 1.0,
            k_theta_max_ratio: 4.0,
            g_dob_max_rad_s: 300.0,
            f_bias_max_ratio: 0.3,
            f_bias_filter_rad_s: 2.0 * PI * 0.5,
            g_dob_min_rad_s: 100.0,
            chatter_cutoff_rad_s: 2.0 * PI * 10.0,
            chatter_threshold_n: 0.5,
            chatter_window_s: 0.5,
            g_dob_recover_per_s: 0.5,
        }
    }

    /// At the reference point the set's K_θ; at 20 N half (the same loop gain K_θ f_n); at
    /// 12 mm/s four times; never past the bound, and the change rate-limited.
    #[test]
    fn k_theta_keeps_the_loop_gain_and_the_distance() {
        let g = gains();
        let settle = |f: f64, v: f64| {
            let mut s = KThetaSchedule::new(0.005);
            let mut k = 0.0;
            for _ in 0..5000 {
                k = s.step(&g, 0.005, f, v, true, 1e-3);
            }
            k
        };
        assert!((settle(10.0, 0.003) - 0.005).abs() < 1e-12);
        assert!((settle(20.0, 0.003) - 0.0025).abs() < 1e-9);
        assert!((settle(10.0, 0.001) - 0.005).abs() < 1e-12, "slower: kept");
        assert!((settle(10.0, 0.012) - 0.02).abs() < 1e-9);
        assert!((settle(10.0, 0.1) - 0.02).abs() < 1e-12, "bound");
        assert!((settle(1.0, 0.003) - 0.02).abs() < 1e-12, "bound");
        // Rate limit: one tick from the reference point to 20 N moves K_θ by at most 0.5%.
        let mut s = KThetaSchedule::new(0.005);
        s.step(&g, 0.005, 10.0, 0.003, true, 1e-3);
        let k = s.step(&g, 0.005, 40.0, 0.003, true, 1e-3);
        assert!((0.005 / (1.0 + ADAPT_RATE_PER_S * 1e-3) - 1e-15..0.005).contains(&k));
    }

    /// Sliding along x with friction 0.5 N along the motion and 10 N normal: the estimate
    /// finds 0.5 N whichever way the tool travels; it stays within its bound; standing still
    /// it does not move.
    #[test]
    fn f_bias_is_the_friction_along_the_motion() {
        let g = gains();
        for dir in [1.0, -1.0] {
            let mut b = BiasEstimator::new(0.0);
            let xd = Vec2::new(0.003 * dir, 0.0);
            let t = Vec2::new(dir.signum(), 0.0) * dir.signum(); // along +x
            let f = Vec2::new(0.5 * dir, 10.0); // friction along the motion
            let mut out = 0.0;
            for _ in 0..20_000 {
                out = b.step(&g, &f, &xd, &t, 0.003 * dir, 10.0, true, 1e-3);
            }
            assert!((out - 0.5).abs() < 1e-6, "dir {dir}: {out}");
            let still = b.step(&g, &f, &Vec2::zeros(), &t, 0.003 * dir, 10.0, true, 1e-3);
            assert_eq!(still, out);
        }
        let mut b = BiasEstimator::new(0.0);
        let mut out = 0.0;
        for _ in 0..20_000 {
            out = b.step(
                &g,
                &Vec2::new(8.0, 10.0),
                &Vec2::new(0.003, 0.0),
                &Vec2::new(1.0, 0.0),
                0.003,
                10.0,
                true,
                1e-3,
            );
        }
        assert!((out - 3.0).abs() < 1e-9, "bounded at 0.3 f_n: {out}");
    }

    /// A quiet estimate keeps the set's g; a 40 Hz oscillation of 2 N brings it to its floor;
    /// quiet again, it climbs back to the set's g, and never beyond.
    #[test]
    fn the_observer_gain_falls_on_chatter_and_comes_back() {
        let g = gains();
        let mut c = ChatterDob::new(300.0);
        for k in 0..2000 {
            let quiet = 1.0 + 0.001 * f64::from(k); // a slow drift: no chatter
            assert_eq!(c.step(&g, 300.0, quiet, 1e-3), 300.0);
        }
        let mut low = 300.0;
        for k in 0..3000 {
            let s = 2.0 * libm::sin(2.0 * PI * 40.0 * f64::from(k) * 1e-3);
            low = c.step(&g, 300.0, s, 1e-3);
        }
        assert_eq!(low, 100.0);
        let mut back = low;
        for _ in 0..20_000 {
            back = c.step(&g, 300.0, 1.0, 1e-3);
        }
        assert_eq!(back, 300.0);
    }
}
