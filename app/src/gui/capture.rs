//! The Capture panel: a triggered capture armed on the telemetry thread's lossless stream (the
//! condition, pre- and post-trigger times, how many, the folder), its state and files; and
//! bookmarks (a label and **Bookmark**, or Ctrl+B) put into the run's events.

use super::link::Link;
use super::log::EventLog;
use super::{StatusLine, top_bar};
use crate::rt::Command;
use crate::telemetry::{CaptureState, TelemetryCommand};
use sim::capture::{CaptureSpec, Condition};
use std::path::PathBuf;

/// The panel's fields and the last refusal.
pub struct CapturePanel {
    /// The trigger condition (`sim::capture`'s syntax).
    pub condition: String,
    /// Seconds before the trigger.
    pub pre_s: f64,
    /// Seconds after it.
    pub post_s: f64,
    /// Captures to take.
    pub captures: u32,
    /// Folder of the files.
    pub dir: String,
    /// The format each capture is also written in, beside its CSV.
    pub also: Option<crate::formats::ExtraFormat>,
    /// The bookmark's label (empty: `mark N`).
    pub bookmark: String,
    /// Bookmarks sent so far (numbers the unnamed ones).
    pub bookmarks_sent: u32,
    /// Why the last Arm was refused.
    pub message: Option<StatusLine>,
}

impl Default for CapturePanel {
    fn default() -> Self {
        Self {
            condition: "force_normal_n < 1 and phase == tracking".into(),
            pre_s: 1.0,
            post_s: 2.0,
            captures: 1,
            dir: ".".into(),
            also: None,
            bookmark: String::new(),
            bookmarks_sent: 0,
            message: None,
        }
    }
}

impl CapturePanel {
    /// Checks the fields and arms the capture on the telemetry thread; a bad condition or time
    /// is refused with where and why, and nothing is armed.
    pub fn arm(&mut self, link: &Link) -> Result<(), String> {
        let condition = Condition::parse(&self.condition).map_err(|e| e.to_string())?;
        let spec = CaptureSpec {
            condition,
            pre_s: self.pre_s,
            post_s: self.post_s,
            captures: self.captures,
            dir: PathBuf::from(self.dir.trim()),
        };
        spec.check()?;
        link.telemetry_command(TelemetryCommand::StartCapture(Box::new(spec), self.also));
        Ok(())
    }

    /// Puts a bookmark into the run: the label field's text, or `mark N`.
    pub fn bookmark(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) {
        self.bookmarks_sent += 1;
        let text = match self.bookmark.trim() {
            "" => format!("mark {}", self.bookmarks_sent),
            t => t.to_string(),
        };
        link.command(
            Command::Bookmark(sim::events::bookmark_label(&text)),
            log,
            now_s,
        );
    }

    /// The panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
        ui.horizontal(|ui| {
            let l = ui.label("bookmark");
            ui.add(
                egui::TextEdit::singleline(&mut self.bookmark)
                    .hint_text("label (empty: mark N)")
                    .desired_width(160.0),
            )
            .labelled_by(l.id);
            if ui
                .button("Bookmark")
                .on_hover_text("a named marker in the run's events, the log, Rerun and the events file (Ctrl+B)")
                .clicked()
            {
                self.bookmark(link, log, now_s);
            }
        });
        ui.separator();
        let armed = matches!(link.streaming.capture, CaptureState::Armed { .. });
        ui.add_enabled_ui(!armed, |ui| {
            ui.horizontal(|ui| {
                let l = ui.label("trigger");
                ui.add(egui::TextEdit::singleline(&mut self.condition).desired_width(260.0))
                    .labelled_by(l.id)
                    .on_hover_text(
                        "a condition on the signals: force_normal_n < 1, \
                         abs(velocity_error_m_s) > 0.005, phase == stopped, joined with and / or",
                    );
            });
            egui::Grid::new("capture fields")
                .num_columns(4)
                .show(ui, |ui| {
                    let l = ui.label("pre");
                    ui.add(
                        egui::DragValue::new(&mut self.pre_s)
                            .range(0.0..=600.0)
                            .speed(0.1)
                            .suffix(" s"),
                    )
                    .labelled_by(l.id);
                    let l = ui.label("post");
                    ui.add(
                        egui::DragValue::new(&mut self.post_s)
                            .range(0.0..=600.0)
                            .speed(0.1)
                            .suffix(" s"),
                    )
                    .labelled_by(l.id);
                    ui.end_row();
                    let l = ui.label("captures");
                    ui.add(egui::DragValue::new(&mut self.captures).range(1..=999))
                        .labelled_by(l.id);
                    let l = ui.label("capture folder");
                    ui.add(egui::TextEdit::singleline(&mut self.dir).desired_width(120.0))
                        .labelled_by(l.id);
                    ui.end_row();
                    let l = ui.label("also as");
                    super::rerun_box::extra_format_box(
                        ui,
                        "capture also as",
                        &mut self.also,
                        "csv only",
                    )
                    .labelled_by(l.id)
                    .on_hover_text(
                        "each capture-NNN.csv also as capture-NNN.mcap, .mat or .parquet",
                    );
                    ui.end_row();
                });
        });
        ui.horizontal(|ui| {
            if armed {
                if ui.button("Disarm").clicked() {
                    link.telemetry_command(TelemetryCommand::StopCapture);
                }
            } else if ui.button("Arm").clicked() {
                self.message = Some(match self.arm(link) {
                    Ok(()) => StatusLine::ok("armed"),
                    Err(e) => StatusLine {
                        level: crate::telemetry::NoticeLevel::Error,
                        text: e,
                    },
                });
            }
            ui.label(match &link.streaming.capture {
                CaptureState::Off => "off".to_string(),
                CaptureState::Armed {
                    condition,
                    taken,
                    captures,
                } => format!("armed: {condition} ({} of {captures} taken)", taken.len()),
                CaptureState::Done { taken, error: None } => {
                    format!("done: {} capture(s)", taken.len())
                }
                CaptureState::Done {
                    taken,
                    error: Some(e),
                } => format!("stopped after {} capture(s): {e}", taken.len()),
            });
        });
        if let Some(m) = &self.message
            && !armed
            && m.level == crate::telemetry::NoticeLevel::Error
        {
            ui.label(top_bar::status_text(m));
        }
        let taken = match &link.streaming.capture {
            CaptureState::Armed { taken, .. } | CaptureState::Done { taken, .. } => {
                taken.as_slice()
            }
            CaptureState::Off => &[],
        };
        for c in taken {
            ui.label(format!(
                "{}{}: trigger at {:.3} s, ticks {} to {}{}",
                c.path.display(),
                c.also
                    .iter()
                    .filter_map(|p| p.extension())
                    .map(|e| format!(" + .{}", e.to_string_lossy()))
                    .collect::<String>(),
                c.trigger_time_s,
                c.ticks.0,
                c.ticks.1,
                if c.complete {
                    ""
                } else {
                    " (writing or cut short)"
                }
            ));
        }
    }
}
