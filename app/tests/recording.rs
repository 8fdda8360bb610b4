//! Recordings hold every tick, none missing, none repeated, with the run's values, whatever the
//! live viewer does; bad paths and existing files are refused with a clear error.

use contourlab::rerun_log::file_sink::SmallVolume;
use contourlab::rerun_log::read::footer_index;
use contourlab::rerun_log::{RrdSink, file_stream};
use contourlab::rt::{RtConfig, spawn as spawn_loop};
use contourlab::telemetry::{self, RecordingState, TelemetryCommand, ViewerTarget};
use sim::{CsvSink, PlantParams, RecordError, Recording, RunConfig, RunSetup, Tee, Workpiece};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A test's own folder under the system's temporary one, removed when the test passes and kept
/// when it fails, to be looked at (these tests write some 300 MB a run).
struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn temp_dir(name: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("contourlab-rec-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    TempDir(d)
}

fn setup(seed: u64) -> RunSetup {
    let params = RunConfig::preset("table-3.2-p-dob").expect("preset").params;
    let wp = Arc::new(Workpiece::thesis().expect("workpiece").clone());
    RunSetup::new(params, PlantParams::shipped().expect("rig"), wp, seed)
}

/// Runs `setup` for `secs`, every tick into `recording` (each must be written); returns the
/// outcome and the measured normal force of every tick, to compare with what was recorded.
fn record_run<S: sim::TickSink>(
    setup: &RunSetup,
    secs: f64,
    recording: &mut Recording<S>,
) -> (sim::RunOutcome, Vec<f64>) {
    let mut normal = Vec::new();
    let res = setup.run(
        secs,
        || false,
        |s, e| {
            assert!(recording.push(s, e));
            normal.push(s.tel.force_normal_n);
        },
    );
    (res, normal)
}

/// Every chunk of the recording store of an `.rrd` file, decoded with rerun's own decoder.
fn rrd_chunks(path: &Path) -> Vec<rerun::log::Chunk> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("open rrd"));
    let mut chunks = Vec::new();
    for msg in DecoderApp::decode_eager(file).expect("rrd header") {
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg.expect("decodable message") else {
            continue;
        };
        if store_id.kind() == rerun::StoreKind::Recording {
            chunks.push(Chunk::from_arrow_msg(&arrow_msg).expect("chunk"));
        }
    }
    chunks
}

