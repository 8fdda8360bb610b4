//! Calibration: find the rig under which the simulation shows what the targets ask (the claims
//! of Section 3.3 for the shipped rig; a user's own measurements for theirs).
//!
//! A [`Space`] says which rig values vary within which bounds; [`Targets`] say what the runs of
//! which presets must show; [`calibrate`] searches the space with argmin's Nelder-Mead on
//! normalised coordinates, starting from the base rig, scoring each candidate by
//! [`evaluate`] (every preset on every seed, in parallel on rayon's pool). Deterministic for a
//! given base rig, space, targets and seeds; a cancel callback (Ctrl+C) keeps the best so far.

mod evaluate;
mod space;
mod targets;

pub use evaluate::{Evaluation, TargetResult, evaluate};
pub use space::{
    Dimension, SPACE_TOML, Space, rig_number, rig_with, scaled_coordinate, scaled_value,
};
pub use targets::{
    Condition, SECTION_3_3_TOML, Target, TargetWorkpieces, Targets, is_shipped_workpiece,
};

use crate::rig_params::PlantParams;
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use std::sync::Mutex;

/// Where a calibration is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Candidates scored so far.
    pub evaluations: usize,
    /// How many it may score.
    pub budget: usize,
    /// Best score so far.
    pub best_score: f64,
}

/// The best rig a calibration found.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The rig.
    pub rig: PlantParams,
    /// Its values along the space's dimensions.
    pub values: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
    /// Candidates scored (the base rig included).
    pub evaluations: usize,
    /// Whether the search was cancelled before its budget was spent.
    pub cancelled: bool,
}

/// What a calibration searches with.
pub struct Problem<'a> {
    /// The rig the search starts from (and whose other values it keeps).
    pub base: PlantParams,
    /// What varies.
    pub space: &'a Space,
    /// What the runs must show.
    pub targets: &'a Targets,
    /// The workpieces the presets run on ([`TargetWorkpieces::load`]).
    pub workpieces: TargetWorkpieces,
    /// The seeds every preset runs on.
    pub seeds: &'a [u64],
    /// Candidates to score at most (the base rig is the first).
    pub budget: usize,
}

struct Search<'a, 'p> {
    problem: &'p Problem<'a>,
    /// The base rig's coordinates: scored as the base rig itself, not as values recomputed from
    /// the coordinates (a log round trip moves the last bit, and the rig is chaotic enough for
    /// that to change a run).
    start: Vec<f64>,
    cancelled: &'p (dyn Fn() -> bool + Sync),
    progress: &'p (dyn Fn(Progress) + Sync),
    best: Mutex<Option<Calibration>>,
    count: Mutex<usize>,
}

/// The cost of a candidate that is not scored: the budget is spent or the search was
/// cancelled (argmin's Nelder-Mead cannot be stopped from inside, so it runs on without
/// simulating until its iteration limit).
const NOT_SCORED: f64 = f64::MAX;

impl Search<'_, '_> {
    /// Scores the candidate at normalised coordinates `u`; keeps it if it is the best.
    fn score(&self, u: &[f64]) -> f64 {
        {
            let Ok(mut n) = self.count.lock() else {
                return NOT_SCORED;
            };
            if *n >= self.problem.budget || (self.cancelled)() {
                return NOT_SCORED;
            }
            *n += 1;
        }
        let p = self.problem;
        let candidate = if u == self.start.as_slice() {
            Ok(p.base)
        } else {
            p.space.apply(&p.base, u)
        };
        let Ok(rig) = candidate else {
            // A candidate the rig file refuses (e.g. Coulomb above static): worst score.
            return NOT_SCORED;
        };
        let eval = evaluate(p.targets, &rig, &p.workpieces, p.seeds, self.cancelled);
        if (self.cancelled)() {
            // Cut short: its score means nothing.
            return NOT_SCORED;
        }
        let score = eval.score;
        let evaluations = self.count.lock().map(|n| *n).unwrap_or(0);
        let Ok(mut best) = self.best.lock() else {
            return score;
        };
        if best.as_ref().is_none_or(|b| score < b.evaluation.score) {
            *best = Some(Calibration {
                values: p.space.values_of(&rig),
                rig,
                evaluation: eval,
                evaluations,
                cancelled: false,
            });
        }
        let best_score = best.as_ref().map_or(score, |b| b.evaluation.score);
        drop(best);
        (self.progress)(Progress {
            evaluations,
            budget: p.budget,
            best_score,
        });
        score
    }
}

