//! Thesis, Section 3.3.3, Figure 3.8: "The measured tangent forces decrease and get closer to
//! zero as the K_theta value is increased to 0.01 from 0.005", and "the negative spike in the
//! measured tangent force ... corresponds to the moment the tooltip reaches the corner of the
//! workpiece towards the end of the contour ... When K_theta is set to 0.01, such a spike does
//! not occur" (v_c 5 mm/s, g_DOB 150). Checked on seeds 1-4; the spike is the lowest measured
//! tangent force within 1 s of reaching the contour's last junction (metric
//! `last_junction_min_tangent_force_n`): below -1 N at 0.005, nothing below -0.5 N at 0.01.

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn larger_learning_rate_gives_smaller_tangent_force() {
    let k005 = metrics_on_seeds("3.3.3-ktheta-0.005", 150.0);
    let k01 = metrics_on_seeds("3.3.3-ktheta-0.01", 150.0);
    for (a, b) in k005.iter().zip(&k01) {
        assert!(
            b.mean_abs_tangent_force_n < a.mean_abs_tangent_force_n,
            "mean |t·F_m|: 0.01 {} vs 0.005 {}",
            per_seed(&k01, |m| m.mean_abs_tangent_force_n),
            per_seed(&k005, |m| m.mean_abs_tangent_force_n)
        );
    }
}

/// Not reproduced (docs/fidelity.md, "What the simulation does not show, and what was
/// tried"): at the end corner the measured tangent force of the simulated rig turns positive as
/// the tool meets the second wall, and its lowest value within 1 s of the corner stays near
/// -0.23 to -0.36 N with either K_theta. Kept,
/// ignored, so that a change that makes the spike shows up (`cargo test -- --ignored`).
#[test]
#[ignore = "not reproduced: no negative tangent-force spike at the end corner (docs/fidelity.md: what the simulation does not show)"]
fn a_negative_tangent_force_spike_at_the_end_corner_only_with_the_smaller_rate() {
    let k005 = metrics_on_seeds("3.3.3-ktheta-0.005", 150.0);
    let k01 = metrics_on_seeds("3.3.3-ktheta-0.01", 150.0);
    for (a, b) in k005.iter().zip(&k01) {
        let (a, b) = (
            a.last_junction_min_tangent_force_n.unwrap_or(0.0),
            b.last_junction_min_tangent_force_n
                .unwrap_or(-f64::INFINITY),
        );
        assert!(
            a <= -1.0 && b >= -0.5,
            "lowest t·F_m at the corner: 0.005 {}, 0.01 {}",
            per_seed(&k005, |m| m.last_junction_min_tangent_force_n),
            per_seed(&k01, |m| m.last_junction_min_tangent_force_n)
        );
    }
}
