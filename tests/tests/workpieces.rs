//! Every shipped workpiece (`assets/workpieces/`, `contourlab workpieces`) is tracked to its end
//! by the default Table 3.2 P+DOB preset with the shipped rig, on every seed: no safety stop,
//! the tool in contact, near the commanded force and speed.

use sim::{DEFAULT_PRESET, PlantParams, RunConfig, RunSetup, WORKPIECES, Workpiece};
use std::sync::Arc;

/// Long enough for the longest shipped piece (350 mm at 3 mm/s plus the start sequence).
const DURATION_S: f64 = 200.0;

#[test]
fn every_shipped_workpiece_is_tracked_to_its_end() {
    let rig = PlantParams::shipped().expect("shipped rig");
    let params = RunConfig::preset(DEFAULT_PRESET).expect("preset").params;
    let (max, min) = (
        rig.arm.reach_max() - rig.contact.tool_radius_m,
        rig.arm.reach_min() + rig.contact.tool_radius_m,
    );
    assert!(
        WORKPIECES.len() >= 6,
        "the thesis piece and at least five more"
    );
    let mut failures = Vec::new();
    for (name, _) in WORKPIECES {
        let wp = Workpiece::shipped(name, max, min)
            .expect("listed")
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            Workpiece::library_summary(name).is_some_and(|s| s.len() > 20),
            "{name} says what it exercises"
        );
        for seed in contourlab_tests::SEEDS {
            let setup = RunSetup::new(params, rig, Arc::new(wp.clone()), seed);
            let m = setup.run(DURATION_S, || false, |_| {}).metrics;
            let ok = m.end_reached
                && m.safety_stop.is_none()
                && (m.mean_normal_force_n - 10.0).abs() < 1.0
                && (m.mean_tangent_velocity_mm_s - 3.0).abs() < 0.3;
            if !ok {
                failures.push(format!(
                    "{name} seed {seed}: end {} stop {:?} force {:.2} N velocity {:.2} mm/s",
                    m.end_reached, m.stop, m.mean_normal_force_n, m.mean_tangent_velocity_mm_s
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
