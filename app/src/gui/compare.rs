//! A past recording beside the live run: a CSV or `.rrd` written by contourlab opened into the
//! window as the previous run (drawn faded in the plots, lined up at Start), its parameter set
//! (the `STEM.params.toml` the recorder writes beside it) put on the reference page.
//!
//! What is read: from a CSV, the columns `time_s`, `phase_code` and every plotted signal of the
//! signal table, by their names in the header (`name [unit]`, any order, other columns
//! ignored); from an `.rrd`, its table of signals (`run/table`, every part, the rows in the
//! order of their ticks) or, in a recording written before it had one, from its first part the
//! series `plots/<group>/<leaf>` and `run/phase_code` on `sim_time`, in the order they were
//! written. The run taken is the
//! recording's first: from its first tick that is neither idle nor stopped to the tick before
//! time runs backwards (a Reset or a new Start), at most [`super::HISTORY_SECS`] of it. A run's
//! `time_s` counts from its Start (a Start rewinds the rig to time 0), so the recording lines
//! up with the live run by time alone, also when it began in the middle of its run.

use super::history::History;
use super::metrics::PreviousRun;
use control::ControllerParams;
use sim::RunConfig;
use sim::signals::{self, PLOTTED_LEN};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Why a recording cannot be opened. Nothing in the window changes when it cannot.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpenError {
    /// The file cannot be read.
    #[error("{path}: cannot read")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not a recording of contourlab (another extension, no header, not an `.rrd`).
    #[error("{path}: {why}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A series the window draws is not in the `.rrd`.
    #[error("{path}: no series {entity:?} (an .rrd of contourlab has every plotted signal)")]
    MissingSeries {
        /// The file.
        path: String,
        /// The entity path.
        entity: String,
    },
    /// A column the window draws is not in the header.
    #[error("{path}: no column {column:?} in the header (a CSV of contourlab has every signal)")]
    MissingColumn {
        /// The file.
        path: String,
        /// The column's name.
        column: &'static str,
    },
    /// A value that is not a number.
    #[error("{path}:{line}: column {column:?}: {text:?} is not a number")]
    Number {
        /// The file.
        path: String,
        /// Line number (1 is the header).
        line: usize,
        /// The column's name.
        column: String,
        /// The text found.
        text: String,
    },
    /// The parameter file beside the recording cannot be used.
    #[error("the recording's parameter set")]
    Params(#[source] sim::ConfigError),
}

/// A recording read for the window.
pub struct OpenedRecording {
    /// The run, as the previous run of the window.
    pub previous: PreviousRun,
    /// The recording's parameter set (from `STEM.params.toml`), if it has one.
    pub params: Option<ControllerParams>,
    /// Where that set came from.
    pub params_path: PathBuf,
    /// Ticks taken.
    pub ticks: usize,
}

/// The parameter file the recorder writes beside `csv`: `STEM.params.toml`.
pub fn params_path(csv: &Path) -> PathBuf {
    let stem = csv.file_stem().map(|s| s.to_string_lossy().into_owned());
    csv.with_file_name(format!("{}.params.toml", stem.unwrap_or_default()))
}

/// Opens a recording written by contourlab, a CSV (`run --csv`, the window's Record, `serve
/// --record`, ...) or an `.rrd` (`run --save`, the same recorders), as a previous run of
/// `capacity` rows at most.
pub fn read_recording(path: &Path, capacity: usize) -> Result<OpenedRecording, OpenError> {
    let history = match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => csv_history(path, capacity)?,
        Some("rrd") => rrd_history(path, capacity)?,
        _ => {
            return Err(OpenError::Format {
                path: path.display().to_string(),
                why: "the window opens a contourlab recording: .csv or .rrd".into(),
            });
        }
    };
    let params_path = params_path(path);
    let params = if params_path.exists() {
        Some(
            RunConfig::load(&params_path)
                .map_err(OpenError::Params)?
                .params,
        )
    } else {
        None
    };
    let ticks = history.len();
    Ok(OpenedRecording {
        previous: PreviousRun {
            history,
            metrics: None,
            params,
            // Its run's Start, on its own time (see the module's doc).
            start_s: Some(0.0),
            label: format!("recording {}", path.display()),
        },
        params,
        params_path,
        ticks,
    })
}

