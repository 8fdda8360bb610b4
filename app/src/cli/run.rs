//! `contourlab run`: one headless run, its metrics, and optionally every tick to CSV and `.rrd`
//! and every event to JSON Lines.

use super::{SetupArgs, SimArgs, out};
use anyhow::{Result, bail};
use contourlab::formats::{CaptureFormats, ExtraFormat, SavedFile};
use serde_json::json;
use sim::capture::{CaptureFile, CaptureSpec, Capturer, Condition};
use sim::{CsvSink, EventsSink, Metrics, Recording, RunSetup, Tee};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct RunArgs {
    #[command(flatten)]
    setup: SetupArgs,
    #[command(flatten)]
    sim: SimArgs,
    /// Write every 1 ms sample of every signal to this CSV file (must not exist).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write every tick to this file (must not exist), in the format of its extension: .rrd
    /// (Rerun), .mcap (Foxglove, PlotJuggler), .mat (MATLAB, scipy), .parquet (pandas, polars,
    /// DuckDB); docs/recordings.md.
    #[arg(long, value_name = "FILE.{rrd,mcap,mat,parquet}")]
    save: Option<PathBuf>,
    /// Write every event of the run (started, phase, params, fault, end_of_contour, stopped,
    /// reset, bookmark) to this file, one JSON object per line (must not exist).
    #[arg(long, value_name = "FILE.jsonl")]
    events: Option<PathBuf>,
    /// Put a named marker into the run's events SECS after its start (repeatable): in the
    /// events file, the `.rrd` and the event lines.
    #[arg(long, value_name = "LABEL@SECS")]
    bookmark: Vec<String>,
    /// Triggered capture: on each rising edge of this condition on the signals (e.g.
    /// "force_normal_n < 1", "abs(velocity_error_m_s) > 0.005 and phase == tracking"), write
    /// the ticks from --pre before to --post after it to DIR/capture-NNN.csv (docs/recordings.md).
    #[arg(long, value_name = "CONDITION", requires = "capture_dir")]
    capture: Option<String>,
    /// Seconds before the trigger tick a capture holds.
    #[arg(long, value_name = "SECS", default_value_t = 1.0, requires = "capture")]
    pre: f64,
    /// Seconds after the trigger tick a capture holds.
    #[arg(long, value_name = "SECS", default_value_t = 2.0, requires = "capture")]
    post: f64,
    /// Captures to take at most.
    #[arg(long, value_name = "N", default_value_t = 1, requires = "capture")]
    captures: u32,
    /// Folder of the captures (must exist).
    #[arg(long, value_name = "DIR", requires = "capture")]
    capture_dir: Option<PathBuf>,
    /// Also write each capture in this format beside its CSV (repeatable): mcap, mat,
    /// parquet.
    #[arg(long = "capture-format", value_name = "mcap|mat|parquet", requires = "capture", value_parser = parse_extra_format)]
    capture_format: Vec<ExtraFormat>,
    /// Write the shape the controller measured (the tool centre moved by the tool radius along
    /// the estimated normal) as a workpiece file that --workpiece loads, TOML or SVG by the
    /// extension (must not exist); docs/shape.md.
    #[arg(long, value_name = "FILE.{toml,svg}")]
    save_shape: Option<PathBuf>,
    /// After the run's stop, simulate exactly SECS more (the arm held), instead of until the
    /// arm is at rest (at most 5 s): what the arm does after a stop, in the files.
    #[arg(long, value_name = "SECS")]
    after_stop: Option<f64>,
    /// Geometry rate of the recording, Hz (time series are always at 1 kHz).
    #[arg(long, default_value_t = 50.0)]
    geometry_hz: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run_cmd(a: RunArgs) -> Result<()> {
    if let Some(a) = a.after_stop
        && !(a.is_finite() && (0.0..=3600.0).contains(&a))
    {
        bail!("--after-stop {a}: must be 0 to 3600 s");
    }
    let cfg = a.setup.config()?;
    let plant = a.sim.plant()?;
    let wp = a.setup.workpiece(&plant)?;
    let setup =
        RunSetup::new(cfg.params, plant, wp.clone(), a.sim.seed).with_faults(a.setup.fault_plan()?);
    let bookmarks = a
        .bookmark
        .iter()
        .map(|b| parse_bookmark(b))
        .collect::<Result<Vec<_>>>()?;
    let mut bookmarks = bookmarks;
    bookmarks.sort_by(|x, y| x.0.total_cmp(&y.0));
    let capture_spec = match (&a.capture, &a.capture_dir) {
        (Some(c), Some(dir)) => {
            let spec = CaptureSpec {
                condition: Condition::parse(c)?,
                pre_s: a.pre,
                post_s: a.post,
                captures: a.captures,
                dir: dir.clone(),
            };
            spec.check().map_err(anyhow::Error::msg)?;
            Some(spec)
        }
        _ => None,
    };
    // Every file is created (and checked) before anything runs.
    if let Some(p) = &a.save_shape {
        shape_format(p)?;
        sim::sink::check_new_file(p)?;
    }
    let mut capturer = capture_spec
        .map(|spec| {
            let mut formats = a.capture_format.clone();
            formats.sort_by_key(|f| f.extension());
            formats.dedup();
            let formats = CaptureFormats {
                formats,
                params: setup.params,
                plant,
                workpiece: wp.clone(),
                geometry_hz: a.geometry_hz,
            };
            Capturer::with_output(spec, Box::new(formats))
        })
        .transpose()?;
    let mut capture_error = None;
    let csv = a.csv.as_deref().map(CsvSink::create).transpose()?;
    let events = a.events.as_deref().map(EventsSink::create).transpose()?;
    let rrd = match &a.save {
        Some(path) => Some(SavedFile::create(
            path,
            &format!("run-seed-{}", a.sim.seed),
            &wp,
            &plant,
            &setup.params,
            a.geometry_hz,
        )?),
        None => None,
    };
    let any = csv.is_some() || rrd.is_some() || events.is_some();
    let mut recording = any.then(|| Recording::new(Tee(Tee(csv, events), rrd)));
    let out = setup.run_with_bookmarks(
        a.sim.duration,
        a.after_stop,
        contourlab::interrupted,
        &bookmarks,
        |s, e| {
            if let Some(r) = recording.as_mut() {
                r.push(s, e);
            }
            if let Some(c) = capturer.as_mut()
                && let Err(err) = c.push(s, e)
            {
                // A capture that cannot be written ends the capturing, not the run.
                capture_error = Some(err);
                capturer = None;
            }
        },
    );
    if let Some(c) = capturer.as_mut()
        && let Err(err) = c.finish()
    {
        capture_error = Some(err);
    }
    let captures: Vec<CaptureFile> = capturer.map(|c| c.taken().to_vec()).unwrap_or_default();
    if let Some(r) = recording.as_mut() {
        r.metrics(out.stop_time_s.unwrap_or(out.end_time_s), &out.metrics);
    }
    let rrd_parts = recording
        .as_ref()
        .and_then(|r| r.sink().1.as_ref())
        .map_or(1, SavedFile::part_count);
    let events_written = recording
        .as_ref()
        .and_then(|r| r.sink().0.1.as_ref())
        .map_or(0, EventsSink::written);
    if let Some(r) = recording
        && let Err((e, kept)) = r.finish()
    {
        bail!(
            "{}; the {} ticks before it are in the file",
            sim::report(&e),
            kept.ticks
        );
    }
    let shape_written = match &a.save_shape {
        Some(p) => Some(write_shape(
            p,
            &out.shape,
            &wp,
            &plant,
            &cfg.meta.label,
            a.sim.seed,
        )?),
        None => None,
    };
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "label": cfg.meta.label, "workpiece": wp.name, "seed": a.sim.seed,
                "ticks": out.ticks, "params": setup.params, "metrics": out.metrics,
                "shape": {
                    "points": out.shape.points_m.len(),
                    "file": a.save_shape.as_ref().map(|p| p.display().to_string()),
                    "lines": shape_written,
                },
                "faults": setup.faults.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
                "monitor": {
                    "spikes_rejected": out.monitor.spikes_rejected,
                    "missed_ticks": out.monitor.missed_ticks,
                    "stale_force_ticks": out.monitor.stale_force_ticks,
                },
                "captures": captures.iter().map(|c| json!({
                    "path": c.path.display().to_string(),
                    "also": c.also.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                    "trigger_tick": c.trigger_tick,
                    "trigger_time_s": c.trigger_time_s,
                    "first_tick": c.ticks.0,
                    "last_tick": c.ticks.1,
                    "complete": c.complete,
                })).collect::<Vec<_>>(),
            }))?
        )?;
        return capture_result(capture_error);
    }
    out!(
        "{} on {} (seed {}, {:.3} s simulated)",
        cfg.meta.label,
        wp.name,
        a.sim.seed,
        out.ticks as f64 * 1e-3
    )?;
    print_metrics(&out.metrics)?;
    if !setup.faults.is_empty() {
        let faults: Vec<String> = setup.faults.iter().map(|f| f.to_string()).collect();
        let m = out.monitor;
        out!(
            "faults injected: {}; the monitor rejected {} force readings, counted {} missed \
             ticks and {} ticks on a held force reading",
            faults.join(", "),
            m.spikes_rejected,
            m.missed_ticks,
            m.stale_force_ticks
        )?;
    }
    if let Some(p) = &a.csv {
        out!("wrote {} samples to {}", out.ticks, p.display())?;
    }
    if let Some(p) = &a.events {
        out!("wrote {events_written} events to {}", p.display())?;
    }
    if let (Some(p), Some(lines)) = (&a.save_shape, shape_written) {
        out!(
            "wrote the measured shape ({} points, {lines} lines) to {}",
            out.shape.points_m.len(),
            p.display()
        )?;
    }
    if let Some(p) = &a.save {
        let what = match p.extension().and_then(|e| e.to_str()) {
            Some("mcap") => "an MCAP recording",
            Some("mat") => "a MATLAB recording",
            Some("parquet") => "a Parquet recording",
            _ => "a Rerun recording",
        };
        out!(
            "wrote {what} of {} ticks to {}",
            out.ticks,
            contourlab::rerun_log::parts_label(p, rrd_parts)
        )?;
    }
    if a.capture.is_some() {
        if captures.is_empty() {
            out!("capture: the condition never rose; no capture written")?;
        }
        for (i, c) in captures.iter().enumerate() {
            out!(
                "capture {}: {}{}, trigger at tick {} ({:.3} s), ticks {} to {}{}",
                i + 1,
                c.path.display(),
                c.also
                    .iter()
                    .map(|p| format!(" + {}", p.display()))
                    .collect::<String>(),
                c.trigger_tick,
                c.trigger_time_s,
                c.ticks.0,
                c.ticks.1,
                if c.complete {
                    ""
                } else {
                    " (the run ended before its post-trigger time)"
                }
            )?;
        }
    }
    if contourlab::interrupted() {
        out!(
            "interrupted (Ctrl+C) after {} ticks; the files hold every tick run",
            out.ticks
        )?;
    }
    capture_result(capture_error)
}

