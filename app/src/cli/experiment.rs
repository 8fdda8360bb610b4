//! `contourlab experiment`: the five experiment sets of Section 3.3.

use super::{SimArgs, out};
use anyhow::{Result, bail};
use contourlab::figures::{self, Trace};
use contourlab::rerun_log::RrdSink;
use serde_json::json;
use sim::experiments::{self, EXPERIMENTS};
use sim::{Tee, Workpiece, sink};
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
    /// Write the experiment's figures into this folder (`<id>.png` and `<id>.svg`): the panels
    /// of the thesis's figures, variants overlaid.
    #[arg(long)]
    plot: Option<PathBuf>,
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
    // With --save and --plot, every file is checked before anything runs.
    let figures = figures::figures_of(exp.id);
    if let Some(dir) = &a.plot {
        sink::check_folder(dir)?;
        for ext in ["png", "svg"] {
            sink::check_new_file(&dir.join(format!("{}.{ext}", exp.id)))?;
        }
    }
    if let Some(dir) = &a.save {
        sink::check_folder(dir)?;
        for v in &variants {
            sink::check_new_file(&dir.join(format!("{}.rrd", v.preset)))?;
        }
    }
    let mut sinks = Vec::with_capacity(variants.len());
    for v in &variants {
        let rrd = match &a.save {
            Some(dir) => {
                let id = format!("{}-{}-seed-{}", exp.id, v.preset, a.sim.seed);
                let path = dir.join(format!("{}.rrd", v.preset));
                Some(RrdSink::create(
                    &path,
                    &id,
                    &wp,
                    &plant,
                    &v.config.params,
                    50.0,
                )?)
            }
            None => None,
        };
        let trace = a.plot.as_ref().map(|_| Trace::new(&v.config.meta.label));
        sinks.push((rrd.is_some() || trace.is_some()).then_some(Tee(rrd, trace)));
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
    if let (Some(dir), Some(set)) = (&a.plot, &figures) {
        let traces: Vec<Trace> = runs
            .iter()
            .filter_map(|r| r.sink.as_ref().and_then(|Tee(_, t)| t.clone()))
            .collect();
        let title = format!(
            "Section {}: {} (seed {})",
            exp.section, exp.title, a.sim.seed
        );
        for p in figures::write(dir, exp.id, &title, set, &traces, &wp)? {
            if !a.json {
                out!("wrote {}", p.display())?;
            }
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
