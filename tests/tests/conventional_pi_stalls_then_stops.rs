//! Thesis, Section 3.3.4, Figures 3.12-3.13: with conventional PI "significant time passes
//! until enough control effort is accumulated by the integral term to overcome static friction
//! and start motion, then the velocity overshoots substantially ... exceeds the set maximum
//! velocity limit and the robot stops itself for security." Checked on seeds 1-4: on every
//! seed the tool needs more than 5 s and more than 3 times P+DOB's time to reach half of v_c
//! and never reaches the end; on at least three of the four the run ends in a velocity-limit
//! stop. Not on all: the first overshoot peaks near 50 mm/s on most seeds but near 35 mm/s on
//! some, where the tool sticks again and crawls on; a 32-substep reference plant stops on 20
//! of seeds 1-24, the shipped plant on 22 (docs/fidelity.md).

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn conventional_pi_stalls_then_overshoots_into_the_velocity_limit() {
    let pdob = metrics_on_seeds("table-3.2-p-dob", 150.0);
    let pi = metrics_on_seeds("table-3.2-conventional-pi", 150.0);
    let mut stops = 0;
    for (p, c) in pdob.iter().zip(&pi) {
        let stall = c.motion_start_s.expect("conventional PI never moved");
        let quick = p.motion_start_s.expect("P+DOB never moved");
        assert!(
            stall > 5.0 && stall > 3.0 * quick,
            "conventional PI {}, P+DOB {}",
            per_seed(&pi, |m| m.motion_start_s),
            per_seed(&pdob, |m| m.motion_start_s)
        );
        if c.stop_kind == Some(control::StopKind::VelocityLimit) {
            stops += 1;
        }
        assert!(!c.end_reached);
    }
    assert!(
        stops >= 3,
        "velocity-limit stops on {stops} of 4 seeds: {}",
        per_seed(&pi, |m| m.safety_stop.clone())
    );
}
