//! The Sweep panel: "what would K_v = 5..20 do on this workpiece, over four seeds", run on
//! low-priority threads beside the live run, plotted as a metric's mean and min-max over the
//! seeds against the parameter; Apply puts the chosen value into the live set.
//!
//! A sweep starts from the set on the panel (`edited`), the rig and the workpiece on the rig,
//! and each of its runs is a whole headless run from Start (the same as `contourlab sweep`).

use super::StatusLine;
use super::link::Link;
use super::log::EventLog;
use super::params::ParamsPanel;
use super::top_bar::level_colour;
use super::workspace::WorkspacePanel;
use crate::sweep_task::{SweepResult, SweepTask};
use control::PARAMS;
use egui::{Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints, Points, VLine};
use sim::RunSetup;
use sim::metrics::numeric_metric_keys;
use sim::sweep::{Axis, Sweep, SweepSpec, spread};

/// The panel's fields and the sweep it ran.
pub struct SweepPanel {
    /// Index in [`PARAMS`] of the swept parameter.
    pub param: usize,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Values.
    pub count: usize,
    /// Seeds, as typed (`1-4`, `1,3`).
    pub seeds: String,
    /// Simulated seconds per run.
    pub duration_s: f64,
    /// The metric plotted and chosen on (a key of `run --json`).
    pub metric: String,
    /// The metrics that can be plotted.
    metrics: Vec<String>,
    /// Whether the best value is the one with the highest mean (else the lowest).
    pub best_highest: bool,
    /// The sweep running, if one is.
    pub task: Option<SweepTask>,
    /// The last sweep's runs.
    pub result: Option<(std::sync::Arc<Sweep>, SweepResult)>,
    /// The chosen grid point of the result.
    pub chosen: Option<usize>,
    /// What the last action did or why it was refused.
    pub message: Option<StatusLine>,
}

/// The range a new sweep of `spec` proposes around the live value: half to twice it (K_v = 10
/// gives 5..20), inside the accepted range; the slider's range for a value of 0.
pub fn default_range(spec: &control::ParamSpec, live: &control::ControllerParams) -> (f64, f64) {
    let v = (spec.get)(live);
    if v > 0.0 {
        ((0.5 * v).max(spec.min), (2.0 * v).min(spec.max))
    } else {
        spec.slider
    }
}

impl SweepPanel {
    /// The panel on K_v around its value in `live`, four seeds of 150 s.
    pub fn new(live: &control::ControllerParams) -> Self {
        let param = PARAMS
            .iter()
            .position(|p| p.path == "velocity.k_v")
            .unwrap_or(0);
        let (from, to) = PARAMS
            .get(param)
            .map_or((0.0, 1.0), |p| default_range(p, live));
        Self {
            param,
            from,
            to,
            count: 8,
            seeds: "1-4".into(),
            duration_s: 150.0,
            metric: "rms_tangent_velocity_error_mm_s".into(),
            metrics: numeric_metric_keys().map(String::from).collect(),
            best_highest: false,
            task: None,
            result: None,
            chosen: None,
            message: None,
        }
    }
}

impl SweepPanel {
    /// Per grid point: the point's value and the metric's spread over the seeds.
    pub fn curve(&self) -> Vec<(f64, sim::sweep::Spread)> {
        let Some((sweep, result)) = &self.result else {
            return Vec::new();
        };
        let path = &sweep.spec.axes[0].path;
        sweep
            .points()
            .iter()
            .filter_map(|p| {
                let params = [(path.clone(), p[0])].into_iter().collect();
                spread(&result.runs, &params, &self.metric).map(|s| (p[0], s))
            })
            .collect()
    }

    /// The grid point with the best mean of the metric.
    fn best(&self) -> Option<usize> {
        let (sweep, _) = self.result.as_ref()?;
        let curve = self.curve();
        let best = curve.iter().max_by(|a, b| {
            let o = a.1.mean.total_cmp(&b.1.mean);
            if self.best_highest { o } else { o.reverse() }
        })?;
        sweep.points().iter().position(|p| p[0] == best.0)
    }
}

