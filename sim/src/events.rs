//! The story of a run as data: what happened at a tick ([`RunEvent`]), decided once, in
//! [`crate::Rig`], and read by every view (the headless run, the live loop, the window's event
//! log, Rerun, the `--events` file, the soak, the metrics).
//!
//! An event belongs to the tick it takes effect at: a parameter set to the first tick that
//! runs with it, a Start or a Reset to the first tick after it, a stop to the tick whose
//! telemetry first carries its reason. A consumer handles a tick's events before the tick's
//! sample.

use crate::faults::Fault;
use control::{ControllerParams, ParamChange, Phase, StopReason};
use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Serialize, Serializer};

/// Longest bookmark label, bytes (UTF-8; a longer one is cut at a character boundary).
pub const BOOKMARK_LABEL_BYTES: usize = 64;

/// A bookmark's label: fixed size, so that it travels through the 1 kHz thread without an
/// allocation.
pub type BookmarkLabel = arrayvec::ArrayString<BOOKMARK_LABEL_BYTES>;

/// A label from text, cut at a character boundary to [`BOOKMARK_LABEL_BYTES`].
pub fn bookmark_label(text: &str) -> BookmarkLabel {
    let mut end = text.len().min(BOOKMARK_LABEL_BYTES);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    // Cannot fail: at most the capacity.
    BookmarkLabel::from(&text[..end]).unwrap_or_default()
}

/// What happened.
// A parameter set's event holds both sets by value (no Box) so that the 1 kHz thread makes and
// passes events without allocating; events are rare, so their size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind {
    /// The run started (Start from idle): the run's metrics begin here.
    Started {
        /// The noise seed of the run.
        seed: u64,
    },
    /// The phase changed.
    Phase {
        /// The phase of the tick before.
        from: Phase,
        /// The phase of this tick.
        to: Phase,
    },
    /// A parameter set took effect at this tick.
    Params(ParamsApplied),
    /// An injected fault began or ended acting.
    Fault {
        /// The fault (its time is seconds after the run's start).
        fault: Fault,
        /// Whether it began (else it ended).
        began: bool,
    },
    /// The tool reached the end of the contour (the plant's truth: the arc length within
    /// [`crate::END_MARGIN_M`] of the end it travels toward).
    EndOfContour {
        /// Arc length of the tool's contact, m.
        arc_length_m: f64,
    },
    /// The run stopped (its reason first appears in this tick's telemetry).
    Stopped {
        /// Why.
        reason: StopReason,
    },
    /// The rig went back to its home pose, idle (the run before it is over).
    Reset,
    /// A marker the user put into the run.
    Bookmark {
        /// Its text.
        label: BookmarkLabel,
    },
}

/// A whole parameter set that took effect, with the set it replaced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamsApplied {
    /// The version it was sent with ([`crate::Sample::params_version`] from this tick on).
    pub version: u64,
    /// The set before.
    pub old: ControllerParams,
    /// The set now in force.
    pub new: ControllerParams,
}

impl ParamsApplied {
    /// Every value that changed, old -> new.
    pub fn changes(&self) -> impl Iterator<Item = ParamChange> + '_ {
        self.old.changes(&self.new)
    }
}

/// How much an event matters to the person watching.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The run going its way.
    Info,
    /// Something injected or unusual.
    Warning,
    /// A fault stopped the run.
    Error,
}

/// One event of a run, at a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunEvent {
    /// The tick it belongs to ([`crate::Sample::tick`]).
    pub tick: u64,
    /// Simulated time of that tick, s (its telemetry's `time_s`).
    pub time_s: f64,
    /// What happened.
    pub kind: EventKind,
}

impl EventKind {
    /// The `kind` of the JSON object: `started`, `phase`, `params`, `fault`,
    /// `end_of_contour`, `stopped`, `reset`, `bookmark`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Started { .. } => "started",
            Self::Phase { .. } => "phase",
            Self::Params(_) => "params",
            Self::Fault { .. } => "fault",
            Self::EndOfContour { .. } => "end_of_contour",
            Self::Stopped { .. } => "stopped",
            Self::Reset => "reset",
            Self::Bookmark { .. } => "bookmark",
        }
    }

    /// Every `kind` name, in the order of [`EventKind`].
    pub const NAMES: [&'static str; 8] = [
        "started",
        "phase",
        "params",
        "fault",
        "end_of_contour",
        "stopped",
        "reset",
        "bookmark",
    ];

    /// How much it matters: a fault's stop is an error, an injected fault a warning.
    pub fn severity(&self) -> Severity {
        match self {
            Self::Stopped { reason } if reason.is_fault() => Severity::Error,
            Self::Fault { .. } => Severity::Warning,
            _ => Severity::Info,
        }
    }
}

