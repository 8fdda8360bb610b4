//! `contourlab stream-check`: loop and telemetry without a window, streaming and/or recording,
//! with the telemetry thread's cost and the process's memory reported as it runs.

use super::{TelemetryCommand, TelemetryStatus, ViewerTarget, spawn};
use sim::RecordError;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Why a stream check could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StreamCheckError {
    /// The recording folder is missing or not a folder (checked before anything runs).
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A thread could not be started.
    #[error("cannot start a thread")]
    Thread(#[from] std::io::Error),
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
    /// The wall clock when the report was made, seconds since 1970 (to line a report up with
    /// what another program saw at that moment: the browser check's screenshots).
    pub unix_s: f64,
    /// Simulated time of the last tick the telemetry thread passed on, s (0 before the first).
    pub sim_time_s: f64,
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

/// Where a headless loop records: the folder (as the window's Record) and the format written
/// beside `.rrd`, CSV and events, if any.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordTo {
    /// The folder (it must exist).
    pub dir: PathBuf,
    /// MCAP, MAT or Parquet too.
    pub also: Option<crate::formats::ExtraFormat>,
}

/// Runs loop and telemetry without a window for `seconds`, optionally streaming and recording,
/// calling `report` every `every_s` seconds; returns the last report. Ctrl+C ends it early. The
/// recording (if any) is completed before returning. The run starts at once if
/// `cfg.autostart`, else the arm stays idle at home.
pub fn stream_check(
    cfg: crate::rt::RtConfig,
    viewer: ViewerTarget,
    record: Option<RecordTo>,
    geometry_hz: f64,
    seconds: f64,
    every_s: f64,
    mut report: impl FnMut(&StreamCheckReport),
) -> Result<(StreamCheckReport, TelemetryStatus), StreamCheckError> {
    let (wp, plant, params) = (
        (*cfg.setup.workpiece).clone(),
        cfg.setup.rig,
        cfg.setup.params,
    );
    if let Some(r) = &record {
        sim::sink::check_folder(&r.dir)?;
    }
    let mut rt = crate::rt::spawn(cfg)?;
    let (samples, events) = rt.take_streams();
    let mut tel = spawn(samples, events, wp, plant, params, viewer, geometry_hz)?;
    if let Some(r) = record {
        tel.send(TelemetryCommand::SetRecordFormat(r.also));
        tel.send(TelemetryCommand::StartRecording(r.dir));
    }
    let start = Instant::now();
    let mut next = every_s;
    let mut loop_stats = crate::rt::LoopStats::default();
    let mut last = None;
    let mut sim_time_s = 0.0;
    let make =
        |st: &TelemetryStatus, ls: &crate::rt::LoopStats, sim_time_s: f64| StreamCheckReport {
            wall_s: start.elapsed().as_secs_f64(),
            unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64()),
            sim_time_s,
            ticks: ls.ticks,
            tick_compute_p99_us: ls.tick_compute_p99_us,
            telemetry_drops: ls.telemetry_drops,
            telemetry_busy_fraction: st.busy_fraction,
            live_sent: st.live_sent,
            live_drops: st.live_drops,
            connected: st.connected,
            recorded_ticks: st.recording.ticks(),
            recording_gaps: st.recording.gaps(),
            rss_mib: resident_bytes() as f64 / (1024.0 * 1024.0),
        };
    // Ctrl+C ends the check early, as it ends a run: the recording is completed below.
    while start.elapsed().as_secs_f64() < seconds && !crate::interrupted() {
        while let Ok(s) = tel.window.pop() {
            sim_time_s = s.tel.time_s;
        }
        while tel.window_msgs.pop().is_ok() {}
        while let Ok(s) = rt.stats.pop() {
            loop_stats = s;
        }
        if start.elapsed().as_secs_f64() >= next {
            next += every_s;
            let r = make(&tel.status(), &loop_stats, sim_time_s);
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
    let r = make(&st, &loop_stats, sim_time_s);
    let _ = last;
    Ok((r, st))
}
