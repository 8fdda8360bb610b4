//! The top bar: push buttons, recording, time scale, phase, safety, frame rate; and the
//! colours every panel uses.

use super::StatusLine;
use super::link::Link;
use super::log::EventLog;
use super::rerun_box::RerunPanel;
use super::run::RunView;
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

/// The top bar's state: the frame rate it shows.
#[derive(Default)]
pub struct TopBar {
    frame_times: std::collections::VecDeque<f64>,
    /// Frames per second over the last second, as measured by the window.
    pub fps: f64,
}

impl TopBar {
    /// Notes one frame's time for the frame-rate display.
    pub fn frame(&mut self, time_s: f64) {
        self.frame_times.push_back(time_s);
        while self.frame_times.front().is_some_and(|t| time_s - t > 1.0) {
            self.frame_times.pop_front();
        }
        self.fps = self.frame_times.len() as f64;
    }

    /// Push buttons, Record, time scale, the run's state, the frame rate.
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        link: &mut Link,
        log: &mut EventLog,
        run: &RunView,
        rerun: &RerunPanel,
    ) {
        let now_s = run.now_s();
        ui.horizontal_wrapped(|ui| {
            buttons_ui(ui, link, log, now_s);
            ui.separator();
            if link.streaming.recording.active().is_some() {
                if ui
                    .add(egui::Button::new(
                        RichText::new("Stop recording").color(RED),
                    ))
                    .clicked()
                {
                    rerun.stop_recording(link);
                }
            } else if ui
                .button("Record")
                .on_hover_text(
                    "write .rrd, .csv and .events.jsonl of every tick into the folder of the \
                     Rerun box",
                )
                .clicked()
            {
                rerun.start_recording(link);
            }
            ui.separator();
            let scale_label = ui.label("time scale");
            let mut scale = link.time_scale;
            egui::ComboBox::from_id_salt("time scale")
                .selected_text(format!("{scale}×"))
                .show_ui(ui, |ui| {
                    for s in [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0] {
                        ui.selectable_value(&mut scale, s, format!("{s}×"));
                    }
                })
                .response
                .labelled_by(scale_label.id);
            if scale != link.time_scale {
                link.command(Command::SetTimeScale(scale), log, now_s);
            }
            ui.separator();
            state_ui(ui, link, run);
            ui.separator();
            ui.label(format!("{:.0} fps", self.fps));
        });
    }
}

fn buttons_ui(ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
    let mut send = |c| link.command(c, log, now_s);
    if ui
        .button("Start")
        .on_hover_text("bias capture, move to start, approach, track")
        .clicked()
    {
        send(Command::Start);
    }
    let paused = link.paused;
    let pause_label = if paused { "Resume" } else { "Pause" };
    if ui.button(pause_label).clicked() {
        link.command(
            if paused {
                Command::Resume
            } else {
                Command::Pause
            },
            log,
            now_s,
        );
    }
    let mut send = |c| link.command(c, log, now_s);
    if ui
        .button("Stop")
        .on_hover_text("brake the arm to rest")
        .clicked()
    {
        send(Command::Stop);
    }
    let estop = egui::Button::new(
        RichText::new("EMERGENCY STOP")
            .color(Color32::WHITE)
            .strong(),
    )
    .fill(RED);
    if ui.add(estop).on_hover_text("drives off at once").clicked() {
        send(Command::EmergencyStop);
    }
    if ui
        .button("Reset")
        .on_hover_text("back to the home pose, idle")
        .clicked()
    {
        send(Command::Reset);
    }
}

/// Phase, pause and the stop or fault in force.
fn state_ui(ui: &mut egui::Ui, link: &Link, run: &RunView) {
    let (phase, stop) = run
        .last
        .map_or((Phase::Idle, None), |s| (s.tel.phase, s.tel.stop));
    ui.label("phase:");
    ui.label(RichText::new(phase.label()).strong());
    if link.paused {
        ui.label(RichText::new("PAUSED").color(AMBER).strong());
    }
    ui.separator();
    match (stop, &link.loop_fault) {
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
