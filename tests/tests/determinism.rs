//! Same parameters and seed, same numbers bit for bit: two runs write identical CSV bytes, and
//! another seed changes them (so the test could fail).

use contourlab::{RunConfig, csv, run};
use sim::{PlantParams, Workpiece};

fn csv_bytes(seed: u64) -> Vec<u8> {
    let wp = Workpiece::thesis();
    let params = RunConfig::preset("table-3.2-p-dob")
        .expect("shipped preset")
        .params_for(&wp);
    let mut out = Vec::new();
    out.extend_from_slice(csv::header().as_bytes());
    out.push(b'\n');
    run(
        &params,
        PlantParams::default(),
        &wp,
        30.0,
        seed,
        |t, truth| csv::write_row(&mut out, t, truth).expect("write to memory"),
    );
    out
}

#[test]
fn one_seed_gives_identical_csv_bytes() {
    let a = csv_bytes(7);
    let b = csv_bytes(7);
    assert!(a.len() > 1_000_000);
    assert!(a == b, "two runs with seed 7 differ");
    assert!(csv_bytes(8) != a, "seed does not reach the noise");
}
