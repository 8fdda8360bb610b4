//! Helpers for the integration tests: run a shipped preset on the thesis workpiece and collect
//! what the claims of Section 3.3 are judged on.

use contourlab::{RunConfig, RunOutcome, run};
use control::Phase;
use sim::{PlantParams, Workpiece};

/// Arc length of "the corner towards the end of the contour" on the thesis workpiece, m:
/// first line 50 mm + fillet 60 mm × 75° + arc 250 mm.
pub const END_CORNER_S_M: f64 = 0.05 + 0.06 * 75.0 * core::f64::consts::PI / 180.0 + 0.25;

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

/// Runs a shipped preset for `duration_secs` with noise seed `seed`.
pub fn run_preset(name: &str, seed: u64, duration_secs: f64) -> Observed {
    let cfg = RunConfig::preset(name).expect("shipped preset");
    let wp = Workpiece::thesis();
    let params = cfg.params_for(&wp);
    let v_c = params.velocity.v_c_mm_s * 1e-3;
    let mut start: Option<f64> = None;
    let mut moving: Option<f64> = None;
    let (mut jam, mut jam_max) = (0.0f64, 0.0f64);
    let outcome = run(
        &params,
        PlantParams::default(),
        &wp,
        duration_secs,
        seed,
        |t, truth| {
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
