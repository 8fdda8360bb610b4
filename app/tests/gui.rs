//! The workbench driven through its UI with egui_kittest, the 1 kHz loop running behind it.

use contourlab::gui::Workbench;
use contourlab::telemetry::NoticeLevel;
use control::Phase;
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sim::{PlantParams, RunConfig, RunSetup, Workpiece};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn bench() -> Workbench {
    let cfg = RunConfig::preset("table-3.2-p-dob").expect("preset");
    let wp = Arc::new(Workpiece::thesis().expect("workpiece").clone());
    Workbench::with(cfg, PlantParams::shipped().expect("rig"), wp, false).expect("loop starts")
}

fn harness(b: Workbench) -> Harness<'static, Workbench> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(
            |ui, b: &mut Workbench| {
                b.poll();
                b.ui(ui);
            },
            b,
        )
}

/// Steps the UI (real time passes for the loop) until `done` holds, at most 15 s.
fn step_until(h: &mut Harness<'static, Workbench>, what: &str, done: impl Fn(&Workbench) -> bool) {
    step_until_for(h, 15, what, done);
}

fn type_into(h: &mut Harness<'static, Workbench>, label: &str, text: &str) {
    h.get_by_role_and_label(Role::TextInput, label).focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_role_and_label(Role::TextInput, label)
        .type_text(text);
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
}

#[test]
fn k_v_typed_in_the_panel_reaches_the_controller_whole() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    type_into(&mut h, "K_v", "13.5");
    assert_eq!(h.state().params.edited.velocity.k_v, 13.5);
    assert!(h.state().params.sent_version >= 1);
    step_until(&mut h, "the set in force", |b| !b.params.pending());
    let b = h.state();
    assert_eq!(b.params.applied.velocity.k_v, 13.5);
    assert_eq!(b.params.applied_version, b.params.sent_version);
    // The rest of the set is the one that was on the panel, whole.
    assert_eq!(b.params.applied, b.params.edited);
    assert!(
        b.run
            .last
            .is_some_and(|s| s.params_version == b.params.sent_version)
    );
    // The other fields, through the same path.
    for (label, text, get) in [
        (
            "f_c",
            "12",
            (|b: &Workbench| b.params.applied.force.f_c_n) as fn(&Workbench) -> f64,
        ),
        ("g_DOB", "150", |b| b.params.applied.velocity.g_dob_rad_s),
        ("K_theta", "0.01", |b| b.params.applied.estimation.k_theta),
        ("v_c", "5", |b| b.params.applied.velocity.v_c_mm_s),
    ] {
        type_into(&mut h, label, text);
        step_until(&mut h, label, |b| !b.params.pending());
        assert_eq!(get(h.state()), text.parse::<f64>().unwrap(), "{label}");
    }
    assert!(
        h.state().params.differences().len() >= 5,
        "{:?}",
        h.state().params.differences()
    );
}

#[test]
fn a_refused_value_says_why_and_changes_nothing() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let before = (h.state().params.edited, h.state().params.sent_version);
    for bad in ["NaN", "ten", "-4", "1e9"] {
        type_into(&mut h, "K_v", bad);
        assert_eq!(
            (h.state().params.edited, h.state().params.sent_version),
            before,
            "{bad} was applied"
        );
        assert!(
            h.query_by_label_contains("refused:").is_some(),
            "no reason shown for {bad}"
        );
    }
    assert!(
        h.query_by_label_contains("NaN").is_some()
            || h.query_by_label_contains("outside").is_some()
    );
}

#[test]
fn start_stop_and_reset_buttons_drive_the_run() {
    let mut h = harness(bench());
    step_until(&mut h, "idle", |b| {
        b.run.last.is_some_and(|s| s.tel.phase == Phase::Idle)
    });
    h.get_by_label("Start").click();
    step_until(&mut h, "the sequence to start", |b| {
        b.run.last.is_some_and(|s| s.tel.phase != Phase::Idle)
    });
    h.get_by_label("Stop").click();
    step_until(&mut h, "stopped", |b| {
        b.run.last.is_some_and(|s| s.tel.phase == Phase::Stopped)
    });
    assert!(
        h.query_by_label_contains("STOPPED (user_stop): stopped by operator")
            .is_some()
    );
    h.get_by_label("Reset").click();
    step_until(&mut h, "idle again", |b| {
        b.run
            .last
            .is_some_and(|s| s.tel.phase == Phase::Idle && s.tel.stop.is_none())
    });
    h.get_by_label("Start").click();
    step_until(&mut h, "restart", |b| {
        b.run.last.is_some_and(|s| s.tel.phase != Phase::Idle)
    });
    h.get_by_label("EMERGENCY STOP").click();
    step_until(&mut h, "emergency stop", |b| {
        b.run.last.is_some_and(|s| {
            s.tel
                .stop
                .is_some_and(|x| x.to_string().contains("emergency"))
                && s.tel.command.u == [0.0, 0.0]
        })
    });
}

