//! What a run is made of ([`RunSetup`]) and the headless driver that runs one.

use crate::events::{EventKind, RunEvent};
use crate::faults::FaultPlan;
use crate::metrics::{Metrics, MetricsObserver};
use crate::rig::Rig;
use crate::rig_params::PlantParams;
use crate::sample::{CONTROL_DT_SECS, Sample};
use crate::workpiece::Workpiece;
use control::{ControllerParams, Fixture, StopReason};
use std::sync::Arc;

/// Everything that decides a run's numbers: the controller's parameters, the rig, the
/// workpiece and the fixture on it, and the noise seed. Same setup, same bits.
#[derive(Clone, Debug)]
pub struct RunSetup {
    /// The controller's (validated) parameters.
    pub params: ControllerParams,
    /// The simulated rig.
    pub rig: PlantParams,
    /// The workpiece (shared, it is read-only).
    pub workpiece: Arc<Workpiece>,
    /// Where the run starts and approaches; by default the workpiece's own fixture.
    pub fixture: Fixture,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Faults injected on purpose (none by default).
    pub faults: FaultPlan,
}

/// Longest a run goes on after its stop while the arm comes to rest, s.
pub const REST_TIMEOUT_SECS: f64 = 5.0;

/// Ticks in a row at rest that end a stopped run.
const REST_TICKS: u32 = 50;

impl RunSetup {
    /// A setup with the workpiece's own fixture.
    pub fn new(
        params: ControllerParams,
        rig: PlantParams,
        workpiece: Arc<Workpiece>,
        seed: u64,
    ) -> Self {
        let fixture = workpiece.fixture.to_si();
        Self {
            params,
            rig,
            workpiece,
            fixture,
            seed,
            faults: FaultPlan::default(),
        }
    }

    /// The same setup with these faults injected.
    pub fn with_faults(&self, faults: FaultPlan) -> Self {
        Self {
            faults,
            ..self.clone()
        }
    }

    /// The same setup with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        Self {
            seed,
            ..self.clone()
        }
    }

    /// The same setup with other controller parameters.
    pub fn with_params(&self, params: ControllerParams) -> Self {
        Self {
            params,
            ..self.clone()
        }
    }

    /// A rig for this setup, idle.
    pub fn idle_rig(&self) -> Rig {
        Rig::new(
            &self.params,
            self.rig,
            self.workpiece.contour.clone(),
            &self.fixture,
            self.seed,
            self.faults,
        )
    }

    /// A started rig for this setup.
    pub fn rig(&self) -> Rig {
        let mut rig = self.idle_rig();
        rig.start();
        rig
    }

    /// Runs for `duration_secs` of simulated time, or until the run has stopped (end of contour
    /// or a safety stop) and the arm has come to rest (at most [`REST_TIMEOUT_SECS`] after the
    /// stop, past `duration_secs` if need be, so that a recording shows the reaction), or until
    /// `cancelled` returns true (checked after every tick), calling `on_tick` with every tick's
    /// sample and events. The metrics are the [`MetricsObserver`]'s, as every view has them.
    pub fn run(
        &self,
        duration_secs: f64,
        cancelled: impl Fn() -> bool,
        on_tick: impl FnMut(&Sample, &[RunEvent]),
    ) -> RunOutcome {
        self.run_with_bookmarks(duration_secs, None, cancelled, &[], on_tick)
    }

    /// As [`RunSetup::run`], putting each bookmark `(time_s, label)` into the run at the first
    /// tick at or after its time (seconds from the run's start; `bookmarks` sorted by time).
    /// Bookmarks change no number of the run. With `after_stop_s`, the run goes on for exactly
    /// that long after its stop (instead of until the arm is at rest), so that what the arm
    /// does when held can be seen.
    pub fn run_with_bookmarks(
        &self,
        duration_secs: f64,
        after_stop_s: Option<f64>,
        cancelled: impl Fn() -> bool,
        bookmarks: &[(f64, crate::events::BookmarkLabel)],
        mut on_tick: impl FnMut(&Sample, &[RunEvent]),
    ) -> RunOutcome {
        let mut rig = self.rig();
        let mut next_bookmark = 0;
        let mut observer = MetricsObserver::new(&self.workpiece.contour, &self.rig);
        let ticks = (duration_secs / CONTROL_DT_SECS).round() as u64;
        let mut max_s: f64 = 0.0;
        let mut done = 0;
        let rest_limit = (REST_TIMEOUT_SECS / CONTROL_DT_SECS).round() as u64;
        let after_stop_ticks = after_stop_s.map(|a| (a.max(0.0) / CONTROL_DT_SECS).round() as u64);
        let mut stop = None::<StopReason>;
        let mut stop_time_s = None::<f64>;
        let mut end_time_s = 0.0;
        let mut stopped_for = 0u64;
        let mut at_rest = 0u32;
        while done < ticks || stop.is_some() {
            while let Some((at_s, label)) = bookmarks.get(next_bookmark)
                && *at_s <= done as f64 * CONTROL_DT_SECS
            {
                rig.bookmark(*label);
                next_bookmark += 1;
            }
            let out = rig.step();
            // By reference: a sample is half a kilobyte, and copies of it per tick add up.
            let s = &out.sample;
            on_tick(s, out.events);
            observer.observe(out.events, s);
            for e in out.events {
                if let EventKind::Stopped { reason } = e.kind {
                    stop = Some(reason);
                    stop_time_s = Some(e.time_s);
                }
            }
            end_time_s = s.tel.time_s;
            done += 1;
            if s.tel.phase == control::Phase::Tracking {
                max_s = max_s.max(s.truth.s_m);
            }
            if cancelled() {
                break;
            }
            // After the stop's tick (the last tracked one at the end of the contour), the arm
            // brakes to rest.
            if stop.is_some() {
                if after_stop_ticks.is_some_and(|n| stopped_for >= n) {
                    break;
                }
                stopped_for += 1;
                at_rest = if rig.at_rest() { at_rest + 1 } else { 0 };
                if after_stop_ticks.is_none()
                    && (at_rest >= REST_TICKS || stopped_for >= rest_limit)
                {
                    break;
                }
            }
        }
        RunOutcome {
            metrics: observer.current().unwrap_or_default(),
            shape: observer.shape().unwrap_or_default(),
            stop,
            stop_time_s,
            end_time_s,
            monitor: rig.supervisor().monitor_counts(),
            ticks: done,
            max_arc_length_m: max_s,
        }
    }
}

