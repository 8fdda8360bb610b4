//! A validated parameter set in SI units, converted once when the set is applied, and split
//! into the gains each controller piece is built from.

use super::ControllerParams;
use crate::adapt::AdaptGains;
use crate::hybrid::HybridGains;
use crate::joint::JointGains;
use crate::monitor::MonitorLimits;
use crate::normal::NormalGains;
use crate::safety::SafetyLimits;
use crate::sequencer::SequenceTiming;
use crate::task::TaskSpaceController;
use core::f64::consts::PI;

/// What one control tick uses, in SI units (N, m, s, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SiParams {
    /// Normal force reference f_ref = f_c, N.
    pub f_ref_n: f64,
    /// Velocity command v_c, m/s.
    pub v_c_m_s: f64,
    /// Rate of the velocity-command ramp, m/s².
    pub ramp_m_s2: f64,
    /// Joint-angle filter cut-off while tracking, rad/s.
    pub g_q_rad_s: f64,
    /// Joint-angle filter cut-off in free motion, rad/s.
    pub g_q_motion_rad_s: f64,
    /// Force filter cut-off, rad/s.
    pub force_filter_rad_s: f64,
    /// Force that counts as first contact, N.
    pub contact_threshold_n: f64,
    /// Force below which the tool counts as off the workpiece, N.
    pub contact_lost_n: f64,
    /// Braking damping after a stop, N m s/rad.
    pub brake_nm_s_rad: f64,
    /// Hybrid controller gains.
    pub hybrid: HybridGains,
    /// Normal-estimator gains.
    pub normal: NormalGains,
    /// The adaptive options (the thesis's future work).
    pub adapt: AdaptGains,
    /// Joint-space controller gains.
    pub joint: JointGains,
    /// Task-space (approach) controller gains.
    pub task: TaskSpaceController,
    /// Safety limits.
    pub safety: SafetyLimits,
    /// The sensor and loop monitor's limits.
    pub monitor: MonitorLimits,
    /// The reaction to a lost contact.
    pub recovery: RecoveryGains,
    /// Timing of the run sequence.
    pub sequence: SequenceTiming,
}

/// The reaction to a lost contact while tracking, SI units (from `RecoveryParams`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecoveryGains {
    /// Whether it runs at all.
    pub enabled: bool,
    /// Time below the contact-lost force before it starts, s.
    pub delay_s: f64,
    /// Distance along the estimated normal past the last contact before it starts, m.
    pub depth_m: f64,
    /// Distance from where it started at which the search gives up, m.
    pub give_up_m: f64,
    /// Tangent speed while searching, m/s (in the commanded direction).
    pub tangent_speed_m_s: f64,
    /// Speed along the estimated normal while searching, m/s.
    pub normal_speed_m_s: f64,
    /// Rate at which θ_n turns while searching, rad/s.
    pub turn_rate_rad_s: f64,
    /// Largest task force while searching, N.
    pub force_limit_n: f64,
}

