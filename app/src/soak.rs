//! `contourlab soak`: the live loop with its telemetry and recording paths running for minutes,
//! under random parameter edits, random injected faults, Resets and a viewer that comes and
//! goes, with the app's invariants checked all along.
//!
//! Invariants, each counted as a violation when broken:
//! - every tick the loop ran reached the telemetry thread (no ring drop) and the recording
//!   (recorded = run, no gap), and the window ring saw consecutive tick numbers;
//! - no run event was dropped (loop and window), and every parameter set in force was one
//!   the soak sent;
//! - no allocation inside a tick (the counting allocator of `main.rs`);
//! - a finite drive command within ±0.85 and finite torques at every tick;
//! - resident memory under the set bound.

use crate::rt::{Command, LoopStats, RtConfig};
use crate::telemetry::resident_bytes;
use crate::telemetry::{RecordingState, TelemetryCommand, ViewerTarget, WindowMsg};
use control::{PARAMS, Panel};
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use sim::{EventKind, Fault, FaultKind, RunSetup};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How to soak.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// The run the loop starts with.
    pub setup: RunSetup,
    /// Wall-clock length, s.
    pub seconds: f64,
    /// Seed of the random actions (the run's noise seed is the setup's).
    pub seed: u64,
    /// Simulated seconds per real second.
    pub time_scale: f64,
    /// Folder for the recording (created files are `contourlab-<n>.rrd` and `.csv`).
    pub record_dir: PathBuf,
    /// The format recorded beside `.rrd`, CSV and events, if any (MCAP, MAT, Parquet).
    pub record_also: Option<crate::formats::ExtraFormat>,
    /// Mean wall time between random actions, s.
    pub action_every_s: f64,
    /// Resident memory above which the soak counts a violation, MiB.
    pub max_rss_mib: f64,
    /// Growth of resident memory after the first minute above which the soak fails, MiB a
    /// minute ([`SoakSummary::rss_growth_mib_per_min`]).
    pub max_growth_mib_per_min: f64,
    /// The gRPC port the viewer connects to while it is on (`None`: no viewer toggles).
    pub grpc_port: Option<u16>,
}

/// What a soak did and found. JSON keys are `contourlab soak`'s summary.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SoakSummary {
    /// Wall seconds run.
    pub wall_s: f64,
    /// The actions' seed.
    pub seed: u64,
    /// Ticks the loop ran.
    pub ticks_run: u64,
    /// Ticks the recording holds.
    pub ticks_recorded: u64,
    /// Gaps in the recording.
    pub recording_gaps: u64,
    /// Ticks the window ring saw.
    pub ticks_seen: u64,
    /// Samples dropped on the loop's telemetry ring.
    pub telemetry_drops: u64,
    /// Samples dropped on the window ring.
    pub window_drops: u64,
    /// Allocations inside ticks (`None`: the counting allocator is not installed).
    pub tick_allocations: Option<u64>,
    /// Whether the loop locked the process's memory ([`crate::rt::lock_memory`]).
    pub memory_locked: bool,
    /// Page faults of the loop thread since its loop began
    /// ([`crate::rt::LoopStats::loop_page_faults`]; `None`: not measured).
    pub loop_page_faults: Option<u64>,
    /// Ticks with a non-finite or out-of-range command or torque.
    pub bad_commands: u64,
    /// Breaks in the tick numbers the window ring saw (beyond its counted drops).
    pub tick_breaks: u64,
    /// Parameter sets applied.
    pub param_edits: u64,
    /// Faults injected, by kind.
    pub faults: BTreeMap<&'static str, u64>,
    /// Resets (each followed by Start).
    pub resets: u64,
    /// Times the viewer connected and disconnected.
    pub viewer_toggles: u64,
    /// Stops seen, by kind (the `stopped` events' `stop_kind`).
    pub stops: BTreeMap<&'static str, u64>,
    /// Run events seen by the window, by kind.
    pub events: BTreeMap<&'static str, u64>,
    /// Run events the loop dropped (no room in their tick, or a full ring).
    pub event_drops: u64,
    /// Events and metrics the window's ring dropped.
    pub window_msg_drops: u64,
    /// Parameter sets in force whose version the soak never sent.
    pub unknown_param_versions: u64,
    /// Loop stalls the thread went through.
    pub loop_stalls: u64,
    /// Resident memory after the first second, at most, and at the end, MiB.
    pub rss_mib_start: f64,
    /// Largest resident memory seen, MiB.
    pub rss_mib_max: f64,
    /// Resident memory at the end (before the recording is closed), MiB.
    pub rss_mib_end: f64,
    /// Resident memory at the first sample a minute or more into the soak, MiB (`None` for a
    /// soak shorter than that).
    pub rss_mib_after_1min: Option<f64>,
    /// Growth of resident memory after the first minute: the least-squares slope over the
    /// samples from one minute on, MiB a minute (`None` when they span less than a minute:
    /// a soak of under two minutes).
    pub rss_growth_mib_per_min: Option<f64>,
    /// Resident memory every [`RSS_SAMPLE_EVERY_S`] of wall time: `[wall s, MiB]`.
    pub rss_samples: Vec<[f64; 2]>,
    /// The recording's files.
    pub recording: Vec<String>,
    /// Every broken invariant, in words.
    pub violations: Vec<String>,
    /// Whether no invariant was broken.
    pub ok: bool,
}

