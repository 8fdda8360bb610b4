//! The supervisor: sequences a run and owns every controller piece (Sections 2.2-3.2).
//!
//! Bias capture while still → joint-space move to the start pose → settle → task-space approach
//! toward the workpiece → contact detection (θ_n from (2.47)) → hybrid control and tracking.
//! Safety stops (velocity limit, non-finite value, workspace limit, singularity, no contact)
//! switch to a braking law that brings the arm to rest and record why. [`Supervisor::step`]
//! neither allocates nor panics, whatever the readings.

use crate::filter::{LowPass2, VelocityEstimator};
use crate::hybrid::{HybridController, HybridInputs, HybridOutput};
use crate::joint::JointSpaceController;
use crate::math::sqrt;
use crate::model::ArmModel;
use crate::normal::NormalEstimator;
use crate::params::ControllerParams;
use crate::task::TaskSpaceController;
use crate::trajectory::Trapezoid;
use crate::types::{DriveCommand, DriveLimits, SensorReadings, Vec2};
use core::f64::consts::PI;

/// Phase of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    /// Waiting for [`Supervisor::start`]; drives off.
    #[default]
    Idle,
    /// Holding still, averaging the force sensor to capture its bias (Section 3.2).
    BiasCapture,
    /// Joint-space move to the start pose (2.5).
    MoveToStart,
    /// Holding the start pose before the approach.
    Settle,
    /// Task-space approach toward the workpiece (2.22).
    Approach,
    /// Hybrid velocity/force control along the contour (2.35)-(2.46).
    Tracking,
    /// Stopped (safety or operator); braking to rest.
    Stopped,
}

impl Phase {
    /// Name shown to users.
    pub fn label(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::BiasCapture => "bias capture",
            Self::MoveToStart => "move to start",
            Self::Settle => "settle",
            Self::Approach => "approach",
            Self::Tracking => "tracking",
            Self::Stopped => "stopped",
        }
    }

    /// Numeric code for telemetry (the order of the variants).
    pub fn code(self) -> f64 {
        self as u8 as f64
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafetyStop {
    /// Tip speed above the set limit (Section 3.3.4).
    VelocityLimit {
        /// Measured speed, mm/s.
        speed_mm_s: f64,
        /// The limit, mm/s.
        limit_mm_s: f64,
    },
    /// A non-finite value appeared.
    NonFinite {
        /// Which signal.
        what: &'static str,
    },
    /// Tip left the allowed annulus around the base.
    Workspace {
        /// Tip distance from the base, mm.
        radius_mm: f64,
    },
    /// The arm reached a kinematic singularity.
    Singular,
    /// The approach ended without touching the workpiece.
    NoContact,
    /// The start pose is out of reach.
    Unreachable,
    /// Stopped by the operator.
    Operator,
    /// Emergency stop by the operator: drives off at once.
    Emergency,
    /// The run ended at the end of the contour (not a fault).
    EndOfContour,
}

impl core::fmt::Display for SafetyStop {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::VelocityLimit {
                speed_mm_s,
                limit_mm_s,
            } => {
                write!(
                    f,
                    "velocity limit: tip speed {speed_mm_s:.1} mm/s exceeded {limit_mm_s:.1} mm/s"
                )
            }
            Self::NonFinite { what } => write!(f, "non-finite value in {what}"),
            Self::Workspace { radius_mm } => {
                write!(f, "workspace limit: tip {radius_mm:.1} mm from the base")
            }
            Self::Singular => write!(f, "kinematic singularity"),
            Self::NoContact => write!(f, "approach ended without contact"),
            Self::Unreachable => write!(f, "start pose out of reach"),
            Self::Operator => write!(f, "stopped by operator"),
            Self::Emergency => write!(f, "emergency stop: drives off"),
            Self::EndOfContour => write!(f, "end of contour reached"),
        }
    }
}