/// The entity path of a chunk without its leading slash.
fn entity(chunk: &rerun::log::Chunk) -> String {
    chunk
        .entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

/// The `sim_time` column of a chunk, ns (empty for static chunks).
fn sim_times(chunk: &rerun::log::Chunk) -> Vec<i64> {
    chunk
        .timelines()
        .get(&rerun::TimelineName::from("sim_time"))
        .map(|t| t.times_raw().to_vec())
        .unwrap_or_default()
}

/// One scalar series of an `.rrd` file: every `(sim_time in ns, value)` row of `name`, sorted.
fn rrd_series(path: &Path, name: &str) -> Vec<(i64, f64)> {
    let mut rows = Vec::new();
    for chunk in rrd_chunks(path).iter().filter(|c| entity(c) == name) {
        let times = sim_times(chunk);
        let values: Vec<f64> = chunk
            .iter_slices::<f64>(rerun::Scalars::descriptor_scalars().component)
            .flat_map(|s| s.to_vec())
            .collect();
        assert_eq!(values.len(), times.len(), "one scalar per row");
        rows.extend(times.into_iter().zip(values));
    }
    rows.sort_by_key(|r| r.0);
    rows
}

/// Entities of an `.rrd` file whose path starts with `prefix`, sorted.
fn rrd_entities(path: &Path, prefix: &str) -> Vec<String> {
    let mut names: Vec<String> = rrd_chunks(path)
        .iter()
        .map(entity)
        .filter(|n| n.starts_with(prefix))
        .collect();
    names.sort();
    names.dedup();
    names
}

/// The text events of an `.rrd` file: `(sim_time in ns, text)`, sorted by time.
fn rrd_events(path: &Path) -> Vec<(i64, String)> {
    let mut rows = Vec::new();
    for chunk in rrd_chunks(path).iter().filter(|c| entity(c) == "events") {
        let texts = chunk
            .iter_slices::<String>(rerun::TextLog::descriptor_text().component)
            .map(|v| v.iter().map(|t| t.as_str().to_owned()).collect::<String>());
        rows.extend(sim_times(chunk).into_iter().zip(texts));
    }
    rows.sort();
    rows
}

/// Rows of a CSV recording (header excluded), split into fields.
fn csv_rows(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header").to_string();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn a_headless_recording_reads_back_with_every_tick_and_value() {
    let dir = temp_dir("headless");
    let (rrd, csv_path) = (dir.join("run.rrd"), dir.join("run.csv"));
    let setup = setup(3);
    let plant = setup.rig;
    let sink = Tee(
        RrdSink::create(&rrd, "test", &setup.workpiece, &plant, &setup.params, 50.0).expect("rrd"),
        CsvSink::create(&csv_path).expect("csv"),
    );
    let mut recording = Recording::new(sink);
    let (res, normal) = record_run(&setup, 20.0, &mut recording);
    let summary = recording.finish().expect("finish");
    assert_eq!((summary.ticks, summary.gaps), (res.ticks, 0));
    assert_eq!(res.ticks, 20_000);
    let rows = rrd_series(&rrd, "plots/force/normal");
    assert_eq!(rows.len() as u64, res.ticks, "rows in the .rrd");
    for (k, (ns, v)) in rows.iter().enumerate() {
        assert!(
            (*ns - k as i64 * 1_000_000).abs() <= 1,
            "tick {k} at {ns} ns"
        );
        assert_eq!(*v, normal[k], "value at tick {k}");
    }
    // The path is logged in pieces as it grows: 20 s with ~13 s of tracking at 20 Hz makes
    // two pieces of 200 points.
    let pieces = rrd_entities(&rrd, "workspace/path/");
    assert_eq!(
        pieces,
        ["workspace/path/000", "workspace/path/001"],
        "{pieces:?}"
    );
    // The table goes out in chunks of at most a second (the encoder's buffer holds the
    // largest message for good): 20 s make 20 chunks of 1000 ticks, every tick once.
    let table: Vec<usize> = rrd_chunks(&rrd)
        .iter()
        .filter(|c| entity(c) == "run/table")
        .map(|c| c.num_rows())
        .collect();
    assert!(
        table
            .iter()
            .all(|&n| n <= contourlab::rerun_log::TABLE_CHUNK_TICKS),
        "table chunks {table:?}"
    );
    assert_eq!(table.iter().sum::<usize>() as u64, res.ticks, "table rows");
    assert_eq!(table.len(), 20, "table chunks {table:?}");
    // The geometry goes out as columns with the series: a chunk of each entity a batch (10 s),
    // a row every 20 ms (50 Hz) and none twice, the colours and radii once, static.
    let chunks = rrd_chunks(&rrd);
    let arm: Vec<&rerun::log::Chunk> = chunks
        .iter()
        .filter(|c| entity(c) == "workspace/arm")
        .collect();
    let rows: Vec<usize> = arm
        .iter()
        .filter(|c| !c.is_static())
        .map(|c| c.num_rows())
        .collect();
    assert_eq!(rows, [500, 500], "workspace/arm chunks");
    assert_eq!(arm.iter().filter(|c| c.is_static()).count(), 1, "styles");
    let times: Vec<i64> = arm.iter().flat_map(|c| sim_times(c)).collect();
    assert!(
        times
            .iter()
            .enumerate()
            .all(|(k, &ns)| (ns - k as i64 * 20_000_000).abs() <= 1),
        "geometry times {:?}",
        &times[..5]
    );
    let (header, csv) = csv_rows(&csv_path);
    assert!(header.contains("force_normal_n [N]"));
    assert_eq!(csv.len() as u64, res.ticks, "rows in the CSV");
    let col = header
        .split(',')
        .position(|h| h.starts_with("force_normal_n "))
        .expect("column");
    assert!(
        csv.iter().zip(&normal).all(|(r, v)| r[col] == *v),
        "CSV values differ from the run's"
    );
}

/// A long recording is written in parts: each a complete file (it passes rerun's decoder
/// and carries the workpiece and the recording id), together every tick exactly once.
#[test]
fn a_long_recording_rolls_into_parts_that_hold_every_tick_once() {
    use contourlab::rerun_log::part_path;
    let dir = temp_dir("parts");
    let rrd = dir.join("long.rrd");
    let setup = setup(2);
    let sink = RrdSink::create(
        &rrd,
        "parts-test",
        &setup.workpiece,
        &setup.rig,
        &setup.params,
        50.0,
    )
    .expect("rrd")
    .with_roll_every_ticks(10_000);
    let mut recording = Recording::new(sink);
    let (res, normal) = record_run(&setup, 25.0, &mut recording);
    let parts = recording.sink().parts();
    assert_eq!(
        parts,
        [rrd.clone(), dir.join("long.2.rrd"), dir.join("long.3.rrd")]
    );
    assert_eq!(part_path(&rrd, 3), dir.join("long.3.rrd"));
    assert_eq!(
        contourlab::rerun_log::parts_label(&rrd, 3),
        format!(
            "{} (+ {} .. {})",
            rrd.display(),
            dir.join("long.2.rrd").display(),
            dir.join("long.3.rrd").display()
        )
    );
    assert_eq!(
        contourlab::rerun_log::parts_label(&rrd, 1),
        rrd.display().to_string()
    );
    recording.finish().expect("finish");
    // `export` reads the three parts as one recording: every tick once, in order, the
    // table's numbers as they were.
    let csv = dir.join("long-export.csv");
    let exported = contourlab::formats::export::export(&rrd, &csv).expect("export");
    assert_eq!((exported.parts.len(), exported.rows), (3, res.ticks));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header
        .iter()
        .position(|h| *h == "force_normal_n [N]")
        .expect("the column");
    let exported_normal: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap().parse().unwrap())
        .collect();
    assert_eq!(exported_normal, normal);
    let mut rows = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        let here = rrd_series(part, "plots/force/normal");
        let expected = if k < 2 { 10_000 } else { 5_000 };
        assert_eq!(here.len(), expected, "rows in {}", part.display());
        assert_eq!(
            rrd_entities(part, "workspace/workpiece"),
            ["workspace/workpiece"],
            "{} has no workpiece",
            part.display()
        );
        // Its own geometry, a row every 20 ms, with the colours logged static in it.
        let arm: Vec<rerun::log::Chunk> = rrd_chunks(part)
            .into_iter()
            .filter(|c| entity(c) == "workspace/arm")
            .collect();
        let geometry_rows: usize = arm.iter().map(|c| c.num_rows()).sum();
        assert_eq!(geometry_rows - 1, expected / 20, "{}", part.display());
        assert!(arm.iter().any(|c| c.is_static()), "{}", part.display());
        rows.extend(here);
    }
    assert_eq!(rows.len() as u64, res.ticks);
    for (k, (ns, v)) in rows.iter().enumerate() {
        assert!(
            (*ns - k as i64 * 1_000_000).abs() <= 1,
            "tick {k} at {ns} ns"
        );
        assert_eq!(*v, normal[k], "value at tick {k}");
    }
    // `contourlab view long.rrd` serves the three parts as one recording; a part cut short
    // (a full disk) is served with what it holds, as a single file is; a part that is no
    // recording is refused, named.
    let served = contourlab::web::serve_recording(&rrd, 0).expect("served");
    assert_eq!(served.parts, 3);
    let whole = served.messages;
    drop(served);
    let second = dir.join("long.2.rrd");
    let bytes = std::fs::read(&second).expect("part 2");
    std::fs::write(&second, &bytes[..bytes.len() / 2]).expect("cut part 2");
    let served = contourlab::web::serve_recording(&rrd, 0).expect("a cut part is served");
    assert_eq!(served.parts, 3);
    assert!(served.messages < whole, "{} of {whole}", served.messages);
    drop(served);
    std::fs::write(&second, b"not a recording").expect("spoil part 2");
    let e = contourlab::web::serve_recording(&rrd, 0)
        .err()
        .expect("a part that is no recording is refused");
    assert!(
        e.to_string().starts_with(&second.display().to_string()),
        "{e}"
    );
}

