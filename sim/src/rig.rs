//! The rig: the supervisor and its controllers driving the simulated plant, tick by tick.

use crate::faults::{Fault, FaultInjector, FaultPlanFull};
use crate::plant::{Plant, PlantTruth};
use crate::setup::RunSetup;
use control::{ControllerParams, Phase, StopReason, Supervisor, Telemetry};

/// Control period, s (1 kHz, Section 3.1).
pub const CONTROL_DT_SECS: f64 = 1e-3;

/// Distance short of the contour's end at which the tool counts as having reached it, m.
pub const END_MARGIN_M: f64 = 1e-3;

/// Tool-centre speed under which the arm counts as at rest after a stop, m/s (0.1 mm/s).
pub const REST_SPEED_M_S: f64 = 1e-4;

/// One tick's output: what the controller reported and what the plant truly did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Tick number since the rig was built (a reset does not restart it).
    pub tick: u64,
    /// Version of the parameter set in force at this tick (0: the set the rig was built
    /// with; see [`Rig::apply_params`]).
    pub params_version: u64,
    /// The controller's telemetry.
    pub tel: Telemetry,
    /// The plant's truth after the tick.
    pub truth: PlantTruth,
    /// Injected faults acting at this tick, as [`crate::FaultKind::bit`]s (0: none).
    pub faults: u16,
    /// Whether the controller missed this tick (a loop stall): the plant ran on under the
    /// last drive command, and `tel` is the controller's last, its time moved on.
    pub held: bool,
}

/// Controller plus plant. One [`Rig::step`] is one control tick: sense, control, actuate, and
/// the end-of-contour check, so that every driver (headless run, live loop, tests) sees a run
/// end the same way: [`Phase::Stopped`] with a [`StopReason`].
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
}

impl Rig {
    /// A rig at rest in its home pose, idle ([`Rig::start`] begins the sequence).
    pub fn new(setup: &RunSetup) -> Self {
        let plant = Plant::new(
            setup.rig,
            setup.workpiece.contour.clone(),
            CONTROL_DT_SECS,
            setup.seed,
        );
        let supervisor = Supervisor::new(
            &setup.params,
            &setup.fixture,
            setup.rig.arm,
            plant.drives(),
            CONTROL_DT_SECS,
        );
        Self {
            plant,
            supervisor,
            params_version: 0,
            tick: 0,
            start_tick: None,
            injector: FaultInjector::new(setup.faults),
            last_tel: Telemetry::default(),
            held_ticks: 0,
            live_stalls: false,
        }
    }

    /// Starts the run sequence (bias capture first); nothing happens unless idle. The
    /// injected faults' clock starts here.
    pub fn start(&mut self) {
        if self.supervisor.phase() == Phase::Idle {
            self.start_tick = Some(self.tick);
        }
        self.supervisor.start();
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
    pub fn step_held(&mut self) -> Sample {
        let k = self.fault_tick();
        self.injector.world(k, &mut self.plant);
        self.held_tick(k)
    }

    fn held_tick(&mut self, k: Option<u64>) -> Sample {
        let mut readings = self.plant.sense();
        self.injector
            .corrupt(k, &mut readings, &self.plant.params().sensor);
        self.plant.step(&self.last_tel.command);
        self.held_ticks += 1;
        let mut tel = self.last_tel;
        tel.time_s += f64::from(self.held_ticks) * CONTROL_DT_SECS;
        self.finish_tick(tel, true)
    }

    fn finish_tick(&mut self, tel: Telemetry, held: bool) -> Sample {
        let sample = Sample {
            tick: self.tick,
            params_version: self.params_version,
            tel,
            truth: *self.plant.truth(),
            faults: self.injector.active(),
            held,
        };
        self.tick += 1;
        sample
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
    pub fn step(&mut self) -> Sample {
        let k = self.fault_tick();
        if self.injector.world(k, &mut self.plant) && !self.live_stalls {
            return self.held_tick(k);
        }
        let mut readings = self.plant.sense();
        self.injector
            .corrupt(k, &mut readings, &self.plant.params().sensor);
        let mut tel = self.supervisor.step(&readings);
        self.plant.step(&tel.command);
        let truth = *self.plant.truth();
        if tel.phase == Phase::Tracking && self.at_contour_end(truth.s_m) {
            self.supervisor.finish();
            tel.stop = self.supervisor.stop_reason();
        }
        self.last_tel = tel;
        self.held_ticks = 0;
        self.finish_tick(tel, false)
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
    /// [`Sample`] from the next tick on.
    pub fn apply_params(&mut self, params: &ControllerParams, version: u64) {
        self.supervisor.apply_params(params);
        self.params_version = version;
    }

    /// Back to the state of a new rig with these parameters and seed, in place (no
    /// allocation), idle. The tick count goes on.
    pub fn reset(&mut self, params: &ControllerParams, seed: u64) {
        self.plant.reset(seed);
        let fixture = *self.supervisor.fixture();
        self.supervisor = Supervisor::new(
            params,
            &fixture,
            self.plant.params().arm,
            self.plant.drives(),
            CONTROL_DT_SECS,
        );
        self.injector.rearm();
        self.start_tick = None;
        self.last_tel = Telemetry::default();
        self.held_ticks = 0;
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
