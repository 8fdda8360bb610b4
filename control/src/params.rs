//! Controller parameters: one struct per subsystem, every field with meaning, unit and default.
//!
//! The structs are what the parameter files (TOML, in `assets/presets/`) contain, so their
//! fields are in the units an operator reads on the ControlDesk panel (N, mm/s, Hz, degrees);
//! the controllers convert to SI when a set is applied. `Default` gives Table 3.2's P+DOB row.

use serde::{Deserialize, Serialize};

/// The law that drives the tangent direction (Section 3.3.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentController {
    /// Proportional velocity control with the operational-space observer, (2.36), (2.41), (2.44).
    #[default]
    PDob,
    /// Dynamics-based PI, (3.6): integral velocity feedback inside `Λ ẍ_des`, no observer.
    DynamicsPi,
    /// Conventional PI on both task-space axes, (3.7)-(3.8): no dynamics, no observer.
    ConventionalPi,
}

impl TangentController {
    /// Short label used in tables and files.
    pub fn label(self) -> &'static str {
        match self {
            Self::PDob => "P+DOB",
            Self::DynamicsPi => "dynamics-based PI",
            Self::ConventionalPi => "conventional PI",
        }
    }
}

/// A parameter value refused by [`ControllerParams::validate`].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A value outside its allowed range (or not finite).
    #[error("{field} = {value}: {reason}")]
    OutOfRange {
        /// Dotted path of the field, as in the parameter file (`velocity.k_v`).
        field: &'static str,
        /// The refused value.
        value: f64,
        /// Why it is refused, with the allowed range.
        reason: &'static str,
    },
}

fn check(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    reason: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field,
            value,
            reason,
        })
    }
}

/// Normal-direction force control (2.35) and force sensing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceParams {
    /// Normal force command f_c (= f_ref), N. Table 3.2: 10.
    pub f_c_n: f64,
    /// Force integral gain K_f, 1/s. Table 3.2: 0.9.
    pub k_f: f64,
    /// Cut-off of the low-pass filter on the force readings, Hz. Thesis-silent: 20 Hz.
    pub force_filter_hz: f64,
    /// Force magnitude that counts as first contact during the approach, N. Thesis-silent: 2.
    pub contact_threshold_n: f64,
    /// Force magnitude below which the tool counts as off the workpiece while tracking, N.
    /// Thesis-silent: 1.
    pub contact_lost_n: f64,
    /// Clamp of the integral part of f_n, N (anti-windup). Thesis-silent: 50.
    pub integral_limit_n: f64,
}

impl Default for ForceParams {
    fn default() -> Self {
        Self {
            f_c_n: 10.0,
            k_f: 0.9,
            force_filter_hz: 20.0,
            contact_threshold_n: 2.0,
            contact_lost_n: 1.0,
            integral_limit_n: 50.0,
        }
    }
}

/// Tangent-direction velocity control (2.36)-(2.44), (3.6)-(3.8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VelocityParams {
    /// Which tangent law runs. Table 3.2 compares all three.
    pub controller: TangentController,
    /// Contour tracking velocity command v_c, mm/s (sign picks the direction). Table 3.2: 3.
    pub v_c_mm_s: f64,
    /// Rate of the velocity-command ramp, mm/s² (footnote 1: 1).
    pub ramp_mm_s2: f64,
    /// Velocity gain K_v: 1/s (P+DOB 10, dynamics PI 100) or N s/m (conventional PI 100).
    pub k_v: f64,
    /// Velocity integral gain K_I: 1/s² (dynamics PI) or N/m (conventional PI). Table 3.2: 200.
    pub k_i: f64,
    /// Observer gain g_CT-DOB, rad/s. Table 3.2: 200.
    pub g_dob_rad_s: f64,
    /// Saturation of the tangent force command, N (Section 3.2: 50).
    pub f_t_limit_n: f64,
}

impl Default for VelocityParams {
    fn default() -> Self {
        Self {
            controller: TangentController::PDob,
            v_c_mm_s: 3.0,
            ramp_mm_s2: 1.0,
            k_v: 10.0,
            k_i: 200.0,
            g_dob_rad_s: 200.0,
            f_t_limit_n: 50.0,
        }
    }
}

