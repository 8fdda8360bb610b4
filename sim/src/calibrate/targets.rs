//! Calibration targets: what a simulated rig should show, as a file of metric conditions on
//! the runs of shipped presets (`assets/calibration/section-3.3.toml`).

use crate::error::{FileError, invalid, parse, read};
use crate::metrics::{MetricType, metric_keys, metric_spec};
use crate::rig_params::PlantParams;
use crate::workpiece::Workpiece;
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

/// The shipped targets: the claims of Section 3.3.
pub const SECTION_3_3_TOML: &str = include_str!("../../../assets/calibration/section-3.3.toml");

/// One target as the file writes it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct TargetFile {
    name: String,
    preset: String,
    workpiece: Option<String>,
    metric: String,
    #[serde(default = "default_duration")]
    duration_s: f64,
    #[serde(default = "default_weight")]
    weight: f64,
    #[serde(default)]
    note: String,
    scale: Option<f64>,
    value: Option<f64>,
    tolerance: Option<f64>,
    at_most: Option<f64>,
    at_least: Option<f64>,
    greater_than: Option<String>,
    smaller_than: Option<String>,
    ratio_to: Option<String>,
    is: Option<bool>,
    none: Option<bool>,
    equals: Option<String>,
}

fn default_duration() -> f64 {
    150.0
}

fn default_weight() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetsFile {
    #[serde(default)]
    seeds: Vec<u64>,
    workpiece: Option<String>,
    target: Vec<TargetFile>,
}

/// What a target asks of its metric.
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// Within `tolerance` of `value`.
    Near {
        /// The value.
        value: f64,
        /// How far from it still holds.
        tolerance: f64,
    },
    /// At most this.
    AtMost(f64),
    /// At least this.
    AtLeast(f64),
    /// Within a range.
    Between(f64, f64),
    /// Larger than another target's metric (same seed).
    GreaterThan(usize),
    /// Smaller than another target's metric (same seed).
    SmallerThan(usize),
    /// Its ratio to another target's metric (same seed) within bounds (either may be open).
    Ratio {
        /// The other target.
        to: usize,
        /// Smallest ratio that holds.
        at_least: Option<f64>,
        /// Largest ratio that holds.
        at_most: Option<f64>,
    },
    /// A yes/no metric is this.
    Is(bool),
    /// An optional metric is absent (`true`) or present (`false`).
    None(bool),
    /// A text metric is this (a stop's kind: `stop_kind = "velocity_limit"`).
    Equals(String),
}

/// One target: a condition on a metric of a preset's run.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Unique name (relations refer to it).
    pub name: String,
    /// The shipped preset that runs.
    pub preset: String,
    /// The workpiece it runs on: a shipped workpiece's name (`wedge-30`) or a file (relative
    /// to the targets file once [`Targets::load`] resolved it); `None`: the calibration's
    /// default workpiece (the thesis piece, or `calibrate --workpiece`).
    pub workpiece: Option<String>,
    /// The metric (a key of `run --json`'s metrics).
    pub metric: String,
    /// Simulated duration of the run, s.
    pub duration_s: f64,
    /// Weight in the score.
    pub weight: f64,
    /// What the thesis says, for the table.
    pub note: String,
    /// What one unit of shortfall weighs in the score (the bound's size, or 1, by default).
    pub scale: Option<f64>,
    /// The condition.
    pub condition: Condition,
}

/// A targets file.
#[derive(Clone, Debug, PartialEq)]
pub struct Targets {
    /// The file, as errors name it.
    pub file: String,
    /// Seeds the file asks for (the command line may override).
    pub seeds: Vec<u64>,
    /// The targets, in file order.
    pub targets: Vec<Target>,
}

impl Targets {
    /// The shipped targets.
    pub fn shipped() -> Result<Self, FileError> {
        Self::from_toml("assets/calibration/section-3.3.toml", SECTION_3_3_TOML)
    }