macro_rules! telemetry {
    ($($field:ident : $unit:literal => $doc:literal,)*) => {
        /// Everything the controller knows at one tick, for plots, recordings and metrics.
        /// All values are the controller's own (measured or estimated), never the plant's truth.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct Telemetry {
            /// Phase of the run.
            pub phase: Phase,
            /// Why the run stopped, once it has.
            pub stop: Option<SafetyStop>,
            /// Drive command sent this tick.
            pub command: DriveCommand,
            $(#[doc = $doc] pub $field: f64,)*
        }

        impl Telemetry {
            /// Number of numeric signals.
            pub const LEN: usize = [$(stringify!($field)),*].len();
            /// Name and SI unit of each numeric signal, in [`Telemetry::values`] order.
            pub const SIGNALS: [(&'static str, &'static str); Self::LEN] =
                [$((stringify!($field), $unit)),*];
            /// The numeric signals in [`Telemetry::SIGNALS`] order.
            pub fn values(&self) -> [f64; Self::LEN] {
                [$(self.$field),*]
            }
        }
    };
}

telemetry! {
    time_s: "s" => "Time since the supervisor was created.",
    phase_code: "1" => "Phase as a number (Idle 0 ... Stopped 6).",
    q1_rad: "rad" => "Measured shoulder angle.",
    q2_rad: "rad" => "Measured elbow angle.",
    qd1_rad_s: "rad/s" => "Estimated shoulder velocity (3.4).",
    qd2_rad_s: "rad/s" => "Estimated elbow velocity (3.4).",
    tip_x_m: "m" => "Tip x from forward kinematics of the encoders.",
    tip_y_m: "m" => "Tip y from forward kinematics of the encoders.",
    tip_vx_m_s: "m/s" => "Tip velocity x, J q̇̂ (2.30).",
    tip_vy_m_s: "m/s" => "Tip velocity y.",
    force_x_n: "N" => "Measured force x, bias removed and filtered.",
    force_y_n: "N" => "Measured force y, bias removed and filtered.",
    force_normal_n: "N" => "Measured normal force n·F_m.",
    force_tangent_n: "N" => "Measured tangent force t·F_m.",
    f_ref_n: "N" => "Normal force reference.",
    f_n_n: "N" => "Normal force command f_n (2.35).",
    f_n_integral_n: "N" => "Integral part of f_n.",
    f_t_n: "N" => "Tangent force command f_t after saturation (2.36).",
    f_t_feedback_n: "N" => "Feedback part of f_t.",
    tangent_disturbance_n: "N" => "Tangent disturbance estimate t·F̂_dis (2.44).",
    theta_n_rad: "rad" => "Estimated contact-normal angle θ_n (2.46).",
    estimator_updating: "1" => "1 while (2.46) updates θ_n.",
    in_contact: "1" => "1 while the measured force says the tool touches the workpiece.",
    v_c_m_s: "m/s" => "Ramped velocity command.",
    v_ref_x_m_s: "m/s" => "Velocity reference x (2.38).",
    v_ref_y_m_s: "m/s" => "Velocity reference y.",
    tangent_velocity_m_s: "m/s" => "Measured tangent velocity t·ẋ.",
    velocity_error_m_s: "m/s" => "Norm of the velocity error e_v (2.37).",
    tau1_nm: "N m" => "Commanded shoulder torque.",
    tau2_nm: "N m" => "Commanded elbow torque.",
    u1: "1" => "Shoulder drive command (3.1).",
    u2: "1" => "Elbow drive command (3.2).",
}

/// SI versions of the parameters that the tick uses, derived once per applied set.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    f_ref_n: f64,
    v_c_m_s: f64,
    ramp_m_s2: f64,
    g_q_rad_s: f64,
    g_q_motion_rad_s: f64,
    force_filter_rad_s: f64,
    v_limit_m_s: f64,
    v_limit_motion_m_s: f64,
    r_min_m: f64,
    r_max_m: f64,
}

