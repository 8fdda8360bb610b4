//! `contourlab sweep`: a grid of one or two parameters times seeds, every point a whole headless
//! run, in parallel on every core; a table, JSON or CSV. `sweep merge` joins shard reports.

use super::calibrate::{SeedList, parse_seeds};
use super::{out, parse_duration};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use sim::sweep::{
    Axis, Shard, Sweep, SweepHeader, SweepReport, SweepRun, SweepSpec, merge, spread,
};
use sim::{PlantParams, RunSetup};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Metrics in the table when `--metric` is not given.
const DEFAULT_TABLE_METRICS: [&str; 4] = [
    "rms_tangent_velocity_error_mm_s",
    "rms_force_error_n",
    "velocity_overshoot_mm_s",
    "torque_chatter_nm",
];

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// A parameter and its values, PATH=FROM:TO:COUNT (`velocity.k_v=5:20:4`: 5, 10, 15, 20);
    /// once for a line, twice for a grid. PATH is the key of a parameter file
    /// (`contourlab params`).
    #[arg(long = "param", value_name = "PATH=FROM:TO:COUNT", required = true, value_parser = parse_axis)]
    axes: Vec<Axis>,
    /// The parameter set the other parameters come from, and the workpiece.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// A rig file replacing the shipped assets/rig.toml.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Seeds every point runs on: a range `1-4` or a list `1,3,5`.
    #[arg(long, default_value = "1-4", value_parser = parse_seeds)]
    seeds: SeedList,
    /// Simulated duration of each run, s.
    #[arg(long, default_value_t = 150.0, value_parser = parse_duration, allow_negative_numbers = true)]
    duration: f64,
    /// Threads for the runs (default: every core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Run only the runs numbered K-1 modulo N (1 <= K <= N), to spread a sweep over machines;
    /// join the JSON reports with `contourlab sweep merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    shard: Option<Shard>,
    #[command(flatten)]
    output: OutputArgs,
}

/// How a sweep (or a merge) is reported.
#[derive(clap::Args)]
struct OutputArgs {
    /// Print one JSON object: {"sweep": {...}, "wall_s", "runs": [{"index", "params", "seed",
    /// "metrics"}]}.
    #[arg(long)]
    json: bool,
    /// Also write one row per run to this CSV file (must not exist).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// A metric in the table (repeatable; default: the RMS tangent velocity and force errors,
    /// the overshoot and the chatter). Keys as in `contourlab run --json`.
    #[arg(long = "metric", value_name = "KEY", value_parser = parse_metric)]
    metrics: Vec<String>,
}

#[derive(clap::Subcommand)]
enum SweepCommand {
    /// Joins the JSON reports of the shards of one sweep into the report of the whole sweep.
    Merge {
        /// The shards' JSON reports (`contourlab sweep --shard K/N --json > shard-K.json`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        output: OutputArgs,
    },
}

fn parse_axis(s: &str) -> Result<Axis, String> {
    Axis::parse(s).map_err(|e| sim::report(&e))
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

fn parse_metric(s: &str) -> Result<String, String> {
    let names: Vec<&str> = sim::metrics::numeric_metric_keys().collect();
    if names.contains(&s) {
        Ok(s.to_string())
    } else {
        Err(format!(
            "{s:?} is not a numeric metric; one of: {}",
            names.join(", ")
        ))
    }
}

pub(crate) fn sweep_cmd(a: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge { files, output }) = a.command {
        return merge_cmd(&files, &output);
    }
    let cfg = a.setup.config()?;
    let plant = match &a.rig {
        Some(p) => PlantParams::load(p)?,
        None => PlantParams::shipped()?,
    };
    let wp = a.setup.workpiece(&plant)?;
    let spec = SweepSpec {
        axes: a.axes,
        seeds: a.seeds.0,
        duration_s: a.duration,
    };
    let base = RunSetup::new(cfg.params, plant, wp, 1).with_faults(a.setup.fault_plan()?);
    let sweep = Sweep::new(spec, base).map_err(|e| anyhow::anyhow!(sim::report(&e)))?;
    if let Some(p) = &a.output.csv {
        sim::sink::check_new_file(p)?;
    }
    let jobs = sweep.jobs(a.shard);
    let mut pool = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("sweep-{i}"));
    if let Some(j) = a.jobs {
        pool = pool.num_threads(j as usize);
    }
    let pool = pool.build().context("cannot start the sweep threads")?;
    let threads = pool.current_num_threads();
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs  eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let done = AtomicU64::new(0);
    let on_done = || {
        bar.set_position(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    let started = std::time::Instant::now();
    let runs = pool.install(|| sweep.run(&jobs, &contourlab::interrupted, &on_done));
    let wall_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let report = SweepReport {
        sweep: SweepHeader::new(&sweep, &cfg.meta.label, a.shard),
        wall_s,
        runs,
    };
    write_report(&report, &a.output)?;
    if !a.output.json {
        out!(
            "{} runs in {wall_s:.2} s on {threads} threads ({:.1} runs/s){}",
            report.runs.len(),
            report.runs.len() as f64 / wall_s.max(1e-9),
            a.shard.map_or(String::new(), |s| format!(
                "; shard {s} of {} runs",
                report.sweep.total_runs
            ))
        )?;
    }
    if report.runs.len() < jobs.len() {
        bail!(
            "interrupted (Ctrl+C): {} of {} runs done; the output holds those",
            report.runs.len(),
            jobs.len()
        );
    }
    Ok(())
}

fn merge_cmd(files: &[PathBuf], output: &OutputArgs) -> Result<()> {
    let parts = files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("{}: cannot read", p.display()))?;
            let report: SweepReport = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{}: not a sweep report (`contourlab sweep ... --json`)",
                    p.display()
                )
            })?;
            Ok((p.display().to_string(), report))
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(p) = &output.csv {
        sim::sink::check_new_file(p)?;
    }
    let merged = merge(&parts).map_err(|e| anyhow::anyhow!(e))?;
    write_report(&merged, output)
}

