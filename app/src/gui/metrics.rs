//! The metrics panel: the `run` metrics live over the tracking phase, a few of them over the
//! plot window, a summary when a run ends, and the previous run's beside them for A/B.

use super::Workbench;
use super::history::History;
use control::{ControllerParams, PARAMS, Phase};
use egui::RichText;
use sim::signals;
use sim::{Contour, Metrics, MetricsAccumulator, Sample};

/// Seconds of simulated time between two refreshes of the live metrics (their percentile
/// copies the run's velocity excesses).
const REFRESH_S: f64 = 0.25;

/// The metrics of the run on the rig, accumulated tick by tick from the first tracking tick.
#[derive(Default)]
pub struct LiveMetrics {
    acc: Option<MetricsAccumulator>,
    cached: Option<Metrics>,
    cached_at_s: f64,
    /// The metrics of the run when it stopped (what `run` would print), kept until Reset.
    pub summary: Option<Metrics>,
    /// The set in force at the run's last tracking tick.
    pub params: Option<ControllerParams>,
}

impl LiveMetrics {
    /// Takes one tick. Accumulation starts at the first tracking tick, with the parameters
    /// in force then (their v_c is the one "steady" compares against).
    pub fn push(&mut self, s: &Sample, params: &ControllerParams, contour: &Contour) {
        if self.acc.is_none() && s.tel.phase == Phase::Tracking && self.summary.is_none() {
            self.acc = Some(MetricsAccumulator::new(params, contour));
        }
        let Some(acc) = self.acc.as_mut() else {
            return;
        };
        acc.push(s);
        if s.tel.phase == Phase::Tracking {
            self.params = Some(*params);
        }
        if s.tel.phase == Phase::Stopped {
            self.summary = Some(acc.finish(s.tel.stop));
            self.acc = None;
            self.cached = None;
        } else if self.cached.is_none() || s.tel.time_s - self.cached_at_s >= REFRESH_S {
            self.cached = Some(acc.finish(None));
            self.cached_at_s = s.tel.time_s;
        }
    }

    /// The run's metrics: its summary once it stopped, else the live figures (refreshed every
    /// quarter second), `None` before tracking.
    pub fn current(&self) -> Option<&Metrics> {
        self.summary.as_ref().or(self.cached.as_ref())
    }

    /// Forgets the run.
    pub fn clear(&mut self) {
        *self = Self::default();
    }
}

/// A run kept after Reset, for the faded overlay in the plots and the metrics' A/B column.
pub struct PreviousRun {
    /// Its plotted signals.
    pub history: History,
    /// Its metrics (its summary, or the live figures at Reset if it had not stopped).
    pub metrics: Option<Metrics>,
    /// The set in force at its last tracking tick (edits made after it stopped are not its).
    pub params: ControllerParams,
    /// When it was started (its first tick out of Idle), s; the overlay lines this up with
    /// the start of the run on the rig.
    pub start_s: Option<f64>,
}

/// Metrics over the plot window, from the plotted signals of its tracking ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindowMetrics {
    /// Tracking ticks in the window.
    pub ticks: usize,
    /// Mean of `t·ẋ`, mm/s.
    pub mean_tangent_velocity_mm_s: f64,
    /// RMS of `t·ẋ - v_c`, mm/s.
    pub rms_tangent_velocity_error_mm_s: f64,
    /// Mean of `n·F_m`, N.
    pub mean_normal_force_n: f64,
    /// RMS of `f_ref - n·F_m`, N.
    pub rms_force_error_n: f64,
    /// Mean of `|t·F_m|`, N.
    pub mean_abs_tangent_force_n: f64,
    /// Largest `|t·F̂_dis|`, N.
    pub max_abs_tangent_disturbance_n: f64,
    /// RMS of the velocity error norm `|e_v|` (2.37), mm/s.
    pub rms_velocity_error_mm_s: f64,
    /// Time the measured force said no contact, s.
    pub contact_loss_s: f64,
}

