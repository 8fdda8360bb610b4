//! `contourlab bench`: wall time of the 150 s Table 3.2 P+DOB run and the cost of one control
//! tick and one plant step (medians over repeats).

use crate::config::{DEFAULT_PRESET, RunConfig};
use crate::rig::{CONTROL_DT_SECS, Rig, run};
use control::{Phase, SensorReadings};
use serde::Serialize;
use sim::{PlantParams, Workpiece};
use std::hint::black_box;
use std::time::Instant;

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
pub fn bench(repeats: usize) -> anyhow::Result<BenchResult> {
    let cfg = RunConfig::preset(DEFAULT_PRESET)?;
    let wp = Workpiece::thesis();
    let plant = PlantParams::default();
    let params = cfg.params_for(&wp);
    let duration = 150.0;
    let mut walls = Vec::with_capacity(repeats);
    let mut simulated = 0.0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let out = run(&params, plant, &wp, duration, 1, |_, _| {});
        walls.push(t0.elapsed().as_secs_f64());
        simulated = out.ticks as f64 * CONTROL_DT_SECS;
    }
    // Bring a rig into tracking, then time the two halves of a tick separately on copies.
    let mut rig = Rig::new(&params, plant, &wp, 1);
    let mut guard = 0;
    while rig.supervisor.phase() != Phase::Tracking {
        rig.step();
        guard += 1;
        anyhow::ensure!(guard < 200_000, "the benchmark run never reached tracking");
    }
    for _ in 0..10_000 {
        rig.step(); // 10 s into tracking: moving along the first line
    }
    let n = 20_000;
    let mut readings: Vec<SensorReadings> = Vec::with_capacity(n);
    let mut commands = Vec::with_capacity(n);
    let mut probe = rig.clone();
    for _ in 0..n {
        let r = probe.plant.sense();
        let t = probe.supervisor.step(&r);
        probe.plant.step(&t.command);
        readings.push(r);
        commands.push(t.command);
    }
    let mut ticks = Vec::with_capacity(repeats);
    let mut steps = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let mut sup = rig.supervisor.clone();
        let t0 = Instant::now();
        for r in &readings {
            black_box(sup.step(black_box(r)));
        }
        ticks.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
        let mut pl = rig.plant.clone();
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
