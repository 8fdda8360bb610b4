//! The 1 kHz thread: supervisor, controller and plant, paced against absolute deadlines.
//!
//! The thread owns the [`Rig`]. Commands (whole, validated parameter sets among them) reach it
//! through a bounded lock-free SPSC ring (`rtrb`) and are applied between ticks; every tick's
//! [`Sample`] leaves through another ring, and a full ring drops the sample and counts it; the
//! run's events ([`RunEvent`], rare) leave through a ring of their own, so that a dropped
//! sample never takes an event with it (a full event ring drops and counts too). A
//! tick takes no lock, does no I/O and allocates nothing (counted by [`crate::alloc_count`]).
//! The loop measures its own wake-up lateness and tick compute time in fixed-size histograms
//! and publishes [`LoopStats`] ten times a second.

mod histogram;
mod pacer;

pub use histogram::Histogram;
pub use pacer::{Clock, Pacer, SystemClock, WakeEnd};

use crate::alloc_count;
use control::ControllerParams;
use rtrb::{Consumer, Producer, RingBuffer};
use serde::Serialize;
use sim::events::BookmarkLabel;
use sim::{CONTROL_DT_SECS, Rig, RunEvent, RunSetup, Sample};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What the GUI (or any controller of the loop) can ask for.
// Parameter sets travel by value (no Box) so that the 1 kHz thread never frees memory.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// Start the run sequence (from idle).
    Start,
    /// Freeze simulated time.
    Pause,
    /// Unfreeze.
    Resume,
    /// Operator stop: brake to rest.
    Stop,
    /// Drives off at once.
    EmergencyStop,
    /// Back to the home pose, idle, with the current parameters.
    Reset,
    /// A whole, validated parameter set, applied at the next tick boundary.
    Apply {
        /// Version number chosen by the sender, echoed in [`Sample::params_version`].
        version: u64,
        /// The set.
        params: ControllerParams,
    },
    /// Wall-clock pacing: simulated seconds per real second (0.1 to 20).
    SetTimeScale(f64),
    /// Inject a fault now, into this run only (its `at_s` is replaced by the run's time at the
    /// next tick; before the start, at the start; a Reset drops it). A loop stall stalls this
    /// thread for real.
    InjectFault(sim::Fault),
    /// Add a fault to the run's plan at its own time (`gui --fault`).
    AddFault(sim::Fault),
    /// Put a bookmark into the run at the next tick.
    Bookmark(BookmarkLabel),
}

/// The loop's measurements of itself. JSON keys are `contourlab rt-check --json`'s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LoopStats {
    /// Ticks computed.
    pub ticks: u64,
    /// Scheduling policy obtained ("SCHED_FIFO" or "SCHED_OTHER (no real-time permission)").
    pub scheduler: &'static str,
    /// Median wake-up lateness past the deadline, µs.
    pub wake_lateness_p50_us: f64,
    /// 99th percentile of the wake-up lateness, µs.
    pub wake_lateness_p99_us: f64,
    /// Largest wake-up lateness, µs.
    pub wake_lateness_max_us: f64,
    /// Median compute time of one tick, µs.
    pub tick_compute_p50_us: f64,
    /// 99th percentile of the tick compute time, µs.
    pub tick_compute_p99_us: f64,
    /// Largest tick compute time, µs.
    pub tick_compute_max_us: f64,
    /// Wakes whose work did not fit in the period.
    pub overruns: u64,
    /// Deadlines skipped because the loop fell behind.
    pub missed_ticks: u64,
    /// Faults injected through [`Command::InjectFault`] that the run's plan had no room for.
    pub faults_refused: u64,
    /// Injected loop stalls the thread went through (each a real stall of this thread).
    pub stalls: u64,
    /// Simulated ticks the plant ran on under held commands through those stalls.
    pub held_ticks: u64,
    /// Samples dropped because the telemetry ring was full.
    pub telemetry_drops: u64,
    /// Run events dropped: no room in their tick, or the event ring was full (must stay 0).
    pub event_drops: u64,
    /// Ticks per wall second over the last report interval.
    pub achieved_rate_hz: f64,
    /// Simulated seconds per real second in force.
    pub time_scale: f64,
    /// Allocations counted inside ticks on the loop thread (must stay 0); `None` when the
    /// counting allocator is not installed, so nothing was measured.
    pub tick_allocations: Option<u64>,
    /// Whether the process's memory is locked ([`lock_memory`]): no page the loop touches is
    /// swapped out or faulted in late.
    pub memory_locked: bool,
    /// Page faults (minor and major) of the loop thread since its loop began, read from
    /// `getrusage(RUSAGE_THREAD)` at each report, between ticks; `None` where not measured
    /// (elsewhere than on Linux). With memory locked it stays 0: nothing the loop touches is
    /// mapped late.
    pub loop_page_faults: Option<u64>,
    /// The core the loop is pinned to, if it is.
    pub cpu: Option<usize>,
    /// The CPU wake-up latency requested through `/dev/cpu_dma_latency` while the loop runs, µs
    /// (0 keeps the cores out of deep idle states, as cyclictest does); `None` where refused.
    pub cpu_dma_latency_us: Option<u32>,
    /// How the loop sleeps to its deadlines.
    pub sleep: &'static str,
}

