//! Where the telemetry thread's streams go: recording into a folder, the live Rerun target, the
//! geometry rate, and the web viewer that "Open in browser" hosts.

use super::Workbench;
use crate::telemetry::{TelemetryCommand, ViewerTarget};
use crate::web::{WebError, WebViewer};
use std::path::PathBuf;

/// Port of the web viewer that "Open in browser" hosts (HTTP, 127.0.0.1).
pub const BROWSER_WEB_PORT: u16 = crate::web::DEFAULT_WEB_PORT;

/// Port of the stream "Open in browser" serves (gRPC, 127.0.0.1): one above the native
/// viewer's 9876, so that a spawned `rerun` and the browser can watch side by side.
pub const BROWSER_GRPC_PORT: u16 = crate::web::DEFAULT_GRPC_PORT + 1;

impl Workbench {
    /// Starts recording into the folder field's folder.
    pub fn start_recording(&mut self) {
        let dir = PathBuf::from(self.record_dir.trim());
        self.telemetry.send(TelemetryCommand::StartRecording(dir));
    }

    /// Stops the recording (files complete on the telemetry thread's next pass).
    pub fn stop_recording(&mut self) {
        self.telemetry.send(TelemetryCommand::StopRecording);
    }

    /// "Open in browser": hosts the web viewer (once) on [`BROWSER_WEB_PORT`], streams to it
    /// over gRPC on [`BROWSER_GRPC_PORT`] (the stream from the start of the current run up to
    /// the server's memory bound), and opens the system's browser on it where there is one.
    /// Returns the URL; an error (a port in use) is kept in `web_viewer_error` too, as its
    /// message.
    pub fn open_in_browser(&mut self) -> Result<String, WebError> {
        if let Some(w) = &self.web_viewer {
            let url = w.url().to_string();
            self.set_viewer(ViewerTarget::Serve {
                grpc_port: BROWSER_GRPC_PORT,
            });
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
                self.set_viewer(ViewerTarget::Serve {
                    grpc_port: BROWSER_GRPC_PORT,
                });
                self.log(self.now_s(), format!("web viewer: {url}"));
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

    /// Changes the live viewer target.
    pub fn set_viewer(&mut self, target: ViewerTarget) {
        self.viewer = target.clone();
        self.telemetry.send(TelemetryCommand::SetViewer(target));
    }

    /// Changes the geometry rate of the Rerun streams (running ones too).
    pub fn set_geometry_hz(&mut self, hz: f64) {
        self.geometry_hz = hz;
        self.telemetry.send(TelemetryCommand::SetGeometryHz(hz));
    }
}
