//! Thesis, Section 3.3.4: "The RMS of velocity error with dynamics based PI is 2.081 mm/s while
//! it is 1.211 mm/s with P+DOB" (1.72 times). Checked over seeds 1-4: the mean ratio must be at
//! least 1.3, so that one seed near the bound cannot flip the test on rounding.
//!
//! The thesis's dynamics-PI run completes. Here it does with seed 1 only: with seeds 2-4 a
//! stick-slip release trips the 45 mm/s velocity limit before the end (README, "What the
//! simulation does not show"); their ratios are over the shortened runs.

use contourlab_tests::{SEEDS, run_preset};

#[test]
fn dynamics_pi_velocity_error_is_at_least_1_3_times_p_dob() {
    let mut ratios = Vec::new();
    for seed in SEEDS {
        let pdob = run_preset("table-3.2-p-dob", seed, 150.0).outcome.metrics;
        let pi = run_preset("table-3.2-dynamics-pi", seed, 150.0)
            .outcome
            .metrics;
        assert_eq!(pdob.safety_stop, None, "P+DOB, seed {seed}");
        if seed == 1 {
            assert_eq!(pi.safety_stop, None, "dynamics PI, seed 1");
        }
        ratios.push(pi.rms_velocity_error_mm_s / pdob.rms_velocity_error_mm_s);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!(
        mean >= 1.3,
        "RMS e_v dynamics PI / P+DOB over seeds {SEEDS:?}: {ratios:?}, mean {mean}"
    );
}
