//! A run's story as data: the rig decides every event once (started, phase, params, fault,
//! end of contour, stopped, reset, bookmark), at the tick it takes effect, and every view reads
//! them. A run started after idle ticks is the headless run, bit for bit, so that the window's
//! numbers are `contourlab run`'s.

use control::{Phase, StopKind};
use sim::events::bookmark_label;
use sim::{EventKind, EventsSink, Fault, FaultPlan, MetricsObserver, RunEvent, Sample, TickSink};
use std::path::Path;

fn kinds(events: &[RunEvent]) -> Vec<&'static str> {
    events.iter().map(|e| e.kind.name()).collect()
}

#[test]
fn a_run_tells_its_story_in_order_at_the_ticks_the_samples_show() {
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1);
    let mut events = Vec::new();
    let mut samples: Vec<Sample> = Vec::new();
    let out = setup.run(
        150.0,
        || false,
        |s, e| {
            events.extend_from_slice(e);
            samples.push(*s);
        },
    );
    let phases: Vec<(Phase, Phase)> = events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Phase { from, to } => Some((from, to)),
            _ => None,
        })
        .collect();
    assert_eq!(
        phases,
        [
            (Phase::Idle, Phase::BiasCapture),
            (Phase::BiasCapture, Phase::MoveToStart),
            (Phase::MoveToStart, Phase::Settle),
            (Phase::Settle, Phase::Approach),
            (Phase::Approach, Phase::Tracking),
            (Phase::Tracking, Phase::Stopped),
        ]
    );
    let story: Vec<&str> = kinds(&events)
        .into_iter()
        .filter(|k| *k != "phase")
        .collect();
    assert_eq!(story, ["started", "end_of_contour", "stopped"]);
    assert_eq!(events[0].tick, 0);
    // Every event sits at the tick whose sample shows it.
    for e in &events {
        let s = samples.iter().find(|s| s.tick == e.tick).expect("a sample");
        assert_eq!(e.time_s, s.tel.time_s);
        match e.kind {
            EventKind::Phase { to, .. } => assert_eq!(s.tel.phase, to, "{e:?}"),
            EventKind::Stopped { reason } => {
                assert_eq!(reason.kind(), StopKind::EndOfContour);
                assert_eq!(s.tel.stop, Some(reason));
                let first = samples.iter().find(|s| s.tel.stop.is_some());
                assert_eq!(
                    first.map(|s| s.tick),
                    Some(e.tick),
                    "the first tick with a stop"
                );
            }
            EventKind::EndOfContour { arc_length_m } => {
                assert_eq!(arc_length_m, s.truth.s_m);
                assert_eq!(s.tel.phase, Phase::Tracking, "the last tracked tick");
            }
            _ => {}
        }
    }
    assert_eq!(
        out.stop.map(|s| s.kind()),
        Some(StopKind::EndOfContour),
        "the outcome's stop is the event's"
    );
    assert_eq!(out.metrics.stop_kind, Some(StopKind::EndOfContour));
}

#[test]
fn a_start_after_idle_ticks_is_the_headless_run_bit_for_bit() {
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 3);
    let ticks = 30_000;
    let mut fresh = setup.rig();
    let mut late = setup.idle_rig();
    for _ in 0..777 {
        late.step();
    }
    late.start();
    let mut obs_fresh = MetricsObserver::new(&setup.workpiece.contour, &setup.rig);
    let mut obs_late = MetricsObserver::new(&setup.workpiece.contour, &setup.rig);
    for k in 0..ticks {
        let a = fresh.step();
        let (sa, ea) = (a.sample, a.events.to_vec());
        obs_fresh.observe(&ea, &sa);
        let b = late.step();
        let (sb, eb) = (b.sample, b.events.to_vec());
        obs_late.observe(&eb, &sb);
        assert_eq!(sb.tick, sa.tick + 777);
        assert!(
            sa.tel == sb.tel && sa.truth == sb.truth,
            "tick {k} of the run differs"
        );
        assert_eq!(kinds(&ea), kinds(&eb), "tick {k}");
    }
    assert!(obs_fresh.running());
    assert_eq!(obs_fresh.live(), obs_late.live());
    assert!(
        obs_late.live().is_some_and(|m| m.mean_normal_force_n > 5.0),
        "30 s run into tracking"
    );
}

