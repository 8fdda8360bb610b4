//! Rerun logging and recordings: one [`RerunLogger`] per Rerun stream (live viewer or `.rrd`
//! file), fed with every tick; time series go out in batches with `send_columns`, geometry at a
//! rate the user sets.
//!
//! Entities, on the `sim_time` timeline (1 ms per tick):
//! - `workspace/workpiece` (static), `workspace/arm`, `workspace/joints`, `workspace/tool`,
//!   `workspace/contact`, `workspace/normal/estimated`, `workspace/normal/true`,
//!   `workspace/velocity/reference`, `workspace/velocity/measured`, `workspace/force/measured`,
//!   `workspace/path`: 2D geometry in mm;
//! - `plots/force/{normal,f_ref,tangent}` (N), `plots/velocity/{tangent,v_c}` (mm/s),
//!   `plots/theta_n/{estimated,true}` (deg), `plots/disturbance/tangent` (N),
//!   `plots/torques/{tau1,tau2}` (N m), `plots/drive/{u1,u2}`: time series at 1 kHz;
//! - `events`: text for phase changes, parameter edits and safety stops.

use control::{Phase, Telemetry};
use rerun::RecordingStream;
use sim::{PlantParams, PlantTruth, Workpiece};
use std::path::Path;

/// Application id of every contourlab recording.
pub const APP_ID: &str = "contourlab";

/// (entity path, label, colour) of each time series, in [`series_values`] order.
pub const SERIES: [(&str, &str, [u8; 3]); 14] = [
    ("plots/force/normal", "n·F_m [N]", [80, 160, 255]),
    ("plots/force/f_ref", "f_ref [N]", [160, 160, 160]),
    ("plots/force/tangent", "t·F_m [N]", [255, 160, 60]),
    ("plots/velocity/tangent", "t·v [mm/s]", [255, 90, 90]),
    ("plots/velocity/v_c", "v_c [mm/s]", [160, 160, 160]),
    (
        "plots/theta_n/estimated",
        "θ_n estimated [deg]",
        [230, 60, 60],
    ),
    ("plots/theta_n/true", "θ_n true [deg]", [60, 190, 90]),
    (
        "plots/disturbance/tangent",
        "t·F_dis estimate [N]",
        [240, 170, 40],
    ),
    ("plots/torques/tau1", "τ1 [N m]", [120, 180, 255]),
    ("plots/torques/tau2", "τ2 [N m]", [140, 230, 140]),
    ("plots/drive/u1", "u1", [120, 180, 255]),
    ("plots/drive/u2", "u2", [140, 230, 140]),
    ("plots/force/f_n", "f_n command [N]", [100, 100, 220]),
    ("plots/force/f_t", "f_t command [N]", [220, 120, 60]),
];

/// The values of [`SERIES`] for one tick, in the units of their labels.
pub fn series_values(t: &Telemetry, truth: &PlantTruth) -> [f64; 14] {
    [
        t.force_normal_n,
        t.f_ref_n,
        t.force_tangent_n,
        t.tangent_velocity_m_s * 1e3,
        t.v_c_m_s * 1e3,
        t.theta_n_rad.to_degrees(),
        truth.normal_rad.to_degrees(),
        t.tangent_disturbance_n,
        t.tau1_nm,
        t.tau2_nm,
        t.u1,
        t.u2,
        t.f_n_n,
        t.f_t_n,
    ]
}

/// Feeds one Rerun stream.
pub struct RerunLogger {
    rec: RecordingStream,
    arm: control::ArmModel,
    tool_radius_mm: f64,
    geometry_every_ticks: u64,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
    path: Vec<[f32; 2]>,
    last_phase: Option<Phase>,
    stopped_logged: bool,
    pushed: u64,
}

/// Batch size of `send_columns`, ticks.
pub const BATCH_TICKS: usize = 1000;

