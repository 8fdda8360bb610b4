//! Parameter sets: the shipped presets and user parameter files.

use crate::error::{FileError, parse, read};
use control::{
    ControllerParams, EstimationParams, ForceParams, MonitorParams, MotionParams, RecoveryParams,
    SafetyParams, SequenceParams, VelocityParams,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name and text of every shipped preset (`assets/presets/*.toml`), compiled in.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "table-3.2-p-dob",
        include_str!("../../assets/presets/table-3.2-p-dob.toml"),
    ),
    (
        "table-3.2-dynamics-pi",
        include_str!("../../assets/presets/table-3.2-dynamics-pi.toml"),
    ),
    (
        "table-3.2-conventional-pi",
        include_str!("../../assets/presets/table-3.2-conventional-pi.toml"),
    ),
    (
        "3.3.1-cutoff-3hz",
        include_str!("../../assets/presets/3.3.1-cutoff-3hz.toml"),
    ),
    (
        "3.3.1-cutoff-6hz",
        include_str!("../../assets/presets/3.3.1-cutoff-6hz.toml"),
    ),
    (
        "3.3.2-dob-150",
        include_str!("../../assets/presets/3.3.2-dob-150.toml"),
    ),
    (
        "3.3.2-dob-200",
        include_str!("../../assets/presets/3.3.2-dob-200.toml"),
    ),
    (
        "3.3.2-dob-225",
        include_str!("../../assets/presets/3.3.2-dob-225.toml"),
    ),
    (
        "3.3.3-ktheta-0.005",
        include_str!("../../assets/presets/3.3.3-ktheta-0.005.toml"),
    ),
    (
        "3.3.3-ktheta-0.01",
        include_str!("../../assets/presets/3.3.3-ktheta-0.01.toml"),
    ),
    (
        "3.3.5-20n",
        include_str!("../../assets/presets/3.3.5-20n.toml"),
    ),
    (
        "3.3.5-20n-20mm-s",
        include_str!("../../assets/presets/3.3.5-20n-20mm-s.toml"),
    ),
    (
        "beyond-adaptive-k-theta",
        include_str!("../../assets/presets/beyond-adaptive-k-theta.toml"),
    ),
    (
        "beyond-adaptive-f-bias",
        include_str!("../../assets/presets/beyond-adaptive-f-bias.toml"),
    ),
    (
        "beyond-chatter-dob",
        include_str!("../../assets/presets/beyond-chatter-dob.toml"),
    ),
    (
        "beyond-adaptive-all",
        include_str!("../../assets/presets/beyond-adaptive-all.toml"),
    ),
    (
        "beyond-motion-gate",
        include_str!("../../assets/presets/beyond-motion-gate.toml"),
    ),
];

/// The preset `run` uses without `--preset` or `--params`.
pub const DEFAULT_PRESET: &str = "table-3.2-p-dob";

/// A parameter file or preset that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// No shipped preset has this name.
    #[error("unknown preset {name:?}; the shipped presets are: {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The names there are.
        known: String,
    },
    /// The file cannot be read or parsed.
    #[error(transparent)]
    File(#[from] FileError),
    /// A value out of its range.
    #[error("{file}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        #[source]
        source: control::ParamError,
    },
}

/// Label and description of a parameter set.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresetMeta {
    /// Short label for tables ("P+DOB, g 200").
    pub label: String,
    /// Where in the thesis the set comes from.
    #[serde(default)]
    pub description: String,
}

/// What a parameter file holds: an optional `[preset]` table and the controller sections;
/// every key not given keeps its Table 3.2 P+DOB default.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsFile {
    preset: Option<PresetMeta>,
    #[serde(default)]
    force: ForceParams,
    #[serde(default)]
    velocity: VelocityParams,
    #[serde(default)]
    estimation: EstimationParams,
    #[serde(default)]
    sequence: SequenceParams,
    #[serde(default)]
    motion: MotionParams,
    #[serde(default)]
    recovery: RecoveryParams,
    #[serde(default)]
    safety: SafetyParams,
    #[serde(default)]
    monitor: MonitorParams,
}

