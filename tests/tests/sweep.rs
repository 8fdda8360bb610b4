//! Sweeps: the same sweep twice gives the same reports, a run inside a sweep is the same run
//! made alone, and shards joined give the report of the whole sweep.

use contourlab_tests::setup;
use sim::sweep::{Axis, Shard, Sweep, SweepHeader, SweepReport, SweepSpec, merge};

/// K_v over three values times two seeds, 40 s runs (tracking included), on the P+DOB preset.
fn sweep() -> Sweep {
    let spec = SweepSpec {
        axes: vec![Axis::parse("velocity.k_v=5:20:3").expect("axis")],
        seeds: vec![1, 2],
        duration_s: 40.0,
    };
    Sweep::new(spec, setup("table-3.2-p-dob", 1)).expect("sweep")
}

fn report(s: &Sweep, shard: Option<Shard>) -> SweepReport {
    let jobs = s.jobs(shard);
    SweepReport {
        sweep: SweepHeader::new(s, "P+DOB", shard),
        wall_s: 0.0,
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
    let merged = merge(&shards).expect("merge");
    assert_eq!(merged, whole);
    // A missing shard and a shard given twice are refused with what is wrong.
    let e = merge(&shards[..3]).unwrap_err().to_string();
    assert!(e.contains("1 of 6 runs missing (numbers 3)"), "{e}");
    let twice = [shards[0].clone(), shards[0].clone()];
    let e = merge(&twice).unwrap_err().to_string();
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
    let e = merge(&mixed).unwrap_err().to_string();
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
