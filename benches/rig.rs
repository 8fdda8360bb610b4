//! `cargo bench -p contourlab-benches`: the cost of one control tick, one plant step, one whole
//! rig step and the 150 s Table 3.2 P+DOB run, on the same setup as `contourlab bench`
//! ([`sim::bench::bench_setup`]).
//!
//! The plant step is the figure compared with MuJoCo (`tools/mujoco/`): one 1 ms step with all
//! its substeps, on recorded drive commands from 10 s into tracking.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use sim::bench::{BENCH_RUN_SECS, TrackingProbe, bench_setup};
use std::hint::black_box;

/// Ticks recorded for the tick and plant benchmarks (each iteration replays all of them, so
/// the plant sees the commands it saw in the run, not one command over and over).
const TICKS: usize = 1000;

fn benches(c: &mut Criterion) {
    let setup = bench_setup().expect("the shipped preset, rig and workpiece load");
    let probe = TrackingProbe::new(&setup, TICKS).expect("the run reaches tracking");

    let mut g = c.benchmark_group("tracking");
    g.throughput(Throughput::Elements(TICKS as u64));
    g.bench_function("control_tick", |b| {
        b.iter_batched_ref(
            || probe.rig.supervisor().clone(),
            |sup| {
                for r in &probe.readings {
                    black_box(sup.step(black_box(r)));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("plant_step_1ms", |b| {
        b.iter_batched_ref(
            || probe.rig.plant().clone(),
            |plant| {
                for cmd in &probe.commands {
                    plant.step(black_box(cmd));
                }
                black_box(plant.truth());
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("rig_step", |b| {
        b.iter_batched_ref(
            || probe.rig.clone(),
            |rig| {
                for _ in 0..TICKS {
                    black_box(rig.step());
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();

    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("table_3_2_150s", |b| {
        b.iter(|| black_box(setup.run(BENCH_RUN_SECS, || false, |_, _| {}).ticks))
    });
    g.finish();
}

criterion_group!(rig, benches);
criterion_main!(rig);