#[test]
fn a_bad_parameter_file_shows_its_error_and_changes_nothing() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("foreign.toml");
    std::fs::write(&bad, "[velocity]\nk_v = 10.0\nspeed = 3.0\n").unwrap();
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let before = (
        h.state().params.edited,
        h.state().params.sent_version,
        h.state().params.loaded.clone(),
    );
    type_into(&mut h, "file", bad.to_str().unwrap());
    h.get_by_label("Load").click();
    h.step();
    h.step();
    let b = h.state();
    assert_eq!(
        (
            b.params.edited,
            b.params.sent_version,
            b.params.loaded.clone()
        ),
        before
    );
    let msg = match &b.params.file_message {
        Some(m) if m.level == NoticeLevel::Error => m.text.clone(),
        other => panic!("no error shown: {other:?}"),
    };
    assert!(
        msg.contains("foreign.toml") && msg.contains("speed") && msg.contains("line 3"),
        "{msg}"
    );
    assert!(h.query_by_label_contains("error: ").is_some());
    // A good file saved from the panel loads back.
    let good = dir.join("saved.toml");
    let _ = std::fs::remove_file(&good);
    type_into(&mut h, "K_v", "11");
    type_into(&mut h, "file", good.to_str().unwrap());
    h.get_by_label("Save").click();
    h.step();
    h.get_by_label("Load").click();
    h.step();
    assert!(
        h.state()
            .params
            .file_message
            .as_ref()
            .is_some_and(|m| m.level == NoticeLevel::Info),
        "{:?}",
        h.state().params.file_message
    );
    assert_eq!(h.state().params.edited.velocity.k_v, 11.0);
}

#[test]
fn record_and_stop_recording_write_complete_files() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-rec-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut h = harness(bench());
    h.get_by_label("Start").click();
    step_until(&mut h, "running", |b| {
        b.run.last.is_some_and(|s| s.tel.phase != Phase::Idle)
    });
    type_into(&mut h, "record to folder", dir.to_str().unwrap());
    h.get_by_label("Record").click();
    step_until(&mut h, "recording", |b| {
        b.link.streaming.recording.active().is_some()
    });
    std::thread::sleep(Duration::from_millis(500));
    h.get_by_label("Stop recording").click();
    step_until(&mut h, "stopped recording", |b| {
        b.link.streaming.recording.active().is_none() && b.link.streaming.recording.ticks() > 100
    });
    let ticks = h.state().link.streaming.recording.ticks();
    assert_eq!(h.state().link.streaming.recording.gaps(), 0);
    assert!(h.query_all_by_label_contains("recorded ").next().is_some());
    let csv = std::fs::read_to_string(dir.join("contourlab-001.csv")).unwrap();
    assert_eq!(
        csv.lines().count() as u64,
        ticks + 1,
        "CSV rows (plus header)"
    );
    assert!(dir.join("contourlab-001.rrd").metadata().unwrap().len() > 0);
    // The set in force when the recording began, as a parameter file beside it.
    let set = RunConfig::load(&dir.join("contourlab-001.params.toml")).expect("params file");
    assert_eq!(set.params, h.state().params.applied);
    // The recording opens in the window as the previous run, lined up by its own time.
    let csv_path = dir.join("contourlab-001.csv");
    type_into(&mut h, "recording", csv_path.to_str().unwrap());
    click(&mut h, "Open as previous run");
    h.step();
    {
        let b = h.state();
        let prev = b
            .run
            .previous
            .as_ref()
            .expect("the recording as the previous run");
        assert_eq!(
            prev.history.len() as u64,
            ticks,
            "every tick of the recording"
        );
        assert_eq!(prev.params, Some(set.params));
        assert_eq!(b.params.reference, set.params);
        assert!(prev.label.contains("contourlab-001.csv"), "{}", prev.label);
        // Its first row is the first tick recorded, at its own time.
        let first: Vec<f64> = csv
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(prev.history.rows_in(first[0], first[0]).next().is_some());
    }
    // The .rrd of the same recording opens as the same run: every tick, the same values.
    let values = |b: &Workbench| -> Vec<_> {
        let prev = b.run.previous.as_ref().expect("a previous run");
        prev.history
            .rows_in(f64::MIN, f64::MAX)
            .map(|r| r.values)
            .collect()
    };
    let from_csv = values(h.state());
    type_into(
        &mut h,
        "recording",
        dir.join("contourlab-001.rrd").to_str().unwrap(),
    );
    click(&mut h, "Open as previous run");
    h.step();
    let prev = h
        .state()
        .run
        .previous
        .as_ref()
        .expect("the .rrd as the previous run");
    assert!(prev.label.contains("contourlab-001.rrd"), "{}", prev.label);
    assert_eq!(prev.params, Some(set.params));
    let from_rrd = values(h.state());
    assert_eq!(from_rrd.len(), from_csv.len());
    assert!(from_rrd == from_csv, "the .rrd's values are the CSV's");
    // A second recording goes to a new file, never over the first.
    h.get_by_label("Record").click();
    step_until(&mut h, "second recording", |b| {
        b.link
            .streaming
            .recording
            .active()
            .is_some_and(|p| p.rrd.ends_with("contourlab-002.rrd"))
    });
    // The files were checked above: the folder goes (some 25 MB a run).
    drop(h);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A loaded value beyond its slider's range (K_v 1000; slider 0-500, accepted 0-10000)
