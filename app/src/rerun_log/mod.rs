//! Rerun logging: one [`RerunLogger`] per Rerun stream (live viewer or `.rrd` file), fed with
//! every tick. Time series go out in batches of [`BATCH_TICKS`] (live) or [`FILE_BATCH_TICKS`]
//! (file) with `send_columns`; geometry
//! (the [`Scene`]) at a rate the user sets, changeable on a running stream (row by row on a live
//! stream, with the series as columns on a file's: [`RerunLogger::with_geometry_columns`]); the
//! traversed path incrementally, whatever the geometry rate.
//!
//! Entities, on the `sim_time` timeline (1 ms per tick):
//! - `workspace/workpiece` (static), `workspace/arm`, `workspace/joints`, `workspace/tool`,
//!   `workspace/contact`, `workspace/normal/estimated`, `workspace/normal/true`,
//!   `workspace/velocity/reference`, `workspace/velocity/measured`, `workspace/force/measured`:
//!   2D geometry in mm;
//! - `workspace/path/NNN`: the traversed path in pieces of [`PATH_CHUNK_POINTS`] points, each
//!   logged as it grows and then left alone;
//! - `plots/<group>/<leaf>`: every plotted signal of `sim::signals` at 1 kHz, in its plot's
//!   unit (a live stream: each 20 ms as its smallest and largest value, [`RerunLogger::decimated`]);
//!   `run/phase_code` ([`PHASE_PATH`]): the ticks' phase codes, in the same batches;
//! - `events`: the run's events ([`sim::RunEvent`]: start, phases, parameter sets with every
//!   change old → new, faults, end of contour, stops with their kind, resets, bookmarks), each
//!   as the line every view shows, at its tick;
//! - `metrics`: the run's metrics as a Markdown document when it ends
//!   ([`RerunLogger::log_metrics`], from the one [`sim::MetricsObserver`] of the driver).
//!
//! A recording to a file ([`RrdSink`], [`RerunLogger::with_table`]) also holds the recording's
//! own data, read back by `contourlab export` ([`read`]):
//! - `run/table` ([`TABLE_PATH`]): every tick's row of the signal table (every column, SI, the
//!   CSV's numbers bit for bit) as one batch of scalars per tick, on `sim_time` and on the
//!   `tick` timeline (the rig's tick count, which goes on across resets);
//! - `run/columns`, `run/params`, `run/rig` (static text documents): the table's header (as
//!   the CSV's), the parameter set in force when the recording began (a parameter file) and
//!   the rig (a rig file);
//! - `run/events` ([`EVENTS_JSON_PATH`]): each event's JSON object (as the events file's line)
//!   and its text, at its tick; `run/metrics`: the metrics as JSON, when a run ends, with the
//!   tick they follow (`after_tick`; a window recording holds one per run).

mod blueprint;
mod decimate;
pub mod file_sink;
mod geometry;
pub mod read;
mod rrd;

pub use blueprint::{Frame, PLOT_WINDOW_S, send_blueprint};
pub use decimate::LIVE_INTERVAL_TICKS;
pub use rrd::{
    FILE_BATCH_TICKS, FILE_BATCHER, ROLL_EVERY_TICKS, RrdSink, file_stream, part_path, parts_label,
};

use rerun::RecordingStream;
use sim::events::Severity;
use sim::scene::{self, PathTrace, Scene};
use sim::signals::{self, PLOTTED_LEN};
use sim::{Metrics, PlantParams, RunEvent, Sample, Workpiece};

/// Application id of every contourlab recording.
pub const APP_ID: &str = "contourlab";

/// Batch size of `send_columns`, ticks (one second at 1 kHz).
pub const BATCH_TICKS: usize = 1000;

