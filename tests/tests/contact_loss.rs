//! The contact-loss reaction (`[recovery]`, beyond the thesis): its search never starts on the
//! thesis's runs, it brings the tool back sooner and softer after it flies off a rounded corner
//! at 20 mm/s, it keeps the contact loss short at an outside corner soon after an inside corner,
//! and when the workpiece is taken away it searches at a bounded speed and then stops the run,
//! where the thesis's law runs into a velocity-limit stop.

use control::{ControllerParams, Phase, StopReason};
use sim::{PRESETS, PlantParams, RunConfig, RunSetup, Sample, Workpiece};
use std::sync::Arc;

fn with_recovery(mut params: ControllerParams, enabled: bool) -> ControllerParams {
    params.recovery.enabled = enabled;
    params
}

/// Every shipped preset on seeds 1-4, on the thesis piece: the search never starts (no loss of
/// contact moves the tool 0.5 mm past its last contact: the bounce after first contact and the
/// short losses where the fillet meets the arc move it away from the surface), and the
/// metrics are the same with the reaction on (the default) and off, but where a loss lasted
/// the loss delay and the release of the force integral's pull shortened it (the dynamics-based
/// PI's end corner): there the contact loss is shorter with the reaction, never longer.
#[test]
fn the_reaction_never_starts_on_the_thesis_runs() {
    let mut differ = Vec::new();
    for (name, _) in PRESETS {
        for seed in contourlab_tests::SEEDS {
            let on = contourlab_tests::setup(name, seed);
            assert!(on.params.recovery.enabled, "on by default");
            let off = on.with_params(with_recovery(on.params, false));
            let (m_on, m_off) = (
                on.run(150.0, || false, |_, _| {}).metrics,
                off.run(150.0, || false, |_, _| {}).metrics,
            );
            let same = format!("{m_on:?}") == format!("{m_off:?}");
            let shorter = m_on.contact_loss_time_s < m_off.contact_loss_time_s;
            if m_on.search_time_s != 0.0 || !(same || shorter) {
                differ.push(format!(
                    "{name} seed {seed}: searched {} s\n on {m_on:?}\noff {m_off:?}",
                    m_on.search_time_s
                ));
            }
        }
    }
    assert!(differ.is_empty(), "{differ:#?}");
}

/// A workpiece of a sharp inside corner, a face of `gap_mm`, and a sharp outside corner
/// (`inside_deg`, `outside_deg`: the contour's turns), between faces of 90 and 60 mm; its
/// fixture derived from the first face.
fn close_corners(inside_deg: f64, gap_mm: f64, outside_deg: f64) -> Workpiece {
    let (mut p, mut heading) = ([170.0f64, 470.0f64], 180.0f64);
    let mut text = String::from(
        "name = \"close corners\"\n[roughness]\nrms_mm = 0.05\n\
         wavelengths_mm = [4.3, 7.9, 13.0, 29.0]\nseed = 2016\n",
    );
    for (turn, length) in [(0.0, 90.0), (inside_deg, gap_mm), (-outside_deg, 60.0)] {
        heading += turn;
        let (s, c) = (heading.to_radians().sin(), heading.to_radians().cos());
        let q = [p[0] + length * c, p[1] + length * s];
        text.push_str(&format!(
            "[[segment]]\nkind = \"line\"\nfrom_mm = [{:.4}, {:.4}]\nto_mm = [{:.4}, {:.4}]\n",
            p[0], p[1], q[0], q[1]
        ));
        p = q;
    }
    let rig = PlantParams::shipped().expect("shipped rig");
    let (max, min) = rig.workpiece_reach_m();
    Workpiece::from_toml("close-corners.toml", &text, max, min).expect("a valid piece")
}

