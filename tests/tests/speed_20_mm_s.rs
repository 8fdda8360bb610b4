//! Thesis, Section 3.3.5, Figures 3.22-3.24: with f_c 20 N, v_c 20 mm/s and g_DOB 100,
//! "substantial error in normal force is recorded ... due to integral force control not being
//! fast enough", yet "the contour is tracked without loss of contact". Checked on seeds 1-4:
//! a larger RMS force error than at 3 mm/s (also 20 N), no safety stop, the end reached, and
//! the measured force never under the contact-lost level for as long as the controller's
//! contact-loss delay (30 ms): what the controller, and the thesis's plots, would call a loss.
//! It does dip under it for a sample or two (2 ms on one seed of four), while the plant's truth
//! shows bounces of up to 21 ms in all apart (docs/fidelity.md).

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn force_error_at_20_mm_s_is_larger_than_at_3_mm_s() {
    let slow = metrics_on_seeds("3.3.5-20n", 150.0);
    let fast = metrics_on_seeds("3.3.5-20n-20mm-s", 150.0);
    for (s, f) in slow.iter().zip(&fast) {
        assert!(
            f.rms_force_error_n > s.rms_force_error_n,
            "RMS force error 20 mm/s {} vs 3 mm/s {}",
            per_seed(&fast, |m| m.rms_force_error_n),
            per_seed(&slow, |m| m.rms_force_error_n)
        );
        assert_eq!(f.safety_stop, None);
        assert!(f.end_reached);
    }
}

#[test]
fn no_loss_of_contact_at_20_mm_s() {
    let fast = metrics_on_seeds("3.3.5-20n-20mm-s", 150.0);
    let delay_s = control::ControllerParams::default().recovery.delay_ms * 1e-3;
    for f in &fast {
        assert!(
            f.contact_loss_time_s < delay_s,
            "measured under 1 N: {}; truly apart: {}",
            per_seed(&fast, |m| m.contact_loss_time_s),
            per_seed(&fast, |m| m.separation_time_s)
        );
    }
}