/// The report as JSON or a table on stdout, and the CSV file if asked.
fn write_report(report: &SweepReport, output: &OutputArgs) -> Result<()> {
    if let Some(p) = &output.csv {
        write_csv(p, report)?;
    }
    if output.json {
        out!("{}", serde_json::to_string_pretty(report)?)?;
        return Ok(());
    }
    print_table(report, &output.metrics)?;
    if let Some(p) = &output.csv {
        out!("wrote {} runs to {}", report.runs.len(), p.display())?;
    }
    Ok(())
}

/// The swept parameters' paths.
fn axis_paths(report: &SweepReport) -> Vec<&str> {
    report
        .sweep
        .spec
        .axes
        .iter()
        .map(|a| a.path.as_str())
        .collect()
}

/// One row per grid point: the values, then each metric's mean and [min, max] over the seeds,
/// and how many runs reached the end of the contour.
fn print_table(report: &SweepReport, metrics: &[String]) -> Result<()> {
    let metrics: Vec<&str> = if metrics.is_empty() {
        DEFAULT_TABLE_METRICS.to_vec()
    } else {
        metrics.iter().map(String::as_str).collect()
    };
    let axes = axis_paths(report);
    let mut points: Vec<&BTreeMap<String, f64>> = Vec::new();
    for r in &report.runs {
        if !points.contains(&&r.params) {
            points.push(&r.params);
        }
    }
    let mut rows: Vec<Vec<String>> = vec![
        axes.iter()
            .map(|a| (*a).to_string())
            .chain(metrics.iter().map(|m| format!("{m} mean [min, max]")))
            .chain(["end reached".to_string()])
            .collect(),
    ];
    for p in points {
        let mut row: Vec<String> = axes
            .iter()
            .map(|a| p.get(*a).map_or("?".into(), |v| format!("{v}")))
            .collect();
        for m in &metrics {
            row.push(match spread(&report.runs, p, m) {
                Some(s) => format!("{:.3} [{:.3}, {:.3}]", s.mean, s.min, s.max),
                None => "-".into(),
            });
        }
        let of_point: Vec<&SweepRun> = report.runs.iter().filter(|r| &r.params == p).collect();
        let ended = of_point.iter().filter(|r| r.metrics.end_reached).count();
        row.push(format!("{ended}/{}", of_point.len()));
        rows.push(row);
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for r in &rows {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:<w$}"))
            .collect();
        out!("{}", line.join("  ").trim_end())?;
    }
    let stops: BTreeMap<&str, usize> = report
        .runs
        .iter()
        .filter_map(|r| r.metrics.safety_stop.as_deref())
        .fold(BTreeMap::new(), |mut m, s| {
            *m.entry(s).or_default() += 1;
            m
        });
    for (stop, n) in stops {
        out!("safety stop in {n} runs: {stop}")?;
    }
    Ok(())
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One row per run: number, the axes' values, the seed, every metric (empty when absent).
fn write_csv(path: &Path, report: &SweepReport) -> Result<()> {
    let axes = axis_paths(report);
    let mut text = String::new();
    let mut keys: Vec<String> = Vec::new();
    for (i, r) in report.runs.iter().enumerate() {
        let v = serde_json::to_value(&r.metrics)?;
        let obj = v.as_object().context("metrics are an object")?;
        if i == 0 {
            keys = obj.keys().cloned().collect();
            let header: Vec<String> = ["index"]
                .iter()
                .chain(axes.iter())
                .chain(["seed"].iter())
                .map(|s| (*s).to_string())
                .chain(keys.iter().cloned())
                .collect();
            text.push_str(&header.join(","));
            text.push('\n');
        }
        let mut row = vec![r.index.to_string()];
        row.extend(
            axes.iter()
                .map(|a| r.params.get(*a).map_or(String::new(), |v| format!("{v}"))),
        );
        row.push(r.seed.to_string());
        for k in &keys {
            row.push(match obj.get(k) {
                None | Some(serde_json::Value::Null) => String::new(),
                Some(serde_json::Value::String(s)) => csv_field(s),
                Some(x) => x.to_string(),
            });
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    let mut f = sim::sink::create_new(path)?;
    f.write_all(text.as_bytes())
        .with_context(|| format!("{}: write failed", path.display()))?;
    Ok(())
}