/// A score on the unit cube as argmin's cost: a point the simplex puts outside [0, 1] costs
/// what its clamped point does, plus the distance, so that the search comes back inside.
struct UnitCubeCost<'s>(&'s (dyn Fn(&[f64]) -> f64 + Sync));

impl CostFunction for UnitCubeCost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let clamped: Vec<f64> = u.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        let outside: f64 = u.iter().zip(&clamped).map(|(a, b)| (a - b).abs()).sum();
        Ok((self.0)(&clamped) + outside)
    }
}

/// Argmin's Nelder-Mead over normalised coordinates from `start`, for a search that keeps its
/// own best and stops scoring once its budget is spent: the first simplex is the start and a
/// step of a quarter of the range along each axis (inward where the start sits in the upper
/// half), at most `budget × 4` iterations. Calibration and tuning both search this way.
pub(crate) fn nelder_mead_unit_cube(
    start: &[f64],
    budget: usize,
    score: &(dyn Fn(&[f64]) -> f64 + Sync),
) {
    let mut simplex = vec![start.to_vec()];
    for i in 0..start.len() {
        let mut v = start.to_vec();
        v[i] += if start[i] > 0.5 { -0.25 } else { 0.25 };
        simplex.push(v);
    }
    // The outcome is the searches' own best (argmin's Nelder-Mead cannot be stopped from
    // inside, so after the budget it runs on without scoring).
    let _ = NelderMead::new(simplex)
        .with_sd_tolerance(1e-4)
        .map(|solver| {
            Executor::new(UnitCubeCost(score), solver)
                .configure(|state| state.max_iters(budget as u64 * 4))
                .run()
        });
}

