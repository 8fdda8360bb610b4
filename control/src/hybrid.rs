//! Hybrid velocity/force control in the contour frame, (2.33)-(2.45), (3.6)-(3.8).

use crate::filter::LowPass2;
use crate::model::ArmModel;
use crate::params::TangentController;
use crate::types::Vec2;
use nalgebra::Matrix2;

/// What the hybrid controller needs at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridInputs {
    /// Measured joint angles, rad.
    pub q_rad: [f64; 2],
    /// Estimated joint velocities (3.4), rad/s.
    pub qd_rad_s: Vec2,
    /// Measured contact force `F_m` (bias removed, filtered), base frame, N.
    pub force_n: Vec2,
    /// Estimated contact-normal angle θ_n, rad.
    pub theta_n_rad: f64,
    /// Normal force reference f_ref, N.
    pub f_ref_n: f64,
    /// Current (ramped) velocity command v_c, m/s.
    pub v_c_m_s: f64,
    /// Time derivative of the ramped velocity command, m/s².
    pub v_c_dot_m_s2: f64,
}

/// One step of the hybrid controller with its breakdown for telemetry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HybridOutput {
    /// Joint torques (2.45), N m.
    pub tau_nm: Vec2,
    /// Normal force command f_n (2.35), N.
    pub f_n: f64,
    /// Integral (feedback) part of f_n, N.
    pub f_n_integral: f64,
    /// Tangent force command f_t after the saturation, N.
    pub f_t: f64,
    /// Tangent force command before the saturation, N.
    pub f_t_unsaturated: f64,
    /// Feedback part of f_t: `t·Λ ẍ_des` (P+DOB, dynamics PI) or `t·u_PI` (conventional PI), N.
    pub f_t_feedback: f64,
    /// Tangent component of the disturbance estimate `t·F̂_dis` (2.44), N (0 without observer).
    pub f_t_disturbance: f64,
    /// Measured normal force `n·F_m`, N.
    pub force_normal_n: f64,
    /// Measured tangent force `t·F_m`, N.
    pub force_tangent_n: f64,
    /// Velocity reference v_ref (2.38), m/s.
    pub v_ref_m_s: Vec2,
    /// Tip velocity ẋ = J q̇̂ (2.30), m/s.
    pub xd_m_s: Vec2,
    /// Velocity error e_v (2.37), m/s.
    pub e_v_m_s: Vec2,
    /// Measured tangent velocity `t·ẋ`, m/s.
    pub tangent_velocity_m_s: f64,
}

/// Gains of the hybrid controller, SI units (built by [`crate::ControllerParams::to_si`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridGains {
    /// Force integral gain K_f, 1/s (Table 3.2: 0.9).
    pub k_f: f64,
    /// Velocity gain K_v: 1/s for P+DOB and dynamics PI, N s/m for conventional PI.
    pub k_v: f64,
    /// Velocity integral gain K_I: 1/s² (dynamics PI) or N/m (conventional PI).
    pub k_i: f64,
    /// Observer gain g_CT-DOB, rad/s.
    pub g_dob_rad_s: f64,
    /// Saturation of f_t, N (thesis: 50).
    pub f_t_limit_n: f64,
    /// Clamp of the force integral term, N (anti-windup; thesis-silent).
    pub f_integral_limit_n: f64,
    /// Which law drives the tangent direction.
    pub mode: TangentController,
}

/// The hybrid velocity/force controller of Section 2.3.1 and its two PI alternatives (3.3.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridController {
    gains: HybridGains,
    dt_secs: f64,
    force_integral: f64,
    velocity_integral: Vec2,
    dob: LowPass2,
    last_tangent_force: Vec2,
    /// `Λ ẋ` of the last observer step: what its state carries per unit of gain.
    last_lambda_xd: Vec2,
}

/// Contour frame R_c(θ_n) (2.33): columns are the normal and the tangent.
pub(crate) fn contour_frame(theta: f64) -> Matrix2<f64> {
    let (s, c) = libm::sincos(theta);
    Matrix2::new(c, -s, s, c)
}

impl HybridController {
    /// A controller at rest with these gains; `dt_secs` is the control period.
    pub fn new(gains: &HybridGains, dt_secs: f64) -> Self {
        Self {
            gains: *gains,
            dt_secs,
            force_integral: 0.0,
            velocity_integral: Vec2::zeros(),
            dob: LowPass2::new(gains.g_dob_rad_s, dt_secs, Vec2::zeros()),
            last_tangent_force: Vec2::zeros(),
            last_lambda_xd: Vec2::zeros(),
        }
    }

    /// Changes the gains while running; bumpless: integrals and observer state are kept.
    pub fn set_gains(&mut self, gains: &HybridGains) {
        self.gains = *gains;
        self.dob.set_cutoff(gains.g_dob_rad_s, self.dt_secs);
    }

