//! The metrics of Section 3.3, over the tracking phase, from the controller's own signals (as
//! the thesis computed them from its recordings), plus a few from the plant's truth that the
//! real rig could not measure (`separation_time_s`) or that locate an event on the contour
//! (`last_junction_*`). None of them feeds back into the run.

use crate::rig::{CONTROL_DT_SECS, Sample};
use crate::workpiece::Contour;
use control::{ControllerParams, LowPass, LowPass2, Phase, StopReason, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Cut-off of the low-pass whose residual counts as chatter (torque and velocity), Hz.
pub const CHATTER_CUTOFF_HZ: f64 = 50.0;

/// Metrics of one run. Key names are the command line's JSON keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean of the measured tangent velocity `t·ẋ`, mm/s.
    pub mean_tangent_velocity_mm_s: f64,
    /// RMS of the norm of the velocity error `e_v` (2.37), mm/s, over the tracking phase (the
    /// thesis's figure, ramp included).
    pub rms_velocity_error_mm_s: f64,
    /// RMS of the tangent velocity error `t·ẋ - v_c` once the ramp has reached v_c, mm/s (the
    /// same without the ramp and without the normal component).
    pub rms_tangent_velocity_error_mm_s: f64,
    /// Mean of the measured normal force `n·F_m`, N.
    pub mean_normal_force_n: f64,
    /// RMS of `f_ref - n·F_m`, N.
    pub rms_force_error_n: f64,
    /// Mean of `|t·F_m|`, N.
    pub mean_abs_tangent_force_n: f64,
    /// Largest `|t·F̂_dis|` (2.44), N.
    pub max_abs_tangent_disturbance_n: f64,
    /// Velocity overshoot: the 99th percentile of the excess of the tangent velocity over v_c,
    /// once the ramp has reached v_c, mm/s. A percentile rather than the maximum because single
    /// stick-slip spikes make the maximum a matter of luck (see README, "Metrics").
    pub velocity_overshoot_mm_s: f64,
    /// RMS of the joint torques' residual above a 50 Hz first-order low-pass
    /// ([`CHATTER_CUTOFF_HZ`]), norm over both joints, N m.
    pub torque_chatter_nm: f64,
    /// RMS of the measured tangent velocity's residual above the same 50 Hz first-order
    /// low-pass, mm/s: the "higher frequency oscillations of the tooltip velocity" of Section
    /// 3.3.1, what a wider velocity-estimate filter lets through. (Absent from reports written
    /// before it existed: reads as 0.)
    #[serde(default)]
    pub velocity_chatter_mm_s: f64,
    /// Longest stretch with tangent velocity below 10% of v_c after the tool first reached half
    /// of v_c, s.
    pub jam_time_s: f64,
    /// Time with the measured force below the contact-lost level, s (what the controller
    /// sees).
    pub contact_loss_time_s: f64,
    /// Time with the tool truly apart from the workpiece, s (the plant's truth).
    pub separation_time_s: f64,
    /// Time the contact-loss reaction (`[recovery]`) spent searching for the surface, s.
    pub search_time_s: f64,
    /// Seconds from the start of tracking until the tangent velocity first reached half of
    /// v_c (None if it never did).
    pub motion_start_s: Option<f64>,
    /// Longest stretch with the tangent velocity below 10% of v_c while the tool is within
    /// 15 mm before to 5 mm after the contour's last junction (in the direction of travel;
    /// the thesis's "corner towards the end of the contour"), s.
    pub last_junction_stall_s: f64,
    /// Lowest measured tangent force `t·F_m` within 1 s before and after the tool first
    /// reaches the contour's last junction, N (None if it never did).
    pub last_junction_min_tangent_force_n: Option<f64>,
    /// Length of the measured tip path, mm: the encoder tip position low-passed at 5 Hz and
    /// sampled every 50 ms, so that encoder noise does not add up.
    pub distance_mm: f64,
    /// Whether the tool reached the end of the contour.
    pub end_reached: bool,
    /// The fault that stopped the run, if one did (a safety stop: velocity limit, non-finite
    /// value, workspace, singularity, no contact, unreachable start).
    pub safety_stop: Option<String>,
    /// Why the run stopped, whatever the reason (end of contour, operator, fault); `None` if it
    /// ran for its whole duration.
    pub stop: Option<String>,
    /// When tracking began, s (None if it never did).
    pub tracking_start_s: Option<f64>,
}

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

/// Accumulates [`Metrics`] sample by sample, without storing the samples.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    v_c: f64,
    dt: f64,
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
    chatter_lpf: Option<LowPass2>,
    sum_chatter2: f64,
    velocity_chatter_lpf: Option<LowPass>,
    sum_velocity_chatter2: f64,
    moving: bool,
    jam_run: f64,
    jam_max: f64,
    loss: f64,
    separation: f64,
    search: f64,
    motion_start_s: Option<f64>,
    tracking_start_s: Option<f64>,
    distance: f64,
    tip_lpf: Option<LowPass2>,
    last_tip: Option<Vec2>,
    junction: Option<JunctionWatch>,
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
    /// Ticks left to watch after it was reached, and the lowest force so far.
    after: Option<(usize, f64)>,
}

impl JunctionWatch {
    fn new(contour: &Contour, v_c: f64) -> Option<Self> {
        let starts = contour.segment_starts_m();
        let s_m = if v_c < 0.0 {
            *starts.get(1)?
        } else if starts.len() >= 2 {
            *starts.last()?
        } else {
            return None;
        };
        Some(Self {
            s_m,
            dir: if v_c < 0.0 { -1.0 } else { 1.0 },
            stall_run: 0.0,
            stall_max: 0.0,
            before: VecDeque::with_capacity(JUNCTION_FORCE_WINDOW_TICKS),
            after: None,
        })
    }

