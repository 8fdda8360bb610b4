//! Where ticks go: a [`TickSink`] takes every tick of a run with its events (CSV and the events'
//! JSON Lines here, `.rrd` in the app, together through [`Tee`]); a [`Recording`] wraps one with
//! the tick-sequence check and keeps the first error, so that a failed write stops the writing,
//! never the run.

use crate::error::RecordError;
use crate::events::RunEvent;
use crate::metrics::Metrics;
use crate::sample::Sample;
use crate::signals::SIGNALS;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A destination for every tick of a run.
pub trait TickSink {
    /// Takes one tick and its events (the events belong before the sample).
    fn push(&mut self, sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError>;
    /// Takes the run's metrics when it ended, at simulated time `time_s` (a sink that shows
    /// them, the `.rrd`'s document; others ignore them).
    fn metrics(&mut self, time_s: f64, metrics: &Metrics) -> Result<(), RecordError> {
        let _ = (time_s, metrics);
        Ok(())
    }
    /// Writes out what is buffered; the sink is complete afterwards.
    fn finish(&mut self) -> Result<(), RecordError>;
    /// After a failed write: how many ticks the sink's file holds whole, where it knows (a
    /// buffered sink loses what it had not written out).
    fn kept(&self) -> Option<u64> {
        None
    }
}

impl<S: TickSink + ?Sized> TickSink for Box<S> {
    fn push(&mut self, sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        (**self).push(sample, events)
    }
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        (**self).metrics(time_s, m)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        (**self).finish()
    }
    fn kept(&self) -> Option<u64> {
        (**self).kept()
    }
}

/// Both sinks, in order; each is finished even if the other fails (the first error is returned).
pub struct Tee<A, B>(pub A, pub B);