/// The run's result when a capture could not be written: an error naming the file (the run
/// itself went to its end, and its files are complete).
fn capture_result(e: Option<sim::RecordError>) -> Result<()> {
    match e {
        Some(e) => bail!("capture stopped: {}", sim::report(&e)),
        None => Ok(()),
    }
}

/// `LABEL@SECS`: a bookmark's label and its time after the run's start.
fn parse_bookmark(text: &str) -> Result<(f64, sim::events::BookmarkLabel)> {
    let Some((label, at)) = text.rsplit_once('@') else {
        bail!("--bookmark {text:?}: write LABEL@SECS, e.g. \"corner@42.5\"");
    };
    let secs: f64 = at
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--bookmark {text:?}: {at:?} is not a time in seconds"))?;
    if !(secs.is_finite() && secs >= 0.0) {
        bail!("--bookmark {text:?}: the time must be 0 s or later");
    }
    let label = label.trim();
    if label.is_empty() {
        bail!("--bookmark {text:?}: the label is empty");
    }
    if label.len() > sim::events::BOOKMARK_LABEL_BYTES {
        bail!(
            "--bookmark {text:?}: the label is longer than {} bytes",
            sim::events::BOOKMARK_LABEL_BYTES
        );
    }
    Ok((secs, sim::events::bookmark_label(label)))
}