/// Joint-velocity and contact-normal estimation, (3.3)-(3.4), (2.46)-(2.47).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimationParams {
    /// Cut-off g_q of the joint-angle filter while tracking, Hz (thesis: 3).
    pub g_q_hz: f64,
    /// Cut-off g_q for free motion (move to start, approach), Hz (thesis: 6).
    pub g_q_motion_hz: f64,
    /// Learning parameter K_θ, rad per N per control period (thesis: 0.005).
    pub k_theta: f64,
    /// Tangent bias force f_bias, N (thesis: 0).
    pub f_bias_n: f64,
    /// Tangent speed in the commanded direction that ends the estimator's hold-off after the
    /// switch to tracking, mm/s. Thesis-silent ("a certain velocity"): 0.5.
    pub holdoff_speed_mm_s: f64,
}

impl Default for EstimationParams {
    fn default() -> Self {
        Self {
            g_q_hz: 3.0,
            g_q_motion_hz: 6.0,
            k_theta: 0.005,
            f_bias_n: 0.0,
            holdoff_speed_mm_s: 0.5,
        }
    }
}

/// How a run is sequenced before tracking starts. Thesis-silent throughout.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SequenceParams {
    /// Time held still at the start to capture the force-sensor bias, s.
    pub bias_secs: f64,
    /// Peak joint speed of the move to the start pose, deg/s.
    pub joint_speed_deg_s: f64,
    /// Joint acceleration of the move to the start pose, deg/s².
    pub joint_accel_deg_s2: f64,
    /// Time to settle at the start pose before the approach, s.
    pub settle_secs: f64,
    /// Speed of the straight-line approach toward the workpiece, mm/s.
    pub approach_speed_mm_s: f64,
    /// Acceleration of the approach profile, mm/s².
    pub approach_accel_mm_s2: f64,
    /// Tool-tip start position (end of the joint move), mm, base frame. Set from the
    /// workpiece's fixture, not from parameter files.
    #[serde(skip)]
    pub start_tip_mm: [f64; 2],
    /// Point the approach heads for (behind the edge), mm. Set from the workpiece's fixture.
    #[serde(skip)]
    pub approach_target_mm: [f64; 2],
    /// Elbow configuration of the start pose: +1 for q2 > 0. Set from the fixture.
    #[serde(skip)]
    pub elbow_sign: f64,
}

impl Default for SequenceParams {
    fn default() -> Self {
        Self {
            bias_secs: 0.5,
            joint_speed_deg_s: 30.0,
            joint_accel_deg_s2: 60.0,
            settle_secs: 0.5,
            approach_speed_mm_s: 5.0,
            approach_accel_mm_s2: 20.0,
            start_tip_mm: [0.0, 450.0],
            approach_target_mm: [0.0, 520.0],
            elbow_sign: 1.0,
        }
    }
}

/// Free-motion controllers, (2.5)-(2.15) and (2.22)-(2.27). Thesis-silent gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionParams {
    /// Joint-space K_P, 1/s².
    pub joint_kp: f64,
    /// Joint-space K_D, 1/s.
    pub joint_kd: f64,
    /// Joint-space observer gain g_CS-DOB, rad/s.
    pub joint_g_dob_rad_s: f64,
    /// Task-space K_P (approach), 1/s².
    pub task_kp: f64,
    /// Task-space K_D (approach), 1/s.
    pub task_kd: f64,
    /// Joint damping used to bring the arm to rest after a stop, N m s/rad.
    pub brake_nm_s_rad: f64,
}

impl Default for MotionParams {
    fn default() -> Self {
        Self {
            joint_kp: 400.0,
            joint_kd: 40.0,
            joint_g_dob_rad_s: 60.0,
            task_kp: 400.0,
            task_kd: 40.0,
            brake_nm_s_rad: 20.0,
        }
    }
}