impl RerunLogger {
    /// A logger on `rec`: logs the static workpiece, the series styles and the blueprint.
    /// Geometry is logged every `1000 / geometry_hz` ticks (1 kHz possible).
    pub fn new(
        rec: RecordingStream,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> anyhow::Result<Self> {
        let c = &workpiece.contour;
        let n = 600;
        let strip: Vec<[f32; 2]> = (0..=n)
            .map(|k| c.point_at(c.length_m() * k as f64 / n as f64))
            .map(|p| [(p.x * 1e3) as f32, (p.y * 1e3) as f32])
            .collect();
        rec.log_static(
            "workspace/workpiece",
            &rerun::LineStrips2D::new([strip]).with_colors([rerun::Color::from_rgb(170, 170, 170)]),
        )?;
        for (path, label, [r, g, b]) in SERIES {
            rec.log_static(
                path,
                &rerun::SeriesLines::new()
                    .with_names([label])
                    .with_colors([rerun::Color::from_rgb(r, g, b)]),
            )?;
        }
        send_blueprint(&rec)?;
        let hz = if geometry_hz.is_finite() {
            geometry_hz.clamp(0.1, 1000.0)
        } else {
            50.0
        };
        Ok(Self {
            rec,
            arm: plant.arm,
            tool_radius_mm: plant.contact.tool_radius_m * 1e3,
            geometry_every_ticks: (1000.0 / hz).round().max(1.0) as u64,
            times: Vec::with_capacity(BATCH_TICKS),
            columns: vec![Vec::with_capacity(BATCH_TICKS); SERIES.len()],
            path: Vec::new(),
            last_phase: None,
            stopped_logged: false,
            pushed: 0,
        })
    }

    /// The underlying stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Ticks pushed so far.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Takes one tick. Time series are buffered and sent every [`BATCH_TICKS`].
    pub fn push(&mut self, tick: u64, t: &Telemetry, truth: &PlantTruth) -> anyhow::Result<()> {
        self.times.push(t.time_s);
        for (col, v) in self.columns.iter_mut().zip(series_values(t, truth)) {
            col.push(v);
        }
        self.pushed += 1;
        if self.last_phase != Some(t.phase) {
            self.last_phase = Some(t.phase);
            self.event(
                t.time_s,
                &format!("phase: {}", t.phase.label()),
                rerun::TextLogLevel::INFO,
            )?;
        }
        if let (Some(stop), false) = (t.stop, self.stopped_logged) {
            self.stopped_logged = true;
            self.event(
                t.time_s,
                &format!("stop: {stop}"),
                rerun::TextLogLevel::WARN,
            )?;
        }
        if tick.is_multiple_of(self.geometry_every_ticks) {
            self.geometry(tick, t, truth)?;
        }
        if self.times.len() >= BATCH_TICKS {
            self.flush()?;
        }
        Ok(())
    }

    /// A text event at simulated time `time_s`.
    pub fn event(&mut self, time_s: f64, text: &str, level: &str) -> anyhow::Result<()> {
        self.rec.set_duration_secs("sim_time", time_s);
        self.rec
            .log("events", &rerun::TextLog::new(text).with_level(level))?;
        Ok(())
    }

    fn geometry(&mut self, tick: u64, t: &Telemetry, truth: &PlantTruth) -> anyhow::Result<()> {
        let mm = |x: f64| (x * 1e3) as f32;
        let rec = &self.rec;
        rec.set_duration_secs("sim_time", t.time_s);
        let elbow = [
            mm(self.arm.l1 * t.q1_rad.cos()),
            mm(self.arm.l1 * t.q1_rad.sin()),
        ];
        let tip = [mm(t.tip_x_m), mm(t.tip_y_m)];
        rec.log(
            "workspace/arm",
            &rerun::LineStrips2D::new([vec![[0.0f32, 0.0], elbow, tip]])
                .with_colors([rerun::Color::from_rgb(240, 240, 240)])
                .with_radii([3.0f32]),
        )?;
        rec.log(
            "workspace/joints",
            &rerun::Points2D::new([[0.0f32, 0.0], elbow])
                .with_radii([6.0f32])
                .with_colors([rerun::Color::from_rgb(230, 160, 30)]),
        )?;
        let r = self.tool_radius_mm;
        let circle: Vec<[f32; 2]> = (0..=48)
            .map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                [tip[0] + (r * a.cos()) as f32, tip[1] + (r * a.sin()) as f32]
            })
            .collect();
        rec.log(
            "workspace/tool",
            &rerun::LineStrips2D::new([circle]).with_colors([rerun::Color::from_rgb(240, 220, 60)]),
        )?;
        if t.phase == Phase::Tracking {
            let n = [t.theta_n_rad.cos() as f32, t.theta_n_rad.sin() as f32];
            let nt = [truth.normal_rad.cos() as f32, truth.normal_rad.sin() as f32];
            let r = r as f32;
            let contact = [tip[0] + n[0] * r, tip[1] + n[1] * r];
            rec.log(
                "workspace/contact",
                &rerun::Points2D::new([contact]).with_radii([2.5f32]),
            )?;
            rec.log(
                "workspace/normal/estimated",
                &rerun::Arrows2D::from_vectors([[30.0 * n[0], 30.0 * n[1]]])
                    .with_origins([contact])
                    .with_colors([rerun::Color::from_rgb(230, 60, 60)]),
            )?;
            rec.log(
                "workspace/normal/true",
                &rerun::Arrows2D::from_vectors([[30.0 * nt[0], 30.0 * nt[1]]])
                    .with_origins([contact])
                    .with_colors([rerun::Color::from_rgb(60, 190, 90)]),
            )?;
            // Velocities: 1 mm/s drawn as 5 mm; force: 1 N as 2 mm.
            let k = 5e3;
            rec.log(
                "workspace/velocity/reference",
                &rerun::Arrows2D::from_vectors([[
                    (k * t.v_ref_x_m_s) as f32,
                    (k * t.v_ref_y_m_s) as f32,
                ]])
                .with_origins([tip])
                .with_colors([rerun::Color::from_rgb(140, 230, 140)]),
            )?;
            rec.log(
                "workspace/velocity/measured",
                &rerun::Arrows2D::from_vectors([[
                    (k * t.tip_vx_m_s) as f32,
                    (k * t.tip_vy_m_s) as f32,
                ]])
                .with_origins([tip])
                .with_colors([rerun::Color::from_rgb(255, 120, 120)]),
            )?;
            rec.log(
                "workspace/force/measured",
                &rerun::Arrows2D::from_vectors([[
                    (2.0 * t.force_x_n) as f32,
                    (2.0 * t.force_y_n) as f32,
                ]])
                .with_origins([contact])
                .with_colors([rerun::Color::from_rgb(80, 160, 255)]),
            )?;
            if tick.is_multiple_of(50) {
                self.path.push(tip);
            }
            if tick.is_multiple_of(1000) && self.path.len() > 1 {
                self.rec.log(
                    "workspace/path",
                    &rerun::LineStrips2D::new([self.path.clone()])
                        .with_colors([rerun::Color::from_rgb(150, 200, 255)]),
                )?;
            }
        }
        Ok(())
    }

    /// Sends the buffered time series (one `send_columns` per series).
    pub fn flush(&mut self) -> anyhow::Result<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = rerun::TimeColumn::new_duration_secs("sim_time", self.times.iter().copied());
        for ((path, ..), col) in SERIES.iter().zip(self.columns.iter_mut()) {
            self.rec.send_columns(
                *path,
                [time.clone()],
                rerun::Scalars::new(col.iter().copied()).columns_of_unit_batches()?,
            )?;
            col.clear();
        }
        self.times.clear();
        Ok(())
    }

    /// Sends what is buffered and waits until the stream has written it.
    pub fn finish(&mut self) -> anyhow::Result<()> {
        self.flush()?;
        self.rec.flush_blocking()?;
        Ok(())
    }
}

