//! Triggered capture, as a recorder trigger of ControlDesk or an oscilloscope's single shot: a
//! condition on the signals of the signal table ([`Condition`]), a pre-trigger and a
//! post-trigger time, how many captures, and auto-numbered files ([`Capturer`]).
//!
//! A condition reads like `force_normal_n < 1`, `abs(velocity_error_m_s) > 0.005`,
//! `phase == stopped`, or several joined with `and`, `or`, `not` and parentheses:
//!
//! ```text
//! condition := or
//! or        := and ("or" and)*            ("||" too)
//! and       := not ("and" not)*           ("&&" too)
//! not       := "not" not | compare        ("!" too)
//! compare   := sum (("<" | "<=" | ">" | ">=" | "==" | "!=") sum)?
//! sum       := product (("+" | "-") product)*
//! product   := unary (("*" | "/") unary)*
//! unary     := "-" unary | atom
//! atom      := NUMBER | SIGNAL | PHASE | "abs" "(" or ")" | "(" or ")"
//! ```
//!
//! `SIGNAL` is any column of the signal table (`sim::signals::SIGNALS`, SI units, flags 0 or 1),
//! `phase` is `phase_code`, and a phase's name (`idle`, `bias_capture`, `move_to_start`,
//! `settle`, `approach`, `tracking`, `stopped`) is its code, so `phase == tracking` reads as it
//! says. The whole condition must be a comparison or a logical combination of them. A capture
//! fires on the condition's rising edge (false at the tick before, true at this one; at the
//! first tick a true condition fires), and takes the ticks from `pre` before the trigger tick to
//! `post` after it. It is evaluated on the recorded stream (the headless run's ticks, the
//! telemetry thread's lossless stream in the window), never on the 1 kHz thread.

mod condition;

pub use condition::{Condition, ConditionError};

use crate::error::RecordError;
use crate::events::RunEvent;
use crate::sample::{CONTROL_DT_SECS, Sample};
use crate::sink::{CsvSink, TickSink};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// What to capture.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureSpec {
    /// The trigger.
    pub condition: Condition,
    /// Seconds before the trigger tick.
    pub pre_s: f64,
    /// Seconds after the trigger tick.
    pub post_s: f64,
    /// Captures to take (the capturer disarms after the last).
    pub captures: u32,
    /// Where the files go (`capture-NNN.csv`, and the other formats of the capturer's
    /// [`CaptureOutput`]).
    pub dir: PathBuf,
}

/// Longest pre- or post-trigger time, s.
pub const MAX_CAPTURE_SECS: f64 = 600.0;

impl CaptureSpec {
    /// Checks the times and the count (the condition is checked when it is parsed).
    pub fn check(&self) -> Result<(), String> {
        for (what, v) in [("--pre", self.pre_s), ("--post", self.post_s)] {
            if !(v.is_finite() && (0.0..=MAX_CAPTURE_SECS).contains(&v)) {
                return Err(format!("{what} {v}: must be 0 to {MAX_CAPTURE_SECS} s"));
            }
        }
        if self.captures == 0 {
            return Err("--captures 0: at least one".into());
        }
        Ok(())
    }

    fn pre_ticks(&self) -> usize {
        (self.pre_s / CONTROL_DT_SECS).round() as usize
    }

    fn post_ticks(&self) -> u64 {
        (self.post_s / CONTROL_DT_SECS).round() as u64
    }
}

/// Where a capture's ticks go: the sinks of one capture, opened for its files' stem
/// (`DIR/capture-NNN`). The capturer gives them every tick of the capture and the run's events
/// at those ticks, then finishes them.
pub trait CaptureOutput: Send {
    /// The files a capture with this stem writes, the CSV first.
    fn paths(&self, stem: &Path) -> Vec<PathBuf>;
    /// Creates them (refusing existing files).
    fn open(&mut self, stem: &Path) -> Result<Box<dyn TickSink + Send>, RecordError>;
}

/// Captures as CSV only (`capture-NNN.csv`): what the headless crate writes by itself.
#[derive(Clone, Copy, Debug, Default)]
pub struct CsvCaptures;

