//! The live side: batches of samples through a bounded queue to a thread that talks to the
//! Rerun viewer. While the viewer is not connected, batches are dropped and counted instead of
//! piling up in the client's memory; nothing here ever waits on the viewer.

use crate::rerun_log::{APP_ID, RerunLogger};
use sim::{Metrics, PlantParams, RunEvent, Sample, Workpiece};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    /// Serve the stream over gRPC on this port of 127.0.0.1, for the web viewer that
    /// contourlab hosts ([`crate::web`]) or any viewer (`rerun --connect`). The server keeps
    /// the stream from its start, up to [`crate::web::SERVE_MEMORY_LIMIT_BYTES`], so a viewer
    /// that connects late still sees the run from its start.
    Serve {
        /// The gRPC port.
        grpc_port: u16,
    },
}

impl ViewerTarget {
    /// How the status line names it.
    pub fn describe(&self) -> String {
        match self {
            Self::None => "none".into(),
            Self::Spawn => "spawned viewer".into(),
            Self::Connect(u) => format!("viewer at {u}"),
            Self::Serve { grpc_port } => format!("served on {}", crate::web::proxy_url(*grpc_port)),
        }
    }
}

/// How a live stream batches what it logs into chunks: at most every [`LIVE_FLUSH`], instead
/// of the gRPC sinks' default of 8 ms (rerun's `LOW_LATENCY`), which turns nearly every
/// geometry update of every entity into a chunk of its own (450 a second at 50 Hz) that a
/// browser's viewer must take one by one. The logger flushes the batcher itself when it sends
/// the series ([`RerunLogger::flushed_every`]), which skips the batcher's next tick.
pub const LIVE_BATCHER: rerun::log::ChunkBatcherConfig = rerun::log::ChunkBatcherConfig {
    flush_tick: LIVE_FLUSH,
    ..rerun::log::ChunkBatcherConfig::DEFAULT
};

/// How often a live stream sends what it has logged, in wall time.
pub const LIVE_FLUSH: Duration = Duration::from_millis(1000);

fn live_builder() -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(APP_ID).batcher_config(LIVE_BATCHER)
}

/// What the live thread is asked to do.
pub(super) enum LiveMsg {
    /// Samples to send, and the events of their ticks (in tick order).
    Batch(Vec<Sample>, Vec<RunEvent>),
    /// A new geometry rate.
    GeometryHz(f64),
    /// The run's metrics at its end, at a simulated time.
    Metrics(f64, Box<Metrics>),
}

/// What the live thread tells the telemetry thread.
#[derive(Default)]
pub(super) struct LiveShared {
    pub(super) connected: AtomicBool,
    pub(super) sent: AtomicU64,
    pub(super) dropped_unconnected: AtomicU64,
    pub(super) notice: Mutex<Option<String>>,
}

/// The telemetry thread's end of the live stream.
pub(super) struct LiveSender {
    tx: Option<SyncSender<LiveMsg>>,
    thread: Option<std::thread::JoinHandle<()>>,
    pub(super) shared: Arc<LiveShared>,
    /// Ticks that did not fit in the queue.
    pub(super) queue_drops: u64,
}