/// Safety stops (Section 3.3.4: the robot stops itself above a set velocity).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyParams {
    /// Tip speed that triggers a stop while tracking, mm/s. Thesis-silent value: 45 (15 times
    /// the 3 mm/s command; see README).
    pub velocity_limit_mm_s: f64,
    /// Tip speed that triggers a stop during free motion, mm/s.
    pub motion_velocity_limit_mm_s: f64,
    /// Smallest allowed tip distance from the base, mm.
    pub workspace_min_mm: f64,
    /// Largest allowed tip distance from the base, mm (reach is 770).
    pub workspace_max_mm: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        Self {
            velocity_limit_mm_s: 45.0,
            motion_velocity_limit_mm_s: 600.0,
            workspace_min_mm: 80.0,
            workspace_max_mm: 750.0,
        }
    }
}

/// The whole controller parameter set: what a preset or params file holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Normal direction.
    pub force: ForceParams,
    /// Tangent direction.
    pub velocity: VelocityParams,
    /// Estimators.
    pub estimation: EstimationParams,
    /// Run sequence before tracking.
    pub sequence: SequenceParams,
    /// Free-motion controllers.
    pub motion: MotionParams,
    /// Safety stops.
    pub safety: SafetyParams,
}

impl ControllerParams {
    /// Checks every value; the first refused one is returned with its field path and reason.
    pub fn validate(&self) -> Result<(), ParamError> {
        let f = &self.force;
        check(
            "force.f_c_n",
            f.f_c_n,
            0.0,
            100.0,
            "normal force command must be in [0, 100] N",
        )?;
        check(
            "force.k_f",
            f.k_f,
            0.0,
            100.0,
            "force integral gain must be in [0, 100] 1/s",
        )?;
        check(
            "force.force_filter_hz",
            f.force_filter_hz,
            0.1,
            159.0,
            "force filter cut-off must be in [0.1, 159] Hz (gT <= 1 at 1 kHz)",
        )?;
        check(
            "force.contact_threshold_n",
            f.contact_threshold_n,
            0.1,
            50.0,
            "contact threshold must be in [0.1, 50] N",
        )?;
        check(
            "force.contact_lost_n",
            f.contact_lost_n,
            0.0,
            f.contact_threshold_n,
            "contact-lost level must be in [0, contact_threshold_n] N",
        )?;
        check(
            "force.integral_limit_n",
            f.integral_limit_n,
            0.0,
            200.0,
            "integral clamp must be in [0, 200] N",
        )?;
        let v = &self.velocity;
        check(
            "velocity.v_c_mm_s",
            v.v_c_mm_s,
            -100.0,
            100.0,
            "velocity command must be in [-100, 100] mm/s",
        )?;
        check(
            "velocity.ramp_mm_s2",
            v.ramp_mm_s2,
            0.01,
            1000.0,
            "ramp rate must be in [0.01, 1000] mm/s^2",
        )?;
        check(
            "velocity.k_v",
            v.k_v,
            0.0,
            10_000.0,
            "velocity gain must be in [0, 10000]",
        )?;
        check(
            "velocity.k_i",
            v.k_i,
            0.0,
            100_000.0,
            "velocity integral gain must be in [0, 100000]",
        )?;
        check(
            "velocity.g_dob_rad_s",
            v.g_dob_rad_s,
            0.0,
            1000.0,
            "observer gain must be in [0, 1000] rad/s (gT <= 1 at 1 kHz)",
        )?;
        check(
            "velocity.f_t_limit_n",
            v.f_t_limit_n,
            0.0,
            200.0,
            "tangent force limit must be in [0, 200] N",
        )?;
        let e = &self.estimation;
        check(
            "estimation.g_q_hz",
            e.g_q_hz,
            0.1,
            159.0,
            "joint filter cut-off must be in [0.1, 159] Hz",
        )?;
        check(
            "estimation.g_q_motion_hz",
            e.g_q_motion_hz,
            0.1,
            159.0,
            "joint filter cut-off must be in [0.1, 159] Hz",
        )?;
        check(
            "estimation.k_theta",
            e.k_theta,
            0.0,
            0.1,
            "learning parameter must be in [0, 0.1] rad/N per tick",
        )?;
        check(
            "estimation.f_bias_n",
            e.f_bias_n,
            -50.0,
            50.0,
            "tangent bias must be in [-50, 50] N",
        )?;
        check(
            "estimation.holdoff_speed_mm_s",
            e.holdoff_speed_mm_s,
            0.0,
            100.0,
            "hold-off speed must be in [0, 100] mm/s",
        )?;
        let s = &self.sequence;
        check(
            "sequence.bias_secs",
            s.bias_secs,
            0.001,
            60.0,
            "bias capture must last [0.001, 60] s",
        )?;
        check(
            "sequence.joint_speed_deg_s",
            s.joint_speed_deg_s,
            0.1,
            360.0,
            "joint speed must be in [0.1, 360] deg/s",
        )?;
        check(
            "sequence.joint_accel_deg_s2",
            s.joint_accel_deg_s2,
            0.1,
            3600.0,
            "joint acceleration must be in [0.1, 3600] deg/s^2",
        )?;
        check(
            "sequence.settle_secs",
            s.settle_secs,
            0.0,
            60.0,
            "settle time must be in [0, 60] s",
        )?;
        check(
            "sequence.approach_speed_mm_s",
            s.approach_speed_mm_s,
            0.1,
            100.0,
            "approach speed must be in [0.1, 100] mm/s",
        )?;
        check(
            "sequence.approach_accel_mm_s2",
            s.approach_accel_mm_s2,
            0.1,
            1000.0,
            "approach acceleration must be in [0.1, 1000] mm/s^2",
        )?;
        let m = &self.motion;
        check(
            "motion.joint_kp",
            m.joint_kp,
            0.0,
            1e5,
            "must be in [0, 1e5] 1/s^2",
        )?;
        check(
            "motion.joint_kd",
            m.joint_kd,
            0.0,
            1e3,
            "must be in [0, 1e3] 1/s",
        )?;
        check(
            "motion.joint_g_dob_rad_s",
            m.joint_g_dob_rad_s,
            0.0,
            1000.0,
            "must be in [0, 1000] rad/s",
        )?;
        check(
            "motion.task_kp",
            m.task_kp,
            0.0,
            1e5,
            "must be in [0, 1e5] 1/s^2",
        )?;
        check(
            "motion.task_kd",
            m.task_kd,
            0.0,
            1e3,
            "must be in [0, 1e3] 1/s",
        )?;
        check(
            "motion.brake_nm_s_rad",
            m.brake_nm_s_rad,
            0.0,
            1e3,
            "must be in [0, 1000] N m s/rad",
        )?;
        let y = &self.safety;
        check(
            "safety.velocity_limit_mm_s",
            y.velocity_limit_mm_s,
            0.1,
            1000.0,
            "velocity limit must be in [0.1, 1000] mm/s",
        )?;
        check(
            "safety.motion_velocity_limit_mm_s",
            y.motion_velocity_limit_mm_s,
            0.1,
            5000.0,
            "velocity limit must be in [0.1, 5000] mm/s",
        )?;
        check(
            "safety.workspace_min_mm",
            y.workspace_min_mm,
            0.0,
            770.0,
            "must be in [0, 770] mm",
        )?;
        check(
            "safety.workspace_max_mm",
            y.workspace_max_mm,
            y.workspace_min_mm,
            770.0,
            "must be in [workspace_min_mm, 770] mm",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_3_2_p_dob_and_valid() {
        let p = ControllerParams::default();
        p.validate().unwrap();
        assert_eq!(p.force.f_c_n, 10.0);
        assert_eq!(p.velocity.k_v, 10.0);
        assert_eq!(p.velocity.g_dob_rad_s, 200.0);
        assert_eq!(p.estimation.k_theta, 0.005);
    }

    #[test]
    fn refuses_nan_and_names_the_field() {
        let mut p = ControllerParams::default();
        p.velocity.k_v = f64::NAN;
        let e = p.validate().unwrap_err();
        assert!(matches!(
            e,
            ParamError::OutOfRange {
                field: "velocity.k_v",
                ..
            }
        ));
    }
}
