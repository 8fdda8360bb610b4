//! The live workbench: a ControlDesk-style window over the 1 kHz loop.
//!
//! [`Workbench`] holds everything the window shows and does; it never waits on the loop: it
//! drains the loop's rings each frame and sends commands and whole parameter sets through the
//! command ring. [`WorkbenchApp`] wraps it for eframe (`window`, with the `--report` lines
//! of `report`). What it does besides the loop is split by concern: `files` (presets and
//! parameter files), `streams` (recording, the live viewer, "Open in browser"), [`sweep`]
//! and the workpiece loading in `workspace`. The drawing is split by area: [`panel`]
//! (instrument panel and parameter sets, generated from `control::PARAMS`), `plots`,
//! `workspace`, `top_bar`, `rerun_box` and `displays`.

mod displays;
mod faults;
mod files;
mod history;
mod metrics;
pub mod panel;
mod plots;
mod report;
pub mod rerun_box;
mod streams;
pub mod sweep;
mod top_bar;
mod window;
mod workspace;

pub use history::History;
pub use metrics::{MetricsPanel, PreviousRun, RunMetrics, window_metrics};
pub use streams::{BROWSER_GRPC_PORT, BROWSER_WEB_PORT};
pub use window::{WindowOptions, WorkbenchApp, run_window};

use crate::rt::{self, Command, LoopStats, RtConfig, RtHandle};
use crate::telemetry::{
    self, MetricsReport, NoticeLevel, TelemetryHandle, TelemetryStatus, ViewerTarget, WindowMsg,
};
use control::{ControllerParams, PARAMS, ParamError};
use panel::FieldState;
use sim::events::Severity;
use sim::signals::PlotGroup;
use sim::{
    ConfigError, EventKind, PRESETS, PathTrace, PlantParams, RunConfig, RunEvent, RunSetup, Sample,
    Workpiece,
};
use std::path::PathBuf;
use std::sync::Arc;

/// One line of the event log.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// How much it matters (its colour).
    pub level: NoticeLevel,
    /// What happened.
    pub text: String,
}

/// A one-line result shown under a box (loaded, saved, refused).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StatusLine {
    /// How much it matters (its colour).
    pub level: NoticeLevel,
    /// What to show.
    pub text: String,
}

impl StatusLine {
    /// A success line.
    pub fn ok(text: impl Into<String>) -> Self {
        Self {
            level: NoticeLevel::Info,
            text: text.into(),
        }
    }

