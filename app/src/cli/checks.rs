//! The commands that measure: `rt-check`, `stream-check`, `bench`; and `presets`.

use super::out;
use anyhow::{Result, bail};
use contourlab::rt::{RtConfig, rt_check};
use contourlab::sweep_task::SweepTask;
use contourlab::telemetry::{RecordTo, RecordingState, ViewerTarget, stream_check};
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
    /// Also record in this format beside `.rrd`, CSV and events: mcap, mat or parquet.
    #[arg(long, value_name = "mcap|mat|parquet", requires = "record", value_parser = super::run::parse_extra_format)]
    record_format: Option<contourlab::formats::ExtraFormat>,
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
        autostart: true,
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
        a.record.map(|dir| RecordTo {
            dir,
            also: a.record_format,
        }),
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
    report_recording(st.recording)
}

/// How a headless recording ended: its files, or the error (a non-zero exit) and what the
/// files kept.
pub(crate) fn report_recording(state: RecordingState) -> Result<()> {
    match state {
        RecordingState::Done { paths, summary } => out!(
            "recorded {} ticks to {} and {}{}",
            summary.ticks,
            paths.rrd_label(),
            paths.csv.display(),
            paths
                .extra
                .as_ref()
                .map(|p| format!(" and {}", p.display()))
                .unwrap_or_default()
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
            rig_axes: Vec::new(),
            rig_sampling: None,
            seeds: vec![1, 2, 3, 4],
            duration_s: 150.0,
        },
        cfg.setup,
    )
    .map_err(|e| anyhow::anyhow!(sim::report(&e)))?;
    Ok(SweepTask::start(sweep, None)?)
}

/// What `rt-check` was asked.
pub(crate) struct RtCheckArgs {
    pub(crate) seconds: f64,
    pub(crate) json: bool,
    pub(crate) sweep: bool,
    pub(crate) cpu: Option<usize>,
    pub(crate) cyclictest: bool,
}

/// What cyclictest measured: its histogram's 99th percentile and its maximum, µs.
#[derive(serde::Serialize)]
struct Cyclictest {
    command: String,
    p99_us: f64,
    max_us: f64,
    samples: u64,
}

