//! What the controller reports at every tick.

use crate::phase::{Phase, StopReason};
use crate::types::DriveCommand;

/// Everything the controller knows at one tick, for plots, recordings and metrics. All values
/// are the controller's own (measured or estimated), never the plant's truth. SI units.
///
/// The list of signals with names, units and plot groups (the CSV header, the window's plots,
/// the Rerun series) is one table in `contourlab-sim` (`sim::signals`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Telemetry {
    /// Time since the supervisor was created, s.
    pub time_s: f64,
    /// Phase of the run after this tick.
    pub phase: Phase,
    /// Why the run stopped, once it has.
    pub stop: Option<StopReason>,
    /// Drive command sent this tick (3.1)-(3.2).
    pub command: DriveCommand,
    /// Measured shoulder angle, rad.
    pub q1_rad: f64,
    /// Measured elbow angle, rad.
    pub q2_rad: f64,
    /// Estimated shoulder velocity (3.4), rad/s.
    pub qd1_rad_s: f64,
    /// Estimated elbow velocity (3.4), rad/s.
    pub qd2_rad_s: f64,
    /// Tip x from forward kinematics of the encoders, m.
    pub tip_x_m: f64,
    /// Tip y from forward kinematics of the encoders, m.
    pub tip_y_m: f64,
    /// Tip velocity x, J q̇̂ (2.30), m/s.
    pub tip_vx_m_s: f64,
    /// Tip velocity y, m/s.
    pub tip_vy_m_s: f64,
    /// Measured force x, bias removed and filtered, N.
    pub force_x_n: f64,
    /// Measured force y, bias removed and filtered, N.
    pub force_y_n: f64,
    /// Measured normal force n·F_m, N.
    pub force_normal_n: f64,
    /// Measured tangent force t·F_m, N.
    pub force_tangent_n: f64,
    /// Normal force reference, N.
    pub f_ref_n: f64,
    /// Normal force command f_n (2.35), N.
    pub f_n_n: f64,
    /// Integral part of f_n, N.
    pub f_n_integral_n: f64,
    /// Tangent force command f_t after saturation (2.36), N.
    pub f_t_n: f64,
    /// Feedback part of f_t, N.
    pub f_t_feedback_n: f64,
    /// Tangent disturbance estimate t·F̂_dis (2.44), N.
    pub tangent_disturbance_n: f64,
    /// Estimated contact-normal angle θ_n (2.46), rad.
    pub theta_n_rad: f64,
    /// Whether (2.46) updated θ_n at this tick.
    pub estimator_updating: bool,
    /// Whether the measured force says the tool touches the workpiece.
    pub in_contact: bool,
    /// Whether the sensor monitor rejected this tick's force reading as a spike (the last
    /// accepted one was used).
    pub force_rejected: bool,
    /// Control ticks missed before this one (the drives held the last command over them).
    pub missed_ticks: u32,
    /// Whether the contact-loss reaction is searching for the surface (`[recovery]`).
    pub recovering: bool,
    /// Ramped velocity command, m/s.
    pub v_c_m_s: f64,
    /// The velocity command the ramp heads for (the set's v_c), m/s: the ramp is done when
    /// `v_c_m_s` equals it.
    pub v_c_target_m_s: f64,
    /// Velocity reference x (2.38), m/s.
    pub v_ref_x_m_s: f64,
    /// Velocity reference y (2.38), m/s.
    pub v_ref_y_m_s: f64,
    /// Measured tangent velocity t·ẋ, m/s.
    pub tangent_velocity_m_s: f64,
    /// Norm of the velocity error e_v (2.37), m/s.
    pub velocity_error_m_s: f64,
    /// Commanded shoulder torque, N m.
    pub tau1_nm: f64,
    /// Commanded elbow torque, N m.
    pub tau2_nm: f64,
    /// K_θ in force (the set's, or the adaptive schedule's), rad/N per tick.
    pub k_theta: f64,
    /// f_bias in force (the set's, or the adaptive estimate), N.
    pub f_bias_n: f64,
    /// g_DOB in force (the set's, or the chatter-adaptive observer's), rad/s.
    pub g_dob_rad_s: f64,
    /// The chatter detector's RMS of the high-passed disturbance estimate, N (0 unless the
    /// chatter-adaptive observer runs).
    pub chatter_rms_n: f64,
    /// Whether the estimator's motion gate (the hold-off of (2.46)) is open.
    pub estimator_gate_open: bool,
    /// The saturation of f_t in force (2.36), N.
    pub f_t_limit_n: f64,
}
