//! Thesis, Section 3.3.4: "The RMS of velocity error with dynamics based PI is 2.081 mm/s while
//! it is 1.211 mm/s with P+DOB" (1.72 times). The issue asks for at least 1.3 times.

use contourlab_tests::run_preset;

#[test]
fn dynamics_pi_velocity_error_is_at_least_1_3_times_p_dob() {
    let pdob = run_preset("table-3.2-p-dob", 1, 150.0).outcome.metrics;
    let pi = run_preset("table-3.2-dynamics-pi", 1, 150.0)
        .outcome
        .metrics;
    let ratio = pi.rms_velocity_error_mm_s / pdob.rms_velocity_error_mm_s;
    assert!(
        ratio >= 1.3,
        "RMS e_v: dynamics PI {} vs P+DOB {} (ratio {ratio})",
        pi.rms_velocity_error_mm_s,
        pdob.rms_velocity_error_mm_s
    );
    assert_eq!(pi.safety_stop, None);
}