/// A run with the workpiece taken away at a moment ([`RunSetup::workpiece_gone_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkpieceGone {
    /// How the run stopped, if it did within the second after the moment.
    pub stop: Option<control::StopKind>,
    /// How long after the moment it stopped, ms (infinite: no stop within the second).
    pub after_ms: f64,
    /// The tool's highest true speed from the moment on, mm/s.
    pub peak_mm_s: f64,
}

impl RunSetup {
    /// When this setup's run of at most 150 s is first and last in tracking, s of simulated
    /// time; `None` if it never tracks.
    pub fn tracking_window(&self) -> Option<(f64, f64)> {
        let mut window: Option<(f64, f64)> = None;
        self.run(
            150.0,
            || false,
            |s, _| {
                if s.tel.phase == control::Phase::Tracking {
                    let t = s.tel.time_s;
                    window = Some(window.map_or((t, t), |(start, _)| (start, t)));
                }
            },
        );
        window
    }

    /// This setup with the workpiece taken away at `at_s` (s after the run's start), run to a
    /// second after it: how it stopped, how soon, and how fast the tool went meanwhile (the
    /// force-vanish stop's measure, docs/faults.md, `workpiece-gone`).
    pub fn workpiece_gone_at(&self, at_s: f64) -> WorkpieceGone {
        let plan = FaultPlan::of(&[crate::Fault::new(crate::FaultKind::WorkpieceGone, at_s)])
            .expect("one fault fits a plan");
        let mut peak_mm_s = 0.0f64;
        let out = self.with_faults(plan).run(
            at_s + 1.0,
            || false,
            |s, _| {
                if s.tel.time_s >= at_s {
                    peak_mm_s = peak_mm_s.max(s.truth.tip_vel_m_s.norm() * 1e3);
                }
            },
        );
        WorkpieceGone {
            stop: out.stop.map(|s| s.kind()),
            after_ms: out.stop_time_s.map_or(f64::INFINITY, |t| (t - at_s) * 1e3),
            peak_mm_s,
        }
    }
}

/// What a whole run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The thesis's metrics over the tracking phase.
    pub metrics: Metrics,
    /// The shape the controller measured ([`crate::shape`]).
    pub shape: crate::RecoveredShape,
    /// Why the run stopped, if it did (its stopped event).
    pub stop: Option<StopReason>,
    /// When it stopped, s of simulated time.
    pub stop_time_s: Option<f64>,
    /// Simulated time of the last tick, s.
    pub end_time_s: f64,
    /// What the controller's sensor monitor rode through.
    pub monitor: control::MonitorCounts,
    /// Ticks simulated.
    pub ticks: u64,
    /// Furthest arc length along the contour that the tool reached while tracking, m.
    pub max_arc_length_m: f64,
}