/// Takes the recording's rows in order: from the first out of idle until time runs backwards or
/// the history is full. `Ok(false)` once done.
struct RunRows {
    history: History,
    capacity: usize,
    started: bool,
    last_t: f64,
}

impl RunRows {
    fn new(capacity: usize) -> Self {
        Self {
            history: History::new(capacity),
            capacity,
            started: false,
            last_t: f64::NEG_INFINITY,
        }
    }

    /// One row: its time, its phase code and its plotted values (SI, scaled here). Returns
    /// whether to go on.
    fn take(
        &mut self,
        t: f64,
        phase: f64,
        values: impl FnOnce() -> Result<[f32; PLOTTED_LEN], OpenError>,
    ) -> Result<bool, OpenError> {
        if !self.started {
            // Idle ticks, and the stopped ones of a run that ended before the recording
            // began, are not a run.
            if phase == control::Phase::Idle.code() || phase == control::Phase::Stopped.code() {
                return Ok(true);
            }
            self.started = true;
        } else if t < self.last_t || self.history.len() == self.capacity {
            // The run ended with a Reset or a new Start (time runs backwards), or the history
            // is full.
            return Ok(false);
        }
        self.last_t = t;
        self.history.push_values(t, values()?);
        Ok(true)
    }

    fn finish(self, path: &str) -> Result<History, OpenError> {
        if !self.started {
            return Err(OpenError::Format {
                path: path.to_string(),
                why: "no run in it: every tick is idle or stopped".into(),
            });
        }
        Ok(self.history)
    }
}

/// The first run of a CSV recording.
fn csv_history(path: &Path, capacity: usize) -> Result<History, OpenError> {
    let p = path.display().to_string();
    let format = |why: &str| OpenError::Format {
        path: p.clone(),
        why: why.to_string(),
    };
    let read = |source| OpenError::Read {
        path: p.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read)?;
    let mut lines = std::io::BufReader::new(file).lines();
    let header = match lines.next() {
        Some(h) => h.map_err(read)?,
        None => return Err(format("empty file: no header")),
    };
    let names: Vec<String> = header
        .split(',')
        .map(|c| c.split(" [").next().unwrap_or("").trim().to_string())
        .collect();
    let column = |name: &'static str| {
        names
            .iter()
            .position(|n| n == name)
            .ok_or(OpenError::MissingColumn {
                path: p.clone(),
                column: name,
            })
    };
    let time = column("time_s")?;
    let phase = column("phase_code")?;
    let mut plotted = [0usize; PLOTTED_LEN];
    let mut scales = [0.0f64; PLOTTED_LEN];
    for (k, (sig, plot)) in signals::plotted().enumerate() {
        plotted[k] = column(sig.name)?;
        scales[k] = plot.scale;
    }
    let mut rows = RunRows::new(capacity);
    for (i, line) in lines.enumerate() {
        let line = line.map_err(read)?;
        let number = i + 2;
        let cells: Vec<&str> = line.split(',').collect();
        let value = |c: usize| -> Result<f64, OpenError> {
            let text = cells.get(c).copied().unwrap_or("");
            text.trim().parse::<f64>().map_err(|_| OpenError::Number {
                path: p.clone(),
                line: number,
                column: names[c].clone(),
                text: text.to_string(),
            })
        };
        let go_on = rows.take(value(time)?, value(phase)?, || {
            let mut row = [0.0f32; PLOTTED_LEN];
            for (k, v) in row.iter_mut().enumerate() {
                *v = (value(plotted[k])? * scales[k]) as f32;
            }
            Ok(row)
        })?;
        if !go_on {
            break;
        }
    }
    rows.finish(&p)
}