impl Derived {
    fn from(p: &ControllerParams) -> Self {
        let hz = 2.0 * PI;
        Self {
            f_ref_n: p.force.f_c_n,
            v_c_m_s: p.velocity.v_c_mm_s * 1e-3,
            ramp_m_s2: p.velocity.ramp_mm_s2 * 1e-3,
            g_q_rad_s: p.estimation.g_q_hz * hz,
            g_q_motion_rad_s: p.estimation.g_q_motion_hz * hz,
            force_filter_rad_s: p.force.force_filter_hz * hz,
            v_limit_m_s: p.safety.velocity_limit_mm_s * 1e-3,
            v_limit_motion_m_s: p.safety.motion_velocity_limit_mm_s * 1e-3,
            r_min_m: p.safety.workspace_min_mm * 1e-3,
            r_max_m: p.safety.workspace_max_mm * 1e-3,
        }
    }
}

/// Sequences a run and runs every controller piece; one [`Supervisor::step`] per control tick.
#[derive(Clone, Debug)]
pub struct Supervisor {
    params: ControllerParams,
    d: Derived,
    model: ArmModel,
    drives: DriveLimits,
    dt_secs: f64,
    tick: u64,
    phase: Phase,
    phase_tick: u64,
    stop: Option<SafetyStop>,
    bias_sum: Vec2,
    bias_count: u32,
    bias: Vec2,
    force_lpf: LowPass2,
    vel_est: VelocityEstimator,
    vel_est_started: bool,
    joint: JointSpaceController,
    task: TaskSpaceController,
    hybrid: HybridController,
    normal: NormalEstimator,
    move_q0: Vec2,
    move_dq: Vec2,
    move_profile: Trapezoid,
    approach_x0: Vec2,
    approach_dir: Vec2,
    approach_profile: Trapezoid,
    v_c_now: f64,
    tracking_start_s: Option<f64>,
}

impl Supervisor {
    /// A supervisor in [`Phase::Idle`] for a validated parameter set, the nominal arm model the
    /// controller believes in, the drives, and the control period.
    pub fn new(
        params: ControllerParams,
        model: ArmModel,
        drives: DriveLimits,
        dt_secs: f64,
    ) -> Self {
        let d = Derived::from(&params);
        let v = &params.velocity;
        let m = &params.motion;
        let e = &params.estimation;
        Self {
            params,
            d,
            model,
            drives,
            dt_secs,
            tick: 0,
            phase: Phase::Idle,
            phase_tick: 0,
            stop: None,
            bias_sum: Vec2::zeros(),
            bias_count: 0,
            bias: Vec2::zeros(),
            force_lpf: LowPass2::new(d.force_filter_rad_s, dt_secs, Vec2::zeros()),
            vel_est: VelocityEstimator::new(d.g_q_motion_rad_s, dt_secs, Vec2::zeros()),
            vel_est_started: false,
            joint: JointSpaceController::new(m.joint_kp, m.joint_kd, m.joint_g_dob_rad_s, dt_secs),
            task: TaskSpaceController {
                kp: m.task_kp,
                kd: m.task_kd,
            },
            hybrid: HybridController::new(
                params.force.k_f,
                v.k_v,
                v.k_i,
                v.g_dob_rad_s,
                v.f_t_limit_n,
                params.force.integral_limit_n,
                v.controller,
                dt_secs,
            ),
            normal: NormalEstimator::new(e.k_theta, e.f_bias_n, e.holdoff_speed_mm_s * 1e-3),
            move_q0: Vec2::zeros(),
            move_dq: Vec2::zeros(),
            move_profile: Trapezoid::new(0.0, 1.0, 1.0),
            approach_x0: Vec2::zeros(),
            approach_dir: Vec2::zeros(),
            approach_profile: Trapezoid::new(0.0, 1.0, 1.0),
            v_c_now: 0.0,
            tracking_start_s: None,
        }
    }