#[test]
fn edits_bookmarks_faults_stops_and_resets_are_events() {
    let spike: Fault = "force-spike@2".parse().expect("a fault");
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1)
        .with_faults(FaultPlan::of(&[spike]).expect("a plan"));
    let mut rig = setup.rig();
    let mut all: Vec<RunEvent> = Vec::new();
    let mut step = |rig: &mut sim::Rig, n: usize| {
        for _ in 0..n {
            all.extend_from_slice(rig.step().events);
        }
    };
    step(&mut rig, 1000);
    let before = setup.params;
    let mut edited = before;
    edited.velocity.k_v = 12.0;
    rig.apply_params(&edited, 1);
    edited.velocity.k_v = 13.5;
    edited.force.f_c_n = 12.0;
    rig.apply_params(&edited, 2);
    rig.bookmark(bookmark_label("before the spike"));
    let t = rig.step();
    let (tick, events) = (t.sample.tick, t.events.to_vec());
    assert_eq!(t.sample.params_version, 2);
    assert_eq!(kinds(&events), ["params", "bookmark"]);
    let EventKind::Params(p) = events[0].kind else {
        panic!("{events:?}")
    };
    assert_eq!(
        (p.version, p.old, p.new),
        (2, before, edited),
        "one event: the set that ran"
    );
    let changes: Vec<String> = p.changes().map(|c| c.to_string()).collect();
    assert_eq!(changes, ["f_c: 10 -> 12 N", "K_v: 10 -> 13.5 1/s"]);
    let mut jsonl = EventsSink::new(Vec::new(), Path::new("memory.jsonl"));
    jsonl.push(&t.sample, &events).expect("memory");
    let text = String::from_utf8(jsonl.into_inner()).expect("UTF-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        format!(
            "{{\"tick\":{tick},\"time_s\":1.0,\"kind\":\"params\",\"version\":2,\"changes\":[\
             {{\"key\":\"force.f_c_n\",\"symbol\":\"f_c\",\"unit\":\"N\",\"old\":10.0,\"new\":12.0}},\
             {{\"key\":\"velocity.k_v\",\"symbol\":\"K_v\",\"unit\":\"1/s\",\"old\":10.0,\"new\":13.5}}]}}"
        )
    );
    assert_eq!(
        lines[1],
        format!(
            "{{\"tick\":{tick},\"time_s\":1.0,\"kind\":\"bookmark\",\"label\":\"before the spike\"}}"
        )
    );
    step(&mut rig, 1500);
    let faults: Vec<(u64, bool)> = all
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Fault { fault, began } => {
                assert_eq!(fault, spike);
                Some((e.tick, began))
            }
            _ => None,
        })
        .collect();
    assert_eq!(
        faults,
        [(2000, true), (2001, false)],
        "a one-tick spike at 2 s"
    );
    rig.supervisor_mut().stop();
    let stop = rig.step().events.to_vec();
    assert_eq!(kinds(&stop), ["phase", "stopped"]);
    assert!(
        matches!(stop[1].kind, EventKind::Stopped { reason } if reason.kind() == StopKind::UserStop)
    );
    let quiet = rig.step().events.len();
    assert_eq!(quiet, 0, "a stop is told once");
    rig.reset(&edited, 1);
    let reset = rig.step().events.to_vec();
    assert_eq!(kinds(&reset), ["reset", "phase"]);
    assert!(matches!(
        reset[1].kind,
        EventKind::Phase {
            from: Phase::Stopped,
            to: Phase::Idle
        }
    ));
    rig.start();
    let started = rig.step().events.to_vec();
    assert_eq!(kinds(&started), ["started", "phase"]);
    assert_eq!(rig.events_dropped(), 0);
}

#[test]
fn the_conventional_pi_stop_is_a_velocity_limit_event() {
    let setup = contourlab_tests::setup("table-3.2-conventional-pi", 1);
    let mut stops = Vec::new();
    let out = setup.run(
        150.0,
        || false,
        |_, e| {
            stops.extend(e.iter().filter_map(|e| match e.kind {
                EventKind::Stopped { reason } => Some(reason),
                _ => None,
            }));
        },
    );
    assert_eq!(stops.len(), 1);
    assert_eq!(stops[0].kind(), StopKind::VelocityLimit);
    assert_eq!(out.metrics.stop_kind, Some(StopKind::VelocityLimit));
    assert!(stops[0].is_fault() && out.metrics.safety_stop.is_some());
}