impl<A: TickSink, B: TickSink> TickSink for Tee<A, B> {
    fn push(&mut self, sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        self.0.push(sample, events)?;
        self.1.push(sample, events)
    }
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        self.0.metrics(time_s, m)?;
        self.1.metrics(time_s, m)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        let a = self.0.finish();
        let b = self.1.finish();
        a.and(b)
    }
    fn kept(&self) -> Option<u64> {
        match (self.0.kept(), self.1.kept()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

/// An optional sink: `None` takes everything and writes nothing.
impl<S: TickSink> TickSink for Option<S> {
    fn push(&mut self, sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        self.as_mut().map_or(Ok(()), |s| s.push(sample, events))
    }
    fn metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RecordError> {
        self.as_mut().map_or(Ok(()), |s| s.metrics(time_s, m))
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.as_mut().map_or(Ok(()), TickSink::finish)
    }
    fn kept(&self) -> Option<u64> {
        self.as_ref().and_then(TickSink::kept)
    }
}

/// The CSV header: `name [unit]` for every signal of [`SIGNALS`].
pub fn csv_header() -> String {
    SIGNALS
        .iter()
        .map(|s| format!("{} [{}]", s.name, s.unit))
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes one tick as a CSV row: every signal, shortest round-trip decimal, SI units.
pub fn write_csv_row(out: &mut impl Write, s: &Sample) -> std::io::Result<()> {
    write_csv_values(out, &crate::signals::row(s))
}

/// Writes a row of the signal table as a CSV row (shortest round-trip decimals: the digits
/// read back are the same number).
pub fn write_csv_values(out: &mut impl Write, row: &[f64]) -> std::io::Result<()> {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{v}")?;
    }
    out.write_all(b"\n")
}

/// Where a CSV sink writes: a writer that can cut itself back to a length, so that a failed
/// write (a full disk) leaves whole rows only.
pub trait CsvOut: Write {
    /// Cuts what was written back to its first `len` bytes; later writes go on from there.
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()>;
}

impl CsvOut for std::fs::File {
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()> {
        use std::io::Seek;
        self.set_len(len)?;
        self.seek(std::io::SeekFrom::Start(len)).map(|_| ())
    }
}

impl CsvOut for Vec<u8> {
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()> {
        self.truncate(usize::try_from(len).unwrap_or(usize::MAX));
        Ok(())
    }
}

/// A disk in memory that takes `room` bytes and then fails with "No space left on device",
/// having written as much of the last write as fitted (as a full disk does): for testing what
/// a full disk does to a recording.
#[derive(Clone, Debug, Default)]
pub struct SmallDisk {
    data: Vec<u8>,
    room: usize,
}

impl SmallDisk {
    /// An empty disk of `room` bytes.
    pub fn new(room: usize) -> Self {
        Self {
            data: Vec::new(),
            room,
        }
    }

    /// What is on it.
    pub fn data(&self) -> &[u8] {
        &self.data
    }
}

impl Write for SmallDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.room - self.data.len());
        if n == 0 && !buf.is_empty() {
            return Err(std::io::Error::from_raw_os_error(28));
        }
        self.data.extend_from_slice(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl CsvOut for SmallDisk {
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()> {
        self.data
            .truncate(usize::try_from(len).unwrap_or(usize::MAX));
        Ok(())
    }
}

/// Bytes of whole rows a CSV sink collects before it writes them out.
const CSV_BUFFER_BYTES: usize = 64 * 1024;

/// Every tick as a CSV row under a `name [unit]` header; opens in pandas or MATLAB as it is.
///
/// Rows are written out in blocks of whole rows; when a write fails (a full disk), the file is
/// cut back to the last whole block, so that it ends with a whole row, and
/// [`TickSink::kept`] says how many ticks it holds.
pub struct CsvSink<W: CsvOut> {
    out: W,
    path: PathBuf,
    buf: Vec<u8>,
    rows_in_buf: u64,
    written_bytes: u64,
    written_rows: u64,
    failed: bool,
}

impl CsvSink<std::fs::File> {
    /// Creates `path` (never overwriting a file) and writes the header.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = create_new(path)?;
        Self::new(file, path)
    }
}

impl<W: CsvOut> CsvSink<W> {
    /// A CSV sink on any such writer (`path` names it in errors); writes the header.
    pub fn new(mut out: W, path: &Path) -> Result<Self, RecordError> {
        let header = format!("{}\n", csv_header());
        out.write_all(header.as_bytes())
            .map_err(|source| RecordError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            buf: Vec::with_capacity(CSV_BUFFER_BYTES + 4096),
            rows_in_buf: 0,
            written_bytes: header.len() as u64,
            written_rows: 0,
            failed: false,
        })
    }

    /// The writer (for sinks in memory), after what is buffered was written to it.
    pub fn into_inner(mut self) -> W {
        let _ = self.write_out();
        self.out
    }

    /// Writes the buffered rows; on failure cuts the file back to its last whole row.
    fn write_out(&mut self) -> Result<(), RecordError> {
        if self.failed {
            return Ok(());
        }
        let result = self
            .out
            .write_all(&self.buf)
            .and_then(|()| self.out.flush());
        match result {
            Ok(()) => {
                self.written_bytes += self.buf.len() as u64;
                self.written_rows += self.rows_in_buf;
                self.buf.clear();
                self.rows_in_buf = 0;
                Ok(())
            }
            Err(source) => {
                self.failed = true;
                // What the failed write left is a partial block: the file ends with the last
                // whole one (best effort; the write error is the one reported).
                let _ = self.out.truncate_to(self.written_bytes);
                Err(RecordError::Write {
                    path: self.path.clone(),
                    source,
                })
            }
        }
    }
}

impl<W: CsvOut> CsvSink<W> {
    /// Takes a row of the signal table (an exported recording's tick).
    pub fn push_row(&mut self, row: &[f64]) -> Result<(), RecordError> {
        write_csv_values(&mut self.buf, row).map_err(|source| RecordError::Write {
            path: self.path.clone(),
            source,
        })?;
        self.rows_in_buf += 1;
        if self.buf.len() >= CSV_BUFFER_BYTES {
            self.write_out()?;
        }
        Ok(())
    }
}

impl<W: CsvOut> TickSink for CsvSink<W> {
    /// A row per tick; the events are not the CSV's (a stop shows in its `stop_code` column).
    fn push(&mut self, s: &Sample, _events: &[RunEvent]) -> Result<(), RecordError> {
        self.push_row(&crate::signals::row(s))
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.write_out()
    }
    fn kept(&self) -> Option<u64> {
        self.failed.then_some(self.written_rows)
    }
}

/// Every event of a run as one JSON object per line (JSON Lines, `run --events FILE.jsonl`):
/// `{"tick", "time_s", "kind", ...}`, see [`RunEvent`]'s serialisation. Each line is written
/// out as it comes (events are rare), so a run that is cut short keeps every event before it.
pub struct EventsSink<W: Write> {
    out: W,
    path: PathBuf,
    line: Vec<u8>,
    written: u64,
}

