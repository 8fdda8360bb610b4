//! Thesis, Section 3.3.4 and Table 3.2: with P+DOB (f_c 10 N, v_c 3 mm/s, K_f 0.9, K_v 10,
//! g_DOB 200, K_theta 0.005) the rig tracks the contour at a mean velocity of 2.966 mm/s with a
//! mean normal force of 9.788 N and "the tooltip never stalls"; it does not stop itself.

use contourlab_tests::run_preset;

#[test]
fn p_dob_tracks_3_mm_s_and_10_n_without_a_safety_stop() {
    let o = run_preset("table-3.2-p-dob", 1, 150.0);
    let m = &o.outcome.metrics;
    assert!(
        (m.mean_tangent_velocity_mm_s - 3.0).abs() <= 0.05 * 3.0,
        "mean velocity {}",
        m.mean_tangent_velocity_mm_s
    );
    assert!(
        (m.mean_normal_force_n - 10.0).abs() <= 0.05 * 10.0,
        "mean force {}",
        m.mean_normal_force_n
    );
    assert_eq!(m.safety_stop, None);
    assert!(
        m.end_reached,
        "the contour's end was not reached in 150 s: {m:?}"
    );
}
