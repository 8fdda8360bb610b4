//! The rig: the supervisor and its controllers driving the simulated plant, tick by tick, and
//! the one place where a run's events are decided ([`RunEvent`]).

use crate::events::{BookmarkLabel, EventKind, ParamsApplied, RunEvent};
use crate::faults::{Fault, FaultInjector, FaultPlan, FaultPlanFull};
use crate::plant::Plant;
use crate::rig_params::PlantParams;
use crate::sample::{CONTROL_DT_SECS, Sample};
use crate::workpiece::Contour;
use arrayvec::ArrayVec;
use control::{ControllerParams, Fixture, Phase, StopReason, Supervisor, Telemetry};

/// Distance short of the contour's end at which the tool counts as having reached it, m.
pub const END_MARGIN_M: f64 = 1e-3;

/// Tool-centre speed under which the arm counts as at rest after a stop, m/s (0.1 mm/s).
pub const REST_SPEED_M_S: f64 = 1e-4;

/// Most events one tick carries; more (a burst of bookmarks between two ticks) are dropped and
/// counted ([`Rig::events_dropped`]).
pub const EVENTS_PER_TICK: usize = 32;

/// One tick's output: the sample, and the run's events of that tick (handled before it).
#[derive(Clone, Copy, Debug)]
pub struct TickOutput<'a> {
    /// What the controller reported and the plant did.
    pub sample: Sample,
    /// What happened at this tick, in order.
    pub events: &'a [RunEvent],
}

/// Hands the events posted between ticks to `add`, in order, and empties the list.
fn drain_into(pending: &mut ArrayVec<EventKind, EVENTS_PER_TICK>, add: &mut impl FnMut(EventKind)) {
    for kind in pending.drain(..) {
        add(kind);
    }
}

/// Controller plus plant. One [`Rig::step`] is one control tick: sense, control, actuate, and
/// the end-of-contour check, so that every driver (headless run, live loop, tests) sees a run
/// end the same way: [`Phase::Stopped`] with a [`StopReason`], told by a
/// [`EventKind::Stopped`] event.
///
/// A run starts from the rig's state when it was built or reset: [`Rig::start`] after idle
/// ticks first puts plant, controller and fault injector back as they were then (the idle
/// ticks are a preview that leaves no trace), so that a run started in the window is the run
/// `contourlab run` gives for the same set and seed, bit for bit.
#[derive(Clone, Debug)]
pub struct Rig {
    plant: Plant,
    supervisor: Supervisor,
    params_version: u64,
    tick: u64,
    /// The tick at which the run started ([`Rig::start`]): the faults' clock.
    start_tick: Option<u64>,
    injector: FaultInjector,
    /// The controller's last telemetry (held over a loop stall).
    last_tel: Telemetry,
    /// Ticks the controller missed since its last tick.
    held_ticks: u32,
    /// Whether loop stalls are left to the live loop ([`Rig::take_stall`]).
    live_stalls: bool,
    /// Seed of the sensor noise (a reset may change it).
    seed: u64,
    /// Whether a tick ran since the rig was built or reset (a Start then rewinds first).
    ticked: bool,
    /// Events posted between ticks (start, reset, a parameter set, bookmarks): they belong to
    /// the next tick.
    pending: ArrayVec<EventKind, EVENTS_PER_TICK>,
    /// The events of the last tick.
    events: ArrayVec<RunEvent, EVENTS_PER_TICK>,
    /// The phase the last tick reported.
    last_phase: Phase,
    /// Whether the run's stop was told already.
    stop_told: bool,
    /// Events that did not fit into their tick.
    events_dropped: u64,
}

impl Rig {
    /// A rig at rest in its home pose, idle ([`Rig::start`] begins the sequence), from its
    /// parts: the controller's (validated) parameters, the simulated rig, the workpiece's
    /// contour, the fixture on it, the noise seed and the faults to inject.
    pub fn new(
        params: &ControllerParams,
        rig: PlantParams,
        contour: Contour,
        fixture: &Fixture,
        seed: u64,
        faults: FaultPlan,
    ) -> Self {
        let plant = Plant::new(rig, contour, CONTROL_DT_SECS, seed);
        let supervisor = Supervisor::new(params, fixture, rig.arm, plant.drives(), CONTROL_DT_SECS);
        Self {
            plant,
            supervisor,
            params_version: 0,
            tick: 0,
            start_tick: None,
            injector: FaultInjector::new(faults),
            last_tel: Telemetry::default(),
            held_ticks: 0,
            live_stalls: false,
            seed,
            ticked: false,
            pending: ArrayVec::new(),
            events: ArrayVec::new(),
            last_phase: Phase::Idle,
            stop_told: false,
            events_dropped: 0,
        }
    }

