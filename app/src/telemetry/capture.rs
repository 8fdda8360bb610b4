//! The window's triggered capture on the telemetry thread: armed, fed every tick of the
//! lossless stream with its events, disarmed, its state for the Capture panel.

use super::{CaptureState, NoticeLevel, Worker};
use sim::{RunEvent, Sample};
use std::sync::Arc;

impl Worker {
    pub(super) fn start_capture(
        &mut self,
        spec: sim::capture::CaptureSpec,
        also: Option<crate::formats::ExtraFormat>,
    ) {
        self.stop_capture(None);
        let (condition, captures) = (spec.condition.text().to_string(), spec.captures);
        // Each capture as CSV and in the format asked, with the set in force when it was
        // armed.
        let formats = crate::formats::CaptureFormats {
            formats: also.into_iter().collect(),
            params: self.params,
            plant: self.plant,
            workpiece: Arc::new(self.workpiece.clone()),
            geometry_hz: self.geometry_hz,
        };
        match sim::capture::Capturer::with_output(spec, Box::new(formats)) {
            Ok(c) => {
                self.notice(
                    NoticeLevel::Info,
                    format!("capture armed: {condition} ({captures} at most)"),
                );
                self.local.capture = CaptureState::Armed {
                    condition,
                    taken: Vec::new(),
                    captures,
                };
                self.capturer = Some(c);
            }
            Err(e) => {
                let text = format!("capture not armed: {}", sim::report(&e));
                self.local.capture = CaptureState::Done {
                    taken: Vec::new(),
                    error: Some(text.clone()),
                };
                self.notice(NoticeLevel::Error, text);
            }
        }
    }

    /// Disarms the capture (`error`: why, when a write failed).
    pub(super) fn stop_capture(&mut self, error: Option<String>) {
        let Some(mut c) = self.capturer.take() else {
            return;
        };
        let error = error.or_else(|| c.finish().err().map(|e| sim::report(&e)));
        let taken = c.taken().to_vec();
        let text = match &error {
            Some(e) => format!("capture stopped: {e}"),
            None => format!("capture done: {} file(s)", taken.len()),
        };
        let level = if error.is_some() {
            NoticeLevel::Error
        } else {
            NoticeLevel::Info
        };
        self.notice(level, text);
        self.local.capture = CaptureState::Done { taken, error };
    }

    /// One tick for the capture: a trigger is said; the last capture written disarms it.
    pub(super) fn capture_tick(&mut self, s: &Sample, events: &[RunEvent]) {
        let Some(c) = &mut self.capturer else {
            return;
        };
        match c.push(s, events) {
            Ok(Some(f)) => {
                let text = format!(
                    "capture triggered at {:.3} s: {}",
                    f.trigger_time_s,
                    f.path.display()
                );
                self.notice(NoticeLevel::Info, text);
            }
            Ok(None) => {}
            Err(e) => return self.stop_capture(Some(sim::report(&e))),
        }
        let Some(c) = &self.capturer else {
            return;
        };
        if let CaptureState::Armed { taken, .. } = &mut self.local.capture
            && taken.as_slice() != c.taken()
        {
            *taken = c.taken().to_vec();
        }
        if !c.armed() {
            self.stop_capture(None);
        }
    }
}
