//! One plant step timed on its own, on the replay `contourlab bench` times (10 s into tracking
//! the thesis piece, the drive commands of a real run), with the plant of a rig file of your
//! choice; and a fingerprint of where the replay leaves the plant, to tell whether two builds
//! or two rigs integrate alike bit for bit.
//!
//! ```sh
//! cargo run --release -p contourlab-sim --example plant_replay -- [TICKS [REPEATS [RIG]]]
//! ```
//!
//! TICKS (default 20000) ticks are recorded and replayed REPEATS (default 50) times from the
//! same state; it prints the median and the best of the repeats in ns a step, how the last
//! repeat's ticks were integrated, and the fingerprint. Instructions a step, repeatable on a
//! noisy machine (docs/speed.md): run it under `valgrind --tool=callgrind
//! --toggle-collect='sim::plant::Plant::step'` with REPEATS 1 and 3; the difference of the two
//! totals over 2 × TICKS is the replay's, without the recording.

use sim::PlantParams;
use sim::bench::{TrackingProbe, bench_setup};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let ticks: usize = args.next().map_or(Ok(20_000), |s| s.parse())?;
    let repeats: usize = args.next().map_or(Ok(50), |s| s.parse())?;
    let mut setup = bench_setup()?;
    if let Some(path) = args.next() {
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
        setup.rig = PlantParams::from_toml(&path, &text)?;
    }
    let probe = TrackingProbe::new(&setup, ticks)?;
    let mut times = Vec::with_capacity(repeats);
    let mut last = probe.replay_plant();
    times.push(last.step_ns);
    for _ in 1..repeats.max(1) {
        last = probe.replay_plant();
        times.push(last.step_ns);
    }
    let t = last.ticks;
    println!(
        "{} midpoint steps, {} in substeps, {} contact queries",
        t.midpoint, t.substeps, t.contact_queries
    );
    times.sort_by(f64::total_cmp);
    let t = last.plant.truth();
    let mut fingerprint: u64 = 0;
    for v in [
        t.q_rad[0],
        t.q_rad[1],
        t.qd_rad_s[0],
        t.qd_rad_s[1],
        t.contact_force_n.x,
        t.contact_force_n.y,
        t.s_m,
    ] {
        fingerprint = fingerprint.rotate_left(7) ^ v.to_bits();
    }
    println!(
        "median {:.1} ns, best {:.1} ns a step over {} repeats of {ticks} ticks; fingerprint {fingerprint:016x}",
        times[times.len() / 2],
        times[0],
        times.len()
    );
    Ok(())
}
