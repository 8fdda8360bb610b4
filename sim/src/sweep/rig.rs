//! The rig as an axis of a sweep: values of the rig file on a grid (`--rig-param
//! contact.stiffness_n_m=1e5:4e5:4`) and Monte Carlo draws of them (`--rig-sample
//! contact.stiffness_n_m=normal:2e5:3e4 --rig-samples 8`), so that "does this gain hold on a rig
//! 30% stiffer" is one sweep.
//!
//! The draws are made once per sweep from their own seed (`rig_seed`), in a fixed order (draw 0
//! first, the paths in the order given), and every grid point runs on the same draws: two
//! points differ by their values, not by their luck.

use super::SweepError;
use crate::calibrate::{rig_number, rig_with};
use crate::rig_params::PlantParams;
use rand_core::{RngCore, SeedableRng};
use rand_distr::{Distribution as _, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Most sampled rigs in one sweep.
pub const MAX_RIG_SAMPLES: usize = 10_000;
/// Most distinct rigs in one sweep (grid points of the rig axes times draws).
pub const MAX_RIGS: usize = 10_000;

/// One varied number of the rig file: `count` values evenly spaced from `from` to `to`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigAxis {
    /// Dotted path into the rig file, arrays by index (`friction.static_nm.0`).
    pub path: String,
    /// First value, in the rig file's unit.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// How many values (1: only `from`).
    pub count: usize,
}

/// How a drawn number of the rig file is distributed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RigDistribution {
    /// Every value in `[low, high)` alike.
    Uniform {
        /// Lowest value.
        low: f64,
        /// Highest value (not reached).
        high: f64,
    },
    /// Gaussian.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
}

/// One drawn number of the rig file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigDraw {
    /// Dotted path into the rig file.
    pub path: String,
    /// Its distribution.
    pub distribution: RigDistribution,
}

/// The Monte Carlo part of a sweep: `count` rigs, each with every [`RigDraw`] drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigSampling {
    /// What is drawn.
    pub draws: Vec<RigDraw>,
    /// How many rigs.
    pub count: usize,
    /// Seed of the draws (not the runs' sensor-noise seeds).
    pub seed: u64,
}

fn syntax(flag: &'static str, text: &str, reason: &str) -> SweepError {
    SweepError::RigSyntax {
        flag,
        text: text.to_string(),
        reason: reason.to_string(),
    }
}

fn number(flag: &'static str, text: &str, what: &str, s: &str) -> Result<f64, SweepError> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| syntax(flag, text, &format!("{what} {s:?} is not a number")))
}

/// The rig's number at `path`, or the error naming the flag.
fn check_path(flag: &'static str, text: &str, path: &str) -> Result<(), SweepError> {
    let rig = PlantParams::shipped().map_err(|e| SweepError::Grid(e.to_string()))?;
    if rig_number(&rig, path).is_none() {
        return Err(syntax(
            flag,
            text,
            &format!(
                "{path} is not a number of the rig file (keys as in assets/rig.toml; arrays by \
                 index: friction.static_nm.0; whole numbers such as substeps_per_tick cannot vary)"
            ),
        ));
    }
    Ok(())
}

impl RigAxis {
    /// Parses `PATH=FROM:TO:COUNT` (`contact.stiffness_n_m=1e5:4e5:4`) and checks that the path
    /// is a number of the rig file.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        const FLAG: &str = "--rig-param";
        let (path, range) = text.split_once('=').ok_or_else(|| {
            syntax(
                FLAG,
                text,
                "expected PATH=FROM:TO:COUNT, e.g. contact.stiffness_n_m=1e5:4e5:4",
            )
        })?;
        let parts: Vec<&str> = range.split(':').collect();
        let [from, to, count] = parts[..] else {
            return Err(syntax(
                FLAG,
                text,
                "expected FROM:TO:COUNT after '=', e.g. 1e5:4e5:4",
            ));
        };
        let count: usize = count.trim().parse().map_err(|_| {
            syntax(
                FLAG,
                text,
                &format!("COUNT {count:?} is not a whole number"),
            )
        })?;
        if !(1..=super::MAX_COUNT).contains(&count) {
            return Err(syntax(
                FLAG,
                text,
                &format!("COUNT = {count}: must be in [1, {}]", super::MAX_COUNT),
            ));
        }
        let path = path.trim().to_string();
        check_path(FLAG, text, &path)?;
        Ok(Self {
            from: number(FLAG, text, "FROM", from)?,
            to: number(FLAG, text, "TO", to)?,
            path,
            count,
        })
    }

    /// The values, `from` and `to` exactly at the ends.
    pub fn values(&self) -> Vec<f64> {
        super::Axis {
            path: self.path.clone(),
            from: self.from,
            to: self.to,
            count: self.count,
        }
        .values()
    }
}