    /// Starts the sequence (bias capture first). Does nothing unless idle.
    pub fn start(&mut self) {
        if self.phase == Phase::Idle {
            self.enter(Phase::BiasCapture);
        }
    }

    /// Operator stop: brake to rest.
    pub fn stop(&mut self) {
        if self.phase != Phase::Stopped {
            self.stop = Some(SafetyStop::Operator);
            self.enter(Phase::Stopped);
        }
    }

    /// Ends the run normally (the end of the contour): brake to rest, reason
    /// [`SafetyStop::EndOfContour`].
    pub fn finish(&mut self) {
        if self.phase != Phase::Stopped {
            self.stop = Some(SafetyStop::EndOfContour);
            self.enter(Phase::Stopped);
        }
    }

    /// Emergency stop: drives off from this tick on (no braking torque), whatever the phase.
    pub fn emergency_stop(&mut self) {
        self.stop = Some(SafetyStop::Emergency);
        self.enter(Phase::Stopped);
    }

    /// Applies a whole, already validated parameter set at this tick boundary. Gains take effect
    /// bumplessly; the sequence's geometry applies from the next run.
    pub fn apply_params(&mut self, params: &ControllerParams) {
        self.params = *params;
        self.d = Derived::from(params);
        let v = &params.velocity;
        let e = &params.estimation;
        self.hybrid
            .set_gains(params.force.k_f, v.k_v, v.k_i, v.g_dob_rad_s, v.controller);
        self.hybrid.f_t_limit_n = v.f_t_limit_n;
        self.hybrid.f_integral_limit_n = params.force.integral_limit_n;
        self.normal.k_theta = e.k_theta;
        self.normal.f_bias_n = e.f_bias_n;
        self.normal.holdoff_speed_m_s = e.holdoff_speed_mm_s * 1e-3;
        self.force_lpf
            .set_cutoff(self.d.force_filter_rad_s, self.dt_secs);
        let g = if self.phase == Phase::Tracking {
            self.d.g_q_rad_s
        } else {
            self.d.g_q_motion_rad_s
        };
        self.vel_est.set_cutoff(g, self.dt_secs);
        self.joint.kp = params.motion.joint_kp;
        self.joint.kd = params.motion.joint_kd;
        self.task = TaskSpaceController {
            kp: params.motion.task_kp,
            kd: params.motion.task_kd,
        };
    }

    /// The parameter set in force.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Why the run stopped, if it has.
    pub fn safety_stop(&self) -> Option<SafetyStop> {
        self.stop
    }

    /// Time at which tracking began, s.
    pub fn tracking_start_s(&self) -> Option<f64> {
        self.tracking_start_s
    }

    /// The captured force-sensor bias, N.
    pub fn force_bias(&self) -> Vec2 {
        self.bias
    }

    fn enter(&mut self, phase: Phase) {
        self.phase = phase;
        self.phase_tick = self.tick;
    }

    fn fail(&mut self, why: SafetyStop) {
        if self.stop.is_none() {
            self.stop = Some(why);
        }
        self.enter(Phase::Stopped);
    }

    fn phase_secs(&self) -> f64 {
        (self.tick - self.phase_tick) as f64 * self.dt_secs
    }