impl EventsSink<std::fs::File> {
    /// Creates `path` (never overwriting a file).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        Ok(Self::new(create_new(path)?, path))
    }
}

impl<W: Write> EventsSink<W> {
    /// An events sink on any writer (`path` names it in errors).
    pub fn new(out: W, path: &Path) -> Self {
        Self {
            out,
            path: path.to_path_buf(),
            line: Vec::with_capacity(512),
            written: 0,
        }
    }

    /// Events written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// The writer (for sinks in memory).
    pub fn into_inner(self) -> W {
        self.out
    }

    /// Writes one event as a line.
    pub fn write_event(&mut self, e: &RunEvent) -> Result<(), RecordError> {
        let err = |source| RecordError::Write {
            path: self.path.clone(),
            source,
        };
        self.line.clear();
        serde_json::to_writer(&mut self.line, e).map_err(|e| err(e.into()))?;
        self.line.push(b'\n');
        self.out.write_all(&self.line).map_err(err)?;
        self.written += 1;
        Ok(())
    }
}

impl<W: Write> TickSink for EventsSink<W> {
    fn push(&mut self, _sample: &Sample, events: &[RunEvent]) -> Result<(), RecordError> {
        for e in events {
            self.write_event(e)?;
        }
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.out.flush().map_err(|source| RecordError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

/// Creates a new file for writing, refusing an existing one; errors name the path.
pub fn create_new(path: &Path) -> Result<std::fs::File, RecordError> {
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(f) => Ok(f),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(RecordError::Exists {
            path: path.to_path_buf(),
        }),
        Err(source) => Err(RecordError::Create {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Checks, before anything runs, that `path` can be created: its folder exists and is
/// writable and the file does not exist yet. Leaves nothing behind.
pub fn check_new_file(path: &Path) -> Result<(), RecordError> {
    create_new(path)?;
    let _ = std::fs::remove_file(path);
    Ok(())
}

/// Checks that `dir` is an existing folder.
pub fn check_folder(dir: &Path) -> Result<(), RecordError> {
    if dir.is_dir() {
        Ok(())
    } else {
        Err(RecordError::NotAFolder {
            path: dir.to_path_buf(),
        })
    }
}

/// How a recording went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Ticks written.
    pub ticks: u64,
    /// Breaks in the tick sequence seen (should be 0: a recording has every tick).
    pub gaps: u64,
}

/// A sink with the tick-sequence check: counts ticks and gaps, and keeps the first error, after
/// which nothing more is written (what was written stays readable).
pub struct Recording<S: TickSink> {
    sink: S,
    summary: RecordingSummary,
    last_tick: Option<u64>,
    error: Option<RecordError>,
}

impl<S: TickSink> Recording<S> {
    /// Records into `sink`.
    pub fn new(sink: S) -> Self {
        Self {
            sink,
            summary: RecordingSummary::default(),
            last_tick: None,
            error: None,
        }
    }

    /// Takes one tick and its events; after an error, ignores them. Returns whether the tick
    /// was written.
    pub fn push(&mut self, s: &Sample, events: &[RunEvent]) -> bool {
        if self.error.is_some() {
            return false;
        }
        if self.last_tick.is_some_and(|last| s.tick != last + 1) {
            self.summary.gaps += 1;
        }
        self.last_tick = Some(s.tick);
        match self.sink.push(s, events) {
            Ok(()) => {
                self.summary.ticks += 1;
                true
            }
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }

    /// Gives the sink the run's metrics when it ended ([`TickSink::metrics`]); after an error,
    /// ignores them.
    pub fn metrics(&mut self, time_s: f64, m: &Metrics) {
        if self.error.is_none()
            && let Err(e) = self.sink.metrics(time_s, m)
        {
            self.error = Some(e);
        }
    }

    /// Ticks and gaps so far.
    pub fn summary(&self) -> RecordingSummary {
        self.summary
    }

    /// The first error, if writing has failed.
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// The sink.
    pub fn sink(&self) -> &S {
        &self.sink
    }

    /// The sink, mutably.
    pub fn sink_mut(&mut self) -> &mut S {
        &mut self.sink
    }

    /// Completes the files. On error, the first one (a failed write during the run, or a
    /// failed completion) with what was written before it.
    pub fn finish(self) -> Result<RecordingSummary, (RecordError, RecordingSummary)> {
        self.finish_into_sink().0
    }

    /// As [`Recording::finish`], handing the sink back (an in-memory sink's contents).
    #[allow(clippy::type_complexity)]
    pub fn finish_into_sink(
        mut self,
    ) -> (Result<RecordingSummary, (RecordError, RecordingSummary)>, S) {
        let done = self.sink.finish();
        let result = match (self.error.take(), done) {
            (Some(e), _) | (None, Err(e)) => {
                // A buffered sink's file holds fewer ticks than it took.
                let mut kept = self.summary;
                if let Some(k) = self.sink.kept() {
                    kept.ticks = kept.ticks.min(k);
                }
                Err((e, kept))
            }
            (None, Ok(())) => Ok(self.summary),
        };
        (result, self.sink)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A full disk: the first error names the file, the run's later ticks are not written, and
    /// the file ends with a whole row: as many as the recording says it kept.
    #[test]
    fn a_full_disk_leaves_whole_rows_and_says_how_many() {
        let disk = SmallDisk::new(300_000);
        let mut r = Recording::new(CsvSink::new(disk, Path::new("/small/run.csv")).unwrap());
        let mut refused = 0;
        for t in 0..5_000 {
            refused += u64::from(!r.push(&sample(t), &[]));
        }
        assert!(refused > 0, "the disk never filled");
        let (result, sink) = r.finish_into_sink();
        let (e, kept) = result.unwrap_err();
        let text = crate::error::report(&e);
        assert!(
            text.starts_with("/small/run.csv: write failed: No space left on device"),
            "{text}"
        );
        let written = String::from_utf8(sink.out.data().to_vec()).unwrap();
        assert!(written.ends_with('\n'), "a partial row at the end");
        let rows = written.lines().skip(1).collect::<Vec<_>>();
        assert_eq!(rows.len() as u64, kept.ticks);
        assert!(kept.ticks > 100 && kept.ticks < 5_000 - refused + 1);
        let columns = SIGNALS.len();
        assert!(rows.iter().all(|r| r.split(',').count() == columns));
    }

    /// A sink that fails after `ok` ticks.
    struct Failing {
        ok: u64,
        seen: u64,
    }

    impl TickSink for Failing {
        fn push(&mut self, _: &Sample, _: &[RunEvent]) -> Result<(), RecordError> {
            self.seen += 1;
            if self.seen > self.ok {
                Err(RecordError::Write {
                    path: "disk.csv".into(),
                    source: std::io::Error::other("disk full"),
                })
            } else {
                Ok(())
            }
        }
        fn finish(&mut self) -> Result<(), RecordError> {
            Ok(())
        }
    }

    fn sample(tick: u64) -> Sample {
        Sample {
            tick,
            ..Sample::default()
        }
    }

    #[test]
    fn gaps_are_counted_and_the_first_error_is_kept() {
        let mut r = Recording::new(Failing { ok: 3, seen: 0 });
        for t in [0, 1, 3, 4, 5] {
            r.push(&sample(t), &[]);
        }
        assert_eq!(r.summary(), RecordingSummary { ticks: 3, gaps: 1 });
        let (e, kept) = r.finish().unwrap_err();
        assert_eq!(kept.ticks, 3);
        assert!(crate::error::report(&e).contains("disk.csv: write failed: disk full"));
    }

    #[test]
    fn a_csv_row_per_tick_under_the_header() {
        let mut sink = CsvSink::new(Vec::new(), Path::new("mem.csv")).unwrap();
        for t in 0..3 {
            sink.push(&sample(t), &[]).unwrap();
        }
        let text = String::from_utf8(sink.into_inner()).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("time_s [s],phase_code [1],stop_code [1],q1_rad [rad]"));
        assert_eq!(lines[1].split(',').count(), SIGNALS.len());
    }

    #[test]
    fn existing_files_and_missing_folders_are_refused() {
        let dir = std::env::temp_dir().join(format!("contourlab-sink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let existing = dir.join("x.csv");
        std::fs::write(&existing, b"keep me").unwrap();
        let e = CsvSink::create(&existing).err().unwrap();
        assert!(matches!(e, RecordError::Exists { .. }), "{e}");
        assert_eq!(std::fs::read(&existing).unwrap(), b"keep me");
        let e = check_new_file(&dir.join("no/such/y.csv")).unwrap_err();
        assert!(
            crate::error::report(&e).contains("y.csv: cannot create"),
            "{e}"
        );
        assert!(check_folder(&dir.join("missing")).is_err());
        assert!(check_folder(&dir).is_ok());
    }
}
