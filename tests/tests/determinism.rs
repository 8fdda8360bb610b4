//! Same parameters and seed, same numbers bit for bit: two runs write identical CSV bytes, and
//! another seed changes them (so the test could fail).

use contourlab_tests::setup;
use sim::{CsvSink, TickSink};
use std::path::Path;

fn csv_bytes(seed: u64) -> Vec<u8> {
    let mut sink = CsvSink::new(Vec::new(), Path::new("memory.csv")).expect("header");
    setup("table-3.2-p-dob", seed).run(
        30.0,
        || false,
        |s| {
            sink.push(s).expect("write to memory");
        },
    );
    sink.into_inner()
}

#[test]
fn one_seed_gives_identical_csv_bytes() {
    let a = csv_bytes(7);
    let b = csv_bytes(7);
    assert!(a.len() > 1_000_000);
    assert!(a == b, "two runs with seed 7 differ");
    assert!(csv_bytes(8) != a, "seed does not reach the noise");
}
