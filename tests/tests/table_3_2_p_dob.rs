//! Thesis, Section 3.3.4 and Table 3.2: with P+DOB (f_c 10 N, v_c 3 mm/s, K_f 0.9, K_v 10,
//! g_DOB 200, K_theta 0.005) the rig tracks the contour at a mean velocity of 2.966 mm/s with a
//! mean normal force of 9.788 N, an RMS velocity error of 1.211 mm/s, and "the tooltip never
//! stalls"; it does not stop itself. Checked on seeds 1-4: mean velocity and force within 5% of
//! the commands, RMS velocity error at most 1.6 mm/s, no safety stop, the contour's end reached.

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn p_dob_tracks_3_mm_s_and_10_n_without_a_safety_stop() {
    let m = metrics_on_seeds("table-3.2-p-dob", 150.0);
    for x in &m {
        assert!(
            (x.mean_tangent_velocity_mm_s - 3.0).abs() <= 0.05 * 3.0,
            "mean velocity: {}",
            per_seed(&m, |m| m.mean_tangent_velocity_mm_s)
        );
        assert!(
            (x.mean_normal_force_n - 10.0).abs() <= 0.05 * 10.0,
            "mean force: {}",
            per_seed(&m, |m| m.mean_normal_force_n)
        );
        assert_eq!(
            x.safety_stop,
            None,
            "{}",
            per_seed(&m, |m| m.safety_stop.clone())
        );
        assert!(x.end_reached, "{}", per_seed(&m, |m| m.end_reached));
    }
}

#[test]
fn p_dob_velocity_error_is_near_the_thesis() {
    let m = metrics_on_seeds("table-3.2-p-dob", 150.0);
    assert!(
        m.iter().all(|x| x.rms_velocity_error_mm_s <= 1.6),
        "RMS velocity error (thesis 1.211 mm/s): {}",
        per_seed(&m, |m| m.rms_velocity_error_mm_s)
    );
}
