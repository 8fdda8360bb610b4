//! The telemetry thread: drains the 1 kHz loop's sample and event rings, in tick order, and
//! fans every tick out to the window (samples through a ring of their own that may drop,
//! counted; events and metrics through another that does not in practice, counted), the live
//! Rerun viewer (batches through a bounded queue to a sender thread, may drop, counted) and the
//! recorder (`.rrd`, CSV and events, never drops, gap-checked). The run's metrics are worked
//! out here, once, by a [`sim::MetricsObserver`], and handed to every view. All Rerun calls
//! happen here or on the sender thread, never on the 1 kHz thread.

mod capture;
mod live;
mod recorder;
mod stream_check;

pub use live::ViewerTarget;
pub use recorder::RecordingPaths;
pub use stream_check::{
    RecordTo, StreamCheckError, StreamCheckReport, resident_bytes, stream_check,
};

use control::ControllerParams;
use live::{LiveMsg, LiveSender};
use recorder::Recorder;
use rtrb::{Consumer, Producer, RingBuffer};
use sim::metrics::Observed;
use sim::{
    Metrics, MetricsObserver, PlantParams, RecordError, RecordingSummary, RunEvent, Sample,
    Workpiece,
};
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
    /// The format a recording started from now on writes beside its `.rrd`, CSV and events
    /// (`None`: none).
    SetRecordFormat(Option<crate::formats::ExtraFormat>),
    /// Arm a triggered capture on the stream (replacing one armed before), each capture as
    /// CSV and, if given, in that format too.
    StartCapture(
        Box<sim::capture::CaptureSpec>,
        Option<crate::formats::ExtraFormat>,
    ),
    /// Disarm the capture (a file being written keeps what it has).
    StopCapture,
}

/// The window's triggered capture, as the telemetry thread has it.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum CaptureState {
    /// None armed.
    #[default]
    Off,
    /// Waiting for the condition, or writing a capture.
    Armed {
        /// The condition.
        condition: String,
        /// The captures taken so far.
        taken: Vec<sim::capture::CaptureFile>,
        /// How many it takes.
        captures: u32,
    },
    /// Done (all taken, disarmed, or a write failed: `error`).
    Done {
        /// The captures taken.
        taken: Vec<sim::capture::CaptureFile>,
        /// Why it stopped early, if it did.
        error: Option<String>,
    },
}

/// The run's metrics as the telemetry thread's [`MetricsObserver`] has them, for the window.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsReport {
    /// The tick it was taken at.
    pub tick: u64,
    /// Simulated time of that tick, s.
    pub time_s: f64,
    /// Which run (1 for the first started).
    pub run: u64,
    /// Whether the run ended (stop or Reset) and these are its summary; else the live figures.
    pub ended: bool,
    /// The metrics.
    pub metrics: Metrics,
    /// The shape the controller measured in the run so far (its summary's once it ended).
    pub shape: sim::RecoveredShape,
}

/// What the window receives besides the samples, in tick order with them.
#[derive(Clone, Debug, PartialEq)]
pub enum WindowMsg {
    /// A run event (boxed: the ring's slots stay small, events are rare).
    Event(Box<RunEvent>),
    /// The run's metrics.
    Metrics(Box<MetricsReport>),
}

