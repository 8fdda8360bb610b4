//! The metrics panel: the run's metrics as the telemetry thread's one observer has them (live,
//! then its summary), the windowed ones over the plot window, and the previous run's beside
//! them for A/B. Rows come from the metrics table (`sim::METRICS`).

use super::history::History;
use crate::telemetry::MetricsReport;
use control::ControllerParams;
use egui::RichText;
use sim::metrics::{MetricType, WindowSums};
use sim::{METRICS, MetricValue, Metrics};

/// The run on the rig, as the telemetry thread reports it.
#[derive(Clone, Debug, Default)]
pub struct RunMetrics {
    /// The latest report of the run (its live figures, or its summary once it ended).
    pub report: Option<MetricsReport>,
    /// The set in force at the run's last tracking tick.
    pub params: Option<ControllerParams>,
}

impl RunMetrics {
    /// The run's metrics: its summary once it ended, else the live figures; `None` before a
    /// report came.
    pub fn current(&self) -> Option<&Metrics> {
        self.report.as_ref().map(|r| &r.metrics)
    }

    /// The run's summary, once it ended (what `contourlab run --json` gives for the same set,
    /// seed and workpiece, bit for bit).
    pub fn summary(&self) -> Option<&Metrics> {
        self.report.as_ref().filter(|r| r.ended).map(|r| &r.metrics)
    }
}

/// A run kept after Reset, for the faded overlay in the plots and the metrics' A/B column.
pub struct PreviousRun {
    /// Its plotted signals.
    pub history: History,
    /// Its metrics (its summary, or the live figures at Reset if it had not stopped).
    pub metrics: Option<Metrics>,
    /// The set in force at its last tracking tick (edits made after it stopped are not its);
    /// `None` for a recording without its parameter file.
    pub params: Option<ControllerParams>,
    /// When it was started, s; the overlay lines this up with the start of the run on the rig.
    pub start_s: Option<f64>,
    /// What it is ("the run before Reset", "recording FILE").
    pub label: String,
}

/// The windowed metrics ([`sim::metrics::MetricSpec::windowed`]) over `[t0, t1]` of a
/// history, by the same sums as the run's ([`WindowSums`]) over the window's tracking ticks;
/// `None` without any there. The other metrics of the result are their defaults, not shown.
pub fn window_metrics(history: &History, t0: f64, t1: f64) -> Option<Metrics> {
    let mut sums = WindowSums::default();
    for r in history.rows_in(t0, t1) {
        if let Some(t) = r.terms() {
            sums.add(&t);
        }
    }
    if sums.ticks() == 0 {
        return None;
    }
    let mut m = Metrics::default();
    sums.fill(&mut m);
    Some(m)
}

/// Simulated seconds between two computations of the window's metrics.
const WINDOW_REFRESH_S: f64 = 0.25;

/// The metrics panel's state.
#[derive(Default)]
pub struct MetricsPanel {
    /// The run on the rig.
    pub run: RunMetrics,
    /// The window's metrics, and the (end time, length) of the window they were taken over.
    window: Option<(Option<Metrics>, f64, f64)>,
}

impl MetricsPanel {
    /// Forgets the run (a new one started, or the rig was reset).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// The window's metrics over the last `window_s` of `history`, recomputed a few times a
    /// second of simulated time.
    fn windowed(&mut self, history: &History, window_s: f64) -> Option<Metrics> {
        let t1 = history.latest_t().unwrap_or(0.0);
        let stale = self
            .window
            .as_ref()
            .is_none_or(|(_, at, len)| (t1 - at).abs() >= WINDOW_REFRESH_S || *len != window_s);
        if stale {
            self.window = Some((window_metrics(history, t1 - window_s, t1), t1, window_s));
        }
        self.window.as_ref().and_then(|(m, _, _)| m.clone())
    }