impl SweepPanel {
    /// Starts a sweep of the panel's fields over `edited` (the set on the instrument panel),
    /// the rig and the workpiece on it; a refused field is reported under the panel and
    /// nothing runs.
    pub fn start(
        &mut self,
        edited: &control::ControllerParams,
        rig: &WorkspacePanel,
        log: &mut EventLog,
        now_s: f64,
    ) {
        let p = &*self;
        let Some(spec) = PARAMS.get(p.param) else {
            return;
        };
        let seeds = match sim::sweep::parse_seeds(&p.seeds) {
            Ok(s) => s,
            Err(e) => {
                self.message = Some(StatusLine {
                    level: crate::telemetry::NoticeLevel::Error,
                    text: format!("seeds {e}"),
                });
                return;
            }
        };
        let sweep_spec = SweepSpec {
            axes: vec![Axis {
                path: spec.path.to_string(),
                from: p.from,
                to: p.to,
                count: p.count,
            }],
            rig_axes: Vec::new(),
            rig_sampling: None,
            seeds,
            duration_s: p.duration_s,
        };
        let base = RunSetup::new(*edited, rig.plant, rig.workpiece.clone(), 1);
        let sweep = match Sweep::new(sweep_spec, base) {
            Ok(s) => s,
            Err(e) => {
                self.message = Some(StatusLine::error(&e));
                return;
            }
        };
        let what = format!(
            "sweep: {} {}..{} ({} values) × seeds {}, {} runs of {} s",
            spec.symbol,
            p.from,
            p.to,
            p.count,
            p.seeds,
            sweep.jobs(None).len(),
            p.duration_s
        );
        match SweepTask::start(sweep, None) {
            Ok(t) => {
                self.task = Some(t);
                self.message = None;
                log.info(now_s, what);
            }
            Err(e) => self.message = Some(StatusLine::error(&e)),
        }
    }

    /// Takes a finished sweep's result (never waits). Called by [`super::Workbench::poll`].
    pub fn poll(&mut self, log: &mut EventLog, now_s: f64) {
        let Some(task) = self.task.as_mut() else {
            return;
        };
        let Some(result) = task.poll() else {
            return;
        };
        let sweep = task.sweep.clone();
        let priority = task.priority.get().copied().unwrap_or("?");
        self.task = None;
        let text = format!(
            "sweep: {} of {} runs in {:.1} s ({priority}){}",
            result.runs.len(),
            result.total,
            result.wall_s,
            if result.cancelled { ", cancelled" } else { "" }
        );
        log.info(now_s, text.clone());
        self.message = Some(StatusLine::ok(text));
        self.result = Some((sweep, result));
        self.chosen = self.best();
    }

    /// Puts the chosen value of the last sweep into the live set (through the same path as a
    /// typed value); `None` if there is nothing to apply.
    pub fn apply_choice(
        &mut self,
        params: &mut ParamsPanel,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Option<Result<f64, control::ParamError>> {
        let (sweep, _) = self.result.as_ref()?;
        let value = sweep.points().get(self.chosen?)?[0];
        let spec = control::param(&sweep.spec.axes[0].path)?;
        let mut candidate = params.edited;
        (spec.set)(&mut candidate, value);
        Some(params.apply(candidate, link, log, now_s).map(|()| {
            log.info(
                now_s,
                format!("sweep: applied {} = {value} {}", spec.symbol, spec.unit),
            );
            value
        }))
    }

    /// The Sweep panel: the fields, Run/Cancel and progress, the result and Apply.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        params: &mut ParamsPanel,
        rig: &WorkspacePanel,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        let running = self.task.is_some();
        let edited = params.edited;
        ui.add_enabled_ui(!running, |ui| self.fields_ui(ui, &edited));
        ui.horizontal(|ui| {
            if let Some(task) = &self.task {
                if ui.button("Cancel sweep").clicked() {
                    task.cancel();
                }
                let (done, total) = task.progress();
                ui.add(
                    egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                        .desired_width(160.0)
                        .text(format!("{done}/{total} runs")),
                );
                ui.label(format!("running: {done}/{total} runs"));
            } else if ui
                .button("Run sweep")
                .on_hover_text("runs in the background at the lowest priority")
                .clicked()
            {
                self.start(&edited, rig, log, now_s);
            }
        });
        if let Some(m) = &self.message {
            ui.label(RichText::new(&m.text).color(level_colour(m.level)));
        }
        self.result_ui(ui, params, link, log, now_s);
    }