impl WindowMsg {
    /// The tick it belongs to: it is handled before that tick's sample.
    pub fn tick(&self) -> u64 {
        match self {
            Self::Event(e) => e.tick,
            Self::Metrics(m) => m.tick,
        }
    }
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
    /// Events and metrics not passed to the window because it lagged (must stay 0).
    pub window_msg_drops: u64,
    /// The recording.
    pub recording: RecordingState,
    /// The triggered capture.
    pub capture: CaptureState,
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
    /// Events and metrics for the window, in tick order with the samples.
    pub window_msgs: Consumer<WindowMsg>,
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

/// Capacity of the window's ring of events and metrics.
const WINDOW_MSGS: usize = 4096;

/// Simulated seconds between two live metrics reports to the window (their percentile copies
/// the run's velocity excesses).
const METRICS_EVERY_S: f64 = 0.25;

/// Starts the telemetry thread on the loop's sample and event rings.
pub fn spawn(
    samples: Consumer<Sample>,
    events: Consumer<RunEvent>,
    workpiece: Workpiece,
    plant: PlantParams,
    params: ControllerParams,
    viewer: ViewerTarget,
    geometry_hz: f64,
) -> std::io::Result<TelemetryHandle> {
    spawn_with(
        samples,
        events,
        workpiece,
        plant,
        params,
        viewer,
        geometry_hz,
        Vec::new(),
    )
}

/// As [`spawn`], the thread carrying out `first` (at most 64 commands) before it takes any
/// sample: a recording started this way holds the loop's ticks from its first, where one
/// started with [`TelemetryHandle::send`] after the spawn begins wherever the thread is by then.
#[allow(clippy::too_many_arguments)]
pub fn spawn_with(
    samples: Consumer<Sample>,
    events: Consumer<RunEvent>,
    workpiece: Workpiece,
    plant: PlantParams,
    params: ControllerParams,
    viewer: ViewerTarget,
    geometry_hz: f64,
    first: Vec<TelemetryCommand>,
) -> std::io::Result<TelemetryHandle> {
    let (window_tx, window_rx) = RingBuffer::<Sample>::new(1 << 15);
    let (msg_tx, msg_rx) = RingBuffer::<WindowMsg>::new(WINDOW_MSGS);
    let (cmd_tx, cmd_rx) = sync_channel(64);
    for c in first {
        if cmd_tx.try_send(c).is_err() {
            return Err(std::io::Error::other("more than 64 first commands"));
        }
    }
    let shared = Arc::new(Mutex::new(Shared::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let (sh, sp) = (shared.clone(), stop.clone());
    let thread = std::thread::Builder::new()
        .name("contourlab-telemetry".into())
        .spawn(move || {
            let mut w = Worker {
                observer: MetricsObserver::new(&workpiece.contour, &plant),
                samples,
                events,
                window: window_tx,
                window_msgs: msg_tx,
                commands: cmd_rx,
                shared: sh,
                workpiece,
                plant,
                params,
                geometry_hz,
                live: None,
                recorder: None,
                capturer: None,
                record_extra: None,
                local: TelemetryStatus::default(),
                notices: Vec::new(),
                batch: Vec::with_capacity(64),
                batch_events: Vec::new(),
                tick_events: Vec::new(),
                last_report_s: None,
                busy: Duration::ZERO,
                busy_since: Instant::now(),
            };
            w.set_viewer(&viewer);
            w.run(&sp);
        })?;
    Ok(TelemetryHandle {
        window: window_rx,
        window_msgs: msg_rx,
        commands: cmd_tx,
        shared,
        stop,
        thread: Some(thread),
    })
}

struct Worker {
    samples: Consumer<Sample>,
    events: Consumer<RunEvent>,
    window: Producer<Sample>,
    window_msgs: Producer<WindowMsg>,
    commands: Receiver<TelemetryCommand>,
    shared: Arc<Mutex<Shared>>,
    workpiece: Workpiece,
    plant: PlantParams,
    /// The set in force (the loop's at start, then as its `params` events tell).
    params: ControllerParams,
    /// The run's metrics, for every view.
    observer: MetricsObserver,
    geometry_hz: f64,
    live: Option<LiveSender>,
    recorder: Option<Recorder>,
    /// The window's triggered capture, on the lossless stream.
    capturer: Option<sim::capture::Capturer>,
    /// The format recordings write beside `.rrd`, CSV and events.
    record_extra: Option<crate::formats::ExtraFormat>,
    local: TelemetryStatus,
    notices: Vec<Notice>,
    batch: Vec<Sample>,
    /// The events of the ticks in `batch`.
    batch_events: Vec<RunEvent>,
    /// The events of the tick being handled.
    tick_events: Vec<RunEvent>,
    /// When the window last got live metrics, s of simulated time.
    last_report_s: Option<f64>,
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
        match LiveSender::open(target, &self.workpiece, &self.plant, self.geometry_hz) {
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
            if stopping {
                // Events whose sample never came (the loop ended): the recording keeps them.
                self.take_events(u64::MAX);
                if !self.tick_events.is_empty() {
                    let events = std::mem::take(&mut self.tick_events);
                    self.fan_out_events(&events);
                }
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
        self.stop_capture(None);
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
            TelemetryCommand::SetRecordFormat(f) => self.record_extra = f,
            TelemetryCommand::StartCapture(spec, also) => self.start_capture(*spec, also),
            TelemetryCommand::StopCapture => self.stop_capture(None),
            TelemetryCommand::SetGeometryHz(hz) => {
                self.geometry_hz = hz;
                if let Some(r) = &mut self.recorder {
                    r.rrd().logger_mut().set_geometry_hz(hz);
                }
                if let Some(l) = &self.live {
                    l.try_send(LiveMsg::GeometryHz(hz));
                }
            }
        }
    }

    fn start_recording(&mut self, dir: &std::path::Path) {
        if self.recorder.is_some() {
            self.notice(NoticeLevel::Warning, "already recording".into());
            return;
        }
        match Recorder::start(
            dir,
            &self.workpiece,
            &self.plant,
            self.geometry_hz,
            &self.params,
            self.record_extra,
        ) {
            Ok(r) => {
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
                    "recorded {} ticks to {}, {} and {}",
                    summary.ticks,
                    paths.rrd_label(),
                    paths.csv.display(),
                    paths.events.display()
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

    /// Moves the events up to `tick` from the loop's ring into `tick_events`.
    fn take_events(&mut self, tick: u64) {
        while let Ok(e) = self.events.peek() {
            if e.tick > tick {
                break;
            }
            if let Ok(e) = self.events.pop() {
                self.tick_events.push(e);
            }
        }
    }

    /// The tick's events to the window's ring (counted where it is full).
    fn fan_out_events(&mut self, events: &[RunEvent]) {
        for e in events {
            if let sim::EventKind::Params(p) = &e.kind {
                self.params = p.new;
            }
            if self
                .window_msgs
                .push(WindowMsg::Event(Box::new(*e)))
                .is_err()
            {
                self.local.window_msg_drops += 1;
            }
        }
    }

    /// One tick: its events (those of ticks whose samples the loop's ring dropped come with
    /// it), the metrics, then the fan-out.
    fn take(&mut self, s: Sample) {
        self.take_events(s.tick);
        let events = std::mem::take(&mut self.tick_events);
        self.fan_out_events(&events);
        let observed = self.observer.observe(&events, &s);
        self.capture_tick(&s, &events);
        if self.window.push(s).is_err() {
            self.local.window_drops += 1;
        }
        if let Some(r) = &mut self.recorder
            && r.push(&s, &events).is_err()
        {
            // A failed write (full disk): stop writing, keep what was written, say why.
            self.stop_recording();
        }
        if self.live.is_some() {
            self.batch.push(s);
            self.batch_events.extend_from_slice(&events);
        }
        match observed {
            Observed::Finished => {
                if let Some(m) = self.observer.summary().cloned() {
                    if let Some(r) = &mut self.recorder {
                        r.metrics(s.tel.time_s, &m);
                    }
                    if self.live.is_some() {
                        // After the batch with the run's last tick.
                        self.flush_live();
                        if let Some(l) = &self.live {
                            l.try_send(LiveMsg::Metrics(s.tel.time_s, Box::new(m.clone())));
                        }
                    }
                    self.report(&s, true, m);
                }
                self.last_report_s = None;
            }
            Observed::Running if self.observer.running() => {
                let due = self
                    .last_report_s
                    .is_none_or(|t| (s.tel.time_s - t).abs() >= METRICS_EVERY_S);
                if due && let Some(m) = self.observer.live() {
                    self.last_report_s = Some(s.tel.time_s);
                    self.report(&s, false, m);
                }
            }
            Observed::Running => {}
        }
        // The vector's room is kept for the next tick.
        let mut events = events;
        events.clear();
        self.tick_events = events;
    }

    /// The run's metrics to the window.
    fn report(&mut self, s: &Sample, ended: bool, metrics: Metrics) {
        let msg = WindowMsg::Metrics(Box::new(MetricsReport {
            tick: s.tick,
            time_s: s.tel.time_s,
            run: self.observer.runs(),
            ended,
            metrics,
            shape: self.observer.shape().unwrap_or_default(),
        }));
        if self.window_msgs.push(msg).is_err() {
            self.local.window_msg_drops += 1;
        }
    }

    fn flush_live(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(64));
        let events = std::mem::take(&mut self.batch_events);
        if let Some(l) = &mut self.live {
            l.send_batch(batch, events);
        }
    }
}