impl ControllerParams {
    /// The set in SI units (Hz to rad/s, mm to m, degrees to radians). Call on a validated set.
    pub fn to_si(&self) -> SiParams {
        let hz = 2.0 * PI;
        let (f, v, e, s, m, y) = (
            &self.force,
            &self.velocity,
            &self.estimation,
            &self.sequence,
            &self.motion,
            &self.safety,
        );
        let r = &self.recovery;
        let mo = &self.monitor;
        SiParams {
            f_ref_n: f.f_c_n,
            v_c_m_s: v.v_c_mm_s * 1e-3,
            ramp_m_s2: v.ramp_mm_s2 * 1e-3,
            g_q_rad_s: e.g_q_hz * hz,
            g_q_motion_rad_s: e.g_q_motion_hz * hz,
            force_filter_rad_s: f.force_filter_hz * hz,
            contact_threshold_n: f.contact_threshold_n,
            contact_lost_n: f.contact_lost_n,
            brake_nm_s_rad: m.brake_nm_s_rad,
            hybrid: HybridGains {
                k_f: f.k_f,
                k_v: v.k_v,
                k_i: v.k_i,
                g_dob_rad_s: v.g_dob_rad_s,
                f_t_limit_n: v.f_t_limit_n,
                f_integral_limit_n: f.integral_limit_n,
                mode: v.controller,
            },
            normal: NormalGains {
                k_theta: e.k_theta,
                f_bias_n: e.f_bias_n,
                holdoff_speed_m_s: e.holdoff_speed_mm_s * 1e-3,
                holdoff_every_tick: e.holdoff_every_tick,
                holdoff_close_speed_m_s: e.holdoff_close_speed_mm_s * 1e-3,
            },
            adapt: AdaptGains {
                k_theta_mode: e.k_theta_mode,
                f_bias_mode: e.f_bias_mode,
                g_dob_mode: v.g_dob_mode,
                k_theta_ref_force_n: e.k_theta_ref_force_n,
                k_theta_ref_speed_m_s: e.k_theta_ref_speed_mm_s * 1e-3,
                k_theta_force_exponent: e.k_theta_force_exponent,
                k_theta_speed_exponent: e.k_theta_speed_exponent,
                k_theta_max_ratio: e.k_theta_max_ratio,
                g_dob_max_rad_s: v.g_dob_max_rad_s,
                f_bias_max_ratio: e.f_bias_max_ratio,
                f_bias_filter_rad_s: e.f_bias_filter_hz * hz,
                g_dob_min_rad_s: v.g_dob_min_rad_s,
                chatter_cutoff_rad_s: v.chatter_cutoff_hz * hz,
                chatter_threshold_n: v.chatter_threshold_n,
                chatter_window_s: v.chatter_window_ms * 1e-3,
                g_dob_recover_per_s: v.g_dob_recover_per_s,
            },
            joint: JointGains {
                kp: m.joint_kp,
                kd: m.joint_kd,
                g_dob_rad_s: m.joint_g_dob_rad_s,
            },
            task: TaskSpaceController {
                kp: m.task_kp,
                kd: m.task_kd,
            },
            safety: SafetyLimits {
                velocity_m_s: y.velocity_limit_mm_s * 1e-3,
                motion_velocity_m_s: y.motion_velocity_limit_mm_s * 1e-3,
                radius_min_m: y.workspace_min_mm * 1e-3,
                radius_max_m: y.workspace_max_mm * 1e-3,
                vanish_ratio: y.vanish_ratio,
                vanish_s: y.vanish_ms * 1e-3,
            },
            monitor: MonitorLimits {
                force_range_n: mo.force_range_n,
                saturation_s: mo.saturation_ms * 1e-3,
                force_jump_n: mo.force_jump_n,
                spike_ticks: libm::round(mo.spike_ticks) as u32,
                force_stale_s: mo.force_stale_ms * 1e-3,
                encoder_stale_s: mo.encoder_stale_ms * 1e-3,
                encoder_jump_rad: mo.encoder_jump_deg.to_radians(),
                loop_gap_s: mo.loop_gap_ms * 1e-3,
            },
            recovery: RecoveryGains {
                enabled: r.enabled,
                delay_s: r.delay_ms * 1e-3,
                depth_m: r.depth_mm * 1e-3,
                give_up_m: r.give_up_mm * 1e-3,
                tangent_speed_m_s: r.tangent_speed_mm_s * 1e-3,
                normal_speed_m_s: r.normal_speed_mm_s * 1e-3,
                turn_rate_rad_s: r.turn_rate_deg_s.to_radians(),
                force_limit_n: r.force_limit_n,
            },
            sequence: SequenceTiming {
                bias_secs: s.bias_secs,
                joint_speed_rad_s: s.joint_speed_deg_s.to_radians(),
                joint_accel_rad_s2: s.joint_accel_deg_s2.to_radians(),
                settle_secs: s.settle_secs,
                approach_speed_m_s: s.approach_speed_mm_s * 1e-3,
                approach_accel_m_s2: s.approach_accel_mm_s2 * 1e-3,
            },
        }
    }
}