/// One line per metric of the table: key, value (3 decimals) and unit.
pub(crate) fn print_metrics(m: &Metrics) -> Result<()> {
    for (spec, v) in m.values() {
        out!("  {:34} {v} {}", spec.key, spec.unit)?;
    }
    Ok(())
}

/// A format captures and recordings are also written in, by its extension.
pub(crate) fn parse_extra_format(s: &str) -> Result<ExtraFormat, String> {
    ExtraFormat::of_extension(s.trim_start_matches('.')).ok_or_else(|| {
        format!("{s:?}: a capture is also written as mcap, mat or parquet (besides its csv)")
    })
}

/// Refuses a `--save-shape` path that is not TOML or SVG, before the run.
fn shape_format(path: &std::path::Path) -> Result<()> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("toml" | "svg") => Ok(()),
        _ => bail!(
            "--save-shape {}: the extension must be .toml or .svg (a workpiece file)",
            path.display()
        ),
    }
}

/// Writes the run's measured shape to `path` as a workpiece file; the number of lines.
fn write_shape(
    path: &std::path::Path,
    shape: &sim::RecoveredShape,
    wp: &sim::Workpiece,
    plant: &sim::PlantParams,
    label: &str,
    seed: u64,
) -> Result<usize> {
    let header = shape.header(
        &wp.name,
        &format!("contourlab run ({label}, seed {seed})"),
        &contourlab::today(),
    );
    shape
        .write_file(path, wp, &header, plant)
        .map_err(|e| anyhow::anyhow!("--save-shape {e}"))
}
