//! What a run is made of ([`RunSetup`]) and the headless driver that runs one.

use crate::metrics::{Metrics, MetricsAccumulator};
use crate::rig::{CONTROL_DT_SECS, Rig, Sample};
use crate::rig_params::PlantParams;
use crate::workpiece::Workpiece;
use control::{ControllerParams, Fixture, Phase};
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
}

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

    /// Runs for `duration_secs` of simulated time, or until the run stops (end of contour or a
    /// safety stop) or `cancelled` returns true (checked after every tick), calling
    /// `on_sample` with every tick.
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
        for _ in 0..ticks {
            let s = rig.step();
            on_sample(&s);
            acc.push(&s);
            done += 1;
            if s.tel.phase == Phase::Tracking {
                max_s = max_s.max(s.truth.s_m);
            }
            if rig.phase() == Phase::Stopped || cancelled() {
                break;
            }
        }
        RunOutcome {
            metrics: acc.finish(rig.stop_reason()),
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
    /// Ticks simulated.
    pub ticks: u64,
    /// Furthest arc length along the contour that the tool reached while tracking, m.
    pub max_arc_length_m: f64,
}
