//! The workpiece taken away at every moment of a grid over tracking: how each run stops, how
//! soon after the moment, and the tool's highest true speed from the moment on (docs/faults.md,
//! `workpiece-gone`).
//!
//! ```sh
//! cargo run --release -p contourlab-sim --example workpiece_gone_sweep -- PRESET WORKPIECE STEP_S SEEDS [FROM_S TO_S]
//! cargo run --release -p contourlab-sim --example workpiece_gone_sweep -- table-3.2-p-dob thesis 0.25 8
//! ```
//!
//! Without FROM_S and TO_S the grid spans each seed's tracking (first contact to 50 ms before
//! its end). A moment counts as met when the run stops `force_vanished` within 20 ms and the
//! true speed stays under the 45 mm/s velocity limit; the ones not met are listed.

use control::StopKind;
use rayon::prelude::*;
use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
use std::sync::Arc;

/// One run's outcome: seed, moment (s), stop kind, stop after the moment (ms), peak speed
/// (mm/s).
type Outcome = (u64, f64, Option<StopKind>, f64, f64);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [preset, piece, step, seeds, window @ ..] = args.as_slice() else {
        return Err("usage: PRESET WORKPIECE STEP_S SEEDS [FROM_S TO_S]".into());
    };
    let step: f64 = step.parse()?;
    let seeds: u64 = seeds.parse()?;
    let window = match window {
        [from, to] => Some((from.parse::<f64>()?, to.parse::<f64>()?)),
        [] => None,
        _ => return Err("give both FROM_S and TO_S, or neither".into()),
    };
    let rig = PlantParams::shipped()?;
    let (max, min) = rig.workpiece_reach_m();
    let wp = Arc::new(Workpiece::shipped(piece, max, min).ok_or("no such workpiece")??);
    let params = RunConfig::preset(preset)?.params;
    let mut moments = Vec::new();
    for seed in 1..=seeds {
        let Some((start, end)) = RunSetup::new(params, rig, wp.clone(), seed).tracking_window()
        else {
            continue;
        };
        let (from, to) = window.unwrap_or((start, end - 0.05));
        let mut at_s = from;
        while at_s < to {
            moments.push((seed, at_s));
            at_s += step;
        }
    }
    let outcomes: Vec<Outcome> = moments
        .par_iter()
        .map(|&(seed, at_s)| {
            let gone = RunSetup::new(params, rig, wp.clone(), seed).workpiece_gone_at(at_s);
            (seed, at_s, gone.stop, gone.after_ms, gone.peak_mm_s)
        })
        .collect();
    let limit_mm_s = params.safety.velocity_limit_mm_s;
    let missed: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.2 != Some(StopKind::ForceVanished) || o.3 > 20.0 || o.4 > limit_mm_s)
        .collect();
    let peak = outcomes.iter().map(|o| o.4).fold(0.0, f64::max);
    let slowest = outcomes
        .iter()
        .filter(|o| o.2 == Some(StopKind::ForceVanished))
        .map(|o| o.3)
        .fold(0.0, f64::max);
    println!(
        "{preset} on {piece}: {} moments, {} not met; highest true speed {peak:.1} mm/s, \
         slowest force_vanished stop {slowest:.1} ms after",
        outcomes.len(),
        missed.len()
    );
    for (seed, at_s, kind, after_ms, peak_mm_s) in missed {
        let stop = match kind {
            Some(kind) => format!("{} {after_ms:.1} ms after", kind.name()),
            None => "no stop within 1 s".to_owned(),
        };
        println!("  seed {seed} at {at_s:.3} s: {stop}, {peak_mm_s:.1} mm/s");
    }
    Ok(())
}