/// Runs the loop and the telemetry thread with a live target, records for about `secs` of
/// wall time at 10x, stops, and returns the folder and the files.
fn record_live(
    name: &str,
    viewer: ViewerTarget,
    secs: f64,
    during: impl FnOnce(),
) -> (TempDir, PathBuf, PathBuf, telemetry::TelemetryStatus) {
    let dir = temp_dir(name);
    let setup = setup(1);
    let (wp, plant, params) = ((*setup.workpiece).clone(), setup.rig, setup.params);
    let cfg = RtConfig {
        autostart: true,
        realtime: false,
        time_scale: 10.0,
        ..RtConfig::new(setup)
    };
    let mut rt = spawn_loop(cfg).expect("loop");
    let (samples, events) = rt.take_streams();
    let mut tel =
        telemetry::spawn(samples, events, wp, plant, params, viewer, 50.0).expect("telemetry");
    assert!(tel.send(TelemetryCommand::StartRecording(dir.to_path_buf())));
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let mut during = Some(during);
    while Instant::now() < end {
        while tel.window.pop().is_ok() {}
        if let Some(f) = during.take() {
            std::thread::sleep(Duration::from_millis(300));
            f();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(tel.send(TelemetryCommand::StopRecording));
    // The loop keeps running: the stop must not wait for it.
    let wait = Instant::now() + Duration::from_secs(10);
    while !matches!(tel.status().recording, RecordingState::Done { .. }) {
        assert!(
            Instant::now() < wait,
            "recording did not stop: {:?}",
            tel.status().recording
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let st = tel.status();
    rt.shutdown();
    tel.shutdown();
    let (rrd, csv) = (
        dir.join("contourlab-001.rrd"),
        dir.join("contourlab-001.csv"),
    );
    (dir, rrd, csv, st)
}

fn assert_complete(rrd: &Path, csv_path: &Path, st: &telemetry::TelemetryStatus) {
    let ticks = st.recording.ticks();
    assert_eq!(st.recording.gaps(), 0, "gaps in the tick sequence");
    assert!(ticks > 1000, "only {ticks} ticks");
    let (_, rows) = csv_rows(csv_path);
    assert_eq!(rows.len() as u64, ticks, "CSV rows");
    for w in rows.windows(2) {
        let dt = w[1][0] - w[0][0];
        assert!(
            (dt - 1e-3).abs() < 1e-9,
            "CSV ticks not consecutive: {} -> {}",
            w[0][0],
            w[1][0]
        );
    }
    let series = rrd_series(rrd, "plots/velocity/tangent");
    assert_eq!(series.len() as u64, ticks, ".rrd rows");
    for w in series.windows(2) {
        assert!(
            (w[1].0 - w[0].0 - 1_000_000).abs() <= 1,
            ".rrd ticks not consecutive"
        );
    }
}

#[test]
fn the_recording_has_every_tick_when_the_viewer_is_absent() {
    // Nothing listens on port 9 of the loopback (discard): the viewer never answers.
    let (_dir, rrd, csv_path, st) = record_live(
        "absent",
        ViewerTarget::Connect("rerun+http://127.0.0.1:9/proxy".into()),
        2.0,
        || {},
    );
    assert!(!st.connected);
    assert!(st.live_drops > 0, "live drops not counted");
    assert_complete(&rrd, &csv_path, &st);
}

#[test]
fn the_recording_has_every_tick_when_the_viewer_dies_mid_run() {
    // A "viewer" that accepts connections and then goes away.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    listener.set_nonblocking(true).expect("nonblocking");
    let (_dir, rrd, csv_path, st) = record_live(
        "killed",
        ViewerTarget::Connect(format!("rerun+http://127.0.0.1:{port}/proxy")),
        2.0,
        move || {
            let _ = listener.accept();
            drop(listener); // killed
        },
    );
    assert_complete(&rrd, &csv_path, &st);
}

#[test]
fn bad_folders_and_existing_files_are_refused() {
    let dir = temp_dir("bad");
    let existing = dir.join("x.rrd");
    std::fs::write(&existing, b"keep me").expect("write");
    let e = file_stream(&existing, "t").expect_err("refused");
    assert!(matches!(e, RecordError::Exists { .. }), "{e}");
    let text = sim::report(&e);
    assert!(text.contains("x.rrd") && text.contains("exists"), "{text}");
    assert_eq!(
        std::fs::read(&existing).expect("read"),
        b"keep me",
        "existing file touched"
    );
    let e = file_stream(&dir.join("no/such/folder/y.rrd"), "t").expect_err("refused");
    let text = sim::report(&e);
    assert!(
        text.contains("y.rrd") && text.contains("cannot create"),
        "{text}"
    );
    // Through the telemetry thread: an error notice and a failed state, and the loop goes on.
    let setup = setup(1);
    let (wp, plant, params) = ((*setup.workpiece).clone(), setup.rig, setup.params);
    let mut rt = spawn_loop(RtConfig {
        autostart: true,
        realtime: false,
        ..RtConfig::new(setup)
    })
    .expect("loop");
    let (samples, events) = rt.take_streams();
    let mut tel = telemetry::spawn(samples, events, wp, plant, params, ViewerTarget::None, 50.0)
        .expect("telemetry");
    tel.send(TelemetryCommand::StartRecording(dir.join("missing")));
    let wait = Instant::now() + Duration::from_secs(5);
    let notice = loop {
        if let Some(n) = tel.take_notices().into_iter().next() {
            break n;
        }
        assert!(Instant::now() < wait, "no error reported");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(notice.level, telemetry::NoticeLevel::Error);
    assert!(
        notice.text.contains("missing") && notice.text.contains("not a folder"),
        "{notice:?}"
    );
    assert!(matches!(
        tel.status().recording,
        RecordingState::Failed { paths: None, .. }
    ));
    std::thread::sleep(Duration::from_millis(200));
    while tel.window.pop().is_ok() {}
    assert!(tel.status().recording.active().is_none());
    assert!(rt.is_running(), "the loop stopped");
    rt.shutdown();
    tel.shutdown();
}

/// A parameter set (old → new) reaches the recording as its `params` event at the tick it
/// takes effect, not at the time it was typed or at t = 0: as text in the `.rrd` at that tick's
/// simulated time, and as a line of the recording's events file with that tick.
#[test]
fn parameter_edits_are_recorded_at_the_tick_they_take_effect() {
    let dir = temp_dir("edits");
    let setup = setup(1);
    let (wp, plant, mut params) = ((*setup.workpiece).clone(), setup.rig, setup.params);
    let mut rt = spawn_loop(RtConfig {
        autostart: true,
        realtime: false,
        time_scale: 10.0,
        ..RtConfig::new(setup)
    })
    .expect("loop");
    let (samples, events) = rt.take_streams();
    let mut tel = telemetry::spawn(samples, events, wp, plant, params, ViewerTarget::None, 50.0)
        .expect("telemetry");
    assert!(tel.send(TelemetryCommand::StartRecording(dir.to_path_buf())));
    let mut took_effect = None;
    let mut sent = false;
    let end = Instant::now() + Duration::from_secs(20);
    while took_effect.is_none() {
        assert!(Instant::now() < end, "the set never took effect");
        while let Ok(s) = tel.window.pop() {
            if !sent && s.tel.time_s > 2.0 {
                params.velocity.k_v = 13.5;
                assert!(rt.send(contourlab::rt::Command::Apply { version: 1, params }));
                sent = true;
            }
            if s.params_version == 1 && took_effect.is_none() {
                took_effect = Some((s.tick, s.tel.time_s));
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    assert!(tel.send(TelemetryCommand::StopRecording));
    let wait = Instant::now() + Duration::from_secs(10);
    while !matches!(tel.status().recording, RecordingState::Done { .. }) {
        assert!(Instant::now() < wait, "recording did not stop");
        std::thread::sleep(Duration::from_millis(10));
    }
    // A second recording begins with the set its `params` event put in force.
    assert!(tel.send(TelemetryCommand::StartRecording(dir.to_path_buf())));
    let wait = Instant::now() + Duration::from_secs(10);
    while !tel
        .status()
        .recording
        .active()
        .is_some_and(|p| p.rrd.ends_with("contourlab-002.rrd"))
    {
        assert!(Instant::now() < wait, "second recording did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(tel.send(TelemetryCommand::StopRecording));
    let wait = Instant::now() + Duration::from_secs(10);
    while !matches!(tel.status().recording, RecordingState::Done { .. }) {
        assert!(Instant::now() < wait, "second recording did not stop");
        std::thread::sleep(Duration::from_millis(10));
    }
    rt.shutdown();
    tel.shutdown();
    let set = |n: u32| {
        RunConfig::load(&dir.join(format!("contourlab-{n:03}.params.toml")))
            .expect("the recording's parameter file")
            .params
    };
    assert_eq!(set(1).velocity.k_v, 10.0);
    assert_eq!(
        set(2),
        params,
        "the set in force when the second recording began"
    );
    let events = rrd_events(&dir.join("contourlab-001.rrd"));
    let edit: Vec<_> = events
        .iter()
        .filter(|(_, text)| text == "parameter set 1 in force: K_v: 10 -> 13.5 1/s")
        .collect();
    assert_eq!(edit.len(), 1, "{events:?}");
    let (tick, time_s) = took_effect.expect("applied");
    let lines = std::fs::read_to_string(dir.join("contourlab-001.events.jsonl")).expect("events");
    let params: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .filter(|v: &serde_json::Value| v["kind"] == "params")
        .collect();
    assert_eq!(params.len(), 1, "{lines}");
    assert_eq!(params[0]["tick"], tick);
    assert_eq!(params[0]["changes"][0]["key"], "velocity.k_v");
    assert_eq!(params[0]["changes"][0]["new"], 13.5);
    let at_ns = (time_s * 1e9).round() as i64;
    assert!(
        (edit[0].0 - at_ns).abs() <= 1,
        "edit logged at {} ns, the set took effect at {at_ns} ns",
        edit[0].0
    );
    assert!(
        events.iter().any(|(_, t)| t == "phase: approach"),
        "{events:?}"
    );
}

/// The CSV's disk fills mid-run: the run goes on to its end, the error names the CSV, the CSV
/// keeps whole rows (as many as the recording reports), and the `.rrd` beside it is complete
/// up to the failure: rerun's decoder reads every tick the recording took.
#[test]
fn a_full_disk_under_the_csv_leaves_both_files_readable() {
    let dir = temp_dir("full-disk");
    let rrd = dir.join("run.rrd");
    let setup = setup(2);
    let disk = sim::sink::SmallDisk::new(500_000);
    let sink = Tee(
        RrdSink::create(
            &rrd,
            "test",
            &setup.workpiece,
            &setup.rig,
            &setup.params,
            50.0,
        )
        .expect("rrd"),
        CsvSink::new(disk, Path::new("/small/run.csv")).expect("csv"),
    );
    let mut recording = Recording::new(sink);
    let mut took = 0u64;
    let res = setup.run(
        10.0,
        || false,
        |s, e| took += u64::from(recording.push(s, e)),
    );
    assert_eq!(res.ticks, 10_000, "the run stopped with the disk");
    assert!(took < res.ticks, "the disk never filled");
    let (result, sink) = recording.finish_into_sink();
    let (e, kept) = result.expect_err("a full disk");
    let text = sim::report(&e);
    assert!(
        text.starts_with("/small/run.csv: write failed: No space left"),
        "{text}"
    );
    let csv = String::from_utf8(sink.1.into_inner().data().to_vec()).expect("utf-8");
    assert!(csv.ends_with('\n'));
    assert_eq!(
        csv.lines().count() as u64 - 1,
        kept.ticks,
        "rows in the CSV"
    );
    assert!(
        kept.ticks <= took && kept.ticks > 1000,
        "{kept:?} of {took}"
    );
    let rows = rrd_series(&rrd, "plots/force/normal");
    // The .rrd takes each tick before the CSV does: it also holds the tick whose CSV write
    // failed.
    assert_eq!(rows.len() as u64, took + 1, "ticks in the .rrd");
}

/// `rerun rrd verify` on `path`, where rerun's command line is installed
/// (`pip install rerun-sdk==0.36.3`); `None` where it is not.
fn rerun_verify(path: &Path) -> Option<std::process::Output> {
    std::process::Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(path)
        .output()
        .ok()
}

/// What a full disk must leave of an `.rrd`: a file that decodes to its end and whose footer
/// indexes every chunk it holds (what `rerun rrd verify` checks, and runs here where it is
/// installed), with every tick the recording took (`ticks_before`: the ticks it took, or the
/// CSV beside it holds, which may be one more: the tick it was taking when it stopped). The
/// data on its way when the disk fills must fit the slack the file keeps reserved: where it
/// does not, whole chunks of a series are refused, thousands of ticks (before the slack was
/// kept ahead of the file's end, 4,824 here and 12,801 in CI).
fn assert_complete_up_to(rrd: &Path, ticks_before: u64) {
    let index = footer_index(rrd).expect("the .rrd reads");
    assert!(
        index.manifests > 0 && index.indexed == index.chunks,
        "{}: {index:?}",
        rrd.display()
    );
    if let Some(out) = rerun_verify(rrd) {
        assert!(
            out.status.success(),
            "rerun rrd verify {}: {}",
            rrd.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let rows = rrd_series(rrd, "plots/force/normal").len() as u64;
    assert!(
        rows + 1 >= ticks_before,
        "{}: {rows} ticks of the {ticks_before} before the failure",
        rrd.display()
    );
}

/// The `.rrd`'s disk fills (a disk of 40 MB, injected: `SmallVolume`), shared with the CSV or
/// its own: the error names the file that ran out of room, and the `.rrd` ends with its footer,
/// holding every tick the recording took ([`assert_complete_up_to`]); the
/// room it had reserved past its end is given back.
#[test]
fn a_full_disk_under_the_rrd_leaves_it_complete_up_to_the_failure() {
    for shared in [true, false] {
        let dir = temp_dir(if shared { "full-shared" } else { "full-rrd" });
        let (rrd, csv) = (dir.join("run.rrd"), dir.join("run.csv"));
        let volume = SmallVolume::new(40 << 20);
        let setup = setup(2);
        let rrd_sink = RrdSink::create_on(
            volume.file(&rrd).expect("rrd file"),
            &rrd,
            "test",
            &setup.workpiece,
            &setup.rig,
            &setup.params,
            50.0,
        )
        .expect("rrd");
        // The CSV on the same disk, or on one of its own with room to spare.
        let csv_volume = if shared {
            volume.clone()
        } else {
            SmallVolume::new(1 << 30)
        };
        let csv_sink = CsvSink::new(csv_volume.file(&csv).expect("csv file"), &csv).expect("csv");
        let mut recording = Recording::new(Tee(rrd_sink, csv_sink));
        let mut took = 0u64;
        let res = setup.run(
            90.0,
            || false,
            |s, e| took += u64::from(recording.push(s, e)),
        );
        assert!(took < res.ticks, "the disk never filled");
        let (result, _) = recording.finish_into_sink();
        let (e, _) = result.expect_err("a full disk");
        let text = sim::report(&e);
        assert!(text.contains("No space left on device"), "{text}");
        if !shared {
            assert!(text.starts_with(&rrd.display().to_string()), "{text}");
        }
        assert_complete_up_to(&rrd, took);
        let on_disk = std::fs::metadata(&rrd).expect("rrd").len();
        let mut held = on_disk;
        if shared {
            held += std::fs::metadata(&csv).expect("csv").len();
        }
        assert_eq!(volume.free(), (40 << 20) - held, "room not given back");
    }
}

/// The same on a real disk that fills: a tmpfs of 40 MB under the `.rrd` and the CSV of
/// `contourlab run`, where this test may mount one (as root; elsewhere it says so and the
/// injected disk's test above stands for it).
#[test]
fn a_full_tmpfs_under_run_leaves_an_rrd_complete_up_to_the_failure() {
    let dir = temp_dir("tmpfs");
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=40m", "tmpfs"])
        .arg(&*dir)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("cannot mount a tmpfs here: the injected disk's test stands for this one");
        return;
    }
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(self.0).status();
        }
    }
    let _unmount = Unmount(&dir);
    let (rrd, csv) = (dir.join("r.rrd"), dir.join("r.csv"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args(["run", "--duration", "120", "--save"])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .output()
        .expect("contourlab run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    let csv_rows = std::fs::read_to_string(&csv).expect("csv").lines().count() as u64 - 1;
    assert_complete_up_to(&rrd, csv_rows);
}

/// A recording with an extra format (the window's "record also as"): the MCAP and the Parquet
/// file hold every tick the CSV holds, with the same values, read back with the formats' own
/// readers (the crates'; CI also opens them with PyPI's in `.ci/readers-check`).
#[test]
fn a_live_recording_also_writes_mcap_and_parquet_with_every_tick() {
    use contourlab::formats::ExtraFormat;
    let dir = temp_dir("extra-formats");
    let setup = setup(1);
    let (wp, plant, params) = ((*setup.workpiece).clone(), setup.rig, setup.params);
    let mut rt = spawn_loop(RtConfig {
        autostart: true,
        realtime: false,
        // 2x: the test profile builds zstd unoptimised (the release build optimises it), and
        // an MCAP writer at 10x would lag behind the loop here.
        time_scale: 2.0,
        ..RtConfig::new(setup)
    })
    .expect("loop");
    let (samples, events) = rt.take_streams();
    let mut tel = telemetry::spawn(samples, events, wp, plant, params, ViewerTarget::None, 50.0)
        .expect("telemetry");
    for (n, format) in [(1, ExtraFormat::Parquet), (2, ExtraFormat::Mcap)] {
        assert!(tel.send(TelemetryCommand::SetRecordFormat(Some(format))));
        assert!(tel.send(TelemetryCommand::StartRecording(dir.to_path_buf())));
        let name = format!("contourlab-{n:03}.rrd");
        let wait = Instant::now() + Duration::from_secs(10);
        while !tel
            .status()
            .recording
            .active()
            .is_some_and(|p| p.rrd.ends_with(&name))
        {
            assert!(
                Instant::now() < wait,
                "recording {n} did not start: {:?}",
                tel.status().recording
            );
            while tel.window.pop().is_ok() {}
            std::thread::sleep(Duration::from_millis(10));
        }
        let until = Instant::now() + Duration::from_millis(400);
        while Instant::now() < until {
            while tel.window.pop().is_ok() {}
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(tel.send(TelemetryCommand::StopRecording));
        let wait = Instant::now() + Duration::from_secs(10);
        while !matches!(&tel.status().recording, RecordingState::Done { paths, .. } if paths.rrd.ends_with(&name))
        {
            assert!(Instant::now() < wait, "recording {n} did not stop");
            while tel.window.pop().is_ok() {}
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    rt.shutdown();
    tel.shutdown();
    // Parquet: every CSV row, every column, the same numbers.
    let (header, rows) = csv_rows(&dir.join("contourlab-001.csv"));
    assert!(rows.len() > 100, "{} rows", rows.len());
    let file = std::fs::File::open(dir.join("contourlab-001.parquet")).expect("parquet file");
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .expect("a parquet file")
        .build()
        .expect("reader");
    let mut got: Vec<Vec<f64>> = Vec::new();
    for batch in reader {
        let batch = batch.expect("a batch");
        for r in 0..batch.num_rows() {
            got.push(
                (0..batch.num_columns())
                    .map(|c| {
                        batch
                            .column(c)
                            .as_any()
                            .downcast_ref::<arrow_array::Float64Array>()
                            .expect("doubles")
                            .value(r)
                    })
                    .collect(),
            );
        }
    }
    assert_eq!(got.len(), rows.len());
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    for (g, w) in got.iter().zip(&rows) {
        assert!(g.iter().zip(w).all(|(a, b)| same(*a, *b)), "{header}");
    }
    // MCAP: a tick message per CSV row.
    let (_, rows2) = csv_rows(&dir.join("contourlab-002.csv"));
    let bytes = std::fs::read(dir.join("contourlab-002.mcap")).expect("mcap file");
    let ticks = mcap::MessageStream::new(&bytes)
        .expect("an mcap file")
        .filter(|m| {
            m.as_ref()
                .is_ok_and(|m| m.channel.topic == "/contourlab/tick")
        })
        .count();
    assert_eq!(ticks, rows2.len());
}