    fn push(&mut self, s: &Sample, stalled: bool, dt: f64) {
        // Distance to the junction along the direction of travel: > 0 before it.
        let to_go = (self.s_m - s.truth.s_m) * self.dir;
        let near = to_go <= JUNCTION_STALL_WINDOW_M.0 && to_go >= -JUNCTION_STALL_WINDOW_M.1;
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

impl MetricsAccumulator {
    /// An empty accumulator for a run with these parameters on this contour.
    pub fn new(params: &ControllerParams, contour: &Contour) -> Self {
        let v_c = params.velocity.v_c_mm_s * 1e-3;
        Self {
            v_c,
            dt: CONTROL_DT_SECS,
            n: 0,
            sum_vt: 0.0,
            sum_ev2: 0.0,
            n_steady: 0,
            sum_et2: 0.0,
            sum_fn: 0.0,
            sum_fe2: 0.0,
            sum_abs_ft: 0.0,
            max_dis: 0.0,
            excess: Vec::new(),
            chatter_lpf: None,
            sum_chatter2: 0.0,
            velocity_chatter_lpf: None,
            sum_velocity_chatter2: 0.0,
            moving: false,
            jam_run: 0.0,
            jam_max: 0.0,
            loss: 0.0,
            search: 0.0,
            separation: 0.0,
            motion_start_s: None,
            tracking_start_s: None,
            distance: 0.0,
            tip_lpf: None,
            last_tip: None,
            junction: JunctionWatch::new(contour, v_c),
        }
    }

    /// Takes one tick; only tracking ticks count.
    pub fn push(&mut self, s: &Sample) {
        let t = &s.tel;
        if t.phase != Phase::Tracking {
            return;
        }
        let t0 = *self.tracking_start_s.get_or_insert(t.time_s);
        self.n += 1;
        self.sum_vt += t.tangent_velocity_m_s;
        self.sum_ev2 += t.velocity_error_m_s * t.velocity_error_m_s;
        self.sum_fn += t.force_normal_n;
        let fe = t.f_ref_n - t.force_normal_n;
        self.sum_fe2 += fe * fe;
        self.sum_abs_ft += t.force_tangent_n.abs();
        self.max_dis = self.max_dis.max(t.tangent_disturbance_n.abs());
        if t.v_c_m_s == self.v_c {
            let e = t.tangent_velocity_m_s - self.v_c;
            self.excess.push(e * self.v_c.signum());
            self.n_steady += 1;
            self.sum_et2 += e * e;
        }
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
        let vt = t.tangent_velocity_m_s * self.v_c.signum();
        if vt > 0.5 * self.v_c.abs() && !self.moving {
            self.moving = true;
            self.motion_start_s = Some(t.time_s - t0);
        }
        let stalled = self.moving && vt < 0.1 * self.v_c.abs();
        if stalled {
            self.jam_run += self.dt;
            self.jam_max = self.jam_max.max(self.jam_run);
        } else {
            self.jam_run = 0.0;
        }
        if !t.in_contact {
            self.loss += self.dt;
        }
        if s.truth.contacts == 0 {
            self.separation += self.dt;
        }
        if t.recovering {
            self.search += self.dt;
        }
        if let Some(j) = &mut self.junction {
            j.push(s, stalled, self.dt);
        }
        let raw_tip = Vec2::new(t.tip_x_m, t.tip_y_m);
        let tip_lpf = self.tip_lpf.get_or_insert_with(|| {
            LowPass2::new(
                2.0 * core::f64::consts::PI * DISTANCE_FILTER_HZ,
                CONTROL_DT_SECS,
                raw_tip,
            )
        });
        let tip = tip_lpf.step(raw_tip);
        if self.n % DISTANCE_EVERY_TICKS == 1 {
            if let Some(last) = self.last_tip {
                self.distance += (tip - last).norm();
            }
            self.last_tip = Some(tip);
        }
    }

    /// The metrics of what was pushed, for a run that stopped for `stop` (if it did).
    pub fn finish(&self, stop: Option<StopReason>) -> Metrics {
        let n = self.n.max(1) as f64;
        Metrics {
            mean_tangent_velocity_mm_s: self.sum_vt / n * 1e3,
            rms_velocity_error_mm_s: (self.sum_ev2 / n).sqrt() * 1e3,
            rms_tangent_velocity_error_mm_s: (self.sum_et2 / self.n_steady.max(1) as f64).sqrt()
                * 1e3,
            mean_normal_force_n: self.sum_fn / n,
            rms_force_error_n: (self.sum_fe2 / n).sqrt(),
            mean_abs_tangent_force_n: self.sum_abs_ft / n,
            max_abs_tangent_disturbance_n: self.max_dis,
            velocity_overshoot_mm_s: percentile(&self.excess, OVERSHOOT_PERCENTILE) * 1e3,
            torque_chatter_nm: (self.sum_chatter2 / n).sqrt(),
            velocity_chatter_mm_s: (self.sum_velocity_chatter2 / n).sqrt() * 1e3,
            jam_time_s: self.jam_max,
            contact_loss_time_s: self.loss,
            separation_time_s: self.separation,
            search_time_s: self.search,
            motion_start_s: self.motion_start_s,
            last_junction_stall_s: self.junction.as_ref().map_or(0.0, |j| j.stall_max),
            last_junction_min_tangent_force_n: self
                .junction
                .as_ref()
                .and_then(JunctionWatch::lowest_force),
            distance_mm: self.distance * 1e3,
            end_reached: stop == Some(StopReason::EndOfContour),
            safety_stop: stop.filter(StopReason::is_fault).map(|s| s.to_string()),
            stop: stop.map(|s| s.to_string()),
            tracking_start_s: self.tracking_start_s,
        }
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
