//! The fault matrix: every kind of injected fault at four moments of the default run (free
//! motion, first contact, tracking, the end corner), each with its designed reaction: ridden
//! through, or a safe stop whose reason names what the controller's monitor detected. Every
//! run keeps finite drive commands at every tick, gives every tick to its sink, and goes on
//! after its stop until the arm is at rest.

use control::{Phase, Sensor, StopReason};
use sim::{Fault, FaultKind, FaultPlan, RunSetup, Sample};

/// The moments of the default run (seed 1) at which faults are injected, s after the start.
fn moments() -> [(&'static str, f64); 4] {
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1);
    let (mut moving, mut contact, mut corner) = (None, None, None);
    setup.run(
        150.0,
        || false,
        |s, _| {
            let t = s.tel.time_s;
            if s.tel.phase == Phase::MoveToStart && moving.is_none() {
                moving = Some(t + 0.5);
            }
            if s.tel.phase == Phase::Tracking && contact.is_none() {
                contact = Some(t);
            }
            if s.tel.phase == Phase::Tracking
                && corner.is_none()
                && s.truth.s_m > contourlab_tests::END_CORNER_S_M - 0.003
            {
                corner = Some(t);
            }
        },
    );
    let contact = contact.expect("the default run touches");
    [
        ("free motion", moving.expect("the default run moves")),
        ("first contact", contact),
        ("tracking", contact + 20.0),
        (
            "end corner",
            corner.expect("the default run reaches the corner"),
        ),
    ]
}

/// What a run with faults did.
struct Outcome {
    stop: Option<StopReason>,
    /// Time of the stop, s.
    stop_s: Option<f64>,
    ticks: u64,
    /// Every tick's drive command and torques were finite, the commands within ±0.85.
    commands_ok: bool,
    /// Tick numbers were 0, 1, 2, ... with no gap, and as many as the run counted.
    every_tick: bool,
    /// Whether the arm was at rest at the last tick (plant truth, under 0.1 mm/s).
    at_rest: bool,
    /// Seconds from the stop to the last tick.
    after_stop_s: f64,
    /// Ticks with the force reading rejected as a spike.
    rejected: u64,
    /// Ticks the controller missed (held) and ticks it counted as missed.
    held: u64,
    missed: u64,
    /// Largest tool-centre speed (truth) after the fault started, mm/s.
    peak_after_mm_s: f64,
}

fn run(faults: &[Fault]) -> Outcome {
    let setup: RunSetup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1)
        .with_faults(FaultPlan::of(faults).expect("a plan"));
    let onset = faults.iter().map(|f| f.at_s).fold(f64::INFINITY, f64::min);
    let mut o = Outcome {
        stop: None,
        stop_s: None,
        ticks: 0,
        commands_ok: true,
        every_tick: true,
        at_rest: false,
        after_stop_s: 0.0,
        rejected: 0,
        held: 0,
        missed: 0,
        peak_after_mm_s: 0.0,
    };
    let mut next_tick = 0u64;
    let mut last: Option<Sample> = None;
    let outcome = setup.run(
        150.0,
        || false,
        |s, _| {
            let t = &s.tel;
            o.commands_ok &= t.command.u.iter().all(|u| u.is_finite() && u.abs() <= 0.85)
                && t.tau1_nm.is_finite()
                && t.tau2_nm.is_finite();
            o.every_tick &= s.tick == next_tick;
            next_tick += 1;
            if o.stop_s.is_none() && t.stop.is_some() && t.stop != Some(StopReason::EndOfContour) {
                o.stop_s = Some(t.time_s);
            }
            o.rejected += u64::from(t.force_rejected);
            o.held += u64::from(s.held);
            o.missed += u64::from(t.missed_ticks);
            if t.time_s >= onset {
                o.peak_after_mm_s = o.peak_after_mm_s.max(s.truth.tip_vel_m_s.norm() * 1e3);
            }
            last = Some(*s);
        },
    );
    let last = last.expect("ticks");
    o.stop = outcome.stop;
    o.ticks = outcome.ticks;
    o.every_tick &= next_tick == outcome.ticks;
    o.at_rest = last.truth.tip_vel_m_s.norm() < sim::REST_SPEED_M_S;
    o.after_stop_s = o.stop_s.map_or(0.0, |s| last.tel.time_s - s);
    o
}

fn fault(kind: FaultKind, at_s: f64) -> Fault {
    Fault::new(kind, at_s)
}

