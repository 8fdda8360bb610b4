//! The Tune panel: `contourlab tune` from the window. It searches the shipped space (K_v, g_DOB,
//! K_θ, f_bias, K_f, g_q) with the shipped objective from the set on the panel, on the
//! workpiece and rig on the rig, on low-priority threads beside the live run
//! ([`crate::tune_task`]); it shows the search's progress and the best set so far against the
//! live set, and Apply puts the best set's values on the working page (docs/tuning.md).

use super::StatusLine;
use super::link::Link;
use super::log::EventLog;
use super::params::ParamsPanel;
use super::top_bar::level_colour;
use super::workspace::WorkspacePanel;
use crate::telemetry::NoticeLevel;
use crate::tune_task::{BestSoFar, TuneRequest, TuneResult, TuneTask};
use egui::RichText;
use sim::tune::TuneSpace;

/// The panel's fields and the search it ran.
pub struct TunePanel {
    /// Seeds, as typed (`1-2`, `1,3`).
    pub seeds: String,
    /// Candidates to score (the starting set first).
    pub budget: usize,
    /// Simulated seconds per run.
    pub duration_s: f64,
    /// The search running, if one is.
    pub task: Option<TuneTask>,
    /// The best set of the last search (or of the running one, so far).
    pub best: Option<BestSoFar>,
    /// The last search's starting score.
    pub baseline_score: Option<f64>,
    /// What the last action did or why it was refused.
    pub message: Option<StatusLine>,
}

impl Default for TunePanel {
    fn default() -> Self {
        Self {
            seeds: "1-2".into(),
            budget: 20,
            duration_s: 150.0,
            task: None,
            best: None,
            baseline_score: None,
            message: None,
        }
    }
}

impl TunePanel {
    /// Starts a search from `edited` on the rig's workpiece and rig; a refused field is
    /// reported and nothing runs.
    pub fn start(
        &mut self,
        edited: &control::ControllerParams,
        rig: &WorkspacePanel,
        log: &mut EventLog,
        now_s: f64,
    ) {
        let seeds = match sim::sweep::parse_seeds(&self.seeds) {
            Ok(s) => s,
            Err(e) => {
                self.message = Some(StatusLine {
                    level: NoticeLevel::Error,
                    text: format!("seeds {e}"),
                });
                return;
            }
        };
        if self.budget == 0 || !self.duration_s.is_finite() || self.duration_s <= 0.0 {
            self.message = Some(StatusLine {
                level: NoticeLevel::Error,
                text: "candidates must be at least 1 and the duration above 0 s".into(),
            });
            return;
        }
        let what = format!(
            "tune: {} candidates × seeds {} on {}, {} s runs",
            self.budget, self.seeds, rig.workpiece.name, self.duration_s
        );
        let request = TuneRequest {
            base: *edited,
            workpiece: rig.workpiece.clone(),
            rig: rig.plant,
            seeds,
            duration_s: self.duration_s,
            budget: self.budget,
        };
        match TuneTask::start(request, None) {
            Ok(t) => {
                self.task = Some(t);
                self.best = None;
                self.baseline_score = None;
                self.message = None;
                log.info(now_s, what);
            }
            Err(e) => self.message = Some(StatusLine::error(&e)),
        }
    }

    /// Follows the running search: the best set so far, and its result once it ended (never
    /// waits). Called by [`super::Workbench::poll`].
    pub fn poll(&mut self, log: &mut EventLog, now_s: f64) {
        let Some(task) = self.task.as_mut() else {
            return;
        };
        if let Some(b) = task.best() {
            self.baseline_score.get_or_insert(b.score);
            self.best = Some(b);
        }
        let Some(TuneResult {
            tuning,
            error,
            wall_s,
        }) = task.poll()
        else {
            return;
        };
        let priority = task.priority.get().copied().unwrap_or("?");
        self.task = None;
        let text = match (&tuning, error) {
            (_, Some(e)) => format!("tune: could not run: {e}"),
            (None, None) => "tune: cancelled before the starting set was scored".to_string(),
            (Some(t), None) => {
                self.baseline_score = Some(t.baseline.score.score);
                self.best = Some(BestSoFar {
                    params: t.best.params,
                    score: t.best.score.score,
                    feasible: t.best.score.feasible,
                });
                format!(
                    "tune: {} candidates in {wall_s:.1} s ({priority}){}: score {:.4} from {:.4}{}",
                    t.evaluations,
                    if t.cancelled { ", cancelled" } else { "" },
                    t.best.score.score,
                    t.baseline.score.score,
                    if t.best.score.feasible {
                        ""
                    } else {
                        " (no candidate met the constraints)"
                    }
                )
            }
        };
        log.info(now_s, text.clone());
        self.message = Some(StatusLine::ok(text));
    }

