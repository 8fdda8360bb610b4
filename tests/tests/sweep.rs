//! Sweeps: the same sweep twice gives the same reports, a run inside a sweep is the same run
//! made alone, and shards joined give the report of the whole sweep.

use contourlab_tests::setup;
use sim::sweep::{
    Axis, Engine, RigAxis, RigDraw, RigSampling, Shard, Sweep, SweepHeader, SweepReport, SweepSpec,
    merge,
};

/// K_v over three values times two seeds, 40 s runs (tracking included), on the P+DOB preset.
fn sweep() -> Sweep {
    let spec = SweepSpec {
        axes: vec![Axis::parse("velocity.k_v=5:20:3").expect("axis")],
        rig_axes: Vec::new(),
        rig_sampling: None,
        seeds: vec![1, 2],
        duration_s: 40.0,
    };
    Sweep::new(spec, setup("table-3.2-p-dob", 1)).expect("sweep")
}

fn report(s: &Sweep, shard: Option<Shard>) -> SweepReport {
    let jobs = s.jobs(shard);
    SweepReport {
        sweep: SweepHeader::new(s, "P+DOB", shard),
        engine: Engine::default(),
        wall_s: 0.0,
        shards: Vec::new(),
        runs: s.run(&jobs, &|| false, &|| {}),
    }
}

#[test]
fn a_sweep_is_deterministic_and_its_runs_are_plain_runs() {
    let s = sweep();
    let a = report(&s, None);
    let b = report(&s, None);
    assert_eq!(a.runs.len(), 6);
    assert_eq!(a, b, "the same sweep gave different numbers");
    // Different values give different numbers (the parameter reaches the run).
    assert_ne!(a.runs[0].metrics, a.runs[2].metrics);
    // Order: point-major, seeds inside.
    let order: Vec<(f64, u64)> = a
        .runs
        .iter()
        .map(|r| (r.params["velocity.k_v"], r.seed))
        .collect();
    assert_eq!(
        order,
        [
            (5.0, 1),
            (5.0, 2),
            (12.5, 1),
            (12.5, 2),
            (20.0, 1),
            (20.0, 2)
        ]
    );
    // Each run is the run made alone with that K_v and seed.
    for r in &a.runs {
        let mut alone = setup("table-3.2-p-dob", r.seed);
        alone.params.velocity.k_v = r.params["velocity.k_v"];
        let m = alone.run(40.0, || false, |_, _| {}).metrics;
        assert!(m.tracking_start_s.is_some(), "the run never tracked");
        assert_eq!(m, r.metrics, "run {} differs from the run alone", r.index);
    }
}

