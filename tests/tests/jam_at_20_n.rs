//! Thesis, Section 3.3.5, Figures 3.19-3.21: with f_c 20 N "the tooltip gets jammed at the
//! corner of the workpiece", "the estimated tangent disturbance rapidly increases while the
//! tooltip is jammed" up to "the 50 N" saturation, "however, the corner is passed given enough
//! time".

use contourlab_tests::{END_CORNER_S_M, run_preset};

/// Not reproduced by the simulation (see README, "What the simulation does not show"): at the
/// end corner the estimate (2.46) rotates to the second wall within tens of milliseconds at
/// K_theta 0.005, so the tool does not jam. Measured with seed 1: longest stretch under 10% of
/// v_c within 15 mm before the corner 0.001 s, largest |t·F̂_dis| 25.3 N. Kept, ignored, so
/// that a change that makes the rig jam shows up (`cargo test -- --ignored`).
#[test]
#[ignore = "not reproduced: no 1 s jam at the end corner at 20 N (README: what the simulation does not show)"]
fn tool_jams_at_the_corner_at_20_n_then_passes_it() {
    let o = run_preset("3.3.5-20n", 1, 200.0);
    let m = &o.outcome.metrics;
    assert!(
        o.corner_jam_s >= 1.0,
        "jam near the corner {} s",
        o.corner_jam_s
    );
    assert!(
        m.max_abs_tangent_disturbance_n >= 0.98 * 50.0,
        "max |t·F_dis| {}",
        m.max_abs_tangent_disturbance_n
    );
    assert!(
        o.outcome.max_arc_length_m > END_CORNER_S_M + 0.01,
        "corner not passed"
    );
}

/// The part of the claim that does hold: at 20 N the corner is passed and the run completes.
#[test]
fn the_corner_is_passed_at_20_n() {
    let o = run_preset("3.3.5-20n", 1, 200.0);
    assert!(
        o.outcome.max_arc_length_m > END_CORNER_S_M + 0.01,
        "reached {} m",
        o.outcome.max_arc_length_m
    );
    assert_eq!(o.outcome.metrics.safety_stop, None);
}
