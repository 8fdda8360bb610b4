//! The rig: the supervisor and its controllers driving the simulated plant, tick by tick.

use crate::plant::{Plant, PlantTruth};
use crate::setup::RunSetup;
use control::{ControllerParams, Phase, StopReason, Supervisor, Telemetry};

/// Control period, s (1 kHz, Section 3.1).
pub const CONTROL_DT_SECS: f64 = 1e-3;

/// Distance short of the contour's end at which the tool counts as having reached it, m.
pub const END_MARGIN_M: f64 = 1e-3;

/// One tick's output: what the controller reported and what the plant truly did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Tick number since the rig was built (a reset does not restart it).
    pub tick: u64,
    /// Version of the parameter set in force at this tick (0: the set the rig was built
    /// with; see [`Rig::apply_params`]).
    pub params_version: u64,
    /// The controller's telemetry.
    pub tel: Telemetry,
    /// The plant's truth after the tick.
    pub truth: PlantTruth,
}

/// Controller plus plant. One [`Rig::step`] is one control tick: sense, control, actuate, and
/// the end-of-contour check, so that every driver (headless run, live loop, tests) sees a run
/// end the same way: [`Phase::Stopped`] with a [`StopReason`].
#[derive(Clone, Debug)]
pub struct Rig {
    plant: Plant,
    supervisor: Supervisor,
    params_version: u64,
    tick: u64,
}

impl Rig {
    /// A rig at rest in its home pose, idle ([`Rig::start`] begins the sequence).
    pub fn new(setup: &RunSetup) -> Self {
        let plant = Plant::new(
            setup.rig,
            setup.workpiece.contour.clone(),
            CONTROL_DT_SECS,
            setup.seed,
        );
        let supervisor = Supervisor::new(
            &setup.params,
            &setup.fixture,
            setup.rig.arm,
            plant.drives(),
            CONTROL_DT_SECS,
        );
        Self {
            plant,
            supervisor,
            params_version: 0,
            tick: 0,
        }
    }

    /// Starts the run sequence (bias capture first); nothing happens unless idle.
    pub fn start(&mut self) {
        self.supervisor.start();
    }

    /// One control tick. When the tool reaches the end of the contour while tracking, the run
    /// is finished here ([`StopReason::EndOfContour`]); the returned tick is the last one
    /// tracked (its phase is still [`Phase::Tracking`], its `tel.stop` already says why the
    /// run ends, so that a headless run's sinks see the reason), and [`Rig::phase`] is
    /// [`Phase::Stopped`] after it.
    #[inline]
    pub fn step(&mut self) -> Sample {
        let readings = self.plant.sense();
        let mut tel = self.supervisor.step(&readings);
        self.plant.step(&tel.command);
        let truth = *self.plant.truth();
        if tel.phase == Phase::Tracking && self.at_contour_end(truth.s_m) {
            self.supervisor.finish();
            tel.stop = self.supervisor.stop_reason();
        }
        let sample = Sample {
            tick: self.tick,
            params_version: self.params_version,
            tel,
            truth,
        };
        self.tick += 1;
        sample
    }

    /// Whether arc length `s_m` is at the end of the contour the run travels toward: its far
    /// end for v_c >= 0, its start for v_c < 0.
    fn at_contour_end(&self, s_m: f64) -> bool {
        if self.supervisor.params().velocity.v_c_mm_s < 0.0 {
            s_m <= END_MARGIN_M
        } else {
            s_m >= self.plant.contour().length_m() - END_MARGIN_M
        }
    }

    /// Applies a validated parameter set between ticks; `version` is echoed in every
    /// [`Sample`] from the next tick on.
    pub fn apply_params(&mut self, params: &ControllerParams, version: u64) {
        self.supervisor.apply_params(params);
        self.params_version = version;
    }

    /// Back to the state of a new rig with these parameters and seed, in place (no
    /// allocation), idle. The tick count goes on.
    pub fn reset(&mut self, params: &ControllerParams, seed: u64) {
        self.plant.reset(seed);
        let fixture = *self.supervisor.fixture();
        self.supervisor = Supervisor::new(
            params,
            &fixture,
            self.plant.params().arm,
            self.plant.drives(),
            CONTROL_DT_SECS,
        );
    }

    /// The run's phase after the last tick.
    pub fn phase(&self) -> Phase {
        self.supervisor.phase()
    }

    /// Why the run stopped, if it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.supervisor.stop_reason()
    }

    /// The controller side.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The controller side, for operator commands (stop, emergency stop).
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }

    /// The simulated plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The simulated plant, to act on it as the world does (take the workpiece away).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// Ticks stepped since the rig was built.
    pub fn ticks(&self) -> u64 {
        self.tick
    }
}
