//! MATLAB `.mat` recordings (Level 5, uncompressed; no HDF5): one struct `recording` with a
//! column vector (double) per signal of the signal table, `units` (a struct of the signals'
//! units as text), `params` (the parameter set, a struct per section as in a parameter file),
//! `metrics` (the run's metrics, numbers or text) and `events` (the events' lines as a cell
//! column of text). Opened by `scipy.io.loadmat` and MATLAB's `load`.
//!
//! The columns are kept in memory until the run ends (8 bytes per signal and tick: 47 signals
//! of a 150 s run are 56 MB), then written whole.

use super::{EventRecord, RowSink};
use control::{ControllerParams, PARAMS};
use sim::signals::{Row, SIGNALS};
use sim::{Metrics, RecordError};
use std::io::Write;
use std::path::{Path, PathBuf};

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_CELL: u32 = 1;
const MX_STRUCT: u32 = 2;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;
/// Field names are at most 63 bytes (MATLAB's `namelengthmax`).
const FIELD_NAME_BYTES: usize = 64;

/// A value of the file.
enum Value {
    /// A column of doubles.
    Column(Vec<f64>),
    /// Text (a 1×n char array).
    Text(String),
    /// A 1×1 struct.
    Struct(Vec<(String, Value)>),
    /// A column of text cells.
    Cells(Vec<String>),
}

/// One data element: tag and data, padded to 8 bytes.
fn element(out: &mut Vec<u8>, ty: u32, data: &[u8]) {
    out.extend_from_slice(&ty.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len().next_multiple_of(8), 0);
}

