//! A file recording read back: the rows of the signal table with their ticks, the parameter
//! set, the rig, the events and the metrics that [`super::RrdSink`] wrote into it (what
//! `contourlab export` converts). Nothing is re-simulated: every number comes from the file.
//!
//! A recording in parts (`run.rrd`, `run.2.rrd`, ...) is read part after part. The events and
//! documents are read in a first pass ([`Recording::open`]), the rows in a second
//! ([`Recording::for_each_row`]), so that memory holds one chunk of rows at a time however long
//! the recording.

use super::{
    COLUMNS_PATH, EVENTS_JSON_PATH, METRICS_JSON_PATH, PARAMS_PATH, RIG_PATH, TABLE_PATH,
    TICK_TIMELINE, part_path,
};
use crate::formats::EventRecord;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use sim::signals::{Row, SIGNALS_LEN};
use std::path::{Path, PathBuf};

/// Why a recording cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A Rerun recording without the table of signals (`run/table`).
    #[error(
        "{path}: holds no table of signals (`run/table`): not a file recording of this \
         version of contourlab (an older one's, or another program's; a contourlab \
         recording's CSV has every column)"
    )]
    NoTable {
        /// The file.
        path: PathBuf,
    },
    /// Not a Rerun recording, or one whose contents are not what contourlab writes.
    #[error("{path}: {why}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
}

/// What a recording holds besides its rows.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Its files, first part first.
    pub parts: Vec<PathBuf>,
    /// The parameter set in force when it began, as a parameter file.
    pub params_toml: String,
    /// The rig, as a rig file.
    pub rig_toml: String,
    /// The run's events in the order they were written.
    pub events: Vec<EventRecord>,
    /// The runs' metrics as JSON (`run --json`'s), each with the tick it follows, in the
    /// order written (one per run that ended while recording).
    pub metrics: Vec<(u64, String)>,
    /// How many rows the recording holds.
    pub rows: u64,
}

fn format_error(path: &Path, why: impl std::fmt::Display) -> ReadError {
    ReadError::Format {
        path: path.to_path_buf(),
        why: why.to_string(),
    }
}

/// rerun's decoder over the file `path`.
fn decode(
    path: &Path,
) -> Result<
    rerun::external::re_log_encoding::DecoderIterator<LogMsg, std::io::BufReader<std::fs::File>>,
    ReadError,
> {
    let file = std::fs::File::open(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| format_error(path, format!("not a Rerun recording: {e}")))
}

/// Every chunk of a recording's stores of kind Recording, in the order written (what every
/// reader of an `.rrd` here goes through).
pub(crate) fn for_each_chunk(
    path: &Path,
    mut f: impl FnMut(&Chunk) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    let decoder = decode(path)?;
    let not_rrd =
        |e: &dyn std::fmt::Display| format_error(path, format!("not a Rerun recording: {e}"));
    for msg in decoder {
        let msg = msg.map_err(|e| not_rrd(&e))?;
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg else {
            continue;
        };
        if store_id.kind() != rerun::StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow_msg).map_err(|e| not_rrd(&e))?;
        f(&chunk)?;
    }
    Ok(())
}

/// What an `.rrd` file's footer says of it ([`footer_index`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FooterIndex {
    /// Data chunks in the file (every store's), decoded one by one.
    pub chunks: u64,
    /// Chunks its footer indexes (0: no footer, a file cut short).
    pub indexed: u64,
    /// Manifests in the footer (one per store with data).
    pub manifests: usize,
}

/// Decodes every message of the `.rrd` file `path` and reads its footer: a complete file
/// indexes every chunk it holds (what `rerun rrd verify` requires besides the chunks decoding).
pub fn footer_index(path: &Path) -> Result<FooterIndex, ReadError> {
    let mut decoder = decode(path)?;
    let not_rrd =
        |e: &dyn std::fmt::Display| format_error(path, format!("not a Rerun recording: {e}"));
    let mut chunks = 0;
    for msg in decoder.by_ref() {
        if let LogMsg::ArrowMsg(..) = msg.map_err(|e| not_rrd(&e))? {
            chunks += 1;
        }
    }
    let manifests = decoder.rrd_manifests().map_err(|e| not_rrd(&e))?;
    Ok(FooterIndex {
        chunks,
        indexed: manifests.iter().map(|m| m.data.num_rows() as u64).sum(),
        manifests: manifests.len(),
    })
}

