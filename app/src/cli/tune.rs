//! `contourlab tune`: searches controller parameters on the twin for the set that minimises an
//! objective of run metrics over every workpiece, rig and seed given ([`sim::tune`]).

use super::calibrate::{SeedList, parse_seeds};
use super::out;
use super::sweep::RigVaryArgs;
use anyhow::{Context, Result, bail};
use sim::PlantParams;
use sim::sweep::rig::rig_cells;
use sim::tune::{Objective, Progress, Scored, TuneProblem, TuneSpace, Tuning, describe_draw, tune};
use std::io::Write as _;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct TuneArgs {
    /// The parameters to vary and their bounds (TOML as assets/tuning/space.toml, the default:
    /// K_v, g_DOB, K_theta, f_bias, K_f, g_q).
    #[arg(long)]
    space: Option<PathBuf>,
    /// How runs are scored (TOML as assets/tuning/objective.toml, the default: RMS velocity and
    /// force errors, contact loss and torque chatter; no safety stop, the end reached).
    #[arg(long)]
    objective: Option<PathBuf>,
    /// A shipped preset the search starts from (see `contourlab presets`; default:
    /// table-3.2-p-dob).
    #[arg(long, conflicts_with = "params")]
    preset: Option<String>,
    /// A parameter file the search starts from.
    #[arg(long)]
    params: Option<PathBuf>,
    /// A workpiece every candidate runs on, a file or a shipped name (repeatable; default: the
    /// thesis piece).
    #[arg(long = "workpiece", value_name = "NAME|FILE")]
    workpieces: Vec<PathBuf>,
    /// The rig (default: the shipped assets/rig.toml); rig values vary around it.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Draw `--rig-samples` rigs from this rig-uncertainty file (TOML as
    /// assets/tuning/rig-uncertainty.toml, the default when --rig-samples is given without
    /// --rig-sample).
    #[arg(long, value_name = "FILE")]
    rig_uncertainty: Option<PathBuf>,
    #[command(flatten)]
    rig_vary: RigVaryArgs,
    /// Seeds every candidate runs on: a range `1-4` or a list `1,3,5`.
    #[arg(long, default_value = "1-4", value_parser = parse_seeds)]
    seeds: SeedList,
    /// Simulated duration of each run, s (a run stops at the contour's end; the default
    /// objective requires reaching it).
    #[arg(long, default_value_t = 150.0, value_parser = super::parse_duration, allow_negative_numbers = true)]
    duration: f64,
    /// Candidates to score, the starting set included.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    budget: u32,
    /// Threads for the runs (default: every core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Write the best set here (a parameter file for `run --params` and the window's Load, with
    /// the score and the search in its comments; must not exist).
    #[arg(long, value_name = "PARAMS.toml")]
    out: Option<PathBuf>,
    /// Print one JSON object: {"baseline": {"params", "score", ...}, "best": {"params", "score",
    /// "metrics", ...}, "evaluations", "wall_s", ...}.
    #[arg(long)]
    json: bool,
}

fn scored_json(s: &Scored) -> serde_json::Value {
    serde_json::json!({
        "params": s.values,
        "score": s.score.score,
        "feasible": s.score.feasible,
        "metrics": s.score.means,
        "stops": s.score.stops,
        "not_ended": s.score.not_ended,
        "runs": s.score.runs,
    })
}

