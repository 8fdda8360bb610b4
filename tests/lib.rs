//! Helpers for the integration tests: run a shipped preset on the thesis workpiece and collect
//! what the claims of Section 3.3 are judged on. Headless: `control` and `sim` only.

use control::Phase;
use sim::{PlantParams, RunConfig, RunOutcome, RunSetup, Workpiece};
use std::sync::Arc;

/// Arc length of "the corner towards the end of the contour" on the thesis workpiece, m:
/// first line 50 mm + fillet 60 mm × 75° + arc 250 mm.
pub const END_CORNER_S_M: f64 = 0.05 + 0.06 * 75.0 * core::f64::consts::PI / 180.0 + 0.25;

/// The seeds every claim is checked on.
pub const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// What one run gives the tests.
pub struct Observed {
    /// Metrics and counts of the run.
    pub outcome: RunOutcome,
    /// Seconds from the start of tracking until the measured tangent velocity first reached
    /// half the command (None if it never did).
    pub moving_after_s: Option<f64>,
    /// Longest stretch near the end corner (within 15 mm before it) with tangent velocity
    /// under 10% of v_c, s.
    pub corner_jam_s: f64,
}

/// The setup of a shipped preset on the thesis workpiece with the shipped rig.
pub fn setup(name: &str, seed: u64) -> RunSetup {
    let cfg = RunConfig::preset(name).expect("shipped preset");
    let rig = PlantParams::shipped().expect("shipped rig");
    let wp = Workpiece::thesis().expect("shipped workpiece").clone();
    RunSetup::new(cfg.params, rig, Arc::new(wp), seed)
}

/// Runs a shipped preset for `duration_secs` with noise seed `seed`.
pub fn run_preset(name: &str, seed: u64, duration_secs: f64) -> Observed {
    let setup = setup(name, seed);
    let v_c = setup.params.velocity.v_c_mm_s * 1e-3;
    let mut start: Option<f64> = None;
    let mut moving: Option<f64> = None;
    let (mut jam, mut jam_max) = (0.0f64, 0.0f64);
    let outcome = setup.run(
        duration_secs,
        || false,
        |s, _| {
            let (t, truth) = (&s.tel, &s.truth);
            if t.phase != Phase::Tracking {
                return;
            }
            let t0 = *start.get_or_insert(t.time_s);
            if moving.is_none() && t.tangent_velocity_m_s > 0.5 * v_c {
                moving = Some(t.time_s - t0);
            }
            let near = truth.s_m > END_CORNER_S_M - 0.015 && truth.s_m < END_CORNER_S_M + 0.002;
            if near && moving.is_some() && t.tangent_velocity_m_s < 0.1 * v_c {
                jam += 1e-3;
                jam_max = jam_max.max(jam);
            } else {
                jam = 0.0;
            }
        },
    );
    Observed {
        outcome,
        moving_after_s: moving,
        corner_jam_s: jam_max,
    }
}

/// Runs a preset on every seed of [`SEEDS`] (in parallel: each run is deterministic on its
/// own); returns the metrics in seed order.
pub fn metrics_on_seeds(name: &str, duration_secs: f64) -> Vec<sim::Metrics> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = SEEDS
            .iter()
            .map(|&seed| {
                std::thread::Builder::new()
                    .name(format!("{name}-seed-{seed}"))
                    .spawn_scoped(scope, move || {
                        setup(name, seed)
                            .run(duration_secs, || false, |_, _| {})
                            .metrics
                    })
                    .expect("a thread")
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("the run"))
            .collect()
    })
}

/// `f` of each seed's metrics, for messages.
pub fn per_seed<T: std::fmt::Debug>(m: &[sim::Metrics], f: impl Fn(&sim::Metrics) -> T) -> String {
    SEEDS
        .iter()
        .zip(m)
        .map(|(s, m)| format!("seed {s}: {:?}", f(m)))
        .collect::<Vec<_>>()
        .join(", ")
}
