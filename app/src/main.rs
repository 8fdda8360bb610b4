//! `contourlab`: the command line of the contour-tracking workbench.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use contourlab::config::{DEFAULT_PRESET, PRESETS};
use contourlab::experiments::{self, EXPERIMENTS, VariantResult};
use contourlab::telemetry::ViewerTarget;
use contourlab::{Metrics, RunConfig, csv, record};
use serde_json::json;
use sim::{PlantParams, Workpiece};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "contourlab",
    version,
    about = "Force-controlled robotic contour tracking workbench (Özdamar 2016)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// One headless run; prints its metrics.
    Run(RunArgs),
    /// The experiment sets of Section 3.3: `experiment list` or `experiment ID`.
    Experiment(ExperimentArgs),
    /// Wall time and real-time factor of the 150 s Table 3.2 P+DOB run; cost of a tick.
    Bench {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Repeats behind each median.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeats: u32,
    },
    /// Lists the shipped presets.
    Presets,
    /// Runs the 1 kHz loop without the GUI and prints its own timing measurements.
    RtCheck {
        /// Wall-clock seconds to run.
        #[arg(long, default_value_t = 10.0, value_parser = parse_duration, allow_negative_numbers = true)]
        seconds: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Runs loop and telemetry without a window, streaming and/or recording, and reports the
    /// telemetry thread's cost and the process's memory.
    StreamCheck {
        /// Wall-clock seconds to run.
        #[arg(long, default_value_t = 60.0, value_parser = parse_duration, allow_negative_numbers = true)]
        seconds: f64,
        /// Print a line every SECS seconds.
        #[arg(long, default_value_t = 10.0)]
        report: f64,
        /// Record into this folder.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Stream to a viewer at this URL.
        #[arg(long, conflicts_with = "spawn_viewer")]
        connect: Option<String>,
        /// Spawn a viewer from PATH.
        #[arg(long)]
        spawn_viewer: bool,
        /// Geometry rate, Hz.
        #[arg(long, default_value_t = 50.0)]
        geometry_hz: f64,
        /// Time scale (simulated s per real s).
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
    },
    /// Opens the workbench window (the default without a subcommand).
    Gui {
        /// Print frame rate and loop health to stdout every SECS seconds.
        #[arg(long, value_name = "SECS")]
        report: Option<f64>,
        /// Plot window at start, s.
        #[arg(long, default_value_t = 30.0)]
        window: f64,
        /// Time scale at start (simulated s per real s, 0.1 to 20).
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
        /// Stream live to a running Rerun viewer at this URL (e.g. rerun+http://127.0.0.1:9876/proxy).
        #[arg(long, conflicts_with = "no_viewer")]
        connect: Option<String>,
        /// Stream nowhere (by default a viewer is spawned when `rerun` is on PATH).
        #[arg(long)]
        no_viewer: bool,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// A shipped preset (see `contourlab presets`).
    #[arg(long, conflicts_with = "params")]
    preset: Option<String>,
    /// A parameter file (TOML, sections as in assets/presets/).
    #[arg(long)]
    params: Option<PathBuf>,
    /// A workpiece file (TOML, see assets/workpieces/thesis.toml).
    #[arg(long)]
    workpiece: Option<PathBuf>,
    #[command(flatten)]
    sim: SimArgs,
    /// Write every 1 ms sample of every signal to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) of every tick to this file (must not exist).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Geometry rate of the recording, Hz (time series are always at 1 kHz).
    #[arg(long, default_value_t = 50.0)]
    geometry_hz: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// The options every simulated run takes.
#[derive(clap::Args)]
struct SimArgs {
    /// A rig file (TOML) replacing the shipped assets/rig.toml: friction, sensors, contact.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Simulated duration (of each run), s.
    #[arg(long, default_value_t = 150.0, value_parser = parse_duration, allow_negative_numbers = true)]
    duration: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl SimArgs {
    /// The rig: `--rig` or the shipped one.
    fn plant(&self) -> Result<PlantParams> {
        Ok(match &self.rig {
            Some(p) => PlantParams::load(p)?,
            None => PlantParams::default(),
        })
    }
}

#[derive(clap::Args)]
struct ExperimentArgs {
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

fn parse_duration(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v <= 3600.0 {
        Ok(v)
    } else {
        Err(format!("{s} s: the duration must be in (0, 3600] s"))
    }
}

fn load_workpiece(path: Option<&Path>, plant: &PlantParams) -> Result<Workpiece> {
    let arm = &plant.arm;
    match path {
        None => Ok(Workpiece::thesis()),
        Some(p) => Ok(Workpiece::load(
            p,
            arm.reach_max() - plant.contact.tool_radius_m,
            arm.reach_min() + plant.contact.tool_radius_m,
        )?),
    }
}

/// Spawn a viewer when `rerun` is on PATH, else stream nowhere.
fn default_viewer() -> ViewerTarget {
    let on_path = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join("rerun").is_file()))
        .unwrap_or(false);
    if on_path {
        ViewerTarget::Spawn
    } else {
        ViewerTarget::None
    }
}

fn main() {
    contourlab::install_interrupt_handler();
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        None => contourlab::gui::run_window(None, 30.0, 1.0, default_viewer())
            .context("no window (for a headless run: contourlab run)"),
        Some(Command::Gui {
            report,
            window,
            time_scale,
            connect,
            no_viewer,
        }) => {
            if !(0.1..=20.0).contains(&time_scale) {
                bail!("--time-scale {time_scale}: must be in [0.1, 20]");
            }
            let viewer = match (connect, no_viewer) {
                (Some(url), _) => ViewerTarget::Connect(url),
                (None, true) => ViewerTarget::None,
                (None, false) => default_viewer(),
            };
            contourlab::gui::run_window(report, window, time_scale, viewer)
                .context("no window (for a headless run: contourlab run)")
        }
        Some(Command::StreamCheck {
            seconds,
            report,
            record,
            connect,
            spawn_viewer,
            geometry_hz,
            time_scale,
        }) => {
            let wp = Workpiece::thesis();
            let params = RunConfig::preset(DEFAULT_PRESET)?.params_for(&wp);
            let cfg = contourlab::rt::RtConfig {
                time_scale,
                ..contourlab::rt::RtConfig::new(params, PlantParams::default(), wp)
            };
            let viewer = match (connect, spawn_viewer) {
                (Some(u), _) => ViewerTarget::Connect(u),
                (None, true) => ViewerTarget::Spawn,
                (None, false) => ViewerTarget::None,
            };
            let (last, st) = contourlab::telemetry::stream_check(
                cfg,
                viewer,
                record,
                geometry_hz,
                seconds,
                report.max(0.5),
                |r| {
                    println!("{}", serde_json::to_string(r).unwrap_or_default());
                },
            )?;
            println!("{}", serde_json::to_string(&last)?);
            match st.message {
                Some(Ok(m)) => println!("{m}"),
                Some(Err(e)) => bail!("{e}"),
                None => {}
            }
            Ok(())
        }
        Some(Command::RtCheck { seconds, json }) => {
            let wp = Workpiece::thesis();
            let params = RunConfig::preset(DEFAULT_PRESET)?.params_for(&wp);
            let cfg = contourlab::rt::RtConfig::new(params, PlantParams::default(), wp);
            let st = contourlab::rt::rt_check(cfg, seconds)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&st)?);
            } else {
                println!(
                    "1 kHz loop, {seconds} s, Table 3.2 P+DOB run, scheduler {}",
                    st.scheduler
                );
                println!(
                    "  ticks            {:>10}   ({:.1} Hz over the last 0.1 s)",
                    st.ticks, st.achieved_rate_hz
                );
                println!(
                    "  wake lateness    p50 {:>6.0} µs  p99 {:>6.0} µs  max {:>8.1} µs",
                    st.wake_lateness_p50_us, st.wake_lateness_p99_us, st.wake_lateness_max_us
                );
                println!(
                    "  tick compute     p50 {:>6.0} µs  p99 {:>6.0} µs  max {:>8.1} µs",
                    st.tick_compute_p50_us, st.tick_compute_p99_us, st.tick_compute_max_us
                );
                println!(
                    "  overruns {}  missed ticks {}  telemetry drops {}  allocations in ticks {}",
                    st.overruns, st.missed_ticks, st.telemetry_drops, st.tick_allocations
                );
            }
            Ok(())
        }
        Some(Command::Run(a)) => run_cmd(a),
        Some(Command::Experiment(a)) => experiment_cmd(a),
        Some(Command::Bench { json, repeats }) => {
            let b = contourlab::bench::bench(repeats as usize)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "150 s Table 3.2 P+DOB run ({} s simulated, {} substeps/tick, median of {}):",
                    b.simulated_s, b.substeps_per_tick, b.repeats
                );
                println!("  wall time        {:>10.1} ms", b.wall_s * 1e3);
                println!("  real-time factor {:>10.0} x", b.realtime_factor);
                println!("  control tick     {:>10.0} ns", b.tick_ns);
                println!("  plant step (1 ms){:>10.0} ns", b.plant_step_ns);
            }
            Ok(())
        }
        Some(Command::Presets) => {
            for (name, _) in PRESETS {
                let c = RunConfig::preset(name)?;
                println!("{name:28} {}", c.meta.description);
            }
            Ok(())
        }
    }
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let cfg = match (&a.preset, &a.params) {
        (_, Some(p)) => RunConfig::load(p)?,
        (Some(name), None) => RunConfig::preset(name)?,
        (None, None) => RunConfig::preset(DEFAULT_PRESET)?,
    };
    let plant = a.sim.plant()?;
    let wp = load_workpiece(a.workpiece.as_deref(), &plant)?;
    let params = cfg.params_for(&wp);
    let mut writer = match &a.csv {
        None => None,
        Some(path) => {
            let f = std::fs::File::create(path)
                .with_context(|| format!("{}: cannot create the CSV file", path.display()))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "{}", csv::header())
                .with_context(|| format!("{}: write failed", path.display()))?;
            Some(w)
        }
    };
    let mut logger = match &a.save {
        None => None,
        Some(path) => {
            let rec = record::file_stream(path, &format!("run-seed-{}", a.sim.seed))?;
            Some(record::RerunLogger::new(rec, &wp, &plant, a.geometry_hz)?)
        }
    };
    let mut write_err: Option<std::io::Error> = None;
    let mut rrd_err: Option<anyhow::Error> = None;
    let mut tick = 0u64;
    let out = contourlab::run_until(
        &params,
        plant,
        &wp,
        a.sim.duration,
        a.sim.seed,
        contourlab::interrupted,
        |t, truth| {
            if let (Some(w), None) = (writer.as_mut(), write_err.as_ref())
                && let Err(e) = csv::write_row(w, t, truth)
            {
                write_err = Some(e);
            }
            if let (Some(l), None) = (logger.as_mut(), rrd_err.as_ref())
                && let Err(e) = l.push(tick, t, truth)
            {
                rrd_err = Some(e);
            }
            tick += 1;
        },
    );
    if let (Some(l), Some(path)) = (logger.as_mut(), a.save.as_ref()) {
        let done = l.finish();
        if let Some(e) = rrd_err.or(done.err()) {
            bail!(
                "{}: recording failed: {e:#}; what was written before stays readable",
                path.display()
            );
        }
    }
    if let Some(w) = writer.as_mut() {
        let path = a
            .csv
            .as_deref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        if let Some(e) = write_err {
            bail!(
                "{path}: write failed after some rows ({e}); the rows before the failure are in the file"
            );
        }
        w.flush().with_context(|| format!("{path}: write failed"))?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "label": cfg.meta.label, "workpiece": wp.name, "seed": a.sim.seed, "ticks": out.ticks,
                "params": params, "metrics": out.metrics,
            }))?
        );
    } else {
        println!(
            "{} on {} (seed {}, {:.3} s simulated)",
            cfg.meta.label,
            wp.name,
            a.sim.seed,
            out.ticks as f64 * 1e-3
        );
        print_metrics(&out.metrics);
        if let Some(p) = &a.csv {
            println!("wrote {} samples to {}", out.ticks, p.display());
        }
        if let Some(p) = &a.save {
            println!(
                "wrote a Rerun recording of {} ticks to {}",
                out.ticks,
                p.display()
            );
        }
        if contourlab::interrupted() {
            println!(
                "interrupted (Ctrl+C) after {} ticks; the files hold every tick run",
                out.ticks
            );
        }
    }
    Ok(())
}