/// survives frames of the panel untouched: the slider never changes a value the user did not
/// touch, and the loop receives 1000.
#[test]
fn a_loaded_value_beyond_the_slider_range_reaches_the_loop_unchanged() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-kv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("kv1000.toml");
    std::fs::write(
        &file,
        "[preset]\nlabel = \"stiff\"\n[velocity]\nk_v = 1000.0\nk_i = 5000.0\n",
    )
    .unwrap();
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    type_into(&mut h, "file", file.to_str().unwrap());
    h.get_by_label("Load").click();
    h.step();
    step_until(&mut h, "the loaded set in force", |b| !b.params.pending());
    let loaded_version = h.state().params.sent_version;
    for _ in 0..30 {
        h.step();
    }
    let b = h.state();
    assert_eq!(
        b.params.sent_version, loaded_version,
        "a frame sent another set"
    );
    assert_eq!(
        b.params.edited.velocity.k_v, 1000.0,
        "the panel changed K_v"
    );
    assert_eq!(b.params.applied.velocity.k_v, 1000.0);
    assert_eq!(b.params.applied.velocity.k_i, 5000.0);
    assert!(!b.params.pending(), "a frame sent another set");
    let version = b.params.sent_version;
    assert!(b.run.last.is_some_and(|s| s.params_version == version));
}

/// Steps the UI until `done` holds, at most `secs` seconds.
fn step_until_for(
    h: &mut Harness<'static, Workbench>,
    secs: u64,
    what: &str,
    done: impl Fn(&Workbench) -> bool,
) {
    let end = Instant::now() + Duration::from_secs(secs);
    while Instant::now() < end {
        h.step();
        if done(h.state()) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!(
        "timed out waiting for {what}; streaming {:?}; events {:?}",
        h.state().link.streaming,
        h.state().log.iter().rev().take(5).collect::<Vec<_>>()
    );
}

/// Scrolls the right panel until the widget is in view (the scroll is animated).
fn scroll_to(h: &mut Harness<'static, Workbench>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    for _ in 0..20 {
        h.step();
    }
}

/// Set through the accessibility action a screen reader would use (the field scrolled into
/// view first).
fn set_number(h: &mut Harness<'static, Workbench>, label: &str, value: f64) {
    scroll_to(h, label);
    h.get_by_label(label).set_value_accesskit(value);
    h.step();
}

fn click(h: &mut Harness<'static, Workbench>, label: &str) {
    scroll_to(h, label);
    h.get_by_label(label).click();
    h.step();
}

#[test]
fn the_sweep_panel_runs_shows_progress_and_applies_the_best_value() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    set_number(&mut h, "sweep from", 4.0);
    set_number(&mut h, "sweep to", 40.0);
    set_number(&mut h, "sweep values", 4.0);
    set_number(&mut h, "sweep duration", 150.0);
    scroll_to(&mut h, "sweep seeds");
    type_into(&mut h, "sweep seeds", "1,2");
    {
        let p = &h.state().sweep;
        assert_eq!((p.from, p.to, p.count, p.duration_s), (4.0, 40.0, 4, 150.0));
        assert_eq!(p.seeds, "1,2");
    }
    click(&mut h, "Run sweep");
    assert!(h.state().sweep.task.is_some(), "no sweep started");
    // The frame after the click draws the progress (8 runs of 150 s take far longer).
    h.step();
    assert!(
        h.query_by_label_contains("running: ").is_some(),
        "no progress shown"
    );
    assert!(h.query_by_label("Cancel sweep").is_some());
    step_until_for(&mut h, 60, "the sweep to end", |b| b.sweep.result.is_some());
    let (values, chosen) = {
        let p = &h.state().sweep;
        let (sweep, result) = p.result.as_ref().expect("result");
        assert_eq!(result.runs.len(), 8);
        assert!(!result.cancelled);
        // The runs are the headless runs from the panel's set.
        let r = &result.runs[7];
        let mut alone = sweep.base.with_params(sweep.params_at(3));
        alone.seed = r.seed;
        assert_eq!(alone.run(150.0, || false, |_, _| {}).metrics, r.metrics);
        let curve = p.curve();
        assert_eq!(curve.len(), 4);
        let best = curve
            .iter()
            .min_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
            .expect("a point")
            .0;
        let chosen = sweep.points()[p.chosen.expect("a value chosen")][0];
        assert_eq!(chosen, best, "the chosen value is not the lowest mean");
        (curve.iter().map(|c| c.0).collect::<Vec<_>>(), chosen)
    };
    assert_eq!(values, [4.0, 16.0, 28.0, 40.0]);
    assert!(h.query_by_label("Run sweep").is_some());
    click(&mut h, "Apply");
    assert_eq!(h.state().params.edited.velocity.k_v, chosen);
    step_until(&mut h, "the swept value in force", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == chosen
    });
    assert!(
        h.state()
            .log
            .iter()
            .any(|e| e.text.contains(&format!("sweep: applied K_v = {chosen}"))),
        "no event for the applied value"
    );
}