    /// Reads a targets file; a `workpiece` that is a relative file name is taken relative to
    /// the targets file's folder.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        let mut t = Self::from_toml(&file, &text)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        for target in &mut t.targets {
            // A file beside the targets file wins over a shipped name, as `--workpiece` does.
            if let Some(w) = &mut target.workpiece
                && Path::new(w.as_str()).is_relative()
                && (!is_shipped_workpiece(w) || dir.join(w.as_str()).exists())
            {
                *w = dir.join(w.as_str()).display().to_string();
            }
        }
        Ok(t)
    }

    /// Parses and checks a targets file's text; `file` names it in errors.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, FileError> {
        let f: TargetsFile = parse(file, text)?;
        let names: Vec<&str> = f.target.iter().map(|t| t.name.as_str()).collect();
        let index_of = |field: &str, i: usize, other: &str| {
            names.iter().position(|n| *n == other).ok_or_else(|| {
                invalid(
                    file,
                    format!("target {} ({}).{field}", i + 1, names[i]),
                    other,
                    "no target has this name",
                )
            })
        };
        let mut targets = Vec::with_capacity(f.target.len());
        for (i, t) in f.target.iter().enumerate() {
            let at = |field: &str| format!("target {} ({}).{field}", i + 1, t.name);
            if names[..i].contains(&t.name.as_str()) {
                return Err(invalid(file, at("name"), &t.name, "names must be unique"));
            }
            if crate::presets::RunConfig::preset(&t.preset).is_err() {
                return Err(invalid(
                    file,
                    at("preset"),
                    &t.preset,
                    "not a shipped preset (see `contourlab presets`)",
                ));
            }
            let Some(spec) = metric_spec(&t.metric) else {
                return Err(invalid(
                    file,
                    at("metric"),
                    &t.metric,
                    format!(
                        "not a metric; the metrics are: {}",
                        metric_keys().collect::<Vec<_>>().join(", ")
                    ),
                ));
            };
            if !(t.duration_s.is_finite() && t.duration_s > 0.0 && t.duration_s <= 3600.0) {
                return Err(invalid(
                    file,
                    at("duration_s"),
                    t.duration_s,
                    "must be in (0, 3600]",
                ));
            }
            if !(t.weight.is_finite() && t.weight >= 0.0) {
                return Err(invalid(
                    file,
                    at("weight"),
                    t.weight,
                    "must be finite and >= 0",
                ));
            }
            let condition = match (
                (t.value, t.tolerance),
                (t.at_least, t.at_most),
                (&t.greater_than, &t.smaller_than, &t.ratio_to),
                (t.is, t.none, &t.equals),
            ) {
                ((Some(value), tol), (None, None), (None, None, None), (None, None, None)) => {
                    Condition::Near {
                        value,
                        tolerance: tol.unwrap_or(0.0).abs(),
                    }
                }
                ((None, None), (lo, hi), (None, None, Some(to)), (None, None, None))
                    if lo.is_some() || hi.is_some() =>
                {
                    Condition::Ratio {
                        to: index_of("ratio_to", i, to)?,
                        at_least: lo,
                        at_most: hi,
                    }
                }
                ((None, None), (Some(lo), Some(hi)), (None, None, None), (None, None, None)) => {
                    Condition::Between(lo, hi)
                }
                ((None, None), (Some(lo), None), (None, None, None), (None, None, None)) => {
                    Condition::AtLeast(lo)
                }
                ((None, None), (None, Some(hi)), (None, None, None), (None, None, None)) => {
                    Condition::AtMost(hi)
                }
                ((None, None), (None, None), (Some(o), None, None), (None, None, None)) => {
                    Condition::GreaterThan(index_of("greater_than", i, o)?)
                }
                ((None, None), (None, None), (None, Some(o), None), (None, None, None)) => {
                    Condition::SmallerThan(index_of("smaller_than", i, o)?)
                }
                ((None, None), (None, None), (None, None, None), (Some(b), None, None)) => {
                    Condition::Is(b)
                }
                ((None, None), (None, None), (None, None, None), (None, Some(b), None)) => {
                    Condition::None(b)
                }
                ((None, None), (None, None), (None, None, None), (None, None, Some(p))) => {
                    if spec.kind != MetricType::Text {
                        return Err(invalid(
                            file,
                            at("equals"),
                            p,
                            "equals is for text metrics (stop_kind); give numbers a value, \
                             at_least or at_most",
                        ));
                    }
                    if spec.key == "stop_kind" && control::StopKind::from_name(p).is_none() {
                        return Err(invalid(
                            file,
                            at("equals"),
                            p,
                            format!(
                                "not a stop kind; the kinds are: {}",
                                control::StopKind::ALL
                                    .iter()
                                    .map(|k| k.name())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        ));
                    }
                    Condition::Equals(p.clone())
                }
                _ => {
                    return Err(invalid(
                        file,
                        format!("target {} ({})", i + 1, t.name),
                        "its conditions",
                        "give one condition: value (and tolerance), at_least and/or at_most, \
                         greater_than, smaller_than, ratio_to (with at_least and/or at_most), \
                         is, none or equals",
                    ));
                }
            };
            let workpiece = t.workpiece.clone().or_else(|| f.workpiece.clone());
            if workpiece.as_deref() == Some("") {
                return Err(invalid(
                    file,
                    at("workpiece"),
                    "\"\"",
                    "name a shipped workpiece (`contourlab workpieces`) or a workpiece file",
                ));
            }
            targets.push(Target {
                name: t.name.clone(),
                preset: t.preset.clone(),
                workpiece,
                metric: t.metric.clone(),
                duration_s: t.duration_s,
                weight: t.weight,
                note: t.note.clone(),
                scale: t.scale.filter(|s| s.is_finite() && *s > 0.0),
                condition,
            });
        }
        if targets.is_empty() {
            return Err(invalid(
                file,
                "target",
                "[]",
                "a targets file needs a target",
            ));
        }
        Ok(Self {
            file: file.to_string(),
            seeds: f.seeds,
            targets,
        })
    }
}

