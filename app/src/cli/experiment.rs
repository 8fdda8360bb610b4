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
    /// `list`, or an experiment id: cutoff, dob-gain, learning-rate, controllers, force-speed,
    /// or beyond (the thesis's fixed gains against tuned gains and the adaptive options;
    /// docs/beyond.md).
    id: String,
    /// beyond: a workpiece to run on, a file or a shipped name (repeatable; default: every
    /// shipped piece).
    #[arg(long)]
    workpiece: Vec<PathBuf>,
    /// beyond: the seeds, a range `1-4` or a list `1,3,5`.
    #[arg(long, default_value = "1-4", value_parser = super::calibrate::parse_seeds)]
    seeds: super::calibrate::SeedList,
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
        out!(
            "{:14} 4.1    fixed thesis gains vs tuned gains vs the adaptive options (future work)",
            "beyond"
        )?;
        return Ok(());
    }
    if a.id == "beyond" {
        return beyond_cmd(a);
    }
    let Some(exp) = experiments::find(&a.id) else {
        bail!(
            "unknown experiment {:?}; the experiments are: list, {}",
            a.id,
            EXPERIMENTS
                .iter()
                .map(|e| e.id)
                .chain(["beyond"])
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

/// `experiment beyond`: every variant × operating point × workpiece × seed, the table of means
/// against the thesis's fixed gains, and with `--plot` its figure.
fn beyond_cmd(a: ExperimentArgs) -> Result<()> {
    use sim::beyond::{self, COMPARED, OPERATING_POINTS};
    let plant = a.sim.plant()?;
    let workpieces: Vec<Arc<Workpiece>> = if a.workpiece.is_empty() {
        let (max, min) = plant.workpiece_reach_m();
        sim::WORKPIECES
            .iter()
            .map(|(name, _)| match Workpiece::shipped(name, max, min) {
                Some(Ok(w)) => Ok(Arc::new(w)),
                Some(Err(e)) => Err(anyhow::anyhow!(sim::report(&e))),
                None => Err(anyhow::anyhow!("{name}: not shipped")),
            })
            .collect::<Result<_>>()?
    } else {
        a.workpiece
            .iter()
            .map(|p| super::load_workpiece(Some(p), &plant))
            .collect::<Result<_>>()?
    };
    if let Some(dir) = &a.plot {
        sink::check_folder(dir)?;
        for ext in ["png", "svg"] {
            sink::check_new_file(&dir.join(format!("beyond.{ext}")))?;
        }
    }
    let variants = beyond::variants()?;
    let seeds = a.seeds.0.clone();
    let total = variants.len() * OPERATING_POINTS.len() * workpieces.len() * seeds.len();
    let bar = if a.json {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(total as u64)
    };
    let started = std::time::Instant::now();
    let runs = beyond::run_grid(
        &variants,
        &OPERATING_POINTS,
        plant,
        &workpieces,
        &seeds,
        a.sim.duration,
        &contourlab::interrupted,
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let Some(runs) = runs else {
        bail!("interrupted (Ctrl+C): no table, the grid was not complete");
    };
    let cells = beyond::summarise(&variants, &runs, &OPERATING_POINTS);
    if let Some(dir) = &a.plot {
        for p in figures::write_beyond(dir, &cells)? {
            if !a.json {
                out!("wrote {}", p.display())?;
            }
        }
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "experiment": "beyond", "metrics": COMPARED, "cells": cells, "runs": runs,
                "workpieces": workpieces.iter().map(|w| w.name.clone()).collect::<Vec<_>>(),
                "seeds": seeds, "wall_s": started.elapsed().as_secs_f64(),
            }))?
        )?;
        return Ok(());
    }
    out!(
        "Beyond the thesis: {} runs ({} variants x {} operating points x {} workpieces x seeds {:?}) in {:.1} s",
        runs.len(),
        variants.len(),
        OPERATING_POINTS.len(),
        workpieces.len(),
        seeds,
        started.elapsed().as_secs_f64()
    )?;
    out!(
        "means over the workpieces and seeds; in brackets the change against the thesis's fixed gains"
    )?;
    let short = [
        "RMS t·v-v_c mm/s",
        "RMS force N",
        "contact loss s",
        "chatter N m",
        "shape mm",
    ];
    for &(f_c, v_c) in &OPERATING_POINTS {
        out!("\nf_c {f_c} N, v_c {v_c} mm/s")?;
        let mut header = format!("{:22} {:>6} {:>6}", "variant", "stops", "!end");
        for h in short {
            header.push_str(&format!(" {h:>18}"));
        }
        out!("{header}")?;
        for c in cells.iter().filter(|c| c.f_c_n == f_c && c.v_c_mm_s == v_c) {
            let mut line = format!("{:22} {:>6} {:>6}", c.variant, c.safety_stops, c.not_ended);
            for (m, d) in c.means.iter().zip(&c.change_pct) {
                line.push_str(&format!(" {:>18}", format!("{m:.3} ({d:+.0}%)")));
            }
            out!("{line}")?;
        }
    }
    Ok(())
}