impl CaptureOutput for CsvCaptures {
    fn paths(&self, stem: &Path) -> Vec<PathBuf> {
        vec![stem.with_extension("csv")]
    }
    fn open(&mut self, stem: &Path) -> Result<Box<dyn TickSink + Send>, RecordError> {
        Ok(Box::new(CsvSink::create(&stem.with_extension("csv"))?))
    }
}

/// One capture taken (or being taken).
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureFile {
    /// The CSV file.
    pub path: PathBuf,
    /// Its other files (the other formats), if any.
    pub also: Vec<PathBuf>,
    /// Tick of the trigger.
    pub trigger_tick: u64,
    /// Simulated time of the trigger, s.
    pub trigger_time_s: f64,
    /// First and last tick in the file.
    pub ticks: (u64, u64),
    /// Whether its post-trigger time was complete (a run that ends first leaves it short).
    pub complete: bool,
}

struct Open {
    out: Box<dyn TickSink + Send>,
    file: CaptureFile,
    post_left: u64,
}

/// Takes captures from a stream of ticks: keeps the pre-trigger ticks (and their events),
/// watches for the condition's rising edge, writes each capture to the next free
/// `capture-NNN` files of its [`CaptureOutput`].
pub struct Capturer {
    spec: CaptureSpec,
    output: Box<dyn CaptureOutput>,
    ring: VecDeque<Sample>,
    /// The events of the ticks in `ring`.
    ring_events: VecDeque<RunEvent>,
    last: Option<bool>,
    open: Option<Open>,
    taken: Vec<CaptureFile>,
}

impl Capturer {
    /// A capturer writing CSV files into `spec.dir` (which must be a folder that can be
    /// written).
    pub fn new(spec: CaptureSpec) -> Result<Self, RecordError> {
        Self::with_output(spec, Box::new(CsvCaptures))
    }

    /// A capturer writing each capture through `output`.
    pub fn with_output(
        spec: CaptureSpec,
        output: Box<dyn CaptureOutput>,
    ) -> Result<Self, RecordError> {
        crate::sink::check_folder(&spec.dir)?;
        let cap = spec.pre_ticks();
        Ok(Self {
            ring: VecDeque::with_capacity(cap + 1),
            ring_events: VecDeque::new(),
            spec,
            output,
            last: None,
            open: None,
            taken: Vec::new(),
        })
    }

    /// Captures taken so far (the one being written last, `complete` false until its
    /// post-trigger time is in).
    pub fn taken(&self) -> &[CaptureFile] {
        &self.taken
    }

    /// Whether it still waits for (or is writing) a capture.
    pub fn armed(&self) -> bool {
        self.open.is_some() || (self.taken.len() as u32) < self.spec.captures
    }

    /// The spec.
    pub fn spec(&self) -> &CaptureSpec {
        &self.spec
    }

    /// Takes one tick and its events; returns the capture that began at it, if one did.
    pub fn push(
        &mut self,
        s: &Sample,
        events: &[RunEvent],
    ) -> Result<Option<&CaptureFile>, RecordError> {
        let now = self.spec.condition.holds(s);
        let rising = now && self.last != Some(true);
        self.last = Some(now);
        let mut began = false;
        if let Some(open) = &mut self.open {
            if let Err(e) = open.out.push(s, events) {
                // The files keep what they got, completed as far as they can be.
                let _ = open.out.finish();
                self.open = None;
                return Err(e);
            }
            open.file.ticks.1 = s.tick;
            open.post_left -= 1;
            if open.post_left == 0 {
                self.close(true)?;
            }
        } else if rising && (self.taken.len() as u32) < self.spec.captures {
            let stem = next_free(&self.spec.dir, self.output.as_ref())?;
            let mut paths = self.output.paths(&stem).into_iter();
            let path = paths.next().unwrap_or_else(|| stem.with_extension("csv"));
            let mut out = self.output.open(&stem)?;
            let first = self.ring.front().map_or(s.tick, |r| r.tick);
            let mut pending = self.ring_events.iter().copied().peekable();
            for r in &self.ring {
                let mut at = Vec::new();
                while let Some(e) = pending.next_if(|e| e.tick <= r.tick) {
                    at.push(e);
                }
                out.push(r, &at)?;
            }
            out.push(s, events)?;
            let file = CaptureFile {
                path,
                also: paths.collect(),
                trigger_tick: s.tick,
                trigger_time_s: s.tel.time_s,
                ticks: (first, s.tick),
                complete: false,
            };
            self.taken.push(file.clone());
            self.open = Some(Open {
                out,
                file,
                post_left: self.spec.post_ticks(),
            });
            began = true;
            if self.spec.post_ticks() == 0 {
                self.close(true)?;
            }
        }
        let cap = self.spec.pre_ticks();
        if cap > 0 {
            if self.ring.len() == cap {
                self.ring.pop_front();
            }
            self.ring.push_back(*s);
            self.ring_events.extend(events.iter().copied());
            let oldest = self.ring.front().map_or(s.tick, |r| r.tick);
            while self.ring_events.front().is_some_and(|e| e.tick < oldest) {
                self.ring_events.pop_front();
            }
        }
        Ok(if began { self.taken.last() } else { None })
    }

