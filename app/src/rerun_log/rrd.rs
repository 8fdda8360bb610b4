//! `.rrd` recordings: a [`RerunLogger`] on a file stream, batched for files and written in
//! parts ([`RrdSink`]).

use super::file_sink::RrdFileSink;
use super::{APP_ID, RerunError, RerunLogger};
use control::ControllerParams;
use rerun::RecordingStream;
use sim::{Metrics, PlantParams, RecordError, RunEvent, Sample, TickSink, Workpiece};
use std::path::{Path, PathBuf};

/// Batch size of `send_columns` in a file recording, ticks (ten seconds at 1 kHz; a file is
/// not watched live, so bigger batches cost nothing).
pub const FILE_BATCH_TICKS: usize = 10_000;

/// Batching of file streams: rerun's chunk batcher cuts the geometry's chunks every 10 s of
/// wall time instead of its default 0.2 s.
///
/// Why: rerun's file sink keeps one manifest entry per chunk in memory until the file closes,
/// to write the footer (upstream issue #12623), about 1 KB each. With rerun's defaults and
/// one-second series batches a recording made ~3,700 chunks a minute and the process grew by
/// ~3.4 MiB a minute; with these batches ~20x fewer chunks (docs/recordings.md,
/// "Memory"). The footer is kept: `rerun rrd verify` requires it, and it gives the viewer fast
/// random access.
pub const FILE_BATCHER: rerun::log::ChunkBatcherConfig = rerun::log::ChunkBatcherConfig {
    flush_tick: std::time::Duration::from_secs(10),
    ..rerun::log::ChunkBatcherConfig::DEFAULT
};

/// A stream that writes an `.rrd` file (refusing an existing one), batched by
/// [`FILE_BATCHER`], through an [`RrdFileSink`] (which keeps room for the file's end on a
/// disk that fills); the sink is returned beside it, for its state and to close the file.
pub fn file_stream(
    path: &Path,
    recording_id: &str,
) -> Result<(RecordingStream, RrdFileSink), RecordError> {
    sim::sink::check_new_file(path)?;
    let sink = RrdFileSink::create(path).map_err(|source| RecordError::Create {
        path: path.to_path_buf(),
        source,
    })?;
    stream_on(sink, recording_id)
}

/// A stream batched by [`FILE_BATCHER`] into the file sink `sink`.
fn stream_on(
    sink: RrdFileSink,
    recording_id: &str,
) -> Result<(RecordingStream, RrdFileSink), RecordError> {
    let path = sink.path().to_path_buf();
    let sinks: Vec<Box<dyn rerun::sink::LogSink>> = vec![Box::new(sink.clone())];
    let rec = rerun::RecordingStreamBuilder::new(APP_ID)
        .recording_id(recording_id)
        .batcher_config(FILE_BATCHER)
        .set_sinks(sinks)
        .map_err(|e| RecordError::Rerun {
            path,
            source: Box::new(e),
        })?;
    Ok((rec, sink))
}

/// Ticks per part of a `.rrd` recording (10 minutes at 1 kHz); see [`RrdSink`].
pub const ROLL_EVERY_TICKS: u64 = 600_000;

/// The file of part `n` (1-based) of a recording whose first part is `first`:
/// `run.rrd`, `run.2.rrd`, `run.3.rrd`, ...
pub fn part_path(first: &Path, n: u32) -> PathBuf {
    if n <= 1 {
        return first.to_path_buf();
    }
    let stem = first
        .file_stem()
        .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    first.with_file_name(format!("{stem}.{n}.rrd"))
}

/// A recording of `parts` parts whose first is `first`, as messages name it: `a.rrd`,
/// `a.rrd (+ a.2.rrd)`, `a.rrd (+ a.2.rrd .. a.3.rrd)`.
pub fn parts_label(first: &Path, parts: u32) -> String {
    let label = first.display();
    match parts {
        0 | 1 => label.to_string(),
        2 => format!("{label} (+ {})", part_path(first, 2).display()),
        n => format!(
            "{label} (+ {} .. {})",
            part_path(first, 2).display(),
            part_path(first, n).display()
        ),
    }
}

/// A `.rrd` recording of every tick: a [`RerunLogger`] on a file stream.
///
/// A long recording is written in parts of [`ROLL_EVERY_TICKS`] ticks, `run.rrd`, `run.2.rrd`,
/// ... ([`part_path`]), each a complete file with its own footer and the static workpiece,
/// all with the same recording id, so that `rerun run.rrd run.*.rrd` (or `contourlab view
/// run.rrd`) opens them as one recording. Rerun's file sink keeps an index entry per chunk in
/// memory until its file closes (upstream issue #12623); a roll swaps the stream's sink for the
/// next file ([`RerunLogger::continue_in_sink`]), which closes the part and frees its index, so
/// memory stays flat however long the recording (with [`crate::bound_malloc_arenas`]).
pub struct RrdSink {
    logger: RerunLogger,
    path: PathBuf,
    roll_every_ticks: u64,
    ticks_in_part: u64,
    parts: u32,
    /// The current part's file sink: its state is read every tick (one atomic load), and it
    /// is closed to end the part.
    file: RrdFileSink,
}

