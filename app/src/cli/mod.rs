//! The command line: argument parsing and dispatch. Output goes through [`out!`] so that a
//! closed pipe (`contourlab ... | head`) ends the program quietly.

mod calibrate;
mod checks;
mod docs;
mod experiment;
mod params;
mod run;
mod slurm;
mod soak;
mod sweep;
mod tune;
mod web;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use contourlab::telemetry::ViewerTarget;
use sim::{PlantParams, Workpiece};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// `writeln!` to stdout, returning the error (a closed pipe among them) instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use out;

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
    Run(run::RunArgs),
    /// The experiment sets of Section 3.3: `experiment list` or `experiment ID`.
    Experiment(experiment::ExperimentArgs),
    /// Wall time and real-time factor of the 150 s Table 3.2 P+DOB run; cost of a tick.
    Bench {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Repeats behind each median.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeats: u32,
    },
    /// What-if sweep: a grid of one or two parameters, times rigs (rig values on a grid and
    /// drawn at random), times seeds, each point a headless run, in parallel; `sweep merge`
    /// joins shards, `--slurm` runs them as a Slurm job array.
    Sweep(sweep::SweepArgs),
    /// Searches rig values for the rig whose runs show what targets ask (Section 3.3 by default).
    Calibrate(calibrate::CalibrateArgs),
    /// Searches controller parameters on the twin for the set that minimises an objective of
    /// run metrics over the workpieces, rigs and seeds given (docs/tuning.md).
    Tune(tune::TuneArgs),
    /// Lists the shipped presets.
    Presets,
    /// Lists the shipped workpieces (`--workpiece NAME` takes any of them) and what each
    /// exercises.
    Workpieces,
    /// The parameter table: every key of a parameter file, its unit, range and default.
    Params,
    /// Runs the 1 kHz loop without the GUI and prints its own timing measurements.
    RtCheck {
        /// Wall-clock seconds to run.
        #[arg(long, default_value_t = 10.0, value_parser = parse_duration, allow_negative_numbers = true)]
        seconds: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Run a what-if sweep on every core in the background meanwhile, at the lowest
        /// priority, as the window's Sweep panel does (to measure what it costs the loop).
        #[arg(long)]
        sweep: bool,
        /// Pin the loop to this core.
        #[arg(long)]
        cpu: Option<usize>,
        /// Then run `cyclictest -m -p 80 -i 1000` (Debian's rt-tests) for as long, where
        /// installed, and print both p99s and their ratio.
        #[arg(long)]
        cyclictest: bool,
    },
    /// Runs loop and telemetry without a window, streaming and/or recording, and reports the
    /// telemetry thread's cost and the process's memory.
    StreamCheck(checks::StreamCheckArgs),
    /// The live loop, telemetry and recording for minutes under random parameter edits,
    /// injected faults, Resets and a viewer that comes and goes, checking the invariants
    /// (every tick recorded, no tick allocation, finite commands, bounded memory); prints a
    /// JSON summary and fails if one broke.
    Soak(soak::SoakArgs),
    /// The 1 kHz loop without a window, streaming live to the Rerun web viewer that
    /// contourlab hosts: prints `web viewer: URL`, serves until Ctrl+C.
    Serve(web::ServeArgs),
    /// A recording (`.rrd`) in the web viewer that contourlab hosts: prints `web viewer: URL`.
    View(web::ViewArgs),
    /// Converts a recording (`.rrd` that contourlab wrote, all its parts) to CSV, MCAP, MAT or
    /// Parquet from its own data (nothing re-simulated); docs/recordings.md.
    Export {
        /// The recording (its first part).
        #[arg(value_name = "IN.rrd")]
        input: PathBuf,
        /// The file to write (must not exist), by its extension; a CSV comes with
        /// OUT.events.jsonl and OUT.params.toml.
        #[arg(value_name = "OUT.{csv,mcap,mat,parquet}")]
        output: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The reference pages generated from the code and the check of the docs' command lines
    /// (for the docs test).
    #[command(hide = true)]
    Docs(docs::DocsArgs),
    /// Opens the workbench window (the default without a subcommand).
    Gui {
        /// Print frame rate and loop health to stdout every SECS seconds.
        #[arg(long, value_name = "SECS")]
        report: Option<f64>,
        /// Plot window at start, s (default: the layout's, else 30).
        #[arg(long, value_name = "SECS")]
        window: Option<f64>,
        /// Window layout to start with: the plots shown and their order, the plot window, the
        /// plots' checkboxes, the panels' widths (as the window's Layout box saves it). Without
        /// it the layout of the last window closed is restored (docs/window.md).
        #[arg(long, value_name = "FILE.toml")]
        layout: Option<PathBuf>,
        /// Time scale at start (simulated s per real s, 0.1 to 20).
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
        /// Stream live to a running Rerun viewer at this URL (e.g. rerun+http://127.0.0.1:9876/proxy).
        #[arg(long, conflicts_with = "no_viewer")]
        connect: Option<String>,
        /// Stream nowhere (by default a viewer is spawned when `rerun` is on PATH).
        #[arg(long)]
        no_viewer: bool,
        #[command(flatten)]
        setup: SetupArgs,
        /// Press Start at launch.
        #[arg(long)]
        start: bool,
        /// Noise seed (as `run --seed`).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// When the run ends, write its metrics as the window has them (the keys of `run
        /// --json`'s `metrics`, with `stop_kind`) to this JSON file.
        #[arg(long, value_name = "FILE.json")]
        summary: Option<PathBuf>,
        /// Close the window when the run ends (after `--summary` is written).
        #[arg(long)]
        exit_at_end: bool,
    },
}

