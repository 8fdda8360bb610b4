//! Thesis, Section 3.3.1, Figure 3.3: "the increased chattering of the control torques when the
//! cut-off frequency is increased to 6 Hz from 3 Hz" (g_DOB 150, v_c 5 mm/s).

use contourlab_tests::run_preset;

#[test]
fn six_hz_cutoff_chatters_more_than_three_hz() {
    let slow = run_preset("3.3.1-cutoff-3hz", 1, 150.0).outcome.metrics;
    let fast = run_preset("3.3.1-cutoff-6hz", 1, 150.0).outcome.metrics;
    assert!(
        fast.torque_chatter_nm > slow.torque_chatter_nm,
        "chatter 6 Hz {} vs 3 Hz {}",
        fast.torque_chatter_nm,
        slow.torque_chatter_nm
    );
}
