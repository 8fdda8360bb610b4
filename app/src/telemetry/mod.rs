//! The telemetry thread: drains the 1 kHz loop's ring and fans every sample out to the window
//! (a ring of its own, may drop, counted), the live Rerun viewer (batches through a bounded
//! queue to a sender thread, may drop, counted) and the recorder (`.rrd` plus CSV, never
//! drops, gap-checked). All Rerun calls happen here or on the sender thread, never on the 1 kHz
//! thread.

mod live;
mod recorder;
mod stream_check;

pub use live::ViewerTarget;
pub use recorder::RecordingPaths;
pub use stream_check::{StreamCheckError, StreamCheckReport, resident_bytes, stream_check};

use live::{LiveMsg, LiveSender};
use recorder::Recorder;
use rtrb::{Consumer, Producer, RingBuffer};
use sim::{PlantParams, RecordError, RecordingSummary, Sample, Workpiece};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Asks of the telemetry thread.
#[derive(Clone, Debug, PartialEq)]
pub enum TelemetryCommand {
    /// Start recording into this folder (files `contourlab-<n>.rrd` and `.csv`).
    StartRecording(PathBuf),
    /// Stop and close the files.
    StopRecording,
    /// Change the live target.
    SetViewer(ViewerTarget),
    /// Geometry rate of the live and recorded streams, Hz; applies to running streams.
    SetGeometryHz(f64),
    /// The edits (`"K_v: 10 -> 13.5 1/s"`) of a parameter set just sent to the loop: logged as
    /// text events, live and recorded, at the first tick that runs with `version`.
    ParamEdits {
        /// The version the set was sent with.
        version: u64,
        /// The set itself (the streams' run metrics use the set in force at tracking start).
        params: Box<control::ControllerParams>,
        /// One line per changed value, old → new.
        edits: Vec<String>,
    },
}

/// The state of the window's recording.
#[derive(Clone, Debug, Default)]
pub enum RecordingState {
    /// Not recording.
    #[default]
    Off,
    /// Recording into these files.
    Recording {
        /// The files.
        paths: RecordingPaths,
        /// Ticks and gaps so far.
        summary: RecordingSummary,
    },
    /// The last recording completed.
    Done {
        /// Its files.
        paths: RecordingPaths,
        /// What they hold.
        summary: RecordingSummary,
    },
    /// The last recording could not start, or stopped on a failed write; what was written
    /// before the failure stays in the files.
    Failed {
        /// Its files, if they were created.
        paths: Option<RecordingPaths>,
        /// What went wrong.
        error: Arc<RecordError>,
        /// What was written before.
        summary: RecordingSummary,
    },
}

impl RecordingState {
    /// The files being written, if recording.
    pub fn active(&self) -> Option<&RecordingPaths> {
        match self {
            Self::Recording { paths, .. } => Some(paths),
            _ => None,
        }
    }

    /// Ticks and gaps of the current or last recording (zero when there was none).
    pub fn summary(&self) -> RecordingSummary {
        match self {
            Self::Off => RecordingSummary::default(),
            Self::Recording { summary, .. }
            | Self::Done { summary, .. }
            | Self::Failed { summary, .. } => *summary,
        }
    }

    /// Ticks written to the current or last recording.
    pub fn ticks(&self) -> u64 {
        self.summary().ticks
    }

    /// Gaps in the tick sequence of the current or last recording (should be 0).
    pub fn gaps(&self) -> u64 {
        self.summary().gaps
    }
}

/// How much a notice matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoticeLevel {
    /// Something done (a recording completed).
    Info,
    /// Something the user should know (the viewer does not answer).
    Warning,
    /// Something failed.
    Error,
}

/// A message for the window's event log, shown once.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Notice {
    /// How much it matters.
    pub level: NoticeLevel,
    /// What happened.
    pub text: String,
}

/// What the window shows about streaming and recording.
#[derive(Clone, Debug, Default)]
pub struct TelemetryStatus {
    /// Live target, as text.
    pub viewer: String,
    /// Whether the live viewer is connected (as far as the sender knows).
    pub connected: bool,
    /// Ticks not sent to the live viewer (it lagged or was not connected).
    pub live_drops: u64,
    /// Ticks sent to the live viewer.
    pub live_sent: u64,
    /// Ticks not passed to the window because it lagged.
    pub window_drops: u64,
    /// The recording.
    pub recording: RecordingState,
    /// Fraction of one core the telemetry thread was busy over the last second.
    pub busy_fraction: f64,
}

/// Notices kept for the window at most (older ones are dropped).
const MAX_NOTICES: usize = 64;

#[derive(Default)]
struct Shared {
    status: TelemetryStatus,
    notices: VecDeque<Notice>,
}

