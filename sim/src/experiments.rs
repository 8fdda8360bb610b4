//! The five experiment sets of Section 3.3, each a list of shipped presets.

use crate::error::RecordError;
use crate::metrics::Metrics;
use crate::presets::{ConfigError, RunConfig};
use crate::rig_params::PlantParams;
use crate::setup::{RunOutcome, RunSetup};
use crate::sink::{Recording, RecordingSummary, TickSink};
use crate::workpiece::Workpiece;
use control::ControllerParams;
use serde::Serialize;
use std::sync::Arc;

/// One experiment set.
#[derive(Clone, Copy, Debug)]
pub struct Experiment {
    /// Id on the command line.
    pub id: &'static str,
    /// Thesis section.
    pub section: &'static str,
    /// What it compares.
    pub title: &'static str,
    /// What the thesis reports.
    pub reported: &'static str,
    /// Presets, one per variant.
    pub presets: &'static [&'static str],
}

/// The experiment sets of Section 3.3.
pub const EXPERIMENTS: &[Experiment] = &[
    Experiment {
        id: "cutoff",
        section: "3.3.1",
        title: "joint-angle filter cut-off g_q 3 Hz vs 6 Hz (g_DOB 150, v_c 5 mm/s)",
        reported: "6 Hz: more chattering of the control torques, higher-frequency oscillation of the tooltip velocity",
        presets: &["3.3.1-cutoff-3hz", "3.3.1-cutoff-6hz"],
    },
    Experiment {
        id: "dob-gain",
        section: "3.3.2",
        title: "observer gain g_DOB 150 / 200 / 225 (f_c 10 N, v_c 3 mm/s)",
        reported: "higher gain: less velocity overshoot where the contour turns; force barely affected",
        presets: &["3.3.2-dob-150", "3.3.2-dob-200", "3.3.2-dob-225"],
    },
    Experiment {
        id: "learning-rate",
        section: "3.3.3",
        title: "learning parameter K_theta 0.005 vs 0.01 (v_c 5 mm/s, g_DOB 150)",
        reported: "0.01: tangent force closer to zero, no negative spike at the end corner",
        presets: &["3.3.3-ktheta-0.005", "3.3.3-ktheta-0.01"],
    },
    Experiment {
        id: "controllers",
        section: "3.3.4",
        title: "P+DOB vs dynamics-based PI vs conventional PI (Table 3.2)",
        reported: "P+DOB 2.966 mm/s, RMS e_v 1.211 mm/s; dynamics PI 2.684, 2.081; conventional PI stalls, overshoots, stops itself",
        presets: &[
            "table-3.2-p-dob",
            "table-3.2-dynamics-pi",
            "table-3.2-conventional-pi",
        ],
    },
    Experiment {
        id: "force-speed",
        section: "3.3.5",
        title: "f_c 20 N at 3 mm/s, then 20 N at 20 mm/s with g_DOB 100",
        reported: "20 N: jams at the corner, disturbance estimate at the 50 N limit, corner passed; 20 mm/s: larger force error, no loss of contact",
        presets: &["3.3.5-20n", "3.3.5-20n-20mm-s"],
    },
];

/// Finds an experiment by id.
pub fn find(id: &str) -> Option<&'static Experiment> {
    EXPERIMENTS.iter().find(|e| e.id == id)
}

/// One variant's result, as printed with `--json`.
#[derive(Clone, Debug, Serialize)]
pub struct VariantResult {
    /// Label of the preset.
    pub label: String,
    /// Preset name.
    pub preset: String,
    /// The parameters it ran with.
    pub params: ControllerParams,
    /// Its metrics.
    pub metrics: Metrics,
}

/// One variant's run: its result, the whole outcome, and how its recording went (if it had a
/// sink), with the sink handed back.
pub struct VariantRun<S> {
    /// What `--json` prints.
    pub result: VariantResult,
    /// The run's outcome.
    pub outcome: RunOutcome,
    /// The recording's summary, or its first error with what was kept.
    pub recording: Option<Result<RecordingSummary, (RecordError, RecordingSummary)>>,
    /// The sink, after the run (an in-memory sink holds the run).
    pub sink: Option<S>,
}

/// One variant of an experiment, ready to run.
#[derive(Clone, Debug)]
pub struct Variant {
    /// The shipped preset it comes from.
    pub preset: &'static str,
    /// The preset's label and parameters.
    pub config: RunConfig,
    /// The run.
    pub setup: RunSetup,
}

/// The variants of an experiment, in order: each preset on `workpiece` with `rig` and noise
/// seed `seed`.
pub fn variants(
    exp: &Experiment,
    rig: PlantParams,
    workpiece: &Arc<Workpiece>,
    seed: u64,
) -> Result<Vec<Variant>, ConfigError> {
    exp.presets
        .iter()
        .map(|&preset| {
            let config = RunConfig::preset(preset)?;
            let setup = RunSetup::new(config.params, rig, workpiece.clone(), seed);
            Ok(Variant {
                preset,
                config,
                setup,
            })
        })
        .collect()
}

/// Runs every variant in parallel (named threads; each run is itself deterministic) for
/// `duration_secs` each. `sinks` holds one optional sink per variant (its files are the
/// caller's, checked before anything runs); `cancelled` ends the runs early.
pub fn run_variants<S: TickSink + Send>(
    variants: &[Variant],
    duration_secs: f64,
    sinks: Vec<Option<S>>,
    cancelled: &(dyn Fn() -> bool + Sync),
) -> std::io::Result<Vec<VariantRun<S>>> {
    std::thread::scope(|scope| {
        let mut handles = Vec::with_capacity(variants.len());
        for (v, sink) in variants.iter().zip(sinks) {
            let handle = std::thread::Builder::new()
                .name(format!("variant-{}", v.preset))
                .spawn_scoped(scope, move || {
                    let mut recording = sink.map(Recording::new);
                    let outcome = v.setup.run(duration_secs, cancelled, |s, events| {
                        if let Some(r) = recording.as_mut() {
                            r.push(s, events);
                        }
                    });
                    if let Some(r) = recording.as_mut() {
                        r.metrics(
                            outcome.stop_time_s.unwrap_or(outcome.end_time_s),
                            &outcome.metrics,
                        );
                    }
                    let done = recording.map(Recording::finish_into_sink);
                    let (recording, sink) = match done {
                        Some((r, s)) => (Some(r), Some(s)),
                        None => (None, None),
                    };
                    (outcome, recording, sink)
                })?;
            handles.push((v, handle));
        }
        let mut runs = Vec::with_capacity(handles.len());
        for (v, handle) in handles {
            let (outcome, recording, sink) = handle
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            runs.push(VariantRun {
                result: VariantResult {
                    label: v.config.meta.label.clone(),
                    preset: v.preset.to_string(),
                    params: v.setup.params,
                    metrics: outcome.metrics.clone(),
                },
                outcome,
                recording,
                sink,
            });
        }
        Ok(runs)
    })
}