    fn close(&mut self, complete: bool) -> Result<(), RecordError> {
        if let Some(mut open) = self.open.take() {
            open.out.finish()?;
            open.file.complete = complete;
            if let Some(t) = self.taken.last_mut() {
                *t = open.file;
            }
        }
        Ok(())
    }

    /// Ends a capture being written (the run ended before its post-trigger time was in: the
    /// file keeps what came, `complete` false).
    pub fn finish(&mut self) -> Result<(), RecordError> {
        self.close(false)
    }
}

/// `DIR/capture-NNN` for the first NNN (from 001) none of whose files exist.
fn next_free(dir: &Path, output: &dyn CaptureOutput) -> Result<PathBuf, RecordError> {
    (1..=9999)
        .map(|n| dir.join(format!("capture-{n:03}")))
        .find(|stem| output.paths(stem).iter().all(|p| !p.exists()))
        .ok_or_else(|| RecordError::Exists {
            path: dir.join("capture-9999.csv"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(tick: u64, force_n: f64) -> Sample {
        let mut s = Sample {
            tick,
            ..Sample::default()
        };
        s.tel.time_s = tick as f64 * CONTROL_DT_SECS;
        s.tel.force_normal_n = force_n;
        s
    }

    #[test]
    fn a_capture_holds_exactly_the_ticks_around_each_rising_edge() {
        let dir = std::env::temp_dir().join(format!("contourlab-capture-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let spec = CaptureSpec {
            condition: Condition::parse("force_normal_n < 1").unwrap(),
            pre_s: 0.005,
            post_s: 0.003,
            captures: 2,
            dir: dir.clone(),
        };
        let mut c = Capturer::new(spec).unwrap();
        // Low at ticks 20-21 (a rising edge at 20), 23-40 (an edge at 23, inside the first
        // capture's post time: not a trigger), 60 (an edge), 80 (a third edge: no captures
        // left).
        let low = |k: u64| (20..=21).contains(&k) || (23..=40).contains(&k) || k == 60 || k == 80;
        let mut began = Vec::new();
        for k in 0..100u64 {
            if let Some(f) = c
                .push(&sample(k, if low(k) { 0.0 } else { 10.0 }), &[])
                .unwrap()
            {
                began.push(f.trigger_tick);
            }
        }
        c.finish().unwrap();
        assert_eq!(began, vec![20, 60]);
        assert!(!c.armed());
        let t = c.taken();
        assert_eq!(t.len(), 2);
        assert_eq!((t[0].ticks, t[0].complete), ((15, 23), true));
        assert_eq!((t[1].ticks, t[1].complete), ((55, 63), true));
        let text = std::fs::read_to_string(&t[0].path).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows[0], crate::sink::csv_header());
        assert_eq!(rows.len(), 1 + 9, "5 before, the trigger, 3 after");
        assert!(rows[1].starts_with("0.015,"), "{}", rows[1]);
        assert!(t[1].path.ends_with("capture-002.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
