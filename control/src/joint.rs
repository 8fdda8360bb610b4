//! Joint-space inverse dynamics with a disturbance observer, (2.5), (2.10), (2.15).

use crate::filter::LowPass2;
use crate::model::ArmModel;
use crate::types::Vec2;

/// Output of one joint-space control step, with its breakdown.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointOutput {
    /// Commanded joint torques, N m (2.5).
    pub tau_nm: Vec2,
    /// Desired joint acceleration (2.15), rad/s².
    pub qdd_des: Vec2,
    /// Disturbance-torque estimate (2.10), N m.
    pub tau_dis_hat_nm: Vec2,
}

/// Gains of the joint-space controller, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGains {
    /// Proportional gain K_P, 1/s².
    pub kp: f64,
    /// Derivative gain K_D, 1/s.
    pub kd: f64,
    /// Observer gain g_CS-DOB, rad/s.
    pub g_dob_rad_s: f64,
}

/// Joint-space motion controller: `τ = D(q) q̈_des + C(q, q̇) q̇ + τ̂_dis` (2.5) with
/// `q̈_des = q̈_ref + K_D ė + K_P e` (2.15) and the observer (2.10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpaceController {
    gains: JointGains,
    /// The observer gain the running observer was started with.
    observer_g_rad_s: f64,
    dt_secs: f64,
    lpf: LowPass2,
    last_tau: Vec2,
}

impl JointSpaceController {
    /// A controller with these gains at control period `dt_secs`.
    pub fn new(gains: &JointGains, dt_secs: f64) -> Self {
        Self {
            gains: *gains,
            observer_g_rad_s: gains.g_dob_rad_s,
            dt_secs,
            lpf: LowPass2::new(gains.g_dob_rad_s, dt_secs, Vec2::zeros()),
            last_tau: Vec2::zeros(),
        }
    }

    /// Changes the gains while running. K_P and K_D act at once; the observer gain takes
    /// effect at the next [`Self::reset`] (the start of the next joint move), so a running
    /// observer is not disturbed.
    pub fn set_gains(&mut self, gains: &JointGains) {
        self.gains = *gains;
    }

    /// Restarts the observer at rest (called when the phase that uses it begins); the
    /// observer's filter starts where `D g q̇` puts it, so the estimate starts at zero.
    pub fn reset(&mut self, model: &ArmModel, q: &[f64; 2], qd: &Vec2) {
        let g = self.gains.g_dob_rad_s;
        self.observer_g_rad_s = g;
        self.lpf = LowPass2::new(g, self.dt_secs, Vec2::zeros());
        self.lpf.state = model.inertia(q) * qd * g;
        self.last_tau = Vec2::zeros();
    }

    /// One step toward reference `(q_ref, q̇_ref, q̈_ref)` from measured `q` and estimated `q̇`.
    pub fn step(
        &mut self,
        model: &ArmModel,
        q: &[f64; 2],
        qd: &Vec2,
        q_ref: &Vec2,
        qd_ref: &Vec2,
        qdd_ref: &Vec2,
    ) -> JointOutput {
        let d = model.inertia(q);
        let c = model.coriolis(q, &[qd.x, qd.y]);
        let qv = Vec2::new(q[0], q[1]);
        let qdd_des = qdd_ref + (qd_ref - qd) * self.gains.kd + (q_ref - qv) * self.gains.kp;
        // (2.10): filter (τ + D g q̇ - C q̇), then subtract D g q̇. The torque fed in is the one
        // actually applied at the previous tick.
        let dgqd = d * qd * self.observer_g_rad_s;
        let filtered = self.lpf.step(self.last_tau + dgqd - c * qd);
        let tau_dis_hat = filtered - dgqd;
        let tau = d * qdd_des + c * qd + tau_dis_hat;
        self.last_tau = tau;
        JointOutput {
            tau_nm: tau,
            qdd_des,
            tau_dis_hat_nm: tau_dis_hat,
        }
    }
}
