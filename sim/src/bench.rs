//! `contourlab bench`: wall time of the 150 s Table 3.2 P+DOB run and the cost of one control
//! tick and one plant step (medians over repeats).

use crate::error::FileError;
use crate::plant::{IntegratorTicks, Plant};
use crate::presets::{ConfigError, DEFAULT_PRESET, RunConfig};
use crate::rig::Rig;
use crate::rig_params::PlantParams;
use crate::sample::CONTROL_DT_SECS;
use crate::setup::RunSetup;
use crate::workpiece::Workpiece;
use control::{DriveCommand, Phase, SensorReadings};
use serde::Serialize;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The shipped preset did not load.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The shipped rig or workpiece did not load.
    #[error(transparent)]
    File(#[from] &'static FileError),
    /// The run never reached tracking, so a tracking tick could not be timed.
    #[error("the benchmark run never reached tracking")]
    NoTracking,
}

/// Benchmark results; keys are the JSON keys of `contourlab bench --json`.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Median wall time of the whole 150 s run, s.
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// Median cost of one supervisor/controller tick while tracking, ns.
    pub tick_ns: f64,
    /// Median cost of one plant step (one 1 ms tick's worth of substeps) while tracking, ns.
    pub plant_step_ns: f64,
    /// Plant steps of 1 ms (one control period, all its substeps) per wall second: the figure
    /// compared with MuJoCo's steps per second at dt 1 ms (`tools/mujoco/`).
    pub plant_steps_per_s: f64,
    /// Plant substeps per tick (in every tick with the semi-implicit Euler integrator, in the
    /// ticks the midpoint step turns down with the midpoint one).
    pub substeps_per_tick: u32,
    /// Share of the timed plant steps taken in one midpoint step ([`crate::Integrator`]; 0
    /// with the semi-implicit Euler integrator).
    pub midpoint_share: f64,
    /// Share of the timed plant steps in which the contact candidates were found anew rather
    /// than held from an earlier tick (`contact_hold_m` in the rig file).
    pub contact_query_share: f64,
    /// Simulated duration of the timed run, s.
    pub simulated_s: f64,
    /// Repeats behind each median.
    pub repeats: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The run every benchmark times: the shipped Table 3.2 P+DOB preset on the shipped rig and
/// the thesis workpiece, seed 1.
pub fn bench_setup() -> Result<RunSetup, BenchError> {
    let cfg = RunConfig::preset(DEFAULT_PRESET)?;
    let plant = PlantParams::shipped()?;
    Ok(RunSetup::new(
        cfg.params,
        plant,
        Arc::new(Workpiece::thesis()?.clone()),
        1,
    ))
}

/// Simulated length of the timed run, s (the thesis's 150 s).
pub const BENCH_RUN_SECS: f64 = 150.0;

/// A rig 10 s into tracking on [`bench_setup`], with the sensor readings and drive commands of
/// the next ticks recorded, so the two halves of a tick (controller, plant) can be timed apart
/// on copies of the same state.
#[derive(Clone, Debug)]
pub struct TrackingProbe {
    /// The rig, 10 s into tracking (moving along the first line).
    pub rig: Rig,
    /// The readings the controller got on the recorded ticks.
    pub readings: Vec<SensorReadings>,
    /// The commands the plant got on the recorded ticks.
    pub commands: Vec<DriveCommand>,
}

impl TrackingProbe {
    /// Brings the rig into tracking and records `ticks` ticks from there.
    pub fn new(setup: &RunSetup, ticks: usize) -> Result<Self, BenchError> {
        let mut rig = setup.rig();
        let mut guard = 0;
        while rig.phase() != Phase::Tracking {
            rig.step();
            guard += 1;
            if guard >= 200_000 {
                return Err(BenchError::NoTracking);
            }
        }
        for _ in 0..10_000 {
            rig.step();
        }
        let mut readings = Vec::with_capacity(ticks);
        let mut commands = Vec::with_capacity(ticks);
        let mut plant = rig.plant().clone();
        let mut supervisor = rig.supervisor().clone();
        for _ in 0..ticks {
            let r = plant.sense();
            let t = supervisor.step(&r);
            plant.step(&t.command);
            readings.push(r);
            commands.push(t.command);
        }
        Ok(Self {
            rig,
            readings,
            commands,
        })
    }
}

/// One replay of a [`TrackingProbe`]'s drive commands on a copy of its plant
/// ([`TrackingProbe::replay_plant`]).
#[derive(Clone, Debug)]
pub struct PlantReplay {
    /// The plant where the replay left it.
    pub plant: Plant,
    /// Wall time per plant step, ns.
    pub step_ns: f64,
    /// Ticks of the replay taken in one midpoint step, in substeps, and with the contact
    /// candidates found anew.
    pub ticks: IntegratorTicks,
}

impl TrackingProbe {
    /// Replays the recorded drive commands on a copy of the probe's plant, timed.
    pub fn replay_plant(&self) -> PlantReplay {
        let mut plant = self.rig.plant().clone();
        let before = plant.integrator_ticks();
        let t0 = Instant::now();
        for c in &self.commands {
            plant.step(black_box(c));
        }
        black_box(plant.truth());
        let step_ns = t0.elapsed().as_secs_f64() * 1e9 / self.commands.len().max(1) as f64;
        let after = plant.integrator_ticks();
        PlantReplay {
            plant,
            step_ns,
            ticks: IntegratorTicks {
                midpoint: after.midpoint - before.midpoint,
                substeps: after.substeps - before.substeps,
                contact_queries: after.contact_queries - before.contact_queries,
            },
        }
    }
}

/// Runs the benchmark with `repeats` repeats of each measurement.
pub fn bench(repeats: usize) -> Result<BenchResult, BenchError> {
    let repeats = repeats.max(1);
    let setup = bench_setup()?;
    let mut walls = Vec::with_capacity(repeats);
    let mut simulated = 0.0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let out = setup.run(BENCH_RUN_SECS, || false, |_, _| {});
        walls.push(t0.elapsed().as_secs_f64());
        simulated = out.ticks as f64 * CONTROL_DT_SECS;
    }
    let n = 20_000;
    let probe = TrackingProbe::new(&setup, n)?;
    let mut ticks = Vec::with_capacity(repeats);
    let mut steps = Vec::with_capacity(repeats);
    let mut midpoint_share = 0.0;
    let mut contact_query_share = 0.0;
    for _ in 0..repeats {
        let mut sup = probe.rig.supervisor().clone();
        let t0 = Instant::now();
        for r in &probe.readings {
            black_box(sup.step(black_box(r)));
        }
        ticks.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
        let replay = probe.replay_plant();
        steps.push(replay.step_ns);
        midpoint_share = replay.ticks.midpoint as f64 / n as f64;
        contact_query_share = replay.ticks.contact_queries as f64 / n as f64;
    }
    let wall_s = median(walls);
    let plant_step_ns = median(steps);
    Ok(BenchResult {
        wall_s,
        realtime_factor: simulated / wall_s,
        tick_ns: median(ticks),
        plant_step_ns,
        plant_steps_per_s: 1e9 / plant_step_ns,
        substeps_per_tick: setup.rig.substeps_per_tick,
        midpoint_share,
        contact_query_share,
        simulated_s: simulated,
        repeats,
    })
}