/// The first run of an `.rrd` recording: from its table of signals, or, in a recording written
/// before it had one, from the plotted series (chunk by chunk in the order they were written;
/// the plotted series and the phase codes go out in the same batches, so row k of each is the
/// same tick).
fn rrd_history(path: &Path, capacity: usize) -> Result<History, OpenError> {
    use crate::rerun_log::read::{ReadError, Recording};
    match Recording::open(path) {
        Ok(rec) => table_history(&rec, path, capacity),
        // Written before recordings carried the table: its plotted series.
        Err(ReadError::NoTable { .. }) => series_history(path, capacity),
        Err(e) => Err(open_error(e)),
    }
}

/// A read error as the Compare box says it, naming the part that failed.
fn open_error(e: crate::rerun_log::read::ReadError) -> OpenError {
    use crate::rerun_log::read::ReadError;
    match e {
        ReadError::Io { path, source } => OpenError::Read {
            path: path.display().to_string(),
            source,
        },
        ReadError::Format { path, why } => OpenError::Format {
            path: path.display().to_string(),
            why,
        },
        ReadError::NoTable { path } => OpenError::Format {
            path: path.display().to_string(),
            why: "holds no table of signals (run/table)".into(),
        },
    }
}

/// The first run of an `.rrd` from its table (`run/table`): the rows in the order of their
/// ticks, so that the runs of a recording over Resets stay apart (a chunk's rows come back
/// sorted by `sim_time`, which starts again at every Reset).
fn table_history(
    rec: &crate::rerun_log::read::Recording,
    path: &Path,
    capacity: usize,
) -> Result<History, OpenError> {
    let p = path.display().to_string();
    let phase_at = signals::index("phase_code").expect("the table has the phase");
    let plotted: Vec<(usize, f64)> = signals::SIGNALS
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.plot.map(|plot| (i, plot.scale)))
        .collect();
    let mut rows = RunRows::new(capacity);
    let mut done = false;
    let mut failed = None;
    let read = rec.for_each_row(|_, row| {
        if done {
            return Ok(());
        }
        match rows.take(row[0], row[phase_at], || {
            let mut values = [0.0f32; PLOTTED_LEN];
            for (v, &(i, scale)) in values.iter_mut().zip(&plotted) {
                *v = (row[i] * scale) as f32;
            }
            Ok(values)
        }) {
            Ok(go_on) => done = !go_on,
            Err(e) => {
                failed = Some(e);
                done = true;
            }
        }
        Ok(())
    });
    if let Some(e) = failed {
        return Err(e);
    }
    read.map_err(open_error)?;
    rows.finish(&p)
}

/// The first run of an `.rrd` without a table: its plotted series.
fn series_history(path: &Path, capacity: usize) -> Result<History, OpenError> {
    let p = path.display().to_string();
    let not_rrd = |e: &dyn std::fmt::Display| OpenError::Format {
        path: p.clone(),
        why: format!("not a Rerun recording: {e}"),
    };
    let mut wanted: Vec<String> = signals::plotted()
        .map(|(_, plot)| crate::rerun_log::series_path(plot))
        .collect();
    wanted.push(crate::rerun_log::PHASE_PATH.to_string());
    // (times in ns, values) per wanted series, in the order written.
    let mut series: Vec<(Vec<i64>, Vec<f64>)> = vec![Default::default(); wanted.len()];
    let scalars = rerun::Scalars::descriptor_scalars().component;
    crate::rerun_log::read::for_each_chunk(path, |chunk| {
        let entity = crate::rerun_log::read::entity(chunk);
        let Some(k) = wanted.iter().position(|w| entity == *w) else {
            return Ok(());
        };
        let Some(times) = chunk
            .timelines()
            .get(&rerun::TimelineName::from(crate::rerun_log::SIM_TIMELINE))
            .map(|t| t.times_raw().to_vec())
        else {
            return Ok(());
        };
        let (ts, vs) = &mut series[k];
        ts.extend(times);
        vs.extend(chunk.iter_slices::<f64>(scalars).flat_map(|s| s.to_vec()));
        Ok(())
    })
    .map_err(open_error)?;
    for (w, (ts, vs)) in wanted.iter().zip(&series) {
        if ts.is_empty() && w == crate::rerun_log::PHASE_PATH {
            return Err(not_rrd(&format!(
                "no series {w:?}: written before recordings carried the phase; open its CSV"
            )));
        }
        if ts.is_empty() {
            return Err(OpenError::MissingSeries {
                path: p.clone(),
                entity: w.clone(),
            });
        }
        if ts.len() != vs.len() || ts.len() != series[0].0.len() {
            return Err(not_rrd(&format!(
                "series {w:?} has {} rows where the others have {}",
                vs.len(),
                series[0].0.len()
            )));
        }
    }
    let (phases, plotted) = series.split_last().expect("the phase series is there");
    let mut rows = RunRows::new(capacity);
    for (i, (&t_ns, &phase)) in phases.0.iter().zip(&phases.1).enumerate() {
        let go_on = rows.take(t_ns as f64 * 1e-9, phase, || {
            let mut row = [0.0f32; PLOTTED_LEN];
            for (v, (_, vs)) in row.iter_mut().zip(plotted) {
                // Already in the plot's unit (as the series are logged).
                *v = vs[i] as f32;
            }
            Ok(row)
        })?;
        if !go_on {
            break;
        }
    }
    rows.finish(&p)
}

