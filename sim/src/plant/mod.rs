//! The plant: arm dynamics (2.2)-(2.4), friction, drives, sensors and contact, integrated over
//! each 1 ms control tick in one second-order midpoint step where nothing happens within it,
//! and in finer semi-implicit Euler substeps where something does ([`crate::Integrator`]).

mod frame;
mod friction;

use crate::rig_params::{ContactGeometry, Integrator, PlantParams};
use crate::workpiece::{Contact, Contour, NearSegments};
use control::math::{sgn, sqrt};
use control::{ArmModel, ArmTerms, DriveCommand, DriveLimits, JointTrig, SensorReadings, Vec2};
use frame::TickFrame;
use rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Most segments a tool can touch at once (two walls of a corner, plus margin).
const MAX_CONTACTS: usize = 4;

/// Most segments within a tick's reach of the tool: a traced edge of 0.35 mm segments has ten
/// within a tick's reach at tracking speeds, about twenty at 600 mm/s.
const MAX_CANDIDATES: usize = 32;

// The midpoint step marks the touching candidates in the bits of a u32.
const _: () = assert!(MAX_CANDIDATES <= 32);

/// How much further than its speed at the tick's start carries it the tool may move toward a
/// segment within the tick and still find it among the tick's candidates, m: ½ a T² at
/// 200 m/s², twice what the drives can give the tip.
const TICK_REACH_SLACK_M: f64 = 1e-4;

/// Ticks over which the joints' sines and cosines are carried by angle sums before they are
/// taken exactly again: each tick adds a rounding of a few ulp, so they stay within 3e-14 (tested
/// at the angle-sum limit, 0.01 rad a tick: `advanced_trig_matches_sincos`).
const EXACT_TRIG_TICKS: u32 = 64;

/// The plant's true state: for telemetry, tests and metrics that need ground truth
/// (the controller never sees it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantTruth {
    /// Joint angles, rad.
    pub q_rad: [f64; 2],
    /// Joint velocities, rad/s.
    pub qd_rad_s: [f64; 2],
    /// Tool-centre position, m.
    pub tip_m: Vec2,
    /// Tool-centre velocity, m/s.
    pub tip_vel_m_s: Vec2,
    /// Tool-centre acceleration, m/s²: J q̈ + J̇ q̇ with J, J̇ and q̇ of the tick's end and q̈
    /// of its last evaluation (the midpoint's after a midpoint step, the last substep's).
    pub tip_acc_m_s2: Vec2,
    /// Force the tool exerts on the workpiece, N, at the tick's last evaluation: half a tick
    /// old after a midpoint step, a quarter after four substeps (as are `contacts`, `s_m`,
    /// `normal_in` and `friction_nm`).
    pub contact_force_n: Vec2,
    /// Number of segments touched.
    pub contacts: u32,
    /// Arc length of the (first) contact or of the closest point, m.
    pub s_m: f64,
    /// Direction of the true contact normal (inward, from the tool into the workpiece; not
    /// normalised); when two walls are touched, the total contact force's. Its angle is
    /// [`PlantTruth::normal_rad`], taken when read rather than in every step.
    pub normal_in: Vec2,
    /// Applied joint torques after the drives' saturation, N m.
    pub tau_applied_nm: [f64; 2],
    /// Joint friction torques, N m.
    pub friction_nm: [f64; 2],
}

impl PlantTruth {
    /// True contact-normal angle (inward, from the tool into the workpiece), rad; when two
    /// walls are touched, the direction of the total contact force.
    pub fn normal_rad(&self) -> f64 {
        control::math::atan2(self.normal_in.y, self.normal_in.x)
    }
}

