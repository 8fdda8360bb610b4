//! The one rule for where a run's metrics start and end, fed by every driver.

use super::{Metrics, MetricsAccumulator, MetricsRig};
use crate::events::{EventKind, RunEvent};
use crate::sample::Sample;
use crate::shape::RecoveredShape;
use crate::workpiece::Contour;
use control::StopReason;
use std::sync::Arc;

/// Watches a stream of ticks and their events and keeps the metrics of the run in it: the
/// headless [`crate::RunSetup::run`], the live loop's telemetry thread (whose results the
/// window, the recordings and the live viewer show) and the tests all use this one.
///
/// A run's metrics begin at its [`EventKind::Started`] event and take its tracking ticks up
/// to the tick of its [`EventKind::Stopped`] event, that tick included; then its summary is
/// final. A [`EventKind::Reset`] ends a run that had not stopped: its summary is what it had
/// (no stop). Ticks outside a run count for nothing.
#[derive(Clone, Debug)]
pub struct MetricsObserver {
    /// The contour (its segment starts for the last junction; its truth for the shape error).
    contour: Arc<Contour>,
    /// The rig's tool and contact friction.
    rig: MetricsRig,
    /// The run being accumulated, if one is.
    acc: Option<MetricsAccumulator>,
    /// The stop of the run, once its event came (the summary follows its tick's sample).
    stop: Option<StopReason>,
    /// The summary of the last run that ended.
    summary: Option<Metrics>,
    /// The recovered shape of the last run that ended.
    summary_shape: Option<RecoveredShape>,
    /// Runs started so far (the first run is 1).
    runs: u64,
}

/// What one tick did to the run's metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observed {
    /// Nothing that ends a run.
    Running,
    /// The run's summary became final at this tick ([`MetricsObserver::summary`]).
    Finished,
}

impl MetricsObserver {
    /// An observer for runs on `contour` of the rig `plant` (its tool radius and contact
    /// friction: the measured shape and the wedge-lock margin).
    pub fn new(contour: &Contour, plant: &crate::PlantParams) -> Self {
        Self {
            contour: Arc::new(contour.clone()),
            rig: MetricsRig::of(plant),
            acc: None,
            stop: None,
            summary: None,
            summary_shape: None,
            runs: 0,
        }
    }

    /// Takes one tick: its events first, then its sample.
    pub fn observe(&mut self, events: &[RunEvent], sample: &Sample) -> Observed {
        let mut finished = false;
        for e in events {
            match e.kind {
                EventKind::Reset => finished |= self.end(None),
                EventKind::Started { .. } => {
                    self.runs += 1;
                    self.acc = Some(MetricsAccumulator::new(&self.contour, self.rig, e.time_s));
                    self.stop = None;
                    self.summary = None;
                    self.summary_shape = None;
                }
                EventKind::Stopped { reason } if self.acc.is_some() => self.stop = Some(reason),
                _ => {}
            }
        }
        if let Some(acc) = &mut self.acc {
            acc.push(sample);
        }
        if let Some(stop) = self.stop.take() {
            finished |= self.end(Some(stop));
        }
        if finished {
            Observed::Finished
        } else {
            Observed::Running
        }
    }

    /// Ends the run being accumulated, if one is; whether one was.
    fn end(&mut self, stop: Option<StopReason>) -> bool {
        match self.acc.take() {
            Some(acc) => {
                self.summary = Some(acc.finish(stop));
                self.summary_shape = Some(acc.shape().shape());
                true
            }
            None => false,
        }
    }

    /// Whether a run is being accumulated (started, not yet stopped or reset).
    pub fn running(&self) -> bool {
        self.acc.is_some()
    }

    /// The metrics of the run so far (no stop), while one runs. Copies its velocity excesses
    /// for the percentile: call it a few times a second, not every tick.
    pub fn live(&self) -> Option<Metrics> {
        self.acc.as_ref().map(|a| a.finish(None))
    }

    /// The summary of the last run that ended (`None` while a run goes on, or before any).
    pub fn summary(&self) -> Option<&Metrics> {
        self.summary.as_ref()
    }

    /// The run's metrics: its summary once it ended, else the live figures.
    pub fn current(&self) -> Option<Metrics> {
        self.summary.clone().or_else(|| self.live())
    }

    /// The shape the controller measured in the run: its last run's once it ended, else the
    /// one so far (`None` before any run).
    pub fn shape(&self) -> Option<RecoveredShape> {
        self.summary_shape
            .clone()
            .or_else(|| self.acc.as_ref().map(|a| a.shape().shape()))
    }

    /// Runs started so far.
    pub fn runs(&self) -> u64 {
        self.runs
    }
}
