//! What-if sweeps: a grid of one or two controller parameters, times rigs (values of the rig
//! file on a grid and Monte Carlo draws of them, [`rig`]), times a list of seeds, each point a
//! whole headless run of the same [`RunSetup`], run in parallel on rayon's pool.
//!
//! The runs of a sweep are numbered in a fixed order (grid points in row-major order of the
//! axes, the rigs inside each point, the seeds inside each rig), so a sweep can be cut into shards ([`Shard`]: run `K` of
//! `N` takes the runs whose number is `K - 1` modulo `N`, which spreads every parameter value
//! over all shards) and the shards joined again ([`merge`]) into exactly the report one machine
//! would have made. A run inside a sweep is [`RunSetup::run`] with the point's values set: the
//! same metrics, bit for bit, as `contourlab run` with those values in a parameter file.

use crate::metrics::Metrics;
use crate::setup::RunSetup;
use control::{ControllerParams, ParamError, ParamSpec, param};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub mod rig;
pub use rig::{RigAxis, RigCell, RigDistribution, RigDraw, RigSampling};

/// Most controller parameters a sweep varies at once (a line or a grid); as many rig values
/// again can vary beside them.
pub const MAX_AXES: usize = 2;
/// Most values on one axis.
pub const MAX_COUNT: usize = 1000;
/// Most runs in one sweep (points times seeds).
pub const MAX_RUNS: usize = 100_000;

/// A sweep that cannot be made.
#[derive(Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// `PATH=FROM:TO:COUNT` written otherwise.
    #[error("--param {text:?}: {reason}")]
    Syntax {
        /// What was given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// `--rig-param` or `--rig-sample` written otherwise, or a path that names no number of the
    /// rig file.
    #[error("{flag} {text:?}: {reason}")]
    RigSyntax {
        /// The option.
        flag: &'static str,
        /// What was given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// A path that names no numeric parameter.
    #[error("{path}: not a numeric parameter (see `contourlab params` for the keys)")]
    UnknownParam {
        /// The path.
        path: String,
    },
    /// A bad grid: no axis, too many, the same one twice, or too many runs.
    #[error("{0}")]
    Grid(String),
    /// No seeds.
    #[error("a sweep needs at least one seed")]
    NoSeeds,
    /// A point whose parameter set is refused.
    #[error("{point}: the parameter set is refused")]
    Point {
        /// The point, as `path=value, ...`.
        point: String,
        /// Why.
        #[source]
        source: ParamError,
    },
    /// Shard `K/N` written otherwise or out of range.
    #[error("--shard {0:?}: a shard is K/N with 1 <= K <= N")]
    Shard(String),
    /// Shards that do not join into one sweep.
    #[error("{0}")]
    Merge(String),
}

/// One varied parameter: `count` values evenly spaced from `from` to `to`, both included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Dotted TOML path (`velocity.k_v`).
    pub path: String,
    /// First value, in the parameter file's unit.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// How many values (1: only `from`).
    pub count: usize,
}

impl Axis {
    /// Parses `PATH=FROM:TO:COUNT` (`velocity.k_v=5:20:4`) and checks the path and the bounds
    /// against the parameter table.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let syntax = |reason: &str| SweepError::Syntax {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (path, range) = text
            .split_once('=')
            .ok_or_else(|| syntax("expected PATH=FROM:TO:COUNT, e.g. velocity.k_v=5:20:4"))?;
        let parts: Vec<&str> = range.split(':').collect();
        let [from, to, count] = parts[..] else {
            return Err(syntax("expected FROM:TO:COUNT after '=', e.g. 5:20:4"));
        };
        let number = |s: &str, what: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| syntax(&format!("{what} {s:?} is not a number")))
        };
        let count: usize = count
            .trim()
            .parse()
            .map_err(|_| syntax(&format!("COUNT {count:?} is not a whole number")))?;
        let axis = Self {
            path: path.trim().to_string(),
            from: number(from, "FROM")?,
            to: number(to, "TO")?,
            count,
        };
        axis.check()?;
        Ok(axis)
    }

    /// The table entry of the path, the bounds inside its accepted range, and a count in
    /// `1..=MAX_COUNT`.
    pub fn check(&self) -> Result<&'static ParamSpec, SweepError> {
        let spec = param(&self.path).ok_or_else(|| SweepError::UnknownParam {
            path: self.path.clone(),
        })?;
        if !(1..=MAX_COUNT).contains(&self.count) {
            return Err(SweepError::Grid(format!(
                "{}: COUNT = {}: must be in [1, {MAX_COUNT}]",
                self.path, self.count
            )));
        }
        for v in [self.from, self.to] {
            if !spec.accepts(v) {
                return Err(SweepError::Grid(format!(
                    "{} = {v}: must be in [{}, {}] {}",
                    self.path, spec.min, spec.max, spec.unit
                )));
            }
        }
        Ok(spec)
    }

    /// The values, `from` and `to` exactly at the ends.
    pub fn values(&self) -> Vec<f64> {
        if self.count <= 1 {
            return vec![self.from];
        }
        let last = (self.count - 1) as f64;
        (0..self.count)
            .map(|i| {
                if i + 1 == self.count {
                    self.to
                } else {
                    self.from + (self.to - self.from) * (i as f64 / last)
                }
            })
            .collect()
    }
}

