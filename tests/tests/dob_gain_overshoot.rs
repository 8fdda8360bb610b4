//! Thesis, Section 3.3.2, Figure 3.6: "Increase in disturbance observer gain improves the
//! velocity tracking performance ... the overshoot of the tooltip velocity is lessened with the
//! increase of disturbance observer gain" (g_DOB 150, 200, 225; f_c 10 N, v_c 3 mm/s).

use contourlab_tests::run_preset;

#[test]
fn velocity_overshoot_falls_as_the_observer_gain_rises() {
    let o: Vec<f64> = ["3.3.2-dob-150", "3.3.2-dob-200", "3.3.2-dob-225"]
        .iter()
        .map(|p| {
            run_preset(p, 1, 150.0)
                .outcome
                .metrics
                .velocity_overshoot_mm_s
        })
        .collect();
    assert!(
        o[0] > o[1] && o[1] > o[2],
        "overshoot at g 150/200/225: {o:?} mm/s"
    );
}
