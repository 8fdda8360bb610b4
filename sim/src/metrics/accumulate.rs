//! How the metrics are summed tick by tick: [`TickTerms`] (what one tracking tick brings to
//! the windowed metrics), [`WindowSums`] (their sums, over a run or a window of time) and
//! [`MetricsAccumulator`] (the sums plus the metrics that need a run's whole past).

use super::Metrics;
use crate::sample::{CONTROL_DT_SECS, Sample};
use crate::shape::ShapeTrace;
use crate::workpiece::Contour;
use control::{LowPass, LowPass2, Phase, StopReason, Vec2};
use std::collections::VecDeque;
use std::sync::Arc;

/// Cut-off of the low-pass whose residual counts as chatter (torque and velocity), Hz.
pub const CHATTER_CUTOFF_HZ: f64 = 50.0;

/// Percentile of the velocity excess reported as `velocity_overshoot_mm_s`.
pub const OVERSHOOT_PERCENTILE: f64 = 99.0;

/// The `p`-th percentile (nearest rank) of `values`; 0 for none.
fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    let rank = ((p / 100.0 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    let (_, x, _) = v.select_nth_unstable_by(rank, f64::total_cmp);
    *x
}

/// What one tracking tick brings to the windowed metrics ([`super::MetricSpec::windowed`]):
/// taken from the sample once, by the run's accumulator and by the window's history alike.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickTerms {
    /// Measured tangent velocity `t·ẋ`, m/s.
    pub tangent_velocity_m_s: f64,
    /// Norm of the velocity error `e_v` (2.37), m/s.
    pub velocity_error_m_s: f64,
    /// Measured normal force `n·F_m`, N.
    pub force_normal_n: f64,
    /// Normal force reference, N.
    pub f_ref_n: f64,
    /// Measured tangent force `t·F_m`, N.
    pub force_tangent_n: f64,
    /// Tangent disturbance estimate `t·F̂_dis`, N.
    pub tangent_disturbance_n: f64,
    /// `t·ẋ - v_c` once the ramp has reached v_c (`None` while it ramps), m/s.
    pub steady_error_m_s: Option<f64>,
    /// The sign of the commanded direction (+1 or -1): the excess over v_c is the error
    /// times it.
    pub direction: f64,
    /// Whether the measured force said contact.
    pub in_contact: bool,
    /// Whether the tool was truly apart from the workpiece (truth).
    pub separated: bool,
    /// Whether the contact-loss reaction was searching.
    pub recovering: bool,
}

impl TickTerms {
    /// The terms of a tick; `None` unless it is a tracking tick (only those count).
    #[inline]
    pub fn of(s: &Sample) -> Option<Self> {
        let t = &s.tel;
        if t.phase != Phase::Tracking {
            return None;
        }
        let v_c = t.v_c_target_m_s;
        Some(Self {
            tangent_velocity_m_s: t.tangent_velocity_m_s,
            velocity_error_m_s: t.velocity_error_m_s,
            force_normal_n: t.force_normal_n,
            f_ref_n: t.f_ref_n,
            force_tangent_n: t.force_tangent_n,
            tangent_disturbance_n: t.tangent_disturbance_n,
            steady_error_m_s: (t.v_c_m_s == v_c).then_some(t.tangent_velocity_m_s - v_c),
            direction: v_c.signum(),
            in_contact: t.in_contact,
            separated: s.truth.contacts == 0,
            recovering: t.recovering,
        })
    }
}

/// The sums behind the windowed metrics, over a whole run or over a window of time.
#[derive(Clone, Debug, Default)]
pub struct WindowSums {
    n: u64,
    sum_vt: f64,
    sum_ev2: f64,
    n_steady: u64,
    sum_et2: f64,
    sum_fn: f64,
    sum_fe2: f64,
    sum_abs_ft: f64,
    max_dis: f64,
    excess: Vec<f64>,
    loss: f64,
    separation: f64,
    search: f64,
}

impl WindowSums {
    /// Adds one tracking tick.
    #[inline]
    pub fn add(&mut self, t: &TickTerms) {
        let dt = CONTROL_DT_SECS;
        self.n += 1;
        self.sum_vt += t.tangent_velocity_m_s;
        self.sum_ev2 += t.velocity_error_m_s * t.velocity_error_m_s;
        self.sum_fn += t.force_normal_n;
        let fe = t.f_ref_n - t.force_normal_n;
        self.sum_fe2 += fe * fe;
        self.sum_abs_ft += t.force_tangent_n.abs();
        self.max_dis = self.max_dis.max(t.tangent_disturbance_n.abs());
        if let Some(e) = t.steady_error_m_s {
            self.excess.push(e * t.direction);
            self.n_steady += 1;
            self.sum_et2 += e * e;
        }
        if !t.in_contact {
            self.loss += dt;
        }
        if t.separated {
            self.separation += dt;
        }
        if t.recovering {
            self.search += dt;
        }
    }