pub(crate) fn tune_cmd(a: TuneArgs) -> Result<()> {
    let space = match &a.space {
        Some(p) => TuneSpace::load(p)?,
        None => TuneSpace::shipped()?,
    };
    let objective = match &a.objective {
        Some(p) => Objective::load(p)?,
        None => Objective::shipped()?,
    };
    let cfg = super::load_config(a.preset.as_deref(), a.params.as_deref())?;
    // The search moves from the starting set; a starting value outside the space would stand
    // for a corner of it that it is not.
    for d in &space.dims {
        let v = (d.spec.get)(&cfg.params);
        if !(d.min..=d.max).contains(&v) {
            bail!(
                "{} = {v} of the starting set ({}) is outside the space's [{}, {}] ({}): widen \
                 the space or start from a set inside it",
                d.spec.path,
                cfg.meta.label,
                d.min,
                d.max,
                a.space
                    .as_ref()
                    .map_or("assets/tuning/space.toml".to_string(), |p| p
                        .display()
                        .to_string())
            );
        }
    }
    let rig = match &a.rig {
        Some(p) => PlantParams::load(p)?,
        None => PlantParams::shipped()?,
    };
    let workpieces = if a.workpieces.is_empty() {
        vec![super::load_workpiece(None, &rig)?]
    } else {
        a.workpieces
            .iter()
            .map(|p| super::load_workpiece(Some(p), &rig))
            .collect::<Result<Vec<_>>>()?
    };
    let uncertainty = || -> Result<Vec<sim::sweep::RigDraw>> {
        Ok(match &a.rig_uncertainty {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("{}: cannot read", p.display()))?;
                sim::tune::rig_uncertainty(&p.display().to_string(), &text)?
            }
            None => sim::tune::shipped_rig_uncertainty()?,
        })
    };
    if a.rig_uncertainty.is_some() && a.rig_vary.rig_samples.is_none() {
        bail!("--rig-uncertainty FILE is drawn from with --rig-samples N: give it");
    }
    if a.rig_uncertainty.is_some() && !a.rig_vary.rig_draws.is_empty() {
        bail!("--rig-uncertainty and --rig-sample both say what to draw: give one");
    }
    let sampling = a.rig_vary.sampling(Some(&uncertainty))?;
    if a.rig_vary.rig_axes.len() > sim::sweep::MAX_AXES {
        bail!("at most {} --rig-param", sim::sweep::MAX_AXES);
    }
    let rigs = rig_cells(&rig, &a.rig_vary.rig_axes, sampling.as_ref())
        .map_err(|e| anyhow::anyhow!(sim::report(&e)))?;
    if let Some(p) = &a.out {
        sim::sink::check_new_file(p)?;
    }
    let seeds = a.seeds.0.clone();
    let problem = TuneProblem {
        base: cfg.params,
        space: &space,
        objective: &objective,
        workpieces: &workpieces,
        rigs: &rigs,
        seeds: &seeds,
        duration_s: a.duration,
        budget: a.budget as usize,
    };
    let mut pool = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("tune-{i}"));
    if let Some(j) = a.jobs {
        pool = pool.num_threads(j as usize);
    }
    let pool = pool.build().context("cannot start the tuning threads")?;
    let bar = super::calibrate::candidates_bar(a.budget, a.json);
    let on_progress = |p: Progress| super::calibrate::show_progress(&bar, p);
    let started = std::time::Instant::now();
    let result = pool.install(|| tune(&problem, &contourlab::interrupted, &on_progress));
    let wall_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let Some(t) = result else {
        bail!("interrupted (Ctrl+C) before the starting set was scored: nothing to report");
    };
    let rig_desc = rig_description(&a, &rigs, sampling.as_ref());
    let wp_names: Vec<&str> = workpieces.iter().map(|w| w.name.as_str()).collect();
    if let Some(p) = &a.out {
        write_params(p, &t, &cfg.meta.label, &wp_names, &seeds, &rig_desc, &a)?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "baseline": scored_json(&t.baseline),
                "best": scored_json(&t.best),
                "evaluations": t.evaluations,
                "wall_s": wall_s,
                "runs_per_candidate": problem.runs_per_candidate(),
                "workpieces": wp_names,
                "seeds": seeds,
                "rigs": rigs.len(),
                "objective": objective,
                "cancelled": t.cancelled,
            }))?
        )?;
    } else {
        print_summary(&t, &space, &problem, wall_s, &wp_names, &rig_desc)?;
        if let Some(p) = &a.out {
            out!("wrote the best set to {}", p.display())?;
        }
    }
    if t.cancelled {
        bail!(
            "interrupted (Ctrl+C) after {} of {} candidates: the best so far is reported",
            t.evaluations,
            a.budget
        );
    }
    Ok(())
}