/// A chunk's entity path without its leading `/` (`run/table`).
pub(crate) fn entity(chunk: &Chunk) -> String {
    chunk
        .entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

/// The texts of one string component of a chunk, a row at a time.
fn texts(chunk: &Chunk, component: impl Into<rerun::ComponentIdentifier>) -> Vec<String> {
    chunk
        .iter_slices::<String>(component.into())
        .map(|row| {
            row.first()
                .map(|s| s.as_str().to_string())
                .unwrap_or_default()
        })
        .collect()
}

impl Recording {
    /// Reads the documents and events of the recording whose first part is `first`, and checks
    /// that it holds the table of this version of contourlab.
    pub fn open(first: &Path) -> Result<Self, ReadError> {
        let mut parts = vec![first.to_path_buf()];
        loop {
            let next = part_path(first, parts.len() as u32 + 1);
            if !next.exists() {
                break;
            }
            parts.push(next);
        }
        let mut rec = Recording {
            parts: parts.clone(),
            ..Self::default()
        };
        let text = rerun::TextDocument::descriptor_text().component;
        let mut columns = None;
        for part in &parts {
            for_each_chunk(part, |chunk| {
                match entity(chunk).as_str() {
                    COLUMNS_PATH => columns = texts(chunk, text).into_iter().next(),
                    PARAMS_PATH => {
                        if let Some(t) = texts(chunk, text).into_iter().next() {
                            rec.params_toml = t;
                        }
                    }
                    RIG_PATH => {
                        if let Some(t) = texts(chunk, text).into_iter().next() {
                            rec.rig_toml = t;
                        }
                    }
                    EVENTS_JSON_PATH => {
                        for (json, text) in
                            texts(chunk, "json").into_iter().zip(texts(chunk, "text"))
                        {
                            let v: serde_json::Value = serde_json::from_str(&json)
                                .map_err(|e| format_error(part, format!("an event's JSON: {e}")))?;
                            rec.events.push(EventRecord {
                                tick: v["tick"].as_u64().unwrap_or(0),
                                time_s: v["time_s"].as_f64().unwrap_or(f64::NAN),
                                json,
                                text,
                            });
                        }
                    }
                    METRICS_JSON_PATH => {
                        for (json, after) in texts(chunk, "json")
                            .into_iter()
                            .zip(texts(chunk, "after_tick"))
                        {
                            rec.metrics.push((after.parse().unwrap_or(u64::MAX), json));
                        }
                    }
                    TABLE_PATH => rec.rows += chunk.num_rows() as u64,
                    _ => {}
                }
                Ok(())
            })?;
        }
        let header = sim::sink::csv_header();
        match columns {
            None => Err(ReadError::NoTable {
                path: first.to_path_buf(),
            }),
            Some(c) if c != header => Err(format_error(
                first,
                format!(
                    "its columns are not this version's: it has\n  {c}\nthis version writes\n  \
                     {header}"
                ),
            )),
            Some(_) => Ok(rec),
        }
    }

    /// Every row of the table in the order written, with its tick, given to `f`; an error if
    /// fewer rows could be read than the table holds (a component of another type).
    pub fn for_each_row(
        &self,
        mut f: impl FnMut(u64, &Row) -> Result<(), ReadError>,
    ) -> Result<(), ReadError> {
        let mut read = 0u64;
        let scalars = rerun::Scalars::descriptor_scalars().component;
        let timeline = rerun::TimelineName::from(TICK_TIMELINE);
        for part in &self.parts {
            for_each_chunk(part, |chunk| {
                if entity(chunk) != TABLE_PATH {
                    return Ok(());
                }
                let ticks = chunk
                    .timelines()
                    .get(&timeline)
                    .map(|t| t.times_raw().to_vec())
                    .ok_or_else(|| format_error(part, "the table has no tick timeline"))?;
                // A chunk's rows do not come back in the order they were sent (seen: sorted by
                // `sim_time`, which starts again at every Reset): the tick, which goes on,
                // gives back the order they were written.
                let mut rows: Vec<(i64, &[f64])> = ticks
                    .iter()
                    .copied()
                    .zip(chunk.iter_slices::<f64>(scalars))
                    .collect();
                rows.sort_by_key(|&(tick, _)| tick);
                let mut row: Row = [0.0; SIGNALS_LEN];
                for (tick, values) in rows {
                    if values.len() != SIGNALS_LEN {
                        return Err(format_error(
                            part,
                            format!(
                                "a row of the table at tick {tick} has {} values, not {SIGNALS_LEN}",
                                values.len()
                            ),
                        ));
                    }
                    row.copy_from_slice(values);
                    read += 1;
                    f(tick as u64, &row)?;
                }
                Ok(())
            })?;
        }
        if read != self.rows {
            return Err(format_error(
                &self.parts[0],
                format!(
                    "{read} rows of the table could be read of the {} it holds",
                    self.rows
                ),
            ));
        }
        Ok(())
    }
}
