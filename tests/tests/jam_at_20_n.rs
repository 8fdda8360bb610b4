//! Thesis, Section 3.3.5, Figures 3.19-3.21: with f_c 20 N "the tooltip gets jammed at the
//! corner of the workpiece", "the estimated tangent disturbance rapidly increases while the
//! tooltip is jammed" up to "the 50 N" saturation, "however, the corner is passed given enough
//! time". Checked on seeds 1-4 with `last_junction_stall_s` (the longest stall within 15 mm
//! before to 5 mm after the contour's last junction).

use contourlab_tests::{metrics_on_seeds, per_seed};

/// Not reproduced (docs/fidelity.md, "What the simulation does not show, and what was
/// tried"): at the end corner the estimate (2.46) rotates to the second wall within about 0.1 s at 20 N, so the tool rolls through; the
/// observer's estimate peaks near 20-26 N. Kept, ignored, so that a change that makes the rig
/// jam shows up (`cargo test -- --ignored`).
#[test]
#[ignore = "not reproduced: no 1 s jam at the end corner at 20 N (docs/fidelity.md: what the simulation does not show)"]
fn tool_jams_at_the_corner_at_20_n_then_passes_it() {
    let m = metrics_on_seeds("3.3.5-20n", 200.0);
    for x in &m {
        assert!(
            x.last_junction_stall_s >= 1.0,
            "stall at the corner: {}",
            per_seed(&m, |m| m.last_junction_stall_s)
        );
        assert!(
            x.max_abs_tangent_disturbance_n >= 0.98 * 50.0,
            "max |t·F_dis|: {}",
            per_seed(&m, |m| m.max_abs_tangent_disturbance_n)
        );
        assert!(x.end_reached, "corner not passed");
    }
}

/// The part of the claim that does hold: at 20 N the corner is passed and the run completes.
#[test]
fn the_corner_is_passed_at_20_n() {
    let m = metrics_on_seeds("3.3.5-20n", 200.0);
    for x in &m {
        assert!(x.end_reached, "{}", per_seed(&m, |m| m.stop.clone()));
        assert_eq!(x.safety_stop, None);
    }
}