    /// Starts the run sequence (bias capture first); nothing happens unless idle. After idle
    /// ticks the rig is first put back as it was built or reset (see [`Rig`]). The injected
    /// faults' clock starts here; the next tick carries [`EventKind::Started`].
    pub fn start(&mut self) {
        if self.supervisor.phase() != Phase::Idle {
            return;
        }
        if self.ticked {
            self.rewind();
        }
        self.start_tick = Some(self.tick);
        self.supervisor.start();
        self.post(EventKind::Started { seed: self.seed });
    }

    /// Plant, controller and fault injector as the last build or reset left them, the tick
    /// count and the parameter set in force kept.
    fn rewind(&mut self) {
        let params = *self.supervisor.params();
        self.rebuild(&params);
        self.injector.restart();
    }

    /// A new plant state and supervisor for `params`, in place (no allocation).
    fn rebuild(&mut self, params: &ControllerParams) {
        self.plant.reset(self.seed);
        let fixture = *self.supervisor.fixture();
        self.supervisor = Supervisor::new(
            params,
            &fixture,
            self.plant.params().arm,
            self.plant.drives(),
            CONTROL_DT_SECS,
        );
        self.last_tel = Telemetry::default();
        self.held_ticks = 0;
        self.ticked = false;
    }

    /// An event for the next tick; dropped and counted if the tick has no room left.
    fn post(&mut self, kind: EventKind) {
        if self.pending.try_push(kind).is_err() {
            self.events_dropped += 1;
        }
    }

    /// Puts a bookmark into the run: the next tick carries it ([`EventKind::Bookmark`]).
    pub fn bookmark(&mut self, label: BookmarkLabel) {
        self.post(EventKind::Bookmark { label });
    }

    /// The events of the last tick (also in its [`TickOutput`]).
    pub fn events(&self) -> &[RunEvent] {
        &self.events
    }

    /// Events that did not fit into their tick (none so far in any run).
    pub fn events_dropped(&self) -> u64 {
        self.events_dropped
    }

    /// Seconds since [`Rig::start`] at the coming tick (`None` before the start): the clock of
    /// the injected faults.
    pub fn fault_time_s(&self) -> Option<f64> {
        self.fault_tick().map(|k| k as f64 * CONTROL_DT_SECS)
    }

    fn fault_tick(&self) -> Option<u64> {
        self.start_tick.map(|s| self.tick - s)
    }

    /// Adds a fault to the run's plan, kept over resets (`gui --fault`).
    pub fn plan_fault(&mut self, fault: Fault) -> Result<(), FaultPlanFull> {
        self.injector.push(fault)
    }

    /// Injects a fault into this run only (the window's Faults panel, with
    /// [`Rig::fault_time_s`] for "now"): a reset drops it.
    pub fn inject(&mut self, fault: Fault) -> Result<(), FaultPlanFull> {
        self.injector.inject_live(fault)
    }

    /// The injector, to read its plan and what acts.
    pub fn faults(&self) -> &FaultInjector {
        &self.injector
    }

    /// Leaves loop stalls to the caller (the live loop stalls its thread for real, then runs
    /// the plant on with [`Rig::step_held`]); headless, [`Rig::step`] holds the commands itself.
    pub fn set_live_stalls(&mut self, live: bool) {
        self.live_stalls = live;
    }

    /// For the live loop: the ticks of a loop stall that starts at the coming tick (0: none),
    /// handed out once.
    pub fn take_stall(&mut self) -> u32 {
        let k = self.fault_tick();
        self.injector.take_stall(k)
    }

