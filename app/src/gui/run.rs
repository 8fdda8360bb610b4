//! The run as the window has it: the latest sample, the plotted history, the traversed path,
//! when the run started, and the run before the last Reset.

use super::HISTORY_SECS;
use super::history::History;
use super::metrics::PreviousRun;
use control::ControllerParams;
use sim::{Metrics, PathTrace, Sample};

/// What the window knows of the run on the rig.
pub struct RunView {
    /// The latest sample.
    pub last: Option<Sample>,
    /// Recorded samples for the plots.
    pub history: History,
    /// Traversed tip path.
    pub path: PathTrace,
    /// When the run on the rig was started (its started event), s.
    pub run_start_s: Option<f64>,
    /// The run before the last Reset (faded in the plots, a column of the metrics).
    pub previous: Option<PreviousRun>,
}

impl Default for RunView {
    fn default() -> Self {
        Self {
            last: None,
            history: History::new(history_capacity()),
            path: PathTrace::new(),
            run_start_s: None,
            previous: None,
        }
    }
}

/// Rows a history holds: [`HISTORY_SECS`] at 1 kHz.
pub fn history_capacity() -> usize {
    (HISTORY_SECS / sim::CONTROL_DT_SECS) as usize
}

impl RunView {
    /// Simulated time of the latest sample, s (0 before any).
    pub fn now_s(&self) -> f64 {
        self.last.map_or(0.0, |s| s.tel.time_s)
    }

    /// Takes one tick.
    pub fn take(&mut self, s: Sample) {
        self.path.push(&s);
        self.history.push(&s);
        self.last = Some(s);
    }

    /// A run started: what the history holds is the idle preview before it (a run starts from
    /// the rig's state at Reset), so it goes.
    pub fn started(&mut self, time_s: f64) {
        self.history.clear();
        self.path.clear();
        self.run_start_s = Some(time_s);
    }

    /// The rig was reset: the run on it (if it started) becomes the previous run, with its
    /// metrics and the set it ran with; an empty history starts.
    pub fn reset(&mut self, metrics: Option<Metrics>, params: ControllerParams) {
        if self.run_start_s.is_some() && !self.history.is_empty() {
            let history = std::mem::replace(&mut self.history, History::new(history_capacity()));
            self.previous = Some(PreviousRun {
                history,
                metrics,
                params: Some(params),
                start_s: self.run_start_s,
                label: "the run before Reset".into(),
            });
        } else {
            self.history.clear();
        }
        self.path.clear();
        self.run_start_s = None;
    }

    /// Forgets everything but the previous run (the rig restarted on another workpiece).
    pub fn restarted(&mut self, metrics: Option<Metrics>, params: ControllerParams) {
        self.reset(metrics, params);
        self.last = None;
    }
}