fn matrix(name: &str, v: &Value) -> Vec<u8> {
    let mut body = Vec::new();
    let header = |body: &mut Vec<u8>, class: u32, dims: [i32; 2]| {
        let flags: Vec<u8> = [class, 0]
            .iter()
            .flat_map(|x: &u32| x.to_le_bytes())
            .collect();
        element(body, MI_UINT32, &flags);
        let d: Vec<u8> = dims.iter().flat_map(|x| x.to_le_bytes()).collect();
        element(body, MI_INT32, &d);
        element(body, MI_INT8, name.as_bytes());
    };
    match v {
        Value::Column(xs) => {
            header(&mut body, MX_DOUBLE, [xs.len() as i32, 1]);
            let data: Vec<u8> = xs.iter().flat_map(|x| x.to_le_bytes()).collect();
            element(&mut body, MI_DOUBLE, &data);
        }
        Value::Text(t) => {
            let units: Vec<u16> = t.encode_utf16().collect();
            header(&mut body, MX_CHAR, [1, units.len() as i32]);
            let data: Vec<u8> = units.iter().flat_map(|u| u.to_le_bytes()).collect();
            element(&mut body, MI_UINT16, &data);
        }
        Value::Struct(fields) => {
            header(&mut body, MX_STRUCT, [1, 1]);
            element(
                &mut body,
                MI_INT32,
                &(FIELD_NAME_BYTES as i32).to_le_bytes(),
            );
            let mut names = Vec::with_capacity(fields.len() * FIELD_NAME_BYTES);
            for (n, _) in fields {
                let mut b = n.as_bytes().to_vec();
                b.truncate(FIELD_NAME_BYTES - 1);
                b.resize(FIELD_NAME_BYTES, 0);
                names.extend_from_slice(&b);
            }
            element(&mut body, MI_INT8, &names);
            for (_, f) in fields {
                body.extend_from_slice(&matrix("", f));
            }
        }
        Value::Cells(texts) => {
            header(&mut body, MX_CELL, [texts.len() as i32, 1]);
            for t in texts {
                body.extend_from_slice(&matrix("", &Value::Text(t.clone())));
            }
        }
    }
    let mut out = Vec::with_capacity(body.len() + 8);
    out.extend_from_slice(&MI_MATRIX.to_le_bytes());
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// The 128-byte header of a Level 5 MAT-file.
fn file_header() -> Vec<u8> {
    let mut text = format!(
        "MATLAB 5.0 MAT-file, Platform: contourlab {}, Created by: contourlab",
        env!("CARGO_PKG_VERSION")
    )
    .into_bytes();
    text.resize(116, b' ');
    text.extend_from_slice(&[0u8; 8]);
    text.extend_from_slice(&0x0100u16.to_le_bytes());
    text.extend_from_slice(b"IM");
    text
}

/// A MATLAB name: letters, digits and `_`, starting with a letter.
fn field_name(s: &str) -> String {
    let mut n: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !n.starts_with(|c: char| c.is_ascii_alphabetic()) {
        n.insert(0, 'x');
    }
    n
}

/// The parameter set as a struct per section (`params.velocity.k_v`), plus the tangent law.
fn params_value(p: &ControllerParams) -> Value {
    let mut sections: Vec<(String, Vec<(String, Value)>)> = Vec::new();
    for spec in PARAMS {
        let (section, key) = spec.path.split_once('.').unwrap_or(("", spec.path));
        let v = Value::Column(vec![(spec.get)(p)]);
        match sections.iter_mut().find(|(s, _)| s == section) {
            Some((_, fields)) => fields.push((field_name(key), v)),
            None => sections.push((section.to_string(), vec![(field_name(key), v)])),
        }
    }
    let controller = Value::Text(p.velocity.controller.label().to_string());
    match sections.iter_mut().find(|(s, _)| s == "velocity") {
        Some((_, fields)) => fields.push(("controller".into(), controller)),
        None => sections.push(("velocity".into(), vec![("controller".into(), controller)])),
    }
    Value::Struct(
        sections
            .into_iter()
            .map(|(s, f)| (field_name(&s), Value::Struct(f)))
            .collect(),
    )
}

/// Collects a run and writes it as a `.mat` file when it ends.
pub struct MatSink {
    file: Option<std::fs::File>,
    path: PathBuf,
    columns: Vec<Vec<f64>>,
    params: ControllerParams,
    metrics: Option<Metrics>,
    events: Vec<String>,
}

impl MatSink {
    /// Creates `path` (refused if it exists); the file is written when the sink finishes.
    pub fn create(path: &Path, params: &ControllerParams) -> Result<Self, RecordError> {
        let file = sim::sink::create_new(path)?;
        Ok(Self {
            file: Some(file),
            path: path.to_path_buf(),
            columns: vec![Vec::new(); SIGNALS.len()],
            params: *params,
            metrics: None,
            events: Vec::new(),
        })
    }

    fn contents(&mut self) -> Value {
        let mut fields: Vec<(String, Value)> = SIGNALS
            .iter()
            .zip(self.columns.iter_mut())
            .map(|(s, c)| (s.name.to_string(), Value::Column(std::mem::take(c))))
            .collect();
        fields.push((
            "units".into(),
            Value::Struct(
                SIGNALS
                    .iter()
                    .map(|s| (s.name.to_string(), Value::Text(s.unit.to_string())))
                    .collect(),
            ),
        ));
        fields.push(("params".into(), params_value(&self.params)));
        if let Some(m) = &self.metrics {
            let metrics = m
                .values()
                .map(|(spec, v)| {
                    let v = match v {
                        sim::MetricValue::Number(x) => Value::Column(vec![x]),
                        v => Value::Text(v.to_string()),
                    };
                    (field_name(spec.key), v)
                })
                .collect();
            fields.push(("metrics".into(), Value::Struct(metrics)));
        }
        fields.push((
            "events".into(),
            Value::Cells(std::mem::take(&mut self.events)),
        ));
        Value::Struct(fields)
    }
}

super::tick_sink_by_rows!(MatSink);

impl RowSink for MatSink {
    fn push_row(&mut self, row: &Row, events: &[EventRecord]) -> Result<(), RecordError> {
        for e in events {
            self.events
                .push(format!("{} {:.3} s {}", e.tick, e.time_s, e.text));
        }
        for (c, &v) in self.columns.iter_mut().zip(row) {
            c.push(v);
        }
        Ok(())
    }

    fn row_metrics(&mut self, m: &Metrics) -> Result<(), RecordError> {
        self.metrics = Some(m.clone());
        Ok(())
    }

    fn finish_rows(&mut self) -> Result<(), RecordError> {
        let Some(mut file) = self.file.take() else {
            return Ok(());
        };
        let value = self.contents();
        let mut bytes = file_header();
        bytes.extend_from_slice(&matrix("recording", &value));
        file.write_all(&bytes)
            .and_then(|()| file.flush())
            .map_err(|source| RecordError::Write {
                path: self.path.clone(),
                source,
            })
    }
}
