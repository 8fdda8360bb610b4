//! The supervisor: sequences a run and owns every controller piece (Sections 2.2-3.2).
//!
//! Bias capture while still → joint-space move to the start pose → settle → task-space approach
//! toward the workpiece → contact detection (θ_n from (2.47)) → hybrid control and tracking.
//! Safety stops switch to a braking law that brings the arm to rest and record why.
//!
//! One [`Supervisor::step`] reads top to bottom: measure → check safety → the phase's law →
//! drive command. It neither allocates nor panics, whatever the readings.

use crate::adapt::{BiasEstimator, ChatterDob, DobMode, GainMode, KThetaSchedule};
use crate::filter::{LowPass2, VelocityEstimator};
use crate::hybrid::{HybridController, HybridInputs, HybridOutput};
use crate::joint::JointSpaceController;
use crate::math::{sgn, sqrt};
use crate::model::{ArmModel, ArmTerms};
use crate::monitor::{MonitorCounts, SensorMonitor};
use crate::normal::NormalEstimator;
use crate::params::{ControllerParams, SiParams, TangentController};
use crate::phase::{Phase, StopReason};
use crate::safety::{self, VanishWatch};
use crate::sequencer::{Fixture, Sequencer};
use crate::task::TaskSpaceController;
use crate::telemetry::Telemetry;
use crate::types::{DriveCommand, DriveLimits, SensorReadings, Vec2};

mod recovery;

/// What one tick measured, computed once at its start.
#[derive(Clone, Copy, Debug)]
struct Measurement {
    /// Whether every reading was finite (non-finite readings are replaced by the last good
    /// ones).
    finite: bool,
    /// What the sensor monitor found wrong, if anything.
    fault: Option<StopReason>,
    /// Control ticks missed before this one.
    missed_ticks: u32,
    /// Whether the force reading was rejected as a spike.
    force_rejected: bool,
    q: [f64; 2],
    qd: Vec2,
    /// Raw force reading (bias included), N.
    raw_force: Vec2,
    /// Bias removed and filtered, N.
    force: Vec2,
    terms: ArmTerms,
    /// Tip velocity J q̇̂, m/s.
    xd: Vec2,
}

/// The force-sensor bias captured while the arm is still (Section 3.2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct BiasCapture {
    sum: Vec2,
    count: u32,
    bias: Vec2,
}

/// Sequences a run and runs every controller piece; one [`Supervisor::step`] per control tick.
#[derive(Clone, Debug)]
pub struct Supervisor {
    params: ControllerParams,
    si: SiParams,
    model: ArmModel,
    drives: DriveLimits,
    dt_secs: f64,
    tick: u64,
    phase: Phase,
    phase_tick: u64,
    stop: Option<StopReason>,
    bias: BiasCapture,
    force_lpf: LowPass2,
    vel_est: VelocityEstimator,
    vel_est_started: bool,
    sequencer: Sequencer,
    joint: JointSpaceController,
    task: TaskSpaceController,
    hybrid: HybridController,
    normal: NormalEstimator,
    v_c_now: f64,
    tracking_start_s: Option<f64>,
    /// The contact-loss reaction's state (`[recovery]`).
    recovery: RecoveryState,
    /// The sensor and loop monitor.
    monitor: SensorMonitor,
    /// Ticks in a row a stopped arm has been under [`HOLD_SPEED_M_S`].
    rest_ticks: u32,
    /// Whether a stopped arm is at rest with its drives quiet ([`Supervisor::brake`]).
    resting: bool,
    /// The force-vanish stop's watch while tracking.
    vanish: VanishWatch,
    /// The adaptive K_θ schedule (`estimation.k_theta_mode`).
    k_theta_schedule: KThetaSchedule,
    /// The adaptive f_bias (`estimation.f_bias_mode`).
    bias_estimate: BiasEstimator,
    /// The chatter-adaptive observer (`velocity.g_dob_mode`).
    chatter: ChatterDob,
}