    /// One control tick: takes the sensors' readings, returns the drive command and telemetry.
    pub fn step(&mut self, s: &SensorReadings) -> Telemetry {
        let time_s = self.tick as f64 * self.dt_secs;
        let finite = s
            .q_rad
            .iter()
            .chain(s.force_n.iter())
            .all(|v| v.is_finite());
        let q = if finite { s.q_rad } else { [0.0; 2] };
        let qv = Vec2::new(q[0], q[1]);
        let raw_f = if finite {
            Vec2::new(s.force_n[0], s.force_n[1])
        } else {
            Vec2::zeros()
        };
        if !finite && self.phase != Phase::Idle {
            self.fail(SafetyStop::NonFinite {
                what: "sensor readings",
            });
        }
        if !self.vel_est_started {
            self.vel_est.reset(qv);
            self.vel_est_started = true;
        }
        let qd = self.vel_est.step(qv);
        let force = self.force_lpf.step(raw_f - self.bias);
        let terms = self.model.terms(&q, &[qd.x, qd.y]);
        let j = terms.jacobian;
        let xd = j * qd;
        let tip = terms.tip;
        let speed = xd.norm();
        let radius = tip.norm();

        let mut tel = Telemetry {
            time_s,
            q1_rad: q[0],
            q2_rad: q[1],
            qd1_rad_s: qd.x,
            qd2_rad_s: qd.y,
            tip_x_m: tip.x,
            tip_y_m: tip.y,
            tip_vx_m_s: xd.x,
            tip_vy_m_s: xd.y,
            force_x_n: force.x,
            force_y_n: force.y,
            f_ref_n: self.d.f_ref_n,
            theta_n_rad: self.normal.theta_n_rad(),
            ..Telemetry::default()
        };

        // Safety checks that apply whenever the drives are on.
        if matches!(
            self.phase,
            Phase::MoveToStart | Phase::Settle | Phase::Approach | Phase::Tracking
        ) {
            let limit = if self.phase == Phase::Tracking {
                self.d.v_limit_m_s
            } else {
                self.d.v_limit_motion_m_s
            };
            if !speed.is_finite() {
                self.fail(SafetyStop::NonFinite {
                    what: "tip velocity",
                });
            } else if speed > limit {
                self.fail(SafetyStop::VelocityLimit {
                    speed_mm_s: speed * 1e3,
                    limit_mm_s: limit * 1e3,
                });
            } else if radius < self.d.r_min_m || radius > self.d.r_max_m {
                self.fail(SafetyStop::Workspace {
                    radius_mm: radius * 1e3,
                });
            }
        }

        let mut tau = Vec2::zeros();
        match self.phase {
            Phase::Idle => {}
            Phase::BiasCapture => {
                // Drives off, arm still and out of contact: average the raw readings.
                self.bias_sum += raw_f;
                self.bias_count += 1;
                if self.phase_secs() + self.dt_secs >= self.params.sequence.bias_secs {
                    self.bias = self.bias_sum / f64::from(self.bias_count.max(1));
                    self.force_lpf.state = Vec2::zeros();
                    self.begin_move(&q, &qd);
                }
            }
            Phase::MoveToStart => {
                let p = self.move_profile.sample(self.phase_secs());
                let q_ref = self.move_q0 + self.move_dq * p.pos;
                let out = self.joint.step(
                    &self.model,
                    &q,
                    &qd,
                    &q_ref,
                    &(self.move_dq * p.vel),
                    &(self.move_dq * p.acc),
                );
                tau = out.tau_nm;
                if self.phase_secs() >= self.move_profile.duration_secs() {
                    self.enter(Phase::Settle);
                }
            }
            Phase::Settle => {
                let q_ref =
                    self.move_q0 + self.move_dq * self.move_profile.sample(f64::INFINITY).pos;
                let out =
                    self.joint
                        .step(&self.model, &q, &qd, &q_ref, &Vec2::zeros(), &Vec2::zeros());
                tau = out.tau_nm;
                if self.phase_secs() >= self.params.sequence.settle_secs {
                    self.begin_approach(&tip);
                }
            }
            Phase::Approach => {
                if force.norm() > self.params.force.contact_threshold_n {
                    self.begin_tracking(&q, &xd, &force, time_s);
                } else {
                    let p = self.approach_profile.sample(self.phase_secs());
                    let x_ref = self.approach_x0 + self.approach_dir * p.pos;
                    match self.task.step(
                        &self.model,
                        &q,
                        &qd,
                        &x_ref,
                        &(self.approach_dir * p.vel),
                        &(self.approach_dir * p.acc),
                    ) {
                        Some(out) => tau = out.tau_nm,
                        None => self.fail(SafetyStop::Singular),
                    }
                    if self.phase_secs() > self.approach_profile.duration_secs() + 2.0 {
                        self.fail(SafetyStop::NoContact);
                    }
                }
            }
            Phase::Tracking => {}
            Phase::Stopped => {}
        }

        if self.phase == Phase::Tracking {
            // Velocity-command ramp (footnote 1).
            let target = self.d.v_c_m_s;
            let step = self.d.ramp_m_s2 * self.dt_secs;
            let prev = self.v_c_now;
            self.v_c_now = if (target - prev).abs() <= step {
                target
            } else {
                prev + step * crate::math::sgn(target - prev)
            };
            let v_c_dot = (self.v_c_now - prev) / self.dt_secs;
            let in_contact = force.norm() > self.params.force.contact_lost_n;
            let est = self.normal.step(&force, self.v_c_now, &xd, in_contact);
            let inp = HybridInputs {
                q_rad: q,
                qd_rad_s: qd,
                force_n: force,
                theta_n_rad: est.theta_n_rad,
                f_ref_n: self.d.f_ref_n,
                v_c_m_s: self.v_c_now,
                v_c_dot_m_s2: v_c_dot,
            };
            match ArmModel::task_inertia_from(&terms) {
                Some(lambda) => {
                    let out = self.hybrid.step_with(&j, &lambda, &inp);
                    tau = out.tau_nm;
                    fill_hybrid(&mut tel, &out);
                }
                None => self.fail(SafetyStop::Singular),
            }
            tel.theta_n_rad = est.theta_n_rad;
            tel.estimator_updating = f64::from(u8::from(est.updating));
            tel.in_contact = f64::from(u8::from(in_contact));
            tel.v_c_m_s = self.v_c_now;
        }
        if self.phase == Phase::Stopped {
            tau = if self.stop == Some(SafetyStop::Emergency) {
                Vec2::zeros()
            } else {
                -qd * self.params.motion.brake_nm_s_rad
            };
        }
        if !(tau.x.is_finite() && tau.y.is_finite()) {
            self.fail(SafetyStop::NonFinite {
                what: "joint torques",
            });
            tau = Vec2::zeros();
        }
        let command = if self.phase == Phase::Idle {
            DriveCommand::default()
        } else {
            self.drives.command_for([tau.x, tau.y])
        };
        tel.tau1_nm = tau.x;
        tel.tau2_nm = tau.y;
        tel.u1 = command.u[0];
        tel.u2 = command.u[1];
        tel.command = command;
        tel.phase = self.phase;
        tel.phase_code = self.phase.code();
        tel.stop = self.stop;
        self.tick += 1;
        tel
    }

