//! The live workbench: a ControlDesk-style window over the 1 kHz loop.
//!
//! [`Workbench`] holds the panels, each owning its state and drawing itself with `ui`, as
//! egui's demo does, and the [`Link`] to the loop and telemetry threads. It never waits on the
//! loop: each frame it drains the telemetry thread's rings (samples, then the run's events and
//! metrics in tick order) and hands them to the panels; operator actions go back through the
//! link as commands and whole validated parameter sets. [`WorkbenchApp`] wraps it for eframe
//! (`window`, with the `--report` lines of `report`).
//!
//! The panels: [`ParamsPanel`] (instrument panel and parameter sets, generated from
//! `control::PARAMS`), [`PlotsPanel`], [`WorkspacePanel`] (the workspace view and the workpiece
//! on the rig), [`MetricsPanel`], [`RerunPanel`], [`SweepPanel`], [`FaultsPanel`], the top bar
//! and the displays; [`RunView`] is the run as the window has it and [`EventLog`] its log.

mod capture;
mod compare;
mod displays;
mod faults;
mod history;
pub mod layout;
mod link;
mod log;
mod metrics;
mod params;
mod plots;
mod report;
pub mod rerun_box;
mod run;
pub mod sweep;
mod top_bar;
pub mod tune;
mod window;
mod workspace;

pub use capture::CapturePanel;
pub use compare::{CompareBox, OpenError, OpenedRecording, read_recording};
pub use faults::FaultsPanel;
pub use history::{History, Row};
pub use layout::{Layout, LayoutError};
pub use link::Link;
pub use log::{Event, EventLog};
pub use metrics::{MetricsPanel, PreviousRun, RunMetrics, window_metrics};
pub use params::{EntryError, FieldState, Page, ParamsPanel, ResetTo, UNDO_DEPTH, parse_entry};
pub use plots::{CursorReading, PlotsPanel, cursor_readout};
pub use rerun_box::{BROWSER_GRPC_PORT, BROWSER_WEB_PORT, RerunPanel};
pub use run::RunView;
pub use sweep::SweepPanel;
pub use top_bar::TopBar;
pub use tune::TunePanel;
pub use window::{WindowOptions, WorkbenchApp, run_window};
pub use workspace::{WorkpieceRequest, WorkspacePanel};

use crate::rt::Command;
use crate::telemetry::{MetricsReport, NoticeLevel, ViewerTarget, WindowMsg};
use control::ParamError;
use sim::events::Severity;
use sim::{ConfigError, EventKind, PlantParams, RunConfig, RunEvent, RunSetup, Sample, Workpiece};
use std::path::PathBuf;
use std::sync::Arc;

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
    /// A recording that cannot be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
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

/// The workbench: the panels, the run as the window has it, and the link to the loop.
pub struct Workbench {
    /// The loop and telemetry threads, and what they report.
    pub link: Link,
    /// The run as the window has it (latest sample, history, path, previous run).
    pub run: RunView,
    /// The event log.
    pub log: EventLog,
    /// The parameter sets and the instrument panel.
    pub params: ParamsPanel,
    /// The plotters.
    pub plots: PlotsPanel,
    /// The workspace view and the workpiece on the rig.
    pub workspace: WorkspacePanel,
    /// The run's metrics as the telemetry thread's observer has them.
    pub metrics: MetricsPanel,
    /// The Rerun box.
    pub rerun: RerunPanel,
    /// The Sweep panel.
    pub sweep: SweepPanel,
    /// The Tune panel.
    pub tune: TunePanel,
    /// The Faults panel.
    pub faults: FaultsPanel,
    /// The top bar.
    pub top: TopBar,
    /// The Compare box (a recording opened as the previous run).
    pub compare: CompareBox,
    /// The Capture panel (triggered capture, bookmarks).
    pub capture: CapturePanel,
    /// The side panels' widths as last drawn (left, right), px.
    pub panel_widths: [f32; 2],
    /// Widths a layout asked for, applied at the next frame.
    pending_widths: [Option<f32>; 2],
    /// The layout file field of the layout menu, and the last result.
    pub layout_path: String,
    /// The last layout load or save.
    pub layout_message: Option<StatusLine>,
    /// Where to write the run's summary when it ends (`gui --summary`).
    pub summary_path: Option<PathBuf>,
    /// Close the window when the run ends (`gui --exit-at-end`).
    pub exit_at_end: bool,
    /// Whether the window should close (the run ended under `exit_at_end`).
    pub exit_requested: bool,
}

