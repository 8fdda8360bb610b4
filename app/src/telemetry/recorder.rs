//! The window's recorder: numbered `.rrd`, CSV and events files in a folder, every tick,
//! gap-checked.

use crate::formats::{ExtraFormat, SavedFile};
use crate::rerun_log::RrdSink;
use control::ControllerParams;
use sim::{
    CsvSink, EventsSink, Metrics, PlantParams, RecordError, Recording, RecordingSummary, RunEvent,
    Sample, Tee, Workpiece,
};
use std::fs::File;
use std::path::{Path, PathBuf};

/// The files of one recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordingPaths {
    /// The Rerun recording (its first part).
    pub rrd: PathBuf,
    /// Every signal at 1 kHz as CSV.
    pub csv: PathBuf,
    /// The run's events, one JSON object per line (as `run --events` writes them).
    pub events: PathBuf,
    /// The parameter set in force when the recording began, as a parameter file (the set's
    /// later changes are in the events); the window's Compare box reads it.
    pub params: PathBuf,
    /// The recording in an extra format (MCAP, MAT or Parquet), when one was chosen.
    pub extra: Option<PathBuf>,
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

/// The sinks of a recording: `.rrd`, then CSV and events, then the extra format.
type Sinks = Tee<RrdSink, Tee<Tee<CsvSink<File>, EventsSink<File>>, Option<SavedFile>>>;

/// An open recording: `.rrd`, CSV and events side by side.
pub(super) struct Recorder {
    recording: Recording<Sinks>,
    pub(super) paths: RecordingPaths,
}

impl Recorder {
    /// Opens `contourlab-NNN.rrd`, `.csv` and `.events.jsonl` in `dir`, NNN the first number
    /// whose files do not exist yet, and writes `contourlab-NNN.params.toml` with `params`,
    /// the set in force.
    pub(super) fn start(
        dir: &Path,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
        params: &ControllerParams,
        extra: Option<ExtraFormat>,
    ) -> Result<Self, RecordError> {
        sim::sink::check_folder(dir)?;
        let mut n = 1;
        let paths = loop {
            let stem = format!("contourlab-{n:03}");
            let p = RecordingPaths {
                rrd: dir.join(format!("{stem}.rrd")),
                csv: dir.join(format!("{stem}.csv")),
                events: dir.join(format!("{stem}.events.jsonl")),
                params: dir.join(format!("{stem}.params.toml")),
                extra: extra.map(|f| dir.join(format!("{stem}.{}", f.extension()))),
                rrd_parts: 1,
            };
            if !p.rrd.exists()
                && !p.csv.exists()
                && !p.events.exists()
                && !p.params.exists()
                && p.extra.as_ref().is_none_or(|e| !e.exists())
            {
                break p;
            }
            n += 1;
        };
        let csv = CsvSink::create(&paths.csv)?;
        let events = match EventsSink::create(&paths.events) {
            Ok(e) => e,
            Err(e) => {
                drop(csv);
                let _ = std::fs::remove_file(&paths.csv);
                return Err(e);
            }
        };
        let rrd = match RrdSink::create(
            &paths.rrd,
            &format!("recording-{n:03}"),
            workpiece,
            plant,
            params,
            geometry_hz,
        ) {
            Ok(r) => r,
            Err(e) => {
                // Nothing was recorded: take the empty CSV and events files away again.
                drop((csv, events));
                let _ = std::fs::remove_file(&paths.csv);
                let _ = std::fs::remove_file(&paths.events);
                return Err(e);
            }
        };
        // The set in force: a parameter file `run --params` and the window load. A failure
        // here is said like the other files' (nothing recorded yet, nothing kept).
        let written = sim::sink::create_new(&paths.params).and_then(|mut f| {
            use std::io::Write as _;
            sim::to_toml(&format!("recording-{n:03}"), params)
                .map_err(std::io::Error::other)
                .and_then(|text| f.write_all(text.as_bytes()))
                .map_err(|source| RecordError::Write {
                    path: paths.params.clone(),
                    source,
                })
        });
        let extra_file = match (&paths.extra, written) {
            (_, Err(e)) => Err(e),
            (None, Ok(())) => Ok(None),
            (Some(p), Ok(())) => SavedFile::create(
                p,
                &format!("recording-{n:03}"),
                workpiece,
                plant,
                params,
                geometry_hz,
            )
            .map(Some)
            .map_err(|e| match e {
                crate::formats::SaveError::Record(r) => r,
                other => RecordError::Write {
                    path: p.clone(),
                    source: std::io::Error::other(other.to_string()),
                },
            }),
        };
        let extra_file = match extra_file {
            Ok(x) => x,
            Err(e) => {
                drop((csv, events, rrd));
                let files = [&paths.csv, &paths.events, &paths.rrd, &paths.params];
                for p in files.into_iter().chain(paths.extra.as_ref()) {
                    let _ = std::fs::remove_file(p);
                }
                return Err(e);
            }
        };
        Ok(Self {
            recording: Recording::new(Tee(rrd, Tee(Tee(csv, events), extra_file))),
            paths,
        })
    }

    /// Takes one tick and its events; the first error stops the writing and is returned once.
    pub(super) fn push(&mut self, s: &Sample, events: &[RunEvent]) -> Result<(), ()> {
        if self.recording.push(s, events) || self.recording.error().is_none() {
            Ok(())
        } else {
            Err(())
        }
    }

    /// Ticks and gaps so far.
    pub(super) fn summary(&self) -> RecordingSummary {
        self.recording.summary()
    }

    /// The `.rrd` sink, for the geometry rate.
    pub(super) fn rrd(&mut self) -> &mut RrdSink {
        &mut self.recording.sink_mut().0
    }

    /// Gives the recording the run's metrics when it ended (the `.rrd`'s document).
    pub(super) fn metrics(&mut self, time_s: f64, m: &Metrics) {
        self.recording.metrics(time_s, m);
    }

    /// The files so far (with the number of `.rrd` parts written).
    pub(super) fn paths(&self) -> RecordingPaths {
        RecordingPaths {
            rrd_parts: self.recording.sink().0.part_count(),
            ..self.paths.clone()
        }
    }

    /// Completes the files.
    pub(super) fn finish(self) -> Result<RecordingSummary, (RecordError, RecordingSummary)> {
        self.recording.finish()
    }
}