    /// Tracking ticks added.
    pub fn ticks(&self) -> u64 {
        self.n
    }

    /// Writes the windowed metrics into `m` (the others are left as they are).
    pub fn fill(&self, m: &mut Metrics) {
        let n = self.n.max(1) as f64;
        m.mean_tangent_velocity_mm_s = self.sum_vt / n * 1e3;
        m.rms_velocity_error_mm_s = (self.sum_ev2 / n).sqrt() * 1e3;
        m.rms_tangent_velocity_error_mm_s =
            (self.sum_et2 / self.n_steady.max(1) as f64).sqrt() * 1e3;
        m.mean_normal_force_n = self.sum_fn / n;
        m.rms_force_error_n = (self.sum_fe2 / n).sqrt();
        m.mean_abs_tangent_force_n = self.sum_abs_ft / n;
        m.max_abs_tangent_disturbance_n = self.max_dis;
        m.velocity_overshoot_mm_s = percentile(&self.excess, OVERSHOOT_PERCENTILE) * 1e3;
        m.contact_loss_time_s = self.loss;
        m.separation_time_s = self.separation;
        m.search_time_s = self.search;
    }
}

/// Accumulates [`Metrics`] sample by sample: the [`WindowSums`] of every tracking tick plus
/// the metrics that depend on a run's whole past (filters, the moment motion started, the
/// last junction). Fed by [`super::MetricsObserver`], which decides where a run starts and
/// ends.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    sums: WindowSums,
    chatter_lpf: Option<LowPass2>,
    sum_chatter2: f64,
    velocity_chatter_lpf: Option<LowPass>,
    sum_velocity_chatter2: f64,
    moving: bool,
    jam_run: f64,
    jam_max: f64,
    motion_start_s: Option<f64>,
    tracking_start_s: Option<f64>,
    distance: f64,
    tip_lpf: Option<LowPass2>,
    last_tip: Option<Vec2>,
    /// Arc lengths of the contour's first and last inner junctions (travel toward smaller and
    /// larger arc length), if it has any.
    junctions: Option<(f64, f64)>,
    junction: Option<JunctionWatch>,
    /// Time of the run's start (the started event), s.
    start_s: f64,
    /// The shape the controller measured.
    shape: ShapeTrace,
    /// The true contour (the metrics marked truth).
    truth: Arc<Contour>,
    /// The rig's tool and contact.
    rig: MetricsRig,
    /// θ_n at the last closing of the estimator's gate, and whether it was open last tick.
    gate_close_theta: Option<f64>,
    gate_was_open: bool,
}

/// Cut-off of the tip-position filter for `distance_mm`, Hz.
const DISTANCE_FILTER_HZ: f64 = 5.0;
/// Ticks between the samples whose spacing adds up to `distance_mm`.
const DISTANCE_EVERY_TICKS: u64 = 50;
/// The window around the last junction that `last_junction_stall_s` watches, m: before, after.
const JUNCTION_STALL_WINDOW_M: (f64, f64) = (0.015, 0.005);
/// How close to the last junction counts as having reached it, m.
const JUNCTION_REACHED_M: f64 = 0.5e-3;
/// The time either side of reaching the last junction that
/// `last_junction_min_tangent_force_n` looks at, ticks.
const JUNCTION_FORCE_WINDOW_TICKS: usize = 1000;

/// What the metrics watch at the contour's last junction in the direction of travel.
#[derive(Clone, Debug)]
struct JunctionWatch {
    /// Arc length of the junction, m.
    s_m: f64,
    /// +1 travelling toward larger arc length, -1 toward smaller.
    dir: f64,
    stall_run: f64,
    stall_max: f64,
    /// The measured tangent forces of the last second before the junction is reached.
    before: VecDeque<f64>,
    /// The next face's normal angle, if the junction is concave in the direction of travel.
    concave_next_normal_rad: Option<f64>,
    /// The smallest wedge-lock margin so far, rad.
    wedge_margin: Option<f64>,
    /// Ticks left to watch after it was reached, and the lowest force so far.
    after: Option<(usize, f64)>,
}