/// Default width of the left panel (instruments), px.
const LEFT_PANEL_PX: f32 = 350.0;
/// Default width of the right panel (workspace, displays, metrics), px.
const RIGHT_PANEL_PX: f32 = 440.0;

/// Seconds of history kept (the longest plot window): a whole 150 s thesis run with its
/// sequence and some rest, so that the previous run's overlay covers the run being compared
/// with it from its start (about 30 MB per history at 1 kHz).
pub const HISTORY_SECS: f64 = 300.0;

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
        let setup = RunSetup::new(params, plant, workpiece.clone(), seed);
        let link = Link::start(setup, realtime, viewer.clone(), 50.0)?;
        Ok(Self {
            link,
            run: RunView::default(),
            log: EventLog::default(),
            params: ParamsPanel::new(loaded),
            plots: PlotsPanel::default(),
            workspace: WorkspacePanel::new(workpiece, plant),
            metrics: MetricsPanel::default(),
            rerun: RerunPanel::new(&viewer),
            sweep: SweepPanel::new(&params),
            tune: TunePanel::default(),
            faults: FaultsPanel::default(),
            top: TopBar::default(),
            compare: CompareBox::default(),
            capture: CapturePanel::default(),
            panel_widths: [LEFT_PANEL_PX, RIGHT_PANEL_PX],
            pending_widths: [None, None],
            layout_path: "layout.toml".into(),
            layout_message: None,
            summary_path: None,
            exit_at_end: false,
            exit_requested: false,
        })
    }

    /// Drains the telemetry thread's rings (never blocks), the events and metrics of each tick
    /// before its sample. Call once per frame.
    pub fn poll(&mut self) {
        while let Ok(s) = self.link.telemetry.window.pop() {
            self.take_msgs(s.tick);
            self.run.take(s);
        }
        let now_s = self.run.now_s();
        self.link.refresh(&mut self.log, now_s);
        self.sweep.poll(&mut self.log, now_s);
        self.tune.poll(&mut self.log, now_s);
    }

    /// Handles the events and metrics reports up to `tick`.
    fn take_msgs(&mut self, tick: u64) {
        while self
            .link
            .telemetry
            .window_msgs
            .peek()
            .is_ok_and(|m| m.tick() <= tick)
        {
            match self.link.telemetry.window_msgs.pop() {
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
        self.log.push(e.time_s, level, e.kind.to_string());
        match e.kind {
            EventKind::Reset => {
                // The run on the rig becomes the previous run; its rig starts again at time 0.
                let params = self.metrics.run.params.unwrap_or(self.params.applied);
                self.run.reset(self.metrics.run.current().cloned(), params);
                self.metrics.clear();
            }
            EventKind::Started { .. } => {
                self.run.started(e.time_s);
                self.metrics.clear();
            }
            EventKind::Params(p) => self.params.in_force(p.version, &p.new),
            _ => {}
        }
    }

    /// The telemetry thread's metrics of the run; its summary goes to the event log and to
    /// `--summary`.
    fn metrics_report(&mut self, r: MetricsReport) {
        let (ended, time_s) = (r.ended, r.time_s);
        if self.metrics.run.summary().is_none() {
            // The set in force at the run's last tracking tick.
            self.metrics.run.params = Some(self.params.applied);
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
        self.log.info(time_s, text);
        if let Some(path) = self.summary_path.clone() {
            let written = serde_json::to_string_pretty(&m)
                .map_err(std::io::Error::other)
                .and_then(|json| std::fs::write(&path, json + "\n"));
            match written {
                Ok(()) => self
                    .log
                    .info(time_s, format!("summary written to {}", path.display())),
                Err(e) => self.log.push(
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

    /// The latest sample.
    pub fn last(&self) -> Option<&Sample> {
        self.run.last.as_ref()
    }

    /// Sends a command to the loop (noted in the event log).
    pub fn command(&mut self, c: Command) {
        let now_s = self.run.now_s();
        self.link.command(c, &mut self.log, now_s);
    }

    /// Validates a whole set and sends it ([`ParamsPanel::apply`]).
    pub fn apply(&mut self, candidate: control::ControllerParams) -> Result<(), ParamError> {
        let now_s = self.run.now_s();
        self.params
            .apply(candidate, &mut self.link, &mut self.log, now_s)
    }

    /// Loads a shipped preset and sends it ([`ParamsPanel::load_preset`]).
    pub fn load_preset(&mut self, name: &str) -> Result<(), ActionError> {
        let now_s = self.run.now_s();
        self.params
            .load_preset(name, &mut self.link, &mut self.log, now_s)
    }

    /// Plans faults for the run (`gui --fault`): sent to the loop now, and given again to a
    /// loop restarted on another workpiece.
    pub fn set_fault_plan(&mut self, plan: sim::FaultPlan) {
        self.link.fault_plan = plan;
        for f in plan.iter() {
            self.command(Command::AddFault(*f));
        }
    }

    /// Puts a shipped workpiece (by name) on the rig; see [`Workbench::set_workpiece`].
    pub fn load_shipped_workpiece(&mut self, name: &str) -> Result<(), ActionError> {
        let wp = self.workspace.shipped(name)?;
        self.set_workpiece(wp, name.to_string())
    }

    /// Puts the workpiece of a file on the rig; see [`Workbench::set_workpiece`].
    pub fn load_workpiece_file(&mut self, path: &str) -> Result<(), ActionError> {
        let wp = self.workspace.from_file(path)?;
        self.set_workpiece(wp, path.to_string())
    }

    /// Puts another workpiece on the rig: the loop and the telemetry thread are restarted on it
    /// (a recording in progress is completed first), idle at the home pose with the parameter
    /// set in force and the time scale kept. The run so far becomes the previous run.
    pub fn set_workpiece(&mut self, wp: Arc<Workpiece>, choice: String) -> Result<(), ActionError> {
        // A viewer spawned at launch is still there: connect to it instead of spawning another.
        let viewer = match &self.link.viewer {
            ViewerTarget::Spawn => ViewerTarget::Connect(self.rerun.viewer_url.clone()),
            v => v.clone(),
        };
        let setup = RunSetup::new(
            self.params.live(),
            self.workspace.plant,
            wp.clone(),
            self.link.seed,
        )
        .with_faults(self.link.fault_plan);
        let now_s = self.run.now_s();
        self.link
            .restart(setup, viewer)
            .map_err(ActionError::Restart)?;
        let params = self.metrics.run.params.unwrap_or(self.params.applied);
        self.run
            .restarted(self.metrics.run.current().cloned(), params);
        self.metrics.clear();
        self.params.restarted();
        self.workspace.put(wp, choice);
        let text = format!("workpiece: {}", self.workspace.workpiece.name);
        self.log.info(now_s, text);
        Ok(())
    }

    /// A workpiece the operator asked for in the workspace box: loaded, or why not.
    fn workpiece_request(&mut self, r: WorkpieceRequest) {
        let (what, result) = match &r {
            WorkpieceRequest::Shipped(name) => {
                (name.to_string(), self.load_shipped_workpiece(name))
            }
            WorkpieceRequest::File(path) => (path.clone(), self.load_workpiece_file(path)),
        };
        self.workspace.workpiece_message = Some(match result {
            Ok(()) => StatusLine::ok(format!("workpiece {what} loaded: press Start")),
            Err(e) => StatusLine::error(&e),
        });
    }

    /// Undoes the last edit of the working page (Ctrl+Z).
    pub fn undo(&mut self) -> bool {
        let now_s = self.run.now_s();
        self.params.undo(&mut self.link, &mut self.log, now_s)
    }

    /// Redoes the last undone edit (Ctrl+Shift+Z).
    pub fn redo(&mut self) -> bool {
        let now_s = self.run.now_s();
        self.params.redo(&mut self.link, &mut self.log, now_s)
    }

    /// Puts the other parameter page in force (Ctrl+R).
    pub fn switch_page(&mut self) {
        let now_s = self.run.now_s();
        self.params
            .switch_page(&mut self.link, &mut self.log, now_s);
    }

    /// Opens a recording (CSV or `.rrd`) as the previous run: drawn faded behind the run on the rig and
    /// lined up at its Start; its parameter set (if recorded beside it) on the reference page.
    /// A file that cannot be used changes nothing and says why.
    pub fn open_recording(&mut self, path: &str) -> Result<(), ActionError> {
        let opened = read_recording(std::path::Path::new(path), run::history_capacity())?;
        let now_s = self.run.now_s();
        let set = match opened.params {
            // The reference page in force runs the rig: comparing must not change what runs.
            Some(_) if self.params.page == Page::Reference => format!(
                "its set ({}) not put on the reference page, which is in force: switch to the \
                 working page and open it again",
                opened.params_path.display()
            ),
            Some(p) => {
                self.params.set_reference(
                    p,
                    format!("recording {path}"),
                    &mut self.link,
                    &mut self.log,
                    now_s,
                );
                format!(
                    "its set from {} on the reference page",
                    opened.params_path.display()
                )
            }
            None => format!(
                "no parameter set beside it ({}): the reference page is kept",
                opened.params_path.display()
            ),
        };
        self.log.info(
            now_s,
            format!(
                "opened {path} as the previous run: {} ticks, {set}",
                opened.ticks
            ),
        );
        self.run.previous = Some(opened.previous);
        self.plots.show_previous = true;
        Ok(())
    }

    /// The window's layout as it is now: the plots, their checkboxes, the panels' widths.
    pub fn layout(&self) -> Layout {
        // A panel dragged beyond what a layout file accepts is saved at the nearest width it
        // does, so the window always reads its own layout back.
        let px = |w: f32| Some(w.clamp(layout::PANEL_PX.0, layout::PANEL_PX.1));
        Layout {
            left_panel_px: px(self.panel_widths[0]),
            right_panel_px: px(self.panel_widths[1]),
            ..self.plots.layout()
        }
    }

    /// Takes a (checked) layout: the plots now, the panels' widths at the next frame.
    pub fn apply_layout(&mut self, l: &Layout) {
        self.plots.take_layout(l);
        self.pending_widths = [l.left_panel_px, l.right_panel_px];
        for (w, p) in self.panel_widths.iter_mut().zip(self.pending_widths) {
            if let Some(p) = p {
                *w = p;
            }
        }
    }

    /// Loads a layout file; a bad file changes nothing and says why.
    pub fn load_layout(&mut self, path: &std::path::Path) -> Result<(), LayoutError> {
        let l = Layout::load(path)?;
        self.apply_layout(&l);
        let now_s = self.run.now_s();
        self.log
            .info(now_s, format!("layout loaded from {}", path.display()));
        Ok(())
    }

    /// Saves the window's layout to a file.
    pub fn save_layout(&mut self, path: &std::path::Path) -> Result<(), LayoutError> {
        self.layout().save(path)?;
        let now_s = self.run.now_s();
        self.log
            .info(now_s, format!("layout saved to {}", path.display()));
        Ok(())
    }

    /// The layout box: a file to load the layout from or save it to.
    fn layout_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Layout");
        ui.horizontal(|ui| {
            let l = ui.label("layout file");
            ui.add(egui::TextEdit::singleline(&mut self.layout_path).desired_width(160.0))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let path = PathBuf::from(self.layout_path.trim());
            if ui.button("Load layout").clicked() {
                self.layout_message = Some(match self.load_layout(&path) {
                    Ok(()) => StatusLine::ok(format!("layout loaded from {}", path.display())),
                    Err(e) => StatusLine::error(&e),
                });
            }
            if ui.button("Save layout").clicked() {
                self.layout_message = Some(match self.save_layout(&path) {
                    Ok(()) => StatusLine::ok(format!("layout saved to {}", path.display())),
                    Err(e) => StatusLine::error(&e),
                });
            }
        });
        if let Some(m) = &self.layout_message {
            ui.label(top_bar::status_text(m));
        }
    }

    /// Notes one frame's time for the frame-rate display.
    pub fn frame(&mut self, time_s: f64) {
        self.top.frame(time_s);
    }

    /// Ends the loop, then the telemetry thread, which completes an open recording with every
    /// tick the loop produced (also on drop).
    pub fn shutdown(&mut self) {
        self.link.shutdown();
    }

    /// The window's keys, taken only while no widget has the keyboard (a text field's own
    /// Ctrl+Z undoes its typing): Ctrl+Z and Ctrl+Shift+Z undo and redo the working page,
    /// Ctrl+R switches the page in force, Ctrl+B puts a bookmark into the run.
    fn shortcuts(&mut self, ctx: &egui::Context, now_s: f64) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |m, k| ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(m, k)));
        let (link, log) = (&mut self.link, &mut self.log);
        // The longer shortcut first: Ctrl+Z would also match Ctrl+Shift+Z otherwise.
        if pressed(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z) {
            self.params.redo(link, log, now_s);
        } else if pressed(Modifiers::COMMAND, Key::Z) {
            self.params.undo(link, log, now_s);
        }
        if pressed(Modifiers::COMMAND, Key::R) {
            self.params.switch_page(link, log, now_s);
        }
        if pressed(Modifiers::COMMAND, Key::B) {
            self.capture.bookmark(link, log, now_s);
        }
    }

    /// The whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now_s = self.run.now_s();
        self.shortcuts(ui.ctx(), now_s);
        egui::Panel::top("buttons").show(ui, |ui| {
            self.top
                .ui(ui, &mut self.link, &mut self.log, &self.run, &self.rerun);
        });
        let sized = |p: egui::Panel, default: f32, pending: &mut Option<f32>| match pending.take() {
            Some(w) => p.exact_size(w),
            None => p.default_size(default),
        };
        let mut open = None;
        let left = sized(
            egui::Panel::left("instruments"),
            LEFT_PANEL_PX,
            &mut self.pending_widths[0],
        )
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.params
                    .instruments_ui(ui, &mut self.link, &mut self.log, now_s);
                ui.separator();
                self.params
                    .sets_ui(ui, &mut self.link, &mut self.log, now_s);
                ui.separator();
                self.rerun.ui(ui, &mut self.link, &mut self.log, now_s);
                ui.separator();
                self.params.differences_ui(ui);
                ui.separator();
                open = self.compare.ui(ui);
                ui.separator();
                self.layout_ui(ui);
            });
        });
        self.panel_widths[0] = left.response.rect.width();
        let mut request = None;
        let right = sized(
            egui::Panel::right("workspace"),
            RIGHT_PANEL_PX,
            &mut self.pending_widths[1],
        )
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                let shape = self.metrics.run.report.as_ref().map(|r| &r.shape);
                request = self.workspace.ui(ui, &self.run, shape);
                egui::CollapsingHeader::new("Displays")
                    .default_open(true)
                    .show(ui, |ui| {
                        displays::displays_ui(ui, self.run.last.as_ref(), &self.link.stats);
                        self.log.ui(ui);
                    });
                egui::CollapsingHeader::new("Metrics")
                    .default_open(true)
                    .show(ui, |ui| {
                        self.metrics.ui(
                            ui,
                            &self.run.history,
                            self.plots.window_s,
                            &self.params.applied,
                            self.run.previous.as_ref(),
                        );
                    });
                egui::CollapsingHeader::new("Sweep")
                    .default_open(true)
                    .show(ui, |ui| {
                        self.sweep.ui(
                            ui,
                            &mut self.params,
                            &self.workspace,
                            &mut self.link,
                            &mut self.log,
                            now_s,
                        );
                    });
                egui::CollapsingHeader::new("Tune")
                    .default_open(false)
                    .show(ui, |ui| {
                        self.tune.ui(
                            ui,
                            &mut self.params,
                            &self.workspace,
                            &mut self.link,
                            &mut self.log,
                            now_s,
                        );
                    });
                egui::CollapsingHeader::new("Capture and bookmarks")
                    .default_open(false)
                    .show(ui, |ui| {
                        self.capture.ui(ui, &mut self.link, &mut self.log, now_s);
                    });
                egui::CollapsingHeader::new("Faults")
                    .default_open(false)
                    .show(ui, |ui| {
                        self.faults
                            .ui(ui, &mut self.link, &mut self.log, self.run.last.as_ref());
                    });
            });
        });
        self.panel_widths[1] = right.response.rect.width();
        egui::CentralPanel::default().show(ui, |ui| self.plots.ui(ui, &self.run));
        if let Some(r) = request {
            self.workpiece_request(r);
        }
        if let Some(path) = open {
            self.compare.message = Some(match self.open_recording(&path) {
                Ok(()) => StatusLine::ok(format!("{path} opened as the previous run")),
                Err(e) => StatusLine::error(&e),
            });
        }
    }
}