    fn begin_move(&mut self, q: &[f64; 2], qd: &Vec2) {
        let seq = &self.params.sequence;
        let goal_tip = Vec2::new(seq.start_tip_mm[0], seq.start_tip_mm[1]) * 1e-3;
        let Some(goal) = self.model.inverse_kinematics(&goal_tip, seq.elbow_sign) else {
            self.fail(SafetyStop::Unreachable);
            return;
        };
        self.move_q0 = Vec2::new(q[0], q[1]);
        let dq = Vec2::new(goal[0], goal[1]) - self.move_q0;
        // One normalised profile for both joints so they arrive together.
        let span = dq.x.abs().max(dq.y.abs()).max(1e-9);
        self.move_dq = dq / span;
        self.move_profile = Trapezoid::new(
            span,
            seq.joint_speed_deg_s.to_radians(),
            seq.joint_accel_deg_s2.to_radians(),
        );
        self.joint.reset(&self.model, q, qd);
        self.enter(Phase::MoveToStart);
    }

    fn begin_approach(&mut self, tip: &Vec2) {
        let seq = &self.params.sequence;
        let target = Vec2::new(seq.approach_target_mm[0], seq.approach_target_mm[1]) * 1e-3;
        let delta = target - tip;
        let dist = delta.norm();
        self.approach_x0 = *tip;
        self.approach_dir = if dist > 0.0 {
            delta / dist
        } else {
            Vec2::zeros()
        };
        self.approach_profile = Trapezoid::new(
            dist,
            seq.approach_speed_mm_s * 1e-3,
            seq.approach_accel_mm_s2 * 1e-3,
        );
        self.vel_est
            .set_cutoff(self.d.g_q_motion_rad_s, self.dt_secs);
        self.enter(Phase::Approach);
    }