/// What a run is made of, as every command that runs one takes it: the parameter set and the
/// workpiece.
#[derive(clap::Args)]
pub(crate) struct SetupArgs {
    /// A shipped preset (see `contourlab presets`; default: table-3.2-p-dob).
    #[arg(long, conflicts_with = "params")]
    preset: Option<String>,
    /// A parameter file (TOML, sections as in assets/presets/).
    #[arg(long)]
    params: Option<PathBuf>,
    /// A workpiece file (TOML as assets/workpieces/thesis.toml, or SVG) or a shipped one by
    /// name (`contourlab workpieces`; default: the thesis piece).
    #[arg(long)]
    workpiece: Option<PathBuf>,
    /// Inject a fault: KIND[:JOINT]@SECS[+DURATION], seconds after the run's start; repeat
    /// for more. Kinds: force-dropout, force-spike, force-saturation, force-nan,
    /// encoder-jump, encoder-freeze, drive-loss (JOINT 1 or 2, default 1), workpiece-gone,
    /// loop-stall. Without a duration: one reading (force-spike), 50 ms (loop-stall), the
    /// rest of the run (the others). See docs/faults.md.
    #[arg(long = "fault", value_name = "KIND@SECS[+DURATION]")]
    faults: Vec<sim::Fault>,
}

impl SetupArgs {
    /// The injected faults as a plan (at most 16).
    pub(crate) fn fault_plan(&self) -> Result<sim::FaultPlan> {
        Ok(sim::FaultPlan::of(&self.faults)?)
    }

    /// The parameter set ([`load_config`]).
    pub(crate) fn config(&self) -> Result<sim::RunConfig> {
        load_config(self.preset.as_deref(), self.params.as_deref())
    }

    /// The workpiece ([`load_workpiece`]).
    pub(crate) fn workpiece(&self, plant: &PlantParams) -> Result<Arc<Workpiece>> {
        load_workpiece(self.workpiece.as_deref(), plant)
    }
}

/// The options every simulated run takes.
#[derive(clap::Args)]
pub(crate) struct SimArgs {
    /// A rig file (TOML) replacing the shipped assets/rig.toml: friction, sensors, contact.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Simulated duration (of each run), s.
    #[arg(long, default_value_t = 150.0, value_parser = parse_duration, allow_negative_numbers = true)]
    pub(crate) duration: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
}

