//! The telemetry thread: drains the 1 kHz loop's ring and fans every sample out to the window
//! (a ring of its own, may drop), the live Rerun viewer (batches through a bounded channel to a
//! sender thread, may drop, counted) and the recorder (`.rrd` plus CSV, never drops). All Rerun
//! calls happen here or on the sender thread, never on the 1 kHz thread.

use crate::csv;
use crate::record::{RerunLogger, file_stream};
use crate::rt::Sample;
use rtrb::{Consumer, Producer, RingBuffer};
use sim::{PlantParams, Workpiece};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where the live stream goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ViewerTarget {
    /// Nowhere.
    None,
    /// Spawn a `rerun` viewer found on PATH.
    Spawn,
    /// Connect to a running viewer, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
}

/// Asks of the telemetry thread.
#[derive(Clone, Debug, PartialEq)]
pub enum TelemetryCommand {
    /// Start recording into this folder (files `contourlab-<n>.rrd` and `.csv`).
    StartRecording(PathBuf),
    /// Stop and close the files.
    StopRecording,
    /// Change the live target.
    SetViewer(ViewerTarget),
    /// Geometry rate of live and recorded streams, Hz.
    SetGeometryHz(f64),
    /// A text event (parameter edits) for the live stream and the recording.
    Event(String),
}

/// What the window shows about streaming and recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TelemetryStatus {
    /// Live target, as text.
    pub viewer: String,
    /// Whether the live viewer is connected (as far as the sender knows).
    pub connected: bool,
    /// Ticks not sent to the live viewer because it lagged.
    pub live_drops: u64,
    /// Ticks sent to the live viewer.
    pub live_sent: u64,
    /// Ticks not passed to the window because it lagged.
    pub window_drops: u64,
    /// The files being recorded.
    pub recording: Option<(PathBuf, PathBuf)>,
    /// Ticks written to the current (or last) recording.
    pub recorded_ticks: u64,
    /// Gaps in the tick sequence seen by the recorder (should be 0).
    pub recording_gaps: u64,
    /// Last message (errors and completions), shown once.
    pub message: Option<Result<String, String>>,
    /// Fraction of one core the telemetry thread was busy over the last second.
    pub busy_fraction: f64,
}

