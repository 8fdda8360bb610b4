//! The window's layout and its top bar: push buttons, recording, time scale, phase, safety.

use super::{StatusLine, Workbench};
use crate::rt::Command;
use crate::telemetry::NoticeLevel;
use control::{Phase, StopKind};
use egui::{Color32, RichText};

/// Faults and stops.
pub(super) const RED: Color32 = Color32::from_rgb(220, 50, 50);
/// Pending and paused.
pub(super) const AMBER: Color32 = Color32::from_rgb(230, 160, 30);
/// Applied and fine.
pub(super) const GREEN: Color32 = Color32::from_rgb(60, 170, 80);

/// The colour of a notice level.
pub(super) fn level_colour(level: NoticeLevel) -> Color32 {
    match level {
        NoticeLevel::Info => GREEN,
        NoticeLevel::Warning => AMBER,
        NoticeLevel::Error => RED,
    }
}

/// A status line in its colour (errors prefixed "error: ").
pub(super) fn status_text(m: &StatusLine) -> RichText {
    let text = match m.level {
        NoticeLevel::Error => format!("error: {}", m.text),
        _ => m.text.clone(),
    };
    RichText::new(text).color(level_colour(m.level))
}

impl Workbench {
    /// The whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("buttons").show(ui, |ui| self.top_bar_ui(ui));
        egui::Panel::left("instruments")
            .default_size(350.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.instrument_panel_ui(ui));
            });
        egui::Panel::right("workspace")
            .default_size(440.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.workspace_ui(ui);
                    egui::CollapsingHeader::new("Displays")
                        .default_open(true)
                        .show(ui, |ui| self.displays_ui(ui));
                    egui::CollapsingHeader::new("Metrics")
                        .default_open(true)
                        .show(ui, |ui| {
                            self.metrics.ui(
                                ui,
                                &self.history,
                                self.window_s,
                                &self.applied,
                                self.previous.as_ref(),
                            );
                        });
                    egui::CollapsingHeader::new("Sweep")
                        .default_open(true)
                        .show(ui, |ui| self.sweep_ui(ui));
                    egui::CollapsingHeader::new("Faults")
                        .default_open(false)
                        .show(ui, |ui| self.faults_ui(ui));
                });
            });
        egui::CentralPanel::default().show(ui, |ui| self.plots_ui(ui));
    }

    fn top_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            self.buttons_ui(ui);
            ui.separator();
            if self.streaming.recording.active().is_some() {
                if ui
                    .add(egui::Button::new(
                        RichText::new("Stop recording").color(RED),
                    ))
                    .clicked()
                {
                    self.stop_recording();
                }
            } else if ui
                .button("Record")
                .on_hover_text("write .rrd and .csv of every tick into the folder of the Rerun box")
                .clicked()
            {
                self.start_recording();
            }
            ui.separator();
            let scale_label = ui.label("time scale");
            let mut scale = self.time_scale;
            egui::ComboBox::from_id_salt("time scale")
                .selected_text(format!("{scale}×"))
                .show_ui(ui, |ui| {
                    for s in [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0] {
                        ui.selectable_value(&mut scale, s, format!("{s}×"));
                    }
                })
                .response
                .labelled_by(scale_label.id);
            if scale != self.time_scale {
                self.command(Command::SetTimeScale(scale));
            }
            ui.separator();
            self.state_ui(ui);
            ui.separator();
            ui.label(format!("{:.0} fps", self.fps));
        });
    }

    fn buttons_ui(&mut self, ui: &mut egui::Ui) {
        if ui
            .button("Start")
            .on_hover_text("bias capture, move to start, approach, track")
            .clicked()
        {
            self.command(Command::Start);
        }
        let pause_label = if self.paused { "Resume" } else { "Pause" };
        if ui.button(pause_label).clicked() {
            self.command(if self.paused {
                Command::Resume
            } else {
                Command::Pause
            });
        }
        if ui
            .button("Stop")
            .on_hover_text("brake the arm to rest")
            .clicked()
        {
            self.command(Command::Stop);
        }
        let estop = egui::Button::new(
            RichText::new("EMERGENCY STOP")
                .color(Color32::WHITE)
                .strong(),
        )
        .fill(RED);
        if ui.add(estop).on_hover_text("drives off at once").clicked() {
            self.command(Command::EmergencyStop);
        }
        if ui
            .button("Reset")
            .on_hover_text("back to the home pose, idle")
            .clicked()
        {
            self.command(Command::Reset);
        }
    }

    /// Phase, pause and the stop or fault in force.
    fn state_ui(&mut self, ui: &mut egui::Ui) {
        let (phase, stop) = self
            .last
            .map_or((Phase::Idle, None), |s| (s.tel.phase, s.tel.stop));
        ui.label("phase:");
        ui.label(RichText::new(phase.label()).strong());
        if self.paused {
            ui.label(RichText::new("PAUSED").color(AMBER).strong());
        }
        ui.separator();
        match (stop, &self.loop_fault) {
            (_, Some(f)) => ui.label(RichText::new(format!("FAULT: {f}")).color(RED).strong()),
            (Some(s), None) if s.kind() == StopKind::EndOfContour => {
                ui.label(RichText::new(format!("done: {s}")).color(GREEN).strong())
            }
            (Some(s), None) => ui.label(
                RichText::new(format!("STOPPED ({}): {s}", s.kind().name()))
                    .color(RED)
                    .strong(),
            ),
            (None, None) => ui.label(RichText::new("safety: ok").color(GREEN)),
        };
    }
}
