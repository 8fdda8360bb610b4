//! `contourlab calibrate`: search the rig values of a space for the rig whose runs show what the
//! targets ask, in parallel, with a progress bar; write the best rig, the score and a table.

use super::out;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use sim::calibrate::{Evaluation, Problem, Progress, Space, TargetWorkpieces, Targets, calibrate};
use sim::{PlantParams, RIG_TOML};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct CalibrateArgs {
    /// Targets file (default: the claims of Section 3.3, assets/calibration/section-3.3.toml).
    #[arg(long)]
    targets: Option<PathBuf>,
    /// Space file: which rig values vary within which bounds (default:
    /// assets/calibration/space.toml).
    #[arg(long)]
    space: Option<PathBuf>,
    /// The rig the search starts from (default: the shipped assets/rig.toml).
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Workpiece (file or shipped name) for the targets that name none, neither themselves
    /// nor by the targets file's top-level `workpiece` (default: the thesis piece).
    #[arg(long)]
    workpiece: Option<PathBuf>,
    /// Seeds every preset runs on: a range `1-4` or a list `1,3,5` (default: the targets
    /// file's, else 1-4).
    #[arg(long, value_parser = parse_seeds)]
    seeds: Option<SeedList>,
    /// Candidates to score, the starting rig included (1: score the starting rig only).
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    budget: u32,
    /// Threads for the runs (default: every core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Write the best rig here (a rig file, with the score and the date in its comments;
    /// must not exist).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object: {"score", "evaluations", "targets": [...], "rig": {...}}.
    #[arg(long)]
    json: bool,
}

/// A list of seeds from the command line.
#[derive(Clone, Debug)]
pub(crate) struct SeedList(pub(crate) Vec<u64>);

/// `1-4` or `1,3,5`; clap shows a refusal as `invalid value ... for '--seeds <SEEDS>'`
/// followed by the error's message.
pub(crate) fn parse_seeds(s: &str) -> Result<SeedList, sim::sweep::SeedsError> {
    sim::sweep::parse_seeds(s).map(SeedList)
}

/// The progress bar of a search over `budget` candidates (hidden with `--json`), for
/// `calibrate` and `tune`.
pub(crate) fn candidates_bar(budget: u32, hidden: bool) -> ProgressBar {
    let bar = if hidden {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(u64::from(budget))
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} candidates  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// A search's progress on its bar.
pub(crate) fn show_progress(bar: &ProgressBar, p: Progress) {
    bar.set_position(p.evaluations as u64);
    bar.set_message(format!("best score {:.4}", p.best_score));
}

pub(crate) use contourlab::today;

pub(crate) fn calibrate_cmd(a: CalibrateArgs) -> Result<()> {
    let targets = match &a.targets {
        Some(p) => Targets::load(p)?,
        None => Targets::shipped()?,
    };
    let space = match &a.space {
        Some(p) => Space::load(p)?,
        None => Space::shipped()?,
    };
    let (base, base_text, base_name) = match &a.rig {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("{}: cannot read", p.display()))?;
            (PlantParams::load(p)?, text, p.display().to_string())
        }
        None => (
            PlantParams::shipped()?,
            RIG_TOML.to_string(),
            "assets/rig.toml".to_string(),
        ),
    };
    let seeds = a.seeds.clone().map(|s| s.0).unwrap_or_else(|| {
        if targets.seeds.is_empty() {
            vec![1, 2, 3, 4]
        } else {
            targets.seeds.clone()
        }
    });
    // The output file is checked before hours of search, not after.
    if let Some(p) = &a.out {
        sim::sink::check_new_file(p)?;
    }
    let default_piece = super::load_workpiece(a.workpiece.as_deref(), &base)?;
    let default_name = default_piece.name.clone();
    let workpieces = TargetWorkpieces::load(&targets, default_piece, &base)?;
    let problem = Problem {
        base,
        space: &space,
        targets: &targets,
        workpieces,
        seeds: &seeds,
        budget: a.budget as usize,
    };
    let mut pool = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("calibrate-{i}"));
    if let Some(j) = a.jobs {
        pool = pool.num_threads(j as usize);
    }
    let pool = pool
        .build()
        .context("cannot start the calibration threads")?;
    let bar = candidates_bar(a.budget, a.json);
    let on_progress = |p: Progress| show_progress(&bar, p);
    let started = std::time::Instant::now();
    let best = pool.install(|| calibrate(&problem, &contourlab::interrupted, &on_progress));
    bar.finish_and_clear();
    let Some(best) = best else {
        bail!("no candidate was scored (cancelled before the first run ended)");
    };
    if let Some(p) = &a.out {
        let header = format!(
            "Calibrated by `contourlab calibrate` on {}: score {:.6} ({} of {} targets held on seeds {:?}),\n{} candidates from {} over {} ({}), targets {}.\n",
            today(),
            best.evaluation.score,
            best.evaluation.held,
            best.evaluation.targets.len(),
            seeds,
            best.evaluations,
            base_name,
            a.space
                .as_ref()
                .map_or("assets/calibration/space.toml".to_string(), |p| p
                    .display()
                    .to_string()),
            space
                .dims
                .iter()
                .zip(&best.values)
                .map(|(d, v)| format!("{} = {v:.6}", d.path))
                .collect::<Vec<_>>()
                .join(", "),
            a.targets
                .as_ref()
                .map_or("assets/calibration/section-3.3.toml".to_string(), |p| p
                    .display()
                    .to_string()),
        );
        let text = space.write_rig(&base_text, &best.rig, &header)?;
        // The written file must load back as the rig that was scored.
        let back = PlantParams::from_toml(&p.display().to_string(), &text)?;
        if back != best.rig {
            bail!(
                "{}: the rig written does not read back as the rig scored",
                p.display()
            );
        }
        let mut f = sim::sink::create_new(p)?;
        f.write_all(text.as_bytes())
            .with_context(|| format!("{}: write failed", p.display()))?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "score": best.evaluation.score,
                "held": best.evaluation.held,
                "evaluations": best.evaluations,
                "cancelled": best.cancelled,
                "seeds": seeds,
                "workpiece": default_name,
                "wall_s": started.elapsed().as_secs_f64(),
                "targets": best.evaluation.targets,
                "values": space.dims.iter().zip(&best.values)
                    .map(|(d, v)| (d.path.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "rig": best.rig,
            }))?
        )?;
        return Ok(());
    }
    print_table(&best.evaluation)?;
    out!("targets without a workpiece of their own ran on: {default_name}")?;
    out!(
        "score {:.4}: {} of {} targets hold on seeds {:?}; {} candidates in {:.1} s{}",
        best.evaluation.score,
        best.evaluation.held,
        best.evaluation.targets.len(),
        seeds,
        best.evaluations,
        started.elapsed().as_secs_f64(),
        if best.cancelled {
            " (interrupted: the best so far)"
        } else {
            ""
        }
    )?;
    for (d, v) in space.dims.iter().zip(&best.values) {
        out!("  {:32} {v:.6}", d.path)?;
    }
    if let Some(p) = &a.out {
        out!("wrote {}", p.display())?;
    }
    Ok(())
}

/// One line per target: held, name, condition, the metric on each seed.
fn print_table(e: &Evaluation) -> Result<()> {
    for t in &e.targets {
        let mark = if t.held { "held  " } else { "MISSED" };
        let name = match &t.workpiece {
            Some(w) => format!("{} (on {w})", t.name),
            None => t.name.clone(),
        };
        out!(
            "{mark} {:34} {:38} {}",
            name,
            format!("{} {}", t.metric, t.target),
            t.values.join("  ")
        )?;
    }
    Ok(())
}
