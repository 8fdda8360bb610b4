//! The Rerun box: live target, streaming counters, geometry rate, recording folder and state.

use super::Workbench;
use super::top_bar::{AMBER, GREEN, RED};
use crate::telemetry::{RecordingState, ViewerTarget};
use egui::{Color32, RichText};

impl Workbench {
    pub(super) fn rerun_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Rerun");
        let st = self.streaming.clone();
        let rerun_on_path = rerun_on_path();
        ui.horizontal(|ui| {
            let open = egui::Button::new(if rerun_on_path {
                RichText::new("Open in browser")
            } else {
                RichText::new("Open in browser").strong()
            });
            if ui
                .add(open)
                .on_hover_text(
                    "hosts the Rerun web viewer here and streams to it (no install needed)",
                )
                .clicked()
            {
                // An error is shown below.
                let _ = self.open_in_browser();
            }
            if ui.button("No viewer").clicked() {
                self.set_viewer(ViewerTarget::None);
            }
            if ui
                .button("Spawn viewer")
                .on_hover_text("starts `rerun` from PATH (pip install rerun-sdk==0.36.3)")
                .clicked()
            {
                self.set_viewer(ViewerTarget::Spawn);
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("viewer URL");
            ui.add(egui::TextEdit::singleline(&mut self.viewer_url).desired_width(150.0))
                .labelled_by(l.id);
            if ui.button("Connect").clicked() {
                let url = self.viewer_url.trim().to_string();
                self.set_viewer(ViewerTarget::Connect(url));
            }
        });
        if let Some(url) = self.web_viewer_url().map(str::to_string) {
            ui.horizontal(|ui| {
                ui.label("web viewer");
                ui.hyperlink_to(&url, &url);
            });
        } else if !rerun_on_path {
            ui.label(
                RichText::new("`rerun` is not on PATH: Open in browser is the way to watch")
                    .color(Color32::GRAY),
            );
        }
        if let Some(e) = &self.web_viewer_error {
            ui.label(RichText::new(format!("web viewer: {e}")).color(RED));
        }
        let live = if st.viewer.is_empty() || st.viewer == "none" {
            RichText::new("live: none").color(Color32::GRAY)
        } else if st.connected {
            RichText::new(format!("live: {} (connected)", st.viewer)).color(GREEN)
        } else {
            RichText::new(format!("live: {} (not connected, retrying)", st.viewer)).color(AMBER)
        };
        ui.label(live);
        ui.label(format!(
            "live ticks sent {}, dropped {}; window drops {}; telemetry thread {:.1}% of a core",
            st.live_sent,
            st.live_drops,
            st.window_drops,
            st.busy_fraction * 100.0
        ));
        ui.horizontal(|ui| {
            let l = ui.label("geometry rate");
            let mut hz = self.geometry_hz;
            if ui
                .add(
                    egui::Slider::new(&mut hz, 1.0..=1000.0)
                        .logarithmic(true)
                        .suffix(" Hz"),
                )
                .labelled_by(l.id)
                .drag_stopped()
            {
                self.set_geometry_hz(hz);
            }
            self.geometry_hz = hz;
        });
        ui.horizontal(|ui| {
            let l = ui.label("record to folder");
            ui.add(egui::TextEdit::singleline(&mut self.record_dir).desired_width(150.0))
                .labelled_by(l.id);
        });
        recording_ui(ui, &st.recording);
    }
}

/// Whether a `rerun` executable is on PATH (the native viewer can be spawned).
pub fn rerun_on_path() -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("rerun").is_file()))
}

/// What the recording is doing, or how the last one ended.
fn recording_ui(ui: &mut egui::Ui, state: &RecordingState) {
    match state {
        RecordingState::Off => {}
        RecordingState::Recording { paths, summary } => {
            ui.label(
                RichText::new(format!(
                    "REC {} ({} ticks)",
                    paths.rrd_label(),
                    summary.ticks
                ))
                .color(RED),
            );
        }
        RecordingState::Done { paths, summary } => {
            ui.label(
                RichText::new(format!(
                    "recorded {} ticks to {} and {}",
                    summary.ticks,
                    paths.rrd_label(),
                    paths.csv.display()
                ))
                .color(GREEN),
            );
        }
        RecordingState::Failed { error, summary, .. } => {
            ui.label(
                RichText::new(format!(
                    "error: {} ({} ticks kept)",
                    sim::report(error.as_ref()),
                    summary.ticks
                ))
                .color(RED),
            );
        }
    }
    if state.gaps() > 0 {
        ui.label(
            RichText::new(format!(
                "recording has {} gaps in its tick sequence",
                state.gaps()
            ))
            .color(RED),
        );
    }
}