impl LiveSender {
    /// Opens the stream to `target` and starts its thread.
    pub(super) fn open(
        target: &ViewerTarget,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> Result<Option<Self>, String> {
        let stream = match target {
            ViewerTarget::None => return Ok(None),
            ViewerTarget::Spawn => live_builder().spawn(),
            ViewerTarget::Connect(url) => live_builder().connect_grpc_opts(url.clone()),
            ViewerTarget::Serve { grpc_port } => {
                // The server of a stream this process just closed (the window changing
                // workpiece) lets go of the port a moment later: wait up to 3 s for it.
                let mut free = crate::web::check_port("gRPC", *grpc_port);
                for _ in 0..30 {
                    if free.is_ok() {
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(100));
                    free = crate::web::check_port("gRPC", *grpc_port);
                }
                free.map_err(|e| e.to_string())?;
                live_builder().serve_grpc_opts(
                    crate::web::BIND_IP,
                    *grpc_port,
                    crate::web::server_options(),
                )
            }
        };
        let served = matches!(target, ViewerTarget::Serve { .. });
        let name = target.describe();
        let rec = stream.map_err(|e| format!("live viewer ({name}): {e}"))?;
        let logger = RerunLogger::new(rec, workpiece, plant, geometry_hz)
            .map_err(|e| format!("live viewer ({name}): {e}"))?
            .decimated(crate::rerun_log::LIVE_INTERVAL_TICKS)
            .flushed_every(LIVE_FLUSH);
        let (tx, rx) = sync_channel::<LiveMsg>(32);
        let shared = Arc::new(LiveShared::default());
        let s2 = shared.clone();
        let thread = std::thread::Builder::new()
            .name("contourlab-live".into())
            .spawn(move || live_thread(logger, rx, &s2, &name, served))
            .ok();
        Ok(Some(Self {
            tx: Some(tx),
            thread,
            shared,
            queue_drops: 0,
        }))
    }

    /// Sends a batch and its events without waiting; a full queue drops them (counted).
    pub(super) fn send_batch(&mut self, batch: Vec<Sample>, events: Vec<RunEvent>) {
        let n = batch.len() as u64;
        if !self.try_send(LiveMsg::Batch(batch, events)) {
            self.queue_drops += n;
        }
    }

    /// Sends a message without waiting; `false` if the queue is full or the thread gone.
    pub(super) fn try_send(&self, msg: LiveMsg) -> bool {
        match self.tx.as_ref().map(|tx| tx.try_send(msg)) {
            Some(Ok(())) => true,
            Some(Err(TrySendError::Full(_) | TrySendError::Disconnected(_))) | None => false,
        }
    }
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

/// Asks the stream's gRPC sink whether it is connected (`None`: not a gRPC sink or no answer).
fn grpc_connected(rec: &rerun::RecordingStream) -> Option<bool> {
    let (tx, rx) = sync_channel(1);
    rec.inspect_sink(move |sink| {
        let any: &dyn std::any::Any = sink;
        let state = any
            .downcast_ref::<rerun::sink::GrpcSink>()
            .map(|g| g.status());
        let _ = tx
            .try_send(state.map(|s| matches!(s, rerun::sink::GrpcSinkConnectionState::Connected)));
    });
    rx.recv_timeout(Duration::from_millis(500)).ok().flatten()
}

/// Sends batches to the viewer while it is connected; while it is not, drops them (counted)
/// and says so once. A served stream counts as connected: its server keeps what it is sent
/// for the viewers that connect later.
fn live_thread(
    mut logger: RerunLogger,
    rx: Receiver<LiveMsg>,
    shared: &LiveShared,
    name: &str,
    served: bool,
) {
    let started = Instant::now();
    let mut last_check: Option<Instant> = None;
    let mut connected = false;
    let mut said = false;
    while let Ok(msg) = rx.recv() {
        if last_check.is_none_or(|t| t.elapsed() >= Duration::from_millis(250)) {
            last_check = Some(Instant::now());
            connected = served || grpc_connected(logger.stream()).unwrap_or(false);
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
            LiveMsg::Batch(b, events) if connected => {
                let mut from = 0;
                let sent = b.iter().try_for_each(|s| {
                    let to = from + events[from..].partition_point(|e| e.tick <= s.tick);
                    let r = logger.push(s, &events[from..to]);
                    from = to;
                    r
                });
                if sent.is_ok() {
                    shared.sent.fetch_add(b.len() as u64, Ordering::Relaxed);
                }
            }
            LiveMsg::Batch(b, _) => {
                shared
                    .dropped_unconnected
                    .fetch_add(b.len() as u64, Ordering::Relaxed);
            }
            LiveMsg::GeometryHz(hz) => logger.set_geometry_hz(hz),
            LiveMsg::Metrics(t, m) => {
                if connected {
                    let _ = logger.log_metrics(t, &m);
                }
            }
        }
    }
    let _ = logger.flush();
}
