//! Thesis, Section 3.3.1, Figure 3.3: "the increased chattering of the control torques when the
//! cut-off frequency is increased to 6 Hz from 3 Hz" (g_DOB 150, v_c 5 mm/s). Checked on seeds
//! 1-4.

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn six_hz_cutoff_chatters_more_than_three_hz() {
    let slow = metrics_on_seeds("3.3.1-cutoff-3hz", 150.0);
    let fast = metrics_on_seeds("3.3.1-cutoff-6hz", 150.0);
    for (s, f) in slow.iter().zip(&fast) {
        assert!(
            f.torque_chatter_nm > s.torque_chatter_nm,
            "chatter 6 Hz {} vs 3 Hz {}",
            per_seed(&fast, |m| m.torque_chatter_nm),
            per_seed(&slow, |m| m.torque_chatter_nm)
        );
    }
}
