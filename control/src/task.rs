//! Task-space inverse dynamics (2.22) with `ẍ_des = ẍ_ref + K_D ė + K_P e` (2.27).

use crate::model::ArmModel;
use crate::types::Vec2;

/// Output of one task-space control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskOutput {
    /// Commanded joint torques, N m.
    pub tau_nm: Vec2,
    /// Desired tip acceleration (2.27), m/s².
    pub xdd_des: Vec2,
    /// Commanded tip force `Λ (ẍ_des + μ q̇)`, N.
    pub force_n: Vec2,
}

/// Operational-space motion controller without observer, used to approach the workpiece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSpaceController {
    /// Proportional gain K_P, 1/s².
    pub kp: f64,
    /// Derivative gain K_D, 1/s.
    pub kd: f64,
}

impl TaskSpaceController {
    /// One step toward `(x_ref, ẋ_ref, ẍ_ref)` from measured `q` and estimated `q̇`.
    /// Returns `None` at a kinematic singularity.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &self,
        model: &ArmModel,
        q: &[f64; 2],
        qd: &Vec2,
        x_ref: &Vec2,
        xd_ref: &Vec2,
        xdd_ref: &Vec2,
    ) -> Option<TaskOutput> {
        let j = model.jacobian(q);
        let x = model.tip(q);
        let xd = j * qd;
        let xdd_des = xdd_ref + (xd_ref - xd) * self.kd + (x_ref - x) * self.kp;
        let lambda = model.task_inertia(q)?;
        // μ q̇ = J D⁻¹ C q̇ - J̇ q̇ (2.18).
        let d_inv = model.inertia(q).try_inverse()?;
        let qdv = [qd.x, qd.y];
        let mu_qd = j * d_inv * model.coriolis(q, &qdv) * qd - model.jacobian_dot(q, &qdv) * qd;
        let force = lambda * (xdd_des + mu_qd);
        Some(TaskOutput {
            tau_nm: j.transpose() * force,
            xdd_des,
            force_n: force,
        })
    }
}