impl JunctionWatch {
    fn new(s_m: f64, dir: f64, contour: &Contour) -> Self {
        // The faces either side of the junction, in the direction of travel; the junction is
        // concave when the normal turns the way of travel (θ_n grows travelling forwards).
        let eps = 1e-6;
        let before = contour.normal_angle_at(s_m - dir * eps);
        let next = contour.normal_angle_at(s_m + dir * eps);
        let turn = wrap(next - before);
        Self {
            s_m,
            dir,
            stall_run: 0.0,
            stall_max: 0.0,
            before: VecDeque::with_capacity(JUNCTION_FORCE_WINDOW_TICKS),
            after: None,
            concave_next_normal_rad: (dir * turn > 1e-9).then_some(next),
            wedge_margin: None,
        }
    }

    fn push(&mut self, s: &Sample, stalled: bool, dt: f64, static_friction: f64) {
        // Distance to the junction along the direction of travel: > 0 before it.
        let to_go = (self.s_m - s.truth.s_m) * self.dir;
        let near = to_go <= JUNCTION_STALL_WINDOW_M.0 && to_go >= -JUNCTION_STALL_WINDOW_M.1;
        if near && let Some(theta_b) = self.concave_next_normal_rad {
            let t = &s.tel;
            let beta = libm::atan2(t.f_t_limit_n, t.f_n_n.abs().max(1e-9));
            let margin =
                self.dir * wrap(t.theta_n_rad - theta_b) + beta - libm::atan(static_friction);
            self.wedge_margin = Some(self.wedge_margin.map_or(margin, |m: f64| m.min(margin)));
        }
        if near && stalled {
            self.stall_run += dt;
            self.stall_max = self.stall_max.max(self.stall_run);
        } else {
            self.stall_run = 0.0;
        }
        let f = s.tel.force_tangent_n;
        match &mut self.after {
            Some((0, _)) => {}
            Some((left, lowest)) => {
                *left -= 1;
                *lowest = lowest.min(f);
            }
            None if to_go <= JUNCTION_REACHED_M => {
                let lowest = self.before.iter().copied().fold(f, f64::min);
                self.after = Some((JUNCTION_FORCE_WINDOW_TICKS, lowest));
            }
            None => {
                if self.before.len() == JUNCTION_FORCE_WINDOW_TICKS {
                    self.before.pop_front();
                }
                self.before.push_back(f);
            }
        }
    }

    fn lowest_force(&self) -> Option<f64> {
        self.after.map(|(_, f)| f)
    }
}

/// An angle wrapped into [-π, π), rad.
fn wrap(a: f64) -> f64 {
    use core::f64::consts::PI;
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// What the metrics need of the rig: the tool and the contact's friction (truth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsRig {
    /// The tool radius, m (the measured shape).
    pub tool_radius_m: f64,
    /// The contact's static friction coefficient (the wedge-lock margin; truth).
    pub static_friction: f64,
}

impl MetricsRig {
    /// The rig file's tool and contact friction.
    pub fn of(plant: &crate::PlantParams) -> Self {
        let c = &plant.contact;
        Self {
            tool_radius_m: c.tool_radius_m,
            static_friction: c
                .static_friction_coefficient
                .unwrap_or(c.friction_coefficient),
        }
    }
}

impl MetricsAccumulator {
    /// An empty accumulator for a run on `contour` with the rig's tool and contact, started at
    /// `start_s` of simulated time. The contour's truth is used only by the metrics marked
    /// "truth".
    pub fn new(contour: &Arc<Contour>, rig: MetricsRig, start_s: f64) -> Self {
        let junctions = match contour.segment_starts_m() {
            [_, first, .., last] => Some((*first, *last)),
            [_, only] => Some((*only, *only)),
            _ => None,
        };
        Self {
            sums: WindowSums::default(),
            chatter_lpf: None,
            sum_chatter2: 0.0,
            velocity_chatter_lpf: None,
            sum_velocity_chatter2: 0.0,
            moving: false,
            jam_run: 0.0,
            jam_max: 0.0,
            motion_start_s: None,
            tracking_start_s: None,
            distance: 0.0,
            tip_lpf: None,
            last_tip: None,
            junctions,
            junction: None,
            start_s,
            shape: ShapeTrace::new(contour.clone(), rig.tool_radius_m),
            truth: contour.clone(),
            rig,
            gate_close_theta: None,
            gate_was_open: false,
        }
    }