#[test]
fn shards_merged_are_the_whole_sweep() {
    let s = sweep();
    let whole = report(&s, None);
    let shards: Vec<(String, SweepReport)> = (1..=4)
        .map(|k| {
            let shard = Shard { k, n: 4 };
            (format!("shard {shard}"), report(&s, Some(shard)))
        })
        .collect();
    let sizes: Vec<usize> = shards.iter().map(|(_, r)| r.runs.len()).collect();
    assert_eq!(sizes, [2, 2, 1, 1]);
    let merged = merge(&shards, Engine::default()).expect("merge");
    assert_eq!(merged.sweep, whole.sweep);
    assert_eq!(merged.runs, whole.runs);
    // Each shard is kept with where it ran and how many runs it held.
    let held: Vec<(Option<Shard>, usize)> =
        merged.shards.iter().map(|s| (s.shard, s.runs)).collect();
    assert_eq!(
        held,
        (1..=4)
            .map(|k| Some(Shard { k, n: 4 }))
            .zip([2, 2, 1, 1])
            .collect::<Vec<_>>()
    );
    // A missing shard and a shard given twice are refused with what is wrong.
    let e = merge(&shards[..3], Engine::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 of 6 runs missing (numbers 3)"), "{e}");
    let twice = [shards[0].clone(), shards[0].clone()];
    let e = merge(&twice, Engine::default()).unwrap_err().to_string();
    assert!(e.contains("run 0 is also in another file"), "{e}");
    // A shard of another sweep (other seeds) is refused, named.
    let other = Sweep::new(
        SweepSpec {
            seeds: vec![3],
            ..s.spec.clone()
        },
        s.base.clone(),
    )
    .expect("sweep");
    let mut mixed = shards.clone();
    mixed.push((
        "other.json".into(),
        report(&other, Some(Shard { k: 1, n: 4 })),
    ));
    let e = merge(&mixed, Engine::default()).unwrap_err().to_string();
    assert!(
        e.contains("other.json: not a shard of the same sweep"),
        "{e}"
    );
}

#[test]
fn a_point_with_a_refused_set_is_named_before_anything_runs() {
    // contact_lost_n must not exceed contact_threshold_n (2 N by default): a sweep to 20 N is
    // refused, naming the point.
    let spec = SweepSpec {
        axes: vec![Axis::parse("force.contact_lost_n=0:20:3").expect("axis")],
        rig_axes: Vec::new(),
        rig_sampling: None,
        seeds: vec![1],
        duration_s: 1.0,
    };
    let e = Sweep::new(spec, setup("table-3.2-p-dob", 1)).unwrap_err();
    let text = sim::report(&e);
    assert!(
        text.contains("force.contact_lost_n=") && text.contains("must not exceed"),
        "{text}"
    );
}

#[test]
fn the_rig_is_an_axis_and_its_runs_are_plain_runs_on_that_rig() {
    // The contact's stiffness on a grid and the Coulomb friction of joint 2 drawn twice, no
    // controller axis: 2 x 2 rigs x 1 seed.
    let spec = SweepSpec {
        axes: Vec::new(),
        rig_axes: vec![RigAxis::parse("contact.stiffness_n_m=1e5:4e5:2").expect("rig axis")],
        rig_sampling: Some(RigSampling {
            draws: vec![RigDraw::parse("friction.coulomb_nm.1=uniform:1.0:1.3").expect("draw")],
            count: 2,
            seed: 7,
        }),
        seeds: vec![1],
        duration_s: 30.0,
    };
    let s = Sweep::new(spec.clone(), setup("table-3.2-p-dob", 1)).expect("sweep");
    let a = report(&s, None);
    assert_eq!(a.runs.len(), 4);
    assert_eq!(
        a,
        report(&s, None),
        "the same rig sweep gave different numbers"
    );
    // Order: the rig grid outside, the draws inside; the same two draws at both stiffnesses.
    let k: Vec<f64> = a
        .runs
        .iter()
        .map(|r| r.rig["contact.stiffness_n_m"])
        .collect();
    assert_eq!(k, [1e5, 1e5, 4e5, 4e5]);
    let c: Vec<f64> = a
        .runs
        .iter()
        .map(|r| r.rig["friction.coulomb_nm.1"])
        .collect();
    assert_eq!((c[0], c[1]), (c[2], c[3]));
    assert_ne!(c[0], c[1]);
    assert!(c.iter().all(|v| (1.0..1.3).contains(v)), "{c:?}");
    assert_eq!(
        a.runs.iter().map(|r| r.rig_sample).collect::<Vec<_>>(),
        [Some(0), Some(1), Some(0), Some(1)]
    );
    // The draws come from their own seed: another seed, other values.
    let mut other = spec;
    if let Some(r) = other.rig_sampling.as_mut() {
        r.seed = 8;
    }
    let o = Sweep::new(other, setup("table-3.2-p-dob", 1)).expect("sweep");
    assert_ne!(o.rigs()[0].values, s.rigs()[0].values);
    // Each run is the run made alone on its rig; a stiffer contact changes the numbers.
    for r in &a.runs {
        let mut alone = setup("table-3.2-p-dob", r.seed);
        alone.rig.contact.stiffness_n_m = r.rig["contact.stiffness_n_m"];
        alone.rig.friction.coulomb_nm[1] = r.rig["friction.coulomb_nm.1"];
        let m = alone.run(30.0, || false, |_, _| {}).metrics;
        assert_eq!(m, r.metrics, "run {} differs from the run alone", r.index);
    }
    assert_ne!(a.runs[0].metrics, a.runs[2].metrics);
}

#[test]
fn rig_axes_and_draws_are_refused_naming_what_is_wrong() {
    let e = RigAxis::parse("contact.stifness=1:2:2")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("contact.stifness is not a number of the rig file"),
        "{e}"
    );
    let e = RigAxis::parse("substeps_per_tick=1:8:4")
        .unwrap_err()
        .to_string();
    assert!(e.contains("substeps_per_tick is not a number"), "{e}");
    let e = RigDraw::parse("contact.stiffness_n_m=normal:2e5:0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("SD must be > 0"), "{e}");
    let e = RigDraw::parse("contact.stiffness_n_m=gauss:1:2")
        .unwrap_err()
        .to_string();
    assert!(e.contains("uniform:LOW:HIGH or normal:MEAN:SD"), "{e}");
    // A value the rig file refuses is named with the rig it belongs to, before anything runs.
    let spec = SweepSpec {
        axes: Vec::new(),
        rig_axes: vec![RigAxis::parse("contact.stiffness_n_m=-1e5:1e5:2").expect("parses")],
        rig_sampling: None,
        seeds: vec![1],
        duration_s: 1.0,
    };
    let e = sim::report(&Sweep::new(spec, setup("table-3.2-p-dob", 1)).unwrap_err());
    assert!(
        e.contains("rig contact.stiffness_n_m=-100000") && e.contains("contact.stiffness_n_m"),
        "{e}"
    );
}
