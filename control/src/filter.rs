//! First-order low-pass filters and the joint-velocity estimator, (3.3)-(3.5).

use crate::types::Vec2;

/// Forward-Euler first-order low-pass filter (3.5): `x[k+1] = (1 - gT) x[k] + gT u[k]`.
///
/// [`LowPass::step`] returns the updated state `x[k+1]`, so an input step shows at once, scaled
/// by `gT`. `gT` must lie in `(0, 1]` for a stable, non-oscillating filter (it is clamped there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    /// `g T`: cut-off in rad/s times the period in s.
    pub alpha: f64,
    /// Filter state `x[k]`.
    pub state: f64,
}

impl LowPass {
    /// A filter with cut-off `g_rad_s` (rad/s) at period `dt_secs`, starting at `initial`.
    pub fn new(g_rad_s: f64, dt_secs: f64, initial: f64) -> Self {
        Self {
            alpha: (g_rad_s * dt_secs).clamp(0.0, 1.0),
            state: initial,
        }
    }

    /// Advances one period with input `u`; returns the new state `x[k+1]`.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        self.state = (1.0 - self.alpha) * self.state + self.alpha * u;
        self.state
    }
}

/// Two [`LowPass`] filters sharing a cut-off, for planar vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass2 {
    /// `g T` of both channels.
    pub alpha: f64,
    /// Filter state.
    pub state: Vec2,
}

impl LowPass2 {
    /// A filter with cut-off `g_rad_s` at period `dt_secs`, starting at `initial`.
    pub fn new(g_rad_s: f64, dt_secs: f64, initial: Vec2) -> Self {
        Self {
            alpha: (g_rad_s * dt_secs).clamp(0.0, 1.0),
            state: initial,
        }
    }

    /// Changes the cut-off without touching the state (bumpless).
    pub fn set_cutoff(&mut self, g_rad_s: f64, dt_secs: f64) {
        self.alpha = (g_rad_s * dt_secs).clamp(0.0, 1.0);
    }

    /// Advances one period with input `u`; returns the new state.
    #[inline]
    pub fn step(&mut self, u: Vec2) -> Vec2 {
        self.state = self.state * (1.0 - self.alpha) + u * self.alpha;
        self.state
    }
}

/// Joint-velocity estimator (3.3)-(3.4): `q_filt = LPF(q)`, `q̇̂ = g_q (q - q_filt)`.
///
/// The estimate is computed from the filter state before its update, i.e. the discrete form of
/// `g s / (s + g)` with forward Euler; it is exact for a ramp once settled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityEstimator {
    filter: LowPass2,
    g_rad_s: f64,
}

impl VelocityEstimator {
    /// An estimator with cut-off `g_q_rad_s` (rad/s; the thesis quotes 3 and 6 Hz) at period
    /// `dt_secs`, settled at rest at `q0`.
    pub fn new(g_q_rad_s: f64, dt_secs: f64, q0: Vec2) -> Self {
        Self {
            filter: LowPass2::new(g_q_rad_s, dt_secs, q0),
            g_rad_s: g_q_rad_s,
        }
    }

    /// Changes the cut-off while running, keeping the filter state.
    pub fn set_cutoff(&mut self, g_q_rad_s: f64, dt_secs: f64) {
        self.g_rad_s = g_q_rad_s;
        self.filter.set_cutoff(g_q_rad_s, dt_secs);
    }

    /// Takes a joint-angle measurement; returns the velocity estimate, rad/s.
    #[inline]
    pub fn step(&mut self, q: Vec2) -> Vec2 {
        let qd = (q - self.filter.state) * self.g_rad_s;
        self.filter.step(q);
        qd
    }

    /// Re-centres the estimator at rest at `q` (used when the cut-off schedule restarts).
    pub fn reset(&mut self, q: Vec2) {
        self.filter.state = q;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_pass_step_response_matches_closed_form() {
        // Discrete closed form of (3.5) for a unit step: x[k] = 1 - (1 - gT)^k.
        let (g, dt) = (2.0 * core::f64::consts::PI * 3.0, 1e-3);
        let mut f = LowPass::new(g, dt, 0.0);
        let a: f64 = g * dt;
        for k in 1..=2000 {
            let x = f.step(1.0);
            let exact = 1.0 - (1.0 - a).powi(k);
            assert!((x - exact).abs() < 1e-12, "k {k}");
        }
        // And it approaches the continuous 1 - e^{-g t} as T -> 0 (within 1% of its step here).
        let x_cont = 1.0 - (-g * 2.0f64).exp();
        assert!((f.state - x_cont).abs() < 0.01);
    }

    #[test]
    fn velocity_estimate_settles_on_a_ramp() {
        let (g, dt) = (2.0 * core::f64::consts::PI * 3.0, 1e-3);
        let mut e = VelocityEstimator::new(g, dt, Vec2::zeros());
        let rate = Vec2::new(0.01, -0.02);
        let mut qd = Vec2::zeros();
        for k in 0..3000 {
            qd = e.step(rate * (k as f64 * dt));
        }
        // Steady state of g (q - q_filt) for a ramp: the rate, up to one tick of the ramp.
        assert!((qd - rate).norm() < 1e-3 * rate.norm() + 1e-12, "{qd:?}");
    }
}