/// The simulated rig.
#[derive(Clone, Debug)]
pub struct Plant {
    params: PlantParams,
    model: ArmModel,
    drives: DriveLimits,
    contour: Contour,
    rng: Xoshiro256PlusPlus,
    q: Vec2,
    qd: Vec2,
    /// The length of one substep, s (the control period over `substeps_per_tick`).
    substep_secs: f64,
    truth: PlantTruth,
    /// Arc length (m) and outward normal of the first segment touched at the last evaluation
    /// kept (the midpoint step's or the last substep's).
    first_contact: (f64, Vec2),
    /// The contacts the tool can make within the tick, found at the tool-centre position
    /// `hold.found_at` (the tick's start, or an earlier tick's within the hold), with their
    /// penetration there (negative: not yet touching).
    candidates: [Contact; MAX_CANDIDATES],
    /// How many of `candidates` hold.
    n_candidates: usize,
    /// Where `candidates` were found and how far from there they may be used.
    hold: CandidateHold,
    /// The control period, s.
    tick_secs: f64,
    /// The segments near the tool: the contact query's broad phase.
    near: NearSegments,
    /// What the last evaluation kept computed.
    last: SubstepResult,
    /// D, C, J, J̇ and the tip at the current (q, q̇): computed once at the end of each tick
    /// with the default [`ContactGeometry::PerTick`], at the end of each substep with the
    /// per-substep geometry; read by the tick's truth and the next tick's (or substep's) frame.
    terms: ArmTerms,
    /// sin and cos of the joint angles `q`, for `terms`.
    trig: JointTrig,
    /// Whether the workpiece is there (false: taken away, nothing to touch).
    workpiece_present: bool,
    /// Drives that give no torque (a failed amplifier or motor), shoulder and elbow.
    drive_lost: [bool; 2],
    /// Readings taken since the plant was built: the sensors' sample counter.
    samples: u32,
    /// Ticks since `trig` was last taken by `sincos` rather than carried by angle sums.
    ticks_since_exact_trig: u32,
    /// The configuration terms the midpoint step and the substeps use: of the tick's midpoint
    /// (per tick) or of the substep's start (per substep).
    frame: TickFrame,
    /// The joint accelerations last evaluated (by the midpoint step or the last substep): the
    /// midpoint step's prediction, with the jump of the drive torques added, rad/s².
    qdd_prev: Vec2,
    /// The drive torques of the last tick, N m.
    tau_prev: Vec2,
    /// Ticks since the state was set, by how they were integrated.
    ticks: IntegratorTicks,
    /// 1 / the joints' Stribeck velocity, s/rad: a product in each evaluation, not a quotient.
    inv_stribeck_s_rad: f64,
}

/// Where the contact candidates were found and how far the tool may move from there before
/// they are found again ([`PlantParams::contact_hold_m`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct CandidateHold {
    /// Whether the candidates may be used again at all (false after a state or workpiece
    /// change, or when the query filled `candidates`).
    valid: bool,
    /// Tool-centre position where they were found, m.
    found_at: Vec2,
    /// How far from `found_at` the tool centre may be anywhere within a tick that uses them,
    /// m: the smallest of the query's reach and the candidates' own [`Contact::hold_m`].
    within_m: f64,
}

/// How the plant's ticks since its state was last set were integrated
/// ([`crate::Integrator`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegratorTicks {
    /// Ticks taken in one midpoint step.
    pub midpoint: u64,
    /// Ticks taken in substeps: with the semi-implicit Euler integrator or the per-substep
    /// geometry every tick, with the midpoint integrator the ticks where an event or the
    /// tolerance turned the midpoint step down.
    pub substeps: u64,
    /// Ticks (with the per-tick geometry) in which the contact candidates were found anew
    /// rather than held from an earlier tick ([`PlantParams::contact_hold_m`]).
    pub contact_queries: u64,
}

/// The forces and accelerations at one state of the arm (one evaluation of the dynamics).
#[derive(Clone, Copy, Debug)]
struct Evaluation {
    qdd: Vec2,
    friction: Vec2,
    stuck: [bool; 2],
    contact_force: Vec2,
    contacts: usize,
    /// Which candidates touch (bit k: `candidates[k]`).
    touching: u32,
    /// Arc length and normal of the first contact.
    first_contact: (f64, Vec2),
}

