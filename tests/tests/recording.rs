//! Recordings hold every tick, none missing, none repeated, with the run's values, whatever the
//! live viewer does; bad paths and existing files are refused with a clear error.

use contourlab::record::{RerunLogger, check_new_file, file_stream};
use contourlab::rt::{RtConfig, spawn as spawn_loop};
use contourlab::telemetry::{self, TelemetryCommand, ViewerTarget};
use contourlab::{RunConfig, csv, run};
use contourlab_tests::{csv_rows, rrd_series};
use sim::{PlantParams, Workpiece};
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("contourlab-rec-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn a_headless_recording_reads_back_with_every_tick_and_value() {
    let dir = temp_dir("headless");
    let (rrd, csv_path) = (dir.join("run.rrd"), dir.join("run.csv"));
    let wp = Workpiece::thesis();
    let plant = PlantParams::default();
    let params = RunConfig::preset("table-3.2-p-dob")
        .expect("preset")
        .params_for(&wp);
    let mut logger = RerunLogger::new(file_stream(&rrd, "test").expect("rrd"), &wp, &plant, 50.0)
        .expect("logger");
    let mut out = std::io::BufWriter::new(std::fs::File::create(&csv_path).expect("csv"));
    writeln!(out, "{}", csv::header()).expect("header");
    let mut normal = Vec::new();
    let mut tick = 0u64;
    let res = run(&params, plant, &wp, 20.0, 3, |t, truth| {
        logger.push(tick, t, truth).expect("log");
        csv::write_row(&mut out, t, truth).expect("row");
        normal.push(t.force_normal_n);
        tick += 1;
    });
    logger.finish().expect("finish");
    out.flush().expect("flush");
    drop(logger);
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

/// Runs the loop and the telemetry thread with a live target, records for about `secs` of
/// wall time at 10x, stops, and returns the files.
fn record_live(
    name: &str,
    viewer: ViewerTarget,
    secs: f64,
    during: impl FnOnce(),
) -> (PathBuf, PathBuf, telemetry::TelemetryStatus) {
    let dir = temp_dir(name);
    let wp = Workpiece::thesis();
    let params = RunConfig::preset("table-3.2-p-dob")
        .expect("preset")
        .params_for(&wp);
    let cfg = RtConfig {
        autostart: true,
        realtime: false,
        time_scale: 10.0,
        ..RtConfig::new(params, PlantParams::default(), wp.clone())
    };
    let mut rt = spawn_loop(cfg).expect("loop");
    let (_, placeholder) = rtrb_placeholder();
    let samples = std::mem::replace(&mut rt.samples, placeholder);
    let mut tel =
        telemetry::spawn(samples, wp, PlantParams::default(), viewer, 50.0).expect("telemetry");
    assert!(tel.send(TelemetryCommand::StartRecording(dir.clone())));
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
    while tel.status().recording.is_some() || tel.status().recorded_ticks == 0 {
        assert!(Instant::now() < wait, "recording did not stop");
        std::thread::sleep(Duration::from_millis(10));
    }
    let st = tel.status();
    rt.shutdown();
    tel.shutdown();
    (
        dir.join("contourlab-001.rrd"),
        dir.join("contourlab-001.csv"),
        st,
    )
}

fn rtrb_placeholder() -> (
    rtrb::Producer<contourlab::rt::Sample>,
    rtrb::Consumer<contourlab::rt::Sample>,
) {
    rtrb::RingBuffer::new(1)
}

fn assert_complete(
    rrd: &std::path::Path,
    csv_path: &std::path::Path,
    st: &telemetry::TelemetryStatus,
) {
    assert_eq!(st.recording_gaps, 0, "gaps in the tick sequence");
    assert!(st.recorded_ticks > 1000, "only {} ticks", st.recorded_ticks);
    let (_, rows) = csv_rows(csv_path);
    assert_eq!(rows.len() as u64, st.recorded_ticks, "CSV rows");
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
    assert_eq!(series.len() as u64, st.recorded_ticks, ".rrd rows");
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
    let (rrd, csv_path, st) = record_live(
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
    let (rrd, csv_path, st) = record_live(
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
    let e = check_new_file(&existing).unwrap_err();
    assert!(e.contains("x.rrd") && e.contains("exists"), "{e}");
    assert_eq!(
        std::fs::read(&existing).expect("read"),
        b"keep me",
        "existing file touched"
    );
    let e = check_new_file(&dir.join("no/such/folder/y.rrd")).unwrap_err();
    assert!(e.contains("y.rrd") && e.contains("cannot create"), "{e}");
    assert!(file_stream(&existing, "t").is_err());
    // Through the telemetry thread: an error message, and the loop goes on.
    let wp = Workpiece::thesis();
    let params = RunConfig::preset("table-3.2-p-dob")
        .expect("preset")
        .params_for(&wp);
    let mut rt = spawn_loop(RtConfig {
        autostart: true,
        realtime: false,
        ..RtConfig::new(params, PlantParams::default(), wp.clone())
    })
    .expect("loop");
    let samples = std::mem::replace(&mut rt.samples, rtrb_placeholder().1);
    let mut tel = telemetry::spawn(
        samples,
        wp,
        PlantParams::default(),
        ViewerTarget::None,
        50.0,
    )
    .expect("telemetry");
    tel.send(TelemetryCommand::StartRecording(dir.join("missing")));
    let wait = Instant::now() + Duration::from_secs(5);
    let msg = loop {
        if let Some(m) = tel.status().message {
            break m;
        }
        assert!(Instant::now() < wait, "no error reported");
        std::thread::sleep(Duration::from_millis(10));
    };
    let e = msg.unwrap_err();
    assert!(e.contains("missing") && e.contains("not a folder"), "{e}");
    let before = tel.status();
    std::thread::sleep(Duration::from_millis(200));
    while tel.window.pop().is_ok() {}
    assert!(tel.status().recording.is_none() && before.recording.is_none());
    assert!(rt.is_running(), "the loop stopped");
    rt.shutdown();
    tel.shutdown();
}