/// Ticks of the signal table ([`TABLE_PATH`]) in one chunk, sent as soon as they are there,
/// whatever the batch of the series (a batch's end, a part's, the recording's end sends what is
/// left): one second, about 0.4 MB. Rerun's `.rrd` encoder keeps a buffer the size of the
/// largest message it has written and never gives it back: a file's 10 s batch of the table in
/// one chunk (several MB) made it grow, once in a while, by doubling, in steps of 4 MiB in the
/// middle of a long recording (the 10-minute soak's "growth"; docs/faults.md). The chunks of one
/// second keep it under 1 MiB, at the cost of nine more chunks a batch in the footer's index
/// (about 1 KB each); sent as they fill, a batch's ten are not all in memory at once, as Arrow
/// arrays on their way to the file, at the batch's end.
pub const TABLE_CHUNK_TICKS: usize = 1000;

/// Most ticks a live stream with [`RerunLogger::flushed_every`] holds before it sends them
/// (20 s at 1 kHz: its period at any time scale up to 20).
pub const MAX_BATCH_TICKS: usize = 20_000;

/// Points per piece of the logged path (10 s at 20 Hz).
pub const PATH_CHUNK_POINTS: usize = 200;

/// Simulated ticks between two updates of the growing piece of the path (4 per second).
pub const PATH_LOG_EVERY_TICKS: u64 = 250;

/// Any error of the Rerun SDK.
pub type RerunError = Box<dyn std::error::Error + Send + Sync>;

/// Feeds one Rerun stream.
pub struct RerunLogger {
    rec: RecordingStream,
    /// The workpiece outline, mm (logged static on every stream the logger writes).
    outline: Vec<[f32; 2]>,
    /// What the blueprint frames (sent again on every stream the logger writes).
    frame: Frame,
    arm: control::ArmModel,
    tool_radius_m: f64,
    geometry_every_ticks: u64,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
    /// The ticks' phase codes ([`PHASE_PATH`]), beside the plotted columns.
    phases: Vec<f64>,
    path: PathTrace,
    path_logged: usize,
    pushed: u64,
    batch_ticks: usize,
    /// A file's own data ([`RerunLogger::with_table`]).
    table: Option<TableLog>,
    /// A live stream's series at display rate ([`RerunLogger::decimated`]): the plotted
    /// signals, then the phase code.
    decimated: Option<decimate::Decimator>,
    /// A live stream's series are sent every this much wall time (whatever the time scale),
    /// with [`RerunLogger::decimated`]; and when it was last.
    flush_every: Option<(std::time::Duration, std::time::Instant)>,
    /// A live stream's geometry is also held to the geometry rate in wall time
    /// ([`RerunLogger::flushed_every`]): when it was last logged.
    geometry_wall: Option<std::time::Instant>,
    /// A file's geometry, gathered into columns and sent with the series
    /// ([`RerunLogger::with_geometry_columns`]).
    geometry_columns: Option<geometry::GeometryColumns>,
}

/// What a file recording holds beside the views: the rows of the signal table, their ticks,
/// and the static documents.
struct TableLog {
    rows: Vec<f64>,
    ticks: Vec<i64>,
    /// The rows' simulated times, s.
    times: Vec<f64>,
    /// The tick pushed last (what a run's metrics follow).
    last_tick: u64,
    params_toml: String,
    rig_toml: String,
}

impl TableLog {
    /// Sends the rows taken since the last call as one chunk, and forgets them.
    fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        let n = self.ticks.len();
        if n == 0 {
            return Ok(());
        }
        let time = rerun::TimeColumn::new_duration_secs(SIM_TIMELINE, self.times.iter().copied());
        let ticks = rerun::TimeColumn::new_sequence(TICK_TIMELINE, self.ticks.iter().copied());
        rec.send_columns(
            TABLE_PATH,
            [time, ticks],
            rerun::Scalars::new(self.rows.iter().copied())
                .columns(std::iter::repeat_n(sim::signals::SIGNALS_LEN, n))?,
        )?;
        self.rows.clear();
        self.ticks.clear();
        self.times.clear();
        Ok(())
    }
}

