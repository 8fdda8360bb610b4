//! Scoring a rig against targets: every preset a target names runs on every seed, in parallel;
//! each target is checked per seed, and the score adds up the weighted shortfalls.

use super::targets::{Condition, Target, TargetWorkpieces, Targets};
use crate::metrics::{MetricValue, Metrics};
use crate::presets::RunConfig;
use crate::rig_params::PlantParams;
use crate::setup::RunSetup;
use rayon::prelude::*;
use serde::Serialize;

/// How one target fared.
#[derive(Clone, Debug, Serialize)]
pub struct TargetResult {
    /// The target's name.
    pub name: String,
    /// Its preset.
    pub preset: String,
    /// The workpiece it names (`None`: the default one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub workpiece: Option<String>,
    /// The metric.
    pub metric: String,
    /// The condition, as text.
    pub target: String,
    /// The metric per seed, as text.
    pub values: Vec<String>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Whether it held on each seed.
    pub held_per_seed: Vec<bool>,
    /// Whether it held on every seed.
    pub held: bool,
    /// Weighted shortfall summed over the seeds (0 when held).
    pub shortfall: f64,
}

/// A rig's score against a set of targets.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// Sum of the weighted shortfalls over targets and seeds (0: every target holds).
    pub score: f64,
    /// Targets held on every seed.
    pub held: usize,
    /// Per target.
    pub targets: Vec<TargetResult>,
    /// Simulated runs made.
    pub runs: usize,
}

/// One run: preset, duration, workpiece (index into the [`TargetWorkpieces`]; `None`: a
/// workpiece that was not loaded, so the run cannot be made and its targets read "none").
type RunKey = (String, f64, Option<usize>);

/// The runs a target set needs, in first-use order, and which of them each target reads.
fn run_keys(targets: &Targets, pieces: &TargetWorkpieces) -> (Vec<RunKey>, Vec<usize>) {
    let mut keys: Vec<RunKey> = Vec::new();
    let mut run_of = Vec::with_capacity(targets.targets.len());
    for t in &targets.targets {
        let key = (
            t.preset.clone(),
            t.duration_s,
            pieces.index(t.workpiece.as_deref()),
        );
        let k = keys.iter().position(|x| *x == key).unwrap_or_else(|| {
            keys.push(key);
            keys.len() - 1
        });
        run_of.push(k);
    }
    (keys, run_of)
}

/// Runs every preset the targets name on every seed with `rig`, each on its target's
/// workpiece (in parallel on rayon's pool), and scores the targets. `cancelled` ends the runs
/// early (the evaluation is then partial).
pub fn evaluate(
    targets: &Targets,
    rig: &PlantParams,
    pieces: &TargetWorkpieces,
    seeds: &[u64],
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Evaluation {
    let (keys, run_of) = run_keys(targets, pieces);
    let jobs: Vec<(usize, u64)> = (0..keys.len())
        .flat_map(|k| seeds.iter().map(move |&s| (k, s)))
        .collect();
    let metrics: Vec<Option<Metrics>> = jobs
        .par_iter()
        .map(|&(k, seed)| {
            let (preset, duration, piece) = &keys[k];
            let cfg = RunConfig::preset(preset).ok()?;
            let workpiece = pieces.get((*piece)?)?.clone();
            let setup = RunSetup::new(cfg.params, *rig, workpiece, seed);
            Some(setup.run(*duration, cancelled, |_, _| {}).metrics)
        })
        .collect();
    let lookup = |j: usize, seed_index: usize| {
        value_of(
            &metrics[run_of[j] * seeds.len() + seed_index],
            &targets.targets[j].metric,
        )
    };
    let mut results = Vec::with_capacity(targets.targets.len());
    for (ti, t) in targets.targets.iter().enumerate() {
        let mut values = Vec::with_capacity(seeds.len());
        let mut held_per_seed = Vec::with_capacity(seeds.len());
        let mut shortfall = 0.0;
        for i in 0..seeds.len() {
            let x = lookup(ti, i);
            let (held, short) = check(t, &x, |j| lookup(j, i));
            values.push(shown(&x));
            held_per_seed.push(held);
            shortfall += t.weight * short;
        }
        results.push(TargetResult {
            name: t.name.clone(),
            preset: t.preset.clone(),
            workpiece: t.workpiece.clone(),
            metric: t.metric.clone(),
            target: describe(t, targets),
            values,
            seeds: seeds.to_vec(),
            held: held_per_seed.iter().all(|h| *h),
            held_per_seed,
            shortfall,
        });
    }
    Evaluation {
        score: results.iter().map(|r| r.shortfall).sum(),
        held: results.iter().filter(|r| r.held).count(),
        targets: results,
        runs: jobs.len(),
    }
}

/// A value as the calibration's table and JSON show it: numbers with 3 decimals, yes/no as
/// `true`/`false`, texts quoted, absent values as `none`.
fn shown(x: &MetricValue) -> String {
    match x {
        MetricValue::Number(v) => format!("{v:.3}"),
        MetricValue::Flag(b) => b.to_string(),
        MetricValue::Text(t) => format!("{t:?}"),
        MetricValue::Absent => "none".into(),
    }
}

/// The metric `key` of a run, absent when the run did not happen.
fn value_of<'a>(m: &'a Option<Metrics>, key: &str) -> MetricValue<'a> {
    m.as_ref()
        .and_then(|m| m.get(key))
        .unwrap_or(MetricValue::Absent)
}