    /// Takes one tick; only tracking ticks count.
    pub fn push(&mut self, s: &Sample) {
        let Some(terms) = TickTerms::of(s) else {
            return;
        };
        let t = &s.tel;
        let v_c = t.v_c_target_m_s;
        let t0 = *self.tracking_start_s.get_or_insert(t.time_s);
        if self.junction.is_none() {
            // The last junction in the direction of travel the run started tracking in.
            self.junction = self.junctions.map(|(first, last)| {
                if v_c < 0.0 {
                    JunctionWatch::new(first, -1.0, &self.truth)
                } else {
                    JunctionWatch::new(last, 1.0, &self.truth)
                }
            });
        }
        self.sums.add(&terms);
        let tau = Vec2::new(t.tau1_nm, t.tau2_nm);
        let lpf = self.chatter_lpf.get_or_insert_with(|| {
            LowPass2::new(
                2.0 * core::f64::consts::PI * CHATTER_CUTOFF_HZ,
                CONTROL_DT_SECS,
                tau,
            )
        });
        let residual = tau - lpf.step(tau);
        self.sum_chatter2 += residual.norm_squared();
        let v = t.tangent_velocity_m_s;
        let vlpf = self.velocity_chatter_lpf.get_or_insert_with(|| {
            LowPass::new(
                2.0 * core::f64::consts::PI * CHATTER_CUTOFF_HZ,
                CONTROL_DT_SECS,
                v,
            )
        });
        let v_residual = v - vlpf.step(v);
        self.sum_velocity_chatter2 += v_residual * v_residual;
        let vt = t.tangent_velocity_m_s * v_c.signum();
        if vt > 0.5 * v_c.abs() && !self.moving {
            self.moving = true;
            self.motion_start_s = Some(t.time_s - t0);
        }
        let stalled = self.moving && vt < 0.1 * v_c.abs();
        if stalled {
            self.jam_run += CONTROL_DT_SECS;
            self.jam_max = self.jam_max.max(self.jam_run);
        } else {
            self.jam_run = 0.0;
        }
        if let Some(j) = &mut self.junction {
            j.push(s, stalled, CONTROL_DT_SECS, self.rig.static_friction);
        }
        if self.gate_was_open && !t.estimator_gate_open {
            self.gate_close_theta = Some(t.theta_n_rad);
        }
        self.gate_was_open = t.estimator_gate_open;
        self.shape.push(s);
        let raw_tip = Vec2::new(t.tip_x_m, t.tip_y_m);
        let tip_lpf = self.tip_lpf.get_or_insert_with(|| {
            LowPass2::new(
                2.0 * core::f64::consts::PI * DISTANCE_FILTER_HZ,
                CONTROL_DT_SECS,
                raw_tip,
            )
        });
        let tip = tip_lpf.step(raw_tip);
        if self.sums.ticks() % DISTANCE_EVERY_TICKS == 1 {
            if let Some(last) = self.last_tip {
                self.distance += (tip - last).norm();
            }
            self.last_tip = Some(tip);
        }
    }

    /// The shape measured so far.
    pub fn shape(&self) -> &ShapeTrace {
        &self.shape
    }

    /// The metrics of what was pushed, for a run that stopped for `stop` (if it did).
    pub fn finish(&self, stop: Option<StopReason>) -> Metrics {
        let n = self.sums.ticks().max(1) as f64;
        let mut m = Metrics {
            torque_chatter_nm: (self.sum_chatter2 / n).sqrt(),
            velocity_chatter_mm_s: (self.sum_velocity_chatter2 / n).sqrt() * 1e3,
            jam_time_s: self.jam_max,
            motion_start_s: self.motion_start_s,
            last_junction_stall_s: self.junction.as_ref().map_or(0.0, |j| j.stall_max),
            last_junction_min_tangent_force_n: self
                .junction
                .as_ref()
                .and_then(JunctionWatch::lowest_force),
            distance_mm: self.distance * 1e3,
            gate_close_theta_n_deg: self.gate_close_theta.map(f64::to_degrees),
            last_junction_wedge_margin_deg: self
                .junction
                .as_ref()
                .and_then(|j| j.wedge_margin)
                .map(f64::to_degrees),
            shape_error_rms_mm: self.shape.error_rms_mm(),
            shape_error_max_mm: self.shape.error_max_mm(),
            end_reached: stop == Some(StopReason::EndOfContour),
            safety_stop: stop.filter(StopReason::is_fault).map(|s| s.to_string()),
            stop: stop.map(|s| s.to_string()),
            stop_kind: stop.map(|s| s.kind()),
            tracking_start_s: self.tracking_start_s.map(|t| t - self.start_s),
            ..Metrics::default()
        };
        self.sums.fill(&mut m);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::percentile;

    #[test]
    fn percentile_is_nearest_rank() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(percentile(&v, 99.0), 198.0);
        assert_eq!(percentile(&v, 100.0), 200.0);
        assert_eq!(percentile(&[], 99.0), 0.0);
    }
}
