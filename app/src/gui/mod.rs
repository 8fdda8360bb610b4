//! The live workbench: a ControlDesk-style window over the 1 kHz loop.
//!
//! [`Workbench`] holds everything the window shows and does; it never waits on the loop: it
//! drains the loop's rings each frame and sends commands and whole parameter sets through the
//! command ring. [`WorkbenchApp`] wraps it for eframe.

mod fields;
mod history;
mod view;

pub use fields::{FIELDS, FieldSpec};
pub use history::History;

use crate::config::{PRESETS, RunConfig};
use crate::rt::{self, Command, LoopStats, RtConfig, RtHandle, Sample};
use crate::telemetry::{self, TelemetryCommand, TelemetryHandle, TelemetryStatus, ViewerTarget};
use control::{ControllerParams, TangentController};
use fields::FieldState;
use sim::{PlantParams, Workpiece};
use std::path::PathBuf;

/// One line of the event log.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// What happened.
    pub text: String,
}

/// The workbench's state: the loop's handle, the parameter sets, the recorded history.
pub struct Workbench {
    rt: RtHandle,
    telemetry: TelemetryHandle,
    /// Streaming and recording status, refreshed every frame.
    pub streaming: TelemetryStatus,
    /// The viewer URL field.
    pub viewer_url: String,
    /// The recording folder field.
    pub record_dir: String,
    /// Geometry rate of the Rerun streams, Hz.
    pub geometry_hz: f64,
    /// The workpiece on the rig.
    pub workpiece: Workpiece,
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
    /// Path field of the parameter-file box.
    pub file_path: String,
    /// Result of the last load/save.
    pub file_message: Option<Result<String, String>>,
    /// Event log (phase changes, stops, edits, file operations).
    pub events: Vec<Event>,
    /// Traversed tip path (decimated), m.
    pub path: Vec<[f64; 2]>,
    last_phase: Option<control::Phase>,
    frame_times: std::collections::VecDeque<f64>,
    /// Frames per second over the last second, as measured by the window.
    pub fps: f64,
    /// Whether the loop thread died (it should not).
    pub loop_fault: Option<String>,
}

/// Seconds of history kept (the longest plot window).
pub const HISTORY_SECS: f64 = 120.0;

impl Workbench {
    /// Starts the loop with the default preset on the thesis workpiece.
    pub fn new() -> std::io::Result<Self> {
        let loaded =
            RunConfig::preset(crate::config::DEFAULT_PRESET).map_err(std::io::Error::other)?;
        Self::with(loaded, PlantParams::default(), Workpiece::thesis(), true)
    }

    /// Starts the loop with the given set, rig and workpiece; `realtime` asks for SCHED_FIFO.
    pub fn with(
        loaded: RunConfig,
        plant: PlantParams,
        workpiece: Workpiece,
        realtime: bool,
    ) -> std::io::Result<Self> {
        Self::with_viewer(loaded, plant, workpiece, realtime, ViewerTarget::None)
    }

    /// As [`Workbench::with`], streaming live to `viewer`.
    pub fn with_viewer(
        loaded: RunConfig,
        plant: PlantParams,
        workpiece: Workpiece,
        realtime: bool,
        viewer: ViewerTarget,
    ) -> std::io::Result<Self> {
        let params = loaded.params_for(&workpiece);
        let cfg = RtConfig {
            realtime,
            telemetry_capacity: 1 << 14,
            ..RtConfig::new(params, plant, workpiece.clone())
        };
        let mut rt = rt::spawn(cfg)?;
        let (_, placeholder) = rtrb::RingBuffer::new(1);
        let samples = std::mem::replace(&mut rt.samples, placeholder);
        let geometry_hz = 50.0;
        let viewer_url = match &viewer {
            ViewerTarget::Connect(u) => u.clone(),
            _ => "rerun+http://127.0.0.1:9876/proxy".to_string(),
        };
        let telemetry = telemetry::spawn(samples, workpiece.clone(), plant, viewer, geometry_hz)?;
        Ok(Self {
            rt,
            telemetry,
            streaming: TelemetryStatus::default(),
            viewer_url,
            record_dir: ".".to_string(),
            geometry_hz,
            workpiece,
            plant,
            loaded,
            edited: params,
            applied: params,
            sent_version: 0,
            applied_version: 0,
            fields: FIELDS.iter().map(|f| FieldState::new(f, &params)).collect(),
            history: History::new((HISTORY_SECS / crate::CONTROL_DT_SECS) as usize),
            last: None,
            stats: LoopStats::default(),
            paused: false,
            time_scale: 1.0,
            window_s: 30.0,
            frozen: false,
            file_path: String::from("params.toml"),
            file_message: None,
            events: Vec::new(),
            path: Vec::new(),
            last_phase: None,
            frame_times: std::collections::VecDeque::new(),
            fps: 0.0,
            loop_fault: None,
        })
    }

