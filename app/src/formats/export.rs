//! `contourlab export IN.rrd OUT.{csv,mcap,mat,parquet}`: a recording converted from its own
//! data, read back from the `.rrd` ([`crate::rerun_log::read`]), not re-simulated. Each row of
//! the signal table goes to the writer the live run's ticks go to, with the events at its
//! tick (matched by the rig's tick count, which goes on across resets), then the metrics.
//!
//! A CSV export writes, as the window's recorder does, `OUT.csv`, `OUT.events.jsonl` (the
//! events as `run --events` writes them) and `OUT.params.toml` (the set in force when the
//! recording began); the other formats carry their events and parameters inside.

use super::{EventRecord, MatSink, McapSink, ParquetSink, RowSink};
use crate::rerun_log::read::{ReadError, Recording};
use sim::signals::Row;
use sim::{CsvSink, Metrics, PlantParams, RecordError, RunConfig};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The extensions `export` writes.
pub const EXPORT_EXTENSIONS: [&str; 4] = ["csv", "mcap", "mat", "parquet"];

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The input is not a `.rrd`, or the output's extension is not one export writes.
    #[error("{0}")]
    Usage(String),
    /// The recording cannot be read back.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// Its parameter set or rig cannot be read.
    #[error("{path}: {what}: {why}")]
    Document {
        /// The recording.
        path: PathBuf,
        /// Which document.
        what: &'static str,
        /// Why.
        why: String,
    },
    /// An output file cannot be written.
    #[error(transparent)]
    Write(#[from] RecordError),
}

/// What an export wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Exported {
    /// The files written, the asked one first.
    pub files: Vec<PathBuf>,
    /// The `.rrd` parts read.
    pub parts: Vec<PathBuf>,
    /// Rows (ticks) written.
    pub rows: u64,
    /// Events written.
    pub events: usize,
    /// Events the recording holds (those after its last row are not written).
    pub events_in_recording: usize,
    /// The runs' metrics written (a recording holds them for each run that ended in it; a CSV
    /// has no place for them, a `.mat` keeps the last run's).
    pub metrics: usize,
    /// The runs' metrics the recording holds.
    pub metrics_in_recording: usize,
    /// Those that could not be read back (a value that was not finite is `null` in the JSON)
    /// and are left out.
    pub metrics_unreadable: usize,
}

/// A CSV export: the table, the events, the parameter set.
struct CsvExport {
    csv: CsvSink<std::fs::File>,
    events: std::fs::File,
    events_path: PathBuf,
}

impl RowSink for CsvExport {
    fn push_row(&mut self, row: &Row, events: &[EventRecord]) -> Result<(), RecordError> {
        for e in events {
            writeln!(self.events, "{}", e.json).map_err(|source| RecordError::Write {
                path: self.events_path.clone(),
                source,
            })?;
        }
        self.csv.push_row(row)
    }
    fn row_metrics(&mut self, _metrics: &Metrics) -> Result<(), RecordError> {
        Ok(())
    }
    fn finish_rows(&mut self) -> Result<(), RecordError> {
        sim::TickSink::finish(&mut self.csv)
    }
}

fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "export".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}{suffix}"))
}

/// The files an export to `output` writes, the asked one first.
pub fn output_files(output: &Path) -> Vec<PathBuf> {
    match output.extension().and_then(|e| e.to_str()) {
        Some("csv") => vec![
            output.to_path_buf(),
            sibling(output, ".events.jsonl"),
            sibling(output, ".params.toml"),
        ],
        _ => vec![output.to_path_buf()],
    }
}

/// Converts the recording whose first part is `input` (a `.rrd` contourlab wrote) to `output`,
/// in the format of its extension; refuses existing output files before anything is written.
pub fn export(input: &Path, output: &Path) -> Result<Exported, ExportError> {
    let result = export_files(input, output);
    if let Err(e) = &result
        && !matches!(e, ExportError::Usage(_))
    {
        // A failure after the files were created leaves no half file behind (they did not
        // exist before: they were checked).
        if !matches!(e, ExportError::Write(RecordError::Exists { .. })) {
            for f in output_files(output) {
                if created_here(&f, input) {
                    let _ = std::fs::remove_file(f);
                }
            }
        }
    }
    result
}

