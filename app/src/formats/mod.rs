//! Recordings in the formats other tools open, chosen by the file's extension (`run --save`):
//! `.rrd` (Rerun, [`crate::rerun_log::RrdSink`]), `.mcap` ([`McapSink`]: Foxglove, PlotJuggler),
//! `.mat` ([`MatSink`]: MATLAB, `scipy.io.loadmat`), `.parquet` ([`ParquetSink`]: pandas,
//! polars, DuckDB). The layouts are in `docs/recordings.md`.

pub use self::mat::MatSink;
pub use self::mcap::McapSink;
pub use self::parquet::ParquetSink;
use crate::rerun_log::RrdSink;
use control::ControllerParams;
use sim::signals::Row;
use sim::{Metrics, PlantParams, RecordError, RunEvent, Sample, TickSink, Workpiece};
use std::path::Path;

/// An event as the format writers take it: from a live run's [`RunEvent`] or read back from a
/// recording.
#[derive(Clone, Debug, PartialEq)]
pub struct EventRecord {
    /// The tick it belongs to.
    pub tick: u64,
    /// Its simulated time, s.
    pub time_s: f64,
    /// Its JSON object (the events file's line).
    pub json: String,
    /// The line every view shows.
    pub text: String,
}

impl EventRecord {
    /// The record of a run's event.
    pub fn of(e: &RunEvent) -> Self {
        Self {
            tick: e.tick,
            time_s: e.time_s,
            json: serde_json::to_string(e).unwrap_or_default(),
            text: e.kind.to_string(),
        }
    }
}

/// What the MCAP, MAT and Parquet writers take: rows of the signal table with their events,
/// then the metrics; a live run's ticks ([`TickSink`]) and a recording read back
/// (`contourlab export`) go the same way.
pub trait RowSink {
    /// One tick's row and the events at it.
    fn push_row(&mut self, row: &Row, events: &[EventRecord]) -> Result<(), RecordError>;
    /// The run's metrics.
    fn row_metrics(&mut self, metrics: &Metrics) -> Result<(), RecordError>;
    /// Completes the file.
    fn finish_rows(&mut self) -> Result<(), RecordError>;
}

/// Implements [`TickSink`] for a [`RowSink`]: a tick is its row, an event its record.
macro_rules! tick_sink_by_rows {
    ($t:ty) => {
        impl sim::TickSink for $t {
            fn push(
                &mut self,
                s: &sim::Sample,
                events: &[sim::RunEvent],
            ) -> Result<(), sim::RecordError> {
                let records: Vec<super::EventRecord> =
                    events.iter().map(super::EventRecord::of).collect();
                super::RowSink::push_row(self, &sim::signals::row(s), &records)
            }
            fn metrics(&mut self, _time_s: f64, m: &sim::Metrics) -> Result<(), sim::RecordError> {
                super::RowSink::row_metrics(self, m)
            }
            fn finish(&mut self) -> Result<(), sim::RecordError> {
                super::RowSink::finish_rows(self)
            }
        }
    };
}
pub(crate) use tick_sink_by_rows;

mod capture;
pub mod export;
mod mat;
mod mcap;
mod parquet;

pub use capture::CaptureFormats;

/// A format a recorder writes beside its `.rrd`, CSV and events (the window's Record, `serve
/// --record`, captures).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExtraFormat {
    /// MCAP.
    Mcap,
    /// MATLAB (held in memory until the recording ends: 376 bytes per tick, 1.35 GB an hour).
    Mat,
    /// Parquet.
    Parquet,
}

impl ExtraFormat {
    /// Every extra format.
    pub const ALL: [Self; 3] = [Self::Mcap, Self::Mat, Self::Parquet];

    /// Its file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Mcap => "mcap",
            Self::Mat => "mat",
            Self::Parquet => "parquet",
        }
    }

    /// The format of an extension, if it is one.
    pub fn of_extension(ext: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.extension() == ext)
    }
}

/// The extensions `--save` takes.
pub const SAVE_EXTENSIONS: [&str; 4] = ["rrd", "mcap", "mat", "parquet"];

/// A number as JSON: the CSV's digits (shortest round trip), `null` for NaN and infinities.
pub(crate) fn json_number(out: &mut String, x: f64) {
    use std::fmt::Write as _;
    if x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        out.push_str("null");
    }
}

/// The file `--save` writes, by its extension.
pub enum SavedFile {
    /// A Rerun recording.
    Rrd(Box<RrdSink>),
    /// An MCAP file.
    Mcap(Box<McapSink>),
    /// A MATLAB file.
    Mat(Box<MatSink>),
    /// A Parquet file.
    Parquet(Box<ParquetSink>),
}

/// Why a `--save` path cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    /// An extension none of the writers has.
    #[error("{path}: --save writes .rrd, .mcap, .mat or .parquet (by the extension)")]
    Extension {
        /// The file.
        path: String,
    },
    /// The file could not be created.
    #[error(transparent)]
    Record(#[from] RecordError),
}

impl SavedFile {
    /// Creates the file for `path` by its extension (refused if it exists).
    pub fn create(
        path: &Path,
        recording: &str,
        workpiece: &Workpiece,
        plant: &PlantParams,
        params: &ControllerParams,
        geometry_hz: f64,
    ) -> Result<Self, SaveError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("rrd") => Ok(Self::Rrd(Box::new(RrdSink::create(
                path,
                recording,
                workpiece,
                plant,
                params,
                geometry_hz,
            )?))),
            Some("mcap") => Ok(Self::Mcap(Box::new(McapSink::create(
                path,
                params,
                plant,
                geometry_hz,
            )?))),
            Some("mat") => Ok(Self::Mat(Box::new(MatSink::create(path, params)?))),
            Some("parquet") => Ok(Self::Parquet(Box::new(ParquetSink::create(
                path, params, plant,
            )?))),
            _ => Err(SaveError::Extension {
                path: path.display().to_string(),
            }),
        }
    }

    /// The `.rrd`'s parts (1 for the other formats).
    pub fn part_count(&self) -> u32 {
        match self {
            Self::Rrd(r) => r.part_count(),
            _ => 1,
        }
    }

    fn sink(&mut self) -> &mut dyn TickSink {
        match self {
            Self::Rrd(r) => r.as_mut(),
            Self::Mcap(m) => m.as_mut(),
            Self::Mat(m) => m.as_mut(),
            Self::Parquet(p) => p.as_mut(),
        }
    }
}

impl TickSink for SavedFile {
    fn push(&mut self, sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        self.sink().push(sample, events)
    }
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        self.sink().metrics(time_s, m)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.sink().finish()
    }
    fn kept(&self) -> Option<u64> {
        match self {
            Self::Rrd(r) => r.kept(),
            _ => None,
        }
    }
}
