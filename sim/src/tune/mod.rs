//! Tuning on the twin: search controller parameters for the set that minimises an objective of
//! run metrics over every workpiece, rig and seed given, with hard constraints (no safety stop,
//! the contour's end reached).
//!
//! A [`TuneSpace`] says which parameters vary within which bounds (`assets/tuning/space.toml`);
//! an [`Objective`] how runs are scored (`assets/tuning/objective.toml`); the rigs come from the
//! sweep's rig cells ([`crate::sweep::rig`]: a grid of rig values and draws of them, e.g. from
//! `assets/tuning/rig-uncertainty.toml`), so that the gains found hold on rigs not exactly like
//! the model. [`tune`] searches with argmin's Nelder-Mead on normalised coordinates from the base
//! set, scoring each candidate on every run in parallel on rayon's pool. Deterministic for given
//! inputs; a cancel callback (Ctrl+C) keeps the best so far.

use crate::error::{FileError, invalid, parse, read};
use crate::metrics::{MetricType, Metrics, metric_spec};
use crate::sweep::{RigCell, RigDistribution, RigDraw};
use crate::workpiece::Workpiece;
use control::{ControllerParams, ParamSpec, param};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The shipped space.
pub const SPACE_TOML: &str = include_str!("../../../assets/tuning/space.toml");
/// The shipped objective.
pub const OBJECTIVE_TOML: &str = include_str!("../../../assets/tuning/objective.toml");
/// The shipped rig uncertainty.
pub const RIG_UNCERTAINTY_TOML: &str = include_str!("../../../assets/tuning/rig-uncertainty.toml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VaryFile {
    path: String,
    min: f64,
    max: f64,
    #[serde(default)]
    log: bool,
    #[serde(default)]
    note: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpaceFile {
    vary: Vec<VaryFile>,
}

/// One varied parameter.
#[derive(Clone, Debug)]
pub struct TuneDim {
    /// The parameter's table entry.
    pub spec: &'static ParamSpec,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Whether the search moves on a log scale.
    pub log: bool,
    /// Why it varies.
    pub note: String,
}

impl TuneDim {
    /// The value at normalised coordinate `u` (0: `min`, 1: `max`; clamped).
    pub fn value(&self, u: f64) -> f64 {
        crate::calibrate::scaled_value(self.min, self.max, self.log, u)
    }

    /// The normalised coordinate of `x` (clamped to the bounds).
    pub fn coordinate(&self, x: f64) -> f64 {
        crate::calibrate::scaled_coordinate(self.min, self.max, self.log, x)
    }
}

/// The parameters a tuning may change.
#[derive(Clone, Debug)]
pub struct TuneSpace {
    /// The dimensions, in file order.
    pub dims: Vec<TuneDim>,
}

impl TuneSpace {
    /// The shipped space (K_v, g_DOB, K_θ, f_bias, K_f, g_q).
    pub fn shipped() -> Result<Self, FileError> {
        Self::from_toml("assets/tuning/space.toml", SPACE_TOML)
    }

    /// Reads a space file.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        Self::from_toml(&file, &text)
    }

    /// Parses and checks a space file: every path a numeric parameter, bounds inside its
    /// accepted range, `min < max`, a log scale only above zero, nothing twice.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, FileError> {
        let f: SpaceFile = parse(file, text)?;
        let mut dims: Vec<TuneDim> = Vec::with_capacity(f.vary.len());
        for (i, v) in f.vary.iter().enumerate() {
            let at = |k: &str| format!("vary {} ({}).{k}", i + 1, v.path);
            let spec = param(&v.path).ok_or_else(|| {
                invalid(
                    file,
                    at("path"),
                    &v.path,
                    "not a numeric parameter (see `contourlab params` for the keys)",
                )
            })?;
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                return Err(invalid(
                    file,
                    at("min"),
                    v.min,
                    "min and max must be finite, min < max",
                ));
            }
            for (k, x) in [("min", v.min), ("max", v.max)] {
                if !spec.accepts(x) {
                    return Err(invalid(
                        file,
                        at(k),
                        x,
                        format!("must be in [{}, {}] {}", spec.min, spec.max, spec.unit),
                    ));
                }
            }
            if v.log && v.min <= 0.0 {
                return Err(invalid(file, at("min"), v.min, "a log scale needs min > 0"));
            }
            if dims.iter().any(|d| d.spec.path == v.path) {
                return Err(invalid(file, at("path"), &v.path, "varied twice"));
            }
            dims.push(TuneDim {
                spec,
                min: v.min,
                max: v.max,
                log: v.log,
                note: v.note.clone(),
            });
        }
        if dims.is_empty() {
            return Err(invalid(
                file,
                "vary",
                "[]",
                "a space needs a parameter to vary",
            ));
        }
        Ok(Self { dims })
    }

    /// `base` with the values at normalised coordinates `u` (one per dimension).
    pub fn apply(&self, base: &ControllerParams, u: &[f64]) -> ControllerParams {
        let mut p = *base;
        for (d, &x) in self.dims.iter().zip(u) {
            (d.spec.set)(&mut p, d.value(x));
        }
        p
    }

    /// `base` with the values at `u`, but where `u` is at `start` (the base set's coordinates)
    /// the base set's own value: a coordinate the search has not moved keeps its value exactly
    /// (a log scale's round trip can move the last bit).
    pub fn apply_from(
        &self,
        base: &ControllerParams,
        start: &[f64],
        u: &[f64],
    ) -> ControllerParams {
        let mut p = *base;
        for ((d, &x), &x0) in self.dims.iter().zip(u).zip(start) {
            if x != x0 {
                (d.spec.set)(&mut p, d.value(x));
            }
        }
        p
    }

    /// The normalised coordinates of `p`'s values.
    pub fn coordinates(&self, p: &ControllerParams) -> Vec<f64> {
        self.dims
            .iter()
            .map(|d| d.coordinate((d.spec.get)(p)))
            .collect()
    }

    /// `p`'s values along the dimensions, by path.
    pub fn values(&self, p: &ControllerParams) -> BTreeMap<String, f64> {
        self.dims
            .iter()
            .map(|d| (d.spec.path.to_string(), (d.spec.get)(p)))
            .collect()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TermFile {
    metric: String,
    weight: f64,
    scale: f64,
    #[serde(default)]
    note: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintsFile {
    #[serde(default = "yes")]
    no_safety_stop: bool,
    #[serde(default = "yes")]
    end_reached: bool,
    violation_penalty: f64,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectiveFile {
    term: Vec<TermFile>,
    constraints: ConstraintsFile,
}

/// One term of the objective: `weight × metric / scale`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Term {
    /// The metric's key.
    pub metric: String,
    /// Its weight.
    pub weight: f64,
    /// What one unit of it is, in the metric's unit.
    pub scale: f64,
    /// Why.
    pub note: String,
}

/// What a tuning minimises.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Objective {
    /// The terms.
    pub terms: Vec<Term>,
    /// A run that stops on a safety limit breaks a constraint.
    pub no_safety_stop: bool,
    /// A run that does not reach the contour's end breaks a constraint.
    pub end_reached: bool,
    /// What a candidate scores on top, times the share of its runs that break one.
    pub violation_penalty: f64,
}

/// A candidate's score and what it is made of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The objective's value (lower is better).
    pub score: f64,
    /// Each term's metric, mean over the runs, by key.
    pub means: BTreeMap<String, f64>,
    /// Runs that stopped on a safety limit.
    pub stops: usize,
    /// Runs that did not reach the contour's end.
    pub not_ended: usize,
    /// Runs scored.
    pub runs: usize,
    /// Whether no run broke a constraint.
    pub feasible: bool,
}

