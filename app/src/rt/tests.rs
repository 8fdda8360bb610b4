//! The loop thread, run for real: order, drops, parameter sets, time scale, shutdown.

use super::*;
use sim::{PlantParams, RunConfig, Workpiece};

fn cfg() -> RtConfig {
    let params = RunConfig::preset("table-3.2-p-dob").unwrap().params;
    let wp = Arc::new(Workpiece::thesis().unwrap().clone());
    let setup = RunSetup::new(params, PlantParams::shipped().unwrap(), wp, 1);
    RtConfig {
        realtime: false,
        ..RtConfig::new(setup)
    }
}

fn drain_until(h: &mut RtHandle, mut f: impl FnMut(&Sample) -> bool) -> Vec<Sample> {
    let mut got = Vec::new();
    let end = Instant::now() + Duration::from_secs(20);
    while Instant::now() < end {
        while let Ok(s) = h.samples.pop() {
            let done = f(&s);
            got.push(s);
            if done {
                return got;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("condition not met in 20 s; {} samples", got.len());
}

/// N ticks produce N samples, in order, none dropped, when the consumer keeps up; the ticks
/// allocate nothing, and with memory locked the loop thread takes no page fault.
#[test]
fn ticks_arrive_in_order_without_drops() {
    let mut h = spawn(RtConfig {
        autostart: true,
        time_scale: 10.0,
        ..cfg()
    })
    .unwrap();
    let got = drain_until(&mut h, |s| s.tick >= 3000);
    for (i, s) in got.iter().enumerate() {
        assert_eq!(s.tick, i as u64);
    }
    h.shutdown();
    let mut last = LoopStats::default();
    while let Ok(s) = h.stats.pop() {
        last = s;
    }
    assert_eq!(last.telemetry_drops, 0);
    assert!(last.ticks >= 3000);
    assert_eq!(last.tick_allocations, Some(0), "allocations inside ticks");
    if last.memory_locked {
        // Locked as `lock_memory` locks: what the loop touches was faulted in before it began.
        assert_eq!(last.loop_page_faults, Some(0), "page faults of the loop");
    }
    assert!(!h.is_running());
}

/// A parameter set sent as one command is in force from one tick on, whole.
#[test]
fn a_parameter_set_lands_whole_at_a_tick_boundary() {
    let mut h = spawn(RtConfig {
        autostart: true,
        time_scale: 5.0,
        ..cfg()
    })
    .unwrap();
    drain_until(&mut h, |s| s.tick >= 200);
    let mut p = cfg().setup.params;
    p.force.f_c_n = 12.5;
    p.velocity.k_v = 13.0;
    assert!(h.send(Command::Apply {
        version: 7,
        params: p
    }));
    let got = drain_until(&mut h, |s| s.params_version == 7);
    let first = got.last().unwrap();
    // The new force reference shows in the very tick that reports the new version...
    assert_eq!(first.tel.f_ref_n, 12.5);
    // ...and never before it.
    assert!(
        got.iter()
            .filter(|s| s.params_version != 7)
            .all(|s| s.tel.f_ref_n == 10.0)
    );
}

/// The time scale changes only the pacing: the same ticks give the same numbers.
#[test]
fn results_do_not_depend_on_the_time_scale() {
    let mut runs = Vec::new();
    for scale in [2.0, 20.0] {
        let mut h = spawn(RtConfig {
            autostart: true,
            time_scale: scale,
            ..cfg()
        })
        .unwrap();
        let got = drain_until(&mut h, |s| s.tick >= 1500);
        runs.push(
            got.into_iter()
                .take(1500)
                .map(|s| (s.tel, s.truth))
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(runs[0].len(), 1500);
    assert!(
        runs[0] == runs[1],
        "a time scale changed the simulated numbers"
    );
}

#[test]
fn the_loop_stops_on_request_and_on_drop() {
    let mut h = spawn(cfg()).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    assert!(h.is_running());
    h.shutdown();
    assert!(!h.is_running());
    let h2 = spawn(cfg()).unwrap();
    drop(h2); // joins
}