/// The window's "this run" is the telemetry thread's one metrics observer over the live loop's
/// ticks: a run started after idle ticks ends with the summary `contourlab run` gives for the
/// same set, seed and workpiece, bit for bit.
#[test]
fn metrics_go_live_summarise_the_run_and_stay_as_the_previous_run() {
    let mut b = bench();
    b.command(contourlab::rt::Command::SetTimeScale(20.0));
    let mut h = harness(b);
    step_until(&mut h, "idle", |b| {
        b.run.last.is_some_and(|s| s.tel.phase == Phase::Idle)
    });
    assert!(h.query_by_label("no run yet").is_some());
    h.get_by_label("Start").click();
    step_until_for(&mut h, 30, "live metrics", |b| {
        b.metrics.run.current().is_some()
    });
    assert!(h.query_by_label("live, over the tracking phase").is_some());
    step_until_for(&mut h, 60, "the end of the contour", |b| {
        b.metrics.run.summary().is_some()
    });
    let summary = h.state().metrics.run.summary().cloned().expect("summary");
    assert!(summary.end_reached, "{summary:?}");
    let headless = {
        let b = h.state();
        RunSetup::new(
            b.params.loaded.params,
            b.workspace.plant,
            b.workspace.workpiece.clone(),
            1,
        )
        .run(150.0, || false, |_, _| {})
        .metrics
    };
    assert_eq!(
        summary, headless,
        "the window's summary is `run`'s, bit for bit"
    );
    // The mean tangent velocity is near v_c.
    let v_c = h.state().params.applied.velocity.v_c_mm_s;
    assert!(
        (summary.mean_tangent_velocity_mm_s - v_c).abs() < 0.2 * v_c,
        "{summary:?}"
    );
    h.step();
    assert!(
        h.query_by_label_contains("run ended (end_of_contour): end of contour reached")
            .is_some()
    );
    assert!(
        h.state()
            .log
            .iter()
            .any(|e| e.text.starts_with("run summary:"))
    );
    // An edit made after the run ended is not the previous run's.
    type_into(&mut h, "K_v", "20");
    step_until(&mut h, "K_v 20 in force", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 20.0
    });
    h.get_by_label("Reset").click();
    step_until(&mut h, "the reset in the stream", |b| {
        b.run.previous.is_some()
    });
    let b = h.state();
    let prev = b.run.previous.as_ref().expect("previous run kept");
    assert_eq!(prev.params.map(|p| p.velocity.k_v), Some(10.0));
    assert!(prev.start_s.is_some() && b.run.run_start_s.is_none());
    assert_eq!(prev.metrics.as_ref(), Some(&summary));
    assert!(!prev.history.is_empty());
    assert!(b.metrics.run.current().is_none() && b.run.history.len() < 10_000);
    h.step();
    assert!(
        h.query_by_label("previous run").is_some(),
        "no overlay switch"
    );
    assert!(
        h.query_by_label("previous run (the run before Reset) -> this: K_v: 10 -> 20 1/s")
            .is_some()
    );
}

#[test]
fn the_workpiece_selector_loads_shipped_pieces_and_refuses_bad_files() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let thesis = h.state().workspace.workpiece.name.clone();
    assert_eq!(h.state().workspace.workpiece_choice, "thesis");
    // A shipped piece from the list: the rig restarts on it, idle, and draws its outline.
    h.get_by_role_and_label(Role::ComboBox, "workpiece").click();
    h.step();
    h.step();
    h.step();
    h.get_by_label("wavy").click();
    h.step();
    let wavy = Workpiece::shipped("wavy", 1.0, 0.0).unwrap().unwrap();
    assert_eq!(h.state().workspace.workpiece.name, wavy.name);
    assert_eq!(h.state().workspace.workpiece_choice, "wavy");
    assert!(
        h.state()
            .workspace
            .workpiece_message
            .as_ref()
            .is_some_and(|m| m.level == NoticeLevel::Info),
        "{:?}",
        h.state().workspace.workpiece_message
    );
    step_until(&mut h, "samples from the new rig", |b| {
        b.run
            .last
            .is_some_and(|s| s.tick > 100 && s.tel.phase == Phase::Idle)
    });
    // Start runs on the new piece: the move to start heads for its fixture.
    h.get_by_label("Start").click();
    h.step();
    step_until(&mut h, "the run leaves idle", |b| {
        b.run.last.is_some_and(|s| s.tel.phase != Phase::Idle)
    });
    // A bad file: the command line's error in the box, the piece unchanged.
    let dir = std::env::temp_dir().join(format!("contourlab-gui-wp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("gap.toml");
    std::fs::write(
        &bad,
        sim::THESIS_WORKPIECE_TOML.replace(
            "from_mm = [-184.9660, 487.0803]",
            "from_mm = [-180.0, 487.0803]",
        ),
    )
    .unwrap();
    type_into(&mut h, "workpiece file", bad.to_str().unwrap());
    h.get_by_label("Load file").click();
    h.step();
    let b = h.state();
    assert_eq!(b.workspace.workpiece.name, wavy.name);
    let msg = match &b.workspace.workpiece_message {
        Some(m) if m.level == NoticeLevel::Error => m.text.clone(),
        other => panic!("no error shown: {other:?}"),
    };
    assert!(
        msg.contains("gap.toml") && msg.contains("segment 4") && msg.contains("join"),
        "{msg}"
    );
    assert_ne!(b.workspace.workpiece.name, thesis);
}

/// The Tune panel searches in the background, shows its progress and the best set so far, and
/// Apply puts the best set's values on the working page, whence they reach the controller; the
/// best set is the headless tuning's, bit for bit.
#[test]
fn the_tune_panel_runs_shows_the_best_set_and_applies_it() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    click(&mut h, "Tune");
    set_number(&mut h, "tune candidates", 4.0);
    set_number(&mut h, "tune duration", 30.0);
    scroll_to(&mut h, "tune seeds");
    type_into(&mut h, "tune seeds", "1");
    click(&mut h, "Run tune");
    assert!(h.state().tune.task.is_some(), "no tuning started");
    h.step();
    assert!(h.query_by_label("Cancel tune").is_some());
    step_until_for(&mut h, 120, "the tuning to end", |b| {
        b.tune.task.is_none() && b.tune.best.is_some()
    });
    let best = h.state().tune.best.clone().expect("a best set");
    let msg = h.state().tune.message.clone().expect("a message");
    assert!(msg.text.contains("4 candidates"), "{}", msg.text);
    // The same search headless: the same best set.
    let space = sim::tune::TuneSpace::shipped().unwrap();
    let objective = sim::tune::Objective::shipped().unwrap();
    let rig = PlantParams::shipped().unwrap();
    let rigs = sim::sweep::rig::rig_cells(&rig, &[], None).unwrap();
    let wp = [h.state().workspace.workpiece.clone()];
    let problem = sim::tune::TuneProblem {
        base: RunConfig::preset("table-3.2-p-dob").unwrap().params,
        space: &space,
        objective: &objective,
        workpieces: &wp,
        rigs: &rigs,
        seeds: &[1],
        duration_s: 30.0,
        budget: 4,
    };
    let alone = sim::tune::tune(&problem, &|| false, &|_| {}).expect("tuned");
    assert_eq!(alone.best.params, best.params);
    assert_eq!(alone.best.score.score, best.score);
    assert!(h.query_by_label_contains("best so far: score").is_some());
    click(&mut h, "Apply best");
    let k_v = best.params.velocity.k_v;
    assert_eq!(h.state().params.edited.velocity.k_v, k_v);
    assert_eq!(
        h.state().params.edited.estimation.k_theta,
        best.params.estimation.k_theta
    );
    step_until(&mut h, "the best set in force", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == k_v
    });
}