/// What the last evaluation kept (the midpoint step's or the last substep's) computed, for the
/// tick's truth and the sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct SubstepResult {
    contact_force: Vec2,
    tip_acc: Vec2,
    friction: Vec2,
    contacts: usize,
}

impl Plant {
    /// A plant at rest at its home pose; `seed` fixes the sensor noise.
    pub fn new(params: PlantParams, contour: Contour, tick_secs: f64, seed: u64) -> Self {
        let model = params.arm.with_tip_mass(params.contact.tool_mass_kg);
        let q = Vec2::new(
            params.home_deg[0].to_radians(),
            params.home_deg[1].to_radians(),
        );
        let trig = JointTrig::of(&[q.x, q.y]);
        let terms = model.terms_at(&trig, &[0.0; 2]);
        let mut p = Self {
            drives: DriveLimits {
                torque_max_nm: params.torque_max_nm,
                u_at_max: 0.85,
            },
            params,
            model,
            near: NearSegments::for_contour(&contour),
            contour,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            q,
            qd: Vec2::zeros(),
            substep_secs: tick_secs / f64::from(params.substeps_per_tick),
            truth: PlantTruth::default(),
            first_contact: (0.0, Vec2::zeros()),
            candidates: [Contact::default(); MAX_CANDIDATES],
            n_candidates: 0,
            hold: CandidateHold::default(),
            tick_secs,
            last: SubstepResult::default(),
            frame: TickFrame::at(&model, &trig, &terms, q),
            terms,
            trig,
            workpiece_present: true,
            drive_lost: [false; 2],
            samples: 0,
            ticks_since_exact_trig: 0,
            qdd_prev: Vec2::zeros(),
            tau_prev: Vec2::zeros(),
            ticks: IntegratorTicks::default(),
            inv_stribeck_s_rad: 1.0 / params.friction.stribeck_rad_s,
        };
        p.update_truth([0.0; 2]);
        p
    }

    /// Back to rest at the home pose with the noise generator reseeded: the state of a new
    /// plant, without allocating.
    pub fn reset(&mut self, seed: u64) {
        self.rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        self.workpiece_present = true;
        self.drive_lost = [false; 2];
        let h = self.params.home_deg;
        self.set_state([h[0].to_radians(), h[1].to_radians()], [0.0; 2]);
    }

    /// Takes the workpiece away (false) or puts it back (true) from the next step on: a part
    /// removed from its clamp, or a surface that ends. A workpiece put back where the tool is
    /// pushes it out as any contact does.
    pub fn set_workpiece_present(&mut self, present: bool) {
        self.workpiece_present = present;
        self.hold.valid = false;
    }

    /// Makes drive `joint` (0 shoulder, 1 elbow) give no torque (true) or work again (false),
    /// from the next step on; its ready signal follows.
    pub fn set_drive_lost(&mut self, joint: usize, lost: bool) {
        self.drive_lost[joint] = lost;
    }

    /// Whether the workpiece is there ([`Plant::set_workpiece_present`]).
    pub fn workpiece_present(&self) -> bool {
        self.workpiece_present
    }

    /// Puts the arm in a given state (joint angles rad, velocities rad/s), e.g. for tests.
    pub fn set_state(&mut self, q_rad: [f64; 2], qd_rad_s: [f64; 2]) {
        self.q = Vec2::new(q_rad[0], q_rad[1]);
        self.qd = Vec2::new(qd_rad_s[0], qd_rad_s[1]);
        self.last = SubstepResult::default();
        self.ticks_since_exact_trig = 0;
        self.qdd_prev = Vec2::zeros();
        self.tau_prev = Vec2::zeros();
        self.ticks = IntegratorTicks::default();
        self.hold.valid = false;
        self.refresh_terms();
        self.update_truth([0.0; 2]);
    }