impl RrdSink {
    /// Creates `path` (never overwriting) for a run on `workpiece` with `plant`, `params` the
    /// set in force (the file holds every tick's row of the signal table, the set, the rig
    /// and the events' JSON: what `contourlab export` reads back).
    pub fn create(
        path: &Path,
        recording_id: &str,
        workpiece: &Workpiece,
        plant: &PlantParams,
        params: &ControllerParams,
        geometry_hz: f64,
    ) -> Result<Self, RecordError> {
        let stream = file_stream(path, recording_id)?;
        Self::on_stream(
            stream,
            path,
            recording_id,
            workpiece,
            plant,
            params,
            geometry_hz,
        )
    }

    /// As [`RrdSink::create`], the first part written to `store` (a disk of a given size in
    /// tests, [`super::file_sink::SmallVolume`]); later parts are files beside `path`.
    pub fn create_on(
        store: impl super::file_sink::RrdStore,
        path: &Path,
        recording_id: &str,
        workpiece: &Workpiece,
        plant: &PlantParams,
        params: &ControllerParams,
        geometry_hz: f64,
    ) -> Result<Self, RecordError> {
        let sink = RrdFileSink::on(path, store).map_err(|source| RecordError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let stream = stream_on(sink, recording_id)?;
        Self::on_stream(
            stream,
            path,
            recording_id,
            workpiece,
            plant,
            params,
            geometry_hz,
        )
    }

    fn on_stream(
        (rec, file): (RecordingStream, RrdFileSink),
        path: &Path,
        recording_id: &str,
        workpiece: &Workpiece,
        plant: &PlantParams,
        params: &ControllerParams,
        geometry_hz: f64,
    ) -> Result<Self, RecordError> {
        let rerun_error = |source| RecordError::Rerun {
            path: path.to_path_buf(),
            source,
        };
        let logger = RerunLogger::new(rec, workpiece, plant, geometry_hz)
            .map_err(rerun_error)?
            .with_batch_ticks(FILE_BATCH_TICKS)
            .with_table(recording_id, params, plant)
            .and_then(RerunLogger::with_geometry_columns)
            .map_err(rerun_error)?;
        Ok(Self {
            logger,
            path: path.to_path_buf(),
            roll_every_ticks: ROLL_EVERY_TICKS,
            ticks_in_part: 0,
            parts: 1,
            file,
        })
    }

    /// Starts a new part every `ticks` ticks instead of every [`ROLL_EVERY_TICKS`] (at least
    /// one batch of series, [`FILE_BATCH_TICKS`]).
    pub fn with_roll_every_ticks(mut self, ticks: u64) -> Self {
        self.roll_every_ticks = ticks.max(FILE_BATCH_TICKS as u64);
        self
    }

    /// The first part's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How many parts were started so far.
    pub fn part_count(&self) -> u32 {
        self.parts
    }

    /// The files written so far, first part first.
    pub fn parts(&self) -> Vec<PathBuf> {
        (1..=self.parts).map(|n| part_path(&self.path, n)).collect()
    }

    /// The logger (for the geometry rate).
    pub fn logger_mut(&mut self) -> &mut RerunLogger {
        &mut self.logger
    }

    fn error(&self, source: RerunError) -> RecordError {
        RecordError::Rerun {
            path: part_path(&self.path, self.parts),
            source,
        }
    }

    /// Closes the current part (its footer written, its index freed) and continues in the
    /// next file.
    fn roll(&mut self) -> Result<(), RecordError> {
        let next = part_path(&self.path, self.parts + 1);
        sim::sink::check_new_file(&next)?;
        let file = RrdFileSink::create(&next).map_err(|source| RecordError::Create {
            path: next.clone(),
            source,
        })?;
        let old = std::mem::replace(&mut self.file, file.clone());
        self.logger
            .continue_in_sink(Box::new(file))
            .map_err(|e| self.error(e))?;
        old.close();
        self.parts += 1;
        self.ticks_in_part = 0;
        // The old part's end could not be written (its disk is full): said as its failure.
        self.part_failed(&old)
    }

    /// The part's write failure (its disk out of room), as the recording's error naming it.
    fn part_failed(&self, file: &RrdFileSink) -> Result<(), RecordError> {
        match file.state().error() {
            None => Ok(()),
            Some(source) => Err(RecordError::Write {
                path: file.path().to_path_buf(),
                source,
            }),
        }
    }
}

impl TickSink for RrdSink {
    fn push(&mut self, s: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        // A full part rolls when the next tick comes, so that a recording never ends on an
        // empty part and a tick that could not be written is not counted.
        if self.ticks_in_part >= self.roll_every_ticks {
            self.roll()?;
        }
        self.part_failed(&self.file)?;
        self.logger.push(s, events).map_err(|e| self.error(e))?;
        self.ticks_in_part += 1;
        Ok(())
    }
    /// The run's metrics as a document at `metrics`, in the current part.
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        self.logger
            .log_metrics(time_s, m)
            .map_err(|e| self.error(e))
    }
    /// Sends what is buffered, then ends the part's file (its footer written into the room
    /// kept for it); a failure of the part's writing (its disk out of room) is returned here.
    fn finish(&mut self) -> Result<(), RecordError> {
        let sent = self.logger.finish().map_err(|e| self.error(e));
        self.file.close();
        sent.and(self.part_failed(&self.file))
    }
}