/// The shape the controller measures is drawn and counted while the run tracks, and Save shape
/// writes it as a workpiece file that loads; a second Save to the same file is refused, named.
#[test]
fn the_measured_shape_is_saved_as_a_workpiece_file() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    click(&mut h, "Start");
    let points = |b: &Workbench| {
        b.metrics
            .run
            .report
            .as_ref()
            .map_or(0, |r| r.shape.points_m.len())
    };
    // The approach takes about 7 s of the loop's real time; 4 mm of contour after it.
    step_until_for(&mut h, 40, "16 points of the measured shape", |b| {
        points(b) >= 16
    });
    assert!(
        h.query_by_label_contains("measured shape: ").is_some(),
        "no shape line"
    );
    let dir = std::env::temp_dir().join(format!("contourlab-gui-shape-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("measured.svg");
    let _ = std::fs::remove_file(&file);
    scroll_to(&mut h, "shape file");
    type_into(&mut h, "shape file", file.to_str().unwrap());
    click(&mut h, "Save shape");
    let b = h.state();
    let msg = b.workspace.shape_message.clone().expect("a message");
    assert_eq!(msg.level, NoticeLevel::Info, "{}", msg.text);
    let plant = PlantParams::shipped().unwrap();
    let (max, min) = plant.workpiece_reach_m();
    let wp = Workpiece::load(&file, max, min).unwrap_or_else(|e| panic!("{}", sim::report(&e)));
    assert!(wp.name.ends_with("as measured"), "{}", wp.name);
    click(&mut h, "Save shape");
    let msg = h
        .state()
        .workspace
        .shape_message
        .clone()
        .expect("a message");
    assert_eq!(msg.level, NoticeLevel::Error, "{}", msg.text);
    assert!(
        msg.text.contains("measured.svg") && msg.text.contains("exists"),
        "{}",
        msg.text
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// "Open in browser" hosts the web viewer and streams to it: the URL shows in the Rerun box,
/// the page is served there, and the live stream counts as connected (its server keeps the
/// data for the browser). The system's browser is not opened here.
#[test]
fn open_in_browser_hosts_the_web_viewer_and_streams_to_it() {
    let mut b = bench();
    b.rerun.browser_opens = false;
    let mut h = harness(b);
    h.get_by_label("Start").click();
    click(&mut h, "Open in browser");
    assert_eq!(h.state().rerun.web_viewer_error, None);
    let url = h
        .state()
        .rerun
        .web_viewer_url()
        .expect("hosted")
        .to_string();
    let web = contourlab::gui::BROWSER_WEB_PORT;
    let grpc = contourlab::gui::BROWSER_GRPC_PORT;
    assert_eq!(url, contourlab::web::viewer_url(web, grpc));
    step_until(&mut h, "streaming to the served viewer", |b| {
        b.link.streaming.viewer.contains("served on")
            && b.link.streaming.connected
            && b.link.streaming.live_sent > 0
    });
    assert!(
        h.query_all_by_label_contains(&url).next().is_some(),
        "URL shown"
    );
    let mut s = std::net::TcpStream::connect(("127.0.0.1", web)).expect("web viewer listens");
    use std::io::{Read, Write};
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut reply = String::new();
    s.read_to_string(&mut reply).unwrap();
    assert!(
        reply.starts_with("HTTP/1.1 200"),
        "{}",
        &reply[..reply.len().min(200)]
    );
    // Another workpiece restarts the telemetry: the stream is served again on the same port
    // (the old server frees it a moment after it is dropped).
    h.state_mut()
        .load_shipped_workpiece("straight")
        .expect("shipped piece");
    step_until(&mut h, "served again after the workpiece change", |b| {
        b.link.streaming.viewer.contains("served on")
            && !b.link.streaming.viewer.contains("failed")
            && b.link.streaming.connected
            && b.link.streaming.live_sent > 0
    });
}

/// The Faults panel injects into the live run: the chosen kind acts, the controller's monitor
/// stops the run naming it, and Reset drops the fault (the next run is clean).
#[test]
fn the_faults_panel_injects_into_the_live_run() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    h.get_by_label("Start").click();
    step_until(&mut h, "the move to the start", |b| {
        b.run
            .last
            .is_some_and(|s| s.tel.phase == Phase::MoveToStart)
    });
    scroll_to(&mut h, "Faults");
    h.get_by_label("Faults").click();
    h.step();
    h.step();
    scroll_to(&mut h, "Inject now");
    h.get_by_label("kind").click();
    for _ in 0..3 {
        h.step();
    }
    h.get_by_label("drive-loss").click();
    h.step();
    h.get_by_label("Inject now").click();
    step_until(&mut h, "the drive fault's stop", |b| {
        b.run
            .last
            .is_some_and(|s| s.tel.stop == Some(control::StopReason::DriveFault { joint: 1 }))
    });
    assert!(h.state().run.last.is_some_and(|s| s.faults != 0));
    h.get_by_label("Reset").click();
    step_until(&mut h, "the reset", |b| {
        b.run
            .last
            .is_some_and(|s| s.tel.phase == Phase::Idle && s.faults == 0)
    });
    h.get_by_label("Start").click();
    step_until(&mut h, "a clean move to the start", |b| {
        b.run
            .last
            .is_some_and(|s| s.tel.phase == Phase::MoveToStart && s.tel.time_s > 1.0)
    });
    assert_eq!(h.state().run.last.and_then(|s| s.tel.stop), None);
}

/// The working and reference pages: the panel marks what differs, a click (or Ctrl+R) puts the
/// other page in force through the validated path, the copies go both ways.
#[test]
fn the_reference_page_switches_in_and_out_and_marks_what_differs() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let reference = h.state().params.reference;
    assert_eq!(reference.velocity.k_v, 10.0);
    type_into(&mut h, "K_v", "20");
    step_until(&mut h, "K_v 20 in force", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 20.0
    });
    assert!(
        h.query_by_label("ref 10").is_some(),
        "the field marks its reference value"
    );
    assert_eq!(h.state().params.differences().len(), 1);
    // The reference page in force, whole.
    h.get_by_label("reference").click();
    h.step();
    assert_eq!(h.state().params.page, contourlab::gui::Page::Reference);
    step_until(&mut h, "the reference set in force", |b| {
        !b.params.pending() && b.params.applied == reference
    });
    assert!(
        h.query_by_label("reference page in force: read-only; switch to working to edit")
            .is_some()
    );
    // The fields show the page in force, the working page's value marked beside.
    assert!(h.query_by_label("work 20").is_some());
    assert_eq!(
        h.get_by_role_and_label(Role::TextInput, "K_v")
            .value()
            .as_deref(),
        Some("10")
    );
    // The working page is kept, and Ctrl+R brings it back.
    assert_eq!(h.state().params.edited.velocity.k_v, 20.0);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    step_until(&mut h, "the working set in force again", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 20.0
    });
    assert_eq!(h.state().params.page, contourlab::gui::Page::Working);
    // Working -> reference: nothing differs any more.
    h.get_by_label("working -> reference").click();
    h.step();
    assert_eq!(h.state().params.reference.velocity.k_v, 20.0);
    assert!(h.state().params.differences().is_empty());
    assert!(h.query_by_label("ref 10").is_none());
    // Reference -> working after another edit puts the reference's value back, as an edit.
    type_into(&mut h, "K_v", "30");
    h.get_by_label("reference -> working").click();
    h.step();
    step_until(&mut h, "K_v 20 again", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 20.0
    });
}