    /// Kinetic energy ½ q̇ᵀ D(q) q̇ of the arm with its tool, J.
    pub fn kinetic_energy_j(&self) -> f64 {
        let q = [self.q.x, self.q.y];
        0.5 * self.qd.dot(&(self.model.inertia(&q) * self.qd))
    }

    /// The rig's parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The workpiece contour.
    pub fn contour(&self) -> &Contour {
        &self.contour
    }

    /// The drives' scaling and limits.
    pub fn drives(&self) -> DriveLimits {
        self.drives
    }

    /// True state after the last step.
    pub fn truth(&self) -> &PlantTruth {
        &self.truth
    }

    /// How the ticks since the state was last set were integrated.
    pub fn integrator_ticks(&self) -> IntegratorTicks {
        self.ticks
    }

    /// What the sensors report now: quantised encoders and the biased, noisy wrist sensor,
    /// which reads the contact force plus the tool's inertial force `m a` and clips at its
    /// range; every channel's sample counter one more than at the last reading, and the
    /// drives' ready signals.
    pub fn sense(&mut self) -> SensorReadings {
        let s = &self.params.sensor;
        let mut q_rad = [0.0; 2];
        for (i, qi) in q_rad.iter_mut().enumerate() {
            let res = 2.0 * core::f64::consts::PI / s.encoder_counts_per_rev[i];
            let noise: f64 = StandardNormal.sample(&mut self.rng);
            *qi = libm::floor(self.q[i] / res + s.encoder_noise_counts * noise) * res;
        }
        let inertial = self.truth.tip_acc_m_s2 * self.params.contact.tool_mass_kg;
        let mut force_n = [0.0; 2];
        for (i, f) in force_n.iter_mut().enumerate() {
            let noise: f64 = StandardNormal.sample(&mut self.rng);
            let reading = self.truth.contact_force_n[i]
                + inertial[i]
                + s.force_bias_n[i]
                + s.force_noise_n * noise;
            *f = reading.clamp(-s.force_range_n, s.force_range_n);
        }
        self.samples = self.samples.wrapping_add(1);
        SensorReadings {
            q_rad,
            force_n,
            force_sample: self.samples,
            encoder_sample: [self.samples; 2],
            drive_ready: [!self.drive_lost[0], !self.drive_lost[1]],
        }
    }

    /// Advances one control period under a drive command held constant over it.
    pub fn step(&mut self, cmd: &DriveCommand) {
        let mut safe = *cmd;
        for u in &mut safe.u {
            if !u.is_finite() {
                *u = 0.0;
            }
        }
        let mut tau_a = self.drives.torque_for(&safe);
        for (t, lost) in tau_a.iter_mut().zip(self.drive_lost) {
            if lost {
                *t = 0.0;
            }
        }
        let tau = Vec2::new(tau_a[0], tau_a[1]);
        let n = self.params.substeps_per_tick;
        let per_tick = self.params.contact_geometry == ContactGeometry::PerTick;
        if per_tick {
            // J q̇ of the tick's start: the last truth's tool velocity, already computed.
            let speed = self.truth.tip_vel_m_s.norm();
            self.frame =
                TickFrame::midpoint(&self.model, &self.trig, self.q, self.qd, self.tick_secs);
            self.hold_or_find_candidates(speed * self.tick_secs + TICK_REACH_SLACK_M);
        }
        let midpoint = if per_tick && self.params.integrator == Integrator::Midpoint {
            self.midpoint_step(&tau)
        } else {
            None
        };
        let qdd = if let Some(qdd) = midpoint {
            self.ticks.midpoint += 1;
            qdd
        } else {
            self.ticks.substeps += 1;
            let mut qdd = Vec2::zeros();
            for _ in 0..n {
                if !per_tick {
                    self.frame = TickFrame::at(&self.model, &self.trig, &self.terms, self.q);
                    self.find_candidates(0.0);
                }
                qdd = self.substep(&tau);
                if !per_tick {
                    self.refresh_terms();
                }
            }
            qdd
        };
        self.qdd_prev = qdd;
        self.tau_prev = tau;
        if per_tick {
            self.end_tick_terms();
        }
        // The tip's acceleration at the tick's end (the truth's and the force sensor's).
        self.last.tip_acc = self.terms.jacobian * qdd + self.terms.jacobian_dot * self.qd;
        self.update_truth(tau_a);
    }

