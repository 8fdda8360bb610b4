//! Golden numbers: the runs whose numbers the project publishes, fingerprinted and committed.
//!
//! Every shipped preset on the thesis piece (150 s), every other shipped workpiece under the
//! default Table 3.2 P+DOB preset (200 s), and a run with injected faults, all on seed 1. For
//! each run, `tests/golden/<run>.txt` holds every metric of `contourlab run --json` at full
//! precision and a hash (FNV-1a, 64 bit) of each column of the run's CSV as `run --csv` writes
//! it. A change that moves a number shows which run, which metric and which column in the diff.
//!
//! Re-bless after a change that is meant to move numbers (and say which and why in the commit):
//!
//! ```sh
//! CONTOURLAB_BLESS=1 cargo test -p contourlab-tests --test golden
//! ```
//!
//! which rewrites the files and prints the runs that changed.

use sim::{
    CsvSink, DEFAULT_PRESET, Fault, FaultPlan, PlantParams, RunConfig, RunSetup, TickSink,
    WORKPIECES, Workpiece,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One fingerprinted run.
struct GoldenRun {
    /// File stem under `tests/golden/`.
    name: String,
    setup: RunSetup,
    duration_s: f64,
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn runs() -> Vec<GoldenRun> {
    let rig = PlantParams::shipped().expect("shipped rig");
    let thesis = Arc::new(Workpiece::thesis().expect("thesis piece").clone());
    let mut runs = Vec::new();
    for (preset, _) in sim::PRESETS {
        let params = RunConfig::preset(preset).expect("preset").params;
        runs.push(GoldenRun {
            name: format!("preset-{preset}"),
            setup: RunSetup::new(params, rig, thesis.clone(), 1),
            duration_s: 150.0,
        });
    }
    let params = RunConfig::preset(DEFAULT_PRESET).expect("preset").params;
    let (max, min) = rig.workpiece_reach_m();
    for (name, _) in WORKPIECES {
        if *name == "thesis" {
            continue;
        }
        let wp = Workpiece::shipped(name, max, min)
            .expect("listed")
            .expect("a valid shipped piece");
        runs.push(GoldenRun {
            name: format!("workpiece-{name}"),
            setup: RunSetup::new(params, rig, Arc::new(wp), 1),
            duration_s: 200.0,
        });
    }
    let faults: Vec<Fault> = ["force-spike@30", "loop-stall@45+0.004", "workpiece-gone@60"]
        .iter()
        .map(|f| f.parse().expect("a fault"))
        .collect();
    runs.push(GoldenRun {
        name: "faults-spike-stall-workpiece-gone".into(),
        setup: RunSetup::new(params, rig, thesis, 1)
            .with_faults(FaultPlan::of(&faults).expect("a plan")),
        duration_s: 150.0,
    });
    runs
}

/// FNV-1a, 64 bit.
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The fingerprint of one run: its metrics and the hash of every CSV column.
fn fingerprint(run: &GoldenRun) -> String {
    let mut csv = CsvSink::new(Vec::<u8>::new(), Path::new("golden.csv")).expect("a sink");
    let out = run.setup.run(
        run.duration_s,
        || false,
        |s, events| csv.push(s, events).expect("memory takes every row"),
    );
    csv.finish().expect("memory takes every row");
    let text = String::from_utf8(csv.into_inner()).expect("CSV is UTF-8");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let mut hashes = vec![FNV_OFFSET; header.len()];
    let mut rows = 0u64;
    for line in lines {
        rows += 1;
        for (h, cell) in hashes.iter_mut().zip(line.split(',')) {
            *h = fnv1a(cell.as_bytes(), *h);
            *h = fnv1a(b"\n", *h);
        }
    }
    let mut f = String::new();
    let _ = writeln!(
        f,
        "# {}: {} s, seed {}; CONTOURLAB_BLESS=1 cargo test -p contourlab-tests --test golden",
        run.name, run.duration_s, run.setup.seed
    );
    let _ = writeln!(f, "ticks = {}", out.ticks);
    let _ = writeln!(f, "csv_rows = {rows}");
    let metrics = serde_json::to_value(&out.metrics).expect("metrics as JSON");
    for (k, v) in metrics.as_object().expect("an object") {
        let v = match v {
            serde_json::Value::Number(n) => n.as_f64().map_or(n.to_string(), |x| format!("{x:?}")),
            v => v.to_string(),
        };
        let _ = writeln!(f, "metric.{k} = {v}");
    }
    for (name, h) in header.iter().zip(&hashes) {
        let _ = writeln!(f, "csv.{name} = {h:016x}");
    }
    f
}

#[test]
fn golden_numbers_are_unchanged() {
    let runs = runs();
    let bless = std::env::var_os("CONTOURLAB_BLESS").is_some();
    let printed: Vec<(String, String)> = std::thread::scope(|scope| {
        let chunks: Vec<_> = runs.chunks(runs.len().div_ceil(2)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|r| (r.name.clone(), fingerprint(r)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a run"))
            .collect()
    });
    let dir = golden_dir();
    let mut changed = Vec::new();
    for (name, now) in &printed {
        let path = dir.join(format!("{name}.txt"));
        let before = std::fs::read_to_string(&path).unwrap_or_default();
        if before == *now {
            continue;
        }
        let moved: Vec<String> = now
            .lines()
            .filter(|l| !l.starts_with('#') && !before.lines().any(|b| b == *l))
            .map(|l| l.split(" = ").next().unwrap_or(l).to_string())
            .collect();
        changed.push(format!("{name}: {}", moved.join(", ")));
        if bless {
            std::fs::create_dir_all(&dir).expect("tests/golden");
            std::fs::write(&path, now).expect("write the golden file");
        }
    }
    if bless {
        if changed.is_empty() {
            eprintln!("golden: all {} runs unchanged", printed.len());
        } else {
            eprintln!(
                "golden: re-blessed {} of {} runs:",
                changed.len(),
                printed.len()
            );
            for c in &changed {
                eprintln!("  {c}");
            }
        }
        return;
    }
    assert!(
        changed.is_empty(),
        "golden numbers moved (CONTOURLAB_BLESS=1 cargo test -p contourlab-tests --test golden \
         re-blesses them; say which and why in the commit):\n  {}",
        changed.join("\n  ")
    );
}