impl SimArgs {
    /// The rig: `--rig` or the shipped one.
    pub(crate) fn plant(&self) -> Result<PlantParams> {
        Ok(match &self.rig {
            Some(p) => PlantParams::load(p)?,
            None => PlantParams::shipped()?,
        })
    }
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

/// The parameter set: `--params FILE`, else `--preset NAME`, else the default preset.
pub(crate) fn load_config(preset: Option<&str>, params: Option<&Path>) -> Result<sim::RunConfig> {
    Ok(match (preset, params) {
        (_, Some(p)) => sim::RunConfig::load(p)?,
        (Some(name), None) => sim::RunConfig::preset(name)?,
        (None, None) => sim::RunConfig::preset(sim::DEFAULT_PRESET)?,
    })
}

/// The workpiece: a file or the name of a shipped one (`wavy`; checked against the arm's reach
/// with the tool), or the thesis's; refused if the move to its start pose would drive the tool
/// through it ([`Workpiece::check_start_move`]).
pub(crate) fn load_workpiece(path: Option<&Path>, plant: &PlantParams) -> Result<Arc<Workpiece>> {
    let Some(p) = path else {
        let wp = Workpiece::thesis()?.clone();
        wp.check_start_move("assets/workpieces/thesis.toml", plant)?;
        return Ok(Arc::new(wp));
    };
    match Workpiece::by_name_or_file(p, plant) {
        Some(loaded) => Ok(Arc::new(loaded?.0)),
        None => bail!(
            "--workpiece {}: no such file, and no shipped workpiece of that name \
             (contourlab workpieces lists them)",
            p.display()
        ),
    }
}

/// Spawn a viewer when `rerun` is on PATH, else stream nowhere.
fn default_viewer() -> ViewerTarget {
    if contourlab::gui::rerun_box::rerun_on_path() {
        ViewerTarget::Spawn
    } else {
        ViewerTarget::None
    }
}

/// Parses the command line and runs the command.
pub(crate) fn main() -> Result<()> {
    let cli = Cli::parse();
    let window = |opts| {
        contourlab::gui::run_window(opts).context("no window (for a headless run: contourlab run)")
    };
    match cli.command {
        None => window(contourlab::gui::WindowOptions {
            report_every_s: None,
            window_s: None,
            layout: None,
            time_scale: 1.0,
            viewer: default_viewer(),
            loaded: None,
            workpiece: None,
            start: false,
            faults: sim::FaultPlan::default(),
            seed: 1,
            summary: None,
            exit_at_end: false,
        }),
        Some(Command::Gui {
            report,
            window: window_s,
            layout,
            time_scale,
            connect,
            no_viewer,
            setup,
            start,
            seed,
            summary,
            exit_at_end,
        }) => {
            if !(0.1..=20.0).contains(&time_scale) {
                bail!("--time-scale {time_scale}: must be in [0.1, 20]");
            }
            let viewer = match (connect, no_viewer) {
                (Some(url), _) => ViewerTarget::Connect(url),
                (None, true) => ViewerTarget::None,
                (None, false) => default_viewer(),
            };
            // Bad files are refused here, before a window opens, with the same errors as `run`.
            if let Some(p) = &summary {
                sim::sink::check_new_file(p)?;
            }
            let layout = layout
                .map(|p| contourlab::gui::Layout::load(&p))
                .transpose()?;
            let loaded = setup.config()?;
            let plant = PlantParams::shipped()?;
            let workpiece = setup.workpiece(&plant)?;
            window(contourlab::gui::WindowOptions {
                report_every_s: report,
                window_s,
                layout,
                time_scale,
                viewer,
                faults: setup.fault_plan()?,
                loaded: Some(loaded),
                workpiece: Some(workpiece),
                start,
                seed,
                summary,
                exit_at_end,
            })
        }
        Some(Command::StreamCheck(a)) => checks::stream_check_cmd(a),
        Some(Command::Soak(a)) => soak::soak_cmd(a),
        Some(Command::Serve(a)) => web::serve_cmd(a),
        Some(Command::View(a)) => web::view_cmd(a),
        Some(Command::Export {
            input,
            output,
            json,
        }) => export_cmd(&input, &output, json),
        Some(Command::RtCheck {
            seconds,
            json,
            sweep,
            cpu,
            cyclictest,
        }) => checks::rt_check_cmd(&checks::RtCheckArgs {
            seconds,
            json,
            sweep,
            cpu,
            cyclictest,
        }),
        Some(Command::Run(a)) => run::run_cmd(a),
        Some(Command::Experiment(a)) => experiment::experiment_cmd(a),
        Some(Command::Bench { json, repeats }) => checks::bench_cmd(json, repeats),
        Some(Command::Calibrate(a)) => calibrate::calibrate_cmd(a),
        Some(Command::Tune(a)) => tune::tune_cmd(a),
        Some(Command::Sweep(a)) => sweep::sweep_cmd(a),
        Some(Command::Presets) => checks::presets_cmd(),
        Some(Command::Workpieces) => checks::workpieces_cmd(),
        Some(Command::Params) => params::params_cmd(),
        Some(Command::Docs(a)) => docs::docs_cmd(a),
    }
}

fn export_cmd(input: &Path, output: &Path, json: bool) -> Result<()> {
    let e = contourlab::formats::export::export(input, output)?;
    let files: Vec<String> = e.files.iter().map(|f| f.display().to_string()).collect();
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "input": e.parts.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "files": files,
                "rows": e.rows,
                "events": e.events,
                "events_in_recording": e.events_in_recording,
                "metrics": e.metrics,
                "metrics_in_recording": e.metrics_in_recording,
                "metrics_unreadable": e.metrics_unreadable,
            }))?
        )?;
        return Ok(());
    }
    let parts = e.parts.len();
    out!(
        "read {} ({} part{}): {} ticks, {} events{}",
        input.display(),
        parts,
        if parts == 1 { "" } else { "s" },
        e.rows,
        e.events_in_recording,
        match e.metrics_in_recording {
            0 => String::new(),
            1 => ", the run's metrics".into(),
            n => format!(", the metrics of {n} runs"),
        }
    )?;
    out!("wrote {}", files.join(", "))?;
    if e.metrics_unreadable > 0 {
        out!(
            "{} of the runs' metrics had a value that was not finite and are not in the export",
            e.metrics_unreadable
        )?;
    }
    if e.events < e.events_in_recording {
        out!(
            "{} events came after the recording's last tick and are not in the export",
            e.events_in_recording - e.events
        )?;
    }
    Ok(())
}
