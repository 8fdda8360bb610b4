//! The window's link to the loop: the 1 kHz thread and the telemetry thread it drives, the
//! commands it sends them and what they report back. The window never waits on either.

use super::log::EventLog;
use crate::rt::{self, Command, LoopStats, RtConfig, RtHandle};
use crate::telemetry::{
    self, NoticeLevel, TelemetryCommand, TelemetryHandle, TelemetryStatus, ViewerTarget,
};
use sim::RunSetup;

/// The loop and telemetry threads, and what they last reported.
pub struct Link {
    rt: RtHandle,
    /// The telemetry thread's ends (samples, events and metrics for the window, status).
    pub telemetry: TelemetryHandle,
    /// Faults planned from the command line (`gui --fault`), kept for a restarted loop.
    pub fault_plan: sim::FaultPlan,
    /// Whether the loop asked for SCHED_FIFO (kept for a restart on another workpiece).
    realtime: bool,
    /// Seed of the sensor noise (kept for a restart on another workpiece).
    pub seed: u64,
    /// The live target the telemetry thread streams to.
    pub viewer: ViewerTarget,
    /// Geometry rate of the Rerun streams, Hz.
    pub geometry_hz: f64,
    /// Streaming and recording status, refreshed every frame.
    pub streaming: TelemetryStatus,
    /// The latest loop statistics.
    pub stats: LoopStats,
    /// Paused by the operator.
    pub paused: bool,
    /// Simulated seconds per real second.
    pub time_scale: f64,
    /// Whether the loop thread died (it should not).
    pub loop_fault: Option<String>,
}

impl Link {
    /// Starts the loop on `setup` and its telemetry thread.
    pub fn start(
        setup: RunSetup,
        realtime: bool,
        viewer: ViewerTarget,
        geometry_hz: f64,
    ) -> std::io::Result<Self> {
        let seed = setup.seed;
        let fault_plan = setup.faults;
        let (rt, telemetry) = spawn_threads(setup, realtime, viewer.clone(), geometry_hz)?;
        Ok(Self {
            rt,
            telemetry,
            fault_plan,
            realtime,
            seed,
            viewer,
            geometry_hz,
            streaming: TelemetryStatus::default(),
            stats: LoopStats::default(),
            paused: false,
            time_scale: 1.0,
            loop_fault: None,
        })
    }

    /// Ends both threads and starts them again on `setup` (another workpiece), streaming to
    /// `viewer`; a recording in progress is completed first. The time scale is kept.
    pub fn restart(&mut self, setup: RunSetup, viewer: ViewerTarget) -> std::io::Result<()> {
        self.shutdown();
        let (rt, telemetry) =
            spawn_threads(setup, self.realtime, viewer.clone(), self.geometry_hz)?;
        self.rt = rt;
        self.telemetry = telemetry;
        self.viewer = viewer;
        self.paused = false;
        self.loop_fault = None;
        if self.time_scale != 1.0 {
            self.rt.send(Command::SetTimeScale(self.time_scale));
        }
        Ok(())
    }

    /// Sends a command to the loop and notes it in `log` at `now_s` (a full ring is an error
    /// there).
    pub fn command(&mut self, c: Command, log: &mut EventLog, now_s: f64) {
        if !self.rt.send(c) {
            log.push(
                now_s,
                NoticeLevel::Error,
                "command ring full: the loop is not taking commands".into(),
            );
        }
        match c {
            Command::Pause => self.paused = true,
            Command::Resume => self.paused = false,
            // The run's history, path and metrics roll over at the reset event, not now:
            // samples still in flight belong to the old run.
            Command::Reset => self.paused = false,
            Command::SetTimeScale(s) => self.time_scale = s,
            _ => {}
        }
        let text = match c {
            // A parameter set is logged by the panel that sends it (its edits).
            Command::Apply { .. } => return,
            Command::InjectFault(f) if f.duration_s.is_finite() => {
                format!("operator: inject {} for {} s", f.kind.name(), f.duration_s)
            }
            Command::InjectFault(f) => format!("operator: inject {}", f.kind.name()),
            Command::AddFault(f) => format!("fault planned: {f}"),
            Command::Bookmark(label) => format!("operator: bookmark {label}"),
            c => format!("operator: {c:?}"),
        };
        log.push(now_s, NoticeLevel::Info, text);
    }

    /// Sends a command to the telemetry thread (never blocks).
    pub fn telemetry_command(&self, c: TelemetryCommand) {
        self.telemetry.send(c);
    }

    /// Refreshes what the threads report (stats, streaming status, whether the loop lives) and
    /// moves the telemetry thread's notices into `log` at `now_s`.
    pub fn refresh(&mut self, log: &mut EventLog, now_s: f64) {
        for n in self.telemetry.take_notices() {
            log.push(now_s, n.level, n.text);
        }
        self.streaming = self.telemetry.status();
        while let Ok(st) = self.rt.stats.pop() {
            self.stats = st;
        }
        if self.loop_fault.is_none() && !self.rt.is_running() {
            self.loop_fault =
                Some("the 1 kHz thread has ended; Reset restarts nothing: restart the app".into());
        }
    }

    /// Ends the loop, then the telemetry thread, which completes an open recording with every
    /// tick the loop produced (also on drop).
    pub fn shutdown(&mut self) {
        self.rt.shutdown();
        self.telemetry.shutdown();
    }
}

/// Starts the 1 kHz loop on `setup` and the telemetry thread that drains it, as the window
/// runs them (the process's memory is not locked: locking the whole window process, Mesa,
/// fonts and Rerun included, made it 372 MB resident instead of about 150 MB; the headless
/// loops, rt-check and stream-check, lock).
fn spawn_threads(
    setup: RunSetup,
    realtime: bool,
    viewer: ViewerTarget,
    geometry_hz: f64,
) -> std::io::Result<(RtHandle, TelemetryHandle)> {
    let (workpiece, plant, params) = ((*setup.workpiece).clone(), setup.rig, setup.params);
    let cfg = RtConfig {
        realtime,
        telemetry_capacity: 1 << 14,
        lock_memory: false,
        ..RtConfig::new(setup)
    };
    let mut rt = rt::spawn(cfg)?;
    let (samples, events) = rt.take_streams();
    let telemetry = telemetry::spawn(
        samples,
        events,
        workpiece,
        plant,
        params,
        viewer,
        geometry_hz,
    )?;
    Ok((rt, telemetry))
}
