//! The thesis's future work built (issue 28's goal for the adaptive options): all three on
//! (adaptive K_θ and f_bias, the chatter-adaptive observer) against the thesis's fixed gains at
//! 10 N / 3 mm/s on every shipped piece, seeds 1-4: no new safety stop, RMS tangent velocity
//! error at most 5% worse, and contact loss, RMS velocity error or torque chatter at least 15%
//! better. The whole comparison is `contourlab experiment beyond` (docs/beyond.md).

use sim::beyond::{self, BeyondVariant};
use sim::{PlantParams, WORKPIECES, Workpiece};
use std::sync::Arc;

#[test]
fn all_adaptive_options_beat_the_fixed_gains_at_10_n_and_3_mm_s() {
    let rig = PlantParams::shipped().expect("rig");
    let (max, min) = rig.workpiece_reach_m();
    let pieces: Vec<Arc<Workpiece>> = WORKPIECES
        .iter()
        .map(|(n, _)| Arc::new(Workpiece::shipped(n, max, min).unwrap().unwrap()))
        .collect();
    let all = beyond::variants().expect("variants");
    let pick = |label: &str| -> BeyondVariant {
        all.iter().find(|v| v.label == label).expect(label).clone()
    };
    let variants = [pick("thesis (fixed)"), pick("all adaptive")];
    let runs = beyond::run_grid(
        &variants,
        &[(10.0, 3.0)],
        rig,
        &pieces,
        &contourlab_tests::SEEDS,
        220.0,
        &|| false,
        &|| {},
    )
    .expect("not cancelled");
    let cells = beyond::summarise(&variants, &runs, &[(10.0, 3.0)]);
    let (fixed, adaptive) = (&cells[0], &cells[1]);
    eprintln!("{fixed:?}\n{adaptive:?}");
    assert!(adaptive.safety_stops <= fixed.safety_stops, "new stops");
    // COMPARED: velocity, force, loss, chatter, shape.
    let change = &adaptive.change_pct;
    assert!(change[0] <= 5.0, "velocity error {:+.1}%", change[0]);
    let best = [change[0], change[2], change[3]]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(best <= -15.0, "no 15% gain: {change:?}");
}