/// Whether `f` is a file an export from `input` may have created (exists, and is not the input
/// itself).
fn created_here(f: &Path, input: &Path) -> bool {
    f.exists() && f != input
}

fn export_files(input: &Path, output: &Path) -> Result<Exported, ExportError> {
    if input.extension().and_then(|e| e.to_str()) != Some("rrd") {
        return Err(ExportError::Usage(format!(
            "{}: export reads a Rerun recording (.rrd) that contourlab wrote",
            input.display()
        )));
    }
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !EXPORT_EXTENSIONS.contains(&ext) {
        return Err(ExportError::Usage(format!(
            "{}: export writes .csv, .mcap, .mat or .parquet (by the extension)",
            output.display()
        )));
    }
    let files = output_files(output);
    for f in &files {
        sim::sink::check_new_file(f)?;
    }
    let rec = Recording::open(input)?;
    let doc_error = |what, why: String| ExportError::Document {
        path: input.to_path_buf(),
        what,
        why,
    };
    let params = RunConfig::from_toml("run/params", &rec.params_toml)
        .map_err(|e| doc_error("its parameter set (run/params)", e.to_string()))?
        .params;
    let plant = PlantParams::from_toml("run/rig", &rec.rig_toml)
        .map_err(|e| doc_error("its rig (run/rig)", e.to_string()))?;
    // A metric that was not finite is `null` in the JSON and cannot be read back: those
    // metrics are left out (counted in `Exported`).
    let metrics: Vec<(u64, Metrics)> = rec
        .metrics
        .iter()
        .filter_map(|(after, j)| Some((*after, serde_json::from_str(j).ok()?)))
        .collect();
    let mut sink: Box<dyn RowSink> = match ext {
        "csv" => {
            let csv = CsvSink::create(output)?;
            let events = sim::sink::create_new(&files[1])?;
            let mut toml = sim::sink::create_new(&files[2])?;
            toml.write_all(rec.params_toml.as_bytes())
                .map_err(|source| RecordError::Write {
                    path: files[2].clone(),
                    source,
                })?;
            Box::new(CsvExport {
                csv,
                events,
                events_path: files[1].clone(),
            })
        }
        "mcap" => Box::new(McapSink::create(output, &params, &plant, 50.0)?),
        "mat" => Box::new(MatSink::create(output, &params)?),
        _ => Box::new(ParquetSink::create(output, &params, &plant)?),
    };
    let mut next_event = 0;
    let mut next_metrics = 0;
    let mut rows = 0u64;
    let mut write_error = None;
    rec.for_each_row(|tick, row| {
        let from = next_event;
        while rec.events.get(next_event).is_some_and(|e| e.tick <= tick) {
            next_event += 1;
        }
        let mut written = sink.push_row(row, &rec.events[from..next_event]);
        while written.is_ok()
            && let Some((after, m)) = metrics.get(next_metrics)
            && *after <= tick
        {
            written = sink.row_metrics(m);
            next_metrics += 1;
        }
        if let Err(e) = written {
            write_error = Some(e);
            return Err(ReadError::Format {
                path: output.to_path_buf(),
                why: "cannot be written".into(),
            });
        }
        rows += 1;
        Ok(())
    })
    .map_err(|e| match write_error.take() {
        Some(w) => ExportError::Write(w),
        None => ExportError::Read(e),
    })?;
    for (_, m) in &metrics[next_metrics..] {
        sink.row_metrics(m)?;
    }
    sink.finish_rows()?;
    Ok(Exported {
        files,
        parts: rec.parts.clone(),
        rows,
        events: next_event,
        events_in_recording: rec.events.len(),
        // A CSV has no place for them; a .mat keeps the last run's.
        metrics: match ext {
            "csv" => 0,
            "mat" => metrics.len().min(1),
            _ => metrics.len(),
        },
        metrics_in_recording: rec.metrics.len(),
        metrics_unreadable: rec.metrics.len() - metrics.len(),
    })
}
