//! The command line as a user meets it: bad files and values give a clear error naming the
//! file, key or value, a non-zero exit, and nothing run.

use std::process::Command;

fn contourlab(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args(args)
        .output()
        .expect("run contourlab");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("contourlab-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("temp file");
    p
}

#[test]
fn unknown_key_in_params_names_file_line_and_key() {
    let p = temp("bad-key.toml", "[velocity]\nk_v = 10.0\ng_dob = 200.0\n");
    let (code, out, err) = contourlab(&["run", "--params", p.to_str().unwrap(), "--json"]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "something ran: {out}");
    assert!(
        err.contains("bad-key.toml") && err.contains("g_dob") && err.contains("line 3"),
        "{err}"
    );
}

#[test]
fn wrong_type_and_out_of_range_values_are_refused() {
    let p = temp("bad-type.toml", "[force]\nf_c_n = \"ten\"\n");
    let (code, _, err) = contourlab(&["run", "--params", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("bad-type.toml") && err.contains("f_c_n"),
        "{err}"
    );
    let p = temp("bad-range.toml", "[estimation]\nk_theta = -0.5\n");
    let (code, _, err) = contourlab(&["run", "--params", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("estimation.k_theta") && err.contains("-0.5"),
        "{err}"
    );
    let p = temp("bad-nan.toml", "[velocity]\nv_c_mm_s = nan\n");
    let (code, _, err) = contourlab(&["run", "--params", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("velocity.v_c_mm_s") && err.contains("NaN"),
        "{err}"
    );
}

#[test]
fn workpiece_with_a_gap_or_out_of_reach_is_refused() {
    let good = include_str!("../../assets/workpieces/thesis.toml");
    let p = temp(
        "gap.toml",
        &good.replace(
            "from_mm = [-184.9660, 487.0803]",
            "from_mm = [-180.0, 487.0803]",
        ),
    );
    let (code, out, err) = contourlab(&["run", "--workpiece", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(out.is_empty());
    assert!(
        err.contains("gap.toml") && err.contains("segment 4") && err.contains("join"),
        "{err}"
    );
    let p = temp(
        "far.toml",
        &good.replace(
            "to_mm = [-228.2673, 462.0803]",
            "to_mm = [-900.0, 462.0803]",
        ),
    );
    let (code, _, err) = contourlab(&["run", "--workpiece", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("far.toml") && err.contains("reach"), "{err}");
}

#[test]
fn bad_command_line_values_are_refused() {
    for args in [
        &["run", "--duration", "-3"][..],
        &["run", "--duration", "abc"],
        &["run", "--seed", "x"],
        &["run", "--preset", "nope"],
        &["experiment", "nope"],
    ] {
        let (code, out, err) = contourlab(args);
        assert_ne!(code, 0, "{args:?} was accepted");
        assert!(out.is_empty(), "{args:?} ran: {out}");
        assert!(!err.is_empty());
    }
    let (_, _, err) = contourlab(&["run", "--duration", "-3"]);
    assert!(err.contains("-3") && err.contains("duration"), "{err}");
}

#[test]
fn missing_file_is_named() {
    let (code, _, err) = contourlab(&["run", "--params", "/nonexistent/p.toml"]);
    assert_ne!(code, 0);
    assert!(err.contains("/nonexistent/p.toml"), "{err}");
}

#[test]
fn short_run_writes_csv_with_header_and_every_tick() {
    let dir = std::env::temp_dir().join(format!("contourlab-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("run.csv");
    let (code, out, err) = contourlab(&[
        "run",
        "--duration",
        "12",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("time_s [s],phase_code [1],stop_code [1],"),
        "{header}"
    );
    assert_eq!(lines.count() as u64, v["ticks"].as_u64().unwrap());
    // The keys are the metrics table's, in its order, and nothing else.
    let keys: Vec<&str> = v["metrics"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let table: Vec<&str> = sim::metrics::metric_keys().collect();
    let mut sorted = table.clone();
    sorted.sort_unstable();
    assert_eq!(keys, sorted, "serde_json's map sorts the keys");
    assert!(table.len() >= 23 && table.contains(&"stop_kind"));
    assert_eq!(
        v["metrics"]["stop_kind"],
        serde_json::Value::Null,
        "1 s: no stop"
    );
    // A second run never overwrites the first one's file.
    let (code, out, err) = contourlab(&["run", "--duration", "1", "--csv", csv.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "something ran: {out}");
    assert!(
        err.contains("run.csv") && err.contains("already exists"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        text,
        "the first file was touched"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `contourlab ... | head`: the reader goes away early; the program ends quietly, without a
/// broken-pipe panic.
#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args(["experiment", "controllers", "--duration", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run contourlab");
    drop(child.stdout.take()); // the reader is gone before the first line
    let status = child.wait().expect("wait");
    let mut err = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("read");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "{err}");
    assert_eq!(status.code(), Some(0));
}

/// A recording folder that does not exist is reported at once, before anything runs.
#[test]
fn stream_check_into_a_missing_folder_fails_at_once() {
    let start = std::time::Instant::now();
    let (code, out, err) = contourlab(&[
        "stream-check",
        "--seconds",
        "30",
        "--record",
        "/nonexistent/recordings",
    ]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("/nonexistent/recordings") && err.contains("not a folder"),
        "{err}"
    );
    assert!(
        start.elapsed().as_secs_f64() < 10.0,
        "took {:?}",
        start.elapsed()
    );
}

/// `calibrate` end to end on a small targets file: JSON with the score, the evaluations, every
/// target and the rig; `--out` writes a rig file that loads, and refuses to overwrite it.
#[test]
fn calibrate_writes_the_best_rig_and_its_score() {
    let targets = temp(
        "targets.toml",
        "[[target]]\nname = \"force\"\npreset = \"table-3.2-p-dob\"\nmetric = \"mean_normal_force_n\"\nduration_s = 15.0\nvalue = 10.0\ntolerance = 0.1\n",
    );
    let out = temp("unused", "").with_file_name(format!("calibrated-{}.toml", std::process::id()));
    let _ = std::fs::remove_file(&out);
    let args = [
        "calibrate",
        "--targets",
        targets.to_str().unwrap(),
        "--seeds",
        "1",
        "--budget",
        "3",
        "--jobs",
        "2",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, stdout, err) = contourlab(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["evaluations"], 3);
    assert!(v["score"].as_f64().is_some());
    assert_eq!(v["targets"].as_array().unwrap().len(), 1);
    assert!(v["rig"]["friction"].is_object());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("# Calibrated by `contourlab calibrate`"),
        "{text}"
    );
    // The written rig runs.
    let (code, _, err) = contourlab(&["run", "--rig", out.to_str().unwrap(), "--duration", "1"]);
    assert_eq!(code, 0, "{err}");
    // A second calibration does not overwrite it, and says so before searching.
    let (code, _, err) = contourlab(&args);
    assert_ne!(code, 0);
    assert!(err.contains("already exists"), "{err}");
    let bad = temp(
        "bad-targets.toml",
        "[[target]]\nname = \"x\"\npreset = \"table-3.2-p-dob\"\nmetric = \"speed\"\nat_most = 1.0\n",
    );
    let (code, _, err) = contourlab(&["calibrate", "--targets", bad.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("bad-targets.toml") && err.contains("speed"),
        "{err}"
    );
}

/// A target names the workpiece its preset runs on: the JSON says which, and the run is on it
/// (the wedge's contour is shorter than the thesis piece's, so the distances differ); a name
/// that is neither shipped nor a file is refused before any run, naming the target's field.
#[test]
fn calibrate_targets_name_their_workpiece() {
    let target = |name: &str, wp: &str| {
        format!(
            "[[target]]\nname = \"{name}\"\npreset = \"table-3.2-p-dob\"\n{wp}metric = \"distance_mm\"\nduration_s = 12.0\nat_least = 0.0\n"
        )
    };
    let targets = temp(
        "wp-targets.toml",
        &(target("thesis", "") + &target("wedge", "workpiece = \"wedge-30\"\n")),
    );
    let (code, stdout, err) = contourlab(&[
        "calibrate",
        "--targets",
        targets.to_str().unwrap(),
        "--seeds",
        "1",
        "--budget",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        v["workpiece"]
            .as_str()
            .is_some_and(|n| n.contains("thesis")),
        "{}",
        v["workpiece"]
    );
    let t = v["targets"].as_array().unwrap();
    assert!(t[0].get("workpiece").is_none(), "{}", t[0]);
    assert_eq!(t[1]["workpiece"], "wedge-30");
    assert_ne!(t[0]["values"], t[1]["values"], "both ran on the same piece");
    let bad = temp(
        "wp-bad-targets.toml",
        &target("wedge", "workpiece = \"no-such-piece\"\n"),
    );
    let (code, _, err) = contourlab(&[
        "calibrate",
        "--targets",
        bad.to_str().unwrap(),
        "--budget",
        "1",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("wp-bad-targets.toml")
            && err.contains("target 1 (wedge).workpiece")
            && err.contains("no-such-piece"),
        "{err}"
    );
}

/// `experiment ID --plot DIR` writes the figures as PNG and SVG.
#[test]
fn experiment_plot_writes_png_and_svg() {
    let dir = std::env::temp_dir().join(format!("contourlab-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (code, out, err) = contourlab(&[
        "experiment",
        "cutoff",
        "--duration",
        "15",
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("cutoff.png") && out.contains("cutoff.svg"),
        "{out}"
    );
    let png = std::fs::read(dir.join("cutoff.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
    let svg = std::fs::read_to_string(dir.join("cutoff.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Fig. 3.3"));
    let (code, _, err) = contourlab(&[
        "experiment",
        "cutoff",
        "--duration",
        "15",
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("cutoff.png") && err.contains("already exists"),
        "{err}"
    );
}

/// A run inside a sweep gives the metrics `run` gives with the same values in a parameter
/// file; the shards of a sweep, merged, are the sweep; bad `--param`s are refused by name.
#[test]
fn sweep_runs_are_runs_and_shards_merge_into_the_sweep() {
    let args = [
        "sweep",
        "--param",
        "velocity.k_v=6:18:2",
        "--seeds",
        "2,3",
        "--duration",
        "30",
    ];
    let json = |extra: &[&str]| -> serde_json::Value {
        let all: Vec<&str> = args.iter().chain(extra).copied().collect();
        let (code, out, err) = contourlab(&all);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).expect("sweep JSON")
    };
    let whole = json(&["--json"]);
    let runs = whole["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 4);
    assert!(whole["wall_s"].as_f64().is_some_and(|w| w > 0.0));
    let last = &runs[3];
    assert_eq!(last["params"]["velocity.k_v"], 18.0);
    assert_eq!(last["seed"], 3);
    let p = temp("k_v-18.toml", "[velocity]\nk_v = 18.0\n");
    let (code, out, err) = contourlab(&[
        "run",
        "--params",
        p.to_str().unwrap(),
        "--seed",
        "3",
        "--duration",
        "30",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let run: serde_json::Value = serde_json::from_str(&out).expect("run JSON");
    assert_eq!(run["metrics"], last["metrics"]);
    // Two shards, written to files and merged: the same runs.
    let dir = temp("unused", "").parent().unwrap().to_path_buf();
    let mut files = Vec::new();
    for k in ["1/2", "2/2"] {
        let part = json(&["--json", "--shard", k]);
        assert_eq!(part["runs"].as_array().map(Vec::len), Some(2));
        let f = dir.join(format!("shard-{}.json", &k[..1]));
        std::fs::write(&f, part.to_string()).expect("shard file");
        files.push(f);
    }
    let (code, out, err) = contourlab(&[
        "sweep",
        "merge",
        files[1].to_str().unwrap(),
        files[0].to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let merged: serde_json::Value = serde_json::from_str(&out).expect("merged JSON");
    assert_eq!(merged["runs"], whole["runs"]);
    assert_eq!(merged["sweep"], whole["sweep"]);
    // One shard alone is not the sweep.
    let (code, _, err) = contourlab(&["sweep", "merge", files[0].to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("2 of 4 runs missing"), "{err}");
    // Bad --param values name what is wrong.
    for (bad, says) in [
        ("velocity.kv=1:2:2", "velocity.kv: not a numeric parameter"),
        ("velocity.k_v=1:2", "FROM:TO:COUNT"),
        ("velocity.k_v=-1:2:2", "velocity.k_v = -1: must be in"),
    ] {
        let (code, out, err) = contourlab(&["sweep", "--param", bad]);
        assert_ne!(code, 0);
        assert!(out.is_empty());
        assert!(err.contains(says), "{bad}: {err}");
    }
}

#[test]
fn shipped_workpieces_are_listed_and_taken_by_name() {
    let (code, out, _) = contourlab(&["workpieces"]);
    assert_eq!(code, 0);
    let names: Vec<&str> = out
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        [
            "thesis",
            "straight",
            "convex-blob",
            "wavy",
            "inside-corner-60",
            "outside-rounded-90",
            "step-90",
            "wedge-30",
            "thesis-convex-corners",
            "close-corners-30mm",
            "close-corners-5mm"
        ]
    );
    let (code, out, err) = contourlab(&["run", "--workpiece", "wavy", "--duration", "2", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert!(
        v["workpiece"].as_str().is_some_and(|n| n.contains("wavy")),
        "{v}"
    );
    // A name that is neither a file nor a shipped piece says both.
    let (code, out, err) = contourlab(&["run", "--workpiece", "wavvy", "--json"]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "something ran: {out}");
    assert!(
        err.contains("wavvy") && err.contains("contourlab workpieces"),
        "{err}"
    );
    // The window's command line refuses a bad workpiece before opening anything.
    let (code, _, err) = contourlab(&["gui", "--workpiece", "wavvy", "--no-viewer"]);
    assert_ne!(code, 0);
    assert!(err.contains("wavvy"), "{err}");
    // And a bad layout, naming the file, the field and why.
    let layout = temp("layout.toml", "window_s = 0.5\n");
    let (code, _, err) = contourlab(&["gui", "--layout", layout.to_str().unwrap(), "--no-viewer"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("layout.toml: window_s = 0.5: the plot window is 1 to 300 s"),
        "{err}"
    );
    let (code, _, err) = contourlab(&["gui", "--layout", "/nonexistent/l.toml", "--no-viewer"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("/nonexistent/l.toml: cannot read the layout"),
        "{err}"
    );
}

/// A workpiece whose start move would drive the tool through it is refused before anything
/// runs, the error naming the file, the fixture's start and where the tool would touch.
#[test]
fn a_start_move_through_the_workpiece_is_refused_before_anything_runs() {
    let p = temp(
        "block.toml",
        "name = \"block\"\n[fixture]\nstart_tip_mm = [300, 350]\napproach_target_mm = [215, 350]\n\
         elbow_sign = 1\n[[segment]]\nkind = \"line\"\nfrom_mm = [120, 250]\nto_mm = [120, 450]\n\
         [[segment]]\nkind = \"line\"\nfrom_mm = [120, 450]\nto_mm = [250, 450]\n\
         [[segment]]\nkind = \"line\"\nfrom_mm = [250, 450]\nto_mm = [250, 250]\n",
    );
    let (code, out, err) = contourlab(&["run", "--workpiece", p.to_str().unwrap(), "--json"]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "something ran: {out}");
    assert!(
        err.contains("block.toml")
            && err.contains("fixture.start_tip_mm")
            && err.contains("passes through the workpiece"),
        "{err}"
    );
}

/// `run --fault`: the fault acts, the controller's stop names what it detected, the JSON lists
/// the faults and the monitor's counts; a fault written wrongly is refused before anything runs.
#[test]
fn run_injects_faults_and_names_the_reaction() {
    let (code, out, err) = contourlab(&[
        "run",
        "--duration",
        "20",
        "--fault",
        "force-spike@12",
        "--fault",
        "drive-loss:2@15",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(
        v["metrics"]["stop"], "drive 2 not ready: no torque",
        "{out}"
    );
    assert_eq!(v["monitor"]["spikes_rejected"], 1, "{out}");
    assert_eq!(v["faults"][1], "drive-loss:2@15", "{out}");
    let (code, _, err) = contourlab(&["run", "--fault", "force-spiky@1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("fault 'force-spiky@1': unknown kind 'force-spiky'"),
        "{err}"
    );
}

/// A triggered capture around an injected fault: the trigger is the tick the fault's event
/// names, and the file holds exactly the ticks from `--pre` before it to `--post` after it, row
/// for row the run's own CSV. A bookmark lands in the events at its time.
#[test]
fn a_capture_holds_exactly_the_ticks_around_a_fault_trigger() {
    let dir = std::env::temp_dir().join(format!("contourlab-capture-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, events) = (dir.join("full.csv"), dir.join("ev.jsonl"));
    let (code, out, err) = contourlab(&[
        "run",
        "--fault",
        "force-spike@40",
        "--capture",
        "faults_injected > 0",
        "--pre",
        "0.25",
        "--post",
        "0.5",
        "--capture-dir",
        dir.to_str().unwrap(),
        "--bookmark",
        "before the spike@39.5",
        "--csv",
        csv.to_str().unwrap(),
        "--events",
        events.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let lines = std::fs::read_to_string(&events).unwrap();
    let ev: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let fault = ev
        .iter()
        .find(|e| e["kind"] == "fault" && e["state"] == "began")
        .expect("the fault's event");
    let trigger = fault["tick"].as_u64().unwrap();
    let captures = v["captures"].as_array().unwrap();
    assert_eq!(captures.len(), 1, "{captures:?}");
    let c = &captures[0];
    assert_eq!(c["trigger_tick"], trigger);
    assert_eq!(c["first_tick"], trigger - 250);
    assert_eq!(c["last_tick"], trigger + 500);
    assert_eq!(c["complete"], true);
    let capture = std::fs::read_to_string(dir.join("capture-001.csv")).unwrap();
    let full = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = full.lines().collect();
    let expected: Vec<&str> = std::iter::once(rows[0])
        .chain(
            rows[1 + trigger as usize - 250..=1 + trigger as usize + 500]
                .iter()
                .copied(),
        )
        .collect();
    assert_eq!(capture.lines().collect::<Vec<_>>(), expected);
    let bookmark = ev
        .iter()
        .find(|e| e["kind"] == "bookmark")
        .expect("the bookmark");
    assert_eq!(bookmark["label"], "before the spike");
    assert_eq!(bookmark["tick"], 39_500);
    // A second run in the same folder numbers its capture on, and writes it in the other
    // formats asked too: the same ticks (the default 1 s before, 2 s after).
    let (code, out, err) = contourlab(&[
        "run",
        "--fault",
        "force-spike@40",
        "--capture",
        "faults_injected > 0",
        "--capture-dir",
        dir.to_str().unwrap(),
        "--capture-format",
        "mcap",
        "--capture-format",
        "parquet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("capture-002.csv + ")
            && out.contains("capture-002.mcap + ")
            && out.contains("capture-002.parquet, trigger at tick"),
        "{out}"
    );
    let second = std::fs::read_to_string(dir.join("capture-002.csv")).unwrap();
    let second: Vec<&str> = second.lines().skip(1).collect();
    assert_eq!(second.len(), 3001);
    let mcap_bytes = std::fs::read(dir.join("capture-002.mcap")).unwrap();
    let mut ticks = Vec::new();
    for m in mcap::MessageStream::new(&mcap_bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/contourlab/tick" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            ticks.push(v["time_s"].as_f64().unwrap());
        }
    }
    let csv_times: Vec<f64> = second
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(ticks, csv_times);
    let pq = std::fs::File::open(dir.join("capture-002.parquet")).unwrap();
    let reader = parquet::file::reader::SerializedFileReader::new(pq).unwrap();
    use parquet::file::reader::FileReader as _;
    assert_eq!(reader.metadata().file_metadata().num_rows(), 3001);
    // A condition on a signal that does not exist: refused before anything runs.
    let (code, out, err) = contourlab(&[
        "run",
        "--capture",
        "force_normal < 1",
        "--capture-dir",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("at column 1: \"force_normal\" is not a signal; the signals are"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `export` converts a recording from its own data: the `.rrd` of a run exported to CSV,
/// MCAP, MAT and Parquet gives, byte for byte, the files the same run writes with `--csv`,
/// `--events` and `--save`.
#[test]
fn export_gives_each_format_as_the_run_itself_writes_it() {
    let dir = std::env::temp_dir().join(format!("contourlab-export-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let run = [
        "run",
        "--duration",
        "4",
        "--seed",
        "3",
        "--fault",
        "force-spike@2",
        "--bookmark",
        "mark@1",
    ];
    let with = |extra: &[String]| {
        let mut args: Vec<String> = run.iter().map(|s| s.to_string()).collect();
        args.extend(extra.iter().cloned());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = contourlab(&args);
        assert_eq!(code, 0, "{err}");
    };
    with(&[
        "--save".into(),
        p("run.rrd"),
        "--csv".into(),
        p("run.csv"),
        "--events".into(),
        p("run.jsonl"),
    ]);
    for ext in ["mcap", "mat", "parquet"] {
        with(&["--save".into(), p(&format!("run.{ext}"))]);
    }
    for ext in ["csv", "mcap", "mat", "parquet"] {
        let (code, out, err) = contourlab(&["export", &p("run.rrd"), &p(&format!("export.{ext}"))]);
        assert_eq!(code, 0, "{err}");
        assert!(
            out.contains("4000 ticks") || out.contains("4001 ticks"),
            "{out}"
        );
        let (a, b) = (
            std::fs::read(dir.join(format!("export.{ext}"))).unwrap(),
            std::fs::read(dir.join(format!("run.{ext}"))).unwrap(),
        );
        if ext == "mcap" {
            // The mcap writer lists its schemas and channels in the summary in hash order
            // (two runs of `run --save` differ there too): compare what a reader reads.
            assert_eq!(mcap_contents(&a), mcap_contents(&b));
            let ticks = mcap_contents(&a)
                .0
                .iter()
                .filter(|m| m.0 == "/contourlab/tick")
                .count();
            assert_eq!(ticks, 4000);
        } else {
            assert!(
                a == b,
                "export.{ext} ({} bytes) differs from run.{ext} ({} bytes)",
                a.len(),
                b.len()
            );
        }
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("export.events.jsonl")).unwrap(),
        std::fs::read_to_string(dir.join("run.jsonl")).unwrap()
    );
    let params = std::fs::read_to_string(dir.join("export.params.toml")).unwrap();
    assert!(params.contains("[velocity]"), "{params}");
    // An existing output is refused before anything is written; so is a file that is not
    // a recording, named.
    let (code, _, err) = contourlab(&["export", &p("run.rrd"), &p("export.csv")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("export.csv") && err.contains("exists"),
        "{err}"
    );
    let (code, _, err) = contourlab(&["export", &p("run.csv"), &p("again.mcap")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("run.csv: export reads a Rerun recording (.rrd)"),
        "{err}"
    );
    let (code, _, err) = contourlab(&["export", &p("run.rrd"), &p("again.txt")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("again.txt: export writes .csv, .mcap, .mat or .parquet"),
        "{err}"
    );
    std::fs::write(dir.join("bogus.rrd"), b"not a recording").unwrap();
    let (code, _, err) = contourlab(&["export", &p("bogus.rrd"), &p("again.mcap")]);
    assert_eq!(code, 1);
    assert!(err.contains("bogus.rrd: not a Rerun recording"), "{err}");
    assert!(!dir.join("again.mcap").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An MCAP file as a reader sees it: every message (topic, log time, data) in order, and the
/// metadata records.
#[allow(clippy::type_complexity)]
fn mcap_contents(
    bytes: &[u8],
) -> (
    Vec<(String, u64, Vec<u8>)>,
    Vec<(String, Vec<(String, String)>)>,
) {
    let messages = mcap::MessageStream::new(bytes)
        .expect("an MCAP file")
        .map(|m| {
            let m = m.expect("a message");
            (m.channel.topic.clone(), m.log_time, m.data.to_vec())
        })
        .collect();
    let summary = mcap::read::Summary::read(bytes)
        .expect("a summary section")
        .expect("a summary");
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(bytes, i).expect("a metadata record");
            (m.name, m.metadata.into_iter().collect())
        })
        .collect();
    (messages, metadata)
}

/// `contourlab` with only the given environment variables of the sort an array task sees
/// (every `SLURM_*` and `JOB_COMPLETION_INDEX` of this process removed first, so a test run
/// inside a Slurm job is not taken for a task).
fn contourlab_in(env: &[(&str, &str)], args: &[&str]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_contourlab"));
    for (k, _) in std::env::vars() {
        if k.starts_with("SLURM") || k == "JOB_COMPLETION_INDEX" || k == "JOB_NAME" {
            cmd.env_remove(k);
        }
    }
    let out = cmd
        .envs(env.iter().copied())
        .args(args)
        .output()
        .expect("run contourlab");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `--shard auto` takes K and N from a Slurm array task or a Kubernetes Indexed Job, each
/// report says where it ran, and the shards so made merge into the sweep run in one piece.
#[test]
fn shard_auto_takes_the_task_from_the_environment_and_says_where_it_ran() {
    let sweep = [
        "sweep",
        "--param",
        "velocity.k_v=6:18:3",
        "--seeds",
        "1",
        "--duration",
        "2",
        "--json",
    ];
    let json = |env: &[(&str, &str)], extra: &[&str]| -> serde_json::Value {
        let all: Vec<&str> = sweep.iter().chain(extra).copied().collect();
        let (code, out, err) = contourlab_in(env, &all);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).expect("sweep JSON")
    };
    let whole = json(&[], &[]);
    assert_eq!(whole["engine"]["kind"], "local");
    let slurm = json(
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_JOB_ID", "77"),
            ("SLURM_JOB_ID", "79"),
            ("SLURMD_NODENAME", "node7"),
        ],
        &["--shard", "auto"],
    );
    assert_eq!(slurm["sweep"]["shard"], serde_json::json!({"k": 2, "n": 2}));
    assert_eq!(
        slurm["engine"],
        serde_json::json!({"kind": "slurm", "job_id": "77", "array_task_id": 2, "host": "node7"})
    );
    // Kubernetes: the index is 0-based and the count is given.
    let k8s = json(
        &[("JOB_COMPLETION_INDEX", "0")],
        &["--shard", "auto", "--shard-count", "2"],
    );
    assert_eq!(k8s["sweep"]["shard"], serde_json::json!({"k": 1, "n": 2}));
    assert_eq!(k8s["engine"]["kind"], "kubernetes");
    assert_eq!(k8s["engine"]["array_task_id"], 0);
    let dir = temp("unused-auto", "").parent().expect("dir").to_path_buf();
    let files: Vec<String> = [("auto-1.json", &k8s), ("auto-2.json", &slurm)]
        .iter()
        .map(|(name, r)| {
            let f = dir.join(name);
            std::fs::write(&f, r.to_string()).expect("shard file");
            f.display().to_string()
        })
        .collect();
    let (code, out, err) = contourlab_in(&[], &["sweep", "merge", &files[0], &files[1], "--json"]);
    assert_eq!(code, 0, "{err}");
    let merged: serde_json::Value = serde_json::from_str(&out).expect("merged JSON");
    assert_eq!(merged["runs"], whole["runs"]);
    let kinds: Vec<&serde_json::Value> = merged["shards"]
        .as_array()
        .expect("shards")
        .iter()
        .map(|s| &s["engine"]["kind"])
        .collect();
    assert_eq!(kinds, ["kubernetes", "slurm"]);
    // What cannot be a shard is refused, saying why.
    for (env, extra, says) in [
        (
            &[][..],
            &["--shard", "auto"][..],
            "neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ][..],
            &["--shard", "auto"][..],
            "shards are numbered 1 to 2",
        ),
        (
            &[("JOB_COMPLETION_INDEX", "1")][..],
            &["--shard", "auto"][..],
            "needs --shard-count N",
        ),
        (
            &[][..],
            &["--shard", "1/2", "--shard-count", "2"][..],
            "--shard-count goes with --shard auto",
        ),
    ] {
        let all: Vec<&str> = sweep.iter().chain(extra).copied().collect();
        let (code, out, err) = contourlab_in(env, &all);
        assert_ne!(code, 0, "{extra:?}");
        assert!(out.is_empty());
        assert!(err.contains(says), "{extra:?}: {err}");
    }
}

/// The rig as an axis: a run of a rig sweep is `run --rig` with that value in the rig file, and
/// the CSV and Parquet files hold a row per run with the rig's values and draw.
#[test]
fn a_rig_sweep_runs_plain_runs_and_writes_a_row_per_run() {
    let dir = temp("unused-rig", "")
        .parent()
        .expect("dir")
        .join("rig-sweep");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let (csv, pq) = (dir.join("runs.csv"), dir.join("runs.parquet"));
    let (code, out, err) = contourlab_in(
        &[],
        &[
            "sweep",
            "--rig-param",
            "contact.stiffness_n_m=1e5:4e5:2",
            "--rig-sample",
            "friction.coulomb_nm.1=uniform:1.0:1.3",
            "--rig-samples",
            "2",
            "--seeds",
            "1",
            "--duration",
            "20",
            "--json",
            "--csv",
            csv.to_str().expect("path"),
            "--parquet",
            pq.to_str().expect("path"),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("sweep JSON");
    let runs = report["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 4);
    let text = std::fs::read_to_string(&csv).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(
        lines[0].starts_with("index,contact.stiffness_n_m,friction.coulomb_nm.1,rig_sample,seed,"),
        "{}",
        lines[0]
    );
    let file = std::fs::File::open(&pq).expect("parquet");
    use parquet::file::reader::FileReader as _;
    let reader = parquet::file::reader::SerializedFileReader::new(file).expect("parquet reader");
    assert_eq!(reader.metadata().file_metadata().num_rows(), 4);
    // The last run, made alone on its rig.
    let last = &runs[3];
    assert_eq!(last["rig_sample"], 1);
    let (k, c) = (
        last["rig"]["contact.stiffness_n_m"].as_f64().expect("k"),
        last["rig"]["friction.coulomb_nm.1"].as_f64().expect("c"),
    );
    assert_eq!(k, 4e5);
    let shipped =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/rig.toml"))
            .expect("shipped rig");
    let mut rig: toml::Value = toml::from_str(&shipped).expect("rig TOML");
    rig["contact"]["stiffness_n_m"] = toml::Value::Float(k);
    rig["friction"]["coulomb_nm"][1] = toml::Value::Float(c);
    let rig_file = dir.join("rig.toml");
    std::fs::write(&rig_file, toml::to_string(&rig).expect("rig text")).expect("rig file");
    let (code, out, err) = contourlab_in(
        &[],
        &[
            "run",
            "--rig",
            rig_file.to_str().expect("path"),
            "--duration",
            "20",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let run: serde_json::Value = serde_json::from_str(&out).expect("run JSON");
    assert_eq!(run["metrics"], last["metrics"]);
}

/// `tune` scores its starting set as `run` scores it, writes a best set that `run --params`
/// loads and that runs as the search scored it, and refuses bad files and flags by name.
#[test]
fn tune_finds_a_set_that_runs_as_it_was_scored() {
    let dir = temp("unused-tune", "").parent().expect("dir").join("tune");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let out = dir.join("tuned.toml");
    let (code, stdout, err) = contourlab_in(
        &[],
        &[
            "tune",
            "--seeds",
            "1",
            "--budget",
            "6",
            "--json",
            "--out",
            out.to_str().expect("path"),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let t: serde_json::Value = serde_json::from_str(&stdout).expect("tune JSON");
    assert_eq!(t["evaluations"], 6);
    assert_eq!(t["runs_per_candidate"], 1);
    let (base, best) = (&t["baseline"], &t["best"]);
    assert!(best["score"].as_f64() <= base["score"].as_f64(), "{t}");
    assert_eq!(base["params"]["velocity.k_v"], 10.0);
    let metrics_of = |args: &[&str]| -> serde_json::Value {
        let (code, out, err) = contourlab_in(&[], args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).expect("run JSON")["metrics"].clone()
    };
    // The starting set's terms are the default run's metrics.
    let run = metrics_of(&["run", "--seed", "1", "--json"]);
    for k in [
        "rms_tangent_velocity_error_mm_s",
        "rms_force_error_n",
        "torque_chatter_nm",
    ] {
        assert_eq!(base["metrics"][k], run[k], "{k}");
    }
    // The file holds the best set: it loads, and runs as scored.
    let text = std::fs::read_to_string(&out).expect("tuned file");
    assert!(text.starts_with("# contourlab tune, "), "{text}");
    let tuned = metrics_of(&[
        "run",
        "--params",
        out.to_str().expect("path"),
        "--seed",
        "1",
        "--json",
    ]);
    for k in [
        "rms_tangent_velocity_error_mm_s",
        "rms_force_error_n",
        "contact_loss_time_s",
    ] {
        assert_eq!(best["metrics"][k], tuned[k], "{k}");
    }
    // An existing output, a bad space and a rig-uncertainty file without draws are refused.
    let (code, _, err) = contourlab_in(&[], &["tune", "--out", out.to_str().expect("path")]);
    assert_ne!(code, 0);
    assert!(err.contains("tuned.toml"), "{err}");
    let space = temp(
        "bad-space.toml",
        "[[vary]]\npath = \"velocity.kv\"\nmin = 1.0\nmax = 2.0\n",
    );
    let (code, _, err) = contourlab_in(&[], &["tune", "--space", space.to_str().expect("path")]);
    assert_ne!(code, 0);
    assert!(
        err.contains("bad-space.toml") && err.contains("vary 1 (velocity.kv).path"),
        "{err}"
    );
    let (code, _, err) = contourlab_in(
        &[],
        &["tune", "--rig-uncertainty", space.to_str().expect("path")],
    );
    assert_ne!(code, 0);
    assert!(err.contains("with --rig-samples N"), "{err}");
}

/// `tune --rig-samples N` runs every candidate on N rigs drawn from the shipped rig
/// uncertainty (or the --rig-sample values), the same rigs every time.
#[test]
fn tune_on_drawn_rigs_is_deterministic() {
    let args = [
        "tune",
        "--seeds",
        "1",
        "--budget",
        "3",
        "--rig-samples",
        "2",
        "--duration",
        "150",
        "--json",
    ];
    let run = || -> serde_json::Value {
        let (code, out, err) = contourlab_in(&[], &args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).expect("tune JSON")
    };
    let (a, b) = (run(), run());
    assert_eq!(a["rigs"], 2);
    assert_eq!(a["runs_per_candidate"], 2);
    assert_eq!(a["best"], b["best"]);
    assert_eq!(a["baseline"], b["baseline"]);
    // Drawn rigs are not the shipped rig: the starting set scores otherwise than on it alone.
    let (code, out, err) = contourlab_in(&[], &["tune", "--seeds", "1", "--budget", "1", "--json"]);
    assert_eq!(code, 0, "{err}");
    let alone: serde_json::Value = serde_json::from_str(&out).expect("tune JSON");
    assert_ne!(alone["baseline"]["score"], a["baseline"]["score"]);
}