/// What a sweep varies and over which seeds, for how long each run goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Up to two controller parameters (none if the rig varies).
    pub axes: Vec<Axis>,
    /// Up to two numbers of the rig file on a grid.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rig_axes: Vec<RigAxis>,
    /// Rigs drawn at random, each run at every point (and every rig grid point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_sampling: Option<RigSampling>,
    /// The seeds every point runs on.
    pub seeds: Vec<u64>,
    /// Simulated duration of each run, s.
    pub duration_s: f64,
}

/// One run of a sweep: its number, its grid point, its rig and its seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Number in the sweep's fixed order.
    pub index: usize,
    /// Index of the grid point.
    pub point: usize,
    /// Index of the rig ([`Sweep::rigs`]).
    pub rig: usize,
    /// The seed.
    pub seed: u64,
}

/// Seeds that cannot be read: not a range `A-B` with `A <= B` and at most 1000 seeds, nor a
/// list of at most 1000 numbers. The message names what was given and the accepted forms.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{text:?}: seeds are a range like 1-4 or a list like 1,3,5")]
pub struct SeedsError {
    /// What was given.
    pub text: String,
}

/// Seeds from the user: a range `1-4` or a list `1,3,5` (at most 1000).
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, SeedsError> {
    let bad = || SeedsError {
        text: s.to_string(),
    };
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once('-') {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b - a >= 1000 {
            return Err(bad());
        }
        (a..=b).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse().map_err(|_| bad()))
            .collect::<Result<_, _>>()?
    };
    if seeds.is_empty() || seeds.len() > 1000 {
        return Err(bad());
    }
    Ok(seeds)
}

/// A deterministic slice of a sweep: shard `k` of `n` (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1 to `n`.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let bad = || SweepError::Shard(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// Whether run number `index` belongs to this shard.
    pub fn takes(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// A checked sweep over a base setup: every point's parameter set is valid.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// What varies.
    pub spec: SweepSpec,
    /// The setup every run starts from (its seed is replaced by each run's).
    pub base: RunSetup,
    specs: Vec<&'static ParamSpec>,
    points: Vec<Vec<f64>>,
    rigs: Vec<RigCell>,
}

/// One finished run of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    /// Number in the sweep's fixed order.
    pub index: usize,
    /// The point's values by path.
    pub params: BTreeMap<String, f64>,
    /// The rig's varied and drawn values by path (empty when the rig does not vary).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub rig: BTreeMap<String, f64>,
    /// Which rig draw (with `--rig-samples`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_sample: Option<usize>,
    /// The seed.
    pub seed: u64,
    /// The run's metrics (the keys of `contourlab run --json`).
    pub metrics: Metrics,
}