    /// Drains the loop's rings (never blocks). Call once per frame.
    pub fn poll(&mut self) {
        while let Ok(s) = self.telemetry.window.pop() {
            self.take(s);
        }
        let st = self.telemetry.status();
        if let Some(m) = &self.telemetry.take_message() {
            let text = match m {
                Ok(t) => t.clone(),
                Err(e) => format!("error: {e}"),
            };
            self.log(self.now_s(), text);
        }
        self.streaming = st;
        while let Ok(st) = self.rt.stats.pop() {
            self.stats = st;
        }
        if self.loop_fault.is_none() && !self.rt.is_running() {
            self.loop_fault =
                Some("the 1 kHz thread has ended; Reset restarts nothing: restart the app".into());
        }
    }

    fn take(&mut self, s: Sample) {
        if s.params_version != self.applied_version {
            if s.params_version == self.sent_version {
                self.applied = self.edited;
            }
            self.applied_version = s.params_version;
            self.log(
                s.tel.time_s,
                format!(
                    "parameter set {} in force from tick {}",
                    s.params_version, s.tick
                ),
            );
        }
        if self.last_phase != Some(s.tel.phase) {
            let text = match s.tel.stop {
                Some(stop) if s.tel.phase == control::Phase::Stopped => {
                    format!("phase: stopped ({stop})")
                }
                _ => format!("phase: {}", s.tel.phase.label()),
            };
            self.log(s.tel.time_s, text);
            self.last_phase = Some(s.tel.phase);
        }
        if s.tel.phase == control::Phase::Tracking && s.tick.is_multiple_of(50) {
            self.path.push([s.tel.tip_x_m, s.tel.tip_y_m]);
        }
        self.history.push(&s);
        self.last = Some(s);
    }

    fn log(&mut self, time_s: f64, text: String) {
        self.events.push(Event { time_s, text });
        if self.events.len() > 500 {
            self.events.remove(0);
        }
    }

    fn now_s(&self) -> f64 {
        self.last.map_or(0.0, |s| s.tel.time_s)
    }

    /// Sends a command to the loop; logs if the ring is full.
    pub fn command(&mut self, c: Command) {
        if !self.rt.send(c) {
            self.log(
                self.now_s(),
                "command ring full: the loop is not taking commands".into(),
            );
        }
        match c {
            Command::Pause => self.paused = true,
            Command::Resume => self.paused = false,
            Command::Reset => {
                self.paused = false;
                self.path.clear();
                self.history.clear();
                self.last_phase = None;
            }
            Command::SetTimeScale(s) => self.time_scale = s,
            _ => {}
        }
        if !matches!(c, Command::Apply { .. }) {
            self.log(self.now_s(), format!("operator: {c:?}"));
        }
    }

    /// Validates the panel's set as a whole and sends it; on error nothing is sent and the
    /// reason is returned.
    pub fn apply(&mut self, candidate: ControllerParams) -> Result<(), String> {
        candidate.validate().map_err(|e| e.to_string())?;
        let before = self.edited;
        self.edited = candidate;
        self.sent_version += 1;
        let version = self.sent_version;
        self.command(Command::Apply {
            version,
            params: candidate,
        });
        for (f, st) in FIELDS.iter().zip(self.fields.iter_mut()) {
            let (old, new) = ((f.get)(&before), (f.get)(&candidate));
            if old != new {
                st.reset(f, &candidate);
                let text = format!("edit {}: {} -> {} {}", f.label, old, new, f.unit);
                self.events.push(Event {
                    time_s: self.last.map_or(0.0, |s| s.tel.time_s),
                    text,
                });
            }
        }
        if before.velocity.controller != candidate.velocity.controller {
            let text = format!(
                "edit tangent controller: {} -> {}",
                before.velocity.controller.label(),
                candidate.velocity.controller.label()
            );
            self.events.push(Event {
                time_s: self.now_s(),
                text,
            });
        }
        Ok(())
    }

    /// Whether a sent set is not yet reported in force.
    pub fn pending(&self) -> bool {
        self.sent_version != self.applied_version
    }

    /// Loads a shipped preset and sends it.
    pub fn load_preset(&mut self, name: &str) -> Result<(), String> {
        let cfg = RunConfig::preset(name).map_err(|e| e.to_string())?;
        self.load(cfg, format!("preset {name}"))
    }

    /// Loads a parameter file and sends it; a bad file changes nothing and says why.
    pub fn load_file(&mut self, path: &str) -> Result<(), String> {
        let cfg = RunConfig::load(&PathBuf::from(path)).map_err(|e| e.to_string())?;
        self.load(cfg, format!("file {path}"))
    }

    fn load(&mut self, cfg: RunConfig, what: String) -> Result<(), String> {
        let params = cfg.params_for(&self.workpiece);
        self.apply(params)?;
        self.loaded = cfg;
        self.log(self.now_s(), format!("loaded {what}"));
        Ok(())
    }

