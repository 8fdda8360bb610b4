//! The commands that measure: `rt-check`, `stream-check`, `bench`; and `presets`.

use super::out;
use anyhow::{Result, bail};
use contourlab::rt::{RtConfig, rt_check};
use contourlab::sweep_task::SweepTask;
use contourlab::telemetry::{RecordingState, ViewerTarget, stream_check};
use sim::sweep::{Axis, Sweep, SweepSpec};
use sim::{DEFAULT_PRESET, PRESETS, PlantParams, RunConfig, RunSetup, Workpiece};
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args)]
pub(crate) struct StreamCheckArgs {
    /// Wall-clock seconds to run.
    #[arg(long, default_value_t = 60.0, value_parser = super::parse_duration, allow_negative_numbers = true)]
    seconds: f64,
    /// Print a line every SECS seconds.
    #[arg(long, default_value_t = 10.0)]
    report: f64,
    /// Record into this folder (it must exist).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Stream to a viewer at this URL.
    #[arg(long, conflicts_with = "spawn_viewer")]
    connect: Option<String>,
    /// Spawn a viewer from PATH.
    #[arg(long)]
    spawn_viewer: bool,
    /// Geometry rate, Hz.
    #[arg(long, default_value_t = 50.0)]
    geometry_hz: f64,
    /// Time scale (simulated s per real s).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
}

/// The loop on Table 3.2's P+DOB row, the shipped rig and the thesis workpiece.
fn default_loop() -> Result<RtConfig> {
    let params = RunConfig::preset(DEFAULT_PRESET)?.params;
    let wp = Arc::new(Workpiece::thesis()?.clone());
    Ok(RtConfig::new(RunSetup::new(
        params,
        PlantParams::shipped()?,
        wp,
        1,
    )))
}

pub(crate) fn stream_check_cmd(a: StreamCheckArgs) -> Result<()> {
    let cfg = RtConfig {
        time_scale: a.time_scale,
        ..default_loop()?
    };
    let viewer = match (a.connect, a.spawn_viewer) {
        (Some(u), _) => ViewerTarget::Connect(u),
        (None, true) => ViewerTarget::Spawn,
        (None, false) => ViewerTarget::None,
    };
    let mut failed = None;
    let (last, st) = stream_check(
        cfg,
        viewer,
        a.record,
        a.geometry_hz,
        a.seconds,
        a.report.max(0.5),
        |r| {
            if failed.is_none()
                && let Err(e) = out!("{}", serde_json::to_string(r).unwrap_or_default())
            {
                failed = Some(e);
            }
        },
    )?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    out!("{}", serde_json::to_string(&last)?)?;
    match st.recording {
        RecordingState::Done { paths, summary } => out!(
            "recorded {} ticks to {} and {}",
            summary.ticks,
            paths.rrd.display(),
            paths.csv.display()
        )?,
        RecordingState::Failed { error, summary, .. } => bail!(
            "{}; the {} ticks before it are in the files",
            sim::report(error.as_ref()),
            summary.ticks
        ),
        RecordingState::Off | RecordingState::Recording { .. } => {}
    }
    Ok(())
}

/// A background sweep sized to outlast a check of `seconds` (K_v over up to 1000 values times
/// seeds 1-4, 150 s runs: about 0.07 core-seconds each).
fn background_sweep(seconds: f64) -> Result<SweepTask> {
    let count = ((seconds * 10.0).ceil() as usize).clamp(2, sim::sweep::MAX_COUNT);
    let cfg = default_loop()?;
    let sweep = Sweep::new(
        SweepSpec {
            axes: vec![Axis {
                path: "velocity.k_v".into(),
                from: 5.0,
                to: 20.0,
                count,
            }],
            seeds: vec![1, 2, 3, 4],
            duration_s: 150.0,
        },
        cfg.setup,
    )
    .map_err(|e| anyhow::anyhow!(sim::report(&e)))?;
    Ok(SweepTask::start(sweep, None)?)
}

pub(crate) fn rt_check_cmd(seconds: f64, json: bool, sweep: bool) -> Result<()> {
    let task = sweep.then(|| background_sweep(seconds)).transpose()?;
    let st = rt_check(default_loop()?, seconds)?;
    let sweep_note = task.map(|t| {
        let (done, total) = t.progress();
        let priority = t.priority.get().copied().unwrap_or("?");
        t.cancel();
        (done, total, priority)
    });
    if json {
        let mut v = serde_json::to_value(st)?;
        if let (Some((done, total, priority)), Some(obj)) = (sweep_note, v.as_object_mut()) {
            obj.insert(
                "background_sweep".into(),
                serde_json::json!({"runs_done": done, "runs": total, "priority": priority}),
            );
        }
        out!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    out!(
        "1 kHz loop, {seconds} s, Table 3.2 P+DOB run, scheduler {}",
        st.scheduler
    )?;
    if let Some((done, total, priority)) = sweep_note {
        out!("  background sweep {done} of {total} runs done meanwhile, threads at {priority}")?;
    }
    out!(
        "  ticks            {:>10}   ({:.1} Hz over the last 0.1 s)",
        st.ticks,
        st.achieved_rate_hz
    )?;
    out!(
        "  wake lateness    p50 {:>6.0} µs  p99 {:>6.0} µs  max {:>8.1} µs",
        st.wake_lateness_p50_us,
        st.wake_lateness_p99_us,
        st.wake_lateness_max_us
    )?;
    out!(
        "  tick compute     p50 {:>6.0} µs  p99 {:>6.0} µs  max {:>8.1} µs",
        st.tick_compute_p50_us,
        st.tick_compute_p99_us,
        st.tick_compute_max_us
    )?;
    out!(
        "  overruns {}  missed ticks {}  telemetry drops {}  allocations in ticks {}",
        st.overruns,
        st.missed_ticks,
        st.telemetry_drops,
        st.tick_allocations
            .map_or_else(|| "not counted".to_string(), |n| n.to_string())
    )?;
    Ok(())
}

pub(crate) fn bench_cmd(json: bool, repeats: u32) -> Result<()> {
    let b = sim::bench::bench(repeats as usize)?;
    if json {
        out!("{}", serde_json::to_string_pretty(&b)?)?;
        return Ok(());
    }
    out!(
        "150 s Table 3.2 P+DOB run ({} s simulated, {} substeps/tick, median of {}):",
        b.simulated_s,
        b.substeps_per_tick,
        b.repeats
    )?;
    out!("  wall time        {:>10.1} ms", b.wall_s * 1e3)?;
    out!("  real-time factor {:>10.0} x", b.realtime_factor)?;
    out!("  control tick     {:>10.0} ns", b.tick_ns)?;
    out!("  plant step (1 ms){:>10.0} ns", b.plant_step_ns)?;
    Ok(())
}

pub(crate) fn presets_cmd() -> Result<()> {
    for (name, _) in PRESETS {
        let c = RunConfig::preset(name)?;
        out!("{name:28} {}", c.meta.description)?;
    }
    Ok(())
}
