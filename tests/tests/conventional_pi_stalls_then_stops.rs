//! Thesis, Section 3.3.4, Figures 3.12-3.13: with conventional PI "significant time passes
//! until enough control effort is accumulated by the integral term to overcome static friction
//! and start motion, then the velocity overshoots substantially ... exceeds the set maximum
//! velocity limit and the robot stops itself for security."

use contourlab_tests::run_preset;

#[test]
fn conventional_pi_stalls_then_overshoots_into_the_velocity_limit() {
    let pdob = run_preset("table-3.2-p-dob", 1, 150.0);
    let pi = run_preset("table-3.2-conventional-pi", 1, 150.0);
    let stall = pi.moving_after_s.expect("conventional PI never moved");
    let pdob_start = pdob.moving_after_s.expect("P+DOB never moved");
    // The stall: the integral needs many times longer than P+DOB to get the tool moving.
    assert!(
        stall > 5.0 && stall > 3.0 * pdob_start,
        "conventional PI moved after {stall} s, P+DOB after {pdob_start} s"
    );
    let stop = pi
        .outcome
        .metrics
        .safety_stop
        .clone()
        .expect("no safety stop");
    assert!(stop.starts_with("velocity limit"), "stopped for: {stop}");
    assert!(!pi.outcome.metrics.end_reached);
}
