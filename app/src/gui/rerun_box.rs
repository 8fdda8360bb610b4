//! The Rerun box: live target, streaming counters, geometry rate, recording folder and state;
//! where the telemetry thread's streams go (recording into a folder, the live Rerun target,
//! the web viewer that "Open in browser" hosts).

use super::link::Link;
use super::log::EventLog;
use super::top_bar::{AMBER, GREEN, RED};
use crate::telemetry::{RecordingState, TelemetryCommand, ViewerTarget};
use crate::web::{WebError, WebViewer};
use egui::{Color32, RichText};
use std::path::PathBuf;

/// Port of the web viewer that "Open in browser" hosts (HTTP, 127.0.0.1).
pub const BROWSER_WEB_PORT: u16 = crate::web::DEFAULT_WEB_PORT;

/// Port of the stream "Open in browser" serves (gRPC, 127.0.0.1): one above the native
/// viewer's 9876, so that a spawned `rerun` and the browser can watch side by side.
pub const BROWSER_GRPC_PORT: u16 = crate::web::DEFAULT_GRPC_PORT + 1;

/// The Rerun box's fields and the web viewer it hosts.
pub struct RerunPanel {
    /// The viewer URL field.
    pub viewer_url: String,
    /// The recording folder field.
    pub record_dir: String,
    /// The format Record writes beside `.rrd`, CSV and events (`None`: none).
    pub record_extra: Option<crate::formats::ExtraFormat>,
    /// The web viewer hosted for "Open in browser", once opened (it serves until the window
    /// closes).
    web_viewer: Option<WebViewer>,
    /// Why the web viewer could not be hosted, if it could not.
    pub web_viewer_error: Option<String>,
    /// Whether "Open in browser" opens the system's browser (tests turn it off).
    pub browser_opens: bool,
}

impl RerunPanel {
    /// The box for a loop streaming to `viewer`.
    pub fn new(viewer: &ViewerTarget) -> Self {
        Self {
            viewer_url: match viewer {
                ViewerTarget::Connect(u) => u.clone(),
                _ => "rerun+http://127.0.0.1:9876/proxy".to_string(),
            },
            record_dir: ".".to_string(),
            record_extra: None,
            web_viewer: None,
            web_viewer_error: None,
            browser_opens: true,
        }
    }

    /// Starts recording into the folder field's folder (with the extra format chosen).
    pub fn start_recording(&self, link: &Link) {
        let dir = PathBuf::from(self.record_dir.trim());
        link.telemetry_command(TelemetryCommand::SetRecordFormat(self.record_extra));
        link.telemetry_command(TelemetryCommand::StartRecording(dir));
    }

    /// Stops the recording (files complete on the telemetry thread's next pass).
    pub fn stop_recording(&self, link: &Link) {
        link.telemetry_command(TelemetryCommand::StopRecording);
    }

    /// "Open in browser": hosts the web viewer (once) on [`BROWSER_WEB_PORT`], streams to it
    /// over gRPC on [`BROWSER_GRPC_PORT`] (the stream from the moment it is pressed, up to the
    /// server's memory bound), and opens the system's browser on it where there is one.
    /// Returns the URL; an error (a port in use) is kept in `web_viewer_error` too, as its
    /// message.
    pub fn open_in_browser(
        &mut self,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<String, WebError> {
        let serve = ViewerTarget::Serve {
            grpc_port: BROWSER_GRPC_PORT,
        };
        if let Some(w) = &self.web_viewer {
            let url = w.url().to_string();
            set_viewer(link, serve);
            return Ok(url);
        }
        let hosted = crate::web::check_port("gRPC", BROWSER_GRPC_PORT).and_then(|()| {
            WebViewer::host(BROWSER_WEB_PORT, BROWSER_GRPC_PORT, self.browser_opens)
        });
        match hosted {
            Ok(w) => {
                let url = w.url().to_string();
                self.web_viewer = Some(w);
                self.web_viewer_error = None;
                set_viewer(link, serve);
                log.info(now_s, format!("web viewer: {url}"));
                Ok(url)
            }
            Err(e) => {
                self.web_viewer_error = Some(e.to_string());
                Err(e)
            }
        }
    }

    /// The URL of the hosted web viewer, once "Open in browser" was pressed.
    pub fn web_viewer_url(&self) -> Option<&str> {
        self.web_viewer.as_ref().map(WebViewer::url)
    }

    /// The Rerun box.
    pub fn ui(&mut self, ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
        ui.heading("Rerun");
        let st = link.streaming.clone();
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
                let _ = self.open_in_browser(link, log, now_s);
            }
            if ui.button("No viewer").clicked() {
                set_viewer(link, ViewerTarget::None);
            }
            if ui
                .button("Spawn viewer")
                .on_hover_text("starts `rerun` from PATH (pip install rerun-sdk==0.36.3)")
                .clicked()
            {
                set_viewer(link, ViewerTarget::Spawn);
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("viewer URL");
            ui.add(egui::TextEdit::singleline(&mut self.viewer_url).desired_width(150.0))
                .labelled_by(l.id);
            if ui.button("Connect").clicked() {
                let url = self.viewer_url.trim().to_string();
                set_viewer(link, ViewerTarget::Connect(url));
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
            let mut hz = link.geometry_hz;
            if ui
                .add(
                    egui::Slider::new(&mut hz, 1.0..=1000.0)
                        .logarithmic(true)
                        .suffix(" Hz"),
                )
                .labelled_by(l.id)
                .drag_stopped()
            {
                link.telemetry_command(TelemetryCommand::SetGeometryHz(hz));
            }
            link.geometry_hz = hz;
        });
        ui.horizontal(|ui| {
            let l = ui.label("record to folder");
            ui.add(egui::TextEdit::singleline(&mut self.record_dir).desired_width(150.0))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let l = ui.label("record also as");
            extra_format_box(ui, "record also as", &mut self.record_extra, "nothing more")
                .labelled_by(l.id)
                .on_hover_text("a fourth recording of every tick, in MCAP, MAT or Parquet (docs/recordings.md)");
        });
        recording_ui(ui, &st.recording);
    }
}

/// Changes the live viewer target.
pub fn set_viewer(link: &mut Link, target: ViewerTarget) {
    link.viewer = target.clone();
    link.telemetry_command(TelemetryCommand::SetViewer(target));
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
                    "recorded {} ticks to {}, {} and {}{}",
                    summary.ticks,
                    paths.rrd_label(),
                    paths.csv.display(),
                    paths.events.display(),
                    paths
                        .extra
                        .as_ref()
                        .map_or(String::new(), |p| format!(", and as {}", p.display()))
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

/// A choice of the extra format of a recording or a capture (`none`: the label of no extra
/// format).
pub(super) fn extra_format_box(
    ui: &mut egui::Ui,
    id_salt: &str,
    value: &mut Option<crate::formats::ExtraFormat>,
    none: &str,
) -> egui::Response {
    let name = |f: Option<crate::formats::ExtraFormat>| f.map_or(none, |f| f.extension());
    egui::ComboBox::from_id_salt(id_salt)
        .selected_text(name(*value))
        .show_ui(ui, |ui| {
            ui.selectable_value(value, None, name(None));
            for f in crate::formats::ExtraFormat::ALL {
                ui.selectable_value(value, Some(f), f.extension());
            }
        })
        .response
}
