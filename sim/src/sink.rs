//! Where ticks go: a [`TickSink`] takes every tick of a run (CSV here, `.rrd` in the app, both
//! through [`Tee`]); a [`Recording`] wraps one with the tick-sequence check and keeps the first
//! error, so that a failed write stops the writing, never the run.

use crate::error::RecordError;
use crate::rig::Sample;
use crate::signals::SIGNALS;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A destination for every tick of a run.
pub trait TickSink {
    /// Takes one tick.
    fn push(&mut self, sample: &Sample) -> Result<(), RecordError>;
    /// Writes out what is buffered; the sink is complete afterwards.
    fn finish(&mut self) -> Result<(), RecordError>;
}

impl<S: TickSink + ?Sized> TickSink for Box<S> {
    fn push(&mut self, sample: &Sample) -> Result<(), RecordError> {
        (**self).push(sample)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        (**self).finish()
    }
}

/// Both sinks, in order; each is finished even if the other fails (the first error is returned).
pub struct Tee<A, B>(pub A, pub B);

impl<A: TickSink, B: TickSink> TickSink for Tee<A, B> {
    fn push(&mut self, sample: &Sample) -> Result<(), RecordError> {
        self.0.push(sample)?;
        self.1.push(sample)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        let a = self.0.finish();
        let b = self.1.finish();
        a.and(b)
    }
}

/// An optional sink: `None` takes everything and writes nothing.
impl<S: TickSink> TickSink for Option<S> {
    fn push(&mut self, sample: &Sample) -> Result<(), RecordError> {
        self.as_mut().map_or(Ok(()), |s| s.push(sample))
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.as_mut().map_or(Ok(()), TickSink::finish)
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
    for (i, sig) in SIGNALS.iter().enumerate() {
        if i > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{}", (sig.get)(s))?;
    }
    out.write_all(b"\n")
}

/// Every tick as a CSV row under a `name [unit]` header; opens in pandas or MATLAB as it is.
pub struct CsvSink<W: Write> {
    out: W,
    path: PathBuf,
}

impl CsvSink<std::io::BufWriter<std::fs::File>> {
    /// Creates `path` (never overwriting a file) and writes the header.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = create_new(path)?;
        Self::new(std::io::BufWriter::new(file), path)
    }
}

impl<W: Write> CsvSink<W> {
    /// A CSV sink on any writer (`path` names it in errors); writes the header.
    pub fn new(mut out: W, path: &Path) -> Result<Self, RecordError> {
        writeln!(out, "{}", csv_header()).map_err(|source| RecordError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
        })
    }

    /// The writer (for sinks in memory).
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> TickSink for CsvSink<W> {
    fn push(&mut self, s: &Sample) -> Result<(), RecordError> {
        write_csv_row(&mut self.out, s).map_err(|source| RecordError::Write {
            path: self.path.clone(),
            source,
        })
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

    /// Takes one tick; after an error, ignores it. Returns whether it was written.
    pub fn push(&mut self, s: &Sample) -> bool {
        if self.error.is_some() {
            return false;
        }
        if self.last_tick.is_some_and(|last| s.tick != last + 1) {
            self.summary.gaps += 1;
        }
        self.last_tick = Some(s.tick);
        match self.sink.push(s) {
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

    /// Ticks and gaps so far.
    pub fn summary(&self) -> RecordingSummary {
        self.summary
    }

    /// The first error, if writing has failed.
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// The sink.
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
            (Some(e), _) | (None, Err(e)) => Err((e, self.summary)),
            (None, Ok(())) => Ok(self.summary),
        };
        (result, self.sink)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sink that fails after `ok` ticks.
    struct Failing {
        ok: u64,
        seen: u64,
    }

    impl TickSink for Failing {
        fn push(&mut self, _: &Sample) -> Result<(), RecordError> {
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
            r.push(&sample(t));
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
            sink.push(&sample(t)).unwrap();
        }
        let text = String::from_utf8(sink.into_inner()).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("time_s [s],phase_code [1],q1_rad [rad]"));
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