/// The owner's ends of the telemetry thread.
pub struct TelemetryHandle {
    /// Samples for the window.
    pub window: Consumer<Sample>,
    commands: SyncSender<TelemetryCommand>,
    /// Shared status, updated by the thread a few times a second.
    pub status: Arc<Mutex<TelemetryStatus>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl TelemetryHandle {
    /// Sends a command (never blocks; returns false if the queue is full).
    pub fn send(&self, c: TelemetryCommand) -> bool {
        self.commands.try_send(c).is_ok()
    }

    /// A copy of the status (its message stays until [`TelemetryHandle::take_message`]).
    pub fn status(&self) -> TelemetryStatus {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Takes the pending message, so that it is shown once.
    pub fn take_message(&self) -> Option<Result<String, String>> {
        self.status.lock().ok().and_then(|mut s| s.message.take())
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
    viewer: ViewerTarget,
    geometry_hz: f64,
) -> std::io::Result<TelemetryHandle> {
    let (window_tx, window_rx) = RingBuffer::<Sample>::new(1 << 15);
    let (cmd_tx, cmd_rx) = sync_channel(64);
    let status = Arc::new(Mutex::new(TelemetryStatus::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let (st, sp) = (status.clone(), stop.clone());
    let thread = std::thread::Builder::new()
        .name("contourlab-telemetry".into())
        .spawn(move || {
            let mut t = Worker::new(
                samples,
                window_tx,
                cmd_rx,
                st,
                workpiece,
                plant,
                geometry_hz,
            );
            t.set_viewer(viewer);
            t.run(&sp);
        })?;
    Ok(TelemetryHandle {
        window: window_rx,
        commands: cmd_tx,
        status,
        stop,
        thread: Some(thread),
    })
}

struct Recorder {
    rrd: RerunLogger,
    csv: BufWriter<std::fs::File>,
    paths: (PathBuf, PathBuf),
    ticks: u64,
    last_tick: Option<u64>,
    gaps: u64,
}

impl Recorder {
    fn start(
        dir: &Path,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> Result<Self, String> {
        if !dir.is_dir() {
            return Err(format!("{}: not a folder", dir.display()));
        }
        let mut n = 1;
        let (rrd_path, csv_path) = loop {
            let stem = format!("contourlab-{n:03}");
            let (a, b) = (
                dir.join(format!("{stem}.rrd")),
                dir.join(format!("{stem}.csv")),
            );
            if !a.exists() && !b.exists() {
                break (a, b);
            }
            n += 1;
        };
        let csv_file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&csv_path)
            .map_err(|e| format!("{}: cannot create: {e}", csv_path.display()))?;
        let rec =
            file_stream(&rrd_path, &format!("recording-{n:03}")).map_err(|e| format!("{e:#}"))?;
        let rrd = RerunLogger::new(rec, workpiece, plant, geometry_hz)
            .map_err(|e| format!("{}: {e:#}", rrd_path.display()))?;
        let mut csv = BufWriter::new(csv_file);
        writeln!(csv, "{}", csv::header()).map_err(|e| format!("{}: {e}", csv_path.display()))?;
        Ok(Self {
            rrd,
            csv,
            paths: (rrd_path, csv_path),
            ticks: 0,
            last_tick: None,
            gaps: 0,
        })
    }

    fn push(&mut self, s: &Sample) -> Result<(), String> {
        if let Some(last) = self.last_tick
            && s.tick != last + 1
        {
            self.gaps += 1;
        }
        self.last_tick = Some(s.tick);
        csv::write_row(&mut self.csv, &s.tel, &s.truth)
            .map_err(|e| format!("{}: write failed: {e}", self.paths.1.display()))?;
        self.rrd
            .push(s.tick, &s.tel, &s.truth)
            .map_err(|e| format!("{}: {e:#}", self.paths.0.display()))?;
        self.ticks += 1;
        Ok(())
    }

    fn finish(mut self) -> Result<String, String> {
        let a = self
            .csv
            .flush()
            .map_err(|e| format!("{}: {e}", self.paths.1.display()));
        let b = self
            .rrd
            .finish()
            .map_err(|e| format!("{}: {e:#}", self.paths.0.display()));
        a?;
        b?;
        Ok(format!(
            "recorded {} ticks to {} and {}",
            self.ticks,
            self.paths.0.display(),
            self.paths.1.display()
        ))
    }
}

struct Worker {
    samples: Consumer<Sample>,
    window: Producer<Sample>,
    commands: Receiver<TelemetryCommand>,
    status: Arc<Mutex<TelemetryStatus>>,
    workpiece: Workpiece,
    plant: PlantParams,
    geometry_hz: f64,
    live: Option<LiveSender>,
    recorder: Option<Recorder>,
    local: TelemetryStatus,
    batch: Vec<Sample>,
    channel_drops: u64,
    busy: Duration,
    busy_since: Instant,
}

/// The live side: a bounded queue of sample batches to a thread that talks to the viewer.
struct LiveSender {
    tx: Option<SyncSender<LiveMsg>>,
    thread: Option<std::thread::JoinHandle<()>>,
    shared: Arc<LiveShared>,
}

/// What the live thread tells the telemetry thread.
#[derive(Default)]
struct LiveShared {
    connected: AtomicBool,
    sent: std::sync::atomic::AtomicU64,
    dropped_unconnected: std::sync::atomic::AtomicU64,
    notice: Mutex<Option<String>>,
}

enum LiveMsg {
    Batch(Vec<Sample>),
    Event(f64, String),
}

impl Drop for LiveSender {
    fn drop(&mut self) {
        // Closing the channel ends the live thread; it is not joined, because the viewer's
        // client may wait seconds to flush to a viewer that is gone. Nothing is lost by this:
        // the recording is a separate stream.
        self.tx.take();
        self.thread.take();
    }
}

impl Worker {
    fn new(
        samples: Consumer<Sample>,
        window: Producer<Sample>,
        commands: Receiver<TelemetryCommand>,
        status: Arc<Mutex<TelemetryStatus>>,
        workpiece: Workpiece,
        plant: PlantParams,
        geometry_hz: f64,
    ) -> Self {
        Self {
            samples,
            window,
            commands,
            status,
            workpiece,
            plant,
            geometry_hz,
            live: None,
            recorder: None,
            local: TelemetryStatus::default(),
            batch: Vec::with_capacity(64),
            channel_drops: 0,
            busy: Duration::ZERO,
            busy_since: Instant::now(),
        }
    }

    fn set_viewer(&mut self, target: ViewerTarget) {
        self.live = None;
        self.channel_drops = 0;
        self.local.connected = false;
        self.local.live_sent = 0;
        self.local.live_drops = 0;
        self.local.viewer = match &target {
            ViewerTarget::None => "none".into(),
            ViewerTarget::Spawn => "spawned viewer".into(),
            ViewerTarget::Connect(u) => format!("viewer at {u}"),
        };
        let stream = match &target {
            ViewerTarget::None => return,
            ViewerTarget::Spawn => {
                rerun::RecordingStreamBuilder::new(crate::record::APP_ID).spawn()
            }
            ViewerTarget::Connect(url) => rerun::RecordingStreamBuilder::new(crate::record::APP_ID)
                .connect_grpc_opts(url.clone()),
        };
        let rec = match stream {
            Ok(r) => r,
            Err(e) => {
                self.local.message = Some(Err(format!("live viewer ({}): {e}", self.local.viewer)));
                self.local.viewer = format!("{} (failed)", self.local.viewer);
                return;
            }
        };
        let logger = match RerunLogger::new(rec, &self.workpiece, &self.plant, self.geometry_hz) {
            Ok(l) => l,
            Err(e) => {
                self.local.message = Some(Err(format!("live viewer: {e:#}")));
                return;
            }
        };
        let (tx, rx) = sync_channel::<LiveMsg>(32);
        let shared = Arc::new(LiveShared::default());
        let s2 = shared.clone();
        let name = self.local.viewer.clone();
        let thread = std::thread::Builder::new()
            .name("contourlab-live".into())
            .spawn(move || live_thread(logger, rx, &s2, &name))
            .ok();
        self.live = Some(LiveSender {
            tx: Some(tx),
            thread,
            shared,
        });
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
        if let Some(r) = self.recorder.take() {
            self.local.message = Some(r.finish());
            self.local.recording = None;
        }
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
                self.channel_drops + l.shared.dropped_unconnected.load(Ordering::Relaxed);
            if let Some(n) = l.shared.notice.lock().ok().and_then(|mut n| n.take()) {
                self.local.message = Some(Err(n));
            }
        }
        if let Some(r) = &self.recorder {
            self.local.recorded_ticks = r.ticks;
            self.local.recording_gaps = r.gaps;
        }
        if let Ok(mut s) = self.status.lock() {
            let message = self.local.message.take().or_else(|| s.message.take());
            *s = self.local.clone();
            s.message = message;
        }
    }

    fn command(&mut self, c: TelemetryCommand) {
        match c {
            TelemetryCommand::StartRecording(dir) => {
                if self.recorder.is_some() {
                    self.local.message = Some(Err("already recording".into()));
                    return;
                }
                match Recorder::start(&dir, &self.workpiece, &self.plant, self.geometry_hz) {
                    Ok(r) => {
                        self.local.message =
                            Some(Ok(format!("recording to {}", r.paths.0.display())));
                        self.local.recording = Some(r.paths.clone());
                        self.local.recorded_ticks = 0;
                        self.recorder = Some(r);
                    }
                    Err(e) => self.local.message = Some(Err(e)),
                }
            }
            TelemetryCommand::StopRecording => {
                if let Some(r) = self.recorder.take() {
                    self.local.recorded_ticks = r.ticks;
                    self.local.message = Some(r.finish());
                    self.local.recording = None;
                }
            }
            TelemetryCommand::SetViewer(v) => self.set_viewer(v),
            TelemetryCommand::SetGeometryHz(hz) => self.geometry_hz = hz,
            TelemetryCommand::Event(text) => {
                let t = self.batch.last().map_or(0.0, |s| s.tel.time_s);
                if let Some(r) = &mut self.recorder {
                    let _ = r.rrd.event(t, &text, rerun::TextLogLevel::INFO);
                }
                if let Some(l) = &self.live
                    && let Some(tx) = &l.tx
                {
                    let _ = tx.try_send(LiveMsg::Event(t, text));
                }
            }
        }
    }

    fn take(&mut self, s: Sample) {
        if self.window.push(s).is_err() {
            self.local.window_drops += 1;
        }
        if let Some(r) = &mut self.recorder
            && let Err(e) = r.push(&s)
        {
            // A failed write (full disk): stop, keep what was written, say why.
            let r = self.recorder.take();
            let kept = r
                .map(|r| r.finish().unwrap_or_else(|e2| e2))
                .unwrap_or_default();
            self.local.message = Some(Err(format!("recording stopped: {e} ({kept})")));
            self.local.recording = None;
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
        let n = batch.len() as u64;
        match self
            .live
            .as_ref()
            .and_then(|l| l.tx.as_ref())
            .map(|tx| tx.try_send(LiveMsg::Batch(batch)))
        {
            Some(Ok(())) => {}
            Some(Err(TrySendError::Full(_) | TrySendError::Disconnected(_))) | None => {
                self.channel_drops += n
            }
        }
    }
}

/// Asks the stream's gRPC sink whether it is connected (`None`: not a gRPC sink or no answer).
fn grpc_connected(rec: &rerun::RecordingStream) -> Option<bool> {
    let (tx, rx) = std::sync::mpsc::channel();
    rec.inspect_sink(move |sink| {
        let any: &dyn std::any::Any = sink;
        let state = any
            .downcast_ref::<rerun::sink::GrpcSink>()
            .map(|g| g.status());
        let _ =
            tx.send(state.map(|s| matches!(s, rerun::sink::GrpcSinkConnectionState::Connected)));
    });
    rx.recv_timeout(Duration::from_millis(500)).ok().flatten()
}

/// Sends batches to the viewer while it is connected; while it is not, drops them (counted)
/// instead of letting the client buffer without bound, and says so once.
fn live_thread(mut logger: RerunLogger, rx: Receiver<LiveMsg>, shared: &LiveShared, name: &str) {
    let started = Instant::now();
    let mut last_check: Option<Instant> = None;
    let mut connected = false;
    let mut said = false;
    while let Ok(msg) = rx.recv() {
        if last_check.is_none_or(|t| t.elapsed() >= Duration::from_millis(250)) {
            last_check = Some(Instant::now());
            connected = grpc_connected(logger.stream()).unwrap_or(false);
            shared.connected.store(connected, Ordering::Relaxed);
            if !connected && !said && started.elapsed() >= Duration::from_secs(2) {
                said = true;
                if let Ok(mut n) = shared.notice.lock() {
                    *n = Some(format!(
                        "{name} does not answer; retrying in the background (live data is dropped meanwhile, the recording is not affected)"
                    ));
                }
            }
            if connected {
                said = false;
            }
        }
        match msg {
            LiveMsg::Batch(b) if connected => {
                if b.iter()
                    .try_for_each(|s| logger.push(s.tick, &s.tel, &s.truth))
                    .is_ok()
                {
                    shared.sent.fetch_add(b.len() as u64, Ordering::Relaxed);
                }
            }
            LiveMsg::Batch(b) => {
                shared
                    .dropped_unconnected
                    .fetch_add(b.len() as u64, Ordering::Relaxed);
            }
            LiveMsg::Event(t, text) => {
                if connected {
                    let _ = logger.event(t, &text, rerun::TextLogLevel::INFO);
                }
            }
        }
    }
    let _ = logger.flush();
}

/// Resident memory of this process, bytes (Linux; 0 elsewhere).
pub fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .nth(1)
                .and_then(|p| p.parse::<u64>().ok())
        })
        .map_or(0, |pages| pages * 4096)
}

/// One line of `contourlab stream-check`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StreamCheckReport {
    /// Wall seconds since start.
    pub wall_s: f64,
    /// Loop ticks.
    pub ticks: u64,
    /// Loop tick compute p99, µs.
    pub tick_compute_p99_us: f64,
    /// Loop telemetry-ring drops.
    pub telemetry_drops: u64,
    /// Fraction of one core the telemetry thread was busy.
    pub telemetry_busy_fraction: f64,
    /// Ticks sent live / dropped live.
    pub live_sent: u64,
    /// Ticks the live viewer lagged behind and lost.
    pub live_drops: u64,
    /// Whether the live viewer is connected.
    pub connected: bool,
    /// Ticks recorded.
    pub recorded_ticks: u64,
    /// Gaps in the recording.
    pub recording_gaps: u64,
    /// Resident memory, MiB.
    pub rss_mib: f64,
}

/// Runs loop and telemetry without a window for `seconds`, optionally streaming and recording,
/// calling `report` every `every_s` seconds; returns the last report. The recording (if any)
/// is completed before returning.
pub fn stream_check(
    cfg: crate::rt::RtConfig,
    viewer: ViewerTarget,
    record_dir: Option<PathBuf>,
    geometry_hz: f64,
    seconds: f64,
    every_s: f64,
    mut report: impl FnMut(&StreamCheckReport),
) -> std::io::Result<(StreamCheckReport, TelemetryStatus)> {
    let (wp, plant) = (cfg.workpiece.clone(), cfg.plant);
    let mut rt = crate::rt::spawn(crate::rt::RtConfig {
        autostart: true,
        ..cfg
    })?;
    let (_, placeholder) = RingBuffer::new(1);
    let samples = std::mem::replace(&mut rt.samples, placeholder);
    let mut tel = spawn(samples, wp, plant, viewer, geometry_hz)?;
    if let Some(d) = record_dir {
        tel.send(TelemetryCommand::StartRecording(d));
    }
    let start = Instant::now();
    let mut next = every_s;
    let mut loop_stats = crate::rt::LoopStats::default();
    let mut last = None;
    let make = |st: &TelemetryStatus, ls: &crate::rt::LoopStats| StreamCheckReport {
        wall_s: start.elapsed().as_secs_f64(),
        ticks: ls.ticks,
        tick_compute_p99_us: ls.tick_compute_p99_us,
        telemetry_drops: ls.telemetry_drops,
        telemetry_busy_fraction: st.busy_fraction,
        live_sent: st.live_sent,
        live_drops: st.live_drops,
        connected: st.connected,
        recorded_ticks: st.recorded_ticks,
        recording_gaps: st.recording_gaps,
        rss_mib: resident_bytes() as f64 / (1024.0 * 1024.0),
    };
    while start.elapsed().as_secs_f64() < seconds {
        while tel.window.pop().is_ok() {}
        while let Ok(s) = rt.stats.pop() {
            loop_stats = s;
        }
        if start.elapsed().as_secs_f64() >= next {
            next += every_s;
            let r = make(&tel.status(), &loop_stats);
            report(&r);
            last = Some(r);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    rt.shutdown();
    while let Ok(s) = rt.stats.pop() {
        loop_stats = s;
    }
    tel.shutdown();
    let st = tel.status();
    let r = make(&st, &loop_stats);
    let _ = last;
    Ok((r, st))
}
