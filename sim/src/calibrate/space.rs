//! The calibration space: which values of the rig file vary, within which bounds, on a linear or
//! a log scale (`assets/calibration/space.toml`).

use crate::error::{FileError, invalid, parse, read};
use crate::rig_params::PlantParams;
use serde::Deserialize;
use std::path::Path;

/// The shipped space.
pub const SPACE_TOML: &str = include_str!("../../../assets/calibration/space.toml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VaryFile {
    path: String,
    min: f64,
    max: f64,
    #[serde(default)]
    log: bool,
    #[serde(default)]
    note: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpaceFile {
    vary: Vec<VaryFile>,
}

/// One varied value.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// Dotted path into the rig file; array elements by index (`friction.static_nm.0`).
    pub path: String,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Whether the search moves on a log scale.
    pub log: bool,
    /// Why it varies.
    pub note: String,
}

/// The value at normalised coordinate `u` of the range `min..=max` (0: `min`, 1: `max`;
/// clamped), on a log scale if `log`: the searches' coordinates (calibration and tuning).
pub fn scaled_value(min: f64, max: f64, log: bool, u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    if log {
        (min.ln() + u * (max.ln() - min.ln())).exp()
    } else {
        min + u * (max - min)
    }
}

/// The normalised coordinate of `x` in `min..=max` ([`scaled_value`]'s inverse; clamped, 0.5
/// where it is not a number).
pub fn scaled_coordinate(min: f64, max: f64, log: bool, x: f64) -> f64 {
    let u = if log {
        (x.ln() - min.ln()) / (max.ln() - min.ln())
    } else {
        (x - min) / (max - min)
    };
    if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

impl Dimension {
    /// The value at normalised coordinate `u` (0: `min`, 1: `max`; clamped).
    pub fn value(&self, u: f64) -> f64 {
        scaled_value(self.min, self.max, self.log, u)
    }

    /// The normalised coordinate of `x` (clamped to the bounds).
    pub fn coordinate(&self, x: f64) -> f64 {
        scaled_coordinate(self.min, self.max, self.log, x)
    }
}

/// The values a calibration may change.
#[derive(Clone, Debug, PartialEq)]
pub struct Space {
    /// The dimensions, in file order.
    pub dims: Vec<Dimension>,
}

impl Space {
    /// The shipped space.
    pub fn shipped() -> Result<Self, FileError> {
        Self::from_toml("assets/calibration/space.toml", SPACE_TOML)
    }

    /// Reads a space file.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        Self::from_toml(&file, &text)
    }

    /// Parses and checks a space file's text against the shipped rig's keys.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, FileError> {
        let f: SpaceFile = parse(file, text)?;
        let rig = toml::Value::try_from(PlantParams::from_toml("rig", crate::RIG_TOML)?)
            .map_err(|_| invalid(file, "vary", "", "the rig cannot be written as TOML"))?;
        let mut dims = Vec::with_capacity(f.vary.len());
        for (i, v) in f.vary.iter().enumerate() {
            let at = |k: &str| format!("vary {} ({}).{k}", i + 1, v.path);
            if lookup(&rig, &v.path)
                .and_then(toml::Value::as_float)
                .is_none()
            {
                return Err(invalid(
                    file,
                    at("path"),
                    &v.path,
                    "not a number of the rig file (arrays by index: friction.static_nm.0)",
                ));
            }
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                return Err(invalid(
                    file,
                    at("min"),
                    v.min,
                    "min and max must be finite, min < max",
                ));
            }
            if v.log && v.min <= 0.0 {
                return Err(invalid(file, at("min"), v.min, "a log scale needs min > 0"));
            }
            if dims.iter().any(|d: &Dimension| d.path == v.path) {
                return Err(invalid(file, at("path"), &v.path, "varied twice"));
            }
            dims.push(Dimension {
                path: v.path.clone(),
                min: v.min,
                max: v.max,
                log: v.log,
                note: v.note.clone(),
            });
        }
        if dims.is_empty() {
            return Err(invalid(file, "vary", "[]", "a space needs a value to vary"));
        }
        Ok(Self { dims })
    }

    /// The rig with the values at normalised coordinates `u` (one per dimension), validated.
    pub fn apply(&self, base: &PlantParams, u: &[f64]) -> Result<PlantParams, FileError> {
        let values: Vec<f64> = self.dims.iter().zip(u).map(|(d, &x)| d.value(x)).collect();
        self.apply_values(base, &values)
    }

    /// The rig with these values (one per dimension), validated.
    pub fn apply_values(
        &self,
        base: &PlantParams,
        values: &[f64],
    ) -> Result<PlantParams, FileError> {
        let bad = |what: String| invalid("calibration space", "vary", what, "cannot be applied");
        let mut v = toml::Value::try_from(base).map_err(|e| bad(e.to_string()))?;
        for (d, x) in self.dims.iter().zip(values) {
            let slot = lookup_mut(&mut v, &d.path).ok_or_else(|| bad(d.path.clone()))?;
            *slot = toml::Value::Float(*x);
        }
        let rig: PlantParams = v
            .try_into()
            .map_err(|e: toml::de::Error| bad(e.to_string()))?;
        rig.validate("calibration space")?;
        Ok(rig)
    }

    /// The values of `rig` along the dimensions.
    pub fn values_of(&self, rig: &PlantParams) -> Vec<f64> {
        let v = toml::Value::try_from(rig).ok();
        self.dims
            .iter()
            .map(|d| {
                v.as_ref()
                    .and_then(|v| lookup(v, &d.path))
                    .and_then(toml::Value::as_float)
                    .unwrap_or(f64::NAN)
            })
            .collect()
    }

    /// A rig file's text with the values of `rig` along the dimensions written in, every other
    /// line (comments and reasons included) kept as it was; `header` goes on top as comments.
    pub fn write_rig(
        &self,
        base_text: &str,
        rig: &PlantParams,
        header: &str,
    ) -> Result<String, FileError> {
        let bad = |what: String| invalid("rig file", "vary", what, "cannot be written");
        let mut doc: toml_edit::DocumentMut = base_text
            .parse()
            .map_err(|e: toml_edit::TomlError| bad(e.to_string()))?;
        for (d, x) in self.dims.iter().zip(self.values_of(rig)) {
            set_edit(doc.as_item_mut(), &d.path, x).ok_or_else(|| bad(d.path.clone()))?;
        }
        let mut out = String::new();
        for line in header.lines() {
            out.push_str("# ");
            out.push_str(line);
            out.push('\n');
        }
        out.push_str(&doc.to_string());
        Ok(out)
    }
}

