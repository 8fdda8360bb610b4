//! The 1 kHz thread: supervisor, controller and plant, paced against absolute deadlines.
//!
//! The thread owns the [`Rig`]. Commands (whole, validated parameter sets among them) reach it
//! through a bounded lock-free SPSC ring (`rtrb`) and are applied between ticks; every tick's
//! telemetry leaves it through another ring, and a full ring drops the sample and counts it.
//! A tick takes no lock, does no I/O and allocates nothing (counted by
//! [`crate::alloc_count`]). The loop measures its own wake-up lateness and tick compute time
//! in fixed-size histograms and publishes [`LoopStats`] ten times a second.

use crate::alloc_count;
use crate::rig::{CONTROL_DT_SECS, Rig};
use control::{ControllerParams, Telemetry};
use rtrb::{Consumer, Producer, RingBuffer};
use serde::Serialize;
use sim::{PlantParams, PlantTruth, Workpiece};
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
}

/// One tick's output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// The controller's telemetry.
    pub tel: Telemetry,
    /// The plant's truth after the tick.
    pub truth: PlantTruth,
    /// Version of the parameter set in force at this tick.
    pub params_version: u64,
    /// Tick number since the loop started (resets do not reset it).
    pub tick: u64,
    /// Whether the tool reached the end of the contour.
    pub end_reached: bool,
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
    /// Samples dropped because the telemetry ring was full.
    pub telemetry_drops: u64,
    /// Ticks per wall second over the last report interval.
    pub achieved_rate_hz: f64,
    /// Simulated seconds per real second in force.
    pub time_scale: f64,
    /// Allocations counted inside ticks on the loop thread (must stay 0).
    pub tick_allocations: u64,
}

/// Histogram of durations in 1 µs buckets up to 5 ms, no allocation after creation.
struct Histogram {
    buckets: Box<[u64; Self::N]>,
    count: u64,
    max_ns: u64,
}

impl Histogram {
    const N: usize = 5000;

    fn new() -> Self {
        Self {
            buckets: Box::new([0; Self::N]),
            count: 0,
            max_ns: 0,
        }
    }

    #[inline]
    fn record(&mut self, d: Duration) {
        let ns = d.as_nanos().min(u128::from(u64::MAX)) as u64;
        let b = ((ns / 1000) as usize).min(Self::N - 1);
        self.buckets[b] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    fn percentile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = ((p / 100.0) * self.count as f64).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (i, n) in self.buckets.iter().enumerate() {
            acc += n;
            if acc >= target {
                // Upper edge of the bucket: a conservative reading.
                return (i + 1) as f64;
            }
        }
        Self::N as f64
    }
}

/// The ends of the loop that stay with its owner.
pub struct RtHandle {
    /// Commands to the loop.
    pub commands: Producer<Command>,
    /// Every tick's sample.
    pub samples: Consumer<Sample>,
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
    /// Initial (validated) parameters, fixture included.
    pub params: ControllerParams,
    /// The rig.
    pub plant: PlantParams,
    /// The workpiece.
    pub workpiece: Workpiece,
    /// Noise seed.
    pub seed: u64,
    /// Start the run at once (headless checks) or wait for [`Command::Start`].
    pub autostart: bool,
    /// Capacity of the telemetry ring, samples.
    pub telemetry_capacity: usize,
    /// Initial time scale.
    pub time_scale: f64,
    /// Ask for SCHED_FIFO.
    pub realtime: bool,
}

