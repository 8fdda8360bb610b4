//! Recordings in the formats other tools open, chosen by the file's extension (`run --save`):
//! `.rrd` (Rerun, [`crate::rerun_log::RrdSink`]), `.mcap` ([`McapSink`]: Foxglove, PlotJuggler),
//! `.mat` ([`MatSink`]: MATLAB, `scipy.io.loadmat`), `.parquet` ([`ParquetSink`]: pandas,
//! polars, DuckDB). The layouts are in `docs/recordings.md`.

mod mat;
mod mcap;
mod parquet;

pub use self::mat::MatSink;
pub use self::mcap::McapSink;
pub use self::parquet::ParquetSink;
use crate::rerun_log::RrdSink;
use control::ControllerParams;
use sim::{Metrics, PlantParams, RecordError, RunEvent, Sample, TickSink, Workpiece};
use std::path::Path;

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