/// Undo and redo walk back and forth through the working page's edits, each step through the
/// validated path to the loop, from the keys and the buttons.
#[test]
fn undo_and_redo_walk_through_the_edits() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let start = h.state().params.edited;
    type_into(&mut h, "K_v", "11");
    type_into(&mut h, "f_c", "12");
    step_until(&mut h, "both in force", |b| {
        !b.params.pending() && b.params.applied.force.f_c_n == 12.0
    });
    assert_eq!(h.state().params.undo_redo_depth(), (2, 0));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    step_until(&mut h, "f_c undone", |b| {
        !b.params.pending() && b.params.applied.force.f_c_n == start.force.f_c_n
    });
    assert_eq!(h.state().params.applied.velocity.k_v, 11.0);
    h.get_by_label("undo").click();
    h.step();
    step_until(&mut h, "K_v undone", |b| {
        !b.params.pending() && b.params.applied == start
    });
    assert_eq!(h.state().params.undo_redo_depth(), (0, 2));
    // The field shows the value undone to.
    assert_eq!(
        h.get_by_role_and_label(Role::TextInput, "K_v")
            .value()
            .as_deref(),
        Some("10")
    );
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.step();
    step_until(&mut h, "K_v redone", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 11.0
    });
    h.get_by_label("redo").click();
    h.step();
    step_until(&mut h, "f_c redone", |b| {
        !b.params.pending() && b.params.applied.force.f_c_n == 12.0
    });
    // A new edit after undo forgets what could be redone.
    h.get_by_label("undo").click();
    h.step();
    type_into(&mut h, "v_c", "5");
    assert_eq!(h.state().params.undo_redo_depth(), (2, 0));
}

