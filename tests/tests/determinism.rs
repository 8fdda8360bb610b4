//! Same parameters and seed, same numbers bit for bit: two runs write identical CSV and events
//! bytes, and another seed changes them (so the test could fail).

use contourlab_tests::setup;
use sim::{CsvSink, EventsSink, TickSink};
use std::path::Path;

fn csv_and_events(seed: u64) -> (Vec<u8>, Vec<u8>) {
    let mut sink = CsvSink::new(Vec::new(), Path::new("memory.csv")).expect("header");
    let mut events = EventsSink::new(Vec::new(), Path::new("memory.jsonl"));
    setup("table-3.2-p-dob", seed).run(
        30.0,
        || false,
        |s, e| {
            sink.push(s, e).expect("write to memory");
            events.push(s, e).expect("write to memory");
        },
    );
    (sink.into_inner(), events.into_inner())
}

#[test]
fn one_seed_gives_identical_csv_and_events_bytes() {
    let (a, ea) = csv_and_events(7);
    let (b, eb) = csv_and_events(7);
    assert!(a.len() > 1_000_000);
    assert!(a == b, "two runs with seed 7 differ");
    assert!(ea == eb && ea.len() > 100, "their events differ");
    assert!(csv_and_events(8).0 != a, "seed does not reach the noise");
}