/// Tip speed (the controller's own estimate) under which a stopped arm counts as coming to
/// rest, m/s (1 mm/s; the estimate's noise at rest is about 0.3 mm/s).
pub const HOLD_SPEED_M_S: f64 = 1e-3;
/// Ticks in a row under [`HOLD_SPEED_M_S`] after which the brake lets go (100 ms).
pub const HOLD_TICKS: u32 = 100;
/// Tip speed above which an arm at rest is braked again, m/s (5 mm/s: moved by a push, not
/// by the estimate's noise).
pub const HOLD_RELEASE_SPEED_M_S: f64 = 5e-3;

/// Where the contact-loss reaction stands.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RecoveryState {
    /// Time the force has been below the contact-lost level while tracking, s.
    lost_s: f64,
    /// Tip position at the last tick in contact, m.
    last_contact_tip: Vec2,
    /// Whether the search for the surface runs.
    searching: bool,
    /// Time searching, s.
    search_s: f64,
    /// Tip position where the search started, m.
    search_start_tip: Vec2,
}

impl Supervisor {
    /// A supervisor in [`Phase::Idle`] for a validated parameter set, the workpiece's fixture,
    /// the nominal arm model the controller believes in, the drives, and the control period.
    pub fn new(
        params: &ControllerParams,
        fixture: &Fixture,
        model: ArmModel,
        drives: DriveLimits,
        dt_secs: f64,
    ) -> Self {
        let si = params.to_si();
        Self {
            params: *params,
            si,
            model,
            drives,
            dt_secs,
            tick: 0,
            phase: Phase::Idle,
            phase_tick: 0,
            stop: None,
            bias: BiasCapture::default(),
            force_lpf: LowPass2::new(si.force_filter_rad_s, dt_secs, Vec2::zeros()),
            vel_est: VelocityEstimator::new(si.g_q_motion_rad_s, dt_secs, Vec2::zeros()),
            vel_est_started: false,
            sequencer: Sequencer::new(fixture),
            joint: JointSpaceController::new(&si.joint, dt_secs),
            task: si.task,
            hybrid: HybridController::new(&si.hybrid, dt_secs),
            normal: NormalEstimator::new(&si.normal),
            k_theta_schedule: KThetaSchedule::new(si.normal.k_theta),
            bias_estimate: BiasEstimator::new(si.normal.f_bias_n),
            chatter: ChatterDob::new(si.hybrid.g_dob_rad_s),
            v_c_now: 0.0,
            tracking_start_s: None,
            recovery: RecoveryState::default(),
            monitor: SensorMonitor::default(),
            rest_ticks: 0,
            resting: false,
            vanish: VanishWatch::default(),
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
        self.end(StopReason::Operator);
    }

    /// Ends the run normally at the end of the contour: brake to rest, reason
    /// [`StopReason::EndOfContour`].
    pub fn finish(&mut self) {
        self.end(StopReason::EndOfContour);
    }

    /// Emergency stop: drives off from this tick on (no braking torque), whatever the phase.
    pub fn emergency_stop(&mut self) {
        self.stop = Some(StopReason::Emergency);
        self.enter(Phase::Stopped);
    }

    /// Applies a whole, already validated parameter set at this tick boundary. Gains take effect
    /// bumplessly; the sequence's geometry and the free-motion observer apply from the next
    /// move.
    pub fn apply_params(&mut self, params: &ControllerParams) {
        self.params = *params;
        self.si = params.to_si();
        let si = &self.si;
        self.hybrid.set_gains(&si.hybrid);
        self.normal.gains = si.normal;
        // An adapted gain stays where it was adapted to (bumpless); fixed, it is the set's.
        if si.adapt.k_theta_mode == GainMode::Adaptive {
            self.normal.gains.k_theta = self.k_theta_schedule.k_theta();
        }
        if si.adapt.f_bias_mode == GainMode::Adaptive {
            self.normal.gains.f_bias_n = self.bias_estimate.f_bias_n();
        }
        if si.adapt.g_dob_mode == DobMode::ChatterAdaptive {
            self.hybrid.set_dob_gain(self.chatter.g_dob_rad_s());
        }
        self.force_lpf
            .set_cutoff(si.force_filter_rad_s, self.dt_secs);
        let g_q = if self.phase == Phase::Tracking {
            si.g_q_rad_s
        } else {
            si.g_q_motion_rad_s
        };
        self.vel_est.set_cutoff(g_q, self.dt_secs);
        self.joint.set_gains(&si.joint);
        self.task = si.task;
    }

    /// The parameter set in force.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The fixture of the run.
    pub fn fixture(&self) -> &Fixture {
        self.sequencer.fixture()
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Why the run stopped, if it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }

    /// Time at which tracking began, s.
    pub fn tracking_start_s(&self) -> Option<f64> {
        self.tracking_start_s
    }

    /// What the sensor and loop monitor rode through so far.
    pub fn monitor_counts(&self) -> MonitorCounts {
        self.monitor.counts()
    }

    /// The captured force-sensor bias, N.
    pub fn force_bias(&self) -> Vec2 {
        self.bias.bias
    }

    /// One control tick: takes the sensors' readings, returns the drive command and telemetry.
    pub fn step(&mut self, readings: &SensorReadings) -> Telemetry {
        let m = self.measure(readings);
        // Ticks the loop missed: the supervisor's clock keeps the plant's time.
        self.tick += u64::from(m.missed_ticks);
        let time_s = self.tick as f64 * self.dt_secs;
        if let Some(why) = m.fault.filter(|_| self.phase != Phase::Idle) {
            self.fail(why);
        }
        if let Some(why) = safety::check(
            self.phase,
            m.finite,
            m.xd.norm(),
            m.terms.tip.norm(),
            &self.si.safety,
        ) {
            self.fail(why);
        }
        self.watch_vanish(&m);
        let mut tel = self.measured(time_s, &m);
        let tau = match self.phase {
            Phase::Idle => Vec2::zeros(),
            Phase::BiasCapture => self.capture_bias(&m),
            Phase::MoveToStart => self.move_to_start(&m),
            Phase::Settle => self.settle(&m),
            Phase::Approach => self.approach(&m, time_s, &mut tel),
            Phase::Tracking => self.track(&m, &mut tel),
            Phase::Stopped => self.brake(&m),
        };
        self.drive(tau, tel)
    }

    /// The force-vanish stop ([`VanishWatch`]) while tracking, not while the contact-loss
    /// search runs (the force is gone by then); the normal force along the held θ_n. The
    /// approach's readings go in as history, so that the first ticks of tracking have it.
    fn watch_vanish(&mut self, m: &Measurement) {
        let tracking = self.phase == Phase::Tracking && !self.recovery.searching;
        if !tracking && self.phase != Phase::Approach {
            self.vanish = VanishWatch::default();
            return;
        }
        let n = self.normal.normal();
        let raw_n = n.dot(&(m.raw_force - self.bias.bias));
        let floor_n = self.si.contact_threshold_n;
        if let Some(why) = self.vanish.step(
            raw_n,
            n.dot(&m.force),
            floor_n,
            self.dt_secs,
            tracking,
            &self.si.safety,
        ) {
            self.fail(why);
        }
    }

    /// Readings through the monitor ([`crate::monitor`]), then joint angles, velocity estimate
    /// (3.3)-(3.4), bias-free filtered force (3.5) and the arm's terms at this state.
    fn measure(&mut self, s: &SensorReadings) -> Measurement {
        let finite = s
            .q_rad
            .iter()
            .chain(s.force_n.iter())
            .all(|v| v.is_finite());
        let c = self.monitor.check(s, &self.si.monitor, self.dt_secs);
        let q = c.q_rad;
        let qv = Vec2::new(q[0], q[1]);
        let raw_force = Vec2::new(c.force_n[0], c.force_n[1]);
        if !self.vel_est_started || c.encoder_jumped {
            // First reading, or counts lost: the estimate restarts where the encoders now are
            // (a jump differentiated would kick the brake).
            self.vel_est.reset(qv);
            self.vel_est_started = true;
        } else if c.missed_ticks > 0 {
            // Ticks the loop missed: the filters advance over the gap, the joint angles
            // interpolated between the last reading and this one.
            let prev = Vec2::new(c.prev_q_rad[0], c.prev_q_rad[1]);
            let n = f64::from(c.missed_ticks + 1);
            for k in 1..=c.missed_ticks {
                self.vel_est.step(prev + (qv - prev) * (f64::from(k) / n));
                self.force_lpf.step(raw_force - self.bias.bias);
            }
        }
        let qd = self.vel_est.step(qv);
        let force = self.force_lpf.step(raw_force - self.bias.bias);
        let terms = self.model.terms(&q, &[qd.x, qd.y]);
        let xd = terms.jacobian * qd;
        Measurement {
            finite,
            fault: c.fault,
            missed_ticks: c.missed_ticks,
            force_rejected: c.force_rejected,
            q,
            qd,
            raw_force,
            force,
            terms,
            xd,
        }
    }

    /// The telemetry every phase reports: what was measured, the reference, the held θ_n.
    fn measured(&self, time_s: f64, m: &Measurement) -> Telemetry {
        Telemetry {
            time_s,
            q1_rad: m.q[0],
            q2_rad: m.q[1],
            qd1_rad_s: m.qd.x,
            qd2_rad_s: m.qd.y,
            tip_x_m: m.terms.tip.x,
            tip_y_m: m.terms.tip.y,
            tip_vx_m_s: m.xd.x,
            tip_vy_m_s: m.xd.y,
            force_x_n: m.force.x,
            force_y_n: m.force.y,
            f_ref_n: self.si.f_ref_n,
            v_c_target_m_s: self.si.v_c_m_s,
            theta_n_rad: self.normal.theta_n_rad(),
            force_rejected: m.force_rejected,
            missed_ticks: m.missed_ticks,
            ..Telemetry::default()
        }
    }

    /// Drives off, arm still and out of contact: average the raw readings, then plan the move.
    fn capture_bias(&mut self, m: &Measurement) -> Vec2 {
        self.bias.sum += m.raw_force;
        self.bias.count += 1;
        if self.phase_secs() + self.dt_secs < self.si.sequence.bias_secs {
            return Vec2::zeros();
        }
        self.bias.bias = self.bias.sum / f64::from(self.bias.count.max(1));
        self.force_lpf.state = Vec2::zeros();
        match self
            .sequencer
            .plan_move(&self.model, &m.q, &self.si.sequence)
        {
            Ok(()) => {
                self.joint.reset(&self.model, &m.q, &m.qd);
                self.enter(Phase::MoveToStart);
                Vec2::zeros()
            }
            Err(why) => {
                self.fail(why);
                self.brake(m)
            }
        }
    }

    /// Joint-space move to the start pose (2.5), (2.15).
    fn move_to_start(&mut self, m: &Measurement) -> Vec2 {
        let t = self.phase_secs();
        let r = self.sequencer.move_reference(t);
        let out = self
            .joint
            .step(&self.model, &m.q, &m.qd, &r.pos, &r.vel, &r.acc);
        if t >= self.sequencer.move_duration_secs() {
            self.enter(Phase::Settle);
        }
        out.tau_nm
    }

    /// Holds the start pose, then plans the approach from where the tip is.
    fn settle(&mut self, m: &Measurement) -> Vec2 {
        let q_ref = self.sequencer.start_pose();
        let zero = Vec2::zeros();
        let out = self
            .joint
            .step(&self.model, &m.q, &m.qd, &q_ref, &zero, &zero);
        if self.phase_secs() >= self.si.sequence.settle_secs {
            self.sequencer
                .plan_approach(&m.terms.tip, &self.si.sequence);
            self.vel_est
                .set_cutoff(self.si.g_q_motion_rad_s, self.dt_secs);
            self.enter(Phase::Approach);
        }
        out.tau_nm
    }

    /// Task-space approach (2.22), (2.27) until the force says contact; tracking starts in the
    /// tick that detects it.
    fn approach(&mut self, m: &Measurement, time_s: f64, tel: &mut Telemetry) -> Vec2 {
        if m.force.norm() > self.si.contact_threshold_n {
            self.begin_tracking(m, time_s);
            return self.track(m, tel);
        }
        let t = self.phase_secs();
        let r = self.sequencer.approach_reference(t);
        let Some(out) = self
            .task
            .step(&self.model, &m.q, &m.qd, &r.pos, &r.vel, &r.acc)
        else {
            self.fail(StopReason::Singular);
            return self.brake(m);
        };
        if self.sequencer.approach_timed_out(t) {
            self.fail(StopReason::NoContact);
            return self.brake(m);
        }
        out.tau_nm
    }

    /// First contact: θ_n from (2.47), integrals and observer restarted, the tracking cut-off
    /// of the velocity estimate, the velocity command ramping from zero.
    fn begin_tracking(&mut self, m: &Measurement, time_s: f64) {
        self.normal.initialise(&m.force);
        let lambda = self
            .model
            .task_inertia(&m.q)
            .unwrap_or_else(nalgebra::Matrix2::identity);
        // The adaptive options start from the set's gains at every first contact.
        self.k_theta_schedule.reset(self.si.normal.k_theta);
        self.bias_estimate = BiasEstimator::new(self.si.normal.f_bias_n);
        self.chatter = ChatterDob::new(self.si.hybrid.g_dob_rad_s);
        self.normal.gains = self.si.normal;
        self.hybrid.set_dob_gain(self.si.hybrid.g_dob_rad_s);
        self.hybrid.reset(&lambda, &m.xd);
        self.vel_est.set_cutoff(self.si.g_q_rad_s, self.dt_secs);
        self.v_c_now = 0.0;
        self.recovery = RecoveryState {
            last_contact_tip: m.terms.tip,
            ..RecoveryState::default()
        };
        self.tracking_start_s = Some(time_s);
        self.enter(Phase::Tracking);
    }

    /// The thesis's hybrid velocity/force control along the contour, (2.35)-(2.46).
    fn hybrid_track(&mut self, m: &Measurement, tel: &mut Telemetry) -> Vec2 {
        // Velocity-command ramp (footnote 1).
        let target = self.si.v_c_m_s;
        let step = self.si.ramp_m_s2 * self.dt_secs;
        let prev = self.v_c_now;
        self.v_c_now = if (target - prev).abs() <= step {
            target
        } else {
            prev + step * sgn(target - prev)
        };
        let v_c_dot = (self.v_c_now - prev) / self.dt_secs;
        let in_contact = m.force.norm() > self.si.contact_lost_n;
        self.adapt_estimator(m, in_contact);
        let est = self.normal.step(&m.force, self.v_c_now, &m.xd, in_contact);
        tel.theta_n_rad = est.theta_n_rad;
        tel.estimator_updating = est.updating;
        tel.in_contact = in_contact;
        tel.v_c_m_s = self.v_c_now;
        let Some(lambda) = ArmModel::task_inertia_from(&m.terms) else {
            self.fail(StopReason::Singular);
            return self.brake(m);
        };
        let inputs = HybridInputs {
            q_rad: m.q,
            qd_rad_s: m.qd,
            force_n: m.force,
            theta_n_rad: est.theta_n_rad,
            f_ref_n: self.si.f_ref_n,
            v_c_m_s: self.v_c_now,
            v_c_dot_m_s2: v_c_dot,
        };
        let out = self.hybrid.step_with(&m.terms.jacobian, &lambda, &inputs);
        if self.si.adapt.g_dob_mode == DobMode::ChatterAdaptive
            && self.si.hybrid.mode == TangentController::PDob
        {
            // The gain for the next tick, from this tick's disturbance estimate.
            let g = self.chatter.step(
                &self.si.adapt,
                self.si.hybrid.g_dob_rad_s,
                out.f_t_disturbance,
                self.dt_secs,
            );
            self.hybrid.set_dob_gain(g);
        }
        fill_hybrid(tel, &out);
        out.tau_nm
    }

    /// The adaptive K_θ and f_bias for this tick's update (2.46), from the measurements in the
    /// estimate's frame before it; nothing when both are fixed.
    fn adapt_estimator(&mut self, m: &Measurement, in_contact: bool) {
        let a = self.si.adapt;
        if a.k_theta_mode == GainMode::Fixed && a.f_bias_mode == GainMode::Fixed {
            return;
        }
        let n = self.normal.normal();
        let t = Vec2::new(-n.y, n.x);
        let force_normal = n.dot(&m.force);
        if a.k_theta_mode == GainMode::Adaptive {
            self.normal.gains.k_theta = self.k_theta_schedule.step(
                &a,
                self.si.normal.k_theta,
                force_normal,
                t.dot(&m.xd),
                in_contact,
                self.dt_secs,
            );
        }
        if a.f_bias_mode == GainMode::Adaptive {
            self.normal.gains.f_bias_n = self.bias_estimate.step(
                &a,
                &m.force,
                &m.xd,
                &t,
                self.v_c_now,
                force_normal,
                in_contact,
                self.dt_secs,
            );
        }
    }

    /// The stopped arm's torques: nothing after an emergency stop or a stop whose reason leaves
    /// no velocity to brake on ([`StopReason::drives_off`]);
    /// otherwise a viscous brake on the velocity estimate until the arm has been under
    /// [`HOLD_SPEED_M_S`] for [`HOLD_TICKS`], then nothing (drives quiet, as a real drive
    /// idles at rest: the brake on a noisy estimate at rest only hums), and the brake again if
    /// the arm is moved faster than [`HOLD_RELEASE_SPEED_M_S`]. Beyond the thesis, which does
    /// not say what its rig did after a stop.
    fn brake(&mut self, m: &Measurement) -> Vec2 {
        if self.stop.is_some_and(|s| s.drives_off()) {
            return Vec2::zeros();
        }
        let speed = m.xd.norm();
        if self.resting {
            if speed <= HOLD_RELEASE_SPEED_M_S {
                return Vec2::zeros();
            }
            self.resting = false;
            self.rest_ticks = 0;
        } else if self.phase == Phase::Stopped && speed < HOLD_SPEED_M_S {
            self.rest_ticks += 1;
            if self.rest_ticks >= HOLD_TICKS {
                self.resting = true;
                return Vec2::zeros();
            }
        } else {
            self.rest_ticks = 0;
        }
        -m.qd * self.si.brake_nm_s_rad
    }

    /// Whether the stopped arm is at rest with its drives quiet (under [`HOLD_SPEED_M_S`] for
    /// [`HOLD_TICKS`], and not moved faster than [`HOLD_RELEASE_SPEED_M_S`] since).
    pub fn resting(&self) -> bool {
        self.resting
    }

    /// Torques to drive commands (3.1)-(3.2); a non-finite torque stops the run with drives at
    /// zero, and an idle rig sends nothing.
    fn drive(&mut self, tau: Vec2, mut tel: Telemetry) -> Telemetry {
        let tau = if tau.x.is_finite() && tau.y.is_finite() {
            tau
        } else {
            self.fail(StopReason::NonFinite {
                what: "joint torques",
            });
            Vec2::zeros()
        };
        let command = if self.phase == Phase::Idle {
            DriveCommand::default()
        } else {
            self.drives.command_for([tau.x, tau.y])
        };
        tel.tau1_nm = tau.x;
        tel.tau2_nm = tau.y;
        tel.k_theta = self.normal.gains.k_theta;
        tel.f_bias_n = self.normal.gains.f_bias_n;
        tel.g_dob_rad_s = self.hybrid.gains().g_dob_rad_s;
        tel.chatter_rms_n = self.chatter.chatter_rms_n();
        tel.estimator_gate_open = self.normal.is_armed();
        tel.f_t_limit_n = self.si.hybrid.f_t_limit_n;
        tel.command = command;
        tel.phase = self.phase;
        tel.stop = self.stop;
        self.tick += 1;
        tel
    }

    fn enter(&mut self, phase: Phase) {
        if phase != self.phase {
            self.rest_ticks = 0;
            self.resting = false;
        }
        self.phase = phase;
        self.phase_tick = self.tick;
    }

    /// Stops for `why` unless already stopped (the first reason is kept).
    fn end(&mut self, why: StopReason) {
        if self.phase != Phase::Stopped {
            self.stop = Some(why);
            self.enter(Phase::Stopped);
        }
    }

    /// A fault: records the first reason and stops.
    fn fail(&mut self, why: StopReason) {
        if self.stop.is_none() {
            self.stop = Some(why);
        }
        self.enter(Phase::Stopped);
    }

    fn phase_secs(&self) -> f64 {
        (self.tick - self.phase_tick) as f64 * self.dt_secs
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
mod tests;