/// Wall seconds between two samples of resident memory.
pub const RSS_SAMPLE_EVERY_S: f64 = 5.0;

/// The least-squares slope of `points` (x, y), y per x; `None` with fewer than two distinct x.
fn slope(points: &[[f64; 2]]) -> Option<f64> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p[0] - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p[0] - mx) * (p[1] - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Why a soak could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SoakError {
    /// The recording folder is missing or not a folder.
    #[error(transparent)]
    Record(#[from] sim::RecordError),
    /// A thread could not be started.
    #[error("cannot start a thread")]
    Thread(#[from] std::io::Error),
}

/// Runs the soak; `progress` gets the summary so far about every ten seconds.
pub fn soak(
    opts: SoakOptions,
    mut progress: impl FnMut(&SoakSummary),
) -> Result<SoakSummary, SoakError> {
    sim::sink::check_folder(&opts.record_dir)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    let base = opts.setup.params;
    let cfg = RtConfig {
        autostart: true,
        time_scale: opts.time_scale,
        ..RtConfig::new(opts.setup.clone())
    };
    let (wp, plant) = ((*opts.setup.workpiece).clone(), opts.setup.rig);
    let mut rt = crate::rt::spawn(cfg)?;
    let (samples, events) = rt.take_streams();
    // The recording starts before the thread takes a sample, so that it holds every tick the
    // loop runs (sent after the spawn, it began a tick late now and then).
    let mut tel = crate::telemetry::spawn_with(
        samples,
        events,
        wp,
        plant,
        base,
        ViewerTarget::None,
        50.0,
        vec![
            TelemetryCommand::SetRecordFormat(opts.record_also),
            TelemetryCommand::StartRecording(opts.record_dir.clone()),
        ],
    )?;
    let mut sum = SoakSummary {
        seed: opts.seed,
        ..SoakSummary::default()
    };
    let start = Instant::now();
    let mut next_action = opts.action_every_s;
    let mut next_report = 10.0;
    let mut next_rss_sample = RSS_SAMPLE_EVERY_S;
    let mut next_tick: Option<u64> = None;
    let mut window_drops_seen = 0u64;
    let mut loop_stats = LoopStats::default();
    let mut version = 0u64;
    let mut viewer_on = false;
    let main_params: Vec<_> = PARAMS.iter().filter(|p| p.panel == Panel::Main).collect();
    while start.elapsed().as_secs_f64() < opts.seconds && !crate::interrupted() {
        while let Ok(s) = tel.window.pop() {
            let t = &s.tel;
            let ok = t.command.u.iter().all(|u| u.is_finite() && u.abs() <= 0.85)
                && t.tau1_nm.is_finite()
                && t.tau2_nm.is_finite();
            sum.bad_commands += u64::from(!ok);
            sum.ticks_seen += 1;
            next_tick = Some(s.tick + 1);
        }
        read_events(&mut sum, &mut tel.window_msgs, version);
        // Tick continuity, allowing for the window ring's counted drops.
        let st = tel.status();
        if let Some(n) = next_tick {
            let dropped = st.window_drops - window_drops_seen;
            let expected = sum.ticks_seen + st.window_drops;
            if n != expected && dropped == 0 {
                sum.tick_breaks += 1;
                sum.ticks_seen = n.saturating_sub(st.window_drops);
            }
            window_drops_seen = st.window_drops;
        }
        while let Ok(s) = rt.stats.pop() {
            loop_stats = s;
        }
        let rss = resident_bytes() as f64 / (1024.0 * 1024.0);
        sum.rss_mib_max = sum.rss_mib_max.max(rss);
        let elapsed = start.elapsed().as_secs_f64();
        if sum.rss_mib_start == 0.0 && elapsed >= 1.0 {
            sum.rss_mib_start = rss;
        }
        if elapsed >= next_rss_sample {
            next_rss_sample = elapsed + RSS_SAMPLE_EVERY_S;
            sum.rss_samples.push([elapsed, rss]);
            if elapsed >= 60.0 && sum.rss_mib_after_1min.is_none() {
                sum.rss_mib_after_1min = Some(rss);
            }
        }
        if elapsed >= next_action {
            next_action += opts.action_every_s * (0.5 + unit(&mut rng));
            match rng.next_u32() % 8 {
                // Parameter edits are the commonest action, as at a real bench.
                0..=2 => {
                    let mut p = base;
                    let spec = main_params[rng.next_u32() as usize % main_params.len()];
                    let (lo, hi) = spec.slider;
                    (spec.set)(&mut p, lo + (hi - lo) * unit(&mut rng));
                    if p.validate().is_ok() {
                        version += 1;
                        rt.send(Command::Apply { version, params: p });
                        sum.param_edits += 1;
                    }
                }
                3..=4 => {
                    let kind = FaultKind::ALL[rng.next_u32() as usize % FaultKind::ALL.len()];
                    let mut f = Fault::new(kind, 0.0);
                    f.joint = 1 + (rng.next_u32() % 2) as u8;
                    if rng.next_u32() % 2 == 0 {
                        f.duration_s = 0.001 + 0.05 * unit(&mut rng);
                    }
                    rt.send(Command::InjectFault(f));
                    *sum.faults.entry(kind.name()).or_default() += 1;
                }
                5..=6 => {
                    rt.send(Command::Reset);
                    rt.send(Command::Start);
                    sum.resets += 1;
                }
                _ => {
                    if let Some(grpc_port) = opts.grpc_port {
                        viewer_on = !viewer_on;
                        let target = if viewer_on {
                            ViewerTarget::Serve { grpc_port }
                        } else {
                            ViewerTarget::None
                        };
                        tel.send(TelemetryCommand::SetViewer(target));
                        sum.viewer_toggles += 1;
                    }
                }
            }
        }
        if elapsed >= next_report {
            next_report += 10.0;
            fill(&mut sum, &loop_stats, &st, elapsed);
            progress(&sum);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    sum.rss_mib_end = resident_bytes() as f64 / (1024.0 * 1024.0);
    let after_1min: Vec<[f64; 2]> = sum
        .rss_samples
        .iter()
        .filter(|p| p[0] >= 60.0)
        .map(|p| [p[0] / 60.0, p[1]])
        .collect();
    // Over a minute of samples at least: two samples 5 s apart would read a wobble as growth.
    let span_min = after_1min
        .last()
        .zip(after_1min.first())
        .map_or(0.0, |(l, f)| l[0] - f[0]);
    sum.rss_growth_mib_per_min = if span_min >= 1.0 {
        slope(&after_1min)
    } else {
        None
    };
    rt.shutdown();
    while let Ok(s) = rt.stats.pop() {
        loop_stats = s;
    }
    tel.shutdown();
    while tel.window.pop().is_ok() {
        sum.ticks_seen += 1;
    }
    read_events(&mut sum, &mut tel.window_msgs, version);
    let st = tel.status();
    fill(&mut sum, &loop_stats, &st, start.elapsed().as_secs_f64());
    let paths = match &st.recording {
        RecordingState::Recording { paths, .. } | RecordingState::Done { paths, .. } => Some(paths),
        RecordingState::Failed { paths, .. } => paths.as_ref(),
        RecordingState::Off => None,
    };
    if let Some(paths) = paths {
        sum.recording = vec![
            paths.rrd.display().to_string(),
            paths.csv.display().to_string(),
            paths.events.display().to_string(),
        ];
    }
    let mut v = Vec::new();
    if sum.telemetry_drops > 0 {
        v.push(format!(
            "{} samples dropped on the telemetry ring",
            sum.telemetry_drops
        ));
    }
    if sum.ticks_recorded != sum.ticks_run {
        v.push(format!(
            "{} ticks recorded of {} run",
            sum.ticks_recorded, sum.ticks_run
        ));
    }
    if sum.recording_gaps > 0 {
        v.push(format!("{} gaps in the recording", sum.recording_gaps));
    }
    if let RecordingState::Failed { error, .. } = &st.recording {
        v.push(format!("recording failed: {}", sim::report(error.as_ref())));
    }
    if sum.tick_allocations != Some(0) {
        v.push(format!("tick allocations: {:?}", sum.tick_allocations));
    }
    if sum.memory_locked
        && let Some(n) = sum.loop_page_faults
        && n > 0
    {
        v.push(format!(
            "the loop thread took {n} page faults with memory locked"
        ));
    }
    if sum.event_drops > 0 || sum.window_msg_drops > 0 {
        v.push(format!(
            "run events dropped: {} by the loop, {} on the window ring",
            sum.event_drops, sum.window_msg_drops
        ));
    }
    if sum.unknown_param_versions > 0 {
        v.push(format!(
            "{} parameter sets in force that the soak never sent",
            sum.unknown_param_versions
        ));
    }
    if sum.bad_commands > 0 {
        v.push(format!("{} ticks with a bad command", sum.bad_commands));
    }
    if sum.tick_breaks > 0 {
        v.push(format!("{} breaks in the tick numbers", sum.tick_breaks));
    }
    if sum.rss_mib_max > opts.max_rss_mib {
        v.push(format!(
            "resident memory {:.0} MiB over the {:.0} MiB bound",
            sum.rss_mib_max, opts.max_rss_mib
        ));
    }
    if let Some(g) = sum.rss_growth_mib_per_min
        && g > opts.max_growth_mib_per_min
    {
        v.push(format!(
            "resident memory grew {g:.2} MiB a minute after the first minute (bound {:.2})",
            opts.max_growth_mib_per_min
        ));
    }
    sum.ok = v.is_empty();
    sum.violations = v;
    Ok(sum)
}

fn fill(
    sum: &mut SoakSummary,
    ls: &LoopStats,
    st: &crate::telemetry::TelemetryStatus,
    wall_s: f64,
) {
    sum.wall_s = wall_s;
    sum.ticks_run = ls.ticks;
    sum.telemetry_drops = ls.telemetry_drops;
    sum.tick_allocations = ls.tick_allocations;
    sum.memory_locked = ls.memory_locked;
    sum.loop_page_faults = ls.loop_page_faults;
    sum.loop_stalls = ls.stalls;
    sum.ticks_recorded = st.recording.ticks();
    sum.recording_gaps = st.recording.gaps();
    sum.window_drops = st.window_drops;
    sum.event_drops = ls.event_drops;
    sum.window_msg_drops = st.window_msg_drops;
}

/// Counts the run events the window got: by kind, the stops by their kind, and parameter sets
/// whose version is beyond the last one sent (`sent_version`).
fn read_events(sum: &mut SoakSummary, msgs: &mut rtrb::Consumer<WindowMsg>, sent_version: u64) {
    while let Ok(m) = msgs.pop() {
        let WindowMsg::Event(e) = m else { continue };
        *sum.events.entry(e.kind.name()).or_default() += 1;
        match e.kind {
            EventKind::Stopped { reason } => {
                *sum.stops.entry(reason.kind().name()).or_default() += 1
            }
            EventKind::Params(p) if p.version > sent_version => sum.unknown_param_versions += 1,
            _ => {}
        }
    }
}

/// A uniform number in [0, 1).
fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::slope;

    #[test]
    fn the_growth_is_the_least_squares_slope() {
        assert_eq!(slope(&[[1.0, 5.0]]), None);
        assert_eq!(slope(&[[1.0, 5.0], [1.0, 6.0]]), None);
        let line: Vec<[f64; 2]> = (0..10)
            .map(|k| [f64::from(k), 3.0 + 0.5 * f64::from(k)])
            .collect();
        assert!((slope(&line).unwrap() - 0.5).abs() < 1e-12);
        // A step of noise either way does not tilt a flat series.
        let flat = [[1.0, 10.0], [2.0, 11.0], [3.0, 9.0], [4.0, 10.0]];
        assert!(slope(&flat).unwrap().abs() < 0.31);
    }
}
