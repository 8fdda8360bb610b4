//! MCAP recordings (Foxglove, PlotJuggler, ROS 2 tooling): every tick as one JSON message on
//! `/contourlab/tick` (every signal-table column, the CSV's digits; log time = simulated
//! time), the run's events on `/contourlab/events`, the workspace at the geometry rate on
//! `/contourlab/scene`, each channel with a `jsonschema` schema; the parameter set and the rig
//! as metadata records (`params`, `rig`).

use super::{EventRecord, RowSink, json_number};
use control::{ControllerParams, PARAMS};
use sim::signals::{Row, SIGNALS};
use sim::{Metrics, PlantParams, RecordError};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Writes an MCAP file as the ticks come.
pub struct McapSink {
    writer: Option<mcap::Writer<BufWriter<std::fs::File>>>,
    path: PathBuf,
    tick_channel: u16,
    event_channel: u16,
    scene_channel: u16,
    geometry_every_ticks: u64,
    plant: PlantParams,
    sequence: u32,
    ticks: u64,
    line: String,
}

fn failed(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// The tick message's schema: one number per signal, described by its unit.
fn tick_schema() -> String {
    let props: Vec<String> = SIGNALS
        .iter()
        .map(|s| {
            format!(
                "\"{}\":{{\"type\":[\"number\",\"null\"],\"description\":\"{}\"}}",
                s.name, s.unit
            )
        })
        .collect();
    format!(
        "{{\"title\":\"contourlab tick\",\"type\":\"object\",\"properties\":{{{}}}}}",
        props.join(",")
    )
}

const EVENT_SCHEMA: &str = r#"{"title":"contourlab event","type":"object","properties":{"tick":{"type":"integer"},"time_s":{"type":"number"},"kind":{"type":"string"}}}"#;

const SCENE_SCHEMA: &str = r#"{"title":"contourlab scene","type":"object","properties":{"arm_mm":{"type":"array","items":{"type":"array","items":{"type":"number"}}},"tool_radius_mm":{"type":"number"},"contact_mm":{"type":["array","null"],"items":{"type":"number"}},"normal_estimated_deg":{"type":["number","null"]},"normal_true_deg":{"type":["number","null"]}}}"#;

impl McapSink {
    /// Creates `path` (refused if it exists) with its schemas, channels and metadata.
    pub fn create(
        path: &Path,
        params: &ControllerParams,
        plant: &PlantParams,
        geometry_hz: f64,
    ) -> Result<Self, RecordError> {
        let file = sim::sink::create_new(path)?;
        let fail = |e: mcap::McapError| failed(path, e);
        let options = mcap::WriteOptions::new()
            .profile("")
            .library(format!("contourlab {}", env!("CARGO_PKG_VERSION")));
        let mut w = options.create(BufWriter::new(file)).map_err(fail)?;
        let none = BTreeMap::new();
        let tick_schema = w
            .add_schema("contourlab.Tick", "jsonschema", tick_schema().as_bytes())
            .map_err(fail)?;
        let event_schema = w
            .add_schema("contourlab.Event", "jsonschema", EVENT_SCHEMA.as_bytes())
            .map_err(fail)?;
        let scene_schema = w
            .add_schema("contourlab.Scene", "jsonschema", SCENE_SCHEMA.as_bytes())
            .map_err(fail)?;
        let tick_channel = w
            .add_channel(tick_schema, "/contourlab/tick", "json", &none)
            .map_err(fail)?;
        let event_channel = w
            .add_channel(event_schema, "/contourlab/events", "json", &none)
            .map_err(fail)?;
        let scene_channel = w
            .add_channel(scene_schema, "/contourlab/scene", "json", &none)
            .map_err(fail)?;
        let mut metadata: BTreeMap<String, String> = PARAMS
            .iter()
            .map(|p| (p.path.to_string(), format!("{}", (p.get)(params))))
            .collect();
        metadata.insert(
            "velocity.controller".into(),
            params.velocity.controller.label().into(),
        );
        metadata.insert(
            "toml".into(),
            sim::to_toml("recording", params).map_err(|e| failed(path, e))?,
        );
        w.write_metadata(&mcap::records::Metadata {
            name: "params".into(),
            metadata,
        })
        .map_err(fail)?;
        let rig = toml::to_string(plant).map_err(|e| failed(path, e))?;
        w.write_metadata(&mcap::records::Metadata {
            name: "rig".into(),
            metadata: BTreeMap::from([("toml".to_string(), rig)]),
        })
        .map_err(fail)?;
        let hz = if geometry_hz.is_finite() {
            geometry_hz.clamp(0.1, 1000.0)
        } else {
            50.0
        };
        Ok(Self {
            writer: Some(w),
            path: path.to_path_buf(),
            tick_channel,
            event_channel,
            scene_channel,
            geometry_every_ticks: (1000.0 / hz).round().max(1.0) as u64,
            plant: *plant,
            sequence: 0,
            ticks: 0,
            line: String::with_capacity(4096),
        })
    }

    fn write(&mut self, channel: u16, time_s: f64) -> Result<(), RecordError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let ns = (time_s.max(0.0) * 1e9).round() as u64;
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, self.line.as_bytes())
            .map_err(|e| failed(&self.path, e))
    }
}