/// Corners close together: a sharp outside corner of 30-90° 5-30 mm after a sharp inside
/// corner of 60° (the turns of the contour), at 3 mm/s, seeds 1-4: the contact is lost at most
/// 0.5 s in all, and every run reaches the contour's end. Pressed into both walls of the inside
/// corner the force integral winds down (to -13 N); without the release of its pull after the
/// loss delay, it held the tool off the next face for up to 3.3 s while it unwound, the
/// shoulder stuck in stiction.
#[test]
fn an_outside_corner_soon_after_an_inside_corner_loses_contact_briefly() {
    let params = RunConfig::preset(sim::DEFAULT_PRESET)
        .expect("default preset")
        .params;
    let rig = PlantParams::shipped().expect("shipped rig");
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for gap_mm in [5.0, 10.0, 20.0, 30.0] {
        for outside_deg in [30.0, 45.0, 60.0, 90.0] {
            let wp = Arc::new(close_corners(60.0, gap_mm, outside_deg));
            for seed in contourlab_tests::SEEDS {
                let m = RunSetup::new(params, rig, wp.clone(), seed)
                    .run(150.0, || false, |_, _| {})
                    .metrics;
                worst = worst.max(m.contact_loss_time_s);
                if !m.end_reached || m.contact_loss_time_s > 0.5 {
                    failures.push(format!(
                        "{gap_mm} mm, outside {outside_deg} deg, seed {seed}: end {}, \
                         contact lost {:.3} s, stop {:?}",
                        m.end_reached, m.contact_loss_time_s, m.stop
                    ));
                }
            }
        }
    }
    eprintln!("longest contact loss {worst:.3} s");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The shipped rig and the default preset at 20 mm/s (velocity limit 100 mm/s, as the
/// Section 3.3.5 preset sets for that speed).
fn fast_on(workpiece: &str, seed: u64, recovery: bool) -> RunSetup {
    let rig = PlantParams::shipped().expect("shipped rig");
    let mut params = RunConfig::preset(sim::DEFAULT_PRESET)
        .expect("preset")
        .params;
    params.velocity.v_c_mm_s = 20.0;
    params.safety.velocity_limit_mm_s = 100.0;
    let (max, min) = rig.workpiece_reach_m();
    let wp = Workpiece::shipped(workpiece, max, min)
        .expect("a shipped name")
        .expect("a valid piece");
    RunSetup::new(with_recovery(params, recovery), rig, Arc::new(wp), seed)
}

/// At 20 mm/s the estimate (2.46) with K_θ 0.005 lags the rounded outside corner and the tool
/// flies off the surface; the thesis's law brings it back with the force integral wound up,
/// after 1.6-1.7 s. With the reaction the integral's pull is let go after the loss delay, and
/// the tool is back before the search would start: the tool still tracks to the end, the
/// contact is lost at most a third as long (0.39-0.49 s on seeds 1-4), and every seed's return
/// is softer than any seed's without it (26.2-26.4 N against 30.6-39.3 N). Before the release,
/// the search brought it back at 3 mm/s along the normal after a longer loss, at 23.4-23.7 N
/// (a mean ratio to the law's 0.66, against 0.73 now): the return is a little harder than the
/// search's and four times sooner.
#[test]
fn the_reaction_brings_the_tool_back_sooner_and_softer_after_a_rounded_corner_at_20_mm_s() {
    let mut failures = Vec::new();
    let mut peaks_off = Vec::new();
    let mut peaks_on = Vec::new();
    for seed in contourlab_tests::SEEDS {
        let mut peaks = [0.0f64; 2];
        let mut metrics = Vec::new();
        for (k, recovery) in [false, true].into_iter().enumerate() {
            let m = fast_on("outside-rounded-90", seed, recovery)
                .run(
                    60.0,
                    || false,
                    |s, _| {
                        if s.tel.phase == Phase::Tracking {
                            peaks[k] = peaks[k].max(s.truth.contact_force_n.norm());
                        }
                    },
                )
                .metrics;
            metrics.push(m);
        }
        let (off, on) = (&metrics[0], &metrics[1]);
        if !(off.end_reached
            && on.end_reached
            && 3.0 * on.contact_loss_time_s <= off.contact_loss_time_s)
        {
            failures.push(format!(
                "seed {seed}: end off {} on {}, contact lost off {:.3} s on {:.3} s",
                off.end_reached, on.end_reached, off.contact_loss_time_s, on.contact_loss_time_s
            ));
        }
        peaks_off.push(peaks[0]);
        peaks_on.push(peaks[1]);
    }
    let hardest_on = peaks_on.iter().copied().fold(0.0, f64::max);
    let softest_off = peaks_off.iter().copied().fold(f64::INFINITY, f64::min);
    if hardest_on >= softest_off {
        failures.push(format!(
            "peak force with the reaction {peaks_on:.1?} N, without {peaks_off:.1?} N"
        ));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// What a run does after the workpiece is taken away at 40 s, while tracking the first line.
struct Gone {
    /// First tick the reaction searched, s after the removal.
    search_after_s: Option<f64>,
    /// Fastest tip speed between the removal and the stop, mm/s.
    peak_speed_mm_s: f64,
    stop: Option<StopReason>,
    /// Tip speed 2 s after the stop, mm/s.
    speed_after_stop_mm_s: Option<f64>,
}

fn take_away(seed: u64, recovery: bool) -> Gone {
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, seed);
    // The force-vanish stop off: it stops such a run 3 ms after the removal, before any search
    // (tests/tests/lunge.rs); here the search is what is tested, as for a surface that goes
    // more slowly.
    let mut params = with_recovery(setup.params, recovery);
    params.safety.vanish_ratio = 0.0;
    let setup = setup.with_params(params);
    let mut rig = setup.rig();
    let removal_tick = 40_000;
    let mut gone = Gone {
        search_after_s: None,
        peak_speed_mm_s: 0.0,
        stop: None,
        speed_after_stop_mm_s: None,
    };
    let mut stopped_at = None;
    for tick in 0..60_000u64 {
        if tick == removal_tick {
            assert_eq!(rig.phase(), Phase::Tracking, "tracking when the part goes");
            rig.plant_mut().set_workpiece_present(false);
        }
        let s: Sample = rig.step().sample;
        if tick < removal_tick {
            continue;
        }
        let after_s = (tick - removal_tick) as f64 * 1e-3;
        if s.tel.recovering && gone.search_after_s.is_none() {
            gone.search_after_s = Some(after_s);
        }
        let speed = s.truth.tip_vel_m_s.norm() * 1e3;
        match stopped_at {
            None => {
                gone.peak_speed_mm_s = gone.peak_speed_mm_s.max(speed);
                if rig.phase() == Phase::Stopped {
                    stopped_at = Some(tick);
                    gone.stop = rig.stop_reason();
                }
            }
            Some(t) if tick == t + 2_000 => {
                gone.speed_after_stop_mm_s = Some(speed);
                break;
            }
            Some(_) => {}
        }
    }
    gone
}

/// Taken away at 40 s: the thesis's law pushes into free space with the force integral
/// winding up until the velocity limit stops the run, the true tip speed reaching 178-193 mm/s
/// (the limit watches the 3 Hz velocity estimate, which lags). The reaction starts searching
/// within 0.2 s (measured 55-61 ms: 30 ms below 1 N and 0.5 mm past the last contact; at
/// 1 mm the tool's own inertia, read as it accelerates into the space where the surface was,
/// passed 1 N first on seed 1, 88 ms after the removal), slows the
/// tool to the search speeds (3 mm/s along the normal, 1 mm/s along the tangent), its peak
/// (25-28 mm/s, reached before the search begins) under the 45 mm/s limit and a quarter of the
/// thesis law's, and stops the run with "contact lost" once it has searched 10 mm. In both
/// cases the arm is at rest 2 s after the stop.
#[test]
fn a_workpiece_taken_away_is_searched_for_then_the_run_stops() {
    let mut failures = Vec::new();
    for seed in contourlab_tests::SEEDS {
        let off = take_away(seed, false);
        let on = take_away(seed, true);
        let off_ok = matches!(off.stop, Some(StopReason::VelocityLimit { .. }))
            && off.speed_after_stop_mm_s.is_some_and(|v| v < 0.5);
        let on_ok = on.search_after_s.is_some_and(|t| t < 0.2)
            && on.peak_speed_mm_s < 45.0
            && on.peak_speed_mm_s < 0.25 * off.peak_speed_mm_s
            && matches!(on.stop, Some(StopReason::ContactLost { searched_mm }) if searched_mm >= 10.0)
            && on.speed_after_stop_mm_s.is_some_and(|v| v < 0.5);
        if !(off_ok && on_ok) {
            failures.push(format!(
                "seed {seed}:\n off: stop {:?}, peak {:.1} mm/s, after stop {:?}\n on: search after \
                 {:?} s, stop {:?}, peak {:.1} mm/s, after stop {:?}",
                off.stop.map(|s| s.to_string()),
                off.peak_speed_mm_s,
                off.speed_after_stop_mm_s,
                on.search_after_s,
                on.stop.map(|s| s.to_string()),
                on.peak_speed_mm_s,
                on.speed_after_stop_mm_s
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
