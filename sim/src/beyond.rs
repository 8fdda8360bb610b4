//! `contourlab experiment beyond`: the thesis's fixed gains against tuned gains and the
//! adaptive options of its future work (Section 4.1), on the thesis piece and every shipped
//! workpiece (or the user's), at three operating points, over seeds.

use crate::metrics::Metrics;
use crate::presets::{ConfigError, RunConfig};
use crate::rig_params::PlantParams;
use crate::setup::RunSetup;
use crate::workpiece::Workpiece;
use control::ControllerParams;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;

/// The shipped tuned set (`assets/tuning/tuned.toml`, written by the `contourlab tune` command
/// in its header).
pub const TUNED_TOML: &str = include_str!("../../assets/tuning/tuned.toml");

/// The operating points, (f_c N, v_c mm/s): Table 3.2's and Section 3.3.5's.
pub const OPERATING_POINTS: [(f64, f64); 3] = [(10.0, 3.0), (20.0, 3.0), (10.0, 20.0)];

/// The metrics the comparison reports, with the direction that is better (all: lower).
pub const COMPARED: [&str; 5] = [
    "rms_tangent_velocity_error_mm_s",
    "rms_force_error_n",
    "contact_loss_time_s",
    "torque_chatter_nm",
    "shape_error_rms_mm",
];

/// One variant: a label and its parameter set (f_c and v_c are set per operating point).
#[derive(Clone, Debug)]
pub struct BeyondVariant {
    /// Label in tables.
    pub label: &'static str,
    /// The set.
    pub params: ControllerParams,
}

/// The variants, in order: the thesis's fixed gains (Table 3.2 P+DOB), the tuned set, and
/// each adaptive option's preset and all three together.
pub fn variants() -> Result<Vec<BeyondVariant>, ConfigError> {
    let preset = |label, name| {
        RunConfig::preset(name).map(|c| BeyondVariant {
            label,
            params: c.params,
        })
    };
    let tuned = RunConfig::from_toml("assets/tuning/tuned.toml", TUNED_TOML)?;
    Ok(vec![
        preset("thesis (fixed)", "table-3.2-p-dob")?,
        BeyondVariant {
            label: "tuned",
            params: tuned.params,
        },
        preset("adaptive K_theta", "beyond-adaptive-k-theta")?,
        preset("adaptive f_bias", "beyond-adaptive-f-bias")?,
        preset("chatter-adaptive DOB", "beyond-chatter-dob")?,
        preset("all adaptive", "beyond-adaptive-all")?,
    ])
}

/// One run of the grid.
#[derive(Clone, Debug, Serialize)]
pub struct BeyondRun {
    /// The variant's label.
    pub variant: &'static str,
    /// f_c, N.
    pub f_c_n: f64,
    /// v_c, mm/s.
    pub v_c_mm_s: f64,
    /// The workpiece's name.
    pub workpiece: String,
    /// The noise seed.
    pub seed: u64,
    /// Its metrics.
    pub metrics: Metrics,
}

/// Means over the runs of one variant at one operating point.
#[derive(Clone, Debug, Serialize)]
pub struct BeyondCell {
    /// The variant's label.
    pub variant: &'static str,
    /// f_c, N.
    pub f_c_n: f64,
    /// v_c, mm/s.
    pub v_c_mm_s: f64,
    /// Runs.
    pub runs: usize,
    /// Runs that stopped on a safety limit.
    pub safety_stops: usize,
    /// Runs that did not reach the contour's end.
    pub not_ended: usize,
    /// Mean of each [`COMPARED`] metric (an absent value counts as 0), in its order.
    pub means: Vec<f64>,
    /// Each mean's change against the thesis's fixed gains at this point, %.
    pub change_pct: Vec<f64>,
}

/// Runs every variant × operating point (`points`, (f_c N, v_c mm/s); the experiment's are
/// [`OPERATING_POINTS`]) × workpiece × seed on rayon's pool, in that fixed order (each run
/// deterministic), for `duration_s` each; `None` if `cancelled`.
#[allow(clippy::too_many_arguments)]
pub fn run_grid(
    variants: &[BeyondVariant],
    points: &[(f64, f64)],
    rig: PlantParams,
    workpieces: &[Arc<Workpiece>],
    seeds: &[u64],
    duration_s: f64,
    cancelled: &(dyn Fn() -> bool + Sync),
    progress: &(dyn Fn() + Sync),
) -> Option<Vec<BeyondRun>> {
    let mut jobs = Vec::new();
    for v in variants {
        for &(f_c, v_c) in points {
            for wp in workpieces {
                for &seed in seeds {
                    jobs.push((v, f_c, v_c, wp, seed));
                }
            }
        }
    }
    let runs: Vec<Option<BeyondRun>> = jobs
        .par_iter()
        .map(|&(v, f_c, v_c, wp, seed)| {
            if cancelled() {
                return None;
            }
            let mut params = v.params;
            params.force.f_c_n = f_c;
            params.velocity.v_c_mm_s = v_c;
            let out =
                RunSetup::new(params, rig, wp.clone(), seed).run(duration_s, cancelled, |_, _| {});
            progress();
            Some(BeyondRun {
                variant: v.label,
                f_c_n: f_c,
                v_c_mm_s: v_c,
                workpiece: wp.name.clone(),
                seed,
                metrics: out.metrics,
            })
        })
        .collect();
    if cancelled() {
        return None;
    }
    runs.into_iter().collect()
}

/// The table: one cell per operating point of `points` and variant, in that order.
pub fn summarise(
    variants: &[BeyondVariant],
    runs: &[BeyondRun],
    points: &[(f64, f64)],
) -> Vec<BeyondCell> {
    let mut cells = Vec::new();
    for &(f_c, v_c) in points {
        let mut base: Option<Vec<f64>> = None;
        for v in variants {
            let rs: Vec<&BeyondRun> = runs
                .iter()
                .filter(|r| r.variant == v.label && r.f_c_n == f_c && r.v_c_mm_s == v_c)
                .collect();
            let n = rs.len().max(1) as f64;
            let means: Vec<f64> = COMPARED
                .iter()
                .map(|k| {
                    rs.iter()
                        .map(|r| r.metrics.number(k).unwrap_or(0.0))
                        .sum::<f64>()
                        / n
                })
                .collect();
            let b = base.get_or_insert_with(|| means.clone());
            let change_pct = means
                .iter()
                .zip(b.iter())
                .map(|(m, b)| {
                    if *b != 0.0 {
                        (m / b - 1.0) * 100.0
                    } else {
                        0.0
                    }
                })
                .collect();
            cells.push(BeyondCell {
                variant: v.label,
                f_c_n: f_c,
                v_c_mm_s: v_c,
                runs: rs.len(),
                safety_stops: rs
                    .iter()
                    .filter(|r| r.metrics.safety_stop.is_some())
                    .count(),
                not_ended: rs.iter().filter(|r| !r.metrics.end_reached).count(),
                means,
                change_pct,
            });
        }
    }
    cells
}
