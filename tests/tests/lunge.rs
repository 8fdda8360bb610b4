//! The workpiece taken from under the tool while tracking (and in the contact's first
//! transient): the force-vanish stop (`control::safety::VanishWatch`) comes within 20 ms of
//! the moment, before the force
//! integral throws the tool into the space where the surface was, so the tool's true speed
//! never exceeds the velocity limit (45 mm/s); and no shipped preset or workpiece stops on it
//! without a fault.

use control::{Phase, StopKind};
use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
use std::sync::Arc;

/// The seeds of the goal.
const SEEDS: std::ops::RangeInclusive<u64> = 1..=8;

/// When tracking starts and ends on the default run of a seed, s.
fn tracking_window(seed: u64) -> (f64, f64) {
    contourlab_tests::setup(sim::DEFAULT_PRESET, seed)
        .tracking_window()
        .expect("the default run tracks")
}

/// The workpiece gone at each moment `moments(seed)` gives (s, with a label), seeds 1-8:
/// every run stops on the vanished force within 20 ms, the tool's true speed from the moment
/// on under the 45 mm/s velocity limit.
fn assert_stops_before_the_lunge(moments: impl Fn(u64) -> Vec<(f64, String)>) {
    let limit_mm_s = control::ControllerParams::default()
        .safety
        .velocity_limit_mm_s;
    let mut failures = Vec::new();
    let (mut worst_ms, mut worst_peak) = (0.0f64, 0.0f64);
    for seed in SEEDS {
        for (at_s, label) in moments(seed) {
            let sim::WorkpieceGone {
                stop: kind,
                after_ms,
                peak_mm_s,
            } = contourlab_tests::setup(sim::DEFAULT_PRESET, seed).workpiece_gone_at(at_s);
            worst_ms = worst_ms.max(after_ms);
            worst_peak = worst_peak.max(peak_mm_s);
            if kind != Some(StopKind::ForceVanished) || after_ms > 20.0 || peak_mm_s > limit_mm_s {
                failures.push(format!(
                    "seed {seed}, gone {label}: {kind:?} {after_ms:.1} ms after, \
                     peak {peak_mm_s:.1} mm/s"
                ));
            }
        }
    }
    eprintln!("slowest stop {worst_ms:.1} ms after, highest true speed {worst_peak:.1} mm/s");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The workpiece gone at 19 moments spread over tracking (from 0.2 s after first contact to
/// 0.2 s before the end of the contour), seeds 1-8.
#[test]
fn the_tool_stops_before_it_lunges_when_the_workpiece_goes() {
    assert_stops_before_the_lunge(|seed| {
        let (start, end) = tracking_window(seed);
        (0..19)
            .map(|k| {
                let at_s = start + 0.2 + (end - start - 0.4) * f64::from(k) / 18.0;
                (at_s, format!("at {at_s:.3} s"))
            })
            .collect()
    });
}

/// The workpiece gone in the contact's first transient: at the first tick of tracking and
/// every 2 ms for the 50 ms after it (the impact's peak, the force still rising and far from
/// the filtered force: the jump rule), seeds 1-8.
#[test]
fn the_tool_stops_before_it_lunges_when_the_workpiece_goes_at_first_contact() {
    assert_stops_before_the_lunge(|seed| {
        let (start, _) = tracking_window(seed);
        (0..=25)
            .map(|k| {
                (
                    start + 0.002 * f64::from(k),
                    format!("{} ms into tracking", 2 * k),
                )
            })
            .collect()
    });
}

/// The workpiece gone in the end corner of the thesis piece, every 10 ms from 60 ms before the
/// tool's centre is 3 mm of arc short of it to 190 ms after (the fault matrix's moment): the
/// force along the held θ_n is easing off there as the estimate turns between the two walls,
/// far from the lagging filtered force (the trend rule), seeds 1-8.
#[test]
fn the_tool_stops_before_it_lunges_when_the_workpiece_goes_in_the_end_corner() {
    assert_stops_before_the_lunge(|seed| {
        let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, seed);
        let mut near_s = None;
        setup.run(
            150.0,
            || false,
            |s, _| {
                if s.tel.phase == Phase::Tracking
                    && near_s.is_none()
                    && s.truth.s_m > contourlab_tests::END_CORNER_S_M - 0.003
                {
                    near_s = Some(s.tel.time_s);
                }
            },
        );
        let near_s = near_s.expect("the default run reaches the end corner");
        (-6..=19)
            .map(|k| {
                let at_s = near_s + 0.01 * f64::from(k);
                (
                    at_s,
                    format!("{:+} ms from 3 mm before the end corner", 10 * k),
                )
            })
            .collect()
    });
}

/// Without a fault, no shipped preset on the thesis workpiece and no shipped workpiece under
/// the default preset stops on the vanished force, seeds 1-8 (the full matrix, every preset on
/// every workpiece, is in docs/faults.md with the command that reruns it).
#[test]
fn no_shipped_run_stops_on_a_vanished_force() {
    let rig = PlantParams::shipped().expect("shipped rig");
    let (max, min) = rig.workpiece_reach_m();
    let mut cases: Vec<(&str, &str)> = sim::PRESETS.iter().map(|(p, _)| (*p, "thesis")).collect();
    cases.extend(
        sim::WORKPIECES
            .iter()
            .map(|(w, _)| (sim::DEFAULT_PRESET, *w)),
    );
    let mut failures = Vec::new();
    for (preset, workpiece) in cases {
        let params = RunConfig::preset(preset).expect("shipped preset").params;
        let wp = Arc::new(
            Workpiece::shipped(workpiece, max, min)
                .expect("shipped workpiece")
                .expect("loads"),
        );
        for seed in SEEDS {
            let out = RunSetup::new(params, rig, wp.clone(), seed).run(150.0, || false, |_, _| {});
            if let Some(stop) = out.stop.filter(|s| s.kind() == StopKind::ForceVanished) {
                failures.push(format!("{preset} on {workpiece}, seed {seed}: {stop}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
