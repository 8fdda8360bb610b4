//! `contourlab run`: one headless run, its metrics, and optionally every tick to CSV and `.rrd`
//! and every event to JSON Lines.

use super::{SetupArgs, SimArgs, out};
use anyhow::{Result, bail};
use contourlab::rerun_log::RrdSink;
use serde_json::json;
use sim::{CsvSink, EventsSink, Metrics, Recording, RunSetup, Tee};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct RunArgs {
    #[command(flatten)]
    setup: SetupArgs,
    #[command(flatten)]
    sim: SimArgs,
    /// Write every 1 ms sample of every signal to this CSV file (must not exist).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) of every tick to this file (must not exist).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Write every event of the run (started, phase, params, fault, end_of_contour, stopped,
    /// reset, bookmark) to this file, one JSON object per line (must not exist).
    #[arg(long, value_name = "FILE.jsonl")]
    events: Option<PathBuf>,
    /// Geometry rate of the recording, Hz (time series are always at 1 kHz).
    #[arg(long, default_value_t = 50.0)]
    geometry_hz: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run_cmd(a: RunArgs) -> Result<()> {
    let cfg = a.setup.config()?;
    let plant = a.sim.plant()?;
    let wp = a.setup.workpiece(&plant)?;
    let setup =
        RunSetup::new(cfg.params, plant, wp.clone(), a.sim.seed).with_faults(a.setup.fault_plan()?);
    // Every file is created (and checked) before anything runs.
    let csv = a.csv.as_deref().map(CsvSink::create).transpose()?;
    let events = a.events.as_deref().map(EventsSink::create).transpose()?;
    let rrd = match &a.save {
        Some(path) => Some(RrdSink::create(
            path,
            &format!("run-seed-{}", a.sim.seed),
            &wp,
            &plant,
            a.geometry_hz,
        )?),
        None => None,
    };
    let any = csv.is_some() || rrd.is_some() || events.is_some();
    let mut recording = any.then(|| Recording::new(Tee(Tee(csv, events), rrd)));
    let out = setup.run(a.sim.duration, contourlab::interrupted, |s, e| {
        if let Some(r) = recording.as_mut() {
            r.push(s, e);
        }
    });
    if let Some(r) = recording.as_mut() {
        r.metrics(out.stop_time_s.unwrap_or(out.end_time_s), &out.metrics);
    }
    let rrd_parts = recording
        .as_ref()
        .and_then(|r| r.sink().1.as_ref())
        .map_or(1, RrdSink::part_count);
    let events_written = recording
        .as_ref()
        .and_then(|r| r.sink().0.1.as_ref())
        .map_or(0, EventsSink::written);
    if let Some(r) = recording
        && let Err((e, kept)) = r.finish()
    {
        bail!(
            "{}; the {} ticks before it are in the file",
            sim::report(&e),
            kept.ticks
        );
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "label": cfg.meta.label, "workpiece": wp.name, "seed": a.sim.seed,
                "ticks": out.ticks, "params": setup.params, "metrics": out.metrics,
                "faults": setup.faults.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
                "monitor": {
                    "spikes_rejected": out.monitor.spikes_rejected,
                    "missed_ticks": out.monitor.missed_ticks,
                    "stale_force_ticks": out.monitor.stale_force_ticks,
                },
            }))?
        )?;
        return Ok(());
    }
    out!(
        "{} on {} (seed {}, {:.3} s simulated)",
        cfg.meta.label,
        wp.name,
        a.sim.seed,
        out.ticks as f64 * 1e-3
    )?;
    print_metrics(&out.metrics)?;
    if !setup.faults.is_empty() {
        let faults: Vec<String> = setup.faults.iter().map(|f| f.to_string()).collect();
        let m = out.monitor;
        out!(
            "faults injected: {}; the monitor rejected {} force readings, counted {} missed \
             ticks and {} ticks on a held force reading",
            faults.join(", "),
            m.spikes_rejected,
            m.missed_ticks,
            m.stale_force_ticks
        )?;
    }
    if let Some(p) = &a.csv {
        out!("wrote {} samples to {}", out.ticks, p.display())?;
    }
    if let Some(p) = &a.events {
        out!("wrote {events_written} events to {}", p.display())?;
    }
    if let Some(p) = &a.save {
        out!(
            "wrote a Rerun recording of {} ticks to {}",
            out.ticks,
            contourlab::rerun_log::parts_label(p, rrd_parts)
        )?;
    }
    if contourlab::interrupted() {
        out!(
            "interrupted (Ctrl+C) after {} ticks; the files hold every tick run",
            out.ticks
        )?;
    }
    Ok(())
}

/// One line per metric of the table: key, value (3 decimals) and unit.
pub(crate) fn print_metrics(m: &Metrics) -> Result<()> {
    for (spec, v) in m.values() {
        out!("  {:34} {v} {}", spec.key, spec.unit)?;
    }
    Ok(())
}