/// The owner's ends of the telemetry thread.
pub struct TelemetryHandle {
    /// Samples for the window.
    pub window: Consumer<Sample>,
    commands: SyncSender<TelemetryCommand>,
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl TelemetryHandle {
    /// Sends a command (never blocks; returns false if the queue is full).
    pub fn send(&self, c: TelemetryCommand) -> bool {
        self.commands.try_send(c).is_ok()
    }

    /// A copy of the status.
    pub fn status(&self) -> TelemetryStatus {
        self.shared
            .lock()
            .map(|s| s.status.clone())
            .unwrap_or_default()
    }

    /// Takes the notices that arrived since the last call, oldest first.
    pub fn take_notices(&self) -> Vec<Notice> {
        self.shared
            .lock()
            .map(|mut s| s.notices.drain(..).collect())
            .unwrap_or_default()
    }

    /// Stops the thread; an open recording is completed first.
    pub fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for TelemetryHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Starts the telemetry thread on the loop's sample ring.
pub fn spawn(
    samples: Consumer<Sample>,
    workpiece: Workpiece,
    plant: PlantParams,
    params: control::ControllerParams,
    viewer: ViewerTarget,
    geometry_hz: f64,
) -> std::io::Result<TelemetryHandle> {
    let (window_tx, window_rx) = RingBuffer::<Sample>::new(1 << 15);
    let (cmd_tx, cmd_rx) = sync_channel(64);
    let shared = Arc::new(Mutex::new(Shared::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let (sh, sp) = (shared.clone(), stop.clone());
    let thread = std::thread::Builder::new()
        .name("contourlab-telemetry".into())
        .spawn(move || {
            let mut w = Worker {
                samples,
                window: window_tx,
                commands: cmd_rx,
                shared: sh,
                workpiece,
                plant,
                params,
                geometry_hz,
                live: None,
                recorder: None,
                local: TelemetryStatus::default(),
                notices: Vec::new(),
                batch: Vec::with_capacity(64),
                pending_edits: VecDeque::new(),
                last_version: (0, 0.0),
                busy: Duration::ZERO,
                busy_since: Instant::now(),
            };
            w.set_viewer(&viewer);
            w.run(&sp);
        })?;
    Ok(TelemetryHandle {
        window: window_rx,
        commands: cmd_tx,
        shared,
        stop,
        thread: Some(thread),
    })
}

struct Worker {
    samples: Consumer<Sample>,
    window: Producer<Sample>,
    commands: Receiver<TelemetryCommand>,
    shared: Arc<Mutex<Shared>>,
    workpiece: Workpiece,
    plant: PlantParams,
    /// The newest parameter set sent (for the streams' run metrics).
    params: control::ControllerParams,
    geometry_hz: f64,
    live: Option<LiveSender>,
    recorder: Option<Recorder>,
    local: TelemetryStatus,
    notices: Vec<Notice>,
    batch: Vec<Sample>,
    pending_edits: VecDeque<(u64, Vec<String>)>,
    /// The newest parameter version seen in a sample, and the simulated time it first ran.
    last_version: (u64, f64),
    busy: Duration,
    busy_since: Instant,
}

impl Worker {
    fn notice(&mut self, level: NoticeLevel, text: String) {
        self.notices.push(Notice { level, text });
    }

    fn set_viewer(&mut self, target: &ViewerTarget) {
        // The same served stream again: keep it (its server holds the port and the history).
        if self.live.is_some()
            && matches!(target, ViewerTarget::Serve { .. })
            && self.local.viewer == target.describe()
        {
            return;
        }
        self.live = None;
        self.local.connected = false;
        self.local.live_sent = 0;
        self.local.live_drops = 0;
        self.local.viewer = target.describe();
        match LiveSender::open(
            target,
            &self.workpiece,
            &self.plant,
            &self.params,
            self.geometry_hz,
        ) {
            Ok(live) => self.live = live,
            Err(e) => {
                self.local.viewer = format!("{} (failed)", self.local.viewer);
                self.notice(NoticeLevel::Error, e);
            }
        }
    }

    fn run(&mut self, stop: &AtomicBool) {
        let mut last_status = Instant::now();
        loop {
            let stopping = stop.load(Ordering::Acquire);
            let t0 = Instant::now();
            while let Ok(c) = self.commands.try_recv() {
                self.command(c);
            }
            while let Ok(s) = self.samples.pop() {
                self.take(s);
            }
            self.flush_live();
            self.busy += t0.elapsed();
            if last_status.elapsed() >= Duration::from_millis(200) || stopping {
                last_status = Instant::now();
                self.publish();
            }
            if stopping {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        self.stop_recording();
        self.live = None;
        self.publish();
    }

    fn publish(&mut self) {
        let wall = self.busy_since.elapsed().as_secs_f64();
        if wall >= 1.0 {
            self.local.busy_fraction = self.busy.as_secs_f64() / wall;
            self.busy = Duration::ZERO;
            self.busy_since = Instant::now();
        }
        if let Some(l) = &self.live {
            self.local.connected = l.shared.connected.load(Ordering::Relaxed);
            self.local.live_sent = l.shared.sent.load(Ordering::Relaxed);
            self.local.live_drops =
                l.queue_drops + l.shared.dropped_unconnected.load(Ordering::Relaxed);
            if let Some(n) = l.shared.notice.lock().ok().and_then(|mut n| n.take()) {
                self.notices.push(Notice {
                    level: NoticeLevel::Warning,
                    text: n,
                });
            }
        }
        if let Some(r) = &self.recorder {
            self.local.recording = RecordingState::Recording {
                paths: r.paths(),
                summary: r.summary(),
            };
        }
        if let Ok(mut s) = self.shared.lock() {
            s.status = self.local.clone();
            s.notices.extend(self.notices.drain(..));
            while s.notices.len() > MAX_NOTICES {
                s.notices.pop_front();
            }
        }
    }

    fn command(&mut self, c: TelemetryCommand) {
        match c {
            TelemetryCommand::StartRecording(dir) => self.start_recording(&dir),
            TelemetryCommand::StopRecording => self.stop_recording(),
            TelemetryCommand::SetViewer(v) => self.set_viewer(&v),
            TelemetryCommand::SetGeometryHz(hz) => {
                self.geometry_hz = hz;
                if let Some(r) = &mut self.recorder {
                    r.rrd().logger_mut().set_geometry_hz(hz);
                }
                if let Some(l) = &self.live {
                    l.try_send(LiveMsg::GeometryHz(hz));
                }
            }
            TelemetryCommand::ParamEdits {
                version,
                params,
                edits,
            } => {
                self.params = *params;
                if let Some(r) = &mut self.recorder {
                    r.rrd().logger_mut().set_params(&params);
                }
                if let Some(l) = &self.live {
                    l.try_send(LiveMsg::Params(params));
                }
                let (seen, since_s) = self.last_version;
                if version <= seen {
                    // Already in force: the loop's samples overtook this command. Logged at
                    // the time the newest version took effect (exact when it is this one).
                    self.log_edits(since_s, &edits);
                } else {
                    self.pending_edits.push_back((version, edits));
                }
            }
        }
    }

    fn start_recording(&mut self, dir: &std::path::Path) {
        if self.recorder.is_some() {
            self.notice(NoticeLevel::Warning, "already recording".into());
            return;
        }
        match Recorder::start(dir, &self.workpiece, &self.plant, self.geometry_hz) {
            Ok(mut r) => {
                r.rrd().logger_mut().set_params(&self.params);
                let text = format!("recording to {}", r.paths.rrd.display());
                self.local.recording = RecordingState::Recording {
                    paths: r.paths.clone(),
                    summary: RecordingSummary::default(),
                };
                self.recorder = Some(r);
                self.notice(NoticeLevel::Info, text);
            }
            Err(e) => {
                let text = format!("recording not started: {}", sim::report(&e));
                self.local.recording = RecordingState::Failed {
                    paths: None,
                    error: Arc::new(e),
                    summary: RecordingSummary::default(),
                };
                self.notice(NoticeLevel::Error, text);
            }
        }
    }

    fn stop_recording(&mut self) {
        let Some(r) = self.recorder.take() else {
            return;
        };
        let paths = r.paths();
        match r.finish() {
            Ok(summary) => {
                let text = format!(
                    "recorded {} ticks to {} and {}",
                    summary.ticks,
                    paths.rrd_label(),
                    paths.csv.display()
                );
                self.local.recording = RecordingState::Done { paths, summary };
                self.notice(NoticeLevel::Info, text);
            }
            Err((e, summary)) => {
                let text = format!(
                    "recording stopped: {}; the {} ticks before it are in the files",
                    sim::report(&e),
                    summary.ticks
                );
                self.local.recording = RecordingState::Failed {
                    paths: Some(paths),
                    error: Arc::new(e),
                    summary,
                };
                self.notice(NoticeLevel::Error, text);
            }
        }
    }

    fn log_edits(&mut self, time_s: f64, edits: &[String]) {
        for e in edits {
            let text = format!("edit {e}");
            if let Some(r) = &mut self.recorder {
                let _ = r
                    .rrd()
                    .logger_mut()
                    .event(time_s, &text, rerun::TextLogLevel::INFO);
            }
            if let Some(l) = &self.live {
                l.try_send(LiveMsg::Event(time_s, text, rerun::TextLogLevel::INFO));
            }
        }
    }

    fn take(&mut self, s: Sample) {
        if s.params_version != self.last_version.0 {
            self.last_version = (s.params_version, s.tel.time_s);
            while self
                .pending_edits
                .front()
                .is_some_and(|(v, _)| *v <= s.params_version)
            {
                if let Some((_, edits)) = self.pending_edits.pop_front() {
                    self.log_edits(s.tel.time_s, &edits);
                }
            }
        }
        if self.window.push(s).is_err() {
            self.local.window_drops += 1;
        }
        if let Some(r) = &mut self.recorder
            && r.push(&s).is_err()
        {
            // A failed write (full disk): stop writing, keep what was written, say why.
            self.stop_recording();
        }
        if self.live.is_some() {
            self.batch.push(s);
        }
    }

    fn flush_live(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(64));
        if let Some(l) = &mut self.live {
            l.send_batch(batch);
        }
    }
}