/// The Compare box's state: the path field and the last result.
#[derive(Default)]
pub struct CompareBox {
    /// The path field.
    pub path: String,
    /// The last open's result.
    pub message: Option<super::StatusLine>,
}

impl CompareBox {
    /// The box: a path and Open; returns the path to open when Open was pressed.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Option<String> {
        ui.heading("Compare");
        let mut open = None;
        ui.horizontal(|ui| {
            let l = ui.label("recording");
            ui.add(
                egui::TextEdit::singleline(&mut self.path)
                    .hint_text("contourlab-001.csv or .rrd")
                    .desired_width(200.0),
            )
            .labelled_by(l.id);
        });
        if ui
            .button("Open as previous run")
            .on_hover_text(
                "a recording (.csv or .rrd) drawn faded behind the live run, lined up at Start; \
                 its parameter set (STEM.params.toml beside it) on the reference page",
            )
            .clicked()
        {
            open = Some(self.path.trim().to_string());
        }
        if let Some(m) = &self.message {
            ui.label(super::top_bar::status_text(m));
        }
        open
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows `(t, phase)`; the values are the row's index.
    fn read(rows: &[(f64, control::Phase)], capacity: usize) -> Result<Vec<f64>, OpenError> {
        let mut r = RunRows::new(capacity);
        for (i, (t, phase)) in rows.iter().enumerate() {
            let go_on = r.take(*t, phase.code(), || Ok([i as f32; PLOTTED_LEN]))?;
            if !go_on {
                break;
            }
        }
        let h = r.finish("r.csv")?;
        Ok(h.rows_in(f64::MIN, f64::MAX)
            .map(|r| f64::from(r.values[0]))
            .collect())
    }

    #[test]
    fn the_first_run_is_taken_from_its_first_moving_tick_to_a_reset() {
        use control::Phase::{BiasCapture, Idle, Stopped, Tracking};
        // The stopped tail of a run before the recording, a Reset (time back to 0), idle, a
        // Start (time back to 0), the run, a Reset.
        let rows = [
            (40.0, Stopped),
            (40.001, Stopped),
            (0.0, Idle),
            (0.001, Idle),
            (0.0, BiasCapture),
            (0.001, Tracking),
            (0.002, Stopped),
            (0.0, Idle),
        ];
        assert_eq!(read(&rows, 100).unwrap(), vec![4.0, 5.0, 6.0]);
        // At most `capacity` rows.
        assert_eq!(read(&rows, 2).unwrap(), vec![4.0, 5.0]);
        let idle = [(0.0, Idle), (0.001, Idle)];
        let e = read(&idle, 10).unwrap_err().to_string();
        assert_eq!(e, "r.csv: no run in it: every tick is idle or stopped");
    }
}
