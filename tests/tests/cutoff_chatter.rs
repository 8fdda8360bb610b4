//! Thesis, Section 3.3.1, Figures 3.3 and 3.4: "the increased chattering of the control torques
//! when the cut-off frequency is increased to 6 Hz from 3 Hz. This results in higher frequency
//! oscillations of the tooltip velocity" (g_DOB 150, v_c 5 mm/s). Checked on seeds 1-4.

use contourlab_tests::{metrics_on_seeds, per_seed};

/// Both on the same runs: the joint torques' content above 50 Hz (`torque_chatter_nm`) and the
/// measured tangent velocity's (`velocity_chatter_mm_s`) are larger with the 6 Hz filter. (The
/// velocity's content below 10 Hz is smaller: the 3 Hz run stick-slips more, so its RMS velocity
/// error is the larger one; see docs/fidelity.md.)
#[test]
fn six_hz_cutoff_chatters_more_than_three_hz() {
    let slow = metrics_on_seeds("3.3.1-cutoff-3hz", 150.0);
    let fast = metrics_on_seeds("3.3.1-cutoff-6hz", 150.0);
    for (s, f) in slow.iter().zip(&fast) {
        assert!(
            f.torque_chatter_nm > s.torque_chatter_nm,
            "torque chatter 6 Hz {} vs 3 Hz {}",
            per_seed(&fast, |m| m.torque_chatter_nm),
            per_seed(&slow, |m| m.torque_chatter_nm)
        );
        assert!(
            f.velocity_chatter_mm_s > s.velocity_chatter_mm_s,
            "velocity chatter 6 Hz {} vs 3 Hz {}",
            per_seed(&fast, |m| m.velocity_chatter_mm_s),
            per_seed(&slow, |m| m.velocity_chatter_mm_s)
        );
    }
}