    /// The tick's contact candidates for a tool that may move up to `reach_m` within it: those
    /// held from an earlier tick where the tool stays within their hold
    /// ([`PlantParams::contact_hold_m`]), with the frame's `disp0` set to the tool's
    /// displacement since; else found again here, a hold further.
    fn hold_or_find_candidates(&mut self, reach_m: f64) {
        let tip = self.terms.tip;
        let hold_m = self.params.contact_hold_m;
        if hold_m > 0.0 && self.hold.valid {
            let disp0 = tip - self.hold.found_at;
            if disp0.norm() + reach_m <= self.hold.within_m {
                self.frame.disp0 = disp0;
                return;
            }
        }
        let reach_m = reach_m + hold_m;
        self.ticks.contact_queries += 1;
        self.find_candidates(reach_m);
        let within_m = self.candidates[..self.n_candidates]
            .iter()
            .fold(reach_m, |w, k| w.min(k.hold_m));
        self.hold = CandidateHold {
            valid: self.n_candidates < MAX_CANDIDATES,
            found_at: tip,
            within_m,
        };
    }

    /// Finds the contacts a tool up to `reach_m` further toward the workpiece than it is now
    /// would make, with their penetration at the tool's present place.
    fn find_candidates(&mut self, reach_m: f64) {
        self.n_candidates = if self.workpiece_present {
            self.contour.contacts_near(
                &mut self.near,
                &self.terms.tip,
                self.params.contact.tool_radius_m + reach_m,
                &mut self.candidates,
            )
        } else {
            0
        };
        for k in &mut self.candidates[..self.n_candidates] {
            k.penetration_m -= reach_m;
        }
    }

    /// The terms at the tick's end: the sines and cosines carried from the tick's start by
    /// angle sums (a few ulp per tick), taken exactly again every [`EXACT_TRIG_TICKS`] ticks.
    fn end_tick_terms(&mut self) {
        self.ticks_since_exact_trig += 1;
        if self.ticks_since_exact_trig >= EXACT_TRIG_TICKS {
            self.ticks_since_exact_trig = 0;
            self.refresh_terms();
        } else {
            let dq = self.q - self.frame.q;
            self.trig = self.trig.advanced(&[self.q.x, self.q.y], &[dq.x, dq.y]);
            self.terms = self.model.terms_at(&self.trig, &[self.qd.x, self.qd.y]);
        }
    }

    /// The arm's terms at the present state, with sin and cos of the joint angles from theirs.
    fn refresh_terms(&mut self) {
        self.trig = JointTrig::of(&[self.q.x, self.q.y]);
        self.terms = self.model.terms_at(&self.trig, &[self.qd.x, self.qd.y]);
    }