/// A named, validated controller parameter set.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Label and description.
    pub meta: PresetMeta,
    /// The parameters.
    pub params: ControllerParams,
}

impl RunConfig {
    /// Parses and validates a parameter file's text; `file` names it in errors.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, ConfigError> {
        let f: ParamsFile = parse(file, text)?;
        let params = ControllerParams {
            force: f.force,
            velocity: f.velocity,
            estimation: f.estimation,
            sequence: f.sequence,
            motion: f.motion,
            recovery: f.recovery,
            safety: f.safety,
            monitor: f.monitor,
        };
        params.validate().map_err(|source| ConfigError::Invalid {
            file: file.to_string(),
            source,
        })?;
        let meta = f.preset.unwrap_or_else(|| PresetMeta {
            label: file.to_string(),
            description: String::new(),
        });
        Ok(Self { meta, params })
    }

    /// A shipped preset by name.
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        let text = PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| ConfigError::UnknownPreset {
                name: name.to_string(),
                known: PRESETS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        Self::from_toml(&format!("assets/presets/{name}.toml"), text)
    }

    /// A parameter file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let (file, text) = read(path)?;
        Self::from_toml(&file, &text)
    }
}

/// A parameter set as the text of a parameter file, with a `[preset]` label.
pub fn to_toml(label: &str, p: &ControllerParams) -> Result<String, toml::ser::Error> {
    #[derive(Serialize)]
    struct Out<'a> {
        preset: PresetMeta,
        #[serde(flatten)]
        params: &'a ControllerParams,
    }
    let out = Out {
        preset: PresetMeta {
            label: label.to_string(),
            description: "saved from the contourlab workbench".into(),
        },
        params: p,
    };
    toml::to_string(&out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::report;

    #[test]
    fn every_shipped_preset_loads() {
        for (name, _) in PRESETS {
            RunConfig::preset(name).unwrap();
        }
    }

    #[test]
    fn bad_files_name_file_key_and_reason() {
        let msg = |r: Result<RunConfig, ConfigError>| report(&r.unwrap_err());
        let e = msg(RunConfig::from_toml("p.toml", "[velocity]\nk_vv = 3.0\n"));
        assert!(
            e.contains("p.toml") && e.contains("k_vv") && e.contains("line 2"),
            "{e}"
        );
        let e = msg(RunConfig::from_toml(
            "p.toml",
            "[velocity]\nk_v = \"ten\"\n",
        ));
        assert!(e.contains("p.toml") && e.contains("k_v"), "{e}");
        let e = msg(RunConfig::from_toml(
            "p.toml",
            "[velocity]\ng_dob_rad_s = -5.0\n",
        ));
        assert!(
            e.contains("velocity.g_dob_rad_s") && e.contains("-5"),
            "{e}"
        );
        let e = msg(RunConfig::from_toml("p.toml", "[velocity]\nk_v = nan\n"));
        assert!(e.contains("velocity.k_v") && e.contains("NaN"), "{e}");
        let e = msg(RunConfig::preset("nope"));
        assert!(e.contains("table-3.2-p-dob"), "{e}");
    }

    #[test]
    fn saved_files_load_back_to_the_same_set() {
        let mut p = RunConfig::preset("table-3.2-dynamics-pi").unwrap().params;
        p.velocity.k_v = 123.25;
        let text = to_toml("x", &p).unwrap();
        let back = RunConfig::from_toml("saved.toml", &text).unwrap();
        assert_eq!(back.params, p);
        assert_eq!(back.meta.label, "x");
        let e = RunConfig::preset("nope").unwrap_err().to_string();
        assert!(e.contains("table-3.2-p-dob"), "{e}");
    }
}