impl Sweep {
    /// Checks the grid (at most two distinct controller axes and two rig axes, something
    /// varied, at most [`MAX_RUNS`] runs, at least one seed), every point's parameter set and
    /// every rig.
    pub fn new(spec: SweepSpec, base: RunSetup) -> Result<Self, SweepError> {
        let varies_rig = !spec.rig_axes.is_empty() || spec.rig_sampling.is_some();
        if (spec.axes.is_empty() && !varies_rig) || spec.axes.len() > MAX_AXES {
            return Err(SweepError::Grid(format!(
                "a sweep varies one or two parameters, or the rig ({} parameters given)",
                spec.axes.len()
            )));
        }
        if spec.rig_axes.len() > MAX_AXES {
            return Err(SweepError::Grid(format!(
                "a sweep varies at most {MAX_AXES} rig values on a grid ({} given); draw more \
                 with --rig-sample",
                spec.rig_axes.len()
            )));
        }
        let mut paths: Vec<&str> = spec.axes.iter().map(|a| a.path.as_str()).collect();
        paths.extend(spec.rig_axes.iter().map(|a| a.path.as_str()));
        if let Some(s) = &spec.rig_sampling {
            if s.draws.is_empty() || s.count == 0 || s.count > rig::MAX_RIG_SAMPLES {
                return Err(SweepError::Grid(format!(
                    "rig samples: {} values drawn {} times: a draw needs at least one \
                     --rig-sample and 1 to {} --rig-samples",
                    s.draws.len(),
                    s.count,
                    rig::MAX_RIG_SAMPLES
                )));
            }
            paths.extend(s.draws.iter().map(|d| d.path.as_str()));
        }
        for (i, p) in paths.iter().enumerate() {
            if paths[..i].contains(p) {
                return Err(SweepError::Grid(format!("{p} is given twice")));
            }
        }
        if spec.seeds.is_empty() {
            return Err(SweepError::NoSeeds);
        }
        let specs = spec
            .axes
            .iter()
            .map(Axis::check)
            .collect::<Result<Vec<_>, _>>()?;
        let rig_count = spec
            .rig_axes
            .iter()
            .map(|a| a.count)
            .fold(1usize, usize::saturating_mul)
            .saturating_mul(spec.rig_sampling.as_ref().map_or(1, |s| s.count));
        let runs = spec
            .axes
            .iter()
            .map(|a| a.count)
            .fold(1usize, usize::saturating_mul)
            .saturating_mul(rig_count)
            .saturating_mul(spec.seeds.len());
        if runs > MAX_RUNS {
            return Err(SweepError::Grid(format!(
                "{runs} runs: at most {MAX_RUNS} in one sweep (use fewer values or seeds)"
            )));
        }
        let mut points: Vec<Vec<f64>> = vec![Vec::new()];
        for axis in &spec.axes {
            let values = axis.values();
            points = points
                .iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(*v);
                        q
                    })
                })
                .collect();
        }
        let rigs = rig::rig_cells(&base.rig, &spec.rig_axes, spec.rig_sampling.as_ref())?;
        let sweep = Self {
            spec,
            base,
            specs,
            points,
            rigs,
        };
        for i in 0..sweep.points.len() {
            sweep
                .params_at(i)
                .validate()
                .map_err(|source| SweepError::Point {
                    point: sweep.describe(i),
                    source,
                })?;
        }
        Ok(sweep)
    }

    /// The grid points, each a value per axis.
    pub fn points(&self) -> &[Vec<f64>] {
        &self.points
    }

    /// The base parameters with point `i`'s values set.
    pub fn params_at(&self, i: usize) -> ControllerParams {
        let mut p = self.base.params;
        for (spec, v) in self.specs.iter().zip(&self.points[i]) {
            (spec.set)(&mut p, *v);
        }
        p
    }

    /// The rigs every point runs on (one, the base rig, when the rig does not vary).
    pub fn rigs(&self) -> &[RigCell] {
        &self.rigs
    }

    /// Runs in the whole sweep.
    pub fn total_runs(&self) -> usize {
        self.points.len() * self.rigs.len() * self.spec.seeds.len()
    }

    /// Point `i` as `path=value, ...`.
    pub fn describe(&self, i: usize) -> String {
        self.specs
            .iter()
            .zip(&self.points[i])
            .map(|(s, v)| format!("{}={v}", s.path))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every run (or the shard's), in the sweep's fixed order.
    pub fn jobs(&self, shard: Option<Shard>) -> Vec<Job> {
        let seeds = &self.spec.seeds;
        let rigs = self.rigs.len();
        (0..self.points.len())
            .flat_map(|point| (0..rigs).map(move |rig| (point, rig)))
            .flat_map(|(point, rig)| seeds.iter().map(move |&seed| (point, rig, seed)))
            .enumerate()
            .filter(|(index, _)| shard.is_none_or(|s| s.takes(*index)))
            .map(|(index, (point, rig, seed))| Job {
                index,
                point,
                rig,
                seed,
            })
            .collect()
    }

    /// Runs one job to its end (or until `cancelled`; then `None`, its metrics would be those
    /// of a cut run).
    pub fn run_job(&self, job: Job, cancelled: &(dyn Fn() -> bool + Sync)) -> Option<SweepRun> {
        let mut setup = self.base.with_params(self.params_at(job.point));
        setup.seed = job.seed;
        let cell = &self.rigs[job.rig];
        if !cell.values.is_empty() {
            setup.rig = cell.rig;
        }
        let out = setup.run(self.spec.duration_s, cancelled, |_, _| {});
        if cancelled() {
            return None;
        }
        Some(SweepRun {
            index: job.index,
            params: self
                .specs
                .iter()
                .zip(&self.points[job.point])
                .map(|(s, v)| (s.path.to_string(), *v))
                .collect(),
            rig: cell.values.iter().cloned().collect(),
            rig_sample: cell.sample,
            seed: job.seed,
            metrics: out.metrics,
        })
    }

    /// Runs the jobs in parallel on the current rayon pool; `on_done` is called after each
    /// finished run (from the pool's threads). The result is in job order, whatever order the
    /// runs finished in; runs cut by `cancelled` are left out.
    pub fn run(
        &self,
        jobs: &[Job],
        cancelled: &(dyn Fn() -> bool + Sync),
        on_done: &(dyn Fn() + Sync),
    ) -> Vec<SweepRun> {
        let runs: Vec<Option<SweepRun>> = jobs
            .par_iter()
            .with_max_len(1)
            .map(|&job| {
                if cancelled() {
                    return None;
                }
                let r = self.run_job(job, cancelled);
                on_done();
                r
            })
            .collect();
        runs.into_iter().flatten().collect()
    }
}

/// Per grid point, a metric's mean, minimum and maximum over the seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Mean over the runs that have the metric.
    pub mean: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Runs that have it (an optional metric may be absent).
    pub n: usize,
}

