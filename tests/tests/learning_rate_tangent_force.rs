//! Thesis, Section 3.3.3, Figure 3.8: "The measured tangent forces decrease and get closer to
//! zero as the K_theta value is increased to 0.01 from 0.005" (v_c 5 mm/s, g_DOB 150).

use contourlab_tests::run_preset;

#[test]
fn larger_learning_rate_gives_smaller_tangent_force() {
    let k005 = run_preset("3.3.3-ktheta-0.005", 1, 150.0).outcome.metrics;
    let k01 = run_preset("3.3.3-ktheta-0.01", 1, 150.0).outcome.metrics;
    assert!(
        k01.mean_abs_tangent_force_n < k005.mean_abs_tangent_force_n,
        "mean |t·F_m|: {} at 0.01 vs {} at 0.005",
        k01.mean_abs_tangent_force_n,
        k005.mean_abs_tangent_force_n
    );
}
