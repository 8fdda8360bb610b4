//! A tuning in the background, beside the live loop, as a sweep runs
//! ([`crate::sweep_task`]): its own rayon pool at the lowest priority the OS has (`SCHED_IDLE`
//! on Linux). The window polls it every frame and never waits on it; the best set so far is
//! handed over through a mutex the search holds only when a candidate beats the best.

use crate::sweep_task::lowest_priority;
use control::ControllerParams;
use sim::tune::{Objective, Scored, TuneProblem, TuneSpace, Tuning};
use sim::{PlantParams, Workpiece};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

/// What a tuning searches: the shipped space and objective, from a set, on the rig's
/// workpiece and rig, over seeds.
#[derive(Clone, Debug)]
pub struct TuneRequest {
    /// The set the search starts from (and whose other values it keeps).
    pub base: ControllerParams,
    /// The workpiece every candidate runs on.
    pub workpiece: Arc<Workpiece>,
    /// The rig.
    pub rig: PlantParams,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Simulated seconds per run.
    pub duration_s: f64,
    /// Candidates to score at most (the base set first).
    pub budget: usize,
}

/// How a background tuning ended.
#[derive(Debug)]
pub struct TuneResult {
    /// What it found (`None` if cancelled before the base set was scored, or it could not
    /// start).
    pub tuning: Option<Tuning>,
    /// Why it could not start, if it could not.
    pub error: Option<String>,
    /// Wall-clock time, s.
    pub wall_s: f64,
}

/// The best set so far, as the search reported it.
#[derive(Clone, Debug)]
pub struct BestSoFar {
    /// The set.
    pub params: ControllerParams,
    /// Its score.
    pub score: f64,
    /// Whether every run met the constraints.
    pub feasible: bool,
}

/// A tuning running on low-priority threads.
pub struct TuneTask {
    evaluations: Arc<AtomicUsize>,
    best_score_bits: Arc<AtomicU64>,
    best: Arc<Mutex<Option<BestSoFar>>>,
    cancel: Arc<AtomicBool>,
    budget: usize,
    /// Scheduling of the search's threads, as set.
    pub priority: Arc<std::sync::OnceLock<&'static str>>,
    thread: Option<JoinHandle<TuneResult>>,
}

impl TuneTask {
    /// Starts the search of `request` on `threads` threads (default: every core).
    pub fn start(request: TuneRequest, threads: Option<usize>) -> std::io::Result<Self> {
        let evaluations = Arc::new(AtomicUsize::new(0));
        let best_score_bits = Arc::new(AtomicU64::new(f64::NAN.to_bits()));
        let best = Arc::new(Mutex::new(None));
        let cancel = Arc::new(AtomicBool::new(false));
        let priority = Arc::new(std::sync::OnceLock::new());
        let budget = request.budget;
        let (e, b, bs, c, p) = (
            evaluations.clone(),
            best_score_bits.clone(),
            best.clone(),
            cancel.clone(),
            priority.clone(),
        );
        let thread = std::thread::Builder::new()
            .name("tune".into())
            .spawn(move || {
                let started = Instant::now();
                p.get_or_init(lowest_priority);
                let fail = |error: String| TuneResult {
                    tuning: None,
                    error: Some(error),
                    wall_s: started.elapsed().as_secs_f64(),
                };
                let (space, objective) = match (TuneSpace::shipped(), Objective::shipped()) {
                    (Ok(s), Ok(o)) => (s, o),
                    (Err(e), _) | (_, Err(e)) => return fail(sim::report(&e)),
                };
                let rigs = match sim::sweep::rig::rig_cells(&request.rig, &[], None) {
                    Ok(r) => r,
                    Err(e) => return fail(sim::report(&e)),
                };
                let workpieces = [request.workpiece.clone()];
                let problem = TuneProblem {
                    base: request.base,
                    space: &space,
                    objective: &objective,
                    workpieces: &workpieces,
                    rigs: &rigs,
                    seeds: &request.seeds,
                    duration_s: request.duration_s,
                    budget: request.budget,
                };
                let mut pool = rayon::ThreadPoolBuilder::new()
                    .thread_name(|i| format!("tune-{i}"))
                    .start_handler(|_| {
                        lowest_priority();
                    });
                if let Some(n) = threads {
                    pool = pool.num_threads(n);
                }
                let pool = match pool.build() {
                    Ok(pool) => pool,
                    Err(e) => return fail(e.to_string()),
                };
                let cancelled = || c.load(Ordering::Relaxed);
                let progress = |pr: sim::tune::Progress| {
                    e.store(pr.evaluations, Ordering::Relaxed);
                    b.store(pr.best_score.to_bits(), Ordering::Relaxed);
                };
                let on_best = |s: &Scored| {
                    if let Ok(mut slot) = bs.lock() {
                        *slot = Some(BestSoFar {
                            params: s.params,
                            score: s.score.score,
                            feasible: s.score.feasible,
                        });
                    }
                };
                let tuning = pool.install(|| {
                    sim::tune::tune_watching(&problem, &cancelled, &progress, &on_best)
                });
                TuneResult {
                    tuning,
                    error: None,
                    wall_s: started.elapsed().as_secs_f64(),
                }
            })?;
        Ok(Self {
            evaluations,
            best_score_bits,
            best,
            cancel,
            budget,
            priority,
            thread: Some(thread),
        })
    }

    /// Candidates scored so far, the budget, and the best score so far (NaN before any).
    pub fn progress(&self) -> (usize, usize, f64) {
        (
            self.evaluations.load(Ordering::Relaxed).min(self.budget),
            self.budget,
            f64::from_bits(self.best_score_bits.load(Ordering::Relaxed)),
        )
    }

    /// The best set so far (`None` before the base set was scored).
    pub fn best(&self) -> Option<BestSoFar> {
        self.best.lock().ok().and_then(|b| b.clone())
    }

    /// Asks the search to end; [`TuneTask::poll`] then returns the best found.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The result once the search has ended (never blocks before that).
    pub fn poll(&mut self) -> Option<TuneResult> {
        if !self.thread.as_ref().is_some_and(JoinHandle::is_finished) {
            return None;
        }
        let t = self.thread.take()?;
        Some(t.join().unwrap_or_else(|_| TuneResult {
            tuning: None,
            error: Some("the tuning thread panicked".into()),
            wall_s: 0.0,
        }))
    }
}

impl Drop for TuneTask {
    fn drop(&mut self) {
        self.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