    /// An error line, with the error's causes.
    pub fn error(e: &(dyn std::error::Error + 'static)) -> Self {
        Self {
            level: NoticeLevel::Error,
            text: sim::report(e),
        }
    }
}

/// Why an operator action was refused or failed. Nothing is sent or changed when it is.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ActionError {
    /// A value out of its range.
    #[error(transparent)]
    Refused(#[from] ParamError),
    /// A preset or parameter file that cannot be used.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Save would overwrite a file.
    #[error("{path}: exists; tick \"overwrite\" to replace it")]
    Exists {
        /// The file.
        path: String,
    },
    /// A workpiece file that cannot be used (same errors as the command line's).
    #[error(transparent)]
    Workpiece(#[from] sim::FileError),
    /// The loop or telemetry thread could not be restarted on another workpiece.
    #[error("cannot restart the loop on the new workpiece")]
    Restart(#[source] std::io::Error),
    /// Save failed.
    #[error("{path}: cannot write")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The set could not be written as TOML.
    #[error("{path}: cannot write the set as TOML")]
    Serialise {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: toml::ser::Error,
    },
}

/// The workbench's state: the loop's handle, the parameter sets, the recorded history.
pub struct Workbench {
    rt: RtHandle,
    /// Faults planned from the command line (`gui --fault`), kept for a restarted loop.
    fault_plan: sim::FaultPlan,
    telemetry: TelemetryHandle,
    /// Streaming and recording status, refreshed every frame.
    pub streaming: TelemetryStatus,
    /// The viewer URL field.
    pub viewer_url: String,
    /// The live target the telemetry thread streams to.
    viewer: ViewerTarget,
    /// The web viewer hosted for "Open in browser", once opened (it serves until the window
    /// closes).
    web_viewer: Option<crate::web::WebViewer>,
    /// Why the web viewer could not be hosted, if it could not.
    pub web_viewer_error: Option<String>,
    /// Whether "Open in browser" opens the system's browser (tests turn it off).
    pub browser_opens: bool,
    /// Whether the loop asked for SCHED_FIFO (kept for a restart on another workpiece).
    realtime: bool,
    /// The workpiece selector's choice: a shipped name or the file loaded.
    pub workpiece_choice: String,
    /// Path field of the workpiece box.
    pub workpiece_path: String,
    /// Result of the last workpiece load.
    pub workpiece_message: Option<StatusLine>,
    /// The recording folder field.
    pub record_dir: String,
    /// Geometry rate of the Rerun streams, Hz.
    pub geometry_hz: f64,
    /// The workpiece on the rig.
    pub workpiece: Arc<Workpiece>,
    /// The rig's parameters.
    pub plant: PlantParams,
    /// The set loaded from a preset or file (what "differs" compares against).
    pub loaded: RunConfig,
    /// The set on the panel (validated; sent to the loop as a whole).
    pub edited: ControllerParams,
    /// The set the loop reports in force.
    pub applied: ControllerParams,
    /// Version of the last set sent.
    pub sent_version: u64,
    /// Version the loop reports in force.
    pub applied_version: u64,
    fields: Vec<FieldState>,
    /// Recorded samples for the plots.
    pub history: History,
    /// The latest sample.
    pub last: Option<Sample>,
    /// The latest loop statistics.
    pub stats: LoopStats,
    /// Paused by the operator.
    pub paused: bool,
    /// Simulated seconds per real second.
    pub time_scale: f64,
    /// Plot window, s.
    pub window_s: f64,
    /// Plots frozen (data still recorded).
    pub frozen: bool,
    /// Which plots are shown, in [`PlotGroup::ALL`] order.
    pub shown_plots: [bool; PlotGroup::ALL.len()],
    /// Path field of the parameter-file box.
    pub file_path: String,
    /// Result of the last load/save or refused panel action.
    pub file_message: Option<StatusLine>,
    /// Event log (phase changes, stops, edits, file and recording operations).
    pub events: Vec<Event>,
    /// Traversed tip path.
    pub path: PathTrace,
    /// The workpiece's edge, mm (computed once).
    outline_mm: Vec<[f64; 2]>,
    frame_times: std::collections::VecDeque<f64>,
    /// Frames per second over the last second, as measured by the window.
    pub fps: f64,
    /// Whether the loop thread died (it should not).
    pub loop_fault: Option<String>,
    /// The metrics panel: the run's metrics as the telemetry thread's observer has them.
    pub metrics: MetricsPanel,
    /// The run before the last Reset (faded in the plots, a column of the metrics).
    pub previous: Option<PreviousRun>,
    /// Whether the plots draw the previous run.
    pub show_previous: bool,
    /// When the run on the rig was started (its started event), s.
    pub run_start_s: Option<f64>,
    /// The Sweep panel.
    pub sweep: sweep::SweepPanel,
    /// Where to write the run's summary when it ends (`gui --summary`).
    pub summary_path: Option<PathBuf>,
    /// Close the window when the run ends (`gui --exit-at-end`).
    pub exit_at_end: bool,
    /// Whether the window should close (the run ended under `exit_at_end`).
    pub exit_requested: bool,
    /// Seed of the sensor noise (kept for a restart on another workpiece).
    seed: u64,
}

/// Seconds of history kept (the longest plot window): a whole 150 s thesis run with its
/// sequence and some rest, so that the previous run's overlay covers the run being compared
/// with it from its start (24 MB per history at 1 kHz).
pub const HISTORY_SECS: f64 = 300.0;

/// Lines kept in the event log.
const MAX_EVENTS: usize = 500;

impl Workbench {
    /// Starts the loop with the given set, rig and workpiece; `realtime` asks for SCHED_FIFO.
    pub fn with(
        loaded: RunConfig,
        plant: PlantParams,
        workpiece: Arc<Workpiece>,
        realtime: bool,
    ) -> std::io::Result<Self> {
        Self::with_viewer(loaded, plant, workpiece, realtime, ViewerTarget::None)
    }

    /// As [`Workbench::with`], streaming live to `viewer`.
    pub fn with_viewer(
        loaded: RunConfig,
        plant: PlantParams,
        workpiece: Arc<Workpiece>,
        realtime: bool,
        viewer: ViewerTarget,
    ) -> std::io::Result<Self> {
        Self::with_seed(loaded, plant, workpiece, realtime, viewer, 1)
    }

    /// As [`Workbench::with_viewer`], the sensor noise from `seed` (`gui --seed`; 1 by
    /// default, as `contourlab run`).
    pub fn with_seed(
        loaded: RunConfig,
        plant: PlantParams,
        workpiece: Arc<Workpiece>,
        realtime: bool,
        viewer: ViewerTarget,
        seed: u64,
    ) -> std::io::Result<Self> {
        let params = loaded.params;
        let geometry_hz = 50.0;
        let setup = RunSetup::new(params, plant, workpiece.clone(), seed);
        let (rt, telemetry) = spawn_threads(setup, realtime, viewer.clone(), geometry_hz)?;
        let viewer_url = match &viewer {
            ViewerTarget::Connect(u) => u.clone(),
            _ => "rerun+http://127.0.0.1:9876/proxy".to_string(),
        };
        let workpiece_choice = shipped_name(&workpiece);
        let shown_plots = PlotGroup::ALL.map(PlotGroup::shown_by_default);
        let outline_mm = sim::scene::outline_mm(&workpiece.contour);
        Ok(Self {
            rt,
            fault_plan: sim::FaultPlan::default(),
            telemetry,
            streaming: TelemetryStatus::default(),
            viewer_url,
            viewer,
            web_viewer: None,
            web_viewer_error: None,
            browser_opens: true,
            realtime,
            workpiece_choice,
            workpiece_path: String::from("piece.toml"),
            workpiece_message: None,
            record_dir: ".".to_string(),
            geometry_hz,
            workpiece,
            plant,
            loaded,
            edited: params,
            applied: params,
            sent_version: 0,
            applied_version: 0,
            fields: PARAMS.iter().map(|f| FieldState::new(f, &params)).collect(),
            history: History::new((HISTORY_SECS / sim::CONTROL_DT_SECS) as usize),
            last: None,
            stats: LoopStats::default(),
            paused: false,
            time_scale: 1.0,
            window_s: 30.0,
            frozen: false,
            shown_plots,
            file_path: String::from("params.toml"),
            file_message: None,
            events: Vec::new(),
            path: PathTrace::new(),
            outline_mm,
            frame_times: std::collections::VecDeque::new(),
            fps: 0.0,
            loop_fault: None,
            metrics: MetricsPanel::default(),
            previous: None,
            show_previous: true,
            run_start_s: None,
            sweep: sweep::SweepPanel::new(&params),
            summary_path: None,
            exit_at_end: false,
            exit_requested: false,
            seed,
        })
    }

    /// Drains the loop's rings (never blocks), the events and metrics of each tick before its
    /// sample. Call once per frame.
    pub fn poll(&mut self) {
        while let Ok(s) = self.telemetry.window.pop() {
            self.take_msgs(s.tick);
            self.take(s);
        }
        for n in self.telemetry.take_notices() {
            self.log_level(self.now_s(), n.level, n.text);
        }
        self.streaming = self.telemetry.status();
        self.poll_sweep();
        while let Ok(st) = self.rt.stats.pop() {
            self.stats = st;
        }
        if self.loop_fault.is_none() && !self.rt.is_running() {
            self.loop_fault =
                Some("the 1 kHz thread has ended; Reset restarts nothing: restart the app".into());
        }
    }

    /// Handles the events and metrics reports up to `tick`.
    fn take_msgs(&mut self, tick: u64) {
        while self
            .telemetry
            .window_msgs
            .peek()
            .is_ok_and(|m| m.tick() <= tick)
        {
            match self.telemetry.window_msgs.pop() {
                Ok(WindowMsg::Event(e)) => self.run_event(&e),
                Ok(WindowMsg::Metrics(r)) => self.metrics_report(*r),
                Err(_) => break,
            }
        }
    }

    /// A run event: the line in the event log, and what it means for the window's run.
    fn run_event(&mut self, e: &RunEvent) {
        let level = match e.kind.severity() {
            Severity::Info => NoticeLevel::Info,
            Severity::Warning => NoticeLevel::Warning,
            Severity::Error => NoticeLevel::Error,
        };
        self.log_level(e.time_s, level, e.kind.to_string());
        match e.kind {
            EventKind::Reset => {
                // The run on the rig becomes the previous run; its rig starts again at time 0.
                self.keep_as_previous();
                self.path.clear();
            }
            EventKind::Started { .. } => {
                // A run starts from the rig's state at Reset: what the history holds is the
                // idle preview before it.
                self.history.clear();
                self.path.clear();
                self.metrics.clear();
                self.run_start_s = Some(e.time_s);
            }
            EventKind::Params(p) => {
                self.applied = p.new;
                self.applied_version = p.version;
            }
            _ => {}
        }
    }

    /// The telemetry thread's metrics of the run; its summary goes to the event log and to
    /// `--summary`.
    fn metrics_report(&mut self, r: MetricsReport) {
        let (ended, time_s) = (r.ended, r.time_s);
        if !ended || self.metrics.run.summary().is_none() {
            self.metrics.run.params = Some(self.applied);
        }
        self.metrics.run.report = Some(r);
        if !ended {
            return;
        }
        let Some(m) = self.metrics.run.summary().cloned() else {
            return;
        };
        let text = format!(
            "run summary: mean t·v {:.3} mm/s, RMS e_v {:.3} mm/s, RMS force error {:.3} N, \
             end reached {}, stop {}",
            m.mean_tangent_velocity_mm_s,
            m.rms_velocity_error_mm_s,
            m.rms_force_error_n,
            m.end_reached,
            m.stop_kind.map_or("none", |k| k.name())
        );
        self.log(time_s, text);
        if let Some(path) = self.summary_path.clone() {
            let written = serde_json::to_string_pretty(&m)
                .map_err(std::io::Error::other)
                .and_then(|json| std::fs::write(&path, json + "\n"));
            match written {
                Ok(()) => self.log(time_s, format!("summary written to {}", path.display())),
                Err(e) => self.log_level(
                    time_s,
                    NoticeLevel::Error,
                    format!("{}: cannot write the summary: {e}", path.display()),
                ),
            }
        }
        if self.exit_at_end {
            self.exit_requested = true;
        }
    }

    fn take(&mut self, s: Sample) {
        self.path.push(&s);
        self.history.push(&s);
        self.last = Some(s);
    }

    fn log(&mut self, time_s: f64, text: String) {
        self.log_level(time_s, NoticeLevel::Info, text);
    }

    fn log_level(&mut self, time_s: f64, level: NoticeLevel, text: String) {
        self.events.push(Event {
            time_s,
            level,
            text,
        });
        if self.events.len() > MAX_EVENTS {
            self.events.remove(0);
        }
    }

    fn now_s(&self) -> f64 {
        self.last.map_or(0.0, |s| s.tel.time_s)
    }

    /// Plans faults for the run (`gui --fault`): sent to the loop now, and given again to a
    /// loop restarted on another workpiece.
    pub fn set_fault_plan(&mut self, plan: sim::FaultPlan) {
        self.fault_plan = plan;
        for f in plan.iter() {
            self.command(Command::AddFault(*f));
        }
    }

    /// Sends a command to the loop; logs if the ring is full.
    pub fn command(&mut self, c: Command) {
        if !self.rt.send(c) {
            self.log_level(
                self.now_s(),
                NoticeLevel::Error,
                "command ring full: the loop is not taking commands".into(),
            );
        }
        match c {
            Command::Pause => self.paused = true,
            Command::Resume => self.paused = false,
            // The run's history, path and metrics roll over when the stream shows the reset
            // (time starts again), not now: samples still in flight belong to the old run.
            Command::Reset => self.paused = false,
            Command::SetTimeScale(s) => self.time_scale = s,
            _ => {}
        }
        match c {
            Command::Apply { .. } => {}
            Command::InjectFault(f) => {
                let text = match f.duration_s.is_finite() {
                    true => format!("operator: inject {} for {} s", f.kind.name(), f.duration_s),
                    false => format!("operator: inject {}", f.kind.name()),
                };
                self.log(self.now_s(), text);
            }
            Command::AddFault(f) => self.log(self.now_s(), format!("fault planned: {f}")),
            _ => self.log(self.now_s(), format!("operator: {c:?}")),
        }
    }

    /// Keeps the run on the rig as the previous run (if it started) and starts an empty
    /// history and metrics for the next.
    fn keep_as_previous(&mut self) {
        if self.run_start_s.is_some() && !self.history.is_empty() {
            let cap = (HISTORY_SECS / sim::CONTROL_DT_SECS) as usize;
            let history = std::mem::replace(&mut self.history, History::new(cap));
            self.previous = Some(PreviousRun {
                history,
                metrics: self.metrics.run.current().cloned(),
                params: self.metrics.run.params.unwrap_or(self.applied),
                start_s: self.run_start_s,
            });
        } else {
            self.history.clear();
        }
        self.metrics.clear();
        self.run_start_s = None;
    }

    /// Validates a whole set and sends it; on error nothing is sent and the reason is
    /// returned. The edits (old → new) go to the event log now as the operator's; the set's
    /// `params` event says when it took effect, in the log, in Rerun and in recordings.
    pub fn apply(&mut self, candidate: ControllerParams) -> Result<(), ParamError> {
        candidate.validate()?;
        let before = self.edited;
        self.edited = candidate;
        self.sent_version += 1;
        let version = self.sent_version;
        for (spec, st) in PARAMS.iter().zip(self.fields.iter_mut()) {
            if (spec.get)(&before).to_bits() != (spec.get)(&candidate).to_bits() {
                st.reset(spec, &candidate);
            }
        }
        let edits: Vec<String> = before.changes(&candidate).map(|c| c.to_string()).collect();
        for e in edits {
            self.log(self.now_s(), format!("edit {e}"));
        }
        self.command(Command::Apply {
            version,
            params: candidate,
        });
        Ok(())
    }

    /// Whether a sent set is not yet reported in force.
    pub fn pending(&self) -> bool {
        self.sent_version != self.applied_version
    }

    /// Notes one frame's time for the frame-rate display.
    pub fn frame(&mut self, time_s: f64) {
        self.frame_times.push_back(time_s);
        while self.frame_times.front().is_some_and(|t| time_s - t > 1.0) {
            self.frame_times.pop_front();
        }
        self.fps = self.frame_times.len() as f64;
    }

    /// Ends the loop, then the telemetry thread, which completes an open recording with every
    /// tick the loop produced (also on drop).
    pub fn shutdown(&mut self) {
        self.rt.shutdown();
        self.telemetry.shutdown();
    }

    /// Names of the shipped presets.
    pub fn preset_names() -> impl Iterator<Item = &'static str> {
        PRESETS.iter().map(|(n, _)| *n)
    }

    /// The panel's state of the parameter at `index` of [`PARAMS`].
    pub(crate) fn field_mut(&mut self, index: usize) -> &mut FieldState {
        &mut self.fields[index]
    }
}

/// Starts the 1 kHz loop on `setup` and the telemetry thread that drains it, as the window
/// runs them (the process's memory is not locked: locking the whole window process, Mesa,
/// fonts and Rerun included, made it 372 MB resident instead of about 150 MB; the headless
/// loops, rt-check and stream-check, lock).
pub(crate) fn spawn_threads(
    setup: RunSetup,
    realtime: bool,
    viewer: ViewerTarget,
    geometry_hz: f64,
) -> std::io::Result<(RtHandle, TelemetryHandle)> {
    let (workpiece, plant) = ((*setup.workpiece).clone(), setup.rig);
    let cfg = RtConfig {
        realtime,
        telemetry_capacity: 1 << 14,
        lock_memory: false,
        ..RtConfig::new(setup)
    };
    let mut rt = rt::spawn(cfg)?;
    let (samples, events) = rt.take_streams();
    let telemetry = telemetry::spawn(samples, events, workpiece, plant, viewer, geometry_hz)?;
    Ok((rt, telemetry))
}

/// The name in the shipped library of a workpiece, else its own name (a file's).
fn shipped_name(workpiece: &Workpiece) -> String {
    sim::WORKPIECES
        .iter()
        .find(|(name, _)| {
            Workpiece::shipped(name, f64::INFINITY, 0.0)
                .and_then(Result::ok)
                .is_some_and(|w| w == *workpiece)
        })
        .map_or_else(|| workpiece.name.clone(), |(name, _)| (*name).to_string())
}
