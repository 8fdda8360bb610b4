//! The window's recorder: numbered `.rrd` and CSV files in a folder, every tick, gap-checked.

use crate::rerun_log::RrdSink;
use sim::{CsvSink, PlantParams, RecordError, Recording, RecordingSummary, Sample, Tee, Workpiece};
use std::fs::File;
use std::path::{Path, PathBuf};

/// The files of one recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordingPaths {
    /// The Rerun recording (its first part).
    pub rrd: PathBuf,
    /// Every signal at 1 kHz as CSV.
    pub csv: PathBuf,
    /// Parts of the Rerun recording so far: `rrd`, then `STEM.2.rrd`, ... (a new part every
    /// 10 minutes of ticks; see [`RrdSink`]).
    pub rrd_parts: u32,
}

impl RecordingPaths {
    /// The `.rrd` file, or its parts ([`crate::rerun_log::parts_label`]).
    pub fn rrd_label(&self) -> String {
        crate::rerun_log::parts_label(&self.rrd, self.rrd_parts)
    }
}

/// An open recording: `.rrd` and CSV side by side.
pub(super) struct Recorder {
    recording: Recording<Tee<RrdSink, CsvSink<File>>>,
    pub(super) paths: RecordingPaths,
}

impl Recorder {
    /// Opens `contourlab-NNN.rrd` and `.csv` in `dir`, NNN the first number whose files do
    /// not exist yet.
    pub(super) fn start(
        dir: &Path,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> Result<Self, RecordError> {
        sim::sink::check_folder(dir)?;
        let mut n = 1;
        let paths = loop {
            let stem = format!("contourlab-{n:03}");
            let p = RecordingPaths {
                rrd: dir.join(format!("{stem}.rrd")),
                csv: dir.join(format!("{stem}.csv")),
                rrd_parts: 1,
            };
            if !p.rrd.exists() && !p.csv.exists() {
                break p;
            }
            n += 1;
        };
        let csv = CsvSink::create(&paths.csv)?;
        let rrd = match RrdSink::create(
            &paths.rrd,
            &format!("recording-{n:03}"),
            workpiece,
            plant,
            geometry_hz,
        ) {
            Ok(r) => r,
            Err(e) => {
                // Nothing was recorded: take the empty CSV away again.
                drop(csv);
                let _ = std::fs::remove_file(&paths.csv);
                return Err(e);
            }
        };
        Ok(Self {
            recording: Recording::new(Tee(rrd, csv)),
            paths,
        })
    }

    /// Takes one tick; the first error stops the writing and is returned once.
    pub(super) fn push(&mut self, s: &Sample) -> Result<(), ()> {
        if self.recording.push(s) || self.recording.error().is_none() {
            Ok(())
        } else {
            Err(())
        }
    }

    /// Ticks and gaps so far.
    pub(super) fn summary(&self) -> RecordingSummary {
        self.recording.summary()
    }

    /// The `.rrd` logger, for events and the geometry rate.
    pub(super) fn rrd(&mut self) -> &mut RrdSink {
        &mut self.recording.sink_mut().0
    }

    /// The files so far (with the number of `.rrd` parts written).
    pub(super) fn paths(&self) -> RecordingPaths {
        RecordingPaths {
            rrd_parts: self.recording.sink().0.part_count(),
            ..self.paths.clone()
        }
    }

    /// Completes both files.
    pub(super) fn finish(self) -> Result<RecordingSummary, (RecordError, RecordingSummary)> {
        self.recording.finish()
    }
}