    /// Changes the observer's gain alone (the chatter-adaptive observer), bumplessly: its
    /// filter's state, which carries `Λ g ẋ`, is moved by `Λ ẋ` times the change, so that the
    /// disturbance estimate does not jump.
    pub fn set_dob_gain(&mut self, g_dob_rad_s: f64) {
        let dg = g_dob_rad_s - self.gains.g_dob_rad_s;
        if dg != 0.0 {
            self.dob.state += self.last_lambda_xd * dg;
            self.gains.g_dob_rad_s = g_dob_rad_s;
            self.dob.set_cutoff(g_dob_rad_s, self.dt_secs);
        }
    }

    /// The gains in force.
    pub fn gains(&self) -> &HybridGains {
        &self.gains
    }

    /// Restarts integrals and observer for a new contact; the observer's filter starts at
    /// `Λ g ẋ` so that the disturbance estimate starts at zero.
    pub fn reset(&mut self, lambda: &Matrix2<f64>, xd: &Vec2) {
        self.force_integral = 0.0;
        self.velocity_integral = Vec2::zeros();
        let g = self.gains.g_dob_rad_s;
        self.dob = LowPass2::new(g, self.dt_secs, lambda * xd * g);
        self.last_tangent_force = Vec2::zeros();
        self.last_lambda_xd = lambda * xd;
    }

    /// One step of the contact-loss search: velocity control toward `v_ref_m_s` in both task
    /// directions with the observer compensating the disturbance (friction), the force bounded
    /// by `force_limit_n`. P+DOB on `Λ K_v e` for P+DOB and dynamics PI (K_v in 1/s), on `K_v e`
    /// for conventional PI (K_v in N s/m). The observer sees the whole command here (in tracking
    /// it sees only the tangent part); the next contact resets it. Returns the task force, N.
    pub fn search_step(
        &mut self,
        lambda: &Matrix2<f64>,
        xd_m_s: &Vec2,
        v_ref_m_s: &Vec2,
        force_limit_n: f64,
    ) -> Vec2 {
        let g = &self.gains;
        let e = v_ref_m_s - xd_m_s;
        let feedback = match g.mode {
            TangentController::ConventionalPi => e * g.k_v,
            _ => lambda * e * g.k_v,
        };
        let lgx = lambda * xd_m_s * g.g_dob_rad_s;
        let dis = self.dob.step(self.last_tangent_force + lgx) - lgx;
        let mut f = feedback + dis;
        let norm = f.norm();
        if norm > force_limit_n {
            f *= force_limit_n / norm;
        }
        self.last_tangent_force = f;
        f
    }

    /// Lets go of the force integral's pull: a negative integral (wound up against a force
    /// above the reference) is set to zero, a positive one kept. For the tool off the surface
    /// ([`crate::Supervisor`]'s contact-loss reaction, beyond the thesis), where a pull only
    /// holds it away from the surface it should find again.
    pub fn release_pull(&mut self) {
        self.force_integral = self.force_integral.max(0.0);
    }

    /// One control step. Returns `None` at a kinematic singularity.
    pub fn step(&mut self, model: &ArmModel, inp: &HybridInputs) -> Option<HybridOutput> {
        let j = model.jacobian(&inp.q_rad);
        let lambda = model.task_inertia(&inp.q_rad)?;
        Some(self.step_with(&j, &lambda, inp))
    }

