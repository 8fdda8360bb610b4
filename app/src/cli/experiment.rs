//! `contourlab experiment`: the five experiment sets of Section 3.3.

use super::{SimArgs, out};
use anyhow::{Result, bail};
use contourlab::rerun_log::RrdSink;
use serde_json::json;
use sim::experiments::{self, EXPERIMENTS};
use sim::{Workpiece, sink};
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args)]
pub(crate) struct ExperimentArgs {
    /// `list`, or an experiment id: cutoff, dob-gain, learning-rate, controllers, force-speed.
    id: String,
    #[command(flatten)]
    sim: SimArgs,
    /// Write one Rerun recording per variant into this folder (`<preset>.rrd`).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub(crate) fn experiment_cmd(a: ExperimentArgs) -> Result<()> {
    if a.id == "list" {
        for e in EXPERIMENTS {
            out!("{:14} {}  {}", e.id, e.section, e.title)?;
        }
        return Ok(());
    }
    let Some(exp) = experiments::find(&a.id) else {
        bail!(
            "unknown experiment {:?}; the experiments are: list, {}",
            a.id,
            EXPERIMENTS
                .iter()
                .map(|e| e.id)
                .collect::<Vec<_>>()
                .join(", ")
        );
    };
    let wp = Arc::new(Workpiece::thesis()?.clone());
    let plant = a.sim.plant()?;
    let variants = experiments::variants(exp, plant, &wp, a.sim.seed)?;
    // With --save, every file is checked before anything runs.
    let mut sinks = Vec::with_capacity(variants.len());
    if let Some(dir) = &a.save {
        sink::check_folder(dir)?;
        for v in &variants {
            sink::check_new_file(&dir.join(format!("{}.rrd", v.preset)))?;
        }
        for v in &variants {
            let id = format!("{}-{}-seed-{}", exp.id, v.preset, a.sim.seed);
            let path = dir.join(format!("{}.rrd", v.preset));
            sinks.push(Some(RrdSink::create(&path, &id, &wp, &plant, 50.0)?));
        }
    } else {
        sinks.resize_with(variants.len(), || None);
    }
    let cancelled = contourlab::interrupted;
    let runs = experiments::run_variants(&variants, a.sim.duration, sinks, &cancelled)?;
    for (run, v) in runs.iter().zip(&variants) {
        if let Some(Err((e, kept))) = &run.recording {
            bail!(
                "{}: {}; the {} ticks before it are in the file",
                v.preset,
                sim::report(e),
                kept.ticks
            );
        }
    }
    if a.json {
        let runs: Vec<_> = runs
            .iter()
            .map(|r| {
                let r = &r.result;
                json!({"label": r.label, "preset": r.preset, "params": r.params, "metrics": r.metrics})
            })
            .collect();
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({"experiment": exp.id, "runs": runs}))?
        )?;
        return Ok(());
    }
    out!("Section {}: {}", exp.section, exp.title)?;
    out!("thesis reports: {}", exp.reported)?;
    let mut header = format!("{:32}", "metric");
    for r in &runs {
        header.push_str(&format!(" {:>24}", r.result.label));
    }
    out!("{header}")?;
    let vals: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| serde_json::to_value(&r.result.metrics))
        .collect::<Result<_, _>>()?;
    if let Some(keys) = vals.first().and_then(|v| v.as_object()) {
        for k in keys.keys() {
            let mut line = format!("{k:32}");
            for v in &vals {
                let x = &v[k];
                let s = match x.as_f64() {
                    Some(f) => format!("{f:.3}"),
                    None => x.to_string(),
                };
                line.push_str(&format!(" {s:>24}"));
            }
            out!("{line}")?;
        }
    }
    Ok(())
}
