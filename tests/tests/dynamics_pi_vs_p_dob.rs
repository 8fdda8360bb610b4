//! Thesis, Section 3.3.4: "The RMS of velocity error with dynamics based PI is 2.081 mm/s while
//! it is 1.211 mm/s with P+DOB" (1.72 times), and the dynamics-PI run completes. Checked on
//! seeds 1-4.

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn dynamics_pi_completes_the_contour() {
    let pi = metrics_on_seeds("table-3.2-dynamics-pi", 150.0);
    for x in &pi {
        assert_eq!(
            x.safety_stop,
            None,
            "{}",
            per_seed(&pi, |m| m.safety_stop.clone())
        );
        assert!(x.end_reached);
    }
}

#[test]
fn dynamics_pi_velocity_error_is_at_least_1_5_times_p_dob() {
    let pdob = metrics_on_seeds("table-3.2-p-dob", 150.0);
    let pi = metrics_on_seeds("table-3.2-dynamics-pi", 150.0);
    let ratios: Vec<f64> = pi
        .iter()
        .zip(&pdob)
        .map(|(a, b)| a.rms_velocity_error_mm_s / b.rms_velocity_error_mm_s)
        .collect();
    assert!(
        ratios.iter().all(|r| *r >= 1.5),
        "RMS e_v dynamics PI / P+DOB on seeds 1-4: {ratios:?} (dynamics PI {}, P+DOB {})",
        per_seed(&pi, |m| m.rms_velocity_error_mm_s),
        per_seed(&pdob, |m| m.rms_velocity_error_mm_s)
    );
}