    /// Puts the best set's varied values on the working page (the path a typed value takes);
    /// `None` if there is no best set.
    pub fn apply_best(
        &mut self,
        params: &mut ParamsPanel,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Option<Result<(), control::ParamError>> {
        let best = self.best.as_ref()?;
        let space = TuneSpace::shipped().ok()?;
        let mut candidate = params.edited;
        for d in &space.dims {
            (d.spec.set)(&mut candidate, (d.spec.get)(&best.params));
        }
        Some(params.apply(candidate, link, log, now_s).map(|()| {
            log.info(
                now_s,
                format!("tune: applied the best set (score {:.4})", best.score),
            );
        }))
    }

    /// The Tune panel: the fields, Run/Cancel and progress, the best set against the live
    /// set, and Apply.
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
        ui.add_enabled_ui(!running, |ui| {
            egui::Grid::new("tune fields")
                .num_columns(2)
                .show(ui, |ui| {
                    let l = ui.label("tune seeds");
                    ui.add(egui::TextEdit::singleline(&mut self.seeds).desired_width(80.0))
                        .labelled_by(l.id);
                    ui.end_row();
                    let l = ui.label("tune candidates");
                    ui.add(egui::DragValue::new(&mut self.budget).range(1..=10_000))
                        .labelled_by(l.id);
                    ui.end_row();
                    let l = ui.label("tune duration");
                    ui.add(
                        egui::DragValue::new(&mut self.duration_s)
                            .range(1.0..=3600.0)
                            .suffix(" s"),
                    )
                    .labelled_by(l.id);
                    ui.end_row();
                });
        });
        ui.horizontal(|ui| {
            if let Some(task) = &self.task {
                if ui.button("Cancel tune").clicked() {
                    task.cancel();
                }
                let (done, total, best) = task.progress();
                ui.add(
                    egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                        .desired_width(140.0)
                        .text(format!("{done}/{total} candidates")),
                );
                if best.is_finite() {
                    ui.label(format!("best score {best:.4}"));
                }
            } else if ui
                .button("Run tune")
                .on_hover_text(
                    "searches K_v, g_DOB, K_theta, f_bias, K_f and g_q from the set on the panel, \
                     on this workpiece and rig, in the background at the lowest priority",
                )
                .clicked()
            {
                self.start(&edited, rig, log, now_s);
            }
        });
        if let Some(m) = &self.message {
            ui.label(RichText::new(&m.text).color(level_colour(m.level)));
        }
        let Some(best) = self.best.clone() else {
            return;
        };
        let Ok(space) = TuneSpace::shipped() else {
            return;
        };
        ui.label(format!(
            "best so far: score {:.4}{}{}",
            best.score,
            self.baseline_score
                .map_or(String::new(), |b| format!(" (start {b:.4})")),
            if best.feasible {
                ""
            } else {
                ", constraints not met"
            }
        ));
        egui::Grid::new("tune best").num_columns(3).show(ui, |ui| {
            ui.label("");
            ui.label("live");
            ui.label("best");
            ui.end_row();
            for d in &space.dims {
                ui.label(format!("{} [{}]", d.spec.symbol, d.spec.unit));
                ui.label(format!("{:.4}", (d.spec.get)(&params.applied)));
                ui.label(format!("{:.4}", (d.spec.get)(&best.params)));
                ui.end_row();
            }
        });
        if ui
            .add_enabled(!running, egui::Button::new("Apply best"))
            .on_hover_text("puts the best set's values on the working page")
            .clicked()
            && let Some(Err(e)) = self.apply_best(params, link, log, now_s)
        {
            self.message = Some(StatusLine::error(&e));
        }
    }
}