/// The spread of `metric` (a key of [`Metrics`], numeric or boolean) over `runs` whose params
/// equal `params`.
pub fn spread(runs: &[SweepRun], params: &BTreeMap<String, f64>, metric: &str) -> Option<Spread> {
    let values: Vec<f64> = runs
        .iter()
        .filter(|r| &r.params == params)
        .filter_map(|r| metric_value(&r.metrics, metric))
        .collect();
    if values.is_empty() {
        return None;
    }
    let n = values.len();
    Some(Spread {
        mean: values.iter().sum::<f64>() / n as f64,
        min: values.iter().copied().fold(f64::INFINITY, f64::min),
        max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        n,
    })
}

/// A metric by key (a key of [`Metrics`]), as a number (booleans 0 or 1; `None` if absent or
/// not numeric). The keys a sweep can use: [`crate::metrics::numeric_metric_keys`].
pub fn metric_value(m: &Metrics, key: &str) -> Option<f64> {
    m.number(key)
}

/// What a sweep was, as its report states it: enough to tell whether two shards belong to the
/// same sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepHeader {
    /// Axes, seeds, duration.
    #[serde(flatten)]
    pub spec: SweepSpec,
    /// Label of the base parameter set (preset or file).
    pub label: String,
    /// The base parameter set.
    pub base_params: ControllerParams,
    /// The workpiece's name.
    pub workpiece: String,
    /// A digest of the workpiece (its contour and fixture), to tell two files of one name apart.
    #[serde(default)]
    pub workpiece_digest: String,
    /// The faults injected into every run, as the plan reads (empty: none).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub faults: String,
    /// The rig (a digest of its parameters: `{:?}` hashed, to tell rigs apart).
    pub rig_digest: String,
    /// Runs in the whole sweep.
    pub total_runs: usize,
    /// The slice this report holds (`None`: all of it).
    pub shard: Option<Shard>,
}

/// What ran a sweep or a shard of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EngineKind {
    /// A process started by hand (or by a script) on one machine.
    #[default]
    Local,
    /// A task of a Slurm job array (`SLURM_ARRAY_TASK_ID`).
    Slurm,
    /// A pod of a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`).
    Kubernetes,
}

/// Where a report's runs were made: `{"kind": "slurm", "job_id", "array_task_id", "host"}`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Engine {
    /// Local, Slurm or Kubernetes.
    pub kind: EngineKind,
    /// The Slurm array job's ID (`SLURM_ARRAY_JOB_ID`), or the Kubernetes job's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job_id: Option<String>,
    /// The task's index in the array (`SLURM_ARRAY_TASK_ID`, `JOB_COMPLETION_INDEX`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub array_task_id: Option<u64>,
    /// The machine's host name.
    #[serde(default)]
    pub host: String,
}

/// One shard a merged report was joined from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardSource {
    /// The shard's file, as given to the merge.
    pub file: String,
    /// Which shard.
    pub shard: Option<Shard>,
    /// Where it ran.
    pub engine: Engine,
    /// Its wall-clock time, s.
    pub wall_s: f64,
    /// How many runs it held.
    pub runs: usize,
}

