//! The rig: the supervisor and its controllers driving the simulated plant, tick by tick.

use crate::metrics::{Metrics, MetricsAccumulator};
use control::{ControllerParams, Phase, Supervisor, Telemetry};
use sim::{Plant, PlantParams, PlantTruth, Workpiece};

/// Control period, s (1 kHz, Section 3.1).
pub const CONTROL_DT_SECS: f64 = 1e-3;

/// Distance short of the contour's end at which the tool counts as having reached it, m.
const END_MARGIN_M: f64 = 1e-3;

/// Controller plus plant. One [`Rig::step`] is one control tick: sense, control, actuate.
#[derive(Clone, Debug)]
pub struct Rig {
    /// The simulated plant.
    pub plant: Plant,
    /// The controller side.
    pub supervisor: Supervisor,
    end_reached: bool,
}

impl Rig {
    /// A rig at rest in its home pose with the given (validated) parameters; the supervisor is
    /// started, so the sequence begins at the first tick.
    pub fn new(
        params: &ControllerParams,
        plant_params: PlantParams,
        workpiece: &Workpiece,
        seed: u64,
    ) -> Self {
        let plant = Plant::new(
            plant_params,
            workpiece.contour.clone(),
            CONTROL_DT_SECS,
            seed,
        );
        let mut supervisor =
            Supervisor::new(*params, plant_params.arm, plant.drives(), CONTROL_DT_SECS);
        supervisor.start();
        Self {
            plant,
            supervisor,
            end_reached: false,
        }
    }

    /// One control tick. Returns the controller's telemetry; the plant's truth after the tick
    /// is [`Plant::truth`].
    #[inline]
    pub fn step(&mut self) -> Telemetry {
        let readings = self.plant.sense();
        let tel = self.supervisor.step(&readings);
        self.plant.step(&tel.command);
        if tel.phase == Phase::Tracking
            && self.plant.truth().s_m >= self.plant.contour().length_m() - END_MARGIN_M
        {
            self.end_reached = true;
        }
        tel
    }

    /// Back to the state of a new rig with these parameters and seed, in place (no allocation),
    /// but idle: [`Supervisor::start`] begins the sequence.
    pub fn reset(&mut self, params: &ControllerParams, seed: u64) {
        self.plant.reset(seed);
        let arm = self.plant.params().arm;
        self.supervisor = Supervisor::new(*params, arm, self.plant.drives(), CONTROL_DT_SECS);
        self.end_reached = false;
    }

    /// Whether the tool has reached the end of the contour while tracking.
    pub fn end_reached(&self) -> bool {
        self.end_reached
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

/// Runs for `duration_secs` (or until the end of the contour or a safety stop), calling
/// `sample` with every tick's telemetry and plant truth.
pub fn run(
    params: &ControllerParams,
    plant_params: PlantParams,
    workpiece: &Workpiece,
    duration_secs: f64,
    seed: u64,
    sample: impl FnMut(&Telemetry, &PlantTruth),
) -> RunOutcome {
    run_until(
        params,
        plant_params,
        workpiece,
        duration_secs,
        seed,
        || false,
        sample,
    )
}

/// As [`run`], also ending early (after a whole tick) when `cancelled` returns true.
pub fn run_until(
    params: &ControllerParams,
    plant_params: PlantParams,
    workpiece: &Workpiece,
    duration_secs: f64,
    seed: u64,
    cancelled: impl Fn() -> bool,
    mut sample: impl FnMut(&Telemetry, &PlantTruth),
) -> RunOutcome {
    let mut rig = Rig::new(params, plant_params, workpiece, seed);
    let mut acc = MetricsAccumulator::new(params);
    let ticks = (duration_secs / CONTROL_DT_SECS).round() as u64;
    let mut max_s: f64 = 0.0;
    let mut done = 0;
    for _ in 0..ticks {
        let tel = rig.step();
        let truth = rig.plant.truth();
        sample(&tel, truth);
        acc.push(&tel);
        done += 1;
        if tel.phase == Phase::Tracking {
            max_s = max_s.max(truth.s_m);
        }
        if rig.end_reached() || tel.phase == Phase::Stopped || cancelled() {
            break;
        }
    }
    RunOutcome {
        metrics: acc.finish(
            rig.end_reached(),
            rig.supervisor.safety_stop(),
            rig.supervisor.tracking_start_s(),
        ),
        ticks: done,
        max_arc_length_m: max_s,
    }
}