    fn fields_ui(&mut self, ui: &mut egui::Ui, edited: &control::ControllerParams) {
        egui::Grid::new("sweep fields")
            .num_columns(2)
            .show(ui, |ui| {
                let label = ui.label("sweep parameter");
                let before = self.param;
                let current = PARAMS.get(before).map_or("?", |s| s.path);
                egui::ComboBox::from_id_salt("sweep parameter")
                    .selected_text(current)
                    .height(400.0)
                    .show_ui(ui, |ui| {
                        for (i, s) in PARAMS.iter().enumerate() {
                            ui.selectable_value(
                                &mut self.param,
                                i,
                                format!("{} ({})", s.path, s.symbol),
                            );
                        }
                    })
                    .response
                    .labelled_by(label.id);
                if self.param != before
                    && let Some(s) = PARAMS.get(self.param)
                {
                    (self.from, self.to) = default_range(s, edited);
                }
                ui.end_row();
                let unit = PARAMS.get(self.param).map_or("", |s| s.unit);
                let l = ui.label("sweep from");
                ui.add(egui::DragValue::new(&mut self.from).suffix(format!(" {unit}")))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("sweep to");
                ui.add(egui::DragValue::new(&mut self.to).suffix(format!(" {unit}")))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("sweep values");
                ui.add(egui::DragValue::new(&mut self.count).range(1..=200))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("sweep seeds");
                ui.add(egui::TextEdit::singleline(&mut self.seeds).desired_width(80.0))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("sweep duration");
                ui.add(
                    egui::DragValue::new(&mut self.duration_s)
                        .range(1.0..=3600.0)
                        .suffix(" s"),
                )
                .labelled_by(l.id);
                ui.end_row();
            });
    }

    fn result_ui(
        &mut self,
        ui: &mut egui::Ui,
        params: &mut ParamsPanel,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        ui.horizontal(|ui| {
            let l = ui.label("metric");
            let before = (self.metric.clone(), self.best_highest);
            egui::ComboBox::from_id_salt("sweep metric")
                .selected_text(self.metric.as_str())
                .height(400.0)
                .show_ui(ui, |ui| {
                    for m in &self.metrics {
                        ui.selectable_value(&mut self.metric, m.clone(), m);
                    }
                })
                .response
                .labelled_by(l.id);
            ui.checkbox(&mut self.best_highest, "best = highest");
            if before.0 != self.metric || before.1 != self.best_highest {
                self.chosen = self.best();
            }
        });
        let Some(sweep) = self.result.as_ref().map(|(s, _)| s.clone()) else {
            return;
        };
        let curve = self.curve();
        let spec = control::param(&sweep.spec.axes[0].path);
        let symbol = spec.map_or("?", |s| s.symbol);
        let unit = spec.map_or("", |s| s.unit);
        let live = spec.map(|s| (s.get)(&params.edited));
        let chosen = self
            .chosen
            .and_then(|i| sweep.points().get(i))
            .map(|p| p[0]);
        let colour = Color32::from_rgb(120, 180, 255);
        Plot::new("sweep plot")
            .height(170.0)
            .x_axis_label(format!("{symbol} [{unit}]"))
            .y_axis_label(self.metric.as_str())
            .show(ui, |p| {
                for (x, s) in &curve {
                    p.line(
                        Line::new("", PlotPoints::from(vec![[*x, s.min], [*x, s.max]]))
                            .color(colour.gamma_multiply(0.5))
                            .width(3.0),
                    );
                }
                let mean: Vec<[f64; 2]> = curve.iter().map(|(x, s)| [*x, s.mean]).collect();
                p.line(Line::new("mean over seeds", mean.clone()).color(colour));
                p.points(Points::new("", mean).radius(3.0).color(colour));
                if let Some(c) = chosen
                    && let Some((_, s)) = curve.iter().find(|(x, _)| *x == c)
                {
                    p.points(
                        Points::new("chosen", vec![[c, s.mean]])
                            .radius(6.0)
                            .color(Color32::from_rgb(60, 170, 80)),
                    );
                }
                if let Some(v) = live {
                    p.vline(VLine::new("live", v).color(Color32::GRAY));
                }
            });
        ui.horizontal(|ui| {
            let l = ui.label("value");
            let text = chosen.map_or("-".to_string(), |c| format!("{symbol} = {c} {unit}"));
            let mut pick = self.chosen;
            egui::ComboBox::from_id_salt("sweep value")
                .selected_text(text)
                .show_ui(ui, |ui| {
                    for (i, p) in sweep.points().iter().enumerate() {
                        let mean = curve
                            .iter()
                            .find(|(x, _)| *x == p[0])
                            .map_or("-".into(), |(_, s)| format!("{:.3}", s.mean));
                        ui.selectable_value(&mut pick, Some(i), format!("{} → {mean}", p[0]));
                    }
                })
                .response
                .labelled_by(l.id);
            self.chosen = pick;
            if ui
                .add_enabled(chosen.is_some(), egui::Button::new("Apply"))
                .on_hover_text("put the value into the live set")
                .clicked()
            {
                match self.apply_choice(params, link, log, now_s) {
                    Some(Err(e)) => self.message = Some(StatusLine::error(&e)),
                    Some(Ok(v)) => {
                        self.message =
                            Some(StatusLine::ok(format!("applied {symbol} = {v} {unit}")));
                    }
                    None => {}
                }
            }
        });
    }
}