    fn begin_tracking(&mut self, q: &[f64; 2], xd: &Vec2, force: &Vec2, time_s: f64) {
        self.normal.initialise(force); // (2.47)
        let lambda = self
            .model
            .task_inertia(q)
            .unwrap_or_else(nalgebra::Matrix2::identity);
        self.hybrid.reset(&lambda, xd);
        self.vel_est.set_cutoff(self.d.g_q_rad_s, self.dt_secs);
        self.v_c_now = 0.0;
        self.tracking_start_s = Some(time_s);
        self.enter(Phase::Tracking);
    }
}

fn fill_hybrid(tel: &mut Telemetry, out: &HybridOutput) {
    tel.force_normal_n = out.force_normal_n;
    tel.force_tangent_n = out.force_tangent_n;
    tel.f_n_n = out.f_n;
    tel.f_n_integral_n = out.f_n_integral;
    tel.f_t_n = out.f_t;
    tel.f_t_feedback_n = out.f_t_feedback;
    tel.tangent_disturbance_n = out.f_t_disturbance;
    tel.v_ref_x_m_s = out.v_ref_m_s.x;
    tel.v_ref_y_m_s = out.v_ref_m_s.y;
    tel.tangent_velocity_m_s = out.tangent_velocity_m_s;
    tel.velocity_error_m_s = sqrt(out.e_v_m_s.x * out.e_v_m_s.x + out.e_v_m_s.y * out.e_v_m_s.y);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever the readings (NaN, infinities, huge or tiny values), a step returns finite drive
    /// commands within the drives' range, and a non-finite reading stops the run with a reason.
    #[test]
    fn no_panic_and_finite_commands_on_any_input() {
        let mut params = ControllerParams::default();
        params.sequence.bias_secs = 0.002;
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            0.0,
            1e-300,
            3.0,
        ];
        let mut k = 0usize;
        for start in 0..4 {
            let mut sup =
                Supervisor::new(params, ArmModel::default(), DriveLimits::default(), 1e-3);
            sup.start();
            for i in 0..400 {
                k = k
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let pick = |j: usize| specials[(k >> (8 * j)) % specials.len()];
                let r = if i < 100 * start {
                    SensorReadings {
                        q_rad: [0.5, 2.0],
                        force_n: [0.1, 0.2],
                    }
                } else {
                    SensorReadings {
                        q_rad: [pick(1), pick(2)],
                        force_n: [pick(3), pick(4)],
                    }
                };
                let t = sup.step(&r);
                assert!(t.command.u.iter().all(|u| u.is_finite() && u.abs() <= 0.85));
            }
            assert_eq!(sup.phase(), Phase::Stopped);
            assert!(sup.safety_stop().is_some());
        }
    }

    #[test]
    fn idle_supervisor_sends_nothing() {
        let mut sup = Supervisor::new(
            ControllerParams::default(),
            ArmModel::default(),
            DriveLimits::default(),
            1e-3,
        );
        let t = sup.step(&SensorReadings {
            q_rad: [0.5, 2.0],
            force_n: [1.0, 1.0],
        });
        assert_eq!(t.command, DriveCommand::default());
        assert_eq!(t.phase, Phase::Idle);
    }
}