/// Entity path of the rows of the signal table in a file recording.
pub const TABLE_PATH: &str = "run/table";
/// Entity path of the table's header (the CSV's) in a file recording.
pub const COLUMNS_PATH: &str = "run/columns";
/// Entity path of the parameter set (a parameter file) in a file recording.
pub const PARAMS_PATH: &str = "run/params";
/// Entity path of the rig (a rig file) in a file recording.
pub const RIG_PATH: &str = "run/rig";
/// Entity path of the events' JSON objects and texts in a file recording.
pub const EVENTS_JSON_PATH: &str = "run/events";
/// Entity path of the metrics as JSON in a file recording.
pub const METRICS_JSON_PATH: &str = "run/metrics";
/// Name of the timeline of the run's simulated time, s (every entity).
pub const SIM_TIMELINE: &str = "sim_time";
/// Name of the timeline of the rig's tick count (on [`TABLE_PATH`]).
pub const TICK_TIMELINE: &str = "tick";

fn text_any(fields: &[(&'static str, &str)]) -> rerun::AnyValues {
    fields
        .iter()
        .fold(rerun::AnyValues::default(), |a, (k, v)| {
            a.with_component_from_data(
                *k,
                std::sync::Arc::new(rerun::external::arrow::array::StringArray::from(vec![*v])),
            )
        })
}

/// Ticks between two geometry frames at `hz` (0.1 to 1000 Hz; 50 Hz if not finite).
fn geometry_every_ticks(hz: f64) -> u64 {
    let hz = if hz.is_finite() {
        hz.clamp(0.1, 1000.0)
    } else {
        50.0
    };
    (1000.0 / hz).round().max(1.0) as u64
}

fn colour([r, g, b]: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(r, g, b)
}

fn f32s(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

impl RerunLogger {
    /// A logger on `rec`: logs the static workpiece, the series' names and colours, and the
    /// blueprint. Geometry is logged every `1000 / geometry_hz` ticks (1 kHz possible).
    pub fn new(
        rec: RecordingStream,
        workpiece: &Workpiece,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> Result<Self, RerunError> {
        let outline_mm = scene::outline_mm(&workpiece.contour);
        let frame = Frame::around(&outline_mm, plant.arm.l1 * 1e3);
        let outline: Vec<[f32; 2]> = outline_mm.into_iter().map(f32s).collect();
        log_statics(&rec, &outline, &frame)?;
        Ok(Self {
            rec,
            outline,
            frame,
            arm: plant.arm,
            tool_radius_m: plant.contact.tool_radius_m,
            geometry_every_ticks: geometry_every_ticks(geometry_hz),
            times: Vec::with_capacity(BATCH_TICKS),
            columns: (0..PLOTTED_LEN)
                .map(|_| Vec::with_capacity(BATCH_TICKS))
                .collect(),
            phases: Vec::with_capacity(BATCH_TICKS),
            path: PathTrace::new(),
            path_logged: 0,
            pushed: 0,
            batch_ticks: BATCH_TICKS,
            table: None,
            decimated: None,
            flush_every: None,
            geometry_wall: None,
            geometry_columns: None,
        })
    }

    /// Sends the series at display rate: each interval of `interval_ticks` ticks as its
    /// smallest and largest value ([`LIVE_INTERVAL_TICKS`] for the live streams); the geometry
    /// at its rate and every event as before. For live views only: a recording keeps every
    /// tick.
    pub fn decimated(mut self, interval_ticks: u32) -> Self {
        self.decimated = Some(decimate::Decimator::new(PLOTTED_LEN + 1, interval_ticks));
        self
    }

    /// Sends the series every `period` of wall time (and at most every [`MAX_BATCH_TICKS`]
    /// ticks) rather than every [`BATCH_TICKS`] ticks, and with them what waits in rerun's
    /// batcher (the geometry, the path, the events), so that the arm in the viewer is as far
    /// on as the plots: a live stream's messages a second stay the same at any time scale.
    /// Sending more often at a time scale above 1 made the browser's viewer fall minutes
    /// behind (docs/web-viewer.md).
    /// The geometry is then also held to its rate in wall time: at a time scale above 1 it
    /// is logged at most `geometry_hz` times a wall second, not a simulated one (a screen shows
    /// no more; at 5x the viewer took five times the updates it could show).
    pub fn flushed_every(mut self, period: std::time::Duration) -> Self {
        self.flush_every = Some((period, std::time::Instant::now()));
        self.geometry_wall = Some(std::time::Instant::now());
        self.batch_ticks = MAX_BATCH_TICKS;
        self
    }

    /// Also logs the recording's own data (for a file: [`TABLE_PATH`] and the documents of
    /// the module's list), with `params` the set in force (written as a parameter file
    /// labelled `label`) and `plant` the rig.
    pub fn with_table(
        mut self,
        label: &str,
        params: &control::ControllerParams,
        plant: &PlantParams,
    ) -> Result<Self, RerunError> {
        let table = TableLog {
            rows: Vec::with_capacity(TABLE_CHUNK_TICKS * sim::signals::SIGNALS_LEN),
            ticks: Vec::with_capacity(TABLE_CHUNK_TICKS),
            times: Vec::with_capacity(TABLE_CHUNK_TICKS),
            last_tick: 0,
            params_toml: sim::to_toml(label, params)?,
            rig_toml: toml::to_string(plant)?,
        };
        log_table_statics(&self.rec, &table)?;
        self.table = Some(table);
        Ok(self)
    }

    /// Gathers the geometry into columns and sends it with the series, one chunk per entity a
    /// batch, its colours and radii logged once, static (for a file: rows waiting in rerun's
    /// batcher take many times the memory; `geometry::GeometryColumns`).
    pub fn with_geometry_columns(mut self) -> Result<Self, RerunError> {
        geometry::GeometryColumns::log_styles(&self.rec)?;
        self.geometry_columns = Some(geometry::GeometryColumns::default());
        Ok(self)
    }

    /// Sends the time series every `ticks` ticks instead of every [`BATCH_TICKS`].
    pub fn with_batch_ticks(mut self, ticks: usize) -> Self {
        self.batch_ticks = ticks.max(1);
        self
    }

    /// The underlying stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Sends what is buffered, then continues the same stream in the new sink `sink` (a file's:
    /// the old sink is let go, and a file's is finished when its last handle goes: its footer
    /// written, rerun's index of its chunks freed) and logs the static workpiece, series styles
    /// and blueprint there.
    pub fn continue_in_sink(
        &mut self,
        sink: Box<dyn rerun::sink::LogSink>,
    ) -> Result<(), RerunError> {
        self.flush()?;
        self.rec.set_sink(sink);
        log_statics(&self.rec, &self.outline, &self.frame)?;
        if let Some(t) = &self.table {
            log_table_statics(&self.rec, t)?;
        }
        if self.geometry_columns.is_some() {
            geometry::GeometryColumns::log_styles(&self.rec)?;
        }
        Ok(())
    }

    /// Ticks pushed so far.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Changes the geometry rate from the next tick on.
    pub fn set_geometry_hz(&mut self, hz: f64) {
        self.geometry_every_ticks = geometry_every_ticks(hz);
    }

    /// Takes one tick and its events (logged as text at their tick). Time series are buffered
    /// and sent every [`BATCH_TICKS`].
    pub fn push(&mut self, s: &Sample, events: &[RunEvent]) -> Result<(), RerunError> {
        let t = &s.tel;
        for e in events {
            self.run_event(e)?;
        }
        self.times.push(t.time_s);
        if let Some(d) = &mut self.decimated {
            let mut row = [0.0; PLOTTED_LEN + 1];
            row[..PLOTTED_LEN].copy_from_slice(&signals::plotted_row(s));
            row[PLOTTED_LEN] = t.phase.code();
            d.push(t.time_s, &row);
        } else {
            for (col, v) in self.columns.iter_mut().zip(signals::plotted_row(s)) {
                col.push(v);
            }
            self.phases.push(t.phase.code());
        }
        if let Some(table) = &mut self.table {
            table.rows.extend_from_slice(&signals::row(s));
            table.ticks.push(s.tick as i64);
            table.times.push(t.time_s);
            table.last_tick = s.tick;
            if table.ticks.len() >= TABLE_CHUNK_TICKS {
                table.send(&self.rec)?;
            }
        }
        self.pushed += 1;
        if s.tick.is_multiple_of(self.geometry_every_ticks) && self.geometry_due() {
            self.geometry(s)?;
        }
        self.path.push(s);
        if s.tick.is_multiple_of(PATH_LOG_EVERY_TICKS) {
            self.log_path(t.time_s)?;
        }
        let due = match &mut self.flush_every {
            Some((period, last)) if last.elapsed() >= *period => {
                *last = std::time::Instant::now();
                true
            }
            _ => false,
        };
        if due || self.times.len() >= self.batch_ticks {
            self.flush()?;
        }
        if due {
            // The geometry, the path and the events wait in rerun's batcher: sent with the
            // series, not at its own tick up to a period later (it then skips that tick). Only
            // a hint: an error here is the stream's, and the next log call reports it.
            let _ = self.rec.flush_async();
        }
        Ok(())
    }

    /// Whether the geometry's wall-time rate lets it be logged now (always, but for a live
    /// stream): 90% of its period since the last, as ticks arrive in bursts.
    fn geometry_due(&mut self) -> bool {
        let Some(last) = &mut self.geometry_wall else {
            return true;
        };
        let period_s = self.geometry_every_ticks as f64 * 1e-3 * 0.9;
        if last.elapsed().as_secs_f64() < period_s {
            return false;
        }
        *last = std::time::Instant::now();
        true
    }

    /// A run event as the line every view shows, at its tick's time, with its severity as the
    /// level.
    pub fn run_event(&mut self, e: &RunEvent) -> Result<(), RerunError> {
        let level = match e.kind.severity() {
            Severity::Info => rerun::TextLogLevel::INFO,
            Severity::Warning => rerun::TextLogLevel::WARN,
            Severity::Error => rerun::TextLogLevel::ERROR,
        };
        let text = e.kind.to_string();
        self.event(e.time_s, &text, level)?;
        if self.table.is_some() {
            let json = serde_json::to_string(e)?;
            self.rec.log(
                EVENTS_JSON_PATH,
                &text_any(&[("json", json.as_str()), ("text", text.as_str())]),
            )?;
        }
        Ok(())
    }

    /// The run's metrics (its summary) as a Markdown document at `metrics`, at `time_s`.
    pub fn log_metrics(&mut self, time_s: f64, m: &Metrics) -> Result<(), RerunError> {
        self.rec.set_duration_secs(SIM_TIMELINE, time_s);
        self.rec.log(
            "metrics",
            &rerun::TextDocument::new(metrics_markdown(m))
                .with_media_type(rerun::MediaType::markdown()),
        )?;
        if let Some(t) = &self.table {
            let json = serde_json::to_string(m)?;
            let after = t.last_tick.to_string();
            self.rec.log(
                METRICS_JSON_PATH,
                &text_any(&[("json", json.as_str()), ("after_tick", after.as_str())]),
            )?;
        }
        Ok(())
    }

    /// A text event at simulated time `time_s`.
    pub fn event(&mut self, time_s: f64, text: &str, level: &str) -> Result<(), RerunError> {
        self.rec.set_duration_secs(SIM_TIMELINE, time_s);
        self.rec
            .log("events", &rerun::TextLog::new(text).with_level(level))?;
        Ok(())
    }

    fn geometry(&mut self, s: &Sample) -> Result<(), RerunError> {
        let sc = Scene::of(s, &self.arm, self.tool_radius_m);
        if let Some(g) = &mut self.geometry_columns {
            g.push(&sc, s.tel.time_s);
            return Ok(());
        }
        self.rec.set_duration_secs(SIM_TIMELINE, s.tel.time_s);
        geometry::log_rows(&self.rec, &sc)
    }

    /// Logs the growing piece of the path (and closes it when it is full).
    fn log_path(&mut self, time_s: f64) -> Result<(), RerunError> {
        let n = self.path.len();
        if n == self.path_logged {
            return Ok(());
        }
        self.rec.set_duration_secs(SIM_TIMELINE, time_s);
        // Piece k holds points k*C..(k+1)*C plus the last point of piece k-1, so that the drawn
        // path has no gaps; only the pieces with new points are logged.
        for k in self.path_logged / PATH_CHUNK_POINTS..=(n - 1) / PATH_CHUNK_POINTS {
            let from = (k * PATH_CHUNK_POINTS).saturating_sub(1);
            let to = ((k + 1) * PATH_CHUNK_POINTS).min(n);
            let pts: Vec<[f32; 2]> = self.path.points()[from..to]
                .iter()
                .copied()
                .map(f32s)
                .collect();
            if pts.len() > 1 {
                self.rec.log(
                    format!("workspace/path/{k:03}"),
                    &rerun::LineStrips2D::new([pts]).with_colors([colour([150, 200, 255])]),
                )?;
            }
        }
        self.path_logged = n;
        Ok(())
    }

    /// Sends the buffered time series (one `send_columns` per series) and the path so far.
    pub fn flush(&mut self) -> Result<(), RerunError> {
        if let Some(g) = &mut self.geometry_columns {
            g.send(&self.rec)?;
        }
        if let Some(&t) = self.times.last() {
            self.log_path(t)?;
        }
        if self.times.is_empty() {
            return Ok(());
        }
        if let Some(d) = &mut self.decimated {
            d.close();
            let paths = signals::plotted()
                .map(|(_, p)| series_path(p))
                .chain([PHASE_PATH.to_string()]);
            for ((path, times), values) in paths.zip(&mut d.times).zip(&mut d.values) {
                if times.is_empty() {
                    continue;
                }
                let time =
                    rerun::TimeColumn::new_duration_secs(SIM_TIMELINE, times.iter().copied());
                self.rec.send_columns(
                    path,
                    [time],
                    rerun::Scalars::new(values.iter().copied()).columns_of_unit_batches()?,
                )?;
                times.clear();
                values.clear();
            }
            self.times.clear();
            return Ok(());
        }
        let time = rerun::TimeColumn::new_duration_secs(SIM_TIMELINE, self.times.iter().copied());
        for ((_, p), col) in signals::plotted().zip(self.columns.iter_mut()) {
            self.rec.send_columns(
                series_path(p),
                [time.clone()],
                rerun::Scalars::new(col.iter().copied()).columns_of_unit_batches()?,
            )?;
            col.clear();
        }
        self.rec.send_columns(
            PHASE_PATH,
            [time.clone()],
            rerun::Scalars::new(self.phases.iter().copied()).columns_of_unit_batches()?,
        )?;
        self.phases.clear();
        if let Some(table) = &mut self.table {
            // What is left of the table since its last chunk ([`TABLE_CHUNK_TICKS`]).
            table.send(&self.rec)?;
        }
        self.times.clear();
        Ok(())
    }

    /// Sends what is buffered and waits until the stream has written it.
    pub fn finish(&mut self) -> Result<(), RerunError> {
        self.flush()?;
        self.rec.flush_blocking()?;
        Ok(())
    }
}

/// The metrics as a Markdown table, one row per metric of [`sim::METRICS`], as `run --json`
/// names them, with their units.
pub fn metrics_markdown(m: &Metrics) -> String {
    let mut doc = String::from("| metric | value | unit |\n|---|---|---|\n");
    for (spec, v) in m.values() {
        let v = match v {
            sim::MetricValue::Number(x) => format!("{x:.4}"),
            v => v.to_string(),
        };
        doc.push_str(&format!("| `{}` | {v} | {} |\n", spec.key, spec.unit));
    }
    doc
}

/// What every stream starts with: the workpiece, the series' names and colours, the blueprint.
fn log_statics(
    rec: &RecordingStream,
    outline: &[[f32; 2]],
    frame: &Frame,
) -> Result<(), RerunError> {
    rec.log_static(
        "workspace/workpiece",
        &rerun::LineStrips2D::new([outline.to_vec()]).with_colors([colour([170, 170, 170])]),
    )?;
    for (_, p) in signals::plotted() {
        rec.log_static(
            series_path(p),
            &rerun::SeriesLines::new()
                .with_names([p.label])
                .with_colors([colour(p.colour)]),
        )?;
    }
    send_blueprint(rec, frame)?;
    Ok(())
}

/// What every part of a file recording starts with beside [`log_statics`]: the table's
/// header, the parameter set and the rig.
fn log_table_statics(rec: &RecordingStream, t: &TableLog) -> Result<(), RerunError> {
    let plain =
        |text: &str| rerun::TextDocument::new(text).with_media_type(rerun::MediaType::plain_text());
    rec.log_static(COLUMNS_PATH, &plain(&sim::sink::csv_header()))?;
    rec.log_static(PARAMS_PATH, &plain(&t.params_toml))?;
    rec.log_static(RIG_PATH, &plain(&t.rig_toml))?;
    Ok(())
}

/// Entity path of the ticks' phase codes (`control::Phase::code`, the CSV's `phase_code`), a
/// series beside the plotted ones: what tells a run from the idle ticks before it when the
/// recording is read back.
pub const PHASE_PATH: &str = "run/phase_code";

/// Entity path of a plotted signal: `plots/<group>/<leaf>`.
pub fn series_path(p: &signals::Plot) -> String {
    format!("plots/{}/{}", p.group.name(), p.leaf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// A live stream sends the geometry waiting in rerun's batcher with each send of its
    /// series, not at the batcher's own tick: here the batcher would never send it by itself.
    #[test]
    fn a_live_stream_sends_its_geometry_with_its_series() {
        let never = rerun::log::ChunkBatcherConfig {
            flush_tick: Duration::from_secs(3600),
            flush_num_bytes: u64::MAX,
            flush_num_rows: u64::MAX,
            ..rerun::log::ChunkBatcherConfig::DEFAULT
        };
        // A sink that keeps what reaches it; the memory sink would flush the batcher itself.
        let got = std::sync::Arc::new(std::sync::Mutex::new(Vec::<rerun::log::LogMsg>::new()));
        let rec = rerun::RecordingStreamBuilder::new(APP_ID)
            .batcher_config(never)
            .buffered()
            .expect("stream");
        let got2 = got.clone();
        rec.set_sink(Box::new(rerun::sink::CallbackSink::new(move |msgs| {
            got2.lock().expect("sink").extend_from_slice(msgs);
        })));
        let params = sim::RunConfig::preset("table-3.2-p-dob")
            .expect("preset")
            .params;
        let plant = PlantParams::shipped().expect("rig");
        let wp = std::sync::Arc::new(Workpiece::thesis().expect("workpiece").clone());
        let setup = sim::RunSetup::new(params, plant, wp.clone(), 1);
        let mut logger = RerunLogger::new(rec, &wp, &plant, 50.0)
            .expect("logger")
            .decimated(LIVE_INTERVAL_TICKS)
            .flushed_every(Duration::from_millis(50));
        let mut series_end_s = 0.0;
        setup.run(
            0.5,
            || false,
            |s, e| {
                // Ticks at about real time, so that the geometry's wall-time rate lets it by.
                std::thread::sleep(Duration::from_millis(1));
                logger.push(s, e).expect("push");
                series_end_s = s.tel.time_s;
            },
        );
        // The arm's rows that reached the sink while the logger is still open.
        let mut arm_times = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            let msgs = std::mem::take(&mut *got.lock().expect("sink"));
            for msg in msgs {
                let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg else {
                    continue;
                };
                let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("chunk");
                let sim_time = rerun::TimelineName::from(SIM_TIMELINE);
                if chunk.entity_path().to_string().trim_start_matches('/') == geometry::ARM_PATH
                    && let Some(t) = chunk.timelines().get(&sim_time)
                {
                    arm_times.extend(t.times_raw().iter().map(|&ns| ns as f64 * 1e-9));
                }
            }
            if arm_times.iter().any(|&t| t > series_end_s - 0.1) {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let last = arm_times.iter().copied().fold(f64::NAN, f64::max);
        assert!(
            last > series_end_s - 0.1,
            "{} rows of the arm sent by {series_end_s} s, the last at {last} s",
            arm_times.len()
        );
        drop(logger);
    }
}