    /// The panel: the run's state line, which parameters differ from the previous run, and a
    /// row per metric of the table (texts are in the state line): this run, the window, the
    /// previous run.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        history: &History,
        window_s: f64,
        applied: &ControllerParams,
        previous: Option<&PreviousRun>,
    ) {
        let win = self.windowed(history, window_s);
        let this = self.run.current().cloned();
        match (self.run.summary(), &this) {
            (Some(m), _) => ui.label(
                RichText::new(match (m.stop_kind, &m.stop) {
                    (Some(kind), Some(text)) => format!("run ended ({}): {text}", kind.name()),
                    _ => "run ended: reset before it stopped".into(),
                })
                .strong(),
            ),
            (None, Some(_)) => ui.label("live, over the tracking phase"),
            (None, None) => ui.label("no run yet"),
        };
        if let Some(p) = previous {
            ui.label(match &p.params {
                None => format!(
                    "previous run ({}): its parameters were not recorded",
                    p.label
                ),
                Some(params) => {
                    let diffs: Vec<String> =
                        params.changes(applied).map(|c| c.to_string()).collect();
                    if diffs.is_empty() {
                        format!("previous run ({}): same parameters", p.label)
                    } else {
                        format!("previous run ({}) -> this: {}", p.label, diffs.join(", "))
                    }
                }
            });
        }
        let prev = previous.and_then(|p| p.metrics.as_ref());
        egui::Grid::new("metrics")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                ui.label("");
                ui.label(RichText::new("this run").strong());
                ui.label(RichText::new(format!("last {:.0} s", window_s)).strong());
                ui.label(RichText::new("previous").strong());
                ui.end_row();
                for spec in METRICS.iter().filter(|m| m.kind != MetricType::Text) {
                    let label = if spec.unit.is_empty() {
                        spec.label.to_string()
                    } else {
                        format!("{} [{}]", spec.label, spec.unit)
                    };
                    ui.label(label).on_hover_text(format!(
                        "{}\n`{}`{}",
                        spec.meaning.trim(),
                        spec.key,
                        if spec.figure.is_empty() {
                            String::new()
                        } else {
                            format!("; thesis: {}", spec.figure)
                        }
                    ));
                    let shown = |m: Option<&Metrics>| {
                        m.map_or(MetricValue::Absent, |m| (spec.get)(m)).to_string()
                    };
                    ui.monospace(shown(this.as_ref()));
                    ui.monospace(if spec.windowed {
                        shown(win.as_ref())
                    } else {
                        "-".into()
                    });
                    ui.monospace(shown(prev));
                    ui.end_row();
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
    use std::sync::Arc;

    /// The "last N s" column is the run's definitions over the window: for the window of
    /// 20-40 s and for one that holds the whole run, every windowed metric equals what the
    /// same sums give over the same tracking ticks (taken as the history stores them: f32),
    /// and over the whole run it is the run's own value to f32 precision.
    #[test]
    fn every_windowed_value_is_the_runs_definition_over_the_window() {
        let params = RunConfig::preset(sim::DEFAULT_PRESET).unwrap().params;
        let wp = Arc::new(Workpiece::thesis().unwrap().clone());
        let setup = RunSetup::new(params, PlantParams::shipped().unwrap(), wp, 1);
        let mut history = History::new(60_000);
        let mut samples = Vec::new();
        let run = setup
            .run(
                50.0,
                || false,
                |s, _| {
                    history.push(s);
                    samples.push(*s);
                },
            )
            .metrics;
        let windowed: Vec<_> = METRICS.iter().filter(|m| m.windowed).collect();
        assert!(windowed.len() >= 10, "{}", windowed.len());
        for (t0, t1) in [(20.0, 40.0), (0.0, 50.0)] {
            let w = window_metrics(&history, t0, t1).expect("tracking ticks");
            let mut sums = WindowSums::default();
            for s in samples
                .iter()
                .filter(|s| s.tel.time_s >= t0 && s.tel.time_s <= t1)
            {
                if let Some(t) = sim::metrics::TickTerms::of(s) {
                    sums.add(&super::super::history::as_stored(&t));
                }
            }
            let mut expected = Metrics::default();
            sums.fill(&mut expected);
            for spec in &windowed {
                assert_eq!(
                    (spec.get)(&w),
                    (spec.get)(&expected),
                    "{} over {t0}-{t1} s",
                    spec.key
                );
            }
        }
        let whole = window_metrics(&history, 0.0, 50.0).expect("tracking ticks");
        assert!(run.contact_loss_time_s > 0.0 && run.velocity_overshoot_mm_s > 0.0);
        for spec in &windowed {
            let (a, b) = (
                (spec.get)(&whole).number().unwrap_or(f64::NAN),
                (spec.get)(&run).number().unwrap_or(f64::NAN),
            );
            assert!(
                (a - b).abs() <= 1e-5 * b.abs().max(1.0),
                "{}: window {a} vs run {b}",
                spec.key
            );
        }
    }
}