/// Runs cyclictest for `seconds` (on `cpu` if given) and reads its histogram; `Err` says why
/// not (not installed, failed, nothing parsed).
fn run_cyclictest(seconds: f64, cpu: Option<usize>) -> Result<Cyclictest, String> {
    let secs = seconds.ceil().max(1.0) as u64;
    let mut args: Vec<String> = ["-m", "-p", "80", "-i", "1000", "-D"]
        .iter()
        .map(ToString::to_string)
        .collect();
    args.push(secs.to_string());
    args.extend(["-q", "-h", "20000"].iter().map(ToString::to_string));
    if let Some(c) = cpu {
        args.extend(["-a".to_string(), c.to_string()]);
    }
    let command = format!("cyclictest {}", args.join(" "));
    let out = std::process::Command::new("cyclictest")
        .args(&args)
        .output()
        .map_err(|e| format!("cannot run cyclictest ({e}); apt-get install rt-tests"))?;
    if !out.status.success() {
        return Err(format!(
            "{command} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    parse_cyclictest(&String::from_utf8_lossy(&out.stdout), command)
}

/// The histogram lines (`latency_us count`) and the overflow and maximum lines of cyclictest's
/// `-q -h` output.
fn parse_cyclictest(text: &str, command: String) -> Result<Cyclictest, String> {
    let mut hist: Vec<(u64, u64)> = Vec::new();
    let (mut overflows, mut max_us) = (0u64, None);
    for line in text.lines() {
        let mut it = line.split_whitespace();
        if let (Some(a), Some(b)) = (it.next(), it.next())
            && let (Ok(l), Ok(c)) = (a.parse::<u64>(), b.parse::<u64>())
        {
            hist.push((l, c));
        }
        if let Some(v) = line.strip_prefix("# Histogram Overflows:") {
            overflows = v.trim().parse().unwrap_or(0);
        }
        if let Some(v) = line.strip_prefix("# Max Latencies:") {
            max_us = v.trim().parse::<f64>().ok();
        }
    }
    let total: u64 = hist.iter().map(|h| h.1).sum::<u64>() + overflows;
    if total == 0 {
        return Err(format!("{command}: no histogram in its output"));
    }
    let rank = (0.99 * total as f64).ceil() as u64;
    let mut seen = 0;
    let mut p99 = None;
    for (l, c) in &hist {
        seen += c;
        if seen >= rank {
            p99 = Some(*l as f64);
            break;
        }
    }
    let max_us = max_us.unwrap_or(f64::NAN);
    Ok(Cyclictest {
        command,
        // Beyond the histogram's range: the maximum is the best bound known.
        p99_us: p99.unwrap_or(max_us),
        max_us,
        samples: total,
    })
}

pub(crate) fn rt_check_cmd(a: &RtCheckArgs) -> Result<()> {
    let seconds = a.seconds;
    let task = a.sweep.then(|| background_sweep(seconds)).transpose()?;
    let cfg = RtConfig {
        cpu: a.cpu,
        ..default_loop()?
    };
    let st = rt_check(cfg, seconds)?;
    if let (Some(c), None) = (a.cpu, st.cpu) {
        eprintln!(
            "warning: --cpu {c}: the loop could not be pinned (no such core, or not allowed)"
        );
    }
    let sweep_note = task.map(|t| {
        let (done, total) = t.progress();
        let priority = t.priority.get().copied().unwrap_or("?");
        t.cancel();
        (done, total, priority)
    });
    // After the loop (and the sweep) ended, so that the two do not compete.
    let cyclic = a.cyclictest.then(|| run_cyclictest(seconds, a.cpu));
    if a.json {
        let mut v = serde_json::to_value(st)?;
        if let Some(obj) = v.as_object_mut() {
            if let Some((done, total, priority)) = sweep_note {
                obj.insert(
                    "background_sweep".into(),
                    serde_json::json!({"runs_done": done, "runs": total, "priority": priority}),
                );
            }
            match &cyclic {
                Some(Ok(c)) => {
                    obj.insert("cyclictest".into(), serde_json::to_value(c)?);
                    obj.insert(
                        "lateness_p99_ratio".into(),
                        serde_json::json!(st.wake_lateness_p99_us / c.p99_us),
                    );
                }
                Some(Err(e)) => {
                    obj.insert("cyclictest".into(), serde_json::json!({ "error": e }));
                }
                None => {}
            }
        }
        out!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    out!(
        "1 kHz loop, {seconds} s, Table 3.2 P+DOB run, scheduler {}, memory {}, {}, sleeping with {}",
        st.scheduler,
        if st.memory_locked {
            "locked"
        } else {
            "not locked"
        },
        st.cpu
            .map_or("not pinned".to_string(), |c| format!("pinned to cpu {c}")),
        st.sleep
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
        "  overruns {}  missed ticks {}  telemetry drops {}  allocations in ticks {}  page faults {}",
        st.overruns,
        st.missed_ticks,
        st.telemetry_drops,
        st.tick_allocations
            .map_or_else(|| "not counted".to_string(), |n| n.to_string()),
        st.loop_page_faults
            .map_or_else(|| "not counted".to_string(), |n| n.to_string())
    )?;
    match &cyclic {
        Some(Ok(c)) => out!(
            "  cyclictest       p99 {:>6.0} µs  max {:>8.1} µs  ({}); p99 ratio {:.2}",
            c.p99_us,
            c.max_us,
            c.command,
            st.wake_lateness_p99_us / c.p99_us
        )?,
        Some(Err(e)) => out!("  cyclictest       not run: {e}")?,
        None => {}
    }
    Ok(())
}

pub(crate) fn bench_cmd(json: bool, repeats: u32) -> Result<()> {
    let b = sim::bench::bench(repeats as usize)?;
    if json {
        out!("{}", serde_json::to_string_pretty(&b)?)?;
        return Ok(());
    }
    out!(
        "150 s Table 3.2 P+DOB run ({} s simulated, {} substeps/tick where taken, median of {}):",
        b.simulated_s,
        b.substeps_per_tick,
        b.repeats
    )?;
    out!("  wall time        {:>10.1} ms", b.wall_s * 1e3)?;
    out!("  real-time factor {:>10.0} x", b.realtime_factor)?;
    out!("  control tick     {:>10.0} ns", b.tick_ns)?;
    out!("  plant step (1 ms){:>10.0} ns", b.plant_step_ns)?;
    out!(
        "  midpoint steps   {:>10.1} % of the plant steps",
        b.midpoint_share * 100.0
    )?;
    out!(
        "  contact queries  {:>10.1} % of the plant steps",
        b.contact_query_share * 100.0
    )?;
    out!(
        "  plant steps/s    {:>10.2} M (1 ms steps)",
        b.plant_steps_per_s * 1e-6
    )?;
    Ok(())
}

pub(crate) fn workpieces_cmd() -> Result<()> {
    for (name, _) in sim::WORKPIECES {
        let what = Workpiece::library_summary(name).unwrap_or("");
        out!("{name:20} {what}")?;
    }
    Ok(())
}

pub(crate) fn presets_cmd() -> Result<()> {
    for (name, _) in PRESETS {
        let c = RunConfig::preset(name)?;
        out!("{name:28} {}", c.meta.description)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_cyclictest;

    #[test]
    fn cyclictest_histogram_gives_p99_and_max() {
        let mut text = String::from("# /dev/cpu_dma_latency set to 0us\n# Histogram\n");
        // 990 samples at 20 µs, 9 at 40 µs, 1 at 900 µs: rank 990 is in the 20 µs bucket.
        text.push_str("000020 000990\n000040 000009\n000900 000001\n");
        text.push_str("# Total: 000001000\n# Max Latencies: 00900\n# Histogram Overflows: 00000\n");
        let c = parse_cyclictest(&text, "x".into()).unwrap();
        assert_eq!((c.p99_us, c.max_us, c.samples), (20.0, 900.0, 1000));
        // 980 of 990 samples at 20 µs: rank 981 is in the 40 µs bucket.
        let more = text.replace("000020 000990", "000020 000980");
        assert_eq!(parse_cyclictest(&more, "x".into()).unwrap().p99_us, 40.0);
        assert!(parse_cyclictest("# nothing\n", "x".into()).is_err());
    }
}
