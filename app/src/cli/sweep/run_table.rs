//! `sweep --csv` and `--parquet`: the sweep's runs as one table, a row per run (index, the
//! axes' values, rig sample, seed, every metric), written as CSV or as Parquet with the metrics'
//! units in its metadata.
use super::axis_paths;
use anyhow::{Context, Result};
use sim::sweep::SweepReport;
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One value of the run table.
#[derive(Clone, Debug, PartialEq)]
enum Cell {
    Number(f64),
    /// A metric's number, with its JSON text (which the CSV keeps).
    Metric(f64, String),
    Flag(bool),
    Text(String),
    Missing,
}

/// One row per run: number, the parameters' values, the rig's values (and its draw), the
/// seed, every metric (as the metrics' JSON has them: numbers, flags and text; lists as JSON
/// text). The CSV and Parquet files of a sweep are written from it.
pub(super) struct RunTable {
    columns: Vec<String>,
    rows: Vec<Vec<Cell>>,
}

impl RunTable {
    pub(super) fn of(report: &SweepReport) -> Result<Self> {
        let (params, rig) = axis_paths(report);
        let drawn = report.sweep.spec.rig_sampling.is_some();
        let mut columns: Vec<String> = ["index"]
            .iter()
            .chain(params.iter())
            .chain(rig.iter())
            .map(|s| (*s).to_string())
            .collect();
        if drawn {
            columns.push("rig_sample".into());
        }
        columns.push("seed".into());
        let fixed = columns.len();
        let mut rows = Vec::with_capacity(report.runs.len());
        for (i, r) in report.runs.iter().enumerate() {
            let v = serde_json::to_value(&r.metrics)?;
            let obj = v.as_object().context("metrics are an object")?;
            if i == 0 {
                columns.extend(obj.keys().cloned());
            }
            let mut row = vec![Cell::Number(r.index as f64)];
            row.extend(
                params
                    .iter()
                    .map(|a| r.params.get(*a).map_or(Cell::Missing, |v| Cell::Number(*v))),
            );
            row.extend(
                rig.iter()
                    .map(|a| r.rig.get(*a).map_or(Cell::Missing, |v| Cell::Number(*v))),
            );
            if drawn {
                row.push(
                    r.rig_sample
                        .map_or(Cell::Missing, |d| Cell::Number(d as f64)),
                );
            }
            row.push(Cell::Number(r.seed as f64));
            for k in &columns[fixed..] {
                row.push(match obj.get(k) {
                    None | Some(serde_json::Value::Null) => Cell::Missing,
                    Some(serde_json::Value::String(s)) => Cell::Text(s.clone()),
                    Some(serde_json::Value::Bool(b)) => Cell::Flag(*b),
                    Some(serde_json::Value::Number(n)) => n
                        .as_f64()
                        .map_or(Cell::Missing, |v| Cell::Metric(v, n.to_string())),
                    Some(x) => Cell::Text(x.to_string()),
                });
            }
            rows.push(row);
        }
        Ok(Self { columns, rows })
    }

    pub(super) fn write_csv(&self, path: &Path) -> Result<()> {
        let mut text = self.columns.join(",");
        text.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row
                .iter()
                .map(|c| match c {
                    Cell::Number(v) => format!("{v}"),
                    Cell::Metric(_, text) => text.clone(),
                    Cell::Flag(b) => b.to_string(),
                    Cell::Text(s) => csv_field(s),
                    Cell::Missing => String::new(),
                })
                .collect();
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        let mut f = sim::sink::create_new(path)?;
        f.write_all(text.as_bytes())
            .with_context(|| format!("{}: write failed", path.display()))?;
        Ok(())
    }

    /// Numbers as nullable doubles (index, seed and draw as unsigned integers), flags as
    /// booleans, text as UTF-8; a column's type is that of its first value present.
    pub(super) fn write_parquet(&self, path: &Path) -> Result<()> {
        use arrow_array::{
            ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array,
        };
        use arrow_schema::{DataType, Field, Schema};
        use sim::metrics::MetricType;
        let whole = ["index", "seed", "rig_sample"];
        let mut fields = Vec::with_capacity(self.columns.len());
        let mut arrays: Vec<ArrayRef> = Vec::with_capacity(self.columns.len());
        for (c, name) in self.columns.iter().enumerate() {
            let cells = self.rows.iter().map(|r| &r[c]);
            let spec = sim::metrics::metric_spec(name);
            // A metric's type is the table's (a column absent in every run keeps it); any other
            // column's, its first value's.
            let first = match spec.map(|m| m.kind) {
                Some(MetricType::Flag) => Some(&Cell::Flag(false)),
                Some(MetricType::Text) => Some(&Cell::Text(String::new())),
                Some(_) => Some(&Cell::Number(0.0)),
                None => cells.clone().find(|x| **x != Cell::Missing),
            };
            let (ty, array): (DataType, ArrayRef) = match first {
                Some(Cell::Flag(_)) => (
                    DataType::Boolean,
                    Arc::new(
                        cells
                            .map(|x| match x {
                                Cell::Flag(b) => Some(*b),
                                _ => None,
                            })
                            .collect::<BooleanArray>(),
                    ),
                ),
                Some(Cell::Text(_)) => (
                    DataType::Utf8,
                    Arc::new(
                        cells
                            .map(|x| match x {
                                Cell::Text(s) => Some(s.clone()),
                                Cell::Number(v) => Some(format!("{v}")),
                                Cell::Metric(_, text) => Some(text.clone()),
                                Cell::Flag(b) => Some(b.to_string()),
                                Cell::Missing => None,
                            })
                            .collect::<StringArray>(),
                    ),
                ),
                _ if whole.contains(&name.as_str()) => (
                    DataType::UInt64,
                    Arc::new(
                        cells
                            .map(|x| match x {
                                Cell::Number(v) | Cell::Metric(v, _) => Some(*v as u64),
                                _ => None,
                            })
                            .collect::<UInt64Array>(),
                    ),
                ),
                _ => (
                    DataType::Float64,
                    Arc::new(
                        cells
                            .map(|x| match x {
                                Cell::Number(v) | Cell::Metric(v, _) => Some(*v),
                                Cell::Flag(b) => Some(f64::from(u8::from(*b))),
                                _ => None,
                            })
                            .collect::<Float64Array>(),
                    ),
                ),
            };
            let mut field = Field::new(name, ty, true);
            if let Some(m) = spec.filter(|m| !m.unit.is_empty()) {
                field = field.with_metadata([("unit".to_string(), m.unit.to_string())].into());
            }
            fields.push(field);
            arrays.push(array);
        }
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), arrays)
            .with_context(|| format!("{}: cannot make the table", path.display()))?;
        let file = sim::sink::create_new(path)?;
        let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, None)
            .with_context(|| format!("{}: cannot start the Parquet file", path.display()))?;
        w.write(&batch)
            .and_then(|()| w.close().map(|_| ()))
            .with_context(|| format!("{}: write failed", path.display()))?;
        Ok(())
    }
}
