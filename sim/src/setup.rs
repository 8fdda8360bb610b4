//! What a run is made of ([`RunSetup`]) and the headless driver that runs one.

use crate::faults::FaultPlan;
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::rig::{CONTROL_DT_SECS, Rig, Sample};
use crate::rig_params::PlantParams;
use crate::workpiece::Workpiece;
use control::{ControllerParams, Fixture, Phase, StopReason};
use std::sync::Arc;

/// Everything that decides a run's numbers: the controller's parameters, the rig, the
/// workpiece and the fixture on it, and the noise seed. Same setup, same bits.
#[derive(Clone, Debug)]
pub struct RunSetup {
    /// The controller's (validated) parameters.
    pub params: ControllerParams,
    /// The simulated rig.
    pub rig: PlantParams,
    /// The workpiece (shared, it is read-only).
    pub workpiece: Arc<Workpiece>,
    /// Where the run starts and approaches; by default the workpiece's own fixture.
    pub fixture: Fixture,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Faults injected on purpose (none by default).
    pub faults: FaultPlan,
}

/// Longest a run goes on after its stop while the arm comes to rest, s.
pub const REST_TIMEOUT_SECS: f64 = 5.0;

/// Ticks in a row at rest that end a stopped run.
const REST_TICKS: u32 = 50;

impl RunSetup {
    /// A setup with the workpiece's own fixture.
    pub fn new(
        params: ControllerParams,
        rig: PlantParams,
        workpiece: Arc<Workpiece>,
        seed: u64,
    ) -> Self {
        let fixture = workpiece.fixture.to_si();
        Self {
            params,
            rig,
            workpiece,
            fixture,
            seed,
            faults: FaultPlan::default(),
        }
    }

    /// The same setup with these faults injected.
    pub fn with_faults(&self, faults: FaultPlan) -> Self {
        Self {
            faults,
            ..self.clone()
        }
    }

    /// The same setup with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        Self {
            seed,
            ..self.clone()
        }
    }

    /// The same setup with other controller parameters.
    pub fn with_params(&self, params: ControllerParams) -> Self {
        Self {
            params,
            ..self.clone()
        }
    }

    /// A started rig for this setup.
    pub fn rig(&self) -> Rig {
        let mut rig = Rig::new(self);
        rig.start();
        rig
    }

    /// Runs for `duration_secs` of simulated time, or until the run has stopped (end of contour
    /// or a safety stop) and the arm has come to rest (at most [`REST_TIMEOUT_SECS`] after the
    /// stop, past `duration_secs` if need be, so that a recording shows the reaction), or until
    /// `cancelled` returns true (checked after every tick), calling `on_sample` with every
    /// tick.
    pub fn run(
        &self,
        duration_secs: f64,
        cancelled: impl Fn() -> bool,
        mut on_sample: impl FnMut(&Sample),
    ) -> RunOutcome {
        let mut rig = self.rig();
        let mut acc = MetricsAccumulator::new(&self.params, &self.workpiece.contour);
        let ticks = (duration_secs / CONTROL_DT_SECS).round() as u64;
        let mut max_s: f64 = 0.0;
        let mut done = 0;
        let rest_limit = (REST_TIMEOUT_SECS / CONTROL_DT_SECS).round() as u64;
        let mut stopped_for = None::<u64>;
        let mut at_rest = 0u32;
        while done < ticks || stopped_for.is_some() {
            let s = rig.step();
            on_sample(&s);
            acc.push(&s);
            done += 1;
            if s.tel.phase == Phase::Tracking {
                max_s = max_s.max(s.truth.s_m);
            }
            if cancelled() {
                break;
            }
            if rig.phase() == Phase::Stopped {
                let n = stopped_for.get_or_insert(0);
                *n += 1;
                at_rest = if rig.at_rest() { at_rest + 1 } else { 0 };
                if at_rest >= REST_TICKS || *n >= rest_limit {
                    break;
                }
            }
        }
        RunOutcome {
            metrics: acc.finish(rig.stop_reason()),
            stop: rig.stop_reason(),
            monitor: rig.supervisor().monitor_counts(),
            ticks: done,
            max_arc_length_m: max_s,
        }
    }
}

/// What a whole run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The thesis's metrics over the tracking phase.
    pub metrics: Metrics,
    /// Why the run stopped, if it did.
    pub stop: Option<StopReason>,
    /// What the controller's sensor monitor rode through.
    pub monitor: control::MonitorCounts,
    /// Ticks simulated.
    pub ticks: u64,
    /// Furthest arc length along the contour that the tool reached while tracking, m.
    pub max_arc_length_m: f64,
}
