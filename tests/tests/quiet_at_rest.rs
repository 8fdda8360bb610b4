//! After a stop the arm holds still as real drives do: braked while it moves, then drives quiet
//! once at rest (`control::HOLD_SPEED_M_S`, `control::HOLD_TICKS`), so that the joint
//! torques are not a brake humming on the velocity estimate's noise. Measured over the held
//! time of `run --after-stop`: after a safety stop (the workpiece gone while tracking) and after
//! the end of the contour.

use control::Phase;
use sim::{Fault, FaultPlan, Sample};

/// Standard deviation of a series.
fn sd(xs: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// The samples of the last `held_s` seconds of a run that goes on `after_s` after its stop.
fn held(setup: &sim::RunSetup, after_s: f64, held_s: f64) -> Vec<Sample> {
    let mut ticks = Vec::new();
    let out = setup.run_with_bookmarks(200.0, Some(after_s), || false, &[], |s, _| ticks.push(*s));
    let stop = out.stop_time_s.expect("the run stops");
    let last = ticks.last().expect("ticks").tel.time_s;
    assert!(
        (last - stop - after_s).abs() < 2e-3,
        "ran {} s after the stop",
        last - stop
    );
    let n = (held_s * 1e3) as usize;
    ticks.split_off(ticks.len() - n)
}

fn check_quiet(what: &str, samples: &[Sample]) {
    assert!(
        samples.iter().all(|s| s.tel.phase == Phase::Stopped),
        "{what}"
    );
    let tau1: Vec<f64> = samples.iter().map(|s| s.tel.tau1_nm).collect();
    let tau2: Vec<f64> = samples.iter().map(|s| s.tel.tau2_nm).collect();
    let (sd1, sd2) = (sd(&tau1), sd(&tau2));
    assert!(
        sd1 <= 0.02 && sd2 <= 0.02,
        "{what}: torque sd {sd1} / {sd2} N m"
    );
    // The drives quiet, not a brake on the estimate's noise: without the hold the brake's
    // torque here has an sd of about 0.007 N m (20 N m s/rad times the estimate's 0.00037 rad/s).
    assert!(
        tau1.iter().chain(&tau2).all(|&t| t == 0.0),
        "{what}: the drives are not quiet while held"
    );
    let speed = samples
        .iter()
        .map(|s| s.truth.tip_vel_m_s.norm())
        .fold(0.0, f64::max);
    assert!(
        speed < 1e-4,
        "{what}: the tool moves at {} mm/s while held",
        speed * 1e3
    );
}

#[test]
fn the_arm_holds_still_and_quiet_after_a_safety_stop() {
    for seed in [1, 2] {
        let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, seed).with_faults(
            FaultPlan::of(&["workpiece-gone@30".parse::<Fault>().expect("fault")]).expect("plan"),
        );
        check_quiet(
            &format!("workpiece gone, seed {seed}"),
            &held(&setup, 4.0, 2.0),
        );
    }
}

#[test]
fn the_arm_holds_still_and_quiet_after_the_end_of_the_contour() {
    let setup = contourlab_tests::setup(sim::DEFAULT_PRESET, 1);
    check_quiet("end of contour", &held(&setup, 4.0, 2.0));
}