    /// The contact force on the tool at joint angles `q` and velocities `qd` (the tool's
    /// displacement and velocity through the frame's Jacobian): penalty normal force with
    /// damping, regularised Coulomb friction along the surface; with the friction torques and
    /// the joint accelerations they give under drive torques `tau` (2.2). The penetrations
    /// move with the tool from where the candidates were found (at the tick's start, or per
    /// substep at the substep's).
    #[inline]
    fn evaluate(&self, tau: &Vec2, q: Vec2, qd: Vec2) -> Evaluation {
        let frame = &self.frame;
        let j = &frame.jacobian;
        let disp = j * (q - frame.q) + frame.disp0;
        let v = j * qd;
        let cp = &self.params.contact;
        let mut contacts = 0;
        let mut touching = 0;
        let mut first_contact = self.first_contact;
        let mut f_on_tool = Vec2::zeros();
        for (idx, k) in self.candidates[..self.n_candidates].iter().enumerate() {
            let c = k.carried(disp);
            let penetration_m = c.penetration_m;
            if penetration_m <= 0.0 || contacts == MAX_CONTACTS {
                continue;
            }
            touching |= 1 << idx;
            let n = c.normal_out;
            if contacts == 0 {
                // The arc length at the tick's start, as where the candidates were found.
                first_contact = (k.s_m + k.s_rate.dot(&frame.disp0), n);
            }
            contacts += 1;
            let pen_rate = -v.dot(&n);
            let fn_ = (cp.stiffness_n_m * penetration_m + cp.damping_n_s_m * pen_rate).max(0.0);
            let t = Vec2::new(-n.y, n.x);
            let slip = v.dot(&t);
            // Regularised Coulomb friction, x/√(1+x²) with x = slip / v_slip: smooth through
            // zero like tanh, cheaper; written slip/√(v_slip² + slip²), one division.
            let vs = cp.friction_slip_m_s;
            let ff = -cp.friction_at(slip) * fn_ * slip / sqrt(vs * vs + slip * slip);
            f_on_tool += n * fn_ + t * ff;
        }
        let f_c = -f_on_tool; // force the tool exerts on the workpiece, F_ext of (2.2)
        // Everything but friction: τ - C q̇ - Jᵀ F_ext.
        let tau_net = tau - frame.coriolis(&qd) * qd - j.transpose() * f_c;
        let (qdd, friction, stuck) = friction::karnopp(
            &self.params.friction,
            &frame.inertia_inv,
            &tau_net,
            &qd,
            self.inv_stribeck_s_rad,
        );
        Evaluation {
            qdd,
            friction,
            stuck,
            contact_force: f_c,
            contacts,
            touching,
            first_contact,
        }
    }

    /// The whole tick in one drift-kick-drift step ([`Integrator::Midpoint`]): the joints
    /// drift half a tick, the forces there (with the velocity predicted from the last
    /// acceleration and the jump of the drive torques) kick the velocity over the whole tick,
    /// and the joints drift the second half with the new velocity. Returns the joint
    /// accelerations, or `None`, leaving the plant as it was, when something happens within
    /// the tick that a smooth step cannot resolve: a joint in Karnopp's stick band at either
    /// end, stuck at the midpoint or reversing; a contact starting or ending, or its slip
    /// reversing; or the predicted midpoint velocity of the tool off the one the step's
    /// acceleration gives by more than the tolerance.
    fn midpoint_step(&mut self, tau: &Vec2) -> Option<Vec2> {
        let t = self.tick_secs;
        let band = self.params.friction.stick_band_rad_s;
        let qd0 = self.qd;
        if qd0.x.abs() < band || qd0.y.abs() < band {
            return None;
        }
        let a_pred = self.qdd_prev + self.frame.inertia_inv * (tau - self.tau_prev);
        let q_mid = self.q + qd0 * (0.5 * t);
        let e = self.evaluate(tau, q_mid, qd0 + a_pred * (0.5 * t));
        let qd1 = qd0 + e.qdd * t;
        let q1 = q_mid + qd1 * (0.5 * t);
        let keeps_moving = |v0: f64, v1: f64| v1.abs() >= band && sgn(v1) == sgn(v0);
        let tol = self.params.midpoint_tolerance_m_s;
        let error_sq_m2_s2 = (self.frame.jacobian * (e.qdd - a_pred) * (0.5 * t)).norm_squared();
        if e.stuck[0]
            || e.stuck[1]
            || !keeps_moving(qd0.x, qd1.x)
            || !keeps_moving(qd0.y, qd1.y)
            || error_sq_m2_s2.is_nan()
            || error_sq_m2_s2 > tol * tol
            || self.contacts_change(qd0, q1, qd1, e.touching)
        {
            return None;
        }
        self.q = q1;
        self.qd = qd1;
        self.first_contact = e.first_contact;
        self.last = SubstepResult {
            contact_force: e.contact_force,
            tip_acc: self.last.tip_acc,
            friction: e.friction,
            contacts: e.contacts,
        };
        Some(e.qdd)
    }