impl RtConfig {
    /// Defaults: 64 s of telemetry buffer, real time, real-time priority requested.
    pub fn new(params: ControllerParams, plant: PlantParams, workpiece: Workpiece) -> Self {
        Self {
            params,
            plant,
            workpiece,
            seed: 1,
            autostart: false,
            telemetry_capacity: 1 << 16,
            time_scale: 1.0,
            realtime: true,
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

/// Starts the loop on a thread named `contourlab-1khz`.
pub fn spawn(cfg: RtConfig) -> std::io::Result<RtHandle> {
    let (cmd_tx, cmd_rx) = RingBuffer::<Command>::new(256);
    let (sample_tx, sample_rx) = RingBuffer::<Sample>::new(cfg.telemetry_capacity.max(16));
    let (stats_tx, stats_rx) = RingBuffer::<LoopStats>::new(64);
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let thread = std::thread::Builder::new()
        .name("contourlab-1khz".into())
        .spawn(move || run_loop(cfg, cmd_rx, sample_tx, stats_tx, &stop2))?;
    Ok(RtHandle {
        commands: cmd_tx,
        samples: sample_rx,
        stats: stats_rx,
        stop,
        thread: Some(thread),
    })
}

struct LoopState {
    rig: Rig,
    params: ControllerParams,
    params_version: u64,
    seed: u64,
    paused: bool,
    time_scale: f64,
}

impl LoopState {
    fn handle(&mut self, c: Command) {
        match c {
            Command::Start => self.rig.supervisor.start(),
            Command::Pause => self.paused = true,
            Command::Resume => self.paused = false,
            Command::Stop => self.rig.supervisor.stop(),
            Command::EmergencyStop => self.rig.supervisor.emergency_stop(),
            Command::Reset => {
                self.rig.reset(&self.params, self.seed);
                self.paused = false;
            }
            Command::Apply { version, params } => {
                self.params = params;
                self.params_version = version;
                self.rig.supervisor.apply_params(&params);
            }
            Command::SetTimeScale(s) => {
                if s.is_finite() {
                    self.time_scale = s.clamp(0.1, 20.0);
                }
            }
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

fn run_loop(
    cfg: RtConfig,
    mut commands: Consumer<Command>,
    mut samples: Producer<Sample>,
    mut stats_out: Producer<LoopStats>,
    stop: &AtomicBool,
) {
    let scheduler = if cfg.realtime {
        request_realtime()
    } else {
        "SCHED_OTHER (not requested)"
    };
    let mut rig = Rig::new(&cfg.params, cfg.plant, &cfg.workpiece, cfg.seed);
    if !cfg.autostart {
        rig.reset(&cfg.params, cfg.seed);
    }
    let mut st = LoopState {
        rig,
        params: cfg.params,
        params_version: 0,
        seed: cfg.seed,
        paused: false,
        time_scale: cfg.time_scale.clamp(0.1, 20.0),
    };
    let mut lateness = Histogram::new();
    let mut compute = Histogram::new();
    let mut stats = LoopStats {
        scheduler,
        time_scale: st.time_scale,
        ..LoopStats::default()
    };
    let report_every = Duration::from_millis(100);
    let mut last_report = Instant::now();
    let mut ticks_at_report = 0u64;
    let (mut period, mut per_wake) = st.pacing();
    let mut next = Instant::now() + period;
    while !stop.load(Ordering::Acquire) {
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
        let woke = Instant::now();
        lateness.record(woke.saturating_duration_since(next));
        // Commands apply between ticks, whole.
        while let Ok(c) = commands.pop() {
            st.handle(c);
        }
        if (st.pacing()) != (period, per_wake) {
            (period, per_wake) = st.pacing();
            stats.time_scale = st.time_scale;
        }
        if !st.paused {
            for _ in 0..per_wake {
                let t0 = Instant::now();
                alloc_count::set_in_tick(true);
                let was_done = st.rig.end_reached();
                let tel = st.rig.step();
                if !was_done && st.rig.end_reached() {
                    // The contour's end: finish the run as an operator would.
                    st.rig.supervisor.finish();
                }
                let sample = Sample {
                    tel,
                    truth: *st.rig.plant.truth(),
                    params_version: st.params_version,
                    tick: stats.ticks,
                    end_reached: st.rig.end_reached(),
                };
                if samples.push(sample).is_err() {
                    stats.telemetry_drops += 1;
                }
                alloc_count::set_in_tick(false);
                compute.record(t0.elapsed());
                stats.ticks += 1;
            }
        }
        next += period;
        let after = Instant::now();
        if after > next {
            stats.overruns += 1;
            // Fell behind by whole periods: skip those deadlines instead of bursting.
            let behind = after - next;
            let skip = (behind.as_nanos() / period.as_nanos().max(1)) as u32;
            if skip > 0 {
                stats.missed_ticks += u64::from(skip) * u64::from(per_wake);
                next += period * skip;
            }
        }
        if after.duration_since(last_report) >= report_every {
            let secs = after.duration_since(last_report).as_secs_f64();
            stats.achieved_rate_hz = (stats.ticks - ticks_at_report) as f64 / secs;
            ticks_at_report = stats.ticks;
            last_report = after;
            summarise(&mut stats, &lateness, &compute);
            let _ = stats_out.push(stats);
        }
    }
    // A last report, so the owner sees every tick.
    summarise(&mut stats, &lateness, &compute);
    let _ = stats_out.push(stats);
}

fn summarise(stats: &mut LoopStats, lateness: &Histogram, compute: &Histogram) {
    stats.wake_lateness_p50_us = lateness.percentile_us(50.0);
    stats.wake_lateness_p99_us = lateness.percentile_us(99.0);
    stats.wake_lateness_max_us = lateness.max_ns as f64 / 1e3;
    stats.tick_compute_p50_us = compute.percentile_us(50.0);
    stats.tick_compute_p99_us = compute.percentile_us(99.0);
    stats.tick_compute_max_us = compute.max_ns as f64 / 1e3;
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
mod tests {
    use super::*;
    use crate::config::RunConfig;

    fn cfg() -> RtConfig {
        let wp = Workpiece::thesis();
        let params = RunConfig::preset("table-3.2-p-dob")
            .unwrap()
            .params_for(&wp);
        RtConfig {
            realtime: false,
            ..RtConfig::new(params, PlantParams::default(), wp)
        }
    }

    fn drain_until(h: &mut RtHandle, mut f: impl FnMut(&Sample) -> bool) -> Vec<Sample> {
        let mut got = Vec::new();
        let end = Instant::now() + Duration::from_secs(20);
        while Instant::now() < end {
            while let Ok(s) = h.samples.pop() {
                let done = f(&s);
                got.push(s);
                if done {
                    return got;
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        panic!("condition not met in 20 s; {} samples", got.len());
    }

    /// N ticks produce N samples, in order, none dropped, when the consumer keeps up; and the
    /// ticks allocate nothing.
    #[test]
    fn ticks_arrive_in_order_without_drops() {
        let mut h = spawn(RtConfig {
            autostart: true,
            time_scale: 10.0,
            ..cfg()
        })
        .unwrap();
        let got = drain_until(&mut h, |s| s.tick >= 3000);
        for (i, s) in got.iter().enumerate() {
            assert_eq!(s.tick, i as u64);
        }
        h.shutdown();
        let mut last = LoopStats::default();
        while let Ok(s) = h.stats.pop() {
            last = s;
        }
        assert_eq!(last.telemetry_drops, 0);
        assert!(last.ticks >= 3000);
        assert_eq!(last.tick_allocations, 0, "allocations inside ticks");
        assert!(!h.is_running());
    }

    /// A parameter set sent as one command is in force from one tick on, whole.
    #[test]
    fn a_parameter_set_lands_whole_at_a_tick_boundary() {
        let mut h = spawn(RtConfig {
            autostart: true,
            time_scale: 5.0,
            ..cfg()
        })
        .unwrap();
        drain_until(&mut h, |s| s.tick >= 200);
        let mut p = cfg().params;
        p.force.f_c_n = 12.5;
        p.velocity.k_v = 13.0;
        assert!(h.send(Command::Apply {
            version: 7,
            params: p
        }));
        let got = drain_until(&mut h, |s| s.params_version == 7);
        let first = got.last().unwrap();
        // The new force reference shows in the very tick that reports the new version...
        assert_eq!(first.tel.f_ref_n, 12.5);
        // ...and never before it.
        assert!(
            got.iter()
                .filter(|s| s.params_version != 7)
                .all(|s| s.tel.f_ref_n == 10.0)
        );
    }

    /// The time scale changes only the pacing: the same ticks give the same numbers.
    #[test]
    fn results_do_not_depend_on_the_time_scale() {
        let mut runs = Vec::new();
        for scale in [2.0, 20.0] {
            let mut h = spawn(RtConfig {
                autostart: true,
                time_scale: scale,
                ..cfg()
            })
            .unwrap();
            let got = drain_until(&mut h, |s| s.tick >= 1500);
            runs.push(
                got.into_iter()
                    .take(1500)
                    .map(|s| s.tel.values())
                    .collect::<Vec<_>>(),
            );
        }
        assert_eq!(runs[0].len(), 1500);
        assert!(
            runs[0] == runs[1],
            "a time scale changed the simulated numbers"
        );
    }

    #[test]
    fn the_loop_stops_on_request_and_on_drop() {
        let mut h = spawn(cfg()).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        assert!(h.is_running());
        h.shutdown();
        assert!(!h.is_running());
        let h2 = spawn(cfg()).unwrap();
        drop(h2); // joins
    }

    #[test]
    fn histogram_percentiles() {
        let mut hgram = Histogram::new();
        for us in 0..100u64 {
            hgram.record(Duration::from_micros(us));
        }
        assert_eq!(hgram.percentile_us(50.0), 50.0);
        assert_eq!(hgram.percentile_us(99.0), 99.0);
        assert_eq!(hgram.max_ns, 99_000);
    }
}
