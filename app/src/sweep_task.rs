//! A sweep in the background, beside the live loop: its own rayon pool whose threads run at the
//! lowest priority the OS has (`SCHED_IDLE` on Linux: they get a core only when nothing else
//! wants it), so that the 1 kHz loop is not disturbed. The window polls it every frame; it never
//! waits on it.

use sim::sweep::{Sweep, SweepRun};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Instant;

/// Sets the calling thread to the lowest scheduling priority; returns what it got.
pub fn lowest_priority() -> &'static str {
    #[cfg(target_os = "linux")]
    {
        use thread_priority::{
            NormalThreadSchedulePolicy, ThreadPriority, ThreadSchedulePolicy,
            set_thread_priority_and_policy, thread_native_id,
        };
        let idle = ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Idle);
        if set_thread_priority_and_policy(thread_native_id(), ThreadPriority::Min, idle).is_ok() {
            return "SCHED_IDLE";
        }
        if thread_priority::set_current_thread_priority(ThreadPriority::Min).is_ok() {
            return "lowest nice";
        }
        "default (could not lower)"
    }
    #[cfg(not(target_os = "linux"))]
    {
        match thread_priority::set_current_thread_priority(thread_priority::ThreadPriority::Min) {
            Ok(()) => "lowest",
            Err(_) => "default (could not lower)",
        }
    }
}

/// How a background sweep ended.
#[derive(Debug)]
pub struct SweepResult {
    /// The finished runs, in the sweep's order (fewer than asked when cancelled).
    pub runs: Vec<SweepRun>,
    /// Runs asked.
    pub total: usize,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Whether it was cancelled.
    pub cancelled: bool,
}

/// A sweep running on low-priority threads.
pub struct SweepTask {
    /// The sweep (what it varies, over which base).
    pub sweep: Arc<Sweep>,
    done: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    total: usize,
    /// Scheduling of the sweep's threads, as set.
    pub priority: Arc<std::sync::OnceLock<&'static str>>,
    thread: Option<JoinHandle<SweepResult>>,
}

impl SweepTask {
    /// Starts every run of `sweep` on `threads` threads (default: every core).
    pub fn start(sweep: Sweep, threads: Option<usize>) -> std::io::Result<Self> {
        let sweep = Arc::new(sweep);
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let priority = Arc::new(std::sync::OnceLock::new());
        let jobs = sweep.jobs(None);
        let total = jobs.len();
        let (s, d, c, p) = (
            sweep.clone(),
            done.clone(),
            cancel.clone(),
            priority.clone(),
        );
        let thread = std::thread::Builder::new()
            .name("sweep".into())
            .spawn(move || {
                let started = Instant::now();
                p.get_or_init(lowest_priority);
                let mut pool = rayon::ThreadPoolBuilder::new()
                    .thread_name(|i| format!("sweep-{i}"))
                    .start_handler(|_| {
                        lowest_priority();
                    });
                if let Some(n) = threads {
                    pool = pool.num_threads(n);
                }
                let cancelled = || c.load(Ordering::Relaxed);
                let on_done = || {
                    d.fetch_add(1, Ordering::Relaxed);
                };
                let runs = match pool.build() {
                    Ok(pool) => pool.install(|| s.run(&jobs, &cancelled, &on_done)),
                    // No pool: run on this (already lowered) thread.
                    Err(_) => jobs
                        .iter()
                        .filter_map(|j| {
                            let r = s.run_job(*j, &cancelled);
                            on_done();
                            r
                        })
                        .collect(),
                };
                SweepResult {
                    runs,
                    total,
                    wall_s: started.elapsed().as_secs_f64(),
                    cancelled: cancelled(),
                }
            })?;
        Ok(Self {
            sweep,
            done,
            cancel,
            total,
            priority,
            thread: Some(thread),
        })
    }

    /// Runs finished so far and runs asked.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed).min(self.total),
            self.total,
        )
    }

    /// Asks the runs to end (each stops within a tick); [`SweepTask::poll`] then returns the
    /// finished ones.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The result once every run has ended (never blocks before that).
    pub fn poll(&mut self) -> Option<SweepResult> {
        if !self.thread.as_ref().is_some_and(JoinHandle::is_finished) {
            return None;
        }
        let t = self.thread.take()?;
        Some(t.join().unwrap_or_else(|_| SweepResult {
            runs: Vec::new(),
            total: self.total,
            wall_s: 0.0,
            cancelled: true,
        }))
    }
}

impl Drop for SweepTask {
    fn drop(&mut self) {
        self.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