impl Objective {
    /// The shipped objective.
    pub fn shipped() -> Result<Self, FileError> {
        Self::from_toml("assets/tuning/objective.toml", OBJECTIVE_TOML)
    }

    /// Reads an objective file.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        Self::from_toml(&file, &text)
    }

    /// Parses and checks an objective file: every metric one that every run has (a number or
    /// a flag, not an optional one), weights and scales finite, scales above zero.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, FileError> {
        let f: ObjectiveFile = parse(file, text)?;
        let mut terms = Vec::with_capacity(f.term.len());
        for (i, t) in f.term.iter().enumerate() {
            let at = |k: &str| format!("term {} ({}).{k}", i + 1, t.metric);
            match metric_spec(&t.metric).map(|m| m.kind) {
                Some(MetricType::Number | MetricType::Flag) => {}
                Some(_) => {
                    return Err(invalid(
                        file,
                        at("metric"),
                        &t.metric,
                        "an optional or text metric: an objective takes only metrics every run has",
                    ));
                }
                None => {
                    return Err(invalid(
                        file,
                        at("metric"),
                        &t.metric,
                        "not a metric (keys as in `contourlab run --json`, docs/metrics.md)",
                    ));
                }
            }
            if !t.weight.is_finite() {
                return Err(invalid(file, at("weight"), t.weight, "must be finite"));
            }
            if !(t.scale.is_finite() && t.scale > 0.0) {
                return Err(invalid(
                    file,
                    at("scale"),
                    t.scale,
                    "must be finite and > 0",
                ));
            }
            terms.push(Term {
                metric: t.metric.clone(),
                weight: t.weight,
                scale: t.scale,
                note: t.note.clone(),
            });
        }
        if terms.is_empty() {
            return Err(invalid(file, "term", "[]", "an objective needs a term"));
        }
        let c = &f.constraints;
        if !(c.violation_penalty.is_finite() && c.violation_penalty >= 0.0) {
            return Err(invalid(
                file,
                "constraints.violation_penalty",
                c.violation_penalty,
                "must be finite and >= 0",
            ));
        }
        Ok(Self {
            terms,
            no_safety_stop: c.no_safety_stop,
            end_reached: c.end_reached,
            violation_penalty: c.violation_penalty,
        })
    }

    /// The score of a candidate's runs (in their fixed order, so that the sum is the same
    /// every time).
    pub fn score(&self, runs: &[Metrics]) -> Score {
        let n = runs.len().max(1) as f64;
        let mut means = BTreeMap::new();
        let mut total = 0.0;
        for t in &self.terms {
            let sum: f64 = runs
                .iter()
                .map(|m| m.number(&t.metric).unwrap_or(f64::NAN))
                .sum();
            let mean = sum / n;
            means.insert(t.metric.clone(), mean);
            total += t.weight * mean / t.scale;
        }
        let stops = runs.iter().filter(|m| m.safety_stop.is_some()).count();
        let not_ended = runs.iter().filter(|m| !m.end_reached).count();
        let violating = runs
            .iter()
            .filter(|m| {
                (self.no_safety_stop && m.safety_stop.is_some())
                    || (self.end_reached && !m.end_reached)
            })
            .count();
        let score = total + self.violation_penalty * violating as f64 / n;
        Score {
            score: if score.is_nan() { f64::MAX } else { score },
            means,
            stops,
            not_ended,
            runs: runs.len(),
            feasible: violating == 0 && score.is_finite(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DrawFile {
    path: String,
    #[serde(default)]
    uniform: Option<[f64; 2]>,
    #[serde(default)]
    normal: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UncertaintyFile {
    draw: Vec<DrawFile>,
}

/// The draws of a rig-uncertainty file (`assets/tuning/rig-uncertainty.toml`): each a path of
/// the rig file with `uniform = [low, high]` or `normal = [mean, sd]`.
pub fn rig_uncertainty(file: &str, text: &str) -> Result<Vec<RigDraw>, FileError> {
    let f: UncertaintyFile = parse(file, text)?;
    let mut out = Vec::with_capacity(f.draw.len());
    for (i, d) in f.draw.iter().enumerate() {
        let at = |k: &str| format!("draw {} ({}).{k}", i + 1, d.path);
        let text = match (d.uniform, d.normal) {
            (Some([a, b]), None) => format!("{}=uniform:{a}:{b}", d.path),
            (None, Some([m, s])) => format!("{}=normal:{m}:{s}", d.path),
            _ => {
                return Err(invalid(
                    file,
                    at("uniform"),
                    "",
                    "give one of uniform = [low, high] or normal = [mean, sd]",
                ));
            }
        };
        let draw =
            RigDraw::parse(&text).map_err(|e| invalid(file, at("path"), &d.path, e.to_string()))?;
        if out.iter().any(|o: &RigDraw| o.path == draw.path) {
            return Err(invalid(file, at("path"), &d.path, "drawn twice"));
        }
        out.push(draw);
    }
    if out.is_empty() {
        return Err(invalid(
            file,
            "draw",
            "[]",
            "a rig uncertainty needs a value to draw",
        ));
    }
    Ok(out)
}

/// The shipped rig uncertainty's draws.
pub fn shipped_rig_uncertainty() -> Result<Vec<RigDraw>, FileError> {
    rig_uncertainty("assets/tuning/rig-uncertainty.toml", RIG_UNCERTAINTY_TOML)
}

/// A draw's bounds as text (`uniform 1e5..4e5`), for reports.
pub fn describe_draw(d: &RigDraw) -> String {
    match d.distribution {
        RigDistribution::Uniform { low, high } => format!("{} uniform {low}..{high}", d.path),
        RigDistribution::Normal { mean, sd } => format!("{} normal {mean}±{sd}", d.path),
    }
}

/// What a tuning searches with.
pub struct TuneProblem<'a> {
    /// The parameter set the search starts from (and whose other values it keeps).
    pub base: ControllerParams,
    /// What varies.
    pub space: &'a TuneSpace,
    /// How runs are scored.
    pub objective: &'a Objective,
    /// The workpieces every candidate runs on.
    pub workpieces: &'a [Arc<Workpiece>],
    /// The rigs every candidate runs on (one cell: the base rig).
    pub rigs: &'a [RigCell],
    /// The seeds every candidate runs on.
    pub seeds: &'a [u64],
    /// Simulated duration of each run, s (a run that reaches the contour's end stops there).
    pub duration_s: f64,
    /// Candidates to score at most (the base set is the first).
    pub budget: usize,
}

impl TuneProblem<'_> {
    /// Runs per candidate.
    pub fn runs_per_candidate(&self) -> usize {
        self.workpieces.len() * self.rigs.len() * self.seeds.len()
    }

    /// Every run of `params` (workpieces outside, rigs, seeds inside), in parallel on the
    /// current rayon pool, in that order; `None` if cancelled.
    pub fn run_all(
        &self,
        params: &ControllerParams,
        cancelled: &(dyn Fn() -> bool + Sync),
    ) -> Option<Vec<Metrics>> {
        let jobs: Vec<(usize, usize, u64)> = (0..self.workpieces.len())
            .flat_map(|w| (0..self.rigs.len()).map(move |r| (w, r)))
            .flat_map(|(w, r)| self.seeds.iter().map(move |&s| (w, r, s)))
            .collect();
        let runs: Vec<Option<Metrics>> = jobs
            .par_iter()
            .with_max_len(1)
            .map(|&(w, r, seed)| {
                if cancelled() {
                    return None;
                }
                let setup = crate::RunSetup::new(
                    *params,
                    self.rigs[r].rig,
                    self.workpieces[w].clone(),
                    seed,
                );
                let m = setup.run(self.duration_s, cancelled, |_, _| {}).metrics;
                (!cancelled()).then_some(m)
            })
            .collect();
        runs.into_iter().collect()
    }
}

/// A scored parameter set.
#[derive(Clone, Debug)]
pub struct Scored {
    /// The whole set.
    pub params: ControllerParams,
    /// Its values along the space, by path.
    pub values: BTreeMap<String, f64>,
    /// Its score.
    pub score: Score,
}

/// Where a tuning is: the search's progress, as a calibration's.
pub use crate::calibrate::Progress;

/// What a tuning found.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// The base set, scored.
    pub baseline: Scored,
    /// The best set found: the feasible one with the lowest score, else (no candidate was
    /// feasible) the lowest score of all.
    pub best: Scored,
    /// Candidates scored (the base set included).
    pub evaluations: usize,
    /// Whether the search was cancelled before its budget was spent.
    pub cancelled: bool,
}

/// The cost of a candidate that is not scored (budget spent, cancelled).
const NOT_SCORED: f64 = f64::MAX;

struct Search<'a, 'p> {
    problem: &'p TuneProblem<'a>,
    start: Vec<f64>,
    cancelled: &'p (dyn Fn() -> bool + Sync),
    progress: &'p (dyn Fn(Progress) + Sync),
    on_best: &'p (dyn Fn(&Scored) + Sync),
    baseline: Mutex<Option<Scored>>,
    best: Mutex<Option<Scored>>,
    count: Mutex<usize>,
}

/// Whether `a` is better than `b`: feasible before infeasible, then the lower score.
fn better(a: &Score, b: &Score) -> bool {
    (a.feasible, -a.score) > (b.feasible, -b.score)
}

impl Search<'_, '_> {
    fn score(&self, u: &[f64]) -> f64 {
        {
            let Ok(mut n) = self.count.lock() else {
                return NOT_SCORED;
            };
            if *n >= self.problem.budget || (self.cancelled)() {
                return NOT_SCORED;
            }
            *n += 1;
        }
        let p = self.problem;
        // The start is the base set itself, not values recomputed from its coordinates (a log
        // round trip can move the last bit).
        let params = p.space.apply_from(&p.base, &self.start, u);
        if params.validate().is_err() {
            return NOT_SCORED;
        }
        let Some(runs) = p.run_all(&params, self.cancelled) else {
            return NOT_SCORED;
        };
        let score = p.objective.score(&runs);
        let value = score.score;
        let scored = Scored {
            params,
            values: p.space.values(&params),
            score,
        };
        if u == self.start.as_slice()
            && let Ok(mut b) = self.baseline.lock()
            && b.is_none()
        {
            *b = Some(scored.clone());
        }
        let evaluations = self.count.lock().map(|n| *n).unwrap_or(0);
        let Ok(mut best) = self.best.lock() else {
            return value;
        };
        if best
            .as_ref()
            .is_none_or(|b| better(&scored.score, &b.score))
        {
            (self.on_best)(&scored);
            *best = Some(scored);
        }
        let best_score = best.as_ref().map_or(value, |b| b.score.score);
        drop(best);
        (self.progress)(Progress {
            evaluations,
            budget: p.budget,
            best_score,
        });
        value
    }
}

/// Searches `problem`'s space for the set with the best score, scoring at most its budget of
/// candidates (the base set first); calls `progress` after each. `None` if cancelled before the
/// base set was scored.
pub fn tune(
    problem: &TuneProblem<'_>,
    cancelled: &(dyn Fn() -> bool + Sync),
    progress: &(dyn Fn(Progress) + Sync),
) -> Option<Tuning> {
    tune_watching(problem, cancelled, progress, &|_| {})
}

/// [`tune`], calling `on_best` with every candidate that becomes the best so far (the window's
/// Tune panel shows it while the search goes on).
pub fn tune_watching(
    problem: &TuneProblem<'_>,
    cancelled: &(dyn Fn() -> bool + Sync),
    progress: &(dyn Fn(Progress) + Sync),
    on_best: &(dyn Fn(&Scored) + Sync),
) -> Option<Tuning> {
    let start = problem.space.coordinates(&problem.base);
    let search = Search {
        problem,
        start: start.clone(),
        cancelled,
        progress,
        on_best,
        baseline: Mutex::new(None),
        best: Mutex::new(None),
        count: Mutex::new(0),
    };
    crate::calibrate::nelder_mead_unit_cube(&start, problem.budget, &|u| search.score(u));
    let evaluations = search.count.lock().map(|n| *n).unwrap_or(0);
    let baseline = search.baseline.into_inner().ok().flatten()?;
    let best = search.best.into_inner().ok().flatten()?;
    Some(Tuning {
        baseline,
        best,
        evaluations,
        cancelled: cancelled(),
    })
}

#[cfg(test)]
mod tests;