/// Whether the condition holds for `x`, and the shortfall (0 when it holds), scaled by the
/// target's scale (by default the bound's size, or 1 for a bound of 0).
fn check<'a>(
    t: &Target,
    x: &MetricValue<'a>,
    other: impl Fn(usize) -> MetricValue<'a>,
) -> (bool, f64) {
    let scale = |bound: f64| {
        t.scale
            .unwrap_or(if bound == 0.0 { 1.0 } else { bound.abs() })
    };
    let flag = |ok: bool| (ok, if ok { 0.0 } else { 1.0 });
    let num = x.number();
    match &t.condition {
        Condition::Is(b) => flag(num.is_some_and(|v| (v != 0.0) == *b)),
        Condition::None(b) => flag((*x == MetricValue::Absent) == *b),
        Condition::Equals(p) => flag(matches!(x, MetricValue::Text(s) if s == p)),
        _ if num.is_none() => (false, 1.0),
        Condition::Near { value, tolerance } => {
            let v = num.unwrap_or(f64::NAN);
            let gap = (v - value).abs() - tolerance;
            (gap <= 0.0, gap.max(0.0) / scale(*value))
        }
        Condition::AtMost(a) => {
            let v = num.unwrap_or(f64::NAN);
            (v <= *a, (v - a).max(0.0) / scale(*a))
        }
        Condition::AtLeast(a) => {
            let v = num.unwrap_or(f64::NAN);
            (v >= *a, (a - v).max(0.0) / scale(*a))
        }
        Condition::Between(lo, hi) => {
            let v = num.unwrap_or(f64::NAN);
            let gap = (lo - v).max(v - hi);
            (gap <= 0.0, gap.max(0.0) / scale(hi - lo))
        }
        Condition::GreaterThan(j) | Condition::SmallerThan(j) => {
            let Some(y) = other(*j).number() else {
                return (false, 1.0);
            };
            let v = num.unwrap_or(f64::NAN);
            let d = if matches!(t.condition, Condition::GreaterThan(_)) {
                v - y
            } else {
                y - v
            };
            (d > 0.0, (-d).max(0.0) / scale(y))
        }
        Condition::Ratio {
            to,
            at_least,
            at_most,
        } => {
            let Some(y) = other(*to).number() else {
                return (false, 1.0);
            };
            let r = num.unwrap_or(f64::NAN) / y;
            let lo = at_least.map_or(0.0, |l| (l - r).max(0.0) / scale(l));
            let hi = at_most.map_or(0.0, |h| (r - h).max(0.0) / scale(h));
            let ok =
                r.is_finite() && at_least.is_none_or(|l| r >= l) && at_most.is_none_or(|h| r <= h);
            (ok, if r.is_finite() { lo + hi } else { 1.0 })
        }
    }
}

/// The condition as text ("<= 1.6", "> overshoot 200", "ratio to p-dob rms >= 1.5").
fn describe(t: &Target, all: &Targets) -> String {
    let name = |j: usize| all.targets.get(j).map_or("?", |t| t.name.as_str());
    match &t.condition {
        Condition::Near { value, tolerance } => format!("{value} ± {tolerance}"),
        Condition::AtMost(a) => format!("<= {a}"),
        Condition::AtLeast(a) => format!(">= {a}"),
        Condition::Between(a, b) => format!("in [{a}, {b}]"),
        Condition::GreaterThan(j) => format!("> {}", name(*j)),
        Condition::SmallerThan(j) => format!("< {}", name(*j)),
        Condition::Ratio {
            to,
            at_least,
            at_most,
        } => {
            let mut s = format!("ratio to {}", name(*to));
            if let Some(l) = at_least {
                s.push_str(&format!(" >= {l}"));
            }
            if let Some(h) = at_most {
                s.push_str(&format!(" <= {h}"));
            }
            s
        }
        Condition::Is(b) => format!("is {b}"),
        Condition::None(true) => "none".into(),
        Condition::None(false) => "present".into(),
        Condition::Equals(p) => format!("is {p:?}"),
    }
}
