//! `contourlab bench`: wall time of the 150 s Table 3.2 P+DOB run and the cost of one control
//! tick and one plant step (medians over repeats).

use crate::error::FileError;
use crate::presets::{ConfigError, DEFAULT_PRESET, RunConfig};
use crate::rig::CONTROL_DT_SECS;
use crate::rig_params::PlantParams;
use crate::setup::RunSetup;
use crate::workpiece::Workpiece;
use control::{Phase, SensorReadings};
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
    /// Plant substeps per tick.
    pub substeps_per_tick: u32,
    /// Simulated duration of the timed run, s.
    pub simulated_s: f64,
    /// Repeats behind each median.
    pub repeats: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the benchmark with `repeats` repeats of each measurement.
pub fn bench(repeats: usize) -> Result<BenchResult, BenchError> {
    let repeats = repeats.max(1);
    let cfg = RunConfig::preset(DEFAULT_PRESET)?;
    let plant = PlantParams::shipped()?;
    let setup = RunSetup::new(cfg.params, plant, Arc::new(Workpiece::thesis()?.clone()), 1);
    let duration = 150.0;
    let mut walls = Vec::with_capacity(repeats);
    let mut simulated = 0.0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let out = setup.run(duration, || false, |_| {});
        walls.push(t0.elapsed().as_secs_f64());
        simulated = out.ticks as f64 * CONTROL_DT_SECS;
    }
    // Bring a rig into tracking, then time the two halves of a tick separately on copies.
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
        rig.step(); // 10 s into tracking: moving along the first line
    }
    let n = 20_000;
    let mut readings: Vec<SensorReadings> = Vec::with_capacity(n);
    let mut commands = Vec::with_capacity(n);
    let mut probe_plant = rig.plant().clone();
    let mut probe_supervisor = rig.supervisor().clone();
    for _ in 0..n {
        let r = probe_plant.sense();
        let t = probe_supervisor.step(&r);
        probe_plant.step(&t.command);
        readings.push(r);
        commands.push(t.command);
    }
    let mut ticks = Vec::with_capacity(repeats);
    let mut steps = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let mut sup = rig.supervisor().clone();
        let t0 = Instant::now();
        for r in &readings {
            black_box(sup.step(black_box(r)));
        }
        ticks.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
        let mut pl = rig.plant().clone();
        let t0 = Instant::now();
        for c in &commands {
            pl.step(black_box(c));
        }
        black_box(pl.truth());
        steps.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    let wall_s = median(walls);
    Ok(BenchResult {
        wall_s,
        realtime_factor: simulated / wall_s,
        tick_ns: median(ticks),
        plant_step_ns: median(steps),
        substeps_per_tick: plant.substeps_per_tick,
        simulated_s: simulated,
        repeats,
    })
}