/// The layout: the 2D workspace beside plots laid out like the thesis's figures.
pub fn send_blueprint(rec: &RecordingStream) -> anyhow::Result<()> {
    use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TimeSeriesView, Vertical};
    let plots = Vertical::new([
        TimeSeriesView::new("force tracking (Fig. 3.5, 3.14)")
            .with_origin("plots/force")
            .into(),
        TimeSeriesView::new("velocity tracking (Fig. 3.6, 3.15)")
            .with_origin("plots/velocity")
            .into(),
        TimeSeriesView::new("contact normal (Fig. 3.7, 3.10)")
            .with_origin("plots/theta_n")
            .into(),
        TimeSeriesView::new("tangent disturbance estimate (Fig. 3.20)")
            .with_origin("plots/disturbance")
            .into(),
        TimeSeriesView::new("joint torques (Fig. 3.3)")
            .with_origin("plots/torques")
            .into(),
    ]);
    let root = Horizontal::new([
        Spatial2DView::new("workspace")
            .with_origin("workspace")
            .into(),
        plots.into(),
    ]);
    Blueprint::new(root).send(rec, rerun::blueprint::BlueprintActivation::default())?;
    Ok(())
}

/// Checks that `path` can be created: its folder exists and is writable, and the file does
/// not exist yet. The error names the path and says why.
pub fn check_new_file(path: &Path) -> Result<(), String> {
    if path.exists() {
        return Err(format!(
            "{}: already exists; choose another name or remove it",
            path.display()
        ));
    }
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(path);
            Ok(())
        }
        Err(e) => Err(format!("{}: cannot create: {e}", path.display())),
    }
}

/// A stream that writes an `.rrd` file (refusing an existing one).
pub fn file_stream(path: &Path, recording_id: &str) -> anyhow::Result<RecordingStream> {
    check_new_file(path).map_err(anyhow::Error::msg)?;
    let rec = rerun::RecordingStreamBuilder::new(APP_ID)
        .recording_id(recording_id)
        .save(path)?;
    Ok(rec)
}
