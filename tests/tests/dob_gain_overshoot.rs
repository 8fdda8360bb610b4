//! Thesis, Section 3.3.2, Figure 3.6: "Increase in disturbance observer gain improves the
//! velocity tracking performance ... the overshoot of the tooltip velocity is lessened with the
//! increase of disturbance observer gain" (g_DOB 150, 200, 225; f_c 10 N, v_c 3 mm/s). Checked
//! on seeds 1-4 with the 99th-percentile overshoot (docs/metrics.md).

use contourlab_tests::{metrics_on_seeds, per_seed};

#[test]
fn velocity_overshoot_falls_as_the_observer_gain_rises() {
    let runs: Vec<_> = ["3.3.2-dob-150", "3.3.2-dob-200", "3.3.2-dob-225"]
        .iter()
        .map(|p| metrics_on_seeds(p, 150.0))
        .collect();
    for i in 0..runs[0].len() {
        let o: Vec<f64> = runs.iter().map(|r| r[i].velocity_overshoot_mm_s).collect();
        assert!(
            o[0] > o[1] && o[1] > o[2],
            "overshoot at g 150/200/225: {} / {} / {}",
            per_seed(&runs[0], |m| m.velocity_overshoot_mm_s),
            per_seed(&runs[1], |m| m.velocity_overshoot_mm_s),
            per_seed(&runs[2], |m| m.velocity_overshoot_mm_s)
        );
    }
}
