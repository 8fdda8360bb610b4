//! `contourlab sweep`: a grid of one or two parameters, times rigs (a grid of rig values and
//! Monte Carlo draws of them), times seeds, every point a whole headless run, in parallel on
//! every core; a table, JSON, CSV or Parquet. `sweep merge` joins shard reports; `--slurm DIR`
//! runs the shards as a Slurm job array ([`super::slurm`]).

use super::calibrate::{SeedList, parse_seeds};
use super::{out, parse_duration};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use sim::sweep::{
    Axis, Engine, EngineKind, RigAxis, RigDraw, RigSampling, Shard, Sweep, SweepHeader,
    SweepReport, SweepRun, SweepSpec, merge,
};
use sim::{PlantParams, RunSetup};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// Metrics in the table when `--metric` is not given.
mod run_table;
use run_table::RunTable;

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
    #[arg(long = "param", value_name = "PATH=FROM:TO:COUNT",
          required_unless_present_any = ["rig_axes", "rig_draws"], value_parser = parse_axis)]
    axes: Vec<Axis>,
    #[command(flatten)]
    rig_vary: RigVaryArgs,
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
    /// join the JSON reports with `contourlab sweep merge`. `--shard auto`: K and N from a Slurm array
    /// task (`SLURM_ARRAY_TASK_ID` is K, tasks numbered 1 to N; N from --shard-count or
    /// `SLURM_ARRAY_TASK_COUNT`) or a Kubernetes Indexed Job (K = `JOB_COMPLETION_INDEX` + 1,
    /// N from --shard-count).
    #[arg(long, value_name = "K/N", value_parser = parse_shard_arg)]
    shard: Option<ShardArg>,
    /// N for `--shard auto`.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    shard_count: Option<u32>,
    #[command(flatten)]
    slurm: super::slurm::SlurmArgs,
    #[command(flatten)]
    output: OutputArgs,
}

/// The rig as an axis: a grid of rig values and draws of them (sweep and tune).
#[derive(clap::Args)]
pub(crate) struct RigVaryArgs {
    /// A number of the rig file and its values, PATH=FROM:TO:COUNT
    /// (`contact.stiffness_n_m=1e5:4e5:4`; arrays by index: `friction.coulomb_nm.1`); up to
    /// two. Every point (candidate) runs on every rig.
    #[arg(long = "rig-param", value_name = "PATH=FROM:TO:COUNT", value_parser = parse_rig_axis)]
    pub(crate) rig_axes: Vec<RigAxis>,
    /// A number of the rig file drawn at random for each of `--rig-samples` rigs:
    /// PATH=uniform:LOW:HIGH or PATH=normal:MEAN:SD (repeatable, each drawn independently).
    #[arg(long = "rig-sample", value_name = "PATH=DIST:A:B", value_parser = parse_rig_draw)]
    pub(crate) rig_draws: Vec<RigDraw>,
    /// How many rigs are drawn (default 8 with --rig-sample).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub(crate) rig_samples: Option<u32>,
    /// Seed of the rig draws (the runs' sensor noise has --seeds).
    #[arg(long, value_name = "SEED", default_value_t = 1)]
    pub(crate) rig_seed: u64,
}

impl RigVaryArgs {
    /// The draws: `--rig-sample`s, else `fallback` (tune's rig-uncertainty file) when
    /// `--rig-samples` is given; `None` without either.
    pub(crate) fn sampling(
        &self,
        fallback: Option<&dyn Fn() -> Result<Vec<RigDraw>>>,
    ) -> Result<Option<RigSampling>> {
        let draws = if !self.rig_draws.is_empty() {
            self.rig_draws.clone()
        } else if self.rig_samples.is_some() {
            match fallback {
                Some(f) => f()?,
                None => {
                    bail!("--rig-samples N draws the rig values given by --rig-sample: give one")
                }
            }
        } else {
            return Ok(None);
        };
        Ok(Some(RigSampling {
            draws,
            count: self.rig_samples.unwrap_or(8) as usize,
            seed: self.rig_seed,
        }))
    }
}

/// `--shard K/N` or `--shard auto`.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ShardArg {
    /// This shard.
    Fixed(Shard),
    /// From the environment of an array task.
    Auto,
}