fn print_metrics(m: &Metrics) {
    let v = serde_json::to_value(m).unwrap_or_default();
    if let Some(obj) = v.as_object() {
        for (k, v) in obj {
            let s = match v.as_f64() {
                Some(x) => format!("{x:.3}"),
                None => v.to_string(),
            };
            println!("  {k:32} {s}");
        }
    }
}

fn experiment_cmd(a: ExperimentArgs) -> Result<()> {
    if a.id == "list" {
        for e in EXPERIMENTS {
            println!("{:14} {}  {}", e.id, e.section, e.title);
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
    let wp = Workpiece::thesis();
    let plant = a.sim.plant()?;
    let results = experiments::run_experiment(
        exp,
        plant,
        &wp,
        a.sim.duration,
        a.sim.seed,
        a.save.as_deref(),
    )?;
    let runs: Vec<&VariantResult> = results.iter().map(|(r, _)| r).collect();
    if a.json {
        let runs: Vec<_> = runs.iter().map(|r| json!({"label": r.label, "preset": r.preset, "params": r.params, "metrics": r.metrics})).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"experiment": exp.id, "runs": runs}))?
        );
        return Ok(());
    }
    println!("Section {}: {}", exp.section, exp.title);
    println!("thesis reports: {}", exp.reported);
    let cols: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
    print!("{:32}", "metric");
    for c in &cols {
        print!(" {c:>24}");
    }
    println!();
    let vals: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| serde_json::to_value(&r.metrics).unwrap_or_default())
        .collect();
    if let Some(keys) = vals.first().and_then(|v| v.as_object()) {
        for k in keys.keys() {
            print!("{k:32}");
            for v in &vals {
                let x = &v[k];
                let s = match x.as_f64() {
                    Some(f) => format!("{f:.3}"),
                    None => x.to_string(),
                };
                print!(" {s:>24}");
            }
            println!();
        }
    }
    Ok(())
}