    /// A tick the controller misses: the sensors are read (their counters move on) but nobody
    /// takes the readings, and the plant runs on under the last drive command.
    pub fn step_held(&mut self) -> TickOutput<'_> {
        let k = self.fault_tick();
        self.injector.world(k, &mut self.plant);
        self.held_tick(k)
    }

    fn held_tick(&mut self, k: Option<u64>) -> TickOutput<'_> {
        let mut readings = self.plant.sense();
        self.injector
            .corrupt(k, &mut readings, &self.plant.params().sensor);
        self.plant.step(&self.last_tel.command);
        self.held_ticks += 1;
        let mut tel = self.last_tel;
        tel.time_s += f64::from(self.held_ticks) * CONTROL_DT_SECS;
        self.finish_tick(tel, true, None)
    }

    /// The sample of the tick and its events: those posted since the last tick, then the
    /// faults that began or ended, the phase change, the end of the contour, the stop.
    fn finish_tick(
        &mut self,
        tel: Telemetry,
        held: bool,
        end_of_contour: Option<EventKind>,
    ) -> TickOutput<'_> {
        let sample = Sample {
            tick: self.tick,
            params_version: self.params_version,
            tel,
            truth: *self.plant.truth(),
            faults: self.injector.active(),
            held,
        };
        // Straight into `events`, no list in between: an event list is a few kB, and moving
        // one every tick would cost more than the tick.
        let (tick, time_s) = (self.tick, tel.time_s);
        let events = &mut self.events;
        events.clear();
        let mut dropped = 0u64;
        let mut add = |kind| {
            if events.try_push(RunEvent { tick, time_s, kind }).is_err() {
                dropped += 1;
            }
        };
        if !self.pending.is_empty() {
            drain_into(&mut self.pending, &mut add);
        }
        for (fault, began) in self.injector.transitions() {
            add(EventKind::Fault { fault, began });
        }
        if tel.phase != self.last_phase {
            add(EventKind::Phase {
                from: self.last_phase,
                to: tel.phase,
            });
            self.last_phase = tel.phase;
        }
        if let Some(e) = end_of_contour {
            add(e);
        }
        if let (Some(reason), false) = (tel.stop, self.stop_told) {
            self.stop_told = true;
            add(EventKind::Stopped { reason });
        }
        self.events_dropped += dropped;
        self.ticked = true;
        self.tick += 1;
        TickOutput {
            sample,
            events: &self.events,
        }
    }

    /// One control tick. When the tool reaches the end of the contour while tracking, the run
    /// is finished here ([`StopReason::EndOfContour`]); the returned tick is the last one
    /// tracked (its phase is still [`Phase::Tracking`], its `tel.stop` already says why the
    /// run ends, so that a headless run's sinks see the reason), and [`Rig::phase`] is
    /// [`Phase::Stopped`] after it.
    ///
    /// Injected faults act here as the world would: on the plant before the tick, on the
    /// readings the controller receives; a loop stall (headless) makes the tick a held one
    /// ([`Rig::step_held`]).
    #[inline]
    pub fn step(&mut self) -> TickOutput<'_> {
        let k = self.fault_tick();
        if self.injector.world(k, &mut self.plant) && !self.live_stalls {
            return self.held_tick(k);
        }
        let mut readings = self.plant.sense();
        self.injector
            .corrupt(k, &mut readings, &self.plant.params().sensor);
        let mut tel = self.supervisor.step(&readings);
        self.plant.step(&tel.command);
        let s_m = self.plant.truth().s_m;
        let mut end = None;
        if tel.phase == Phase::Tracking && self.at_contour_end(s_m) {
            self.supervisor.finish();
            tel.stop = self.supervisor.stop_reason();
            end = Some(EventKind::EndOfContour { arc_length_m: s_m });
        }
        self.last_tel = tel;
        self.held_ticks = 0;
        self.finish_tick(tel, false, end)
    }

    /// Whether the arm has come to rest: tool-centre speed (plant truth) under
    /// [`REST_SPEED_M_S`].
    pub fn at_rest(&self) -> bool {
        self.plant.truth().tip_vel_m_s.norm() < REST_SPEED_M_S
    }

    /// Whether arc length `s_m` is at the end of the contour the run travels toward: its far
    /// end for v_c >= 0, its start for v_c < 0.
    fn at_contour_end(&self, s_m: f64) -> bool {
        if self.supervisor.params().velocity.v_c_mm_s < 0.0 {
            s_m <= END_MARGIN_M
        } else {
            s_m >= self.plant.contour().length_m() - END_MARGIN_M
        }
    }

    /// Applies a validated parameter set between ticks; `version` is echoed in every
    /// [`Sample`] from the next tick on, which carries [`EventKind::Params`] (sets applied
    /// between the same two ticks are one event: the ones in between never ran).
    pub fn apply_params(&mut self, params: &ControllerParams, version: u64) {
        let old = *self.supervisor.params();
        self.supervisor.apply_params(params);
        self.params_version = version;
        let merged = self.pending.iter_mut().find_map(|k| match k {
            EventKind::Params(p) => Some(p),
            _ => None,
        });
        match merged {
            Some(p) => {
                p.version = version;
                p.new = *params;
            }
            None => self.post(EventKind::Params(ParamsApplied {
                version,
                old,
                new: *params,
            })),
        }
    }

    /// Back to the state of a new rig with these parameters and seed, in place (no
    /// allocation), idle; the next tick carries [`EventKind::Reset`]. The tick count goes on.
    pub fn reset(&mut self, params: &ControllerParams, seed: u64) {
        self.seed = seed;
        self.rebuild(params);
        self.injector.rearm();
        self.start_tick = None;
        self.stop_told = false;
        self.post(EventKind::Reset);
    }

    /// The run's phase after the last tick.
    pub fn phase(&self) -> Phase {
        self.supervisor.phase()
    }

    /// Why the run stopped, if it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.supervisor.stop_reason()
    }

    /// The controller side.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The controller side, for operator commands (stop, emergency stop).
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }

    /// The simulated plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The simulated plant, to act on it as the world does (take the workpiece away).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// Ticks stepped since the rig was built.
    pub fn ticks(&self) -> u64 {
        self.tick
    }
}