fn parse_shard_arg(s: &str) -> Result<ShardArg, String> {
    if s == "auto" {
        Ok(ShardArg::Auto)
    } else {
        parse_shard(s).map(ShardArg::Fixed)
    }
}

fn env_number(name: &str) -> Result<Option<u64>> {
    match std::env::var(name) {
        Err(_) => Ok(None),
        Ok(v) => v
            .trim()
            .parse()
            .map(Some)
            .with_context(|| format!("{name}={v:?}: not a whole number")),
    }
}

/// The machine's host name (`SLURMD_NODENAME` inside Slurm).
pub(crate) fn host_name() -> String {
    if let Ok(n) = std::env::var("SLURMD_NODENAME") {
        return n;
    }
    gethostname::gethostname().to_string_lossy().into_owned()
}

/// Where this process runs: a Slurm task or job, a Kubernetes Indexed Job's pod, or this
/// machine.
pub(crate) fn this_engine() -> Engine {
    let var = |n: &str| std::env::var(n).ok();
    let host = host_name();
    if let Some(task) = var("SLURM_ARRAY_TASK_ID") {
        return Engine {
            kind: EngineKind::Slurm,
            job_id: var("SLURM_ARRAY_JOB_ID").or_else(|| var("SLURM_JOB_ID")),
            array_task_id: task.trim().parse().ok(),
            host,
        };
    }
    if let Some(job) = var("SLURM_JOB_ID") {
        return Engine {
            kind: EngineKind::Slurm,
            job_id: Some(job),
            array_task_id: None,
            host,
        };
    }
    if let Some(index) = var("JOB_COMPLETION_INDEX") {
        return Engine {
            kind: EngineKind::Kubernetes,
            job_id: var("JOB_NAME"),
            array_task_id: index.trim().parse().ok(),
            host,
        };
    }
    Engine {
        kind: EngineKind::Local,
        job_id: None,
        array_task_id: None,
        host,
    }
}

/// The CPUs Slurm gave this job (`SLURM_CPUS_PER_TASK`, else `SLURM_JOB_CPUS_PER_NODE`), so
/// that a task without `--jobs` runs as many threads as it was given cores.
fn slurm_cpus() -> Option<usize> {
    ["SLURM_CPUS_PER_TASK", "SLURM_JOB_CPUS_PER_NODE"]
        .iter()
        .find_map(|n| {
            let v = std::env::var(n).ok()?;
            let digits: String = v.chars().take_while(char::is_ascii_digit).collect();
            digits.parse().ok().filter(|c| *c > 0)
        })
}

/// The shard `--shard auto` stands for, from the array task's environment.
fn auto_shard(count: Option<u32>) -> Result<Shard> {
    let count = count.map(|c| c as usize);
    let (k, n, from) = if let Some(id) = env_number("SLURM_ARRAY_TASK_ID")? {
        let n = match count {
            Some(n) => n,
            None => {
                // Without --shard-count the array must be the whole sweep, 1 to N.
                let (tasks, min, max) = (
                    env_number("SLURM_ARRAY_TASK_COUNT")?,
                    env_number("SLURM_ARRAY_TASK_MIN")?,
                    env_number("SLURM_ARRAY_TASK_MAX")?,
                );
                match (tasks, min, max) {
                    (Some(t), Some(1), Some(m)) if t == m => m as usize,
                    (Some(t), None, None) => t as usize,
                    _ => bail!(
                        "--shard auto: the array is not the tasks 1 to N (SLURM_ARRAY_TASK_MIN, \
                         _MAX and _COUNT say otherwise); give --shard-count N"
                    ),
                }
            }
        };
        (id as usize, n, "SLURM_ARRAY_TASK_ID")
    } else if let Some(index) = env_number("JOB_COMPLETION_INDEX")? {
        let n = count.context(
            "--shard auto in a Kubernetes Indexed Job needs --shard-count N (the job's \
             completions)",
        )?;
        (index as usize + 1, n, "JOB_COMPLETION_INDEX + 1")
    } else {
        bail!(
            "--shard auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set (it \
             takes the shard from a Slurm array task or a Kubernetes Indexed Job; elsewhere give \
             --shard K/N)"
        );
    };
    if k == 0 || k > n {
        bail!(
            "--shard auto: {from} gives shard {k}, but shards are numbered 1 to {n} (submit \
             the array as --array=1-{n})"
        );
    }
    Ok(Shard { k, n })
}