/// A sweep's report: `{"sweep": {...}, "engine": {...}, "wall_s", "runs": [...]}`, and for a
/// merge the `"shards"` it was joined from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    /// What was swept.
    pub sweep: SweepHeader,
    /// Where the runs were made (of a merge: where the merge ran).
    #[serde(default)]
    pub engine: Engine,
    /// Wall-clock time of the runs, s (of a merge: the longest shard's).
    pub wall_s: f64,
    /// Of a merge: every shard, in the order given, with where it ran.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shards: Vec<ShardSource>,
    /// The runs, in the sweep's order.
    pub runs: Vec<SweepRun>,
}

/// A short, stable digest of a rig's parameters (FNV-1a of their `Debug` text), so that shards
/// run on different rigs are not merged.
pub fn rig_digest(rig: &crate::PlantParams) -> String {
    digest(&format!("{rig:?}"))
}

/// FNV-1a of a text, as 16 hex digits.
fn digest(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl SweepHeader {
    /// The header of `sweep` (or of one of its shards).
    pub fn new(sweep: &Sweep, label: &str, shard: Option<Shard>) -> Self {
        Self {
            spec: sweep.spec.clone(),
            label: label.to_string(),
            base_params: sweep.base.params,
            workpiece: sweep.base.workpiece.name.clone(),
            workpiece_digest: digest(&format!(
                "{:?}{:?}",
                sweep.base.workpiece.contour, sweep.base.workpiece.fixture
            )),
            faults: if sweep.base.faults == crate::FaultPlan::default() {
                String::new()
            } else {
                format!("{:?}", sweep.base.faults)
            },
            rig_digest: rig_digest(&sweep.base.rig),
            total_runs: sweep.total_runs(),
            shard,
        }
    }
}

/// Joins shard reports (`name`, report) into the report of the whole sweep: same header but
/// for the shard, every run exactly once, each shard's engine kept in `shards`; `engine` is
/// where the merge runs. Names the shard that differs, a run found twice, or the runs missing.
pub fn merge(parts: &[(String, SweepReport)], engine: Engine) -> Result<SweepReport, SweepError> {
    let Some((first_name, first)) = parts.first() else {
        return Err(SweepError::Merge("no shard files given".into()));
    };
    let whole = SweepHeader {
        shard: None,
        ..first.sweep.clone()
    };
    let mut runs: Vec<Option<SweepRun>> = vec![None; whole.total_runs];
    let mut wall_s: f64 = 0.0;
    let mut shards = Vec::with_capacity(parts.len());
    for (name, part) in parts {
        let header = SweepHeader {
            shard: None,
            ..part.sweep.clone()
        };
        if header != whole {
            return Err(SweepError::Merge(format!(
                "{name}: not a shard of the same sweep as {first_name} (parameters, seeds, \
                 duration, base set, workpiece or rig differ)"
            )));
        }
        wall_s = wall_s.max(part.wall_s);
        shards.push(ShardSource {
            file: name.clone(),
            shard: part.sweep.shard,
            engine: part.engine.clone(),
            wall_s: part.wall_s,
            runs: part.runs.len(),
        });
        for r in &part.runs {
            let slot = runs.get_mut(r.index).ok_or_else(|| {
                SweepError::Merge(format!(
                    "{name}: run {} is beyond the sweep's {} runs",
                    r.index, whole.total_runs
                ))
            })?;
            if slot.is_some() {
                return Err(SweepError::Merge(format!(
                    "{name}: run {} is also in another file",
                    r.index
                )));
            }
            if let Some(sh) = part.sweep.shard
                && !sh.takes(r.index)
            {
                return Err(SweepError::Merge(format!(
                    "{name}: run {} does not belong to shard {sh} the file says it is",
                    r.index
                )));
            }
            *slot = Some(r.clone());
        }
    }
    let missing: Vec<usize> = runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| i)
        .collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(ToString::to_string).collect();
        return Err(SweepError::Merge(format!(
            "{} of {} runs missing (numbers {}{}): a shard file is missing or was interrupted",
            missing.len(),
            whole.total_runs,
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        )));
    }
    Ok(SweepReport {
        sweep: whole,
        engine,
        wall_s,
        shards,
        runs: runs.into_iter().flatten().collect(),
    })
}

#[cfg(test)]
mod tests;
