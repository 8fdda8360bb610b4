//! The five experiment sets of Section 3.3, each a list of shipped presets.

use crate::config::RunConfig;
use crate::metrics::Metrics;
use crate::rig::RunOutcome;
use control::ControllerParams;
use serde::Serialize;
use sim::{PlantParams, Workpiece};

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
        reported: "6 Hz: more chattering of the control torques, larger velocity oscillation",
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

/// Runs every variant of an experiment (in parallel, on named threads; each run is itself
/// deterministic), for `duration_secs` of simulated time each, with noise seed `seed`.
pub fn run_experiment(
    exp: &Experiment,
    plant: PlantParams,
    workpiece: &Workpiece,
    duration_secs: f64,
    seed: u64,
    save_dir: Option<&std::path::Path>,
) -> anyhow::Result<Vec<(VariantResult, RunOutcome)>> {
    let configs = exp
        .presets
        .iter()
        .map(|p| RunConfig::preset(p))
        .collect::<Result<Vec<_>, _>>()?;
    // With --save, every file is checked before anything runs.
    let mut loggers: Vec<Option<crate::record::RerunLogger>> = Vec::new();
    for name in exp.presets {
        loggers.push(match save_dir {
            None => None,
            Some(dir) => {
                if !dir.is_dir() {
                    anyhow::bail!("{}: not a folder", dir.display());
                }
                let path = dir.join(format!("{name}.rrd"));
                crate::record::check_new_file(&path).map_err(anyhow::Error::msg)?;
                let rec =
                    crate::record::file_stream(&path, &format!("{}-{name}-seed-{seed}", exp.id))?;
                Some(crate::record::RerunLogger::new(
                    rec, workpiece, &plant, 50.0,
                )?)
            }
        });
    }
    let outcomes: Vec<(RunOutcome, Option<anyhow::Error>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = configs
            .iter()
            .zip(loggers.iter_mut())
            .map(|(cfg, logger)| {
                let params = cfg.params_for(workpiece);
                std::thread::Builder::new()
                    .name(format!("experiment-{}", cfg.meta.label))
                    .spawn_scoped(scope, move || {
                        let mut tick = 0u64;
                        let mut err: Option<anyhow::Error> = None;
                        let out = crate::rig::run_until(
                            &params,
                            plant,
                            workpiece,
                            duration_secs,
                            seed,
                            crate::interrupted,
                            |t, truth| {
                                if let (Some(l), None) = (logger.as_mut(), err.as_ref())
                                    && let Err(e) = l.push(tick, t, truth)
                                {
                                    err = Some(e);
                                }
                                tick += 1;
                            },
                        );
                        let done = logger.as_mut().map(|l| l.finish());
                        (out, err.or(done.and_then(Result::err)))
                    })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
                Err(e) => panic!("cannot start an experiment thread: {e}"),
            })
            .collect()
    });
    let mut ok = Vec::with_capacity(outcomes.len());
    for ((out, err), name) in outcomes.into_iter().zip(exp.presets) {
        if let Some(e) = err {
            anyhow::bail!("{name}: recording failed: {e:#}");
        }
        ok.push(out);
    }
    Ok(configs
        .iter()
        .zip(exp.presets)
        .zip(ok)
        .map(|((cfg, name), out)| {
            (
                VariantResult {
                    label: cfg.meta.label.clone(),
                    preset: (*name).to_string(),
                    params: cfg.params_for(workpiece),
                    metrics: out.metrics.clone(),
                },
                out,
            )
        })
        .collect())
}