    /// Whether the candidates that touch at the tick's start (joint velocities `qd0`) or at
    /// its end (joint angles `q1`, velocities `qd1`) are not those of `touching`, or a
    /// contact's slip has changed sign between the two.
    fn contacts_change(&self, qd0: Vec2, q1: Vec2, qd1: Vec2, touching: u32) -> bool {
        let j = &self.frame.jacobian;
        let d0 = self.frame.disp0;
        let d1 = j * (q1 - self.frame.q) + d0;
        let (v0, v1) = (j * qd0, j * qd1);
        for (idx, k) in self.candidates[..self.n_candidates].iter().enumerate() {
            let c = k.carried(d1);
            let mid = touching & (1 << idx) != 0;
            if (k.penetration_at(d0) > 0.0) != mid || (c.penetration_m > 0.0) != mid {
                return true;
            }
            if mid {
                let n1 = c.normal_out;
                let slip0 = v0.dot(&c.across);
                let slip1 = v1.x * -n1.y + v1.y * n1.x;
                if sgn(slip0) != sgn(slip1) {
                    return true;
                }
            }
        }
        false
    }

    /// One substep of semi-implicit Euler with the arm's configuration terms of the tick's
    /// frame; returns the joint accelerations.
    fn substep(&mut self, tau: &Vec2) -> Vec2 {
        let e = self.evaluate(tau, self.q, self.qd);
        let mut qd_new = self.qd + e.qdd * self.substep_secs;
        for i in 0..2 {
            if e.stuck[i] {
                qd_new[i] = 0.0;
            } else if self.qd[i] != 0.0 && sgn(qd_new[i]) != sgn(self.qd[i]) {
                // Crossed zero within the step: stop here and let stiction decide next step.
                qd_new[i] = 0.0;
            }
        }
        self.qd = qd_new;
        self.q += self.qd * self.substep_secs;
        self.first_contact = e.first_contact;
        self.last = SubstepResult {
            contact_force: e.contact_force,
            tip_acc: self.last.tip_acc,
            friction: e.friction,
            contacts: e.contacts,
        };
        e.qdd
    }

    fn update_truth(&mut self, tau_a: [f64; 2]) {
        let SubstepResult {
            contact_force: f_c,
            tip_acc: acc,
            friction: tau_f,
            contacts: n_contacts,
        } = self.last;
        let q = [self.q.x, self.q.y];
        let terms = self.terms;
        let tip = terms.tip;
        let (s_m, normal_in) = if n_contacts > 0 {
            let dir = if f_c.norm_squared() > 1e-18 {
                f_c
            } else {
                -self.first_contact.1
            };
            (self.first_contact.0, dir)
        } else {
            let (s, _, _) = self.contour.closest_point(&tip);
            (s, self.contour.normal_at(s))
        };
        self.truth = PlantTruth {
            q_rad: q,
            qd_rad_s: [self.qd.x, self.qd.y],
            tip_m: tip,
            tip_vel_m_s: terms.jacobian * self.qd,
            tip_acc_m_s2: acc,
            contact_force_n: f_c,
            contacts: n_contacts as u32,
            s_m,
            normal_in,
            tau_applied_nm: tau_a,
            friction_nm: [tau_f.x, tau_f.y],
        };
    }
}

#[cfg(test)]
mod tests;