    /// Saves the panel's set as a parameter file (refuses to overwrite unless `overwrite`).
    pub fn save_file(&mut self, path: &str, overwrite: bool) -> Result<(), String> {
        let p = PathBuf::from(path);
        if p.exists() && !overwrite {
            return Err(format!("{path}: exists; tick \"overwrite\" to replace it"));
        }
        let text = crate::config::to_toml(&self.loaded.meta.label, &self.edited)
            .map_err(|e| format!("{path}: {e}"))?;
        std::fs::write(&p, text).map_err(|e| format!("{path}: cannot write: {e}"))?;
        self.log(self.now_s(), format!("saved {path}"));
        Ok(())
    }

    /// Fields whose panel value differs from the loaded set: (label, loaded, panel, unit).
    pub fn differences(&self) -> Vec<(&'static str, f64, f64, &'static str)> {
        let base = self.loaded.params_for(&self.workpiece);
        let mut d: Vec<_> = FIELDS
            .iter()
            .filter(|f| (f.get)(&base) != (f.get)(&self.edited))
            .map(|f| (f.label, (f.get)(&base), (f.get)(&self.edited), f.unit))
            .collect();
        if base.velocity.controller != self.edited.velocity.controller {
            d.push((
                "tangent controller",
                controller_code(base.velocity.controller),
                controller_code(self.edited.velocity.controller),
                "",
            ));
        }
        d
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

    /// Starts recording into the folder field's folder.
    pub fn start_recording(&mut self) {
        let dir = PathBuf::from(self.record_dir.trim());
        self.telemetry.send(TelemetryCommand::StartRecording(dir));
    }

    /// Stops the recording (files complete on return of the telemetry thread's next pass).
    pub fn stop_recording(&mut self) {
        self.telemetry.send(TelemetryCommand::StopRecording);
    }

    /// Changes the live viewer target.
    pub fn set_viewer(&mut self, target: ViewerTarget) {
        self.telemetry.send(TelemetryCommand::SetViewer(target));
    }

    /// Changes the geometry rate of the Rerun streams.
    pub fn set_geometry_hz(&mut self, hz: f64) {
        self.geometry_hz = hz;
        self.telemetry.send(TelemetryCommand::SetGeometryHz(hz));
    }

    /// Names of the shipped presets.
    pub fn preset_names() -> impl Iterator<Item = &'static str> {
        PRESETS.iter().map(|(n, _)| *n)
    }
}

fn controller_code(c: TangentController) -> f64 {
    match c {
        TangentController::PDob => 0.0,
        TangentController::DynamicsPi => 1.0,
        TangentController::ConventionalPi => 2.0,
    }
}

/// eframe wrapper.
pub struct WorkbenchApp {
    /// The workbench.
    pub bench: Workbench,
    /// Print frame rate and loop health to stdout every this many seconds (`gui --report`).
    pub report_every_s: Option<f64>,
    last_report_s: f64,
}

impl eframe::App for WorkbenchApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        if crate::interrupted() {
            // Ctrl+C in the terminal: close the window like the close button would.
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        self.bench.poll();
        let t = ctx.input(|i| i.time);
        self.bench.frame(t);
        if let Some(every) = self.report_every_s
            && t - self.last_report_s >= every
        {
            self.last_report_s = t;
            let st = &self.bench.stats;
            println!(
                "t={t:.0}s fps={:.0} history={} window={:.0}s ticks={} tick_compute_p99_us={:.0} tick_compute_max_us={:.0} wake_lateness_p99_us={:.0} missed_ticks={} telemetry_drops={} tick_allocations={}",
                self.bench.fps,
                self.bench.history.len(),
                self.bench.window_s,
                st.ticks,
                st.tick_compute_p99_us,
                st.tick_compute_max_us,
                st.wake_lateness_p99_us,
                st.missed_ticks,
                st.telemetry_drops,
                st.tick_allocations
            );
        }
        // The loop runs on; redraw continuously so the plots move.
        ctx.request_repaint();
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.bench.ui(ui);
    }

    fn on_exit(&mut self, _gl: Option<&eframe::glow::Context>) {
        self.bench.shutdown();
    }
}

/// Opens the window (blocks until it is closed; the loop ends with it). With `report_every_s`,
/// prints the frame rate and the loop's health to stdout that often; `window_s` and
/// `time_scale` set the plot window and the pacing at start; `viewer` is the live Rerun target.
pub fn run_window(
    report_every_s: Option<f64>,
    window_s: f64,
    time_scale: f64,
    viewer: ViewerTarget,
) -> anyhow::Result<()> {
    let loaded = RunConfig::preset(crate::config::DEFAULT_PRESET)?;
    let mut bench = Workbench::with_viewer(
        loaded,
        PlantParams::default(),
        Workpiece::thesis(),
        true,
        viewer,
    )?;
    bench.window_s = window_s.clamp(1.0, HISTORY_SECS);
    if time_scale != 1.0 {
        bench.command(Command::SetTimeScale(time_scale));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("contourlab"),
        ..Default::default()
    };
    eframe::run_native(
        "contourlab",
        options,
        Box::new(move |_cc| {
            Ok(Box::new(WorkbenchApp {
                bench,
                report_every_s,
                last_report_s: 0.0,
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