fn rig_description(
    a: &TuneArgs,
    rigs: &[sim::sweep::RigCell],
    sampling: Option<&sim::sweep::RigSampling>,
) -> String {
    let base = a
        .rig
        .as_ref()
        .map_or("assets/rig.toml".to_string(), |p| p.display().to_string());
    if rigs.len() == 1 && rigs[0].values.is_empty() {
        return format!("the rig {base}");
    }
    let mut parts = Vec::new();
    for ax in &a.rig_vary.rig_axes {
        parts.push(format!(
            "{} {}..{} ({} values)",
            ax.path, ax.from, ax.to, ax.count
        ));
    }
    if let Some(s) = sampling {
        parts.push(format!(
            "{} draws (seed {}) of {}",
            s.count,
            s.seed,
            s.draws
                .iter()
                .map(describe_draw)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    format!("{} rigs around {base}: {}", rigs.len(), parts.join("; "))
}

fn print_summary(
    t: &Tuning,
    space: &TuneSpace,
    problem: &TuneProblem<'_>,
    wall_s: f64,
    wp_names: &[&str],
    rig_desc: &str,
) -> Result<()> {
    out!(
        "{} candidates in {wall_s:.1} s, {} runs each ({} x seeds {:?} x {rig_desc})",
        t.evaluations,
        problem.runs_per_candidate(),
        wp_names.join(", "),
        problem.seeds
    )?;
    let mut rows: Vec<[String; 3]> = vec![["".into(), "start".into(), "best".into()]];
    for d in &space.dims {
        let p = d.spec.path;
        rows.push([
            format!("{p} ({})", d.spec.unit),
            format!("{:.6}", t.baseline.values[p]),
            format!("{:.6}", t.best.values[p]),
        ]);
    }
    for (k, v) in &t.baseline.score.means {
        rows.push([
            format!("mean {k}"),
            format!("{v:.4}"),
            format!("{:.4}", t.best.score.means[k]),
        ]);
    }
    let count = |s: &sim::tune::Score, n: usize| format!("{n}/{}", s.runs);
    rows.push([
        "safety stops".into(),
        count(&t.baseline.score, t.baseline.score.stops),
        count(&t.best.score, t.best.score.stops),
    ]);
    rows.push([
        "end not reached".into(),
        count(&t.baseline.score, t.baseline.score.not_ended),
        count(&t.best.score, t.best.score.not_ended),
    ]);
    rows.push([
        "score".into(),
        format!("{:.4}", t.baseline.score.score),
        format!("{:.4}", t.best.score.score),
    ]);
    let w0 = rows.iter().map(|r| r[0].chars().count()).max().unwrap_or(0);
    let w1 = rows.iter().map(|r| r[1].chars().count()).max().unwrap_or(0);
    for r in &rows {
        out!("{:<w0$}  {:<w1$}  {}", r[0], r[1], r[2])?;
    }
    if !t.best.score.feasible {
        out!("no candidate met the constraints: the best is the one with the lowest score")?;
    }
    Ok(())
}

fn write_params(
    path: &std::path::Path,
    t: &Tuning,
    label: &str,
    wp_names: &[&str],
    seeds: &[u64],
    rig_desc: &str,
    a: &TuneArgs,
) -> Result<()> {
    let body = sim::to_toml(&format!("{label}, tuned"), &t.best.params)
        .context("the tuned set cannot be written as TOML")?
        .replacen(
            "saved from the contourlab workbench",
            "found by contourlab tune (the search in the comments above)",
            1,
        );
    let space = a
        .space
        .as_ref()
        .map_or("assets/tuning/space.toml".to_string(), |p| {
            p.display().to_string()
        });
    let objective = a
        .objective
        .as_ref()
        .map_or("assets/tuning/objective.toml".to_string(), |p| {
            p.display().to_string()
        });
    let mut text = String::new();
    text.push_str(&format!(
        "# contourlab tune, {}: score {:.6} ({}), from {:.6} for the starting set ({label}).\n",
        super::calibrate::today(),
        t.best.score.score,
        if t.best.score.feasible {
            "every run met the constraints"
        } else {
            "NOT every run met the constraints"
        },
        t.baseline.score.score
    ));
    text.push_str(&format!(
        "# {} candidates over {space}, objective {objective}; each on {} x seeds {seeds:?} x \
         {rig_desc}, {} s runs.\n",
        t.evaluations,
        wp_names.join(", "),
        a.duration
    ));
    for (k, v) in &t.best.values {
        text.push_str(&format!("# {k} = {v} (start {})\n", t.baseline.values[k]));
    }
    text.push_str(&body);
    let mut f = sim::sink::create_new(path)?;
    f.write_all(text.as_bytes())
        .with_context(|| format!("{}: write failed", path.display()))?;
    // The file is read back as `run --params` reads it: what was written is a valid set.
    super::load_config(None, Some(path))
        .with_context(|| format!("{}: the written set does not load", path.display()))?;
    Ok(())
}