impl core::fmt::Display for EventKind {
    /// The one line every view shows (the window's event log, Rerun's `events`); a parameter
    /// set shows its version and every change.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Started { seed } => write!(f, "run started (seed {seed})"),
            Self::Phase { to, .. } => write!(f, "phase: {}", to.label()),
            Self::Params(p) => {
                write!(f, "parameter set {} in force", p.version)?;
                let mut first = true;
                for c in p.changes() {
                    write!(f, "{}{c}", if first { ": " } else { ", " })?;
                    first = false;
                }
                Ok(())
            }
            Self::Fault { fault, began } => {
                write!(
                    f,
                    "fault {fault} {}",
                    if *began { "begins" } else { "ends" }
                )
            }
            Self::EndOfContour { .. } => write!(f, "end of contour reached"),
            Self::Stopped { reason } => write!(f, "stopped ({}): {reason}", reason.kind().name()),
            Self::Reset => write!(f, "reset: home pose, idle"),
            Self::Bookmark { label } => write!(f, "bookmark: {label}"),
        }
    }
}

/// One changed value as the JSON writes it: `{"key", "old", "new"}` plus `symbol` and `unit`
/// for numbers.
struct ChangeJson(ParamChange);

impl Serialize for ChangeJson {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("key", self.0.path())?;
        match self.0 {
            ParamChange::Number { spec, old, new } => {
                m.serialize_entry("symbol", spec.symbol)?;
                m.serialize_entry("unit", spec.unit)?;
                m.serialize_entry("old", &old)?;
                m.serialize_entry("new", &new)?;
            }
            ParamChange::Controller { old, new } => {
                m.serialize_entry("old", old.name())?;
                m.serialize_entry("new", new.name())?;
            }
            ParamChange::Mode { old, new, .. } => {
                m.serialize_entry("old", old)?;
                m.serialize_entry("new", new)?;
            }
            ParamChange::Flag { old, new, .. } => {
                m.serialize_entry("old", &old)?;
                m.serialize_entry("new", &new)?;
            }
        }
        m.end()
    }
}

/// The list of changes of a parameter set.
struct ChangesJson<'a>(&'a ParamsApplied);

impl Serialize for ChangesJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(None)?;
        for c in self.0.changes() {
            seq.serialize_element(&ChangeJson(c))?;
        }
        seq.end()
    }
}

impl Serialize for RunEvent {
    /// One flat object: `{"tick", "time_s", "kind", ...}` (the lines of `run --events`); the
    /// fields after `kind` depend on it (see `docs/events.md`).
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("tick", &self.tick)?;
        m.serialize_entry("time_s", &self.time_s)?;
        m.serialize_entry("kind", self.kind.name())?;
        match &self.kind {
            EventKind::Started { seed } => m.serialize_entry("seed", seed)?,
            EventKind::Phase { from, to } => {
                m.serialize_entry("from", from.name())?;
                m.serialize_entry("to", to.name())?;
            }
            EventKind::Params(p) => {
                m.serialize_entry("version", &p.version)?;
                m.serialize_entry("changes", &ChangesJson(p))?;
            }
            EventKind::Fault { fault, began } => {
                m.serialize_entry("fault", &fault.to_string())?;
                m.serialize_entry("fault_kind", fault.kind.name())?;
                if fault.kind.has_joint() {
                    m.serialize_entry("joint", &fault.joint)?;
                }
                m.serialize_entry("state", if *began { "began" } else { "ended" })?;
            }
            EventKind::EndOfContour { arc_length_m } => {
                m.serialize_entry("arc_length_m", arc_length_m)?;
            }
            EventKind::Stopped { reason } => {
                m.serialize_entry("stop_kind", reason.kind().name())?;
                m.serialize_entry("message", &reason.to_string())?;
                m.serialize_entry("fault", &reason.is_fault())?;
            }
            EventKind::Reset => {}
            EventKind::Bookmark { label } => m.serialize_entry("label", label.as_str())?,
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_documented_kinds() {
        let kinds = [
            EventKind::Started { seed: 1 },
            EventKind::Phase {
                from: Phase::Idle,
                to: Phase::BiasCapture,
            },
            EventKind::Params(ParamsApplied {
                version: 1,
                old: ControllerParams::default(),
                new: ControllerParams::default(),
            }),
            EventKind::Fault {
                fault: Fault::new(crate::FaultKind::ForceSpike, 1.0),
                began: true,
            },
            EventKind::EndOfContour { arc_length_m: 0.3 },
            EventKind::Stopped {
                reason: StopReason::Operator,
            },
            EventKind::Reset,
            EventKind::Bookmark {
                label: bookmark_label("x"),
            },
        ];
        let names: Vec<&str> = kinds.iter().map(EventKind::name).collect();
        assert_eq!(names, EventKind::NAMES);
    }

    #[test]
    fn a_long_label_is_cut_at_a_character_boundary() {
        let text = "é".repeat(40); // 80 bytes
        let label = bookmark_label(&text);
        assert_eq!(label.len(), 64);
        assert!(text.starts_with(label.as_str()));
        assert_eq!(bookmark_label("corner").as_str(), "corner");
    }
}