/// Whether a target's `workpiece` names a shipped workpiece (a name of
/// [`crate::workpiece::LIBRARY`], no extension) rather than a file.
pub fn is_shipped_workpiece(spec: &str) -> bool {
    Path::new(spec).extension().is_none()
        && crate::workpiece::LIBRARY
            .iter()
            .any(|(stem, _)| *stem == spec)
}

/// The workpieces a set of targets runs on, loaded once: the default (for targets that name
/// none) and each one a target names, in first-use order.
#[derive(Clone, Debug)]
pub struct TargetWorkpieces {
    entries: Vec<(Option<String>, Arc<Workpiece>)>,
}

impl TargetWorkpieces {
    /// Only the default: every target runs on `default` (for targets that name no workpiece).
    pub fn single(default: Arc<Workpiece>) -> Self {
        Self {
            entries: vec![(None, default)],
        }
    }

    /// Loads every workpiece `targets` name, checked against `plant`'s reach and start move
    /// like `run --workpiece`; errors name the targets file and the target's `workpiece` field,
    /// or the workpiece file and its field.
    pub fn load(
        targets: &Targets,
        default: Arc<Workpiece>,
        plant: &PlantParams,
    ) -> Result<Self, FileError> {
        let mut out = Self::single(default);
        for (i, t) in targets.targets.iter().enumerate() {
            let Some(spec) = &t.workpiece else { continue };
            if out.entries.iter().any(|(s, _)| s.as_ref() == Some(spec)) {
                continue;
            }
            let path = Path::new(spec.as_str());
            let known = path.exists() || is_shipped_workpiece(spec);
            let Some(loaded) = known
                .then(|| Workpiece::by_name_or_file(path, plant))
                .flatten()
            else {
                return Err(invalid(
                    &targets.file,
                    format!("target {} ({}).workpiece", i + 1, t.name),
                    spec,
                    "no such file, and no shipped workpiece of that name (`contourlab \
                     workpieces` lists them); a file name is relative to the targets file",
                ));
            };
            let (wp, _) = loaded?;
            out.entries.push((Some(spec.clone()), Arc::new(wp)));
        }
        Ok(out)
    }

    /// Index of the workpiece for a target's `workpiece` (0: the default); `None` for one
    /// that was not loaded.
    pub fn index(&self, spec: Option<&str>) -> Option<usize> {
        self.entries.iter().position(|(s, _)| s.as_deref() == spec)
    }

    /// The workpiece at `index` ([`TargetWorkpieces::index`]).
    pub fn get(&self, index: usize) -> Option<&Arc<Workpiece>> {
        self.entries.get(index).map(|(_, w)| w)
    }

    /// The default workpiece.
    pub fn default_workpiece(&self) -> &Arc<Workpiece> {
        &self.entries[0].1
    }
}