super::tick_sink_by_rows!(McapSink);

impl RowSink for McapSink {
    fn push_row(&mut self, row: &Row, events: &[EventRecord]) -> Result<(), RecordError> {
        for e in events {
            self.line.clear();
            self.line.push_str(&e.json);
            self.write(self.event_channel, e.time_s)?;
        }
        let time_s = row[0];
        self.line.clear();
        self.line.push('{');
        for (i, (sig, &v)) in SIGNALS.iter().zip(row).enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "\"{}\":", sig.name);
            json_number(&mut self.line, v);
        }
        self.line.push('}');
        self.write(self.tick_channel, time_s)?;
        if self.ticks.is_multiple_of(self.geometry_every_ticks) {
            let sc =
                sim::scene::Scene::of_row(row, &self.plant.arm, self.plant.contact.tool_radius_m);
            self.line.clear();
            let _ = write!(
                self.line,
                "{{\"arm_mm\":[[{},{}],[{},{}],[{},{}]],\"tool_radius_mm\":{}",
                sc.arm[0][0],
                sc.arm[0][1],
                sc.arm[1][0],
                sc.arm[1][1],
                sc.arm[2][0],
                sc.arm[2][1],
                sc.tool_radius_mm
            );
            match &sc.contact {
                Some(c) => {
                    let deg = |a: &sim::scene::Arrow| a.vector[1].atan2(a.vector[0]).to_degrees();
                    let _ = write!(
                        self.line,
                        ",\"contact_mm\":[{},{}],\"normal_estimated_deg\":{},\"normal_true_deg\":{}}}",
                        c.contact[0],
                        c.contact[1],
                        deg(&c.normal_estimated),
                        deg(&c.normal_true)
                    );
                }
                None => self.line.push_str(
                    ",\"contact_mm\":null,\"normal_estimated_deg\":null,\"normal_true_deg\":null}",
                ),
            }
            self.write(self.scene_channel, time_s)?;
        }
        self.ticks += 1;
        Ok(())
    }

    fn row_metrics(&mut self, m: &Metrics) -> Result<(), RecordError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let metadata = m
            .values()
            .map(|(spec, v)| (spec.key.to_string(), v.to_string()))
            .collect();
        w.write_metadata(&mcap::records::Metadata {
            name: "metrics".into(),
            metadata,
        })
        .map_err(|e| failed(&self.path, e))
    }

    fn finish_rows(&mut self) -> Result<(), RecordError> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(|e| failed(&self.path, e))?;
        }
        Ok(())
    }
}
