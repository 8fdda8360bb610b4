//! Thesis, Section 3.3.5, Figures 3.22-3.24: with f_c 20 N, v_c 20 mm/s and g_DOB 100,
//! "substantial error in normal force is recorded ... due to integral force control not being
//! fast enough", yet "the contour is tracked without loss of contact".

use contourlab_tests::run_preset;

#[test]
fn force_error_at_20_mm_s_is_larger_than_at_3_mm_s() {
    let slow = run_preset("3.3.5-20n", 1, 150.0).outcome.metrics;
    let fast = run_preset("3.3.5-20n-20mm-s", 1, 150.0).outcome.metrics;
    assert!(
        fast.rms_force_error_n > slow.rms_force_error_n,
        "RMS force error {} at 20 mm/s vs {} at 3 mm/s",
        fast.rms_force_error_n,
        slow.rms_force_error_n
    );
    assert_eq!(fast.safety_stop, None);
    assert!(fast.end_reached);
}

/// Not reproduced: the measured force drops under the 1 N contact-lost level for 0.158 s in
/// all (seed 1), in short dips at stick-slip speed peaks after the tool leaves the first
/// concavity.
#[test]
#[ignore = "not reproduced: 0.16 s under the contact-lost level at 20 mm/s (README: what the simulation does not show)"]
fn no_loss_of_contact_at_20_mm_s() {
    let fast = run_preset("3.3.5-20n-20mm-s", 1, 150.0).outcome.metrics;
    assert_eq!(fast.contact_loss_time_s, 0.0);
}