/// Searches `problem`'s space for the rig with the lowest score, scoring at most its budget of
/// candidates; calls `progress` after each. Returns the best found (the base rig if nothing
/// better was).
pub fn calibrate(
    problem: &Problem<'_>,
    cancelled: &(dyn Fn() -> bool + Sync),
    progress: &(dyn Fn(Progress) + Sync),
) -> Option<Calibration> {
    let start: Vec<f64> = problem
        .space
        .values_of(&problem.base)
        .iter()
        .zip(&problem.space.dims)
        .map(|(&x, d)| d.coordinate(x))
        .collect();
    let search = Search {
        problem,
        start: start.clone(),
        cancelled,
        progress,
        best: Mutex::new(None),
        count: Mutex::new(0),
    };
    nelder_mead_unit_cube(&start, problem.budget, &|u| search.score(u));
    let stopped_early = (cancelled)();
    let evaluations = search.count.lock().map(|n| *n).unwrap_or(0);
    search.best.into_inner().ok().flatten().map(|mut b| {
        b.evaluations = evaluations;
        b.cancelled = stopped_early;
        b
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workpiece::Workpiece;
    use std::sync::Arc;

    /// One short target: the P+DOB run's mean force over 20 s.
    const SMALL: &str = r#"
[[target]]
name = "force"
preset = "table-3.2-p-dob"
metric = "mean_normal_force_n"
duration_s = 20.0
value = 10.0
tolerance = 0.1

[[target]]
name = "no stop"
preset = "table-3.2-p-dob"
metric = "safety_stop"
duration_s = 20.0
none = true
"#;

    #[test]
    fn the_shipped_targets_and_space_load() {
        let t = Targets::shipped().unwrap();
        assert!(t.targets.len() >= 20);
        assert_eq!(t.seeds, [1, 2, 3, 4]);
        let s = Space::shipped().unwrap();
        assert!(!s.dims.is_empty());
        // The shipped rig sits inside the shipped space.
        let rig = PlantParams::shipped().unwrap();
        for (d, v) in s.dims.iter().zip(s.values_of(&rig)) {
            assert!(v >= d.min && v <= d.max, "{} = {v}", d.path);
        }
    }

    #[test]
    fn bad_target_files_name_the_target_and_why() {
        let msg = |text: &str| crate::report(&Targets::from_toml("t.toml", text).unwrap_err());
        let e = msg(&SMALL.replace("mean_normal_force_n", "mean_force"));
        assert!(
            e.contains("t.toml") && e.contains("target 1 (force).metric"),
            "{e}"
        );
        let e = msg(&SMALL.replace("table-3.2-p-dob", "nope"));
        assert!(
            e.contains("target 1 (force).preset") && e.contains("nope"),
            "{e}"
        );
        let e = msg(&SMALL.replace(
            "value = 10.0\ntolerance = 0.1",
            "greater_than = \"missing\"",
        ));
        assert!(e.contains("greater_than") && e.contains("missing"), "{e}");
        let e = msg(&SMALL.replace("none = true", "none = true\nat_most = 1.0"));
        assert!(
            e.contains("target 2 (no stop)") && e.contains("one condition"),
            "{e}"
        );
        let e = msg(&SMALL.replace("tolerance", "tolerence"));
        assert!(e.contains("tolerence") && e.contains("line"), "{e}");
    }

    #[test]
    fn bad_space_files_name_the_path() {
        let e = crate::report(
            &Space::from_toml(
                "s.toml",
                "[[vary]]\npath = \"friction.nope\"\nmin = 1.0\nmax = 2.0\n",
            )
            .unwrap_err(),
        );
        assert!(e.contains("s.toml") && e.contains("friction.nope"), "{e}");
        let e = crate::report(
            &Space::from_toml(
                "s.toml",
                "[[vary]]\npath = \"friction.stribeck_rad_s\"\nmin = 0.0\nmax = 2.0\nlog = true\n",
            )
            .unwrap_err(),
        );
        assert!(e.contains("log scale needs min > 0"), "{e}");
    }

    /// Values go into the rig where the paths say, the rest stays, and the written rig file
    /// keeps the base file's comments and reads back as the same rig.
    #[test]
    fn space_values_reach_the_rig_and_the_written_file() {
        let base = PlantParams::shipped().unwrap();
        let s = Space::shipped().unwrap();
        let mut values = s.values_of(&base);
        values[0] *= 1.25;
        let rig = s.apply_values(&base, &values).unwrap();
        assert_eq!(s.values_of(&rig), values);
        assert_eq!(rig.contact, base.contact);
        let text = s
            .write_rig(crate::RIG_TOML, &rig, "score 1.0\nline two")
            .unwrap();
        assert!(
            text.starts_with("# score 1.0\n# line two\n"),
            "{}",
            &text[..80]
        );
        assert!(text.contains("# Direct-drive motors have bearing and seal friction"));
        assert_eq!(PlantParams::from_toml("out.toml", &text).unwrap(), rig);
        // Coordinates map to values and back within the bounds.
        for d in &s.dims {
            for u in [0.0, 0.3, 1.0] {
                assert!((d.coordinate(d.value(u)) - u).abs() < 1e-12, "{}", d.path);
            }
        }
    }

    /// A condition that holds scores 0; one that fails scores its weighted shortfall.
    #[test]
    fn the_score_is_the_weighted_shortfall() {
        let t = Targets::from_toml("t.toml", SMALL).unwrap();
        let wp = TargetWorkpieces::single(Arc::new(Workpiece::thesis().unwrap().clone()));
        let rig = PlantParams::shipped().unwrap();
        let e = evaluate(&t, &rig, &wp, &[1], &|| false);
        assert_eq!(e.runs, 1, "both targets share one run");
        let force = &e.targets[0];
        let v: f64 = force.values[0].parse().unwrap();
        let expected = ((v - 10.0).abs() - 0.1).max(0.0) / 10.0;
        assert!((force.shortfall - expected).abs() < 1e-3, "{force:?}");
        assert!(e.targets[1].held && e.targets[1].shortfall == 0.0);
    }

    /// A target that names a workpiece runs on it (a shipped name, or a file next to the
    /// targets file); the others on the default; a name that is neither is refused, naming the
    /// target's field.
    #[test]
    fn targets_run_on_the_workpiece_they_name() {
        let text = SMALL.replacen(
            "preset = \"table-3.2-p-dob\"",
            "preset = \"table-3.2-p-dob\"\nworkpiece = \"wedge-30\"",
            1,
        );
        let t = Targets::from_toml("t.toml", &text).unwrap();
        assert_eq!(t.targets[0].workpiece.as_deref(), Some("wedge-30"));
        assert_eq!(t.targets[1].workpiece, None);
        let rig = PlantParams::shipped().unwrap();
        let thesis = Arc::new(Workpiece::thesis().unwrap().clone());
        let pieces = TargetWorkpieces::load(&t, thesis, &rig).unwrap();
        let e = evaluate(&t, &rig, &pieces, &[1], &|| false);
        assert_eq!(e.runs, 2, "one run per workpiece");
        assert_eq!(e.targets[0].workpiece.as_deref(), Some("wedge-30"));
        // The wedge target's value is the wedge run's, not the thesis run's.
        let (max, min) = rig.workpiece_reach_m();
        let wedge = Arc::new(Workpiece::shipped("wedge-30", max, min).unwrap().unwrap());
        let cfg = crate::presets::RunConfig::preset("table-3.2-p-dob").unwrap();
        let direct = crate::RunSetup::new(cfg.params, rig, wedge, 1).run(20.0, || false, |_, _| {});
        let want = format!("{:.3}", direct.metrics.mean_normal_force_n);
        assert_eq!(e.targets[0].values[0], want);
        // Handed only the default, a target on another piece is not silently run on it.
        let only_default = TargetWorkpieces::single(pieces.default_workpiece().clone());
        let e = evaluate(&t, &rig, &only_default, &[1], &|| false);
        assert_eq!(e.targets[0].values[0], "none");
        assert!(!e.targets[0].held && e.targets[1].held);

        // A file beside the targets file, named relative to it.
        let dir = std::env::temp_dir().join(format!("contourlab-targets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let straight = crate::workpiece::LIBRARY
            .iter()
            .find(|(n, _)| *n == "straight")
            .unwrap()
            .1;
        std::fs::write(dir.join("piece.toml"), straight).unwrap();
        let file_text = format!("workpiece = \"piece.toml\"\n{SMALL}");
        std::fs::write(dir.join("targets.toml"), &file_text).unwrap();
        let t = Targets::load(&dir.join("targets.toml")).unwrap();
        let named = dir.join("piece.toml").display().to_string();
        assert_eq!(t.targets[1].workpiece.as_deref(), Some(named.as_str()));
        let thesis = Arc::new(Workpiece::thesis().unwrap().clone());
        let pieces = TargetWorkpieces::load(&t, thesis, &rig).unwrap();
        let idx = pieces.index(Some(named.as_str()));
        assert_eq!(idx, Some(1));
        assert_eq!(
            pieces.get(1).unwrap().name,
            Workpiece::from_toml("s", straight, max, min).unwrap().name
        );
        let _ = std::fs::remove_dir_all(&dir);

        // Neither a shipped name nor a file.
        let bad = Targets::from_toml("t.toml", &text.replace("wedge-30", "wedge-31")).unwrap();
        let thesis = Arc::new(Workpiece::thesis().unwrap().clone());
        let e = crate::report(&TargetWorkpieces::load(&bad, thesis, &rig).unwrap_err());
        assert!(
            e.contains("t.toml")
                && e.contains("target 1 (force).workpiece")
                && e.contains("wedge-31"),
            "{e}"
        );
    }

    /// Same problem, same best rig and score, bit for bit; the budget bounds the candidates.
    #[test]
    fn calibration_is_deterministic_and_keeps_to_its_budget() {
        let t = Targets::from_toml("t.toml", SMALL).unwrap();
        let s = Space::shipped().unwrap();
        let wp = TargetWorkpieces::single(Arc::new(Workpiece::thesis().unwrap().clone()));
        let problem = Problem {
            base: PlantParams::shipped().unwrap(),
            space: &s,
            targets: &t,
            workpieces: wp,
            seeds: &[1],
            budget: 3,
        };
        let a = calibrate(&problem, &|| false, &|_| {}).unwrap();
        let b = calibrate(&problem, &|| false, &|_| {}).unwrap();
        assert_eq!(a.evaluations, 3);
        assert_eq!(a.values, b.values);
        assert_eq!(a.evaluation.score.to_bits(), b.evaluation.score.to_bits());
        // Cancelled at once: nothing scored.
        assert!(calibrate(&problem, &|| true, &|_| {}).is_none());
    }
}