/// The designed reaction to each kind, checked at each moment.
#[test]
fn every_fault_at_every_moment_gets_its_reaction() {
    let moments = moments();
    let mut failures = Vec::new();
    for kind in FaultKind::ALL {
        for (moment, at_s) in moments {
            let o = run(&[fault(kind, at_s)]);
            let stop_s = o.stop_s.unwrap_or(f64::NAN);
            let detected_after_ms = (stop_s - at_s) * 1e3;
            let mut bad = Vec::new();
            if !o.commands_ok {
                bad.push("a non-finite or out-of-range drive command".to_string());
            }
            if !o.every_tick {
                bad.push("ticks missing from the sink".into());
            }
            if o.stop.is_some_and(|s| s.is_fault()) && !o.at_rest {
                bad.push(format!(
                    "not at rest {:.2} s after the stop",
                    o.after_stop_s
                ));
            }
            let expected = match kind {
                // One reading of 500 N: rejected, the run goes on to the contour's end.
                FaultKind::ForceSpike => {
                    if o.rejected != 1 {
                        bad.push(format!("{} readings rejected, expected 1", o.rejected));
                    }
                    o.stop == Some(StopReason::EndOfContour)
                }
                FaultKind::ForceDropout => {
                    matches!(
                        o.stop,
                        Some(StopReason::SensorStale {
                            sensor: Sensor::Force,
                            ..
                        })
                    ) && detected_after_ms <= 6.0
                }
                FaultKind::ForceSaturation => {
                    matches!(o.stop, Some(StopReason::ForceSaturated { .. }))
                        && detected_after_ms <= 4.0
                }
                FaultKind::ForceNan => {
                    o.stop
                        == Some(StopReason::NonFinite {
                            what: "force readings",
                        })
                        && detected_after_ms <= 1.0
                }
                FaultKind::EncoderJump => {
                    matches!(o.stop, Some(StopReason::EncoderJump { joint: 1, .. }))
                        && detected_after_ms <= 1.0
                }
                FaultKind::EncoderFreeze => {
                    matches!(
                        o.stop,
                        Some(StopReason::SensorStale {
                            sensor: Sensor::Encoder(1),
                            ..
                        })
                    ) && detected_after_ms <= 6.0
                }
                FaultKind::DriveLoss => {
                    o.stop == Some(StopReason::DriveFault { joint: 1 }) && detected_after_ms <= 1.0
                }
                // Before contact the approach finds nothing. Pressed at 10 N while tracking,
                // at first contact (the force still rising, the jump rule) and in the end
                // corner (the force easing off as the estimate turns, far from the lagging
                // filtered force: the trend rule), the force vanishes at once and the
                // force-vanish stop comes within 20 ms, before the tool lunges.
                FaultKind::WorkpieceGone => match moment {
                    "free motion" => o.stop == Some(StopReason::NoContact),
                    _ => {
                        matches!(o.stop, Some(StopReason::ForceVanished { .. }))
                            && detected_after_ms <= 20.0
                            && o.peak_after_mm_s <= 45.0
                    }
                },
                // 50 ms without the controller: held commands, then a stop naming the gap.
                FaultKind::LoopStall => {
                    if o.held != 50 {
                        bad.push(format!("{} held ticks, expected 50", o.held));
                    }
                    o.stop == Some(StopReason::LoopStall { missed_ms: 50.0 })
                        && detected_after_ms <= 51.0
                }
            };
            // docs/faults.md's table is made from these lines (`-- --nocapture`).
            eprintln!(
                "{:16} {moment:13} {at_s:>8.3} s {:>7.1} ms  peak {:>5.0} mm/s  rest {:.2} s  {}",
                kind.name(),
                detected_after_ms,
                o.peak_after_mm_s,
                o.after_stop_s,
                o.stop.map_or("no stop".into(), |s| s.to_string())
            );
            if !expected {
                bad.push(format!(
                    "stopped for {:?} {detected_after_ms:.1} ms after it",
                    o.stop
                ));
            }
            if !bad.is_empty() {
                failures.push(format!(
                    "{} at {moment} ({at_s:.3} s): {}",
                    kind.name(),
                    bad.join("; ")
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Short faults are ridden through: a 3 ms force dropout, a 5 ms loop stall, a 2 ms encoder
/// freeze and a 2 ms saturation while tracking leave the run to reach the end of the contour.
#[test]
fn short_faults_are_ridden_through() {
    let at = moments()[2].1;
    for (text, check) in [
        (format!("force-dropout@{at}+0.003"), "dropout"),
        (format!("loop-stall@{at}+0.005"), "stall"),
        (format!("encoder-freeze:2@{at}+0.002"), "freeze"),
        (format!("force-saturation@{at}+0.002"), "saturation"),
    ] {
        let f: Fault = text.parse().expect("a fault");
        let o = run(&[f]);
        assert_eq!(o.stop, Some(StopReason::EndOfContour), "{text}");
        assert!(o.commands_ok && o.every_tick, "{text}");
        if check == "stall" {
            assert_eq!((o.held, o.missed), (5, 5), "{text}");
        }
    }
}

/// The same faults give the same run, bit for bit.
#[test]
fn faulted_runs_are_deterministic() {
    let at = moments()[2].1;
    let faults = [
        fault(FaultKind::ForceSpike, at),
        fault(FaultKind::DriveLoss, at + 1.0),
    ];
    let digest = |faults: &[Fault]| {
        let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1)
            .with_faults(FaultPlan::of(faults).expect("a plan"));
        let mut h = 0u64;
        setup.run(
            150.0,
            || false,
            |s, _| {
                for v in [
                    s.tel.tau1_nm,
                    s.tel.tau2_nm,
                    s.truth.tip_m.x,
                    s.truth.tip_m.y,
                ] {
                    h = h.rotate_left(5) ^ v.to_bits();
                }
            },
        );
        h
    };
    assert_eq!(digest(&faults), digest(&faults));
}
