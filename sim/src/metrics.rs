//! The metrics of Section 3.3, over the tracking phase, from the controller's own signals.

use crate::rig::CONTROL_DT_SECS;
use control::{ControllerParams, LowPass2, Phase, StopReason, Telemetry, Vec2};
use serde::Serialize;

/// Cut-off of the low-pass whose residual counts as torque chatter, Hz.
pub const CHATTER_CUTOFF_HZ: f64 = 50.0;

/// Metrics of one run. Key names are the command line's JSON keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// Mean of the measured tangent velocity `t·ẋ`, mm/s.
    pub mean_tangent_velocity_mm_s: f64,
    /// RMS of the norm of the velocity error `e_v` (2.37), mm/s.
    pub rms_velocity_error_mm_s: f64,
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
    /// Longest stretch with tangent velocity below 10% of v_c after the tool first reached half
    /// of v_c, s.
    pub jam_time_s: f64,
    /// Time with the measured force below the contact-lost level, s.
    pub contact_loss_time_s: f64,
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
    sum_fn: f64,
    sum_fe2: f64,
    sum_abs_ft: f64,
    max_dis: f64,
    excess: Vec<f64>,
    chatter_lpf: Option<LowPass2>,
    sum_chatter2: f64,
    moving: bool,
    jam_run: f64,
    jam_max: f64,
    loss: f64,
    distance: f64,
    tip_lpf: Option<LowPass2>,
    last_tip: Option<Vec2>,
}

/// Cut-off of the tip-position filter for `distance_mm`, Hz.
const DISTANCE_FILTER_HZ: f64 = 5.0;
/// Ticks between the samples whose spacing adds up to `distance_mm`.
const DISTANCE_EVERY_TICKS: u64 = 50;

impl MetricsAccumulator {
    /// An empty accumulator for a run with these parameters.
    pub fn new(params: &ControllerParams) -> Self {
        Self {
            v_c: params.velocity.v_c_mm_s * 1e-3,
            dt: CONTROL_DT_SECS,
            n: 0,
            sum_vt: 0.0,
            sum_ev2: 0.0,
            sum_fn: 0.0,
            sum_fe2: 0.0,
            sum_abs_ft: 0.0,
            max_dis: 0.0,
            excess: Vec::new(),
            chatter_lpf: None,
            sum_chatter2: 0.0,
            moving: false,
            jam_run: 0.0,
            jam_max: 0.0,
            loss: 0.0,
            distance: 0.0,
            tip_lpf: None,
            last_tip: None,
        }
    }

    /// Takes one tick's telemetry; only tracking ticks count.
    pub fn push(&mut self, t: &Telemetry) {
        if t.phase != Phase::Tracking {
            return;
        }
        self.n += 1;
        self.sum_vt += t.tangent_velocity_m_s;
        self.sum_ev2 += t.velocity_error_m_s * t.velocity_error_m_s;
        self.sum_fn += t.force_normal_n;
        let fe = t.f_ref_n - t.force_normal_n;
        self.sum_fe2 += fe * fe;
        self.sum_abs_ft += t.force_tangent_n.abs();
        self.max_dis = self.max_dis.max(t.tangent_disturbance_n.abs());
        if t.v_c_m_s == self.v_c {
            self.excess
                .push((t.tangent_velocity_m_s - self.v_c) * self.v_c.signum());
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
        let vt = t.tangent_velocity_m_s * self.v_c.signum();
        if vt > 0.5 * self.v_c.abs() {
            self.moving = true;
        }
        if self.moving && vt < 0.1 * self.v_c.abs() {
            self.jam_run += self.dt;
            self.jam_max = self.jam_max.max(self.jam_run);
        } else {
            self.jam_run = 0.0;
        }
        if !t.in_contact {
            self.loss += self.dt;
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

    /// The metrics of what was pushed.
    pub fn finish(&self, stop: Option<StopReason>, tracking_start_s: Option<f64>) -> Metrics {
        let n = self.n.max(1) as f64;
        Metrics {
            mean_tangent_velocity_mm_s: self.sum_vt / n * 1e3,
            rms_velocity_error_mm_s: (self.sum_ev2 / n).sqrt() * 1e3,
            mean_normal_force_n: self.sum_fn / n,
            rms_force_error_n: (self.sum_fe2 / n).sqrt(),
            mean_abs_tangent_force_n: self.sum_abs_ft / n,
            max_abs_tangent_disturbance_n: self.max_dis,
            velocity_overshoot_mm_s: percentile(&self.excess, OVERSHOOT_PERCENTILE) * 1e3,
            torque_chatter_nm: (self.sum_chatter2 / n).sqrt(),
            jam_time_s: self.jam_max,
            contact_loss_time_s: self.loss,
            distance_mm: self.distance * 1e3,
            end_reached: stop == Some(StopReason::EndOfContour),
            safety_stop: stop.filter(StopReason::is_fault).map(|s| s.to_string()),
            stop: stop.map(|s| s.to_string()),
            tracking_start_s,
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