/// The number at a dotted path of a rig (arrays by index: `friction.static_nm.0`), or `None`
/// where the path names no floating-point number of the rig file.
pub fn rig_number(rig: &PlantParams, path: &str) -> Option<f64> {
    let v = toml::Value::try_from(rig).ok()?;
    lookup(&v, path).and_then(toml::Value::as_float)
}

/// `base` with the numbers at these paths replaced, validated (`what` names the change in an
/// error: `--rig-param contact.stiffness_n_m=...`).
pub fn rig_with(
    base: &PlantParams,
    values: &[(&str, f64)],
    what: &str,
) -> Result<PlantParams, FileError> {
    let mut v = toml::Value::try_from(base)
        .map_err(|e| invalid(what, "rig", "", format!("cannot be written as TOML: {e}")))?;
    for (path, x) in values {
        let slot = lookup_mut(&mut v, path)
            .filter(|s| s.is_float())
            .ok_or_else(|| {
                invalid(
                    what,
                    *path,
                    x,
                    "not a number of the rig file (arrays by index: friction.static_nm.0)",
                )
            })?;
        *slot = toml::Value::Float(*x);
    }
    let rig: PlantParams = v
        .try_into()
        .map_err(|e: toml::de::Error| invalid(what, "rig", "", e.to_string()))?;
    rig.validate(what)?;
    Ok(rig)
}

fn lookup<'a>(v: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    path.split('.')
        .try_fold(v, |v, k| match k.parse::<usize>() {
            Ok(i) => v.as_array()?.get(i),
            Err(_) => v.as_table()?.get(k),
        })
}

fn lookup_mut<'a>(v: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    path.split('.')
        .try_fold(v, |v, k| match k.parse::<usize>() {
            Ok(i) => v.as_array_mut()?.get_mut(i),
            Err(_) => v.as_table_mut()?.get_mut(k),
        })
}

/// Sets a number in a `toml_edit` document, keeping the value's surrounding decoration.
fn set_edit(item: &mut toml_edit::Item, path: &str, x: f64) -> Option<()> {
    let mut keys = path.split('.').peekable();
    let mut cur = item;
    while let Some(k) = keys.next() {
        let last = keys.peek().is_none();
        if let Ok(i) = k.parse::<usize>() {
            let arr = cur.as_array_mut()?;
            let old = arr.get(i)?.decor().clone();
            if !last {
                return None;
            }
            let mut v = toml_edit::Value::from(x);
            *v.decor_mut() = old;
            arr.replace(i, v);
            return Some(());
        }
        let next = cur.get_mut(k)?;
        if last {
            let decor = next.as_value()?.decor().clone();
            let mut v = toml_edit::Value::from(x);
            *v.decor_mut() = decor;
            *next = toml_edit::Item::Value(v);
            return Some(());
        }
        cur = next;
    }
    None
}
