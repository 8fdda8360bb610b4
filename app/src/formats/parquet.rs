//! Parquet recordings (pandas, polars, DuckDB): a row per tick, a `double` column per signal
//! of the signal table named as the CSV's (its unit in the field's metadata, `unit`), in row
//! groups of [`ROW_GROUP_TICKS`]; the parameter set (`params`: the set as a parameter file),
//! the rig (`rig`), the metrics (`metrics`: JSON, when the run ends) and the run's events
//! (`events`: one JSON object per line, as the events file) as the file's key-value metadata.
//! Uncompressed (no codec is built).

use super::{EventRecord, RowSink};
use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use control::ControllerParams;
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use sim::signals::{Row, SIGNALS};
use sim::{Metrics, PlantParams, RecordError};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Ticks per row group (and per batch written).
pub const ROW_GROUP_TICKS: usize = 65_536;

/// Writes a Parquet file a row group at a time.
pub struct ParquetSink {
    writer: Option<ArrowWriter<std::fs::File>>,
    schema: Arc<Schema>,
    path: PathBuf,
    columns: Vec<Vec<f64>>,
    /// The events so far, one JSON object per line.
    events: String,
}

fn failed(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

impl ParquetSink {
    /// Creates `path` (refused if it exists) with its schema and metadata.
    pub fn create(
        path: &Path,
        params: &ControllerParams,
        plant: &PlantParams,
    ) -> Result<Self, RecordError> {
        let file = sim::sink::create_new(path)?;
        let fields: Vec<Field> = SIGNALS
            .iter()
            .map(|s| {
                Field::new(s.name, DataType::Float64, false)
                    .with_metadata(HashMap::from([("unit".to_string(), s.unit.to_string())]))
            })
            .collect();
        let schema = Arc::new(Schema::new(fields));
        let kv = vec![
            KeyValue::new(
                "params".into(),
                sim::to_toml("recording", params).map_err(|e| failed(path, e))?,
            ),
            KeyValue::new(
                "rig".into(),
                toml::to_string(plant).map_err(|e| failed(path, e))?,
            ),
        ];
        let props = parquet::file::properties::WriterProperties::builder()
            .set_max_row_group_row_count(Some(ROW_GROUP_TICKS))
            .set_key_value_metadata(Some(kv))
            .build();
        let writer =
            ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| failed(path, e))?;
        Ok(Self {
            writer: Some(writer),
            schema,
            path: path.to_path_buf(),
            columns: (0..SIGNALS.len())
                .map(|_| Vec::with_capacity(ROW_GROUP_TICKS))
                .collect(),
            events: String::new(),
        })
    }

    fn write_batch(&mut self) -> Result<(), RecordError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.columns[0].is_empty() {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| Arc::new(Float64Array::from(std::mem::take(c))) as ArrayRef)
            .collect();
        let batch =
            RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| failed(&self.path, e))?;
        w.write(&batch).map_err(|e| failed(&self.path, e))
    }
}

super::tick_sink_by_rows!(ParquetSink);

impl RowSink for ParquetSink {
    fn push_row(&mut self, row: &Row, events: &[EventRecord]) -> Result<(), RecordError> {
        for e in events {
            self.events.push_str(&e.json);
            self.events.push('\n');
        }
        for (c, &v) in self.columns.iter_mut().zip(row) {
            c.push(v);
        }
        if self.columns[0].len() >= ROW_GROUP_TICKS {
            self.write_batch()?;
        }
        Ok(())
    }

    fn row_metrics(&mut self, m: &Metrics) -> Result<(), RecordError> {
        let json = serde_json::to_string(m).map_err(|e| failed(&self.path, e))?;
        if let Some(w) = self.writer.as_mut() {
            w.append_key_value_metadata(KeyValue::new("metrics".into(), json));
        }
        Ok(())
    }

    fn finish_rows(&mut self) -> Result<(), RecordError> {
        self.write_batch()?;
        if let Some(mut w) = self.writer.take() {
            w.append_key_value_metadata(KeyValue::new(
                "events".into(),
                std::mem::take(&mut self.events),
            ));
            w.close().map_err(|e| failed(&self.path, e))?;
        }
        Ok(())
    }
}
