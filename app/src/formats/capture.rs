//! Captures in the formats other tools open: each `capture-NNN.csv` with, beside it,
//! `capture-NNN.mcap`, `.mat` or `.parquet` as chosen ([`CaptureFormats`]).

use super::{ExtraFormat, SavedFile};
use control::ControllerParams;
use sim::capture::CaptureOutput;
use sim::{CsvSink, Metrics, PlantParams, RecordError, RunEvent, Sample, TickSink, Workpiece};
use std::path::{Path, PathBuf};

/// The formats of a capture: always CSV, and the chosen others, written with the run's
/// parameter set and rig (the set in force when capturing was armed).
pub struct CaptureFormats {
    /// The other formats.
    pub formats: Vec<ExtraFormat>,
    /// The parameter set written into each file.
    pub params: ControllerParams,
    /// The rig.
    pub plant: PlantParams,
    /// The workpiece (for the formats that draw the scene).
    pub workpiece: std::sync::Arc<Workpiece>,
    /// Geometry rate of the MCAP scene channel, Hz.
    pub geometry_hz: f64,
}

/// A capture's sinks: its CSV and its other files.
struct CaptureSinks {
    csv: CsvSink<std::fs::File>,
    others: Vec<SavedFile>,
}

impl TickSink for CaptureSinks {
    fn push(&mut self, s: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        self.csv.push(s, events)?;
        for o in &mut self.others {
            o.push(s, events)?;
        }
        Ok(())
    }
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        for o in &mut self.others {
            o.metrics(time_s, m)?;
        }
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        let csv = self.csv.finish();
        let others: Result<Vec<()>, RecordError> =
            self.others.iter_mut().map(TickSink::finish).collect();
        csv.and(others.map(|_| ()))
    }
}

impl CaptureOutput for CaptureFormats {
    fn paths(&self, stem: &Path) -> Vec<PathBuf> {
        std::iter::once("csv")
            .chain(self.formats.iter().map(|f| f.extension()))
            .map(|ext| stem.with_extension(ext))
            .collect()
    }

    /// Creates the capture's files; when one cannot be created, the ones created before it are
    /// removed again (nothing was written to them).
    fn open(&mut self, stem: &Path) -> Result<Box<dyn TickSink + Send>, RecordError> {
        let csv_path = stem.with_extension("csv");
        let csv = CsvSink::create(&csv_path)?;
        let mut created = vec![csv_path];
        let mut others = Vec::with_capacity(self.formats.len());
        let name = stem
            .file_name()
            .map_or_else(|| "capture".into(), |n| n.to_string_lossy().into_owned());
        for f in &self.formats {
            let path = stem.with_extension(f.extension());
            let file = SavedFile::create(
                &path,
                &name,
                &self.workpiece,
                &self.plant,
                &self.params,
                self.geometry_hz,
            )
            .map_err(|e| match e {
                super::SaveError::Record(r) => r,
                other => RecordError::Write {
                    path: path.clone(),
                    source: std::io::Error::other(other.to_string()),
                },
            });
            match file {
                Ok(file) => {
                    others.push(file);
                    created.push(path);
                }
                Err(e) => {
                    drop((csv, others));
                    for p in &created {
                        let _ = std::fs::remove_file(p);
                    }
                    return Err(e);
                }
            }
        }
        Ok(Box::new(CaptureSinks { csv, others }))
    }
}