/// A parameter's menu (right click on its label) puts back the reference page's value or the
/// table's default, as an edit.
#[test]
fn a_parameter_resets_to_its_reference_or_default() {
    let mut h = harness(bench());
    step_until(&mut h, "first samples", |b| b.run.last.is_some());
    let spec = control::param("velocity.k_v").unwrap();
    type_into(&mut h, "K_v", "33");
    step_until(&mut h, "K_v 33", |b| b.params.applied.velocity.k_v == 33.0);
    let menu = |h: &mut Harness<'static, Workbench>| {
        // The instrument panel's label (the list of differences has one too, lower down).
        h.query_all_by_role_and_label(Role::Label, "K_v")
            .next()
            .expect("the K_v label")
            .click_secondary();
        h.step();
        h.step();
    };
    menu(&mut h);
    h.get_by_label("reset to reference (10 1/s)").click();
    h.step();
    step_until(&mut h, "K_v back to the reference", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == 10.0
    });
    // The default is the table's, whatever the reference holds.
    type_into(&mut h, "K_v", "33");
    h.get_by_label("working -> reference").click();
    h.step();
    menu(&mut h);
    h.get_by_label(&format!("reset to default ({} 1/s)", spec.default))
        .click();
    h.step();
    step_until(&mut h, "K_v at its default", |b| {
        !b.params.pending() && b.params.applied.velocity.k_v == spec.default
    });
    assert_eq!(h.state().params.reference.velocity.k_v, 33.0);
    // Two typed entries and two resets, each an edit undo goes back through.
    assert_eq!(h.state().params.undo_redo_depth().0, 4);
}

/// The measurement cursors: the readout gives each trace's value at both cursors (the last
/// tick at or before each), the difference and Δt; a cursor's time field moves it.
#[test]
fn the_cursors_read_every_trace_at_both_times() {
    let mut h = harness(bench());
    h.get_by_label("Start").click();
    step_until(&mut h, "two seconds of the run", |b| {
        b.run.history.latest_t().is_some_and(|t| t > 2.0)
    });
    h.get_by_label("freeze").click();
    h.get_by_label("cursors").click();
    h.step();
    h.state_mut().plots.cursors = Some([0.5, 1.75]);
    h.step();
    h.step();
    assert!(h.query_by_label("Δt 1.250 s").is_some());
    let b = h.state();
    let readout = contourlab::gui::cursor_readout(&b.run.history, &b.plots.order, [0.5, 1.75]);
    let normal = readout
        .iter()
        .find(|r| r.signal == "force_normal_n")
        .expect("the normal force trace");
    let (i, _) = sim::signals::plotted()
        .enumerate()
        .find(|(_, (s, _))| s.name == "force_normal_n")
        .unwrap();
    assert_eq!(normal.at[0], b.run.history.value_at(0.5, i));
    assert_eq!(normal.at[1], b.run.history.value_at(1.75, i));
    let (a, c) = (normal.at[0].unwrap(), normal.at[1].unwrap());
    assert_eq!(normal.difference(), Some(c - a));
    // Every trace of the shown plots has its row, with its values as the readout has them.
    assert!(readout.len() >= 6, "{readout:?}");
    for r in &readout {
        let text = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4} {}", r.unit));
        for t in [text(r.at[0]), text(r.at[1]), text(r.difference())] {
            assert!(h.query_all_by_label(&t).next().is_some(), "{} {t}", r.label);
        }
    }
    // The time field of cursor 1.
    h.get_by_role_and_label(Role::SpinButton, "cursor 1")
        .set_value_accesskit(1.0);
    h.step();
    assert_eq!(h.state().plots.cursors.map(|c| c[0]), Some(1.0));
    assert!(h.query_by_label("Δt 0.750 s").is_some());
}

