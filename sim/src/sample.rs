//! What one control tick produces ([`Sample`]) and the control period: the leaf every other
//! module of a run (rig, faults, metrics, sinks, signals) builds on.

use crate::plant::PlantTruth;
use control::Telemetry;

/// Control period, s (1 kHz, Section 3.1).
pub const CONTROL_DT_SECS: f64 = 1e-3;

/// One tick's output: what the controller reported and what the plant truly did. The run's
/// events of the tick travel beside it ([`crate::TickOutput`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Tick number since the rig was built (a reset does not restart it).
    pub tick: u64,
    /// Version of the parameter set in force at this tick (0: the set the rig was built
    /// with; see [`crate::Rig::apply_params`]).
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
