//! The tuning's unit tests: the files' checks, the score's arithmetic, a small search.

use super::*;
use crate::PlantParams;
use crate::sweep::rig::rig_cells;

#[test]
fn the_shipped_files_load_and_hold_the_thesis_gains() {
    let s = TuneSpace::shipped().unwrap();
    let paths: Vec<&str> = s.dims.iter().map(|d| d.spec.path).collect();
    assert_eq!(
        paths,
        [
            "velocity.k_v",
            "velocity.g_dob_rad_s",
            "estimation.k_theta",
            "estimation.f_bias_n",
            "force.k_f",
            "estimation.g_q_hz"
        ]
    );
    // Table 3.2's values sit inside the shipped bounds.
    let p = ControllerParams::default();
    for (d, u) in s.dims.iter().zip(s.coordinates(&p)) {
        assert!(u > 0.0 && u < 1.0, "{} at {u}", d.spec.path);
    }
    Objective::shipped().unwrap();
    let draws = shipped_rig_uncertainty().unwrap();
    // Every shipped draw's rig is a valid rig (both ends of each range).
    let rig = PlantParams::shipped().unwrap();
    rig_cells(
        &rig,
        &[],
        Some(&crate::sweep::RigSampling {
            draws,
            count: 32,
            seed: 1,
        }),
    )
    .unwrap();
}

#[test]
fn bad_files_name_the_entry_and_why() {
    let space = |t: &str| crate::report(&TuneSpace::from_toml("s.toml", t).unwrap_err());
    let e = space("[[vary]]\npath = \"velocity.kv\"\nmin = 1.0\nmax = 2.0\n");
    assert!(
        e.contains("s.toml") && e.contains("vary 1 (velocity.kv).path"),
        "{e}"
    );
    let e = space("[[vary]]\npath = \"velocity.k_v\"\nmin = -1.0\nmax = 2.0\n");
    assert!(
        e.contains("vary 1 (velocity.k_v).min") && e.contains("must be in"),
        "{e}"
    );
    let e = space("[[vary]]\npath = \"estimation.f_bias_n\"\nmin = -1.0\nmax = 1.0\nlog = true\n");
    assert!(e.contains("log scale needs min > 0"), "{e}");
    let obj = |t: &str| crate::report(&Objective::from_toml("o.toml", t).unwrap_err());
    let tail = "[constraints]\nviolation_penalty = 1.0\n";
    let e = obj(&format!(
        "[[term]]\nmetric = \"rms_force\"\nweight = 1.0\nscale = 1.0\n{tail}"
    ));
    assert!(
        e.contains("term 1 (rms_force).metric") && e.contains("not a metric"),
        "{e}"
    );
    let e = obj(&format!(
        "[[term]]\nmetric = \"last_junction_min_tangent_force_n\"\nweight = 1.0\nscale = 1.0\n{tail}"
    ));
    assert!(e.contains("optional or text metric"), "{e}");
    let e = obj(&format!(
        "[[term]]\nmetric = \"rms_force_error_n\"\nweight = 1.0\nscale = 0.0\n{tail}"
    ));
    assert!(e.contains("term 1 (rms_force_error_n).scale"), "{e}");
    let e = crate::report(
        &rig_uncertainty("r.toml", "[[draw]]\npath = \"contact.stiffness_n_m\"\n").unwrap_err(),
    );
    assert!(
        e.contains("draw 1 (contact.stiffness_n_m)") && e.contains("uniform"),
        "{e}"
    );
}

#[test]
fn the_score_is_the_mean_of_the_terms_plus_the_penalty_share() {
    let o = Objective::from_toml(
        "o.toml",
        "[[term]]\nmetric = \"rms_force_error_n\"\nweight = 2.0\nscale = 0.5\n\
         [constraints]\nviolation_penalty = 10.0\n",
    )
    .unwrap();
    let a = Metrics {
        rms_force_error_n: 1.0,
        end_reached: true,
        ..Default::default()
    };
    let b = Metrics {
        rms_force_error_n: 2.0,
        end_reached: false,
        ..Default::default()
    };
    let s = o.score(&[a.clone(), b]);
    // 2 x mean(1, 2) / 0.5 = 6, plus 10 x 1/2 for the run that did not end.
    assert_eq!(s.score, 6.0 + 5.0);
    assert_eq!((s.not_ended, s.stops, s.runs, s.feasible), (1, 0, 2, false));
    let s = o.score(&[a]);
    assert_eq!(s.score, 4.0);
    assert!(s.feasible);
}

#[test]
fn a_small_tuning_is_deterministic_and_never_worse_than_its_start() {
    let space = TuneSpace::from_toml(
        "s.toml",
        "[[vary]]\npath = \"velocity.k_v\"\nmin = 2.0\nmax = 40.0\nlog = true\n",
    )
    .unwrap();
    // Short runs do not reach the end: no end constraint here.
    let objective = Objective::from_toml(
        "o.toml",
        "[[term]]\nmetric = \"rms_tangent_velocity_error_mm_s\"\nweight = 1.0\nscale = 1.0\n\
         [constraints]\nend_reached = false\nviolation_penalty = 100.0\n",
    )
    .unwrap();
    let rig = PlantParams::shipped().unwrap();
    let wp = Arc::new(crate::Workpiece::thesis().unwrap().clone());
    let rigs = rig_cells(&rig, &[], None).unwrap();
    let problem = TuneProblem {
        base: ControllerParams::default(),
        space: &space,
        objective: &objective,
        workpieces: &[wp],
        rigs: &rigs,
        seeds: &[1],
        duration_s: 25.0,
        budget: 5,
    };
    let a = tune(&problem, &|| false, &|_| {}).unwrap();
    let b = tune(&problem, &|| false, &|_| {}).unwrap();
    assert_eq!(a.evaluations, 5);
    assert_eq!(a.best.score, b.best.score);
    assert_eq!(a.best.values, b.best.values);
    assert_eq!(a.baseline.values["velocity.k_v"], 10.0);
    assert!(a.best.score.score <= a.baseline.score.score);
    // The baseline is the base set's own run.
    let alone = crate::RunSetup::new(
        ControllerParams::default(),
        rig,
        problem.workpieces[0].clone(),
        1,
    )
    .run(25.0, || false, |_, _| {})
    .metrics;
    assert_eq!(
        a.baseline.score.means["rms_tangent_velocity_error_mm_s"],
        alone.rms_tangent_velocity_error_mm_s
    );
    // Cancelled before anything: nothing to report.
    assert!(tune(&problem, &|| true, &|_| {}).is_none());
}