/// A layout saved from the window loads back into another: the plots shown and their order,
/// the window, the checkboxes, the panels' widths. A bad file changes nothing and says why.
#[test]
fn a_layout_saves_and_loads_back() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-layout-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.toml");
    let mut h = harness(bench());
    h.step();
    h.get_by_label("torques").click();
    h.state_mut().plots.move_plot(3, -1);
    h.state_mut().plots.window_s = 12.0;
    h.step();
    let saved = (h.state().plots.order, h.state().plots.window_s);
    assert!(!h.state().plots.shown(sim::signals::PlotGroup::Torques));
    type_into(&mut h, "layout file", path.to_str().unwrap());
    click(&mut h, "Save layout");
    h.step();
    let widths = h.state().panel_widths;
    let text = std::fs::read_to_string(&path).expect("layout written");
    assert!(text.contains("name = \"torques\""), "{text}");

    let mut other = bench();
    other.panel_widths = [0.0, 0.0];
    let mut h2 = harness(other);
    h2.step();
    assert_ne!(h2.state().plots.order, saved.0);
    type_into(&mut h2, "layout file", path.to_str().unwrap());
    click(&mut h2, "Load layout");
    h2.step();
    h2.step();
    assert_eq!((h2.state().plots.order, h2.state().plots.window_s), saved);
    let got = h2.state().panel_widths;
    assert!(
        (got[0] - widths[0]).abs() < 1.0 && (got[1] - widths[1]).abs() < 1.0,
        "{got:?} against {widths:?}"
    );
    // The widths a file asks for are the widths drawn.
    // (Wider than the panels' contents: a panel is never drawn narrower than what it holds.)
    std::fs::write(&path, "left_panel_px = 500.0\nright_panel_px = 600.0\n").unwrap();
    click(&mut h2, "Load layout");
    h2.step();
    h2.step();
    let got = h2.state().panel_widths;
    assert!(
        (got[0] - 500.0).abs() < 1.0 && (got[1] - 600.0).abs() < 1.0,
        "{got:?}"
    );
    // A bad layout: said, nothing changed.
    std::fs::write(&path, "window_s = 0.5\n").unwrap();
    h2.state_mut().plots.window_s = 40.0;
    click(&mut h2, "Load layout");
    h2.step();
    assert!(
        h2.query_by_label_contains("window_s = 0.5: the plot window is 1 to 300 s")
            .is_some()
    );
    assert_eq!(h2.state().plots.window_s, 40.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A recording that cannot be opened (not a CSV, a column missing) is refused with the file
/// and the reason, and the previous run stays as it was.
#[test]
fn a_bad_recording_is_refused_and_changes_nothing() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-open-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "time_s [s],phase_code [1]\n0,2\n").unwrap();
    let mut h = harness(bench());
    h.step();
    type_into(&mut h, "recording", bad.to_str().unwrap());
    click(&mut h, "Open as previous run");
    h.step();
    // The first plotted signal's column is the first one missing.
    let first = sim::signals::plotted().next().unwrap().0.name;
    assert!(
        h.query_by_label_contains(&format!("bad.csv: no column {first:?} in the header"))
            .is_some()
    );
    assert!(h.state().run.previous.is_none());
    type_into(&mut h, "recording", dir.join("r.txt").to_str().unwrap());
    click(&mut h, "Open as previous run");
    h.step();
    assert!(
        h.query_by_label_contains("r.txt: the window opens a contourlab recording: .csv or .rrd")
            .is_some()
    );
    let rrd = dir.join("r.rrd");
    std::fs::write(&rrd, "not a recording").unwrap();
    type_into(&mut h, "recording", rrd.to_str().unwrap());
    click(&mut h, "Open as previous run");
    h.step();
    assert!(
        h.query_by_label_contains("r.rrd: not a Rerun recording")
            .is_some()
    );
    assert!(h.state().run.previous.is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Capture panel arms a trigger on the telemetry thread's stream: a Stop raises it, and the
/// file holds the ticks from `pre` before the first stopped tick to `post` after it. Bookmarks
/// from the button and Ctrl+B come back as the run's events. A bad condition is refused.
#[test]
fn the_capture_panel_captures_a_stop_and_bookmarks_reach_the_events() {
    let dir = std::env::temp_dir().join(format!("contourlab-gui-capture-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut h = harness(bench());
    h.get_by_label("Start").click();
    step_until(&mut h, "running", |b| {
        b.run.last.is_some_and(|s| s.tel.phase != Phase::Idle)
    });
    click(&mut h, "Capture and bookmarks");
    type_into(&mut h, "bookmark", "here");
    click(&mut h, "Bookmark");
    step_until(&mut h, "the bookmark's event", |b| {
        b.log.iter().any(|e| e.text == "bookmark: here")
    });
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::B);
    h.step();
    // The label field still holds "here": the key sends it again.
    step_until(&mut h, "the second bookmark", |b| {
        b.log.iter().filter(|e| e.text == "bookmark: here").count() == 2
    });
    // A bad condition: refused with where and why.
    type_into(&mut h, "trigger", "phase = stopped");
    click(&mut h, "Arm");
    assert!(
        h.query_by_label_contains("at column 7: \"=\": write \"==\"")
            .is_some()
    );
    type_into(&mut h, "trigger", "phase == stopped");
    {
        let c = &mut h.state_mut().capture;
        c.pre_s = 0.5;
        c.post_s = 0.2;
        c.dir = dir.to_str().unwrap().to_string();
        c.also = Some(contourlab::formats::ExtraFormat::Parquet);
    }
    click(&mut h, "Arm");
    step_until(&mut h, "armed", |b| {
        matches!(
            b.link.streaming.capture,
            contourlab::telemetry::CaptureState::Armed { .. }
        )
    });
    // The pre-trigger ticks are those after arming: a second of them before the Stop.
    let armed_at = h.state().run.now_s();
    step_until(&mut h, "a second armed", |b| b.run.now_s() > armed_at + 1.0);
    h.get_by_label("Stop").click();
    step_until(&mut h, "the capture written", |b| {
        matches!(
            b.link.streaming.capture,
            contourlab::telemetry::CaptureState::Done { .. }
        )
    });
    let contourlab::telemetry::CaptureState::Done { taken, error } =
        h.state().link.streaming.capture.clone()
    else {
        unreachable!()
    };
    assert_eq!(error, None);
    assert_eq!(taken.len(), 1);
    let c = &taken[0];
    assert!(c.complete);
    assert_eq!(c.ticks, (c.trigger_tick - 500, c.trigger_tick + 200));
    // "also as" parquet: the same ticks beside the CSV.
    assert_eq!(c.also, [dir.join("capture-001.parquet")]);
    let pq = std::fs::File::open(&c.also[0]).unwrap();
    let pq = parquet::file::reader::SerializedFileReader::new(pq).unwrap();
    use parquet::file::reader::FileReader as _;
    assert_eq!(pq.metadata().file_metadata().num_rows(), 701);
    let text = std::fs::read_to_string(dir.join("capture-001.csv")).unwrap();
    let phase: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(phase.len(), 701, "500 before, the trigger, 200 after");
    assert_eq!(
        phase[500],
        Phase::Stopped.code(),
        "the trigger row is the first stopped"
    );
    assert_ne!(phase[499], Phase::Stopped.code());
    assert!(
        h.state()
            .log
            .iter()
            .any(|e| e.text.starts_with("capture triggered at"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