/// The ends of the loop that stay with its owner.
pub struct RtHandle {
    /// Commands to the loop.
    pub commands: Producer<Command>,
    /// Every tick's sample.
    pub samples: Consumer<Sample>,
    /// The run's events, in tick order.
    pub events: Consumer<RunEvent>,
    /// Loop statistics, ten per second.
    pub stats: Consumer<LoopStats>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl RtHandle {
    /// Sends a command; `false` if the command ring is full (the loop is stuck or gone).
    pub fn send(&mut self, c: Command) -> bool {
        self.commands.push(c).is_ok()
    }

    /// Takes the sample and event rings away (to hand them to the telemetry thread); rings of
    /// one are left.
    pub fn take_streams(&mut self) -> (Consumer<Sample>, Consumer<RunEvent>) {
        let (_, samples) = RingBuffer::new(1);
        let (_, events) = RingBuffer::new(1);
        (
            std::mem::replace(&mut self.samples, samples),
            std::mem::replace(&mut self.events, events),
        )
    }

    /// Asks the loop to end and waits for it. Also done on drop.
    pub fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Whether the loop thread is still running.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for RtHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// How to start the loop.
#[derive(Clone, Debug)]
pub struct RtConfig {
    /// The run: parameters, rig, workpiece, fixture, seed.
    pub setup: RunSetup,
    /// Start the run at once (headless checks) or wait for [`Command::Start`].
    pub autostart: bool,
    /// Capacity of the telemetry ring, samples.
    pub telemetry_capacity: usize,
    /// Initial time scale.
    pub time_scale: f64,
    /// Ask for SCHED_FIFO.
    pub realtime: bool,
    /// Lock the process's memory where that cannot make later allocations fail (as root, or
    /// with an unlimited `RLIMIT_MEMLOCK`).
    pub lock_memory: bool,
    /// Pin the loop's thread to this core.
    pub cpu: Option<usize>,
}

impl RtConfig {
    /// Defaults: 64 s of telemetry buffer, real time, real-time priority requested.
    pub fn new(setup: RunSetup) -> Self {
        Self {
            setup,
            autostart: false,
            telemetry_capacity: 1 << 16,
            time_scale: 1.0,
            realtime: true,
            lock_memory: true,
            cpu: None,
        }
    }
}

fn request_realtime() -> &'static str {
    #[cfg(target_os = "linux")]
    {
        use thread_priority::{
            RealtimeThreadSchedulePolicy, ThreadPriority, ThreadSchedulePolicy,
            set_thread_priority_and_policy, thread_native_id,
        };
        let fifo = ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo);
        match set_thread_priority_and_policy(thread_native_id(), ThreadPriority::Max, fifo) {
            Ok(()) => "SCHED_FIFO",
            Err(_) => "SCHED_OTHER (no real-time permission)",
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        "default (real-time priority not requested on this OS)"
    }
}

/// Locks the process's memory; only where the lock cannot make a later allocation fail: as
/// root (`CAP_IPC_LOCK`) or with an unlimited `RLIMIT_MEMLOCK`. Returns whether memory is
/// locked. The loop thread calls it once it has built everything it works in, before its
/// first tick.
///
/// Every page mapped at the call is faulted in and locked (`MCL_CURRENT`): the binary, the
/// calling thread's stack, the rings and the rig. Pages mapped later are locked as they are
/// first touched (`MCL_FUTURE | MCL_ONFAULT`, Linux 4.4; `MCL_CURRENT | MCL_FUTURE` where the
/// kernel refuses it), so that no page is ever swapped out, but a thread started later (a
/// viewer's, a recording part's writer) does not keep its whole 2 MiB stack resident, as it did
/// when every later mapping was faulted in whole: the stacks of threads that come and go stayed
/// resident in glibc's stack cache, and the process grew by 2 MiB whenever more of them ran at
/// once than ever before (docs/faults.md, "The soak"). A second loop in the same process (the
/// tests run several) locks again at its own start, so that what it built is faulted in too.
/// The loop thread counts its page faults ([`LoopStats::loop_page_faults`]).
pub fn lock_memory() -> bool {
    #[cfg(target_os = "linux")]
    {
        use rustix::mm::{MlockAllFlags, mlockall};
        use rustix::process::{Resource, geteuid, getrlimit};
        use std::sync::{Mutex, OnceLock};
        static ALLOWED: OnceLock<bool> = OnceLock::new();
        // Two loops starting at once would each clear the other's MCL_FUTURE between calls.
        static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
        let allowed = *ALLOWED
            .get_or_init(|| geteuid().is_root() || getrlimit(Resource::Memlock).current.is_none());
        let _one = ONE_AT_A_TIME
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        allowed
            && mlockall(MlockAllFlags::CURRENT).is_ok()
            && (mlockall(MlockAllFlags::FUTURE | MlockAllFlags::ONFAULT).is_ok()
                || mlockall(MlockAllFlags::CURRENT | MlockAllFlags::FUTURE).is_ok())
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// Asks the kernel's PM QoS for a CPU wake-up latency of 0 µs, as cyclictest does, held while
/// the returned file is open (the loop keeps it for its lifetime); `None` where refused.
fn hold_cpu_dma_latency() -> Option<std::fs::File> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")
        .ok()?;
    f.write_all(&0i32.to_ne_bytes()).ok()?;
    Some(f)
}

/// Page faults (minor and major) of the calling thread so far; `None` elsewhere than on Linux
/// or if refused.
fn thread_page_faults() -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: getrusage writes one `rusage` into the pointer it is given, which points to
        // one; RUSAGE_THREAD asks for the calling thread's.
        #[allow(unsafe_code)]
        let usage = unsafe {
            if libc::getrusage(libc::RUSAGE_THREAD, usage.as_mut_ptr()) != 0 {
                return None;
            }
            usage.assume_init()
        };
        u64::try_from(usage.ru_minflt)
            .ok()
            .zip(u64::try_from(usage.ru_majflt).ok())
            .map(|(minor, major)| minor + major)
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// Pins the calling thread to `cpu`; whether it worked.
fn pin_to(cpu: usize) -> bool {
    #[cfg(target_os = "linux")]
    {
        if cpu >= rustix::thread::CpuSet::MAX_CPU {
            return false;
        }
        let mut set = rustix::thread::CpuSet::new();
        set.set(cpu);
        rustix::thread::sched_setaffinity(None, &set).is_ok()
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = cpu;
        false
    }
}

/// Starts the loop on a thread named `contourlab-1khz`.
pub fn spawn(cfg: RtConfig) -> std::io::Result<RtHandle> {
    let (cmd_tx, cmd_rx) = RingBuffer::<Command>::new(256);
    let (sample_tx, sample_rx) = RingBuffer::<Sample>::new(cfg.telemetry_capacity.max(16));
    let (event_tx, event_rx) = RingBuffer::<RunEvent>::new(EVENT_RING);
    let (stats_tx, stats_rx) = RingBuffer::<LoopStats>::new(64);
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let thread = std::thread::Builder::new()
        .name("contourlab-1khz".into())
        .spawn(move || {
            let out = Outputs {
                samples: sample_tx,
                events: event_tx,
                stats: stats_tx,
                event_ring_drops: 0,
            };
            run_loop(cfg, cmd_rx, out, &stop2);
        })?;
    Ok(RtHandle {
        commands: cmd_tx,
        samples: sample_rx,
        events: event_rx,
        stats: stats_rx,
        stop,
        thread: Some(thread),
    })
}

/// Capacity of the event ring: events are rare (a handful per run and per edit), and the
/// telemetry thread drains the ring every 2 ms.
const EVENT_RING: usize = 4096;

/// The loop's outgoing rings.
struct Outputs {
    samples: Producer<Sample>,
    events: Producer<RunEvent>,
    stats: Producer<LoopStats>,
    /// Events the full event ring dropped.
    event_ring_drops: u64,
}

impl Outputs {
    /// Pushes a tick's sample and events; counts what a full ring drops.
    #[inline]
    fn push(&mut self, out: sim::TickOutput<'_>, stats: &mut LoopStats) {
        for e in out.events {
            if self.events.push(*e).is_err() {
                self.event_ring_drops += 1;
            }
        }
        if self.samples.push(out.sample).is_err() {
            stats.telemetry_drops += 1;
        }
    }
}

/// What the loop thread owns besides its rings.
struct LoopState {
    rig: Rig,
    params: ControllerParams,
    seed: u64,
    paused: bool,
    time_scale: f64,
    faults_refused: u64,
}

impl LoopState {
    fn handle(&mut self, c: Command) {
        match c {
            Command::Start => self.rig.start(),
            Command::Pause => self.paused = true,
            Command::Resume => self.paused = false,
            Command::Stop => self.rig.supervisor_mut().stop(),
            Command::EmergencyStop => self.rig.supervisor_mut().emergency_stop(),
            Command::Reset => {
                self.rig.reset(&self.params, self.seed);
                self.paused = false;
            }
            Command::Apply { version, params } => {
                self.params = params;
                self.rig.apply_params(&params, version);
            }
            Command::SetTimeScale(s) => {
                if s.is_finite() {
                    self.time_scale = s.clamp(0.1, 20.0);
                }
            }
            Command::InjectFault(mut f) => {
                f.at_s = self.rig.fault_time_s().unwrap_or(0.0);
                if self.rig.inject(f).is_err() {
                    self.faults_refused += 1;
                }
            }
            Command::AddFault(f) => {
                if self.rig.plan_fault(f).is_err() {
                    self.faults_refused += 1;
                }
            }
            Command::Bookmark(label) => self.rig.bookmark(label),
        }
    }

    /// (period between wakes, ticks per wake) for the time scale.
    fn pacing(&self) -> (Duration, u32) {
        if self.time_scale >= 1.0 {
            (
                Duration::from_secs_f64(CONTROL_DT_SECS),
                self.time_scale.round() as u32,
            )
        } else {
            (
                Duration::from_secs_f64(CONTROL_DT_SECS / self.time_scale),
                1,
            )
        }
    }
}

fn run_loop(cfg: RtConfig, mut commands: Consumer<Command>, mut out: Outputs, stop: &AtomicBool) {
    let scheduler = if cfg.realtime {
        request_realtime()
    } else {
        "SCHED_OTHER (not requested)"
    };
    let cpu = cfg.cpu.filter(|c| pin_to(*c));
    // Held until the loop ends (dropping the file releases the request).
    let dma_latency = cfg.realtime.then(hold_cpu_dma_latency).flatten();
    let mut rig = cfg.setup.idle_rig();
    // An injected loop stall stalls this thread for real (see the tick loop).
    rig.set_live_stalls(true);
    if cfg.autostart {
        rig.start();
    }
    let mut st = LoopState {
        rig,
        params: cfg.setup.params,
        seed: cfg.setup.seed,
        paused: false,
        time_scale: cfg.time_scale.clamp(0.1, 20.0),
        faults_refused: 0,
    };
    let mut lateness = Histogram::new();
    let mut compute = Histogram::new();
    let mut stats = LoopStats {
        scheduler,
        cpu,
        cpu_dma_latency_us: dma_latency.as_ref().map(|_| 0),
        sleep: SystemClock::sleep_kind(),
        time_scale: st.time_scale,
        ..LoopStats::default()
    };
    let report_every = Duration::from_millis(100);
    let mut last_report = Instant::now();
    let mut ticks_at_report = 0u64;
    let (period, mut per_wake) = st.pacing();
    let mut clock = SystemClock::new();
    // Last, once everything the loop works in is built: locking faults it all in.
    let memory_locked = cfg.lock_memory && lock_memory();
    stats.memory_locked = memory_locked;
    let faults_at_start = thread_page_faults();
    let mut pacer = Pacer::new(period, clock.now_ns());
    while !stop.load(Ordering::Acquire) {
        lateness.record_ns(pacer.wait(&mut clock));
        // Commands apply between ticks, whole.
        while let Ok(c) = commands.pop() {
            st.handle(c);
        }
        let (period, ticks) = st.pacing();
        if (period, ticks) != (pacer.period(), per_wake) {
            pacer.set_period(period);
            per_wake = ticks;
            stats.time_scale = st.time_scale;
        }
        if !st.paused {
            for _ in 0..per_wake {
                let stall = st.rig.take_stall();
                if stall > 0 {
                    // The injected fault: this thread really stops (the pacer counts the
                    // deadlines it misses), and the plant runs on under the last command for
                    // the simulated ticks the controller missed.
                    std::thread::sleep(Duration::from_secs_f64(
                        f64::from(stall) * CONTROL_DT_SECS / st.time_scale,
                    ));
                    alloc_count::set_in_tick(true);
                    for _ in 0..stall {
                        out.push(st.rig.step_held(), &mut stats);
                    }
                    alloc_count::set_in_tick(false);
                    stats.stalls += 1;
                    stats.held_ticks += u64::from(stall);
                    stats.ticks += u64::from(stall);
                }
                let t0 = Instant::now();
                alloc_count::set_in_tick(true);
                out.push(st.rig.step(), &mut stats);
                alloc_count::set_in_tick(false);
                compute.record(t0.elapsed());
                stats.ticks += 1;
            }
        }
        stats.faults_refused = st.faults_refused;
        stats.event_drops = out.event_ring_drops + st.rig.events_dropped();
        let end = pacer.end_wake(clock.now_ns());
        if end.overrun {
            stats.overruns += 1;
            stats.missed_ticks += end.skipped * u64::from(per_wake);
        }
        let after = Instant::now();
        if after.duration_since(last_report) >= report_every {
            let secs = after.duration_since(last_report).as_secs_f64();
            stats.achieved_rate_hz = (stats.ticks - ticks_at_report) as f64 / secs;
            ticks_at_report = stats.ticks;
            last_report = after;
            summarise(&mut stats, &lateness, &compute);
            stats.loop_page_faults = faults_since(faults_at_start);
            let _ = out.stats.push(stats);
        }
    }
    // A last report, so the owner sees every tick.
    summarise(&mut stats, &lateness, &compute);
    stats.loop_page_faults = faults_since(faults_at_start);
    let _ = out.stats.push(stats);
    drop(dma_latency);
}

/// The calling thread's page faults since it had `start`.
fn faults_since(start: Option<u64>) -> Option<u64> {
    start
        .zip(thread_page_faults())
        .map(|(s, now)| now.saturating_sub(s))
}

fn summarise(stats: &mut LoopStats, lateness: &Histogram, compute: &Histogram) {
    stats.wake_lateness_p50_us = lateness.percentile_us(50.0);
    stats.wake_lateness_p99_us = lateness.percentile_us(99.0);
    stats.wake_lateness_max_us = lateness.max_us();
    stats.tick_compute_p50_us = compute.percentile_us(50.0);
    stats.tick_compute_p99_us = compute.percentile_us(99.0);
    stats.tick_compute_max_us = compute.max_us();
    stats.tick_allocations = alloc_count::in_tick_allocations();
}

/// Runs the loop without a GUI for `seconds` of wall time, draining the telemetry as a
/// consumer that keeps up, and returns its last statistics (`contourlab rt-check`).
pub fn rt_check(cfg: RtConfig, seconds: f64) -> std::io::Result<LoopStats> {
    let mut h = spawn(RtConfig {
        autostart: true,
        ..cfg
    })?;
    let end = Instant::now() + Duration::from_secs_f64(seconds);
    let mut last = LoopStats::default();
    while Instant::now() < end {
        while h.samples.pop().is_ok() {}
        while h.events.pop().is_ok() {}
        while let Ok(s) = h.stats.pop() {
            last = s;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    h.shutdown();
    while let Ok(s) = h.stats.pop() {
        last = s;
    }
    Ok(last)
}

#[cfg(test)]
mod tests;