/// Index of a plotted signal by name.
fn plotted_index(name: &str) -> Option<usize> {
    signals::plotted().position(|(s, _)| s.name == name)
}

impl History {
    /// [`WindowMetrics`] over `[t0, t1]` (`None` without tracking ticks there).
    pub fn window_metrics(&self, t0: f64, t1: f64) -> Option<WindowMetrics> {
        let idx = |n| plotted_index(n);
        let (vt, vc, fnm, fref, ft, dis) = (
            idx("tangent_velocity_m_s")?,
            idx("v_c_m_s")?,
            idx("force_normal_n")?,
            idx("f_ref_n")?,
            idx("force_tangent_n")?,
            idx("tangent_disturbance_n")?,
        );
        let mut w = WindowMetrics::default();
        let (mut sum_ev2, mut sum_fe2, mut sum_e2) = (0.0, 0.0, 0.0);
        for r in self.rows_in(t0, t1).filter(|r| r.tracking) {
            let v = |i: usize| f64::from(r.values[i]);
            w.ticks += 1;
            w.mean_tangent_velocity_mm_s += v(vt);
            sum_ev2 += (v(vt) - v(vc)).powi(2);
            w.mean_normal_force_n += v(fnm);
            sum_fe2 += (v(fref) - v(fnm)).powi(2);
            w.mean_abs_tangent_force_n += v(ft).abs();
            w.max_abs_tangent_disturbance_n = w.max_abs_tangent_disturbance_n.max(v(dis).abs());
            sum_e2 += (f64::from(r.velocity_error_m_s) * 1e3).powi(2);
            if !r.in_contact {
                w.contact_loss_s += sim::CONTROL_DT_SECS;
            }
        }
        if w.ticks == 0 {
            return None;
        }
        let n = w.ticks as f64;
        w.mean_tangent_velocity_mm_s /= n;
        w.rms_tangent_velocity_error_mm_s = (sum_ev2 / n).sqrt();
        w.mean_normal_force_n /= n;
        w.rms_force_error_n = (sum_fe2 / n).sqrt();
        w.mean_abs_tangent_force_n /= n;
        w.rms_velocity_error_mm_s = (sum_e2 / n).sqrt();
        Some(w)
    }
}

/// A metric's text, 3 decimals; "-" when absent.
fn num(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.3}"))
}