impl RigDraw {
    /// Parses `PATH=uniform:LOW:HIGH` or `PATH=normal:MEAN:SD`.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        const FLAG: &str = "--rig-sample";
        let (path, dist) = text.split_once('=').ok_or_else(|| {
            syntax(
                FLAG,
                text,
                "expected PATH=uniform:LOW:HIGH or PATH=normal:MEAN:SD",
            )
        })?;
        let parts: Vec<&str> = dist.split(':').collect();
        let distribution = match parts[..] {
            ["uniform", low, high] => {
                let (low, high) = (
                    number(FLAG, text, "LOW", low)?,
                    number(FLAG, text, "HIGH", high)?,
                );
                if low >= high {
                    return Err(syntax(FLAG, text, "LOW must be below HIGH"));
                }
                RigDistribution::Uniform { low, high }
            }
            ["normal", mean, sd] => {
                let (mean, sd) = (
                    number(FLAG, text, "MEAN", mean)?,
                    number(FLAG, text, "SD", sd)?,
                );
                if sd <= 0.0 {
                    return Err(syntax(FLAG, text, "SD must be > 0"));
                }
                RigDistribution::Normal { mean, sd }
            }
            _ => {
                return Err(syntax(
                    FLAG,
                    text,
                    "expected uniform:LOW:HIGH or normal:MEAN:SD after '='",
                ));
            }
        };
        let path = path.trim().to_string();
        check_path(FLAG, text, &path)?;
        Ok(Self { path, distribution })
    }
}

impl RigSampling {
    /// The drawn values: `count` rows, one value per draw in the order given.
    pub fn values(&self) -> Vec<Vec<f64>> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        (0..self.count)
            .map(|_| {
                self.draws
                    .iter()
                    .map(|d| match d.distribution {
                        RigDistribution::Uniform { low, high } => {
                            // 53 random bits: a uniform double in [0, 1).
                            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                            low + (high - low) * u
                        }
                        RigDistribution::Normal { mean, sd } => {
                            let z: f64 = StandardNormal.sample(&mut rng);
                            mean + sd * z
                        }
                    })
                    .collect()
            })
            .collect()
    }
}

/// One rig of a sweep: the values of its rig axes and draws, which draw it is, and the rig.
#[derive(Clone, Debug)]
pub struct RigCell {
    /// `(path, value)` of every rig axis, then of every draw.
    pub values: Vec<(String, f64)>,
    /// The draw's number (`None` without `--rig-samples`).
    pub sample: Option<usize>,
    /// The validated rig.
    pub rig: PlantParams,
}

/// Every rig a sweep runs on, in its fixed order (the rig axes' grid in row-major order, the
/// draws inside each grid point); one cell holding `base` itself when nothing of the rig varies.
pub fn rig_cells(
    base: &PlantParams,
    axes: &[RigAxis],
    sampling: Option<&RigSampling>,
) -> Result<Vec<RigCell>, SweepError> {
    let mut paths: Vec<&str> = axes.iter().map(|a| a.path.as_str()).collect();
    paths.extend(
        sampling
            .iter()
            .flat_map(|s| s.draws.iter().map(|d| d.path.as_str())),
    );
    for (i, p) in paths.iter().enumerate() {
        if paths[..i].contains(p) {
            return Err(SweepError::Grid(format!(
                "{p} is given twice (as a rig axis and a draw, or twice as either)"
            )));
        }
    }
    let mut grid: Vec<Vec<(String, f64)>> = vec![Vec::new()];
    for axis in axes {
        let values = axis.values();
        grid = grid
            .iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((axis.path.clone(), *v));
                    q
                })
            })
            .collect();
    }
    let draws = sampling.map(RigSampling::values);
    let per_point = draws.as_ref().map_or(1, Vec::len);
    let total = grid.len().saturating_mul(per_point);
    if total > MAX_RIGS {
        return Err(SweepError::Grid(format!(
            "{total} rigs: at most {MAX_RIGS} in one sweep (fewer rig values or samples)"
        )));
    }
    let mut cells = Vec::with_capacity(total);
    for point in grid {
        for d in 0..per_point {
            let mut values = point.clone();
            let sample = match (&draws, sampling) {
                (Some(rows), Some(s)) => {
                    values.extend(
                        s.draws
                            .iter()
                            .zip(&rows[d])
                            .map(|(dr, v)| (dr.path.clone(), *v)),
                    );
                    Some(d)
                }
                _ => None,
            };
            let what = describe(&values, sample);
            let pairs: Vec<(&str, f64)> = values.iter().map(|(p, v)| (p.as_str(), *v)).collect();
            let rig = if pairs.is_empty() {
                *base
            } else {
                rig_with(base, &pairs, &what).map_err(|e| SweepError::Grid(e.to_string()))?
            };
            cells.push(RigCell {
                values,
                sample,
                rig,
            });
        }
    }
    Ok(cells)
}

/// A rig cell as `rig sample 3 (contact.stiffness_n_m=...)` or `rig contact.stiffness_n_m=...`.
fn describe(values: &[(String, f64)], sample: Option<usize>) -> String {
    let list = values
        .iter()
        .map(|(p, v)| format!("{p}={v}"))
        .collect::<Vec<_>>()
        .join(", ");
    match sample {
        Some(d) => format!("rig sample {d} ({list})"),
        None => format!("rig {list}"),
    }
}
