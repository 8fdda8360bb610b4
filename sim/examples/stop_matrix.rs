//! How every shipped preset stops on every shipped workpiece, without a fault: the matrix the
//! safety stops are checked against for false stops (docs/faults.md).
//!
//! ```sh
//! cargo run --release -p contourlab-sim --example stop_matrix -- SEEDS
//! cargo run --release -p contourlab-sim --example stop_matrix -- 8
//! ```
//!
//! Runs each preset on each workpiece with seeds 1 to SEEDS for up to 150 s, as
//! `contourlab run --preset P --workpiece W --seed S` does, all cores at once; prints how many
//! runs stopped of each kind, then every run that did not reach the contour's end, with the
//! simulated time of its stop, and last the highest true tip speeds in tracking of the runs
//! that did reach it (how fast a tool moves in runs that no speed check may stop).

use control::{Phase, StopKind};
use rayon::prelude::*;
use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
use std::collections::BTreeMap;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seeds: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("SEEDS {s:?}: {e}"))?,
        None => return Err("usage: stop_matrix SEEDS".into()),
    };
    let rig = PlantParams::shipped()?;
    let (max, min) = rig.workpiece_reach_m();
    let mut pieces = Vec::new();
    for (name, _) in sim::WORKPIECES {
        let wp = Workpiece::shipped(name, max, min).ok_or("no such workpiece")??;
        pieces.push((*name, Arc::new(wp)));
    }
    let mut runs = Vec::new();
    for (preset, _) in sim::PRESETS {
        let params = RunConfig::preset(preset)?.params;
        for (piece, wp) in &pieces {
            for seed in 1..=seeds {
                runs.push((*preset, *piece, params, wp.clone(), seed));
            }
        }
    }
    let stops: Vec<_> = runs
        .par_iter()
        .map(|(preset, piece, params, wp, seed)| {
            let mut peak_m_s = 0.0f64;
            let out = RunSetup::new(*params, rig, wp.clone(), *seed).run(
                150.0,
                || false,
                |s, _| {
                    if s.tel.phase == Phase::Tracking {
                        peak_m_s = peak_m_s.max(s.truth.tip_vel_m_s.norm());
                    }
                },
            );
            let kind = out.stop.map(|s| s.kind());
            (*preset, *piece, *seed, kind, out.stop_time_s, peak_m_s)
        })
        .collect();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &stops {
        *counts.entry(name(s.3)).or_default() += 1;
    }
    println!(
        "{} runs ({} presets, {} workpieces, seeds 1-{seeds}):",
        stops.len(),
        sim::PRESETS.len(),
        pieces.len()
    );
    for (kind, n) in &counts {
        println!("  {n:5} {kind}");
    }
    for (preset, piece, seed, kind, at_s, _) in &stops {
        if *kind != Some(StopKind::EndOfContour) {
            let at = at_s.map_or(String::new(), |t| format!(" at {t:.3} s"));
            println!("{preset} on {piece}, seed {seed}: {}{at}", name(*kind));
        }
    }
    let mut ends: Vec<_> = stops
        .iter()
        .filter(|s| s.3 == Some(StopKind::EndOfContour))
        .collect();
    ends.sort_by(|a, b| a.5.total_cmp(&b.5));
    if let Some(top) = ends.last() {
        let at = |share: f64| ends[((ends.len() - 1) as f64 * share) as usize].5 * 1e3;
        println!(
            "highest true tip speed in tracking of the {} runs that reach the end: median {:.1}, \
             90% {:.1}, 99% {:.1} mm/s, at most {:.1} ({} on {}, seed {})",
            ends.len(),
            at(0.5),
            at(0.9),
            at(0.99),
            top.5 * 1e3,
            top.0,
            top.1,
            top.2
        );
    }
    Ok(())
}

/// How a run ended, as `contourlab run` names it.
fn name(kind: Option<StopKind>) -> &'static str {
    kind.map_or("still going at 150 s", StopKind::name)
}