impl Workbench {
    pub(super) fn metrics_ui(&mut self, ui: &mut egui::Ui) {
        let this = self.live.current().cloned();
        let (t1, t0) = {
            let t1 = self.history.latest_t().unwrap_or(0.0);
            (t1, t1 - self.window_s)
        };
        let win = self.history.window_metrics(t0, t1);
        let prev = self.previous.as_ref().and_then(|p| p.metrics.clone());
        match (&self.live.summary, &this) {
            (Some(m), _) => ui.label(
                RichText::new(format!(
                    "run ended: {}",
                    m.stop.as_deref().unwrap_or("duration over")
                ))
                .strong(),
            ),
            (None, Some(_)) => ui.label("live, over the tracking phase"),
            (None, None) => ui.label("no tracking yet"),
        };
        if let Some(p) = &self.previous {
            let diffs: Vec<String> = PARAMS
                .iter()
                .filter(|s| (s.get)(&p.params) != (s.get)(&self.applied))
                .map(|s| {
                    format!(
                        "{} {} -> {}",
                        s.symbol,
                        (s.get)(&p.params),
                        (s.get)(&self.applied)
                    )
                })
                .collect();
            ui.label(if diffs.is_empty() {
                "previous run: same parameters".to_string()
            } else {
                format!("previous run -> this: {}", diffs.join(", "))
            });
        }
        type Get = fn(&Metrics) -> Option<f64>;
        type WinGet = fn(&WindowMetrics) -> f64;
        let rows: [(&str, Get, Option<WinGet>); 13] = [
            (
                "mean t·v [mm/s]",
                |m| Some(m.mean_tangent_velocity_mm_s),
                Some(|w| w.mean_tangent_velocity_mm_s),
            ),
            (
                "RMS e_v [mm/s]",
                |m| Some(m.rms_velocity_error_mm_s),
                Some(|w| w.rms_velocity_error_mm_s),
            ),
            (
                "RMS t·v - v_c [mm/s]",
                |m| Some(m.rms_tangent_velocity_error_mm_s),
                Some(|w| w.rms_tangent_velocity_error_mm_s),
            ),
            (
                "mean n·F [N]",
                |m| Some(m.mean_normal_force_n),
                Some(|w| w.mean_normal_force_n),
            ),
            (
                "RMS force error [N]",
                |m| Some(m.rms_force_error_n),
                Some(|w| w.rms_force_error_n),
            ),
            (
                "mean |t·F| [N]",
                |m| Some(m.mean_abs_tangent_force_n),
                Some(|w| w.mean_abs_tangent_force_n),
            ),
            (
                "max |t·F_dis| [N]",
                |m| Some(m.max_abs_tangent_disturbance_n),
                Some(|w| w.max_abs_tangent_disturbance_n),
            ),
            (
                "overshoot p99 [mm/s]",
                |m| Some(m.velocity_overshoot_mm_s),
                None,
            ),
            ("torque chatter [N m]", |m| Some(m.torque_chatter_nm), None),
            (
                "velocity chatter [mm/s]",
                |m| Some(m.velocity_chatter_mm_s),
                None,
            ),
            ("jam [s]", |m| Some(m.jam_time_s), None),
            (
                "contact loss [s]",
                |m| Some(m.contact_loss_time_s),
                Some(|w| w.contact_loss_s),
            ),
            ("distance [mm]", |m| Some(m.distance_mm), None),
        ];
        egui::Grid::new("metrics")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                ui.label("");
                ui.label(RichText::new("this run").strong());
                ui.label(RichText::new(format!("last {:.0} s", self.window_s)).strong());
                ui.label(RichText::new("previous").strong());
                ui.end_row();
                for (label, get, win_get) in rows {
                    ui.label(label);
                    ui.monospace(num(this.as_ref().and_then(get)));
                    ui.monospace(num(win_get.zip(win).map(|(g, w)| g(&w))));
                    ui.monospace(num(prev.as_ref().and_then(get)));
                    ui.end_row();
                }
                ui.label("end reached");
                let yes = |m: &Option<Metrics>| {
                    m.as_ref()
                        .map_or("-", |m| if m.end_reached { "yes" } else { "no" })
                };
                ui.monospace(yes(&this));
                ui.label("");
                ui.monospace(yes(&prev));
                ui.end_row();
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
    use std::sync::Arc;

    /// Over a window that holds the whole run, the window's metrics are the run's (to the f32
    /// precision the history keeps).
    #[test]
    fn a_window_over_the_whole_run_gives_the_run_metrics() {
        let params = RunConfig::preset(sim::DEFAULT_PRESET).unwrap().params;
        let wp = Arc::new(Workpiece::thesis().unwrap().clone());
        let setup = RunSetup::new(params, PlantParams::shipped().unwrap(), wp, 1);
        let mut history = History::new(30_000);
        let run = setup.run(25.0, || false, |s| history.push(s)).metrics;
        let w = history.window_metrics(0.0, 25.0).expect("tracking ticks");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * b.abs().max(1.0);
        assert!(close(
            w.mean_tangent_velocity_mm_s,
            run.mean_tangent_velocity_mm_s
        ));
        assert!(close(w.mean_normal_force_n, run.mean_normal_force_n));
        assert!(
            close(w.rms_velocity_error_mm_s, run.rms_velocity_error_mm_s),
            "{} vs {}",
            w.rms_velocity_error_mm_s,
            run.rms_velocity_error_mm_s
        );
        assert!(run.contact_loss_time_s > 0.0);
        assert!(close(w.contact_loss_s, run.contact_loss_time_s));
    }
}