/// How a sweep (or a merge) is reported.
#[derive(clap::Args)]
pub(crate) struct OutputArgs {
    /// Print one JSON object: {"sweep": {...}, "engine": {"kind", "job_id", "array_task_id",
    /// "host"}, "wall_s", "runs": [{"index", "params", "rig", "rig_sample", "seed", "metrics"}]}
    /// (a merge adds "shards": each shard's file, engine, wall_s and runs).
    #[arg(long)]
    json: bool,
    /// Also write one row per run to this CSV file (must not exist).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also write one row per run to this Parquet file (must not exist): the CSV's columns,
    /// values as doubles (index, seed and rig draw as integers, flags as booleans, text as
    /// strings), units in the fields' metadata.
    #[arg(long)]
    parquet: Option<PathBuf>,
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

fn parse_rig_axis(s: &str) -> Result<RigAxis, String> {
    RigAxis::parse(s).map_err(|e| sim::report(&e))
}

fn parse_rig_draw(s: &str) -> Result<RigDraw, String> {
    RigDraw::parse(s).map_err(|e| sim::report(&e))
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
    let rig_sampling = a.rig_vary.sampling(None)?;
    let spec = SweepSpec {
        axes: a.axes.clone(),
        rig_axes: a.rig_vary.rig_axes.clone(),
        rig_sampling,
        seeds: a.seeds.0.clone(),
        duration_s: a.duration,
    };
    let base = RunSetup::new(cfg.params, plant, wp, 1).with_faults(a.setup.fault_plan()?);
    let sweep = Sweep::new(spec, base).map_err(|e| anyhow::anyhow!(sim::report(&e)))?;
    a.output.check_new_files()?;
    if a.slurm.dir.is_some() {
        if a.shard.is_some() || a.shard_count.is_some() {
            bail!("--slurm cuts the sweep into shards itself: leave out --shard and --shard-count");
        }
        if !a.slurm.waits()
            && (a.output.csv.is_some()
                || a.output.parquet.is_some()
                || !a.output.metrics.is_empty())
        {
            bail!(
                "--csv, --parquet and --metric show the merged report: with --slurm they need \
                 --wait (or run `sweep merge DIR/shard-*.json` with them later)"
            );
        }
        let header = SweepHeader::new(&sweep, &cfg.meta.label, None);
        return super::slurm::submit(&a.slurm, &header, a.output.json, |report| {
            write_report(report, &a.output)
        });
    }
    let shard = match a.shard {
        None => None,
        Some(ShardArg::Fixed(s)) => Some(s),
        Some(ShardArg::Auto) => Some(auto_shard(a.shard_count)?),
    };
    if a.shard_count.is_some() && !matches!(a.shard, Some(ShardArg::Auto)) {
        bail!("--shard-count goes with --shard auto");
    }
    let jobs = sweep.jobs(shard);
    let mut pool = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("sweep-{i}"));
    if let Some(j) = a.jobs.map(|j| j as usize).or_else(slurm_cpus) {
        pool = pool.num_threads(j);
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
        sweep: SweepHeader::new(&sweep, &cfg.meta.label, shard),
        engine: this_engine(),
        wall_s,
        shards: Vec::new(),
        runs,
    };
    write_report(&report, &a.output)?;
    if !a.output.json {
        out!(
            "{} runs in {wall_s:.2} s on {threads} threads ({:.1} runs/s){}",
            report.runs.len(),
            report.runs.len() as f64 / wall_s.max(1e-9),
            shard.map_or(String::new(), |s| format!(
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
    output.check_new_files()?;
    let merged = merge(&parts, this_engine()).map_err(|e| anyhow::anyhow!(e))?;
    write_report(&merged, output)
}

impl OutputArgs {
    /// The CSV and Parquet files asked for do not exist yet.
    fn check_new_files(&self) -> Result<()> {
        for p in [&self.csv, &self.parquet].into_iter().flatten() {
            sim::sink::check_new_file(p)?;
        }
        Ok(())
    }
}

/// The report as JSON or a table on stdout, and the CSV and Parquet files if asked.
pub(crate) fn write_report(report: &SweepReport, output: &OutputArgs) -> Result<()> {
    if output.csv.is_some() || output.parquet.is_some() {
        let table = RunTable::of(report)?;
        if let Some(p) = &output.csv {
            table.write_csv(p)?;
        }
        if let Some(p) = &output.parquet {
            table.write_parquet(p)?;
        }
    }
    if output.json {
        out!("{}", serde_json::to_string_pretty(report)?)?;
        return Ok(());
    }
    print_table(report, &output.metrics)?;
    for p in [&output.csv, &output.parquet].into_iter().flatten() {
        out!("wrote {} runs to {}", report.runs.len(), p.display())?;
    }
    Ok(())
}

/// The swept parameters' paths, then the rig's varied paths, then its drawn paths.
fn axis_paths(report: &SweepReport) -> (Vec<&str>, Vec<&str>) {
    let spec = &report.sweep.spec;
    let params = spec.axes.iter().map(|a| a.path.as_str()).collect();
    let rig = spec
        .rig_axes
        .iter()
        .map(|a| a.path.as_str())
        .chain(
            spec.rig_sampling
                .iter()
                .flat_map(|s| s.draws.iter().map(|d| d.path.as_str())),
        )
        .collect();
    (params, rig)
}

/// A row of the table: a grid point of the parameters and of the rig axes (the draws and seeds
/// are spread over).
type TableKey = (BTreeMap<String, f64>, Vec<(String, f64)>);

fn table_key(report: &SweepReport, r: &SweepRun) -> TableKey {
    let rig = report
        .sweep
        .spec
        .rig_axes
        .iter()
        .map(|a| {
            (
                a.path.clone(),
                r.rig.get(&a.path).copied().unwrap_or(f64::NAN),
            )
        })
        .collect();
    (r.params.clone(), rig)
}

/// Mean, smallest and largest of a metric over some runs.
fn spread_of<'a>(
    runs: impl Iterator<Item = &'a SweepRun>,
    metric: &str,
) -> Option<(f64, f64, f64)> {
    let values: Vec<f64> = runs
        .filter_map(|r| sim::sweep::metric_value(&r.metrics, metric))
        .collect();
    if values.is_empty() {
        return None;
    }
    Some((
        values.iter().sum::<f64>() / values.len() as f64,
        values.iter().copied().fold(f64::INFINITY, f64::min),
        values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ))
}

/// One row per grid point (of the parameters and the rig axes): the values, then each metric's
/// mean and [min, max] over the seeds and the rig draws, and how many runs reached the end of
/// the contour.
fn print_table(report: &SweepReport, metrics: &[String]) -> Result<()> {
    let metrics: Vec<&str> = if metrics.is_empty() {
        DEFAULT_TABLE_METRICS.to_vec()
    } else {
        metrics.iter().map(String::as_str).collect()
    };
    let spec = &report.sweep.spec;
    let axes: Vec<&str> = spec
        .axes
        .iter()
        .map(|a| a.path.as_str())
        .chain(spec.rig_axes.iter().map(|a| a.path.as_str()))
        .collect();
    let mut keys: Vec<TableKey> = Vec::new();
    for r in &report.runs {
        let k = table_key(report, r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    if let Some(s) = &spec.rig_sampling {
        out!(
            "each row: {} seeds x {} rigs drawn ({})",
            spec.seeds.len(),
            s.count,
            s.draws
                .iter()
                .map(|d| d.path.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    let mut rows: Vec<Vec<String>> = vec![
        axes.iter()
            .map(|a| (*a).to_string())
            .chain(metrics.iter().map(|m| format!("{m} mean [min, max]")))
            .chain(["end reached".to_string()])
            .collect(),
    ];
    for key in &keys {
        let of_key: Vec<&SweepRun> = report
            .runs
            .iter()
            .filter(|r| &table_key(report, r) == key)
            .collect();
        let mut row: Vec<String> = spec
            .axes
            .iter()
            .map(|a| key.0.get(&a.path).map_or("?".into(), |v| format!("{v}")))
            .chain(key.1.iter().map(|(_, v)| format!("{v}")))
            .collect();
        for m in &metrics {
            row.push(match spread_of(of_key.iter().copied(), m) {
                Some((mean, min, max)) => format!("{mean:.3} [{min:.3}, {max:.3}]"),
                None => "-".into(),
            });
        }
        let ended = of_key.iter().filter(|r| r.metrics.end_reached).count();
        row.push(format!("{ended}/{}", of_key.len()));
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