    /// One control step with the Jacobian J(q) and Λ(q) already computed for this tick.
    pub fn step_with(
        &mut self,
        j: &Matrix2<f64>,
        lambda: &Matrix2<f64>,
        inp: &HybridInputs,
    ) -> HybridOutput {
        let g = &self.gains;
        let r = contour_frame(inp.theta_n_rad);
        let n = Vec2::new(r[(0, 0)], r[(1, 0)]);
        let t = Vec2::new(r[(0, 1)], r[(1, 1)]);
        let xd = j * inp.qd_rad_s;
        let force_normal = n.dot(&inp.force_n);
        let force_tangent = t.dot(&inp.force_n);

        // Normal direction (2.35): feedforward plus integral force feedback.
        self.force_integral += (inp.f_ref_n - force_normal) * self.dt_secs;
        let lim = g.f_integral_limit_n / g.k_f.max(1e-12);
        self.force_integral = self.force_integral.clamp(-lim, lim);
        let f_n_integral = g.k_f * self.force_integral;
        let f_n = inp.f_ref_n + f_n_integral;

        // Tangent direction: v_ref = R_c [0 v_c]^T (2.38), e_v = v_ref - ẋ (2.37).
        let v_ref = t * inp.v_c_m_s;
        // Derivative of v_ref: the ramp's rate along t; the rotation term θ̇ t⊥ v_c is left out
        // because θ̇ from (2.46) carries the force noise (docs/thesis.md, "What the thesis leaves open, and where each choice is written down").
        let v_ref_dot = t * inp.v_c_dot_m_s2;
        let e_v = v_ref - xd;
        let (f_t_feedback, f_t_disturbance) = match g.mode {
            TangentController::PDob => {
                let xdd_des = v_ref_dot + e_v * g.k_v; // (2.41)
                // Observer (2.44), blind to f_n: only the tangent command of the last tick enters.
                let lx = lambda * xd;
                self.last_lambda_xd = lx;
                let lgx = lx * g.g_dob_rad_s;
                let dis = self.dob.step(self.last_tangent_force + lgx) - lgx;
                (t.dot(&(lambda * xdd_des)), t.dot(&dis))
            }
            TangentController::DynamicsPi => {
                self.velocity_integral += e_v * self.dt_secs;
                let xdd_des = v_ref_dot + e_v * g.k_v + self.velocity_integral * g.k_i; // (3.6)
                (t.dot(&(lambda * xdd_des)), 0.0)
            }
            TangentController::ConventionalPi => {
                self.velocity_integral += e_v * self.dt_secs;
                let u_pi = e_v * g.k_v + self.velocity_integral * g.k_i; // (3.7)
                (t.dot(&u_pi), 0.0) // (3.8)
            }
        };
        let f_t_unsat = f_t_feedback + f_t_disturbance; // (2.36)
        let f_t = f_t_unsat.clamp(-g.f_t_limit_n, g.f_t_limit_n);
        self.last_tangent_force = t * f_t;
        let tau = j.transpose() * (n * f_n + t * f_t); // (2.45)
        HybridOutput {
            tau_nm: tau,
            f_n,
            f_n_integral,
            f_t,
            f_t_unsaturated: f_t_unsat,
            f_t_feedback,
            f_t_disturbance,
            force_normal_n: force_normal,
            force_tangent_n: force_tangent,
            v_ref_m_s: v_ref,
            xd_m_s: xd,
            e_v_m_s: e_v,
            tangent_velocity_m_s: t.dot(&xd),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit point mass pushed by a constant disturbance and no command, velocity sampled
    /// before each plant step: the discrete observer (2.44) then gives exactly
    /// `d̂_k = d (1 - gT) (1 - (1 - gT)^(k-1))`, the first-order rise of its filter (the factor
    /// `1 - gT` is the one-tick lag of the sampled velocity while the mass accelerates).
    #[test]
    fn observer_step_response_matches_first_order_closed_form() {
        let (g, dt) = (200.0, 1e-3);
        let mut lpf = LowPass2::new(g, dt, Vec2::zeros());
        let lambda = Matrix2::identity();
        let d = Vec2::new(0.0, 3.0); // disturbance force on the mass, N
        let f = Vec2::zeros(); // no tangent command
        let mut v = Vec2::zeros();
        for k in 1..=50 {
            // Plant: Λ ẍ = f - d, exactly integrated over the tick with forward Euler velocity.
            let lgx = lambda * v * g;
            let est = lpf.step(f + lgx) - lgx;
            v += (f - d) * dt;
            let a = g * dt;
            let exact = d.y * (1.0 - a) * (1.0 - (1.0f64 - a).powi(k - 1));
            assert!((est.y - exact).abs() < 1e-9, "k {k}: {} vs {exact}", est.y);
        }
    }

    /// Pressed 10 N harder than the reference, the integral pulls; let go of, f_n is the
    /// reference again; a push is kept.
    #[test]
    fn release_pull_drops_a_pull_and_keeps_a_push() {
        let gains = HybridGains {
            k_f: 0.9,
            k_v: 30.0,
            k_i: 0.0,
            g_dob_rad_s: 150.0,
            f_t_limit_n: 50.0,
            f_integral_limit_n: 50.0,
            mode: TangentController::PDob,
        };
        let mut c = HybridController::new(&gains, 1e-3);
        let (j, lambda) = (Matrix2::identity(), Matrix2::identity());
        let inp = |force_y: f64| HybridInputs {
            q_rad: [0.0; 2],
            qd_rad_s: Vec2::zeros(),
            force_n: Vec2::new(0.0, force_y),
            theta_n_rad: core::f64::consts::FRAC_PI_2,
            f_ref_n: 10.0,
            v_c_m_s: 0.0,
            v_c_dot_m_s2: 0.0,
        };
        for _ in 0..1000 {
            c.step_with(&j, &lambda, &inp(20.0));
        }
        let pulled = c.step_with(&j, &lambda, &inp(0.0));
        assert!(pulled.f_n < 2.0, "wound down: {}", pulled.f_n);
        c.release_pull();
        let let_go = c.step_with(&j, &lambda, &inp(0.0));
        assert!((let_go.f_n - 10.0).abs() < 0.01, "{}", let_go.f_n);
        for _ in 0..1000 {
            c.step_with(&j, &lambda, &inp(0.0));
        }
        let pushing = c.step_with(&j, &lambda, &inp(0.0)).f_n;
        c.release_pull();
        assert_eq!(
            c.step_with(&j, &lambda, &inp(0.0)).f_n,
            pushing + 0.9 * 10.0 * 1e-3
        );
    }
}
