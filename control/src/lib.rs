//! # contourlab-control
//!
//! The controllers of the contourlab rig, after Özdamar, *Robotic contour tracking with force
//! control and an operational space disturbance observer* (MSc thesis, Sabancı University,
//! 2016). Equation numbers in the docs are the thesis's.
//!
//! This crate knows nothing of the plant. It meets the (real or simulated) rig through two plain
//! structs: [`SensorReadings`] (what the encoders and the wrist force sensor report) and
//! [`DriveCommand`] (what the motor drives receive). [`Supervisor`] sequences a whole run;
//! the pieces it is built from ([`LowPass`], [`VelocityEstimator`], [`JointSpaceController`],
//! [`TaskSpaceController`], [`HybridController`], [`NormalEstimator`], [`Sequencer`],
//! [`safety::check`]) are usable on their own.
//!
//! Parameters come from one table, [`PARAMS`]: the structs of [`ControllerParams`], their
//! defaults, validation and the workbench's instrument panel are generated from it, and
//! [`ControllerParams::to_si`] converts a set to SI once, when it is applied.
//!
//! Every step is allocation-free and the crate builds `no_std` (disable the default `std`
//! feature); all transcendental functions go through `libm`, so results are bit-identical with
//! and without `std`.
//!
//! Read first: [`Supervisor::step`] (one tick, top to bottom: measure, safety, the phase's law,
//! drive), [`HybridController`] (2.35)-(2.45), [`NormalEstimator`] (2.46)-(2.47), and
//! [`StopReason`] with its [`StopKind`].
//!
//! Conventions (`docs/thesis.md`, "Sign conventions"): SI units and radians inside. `F_m` is the force the tool exerts on the
//! workpiece; the contact normal `n = (cos θ_n, sin θ_n)` points from the tool into the
//! workpiece and the tangent is `t = (-sin θ_n, cos θ_n)`; a positive `v_c` moves along `+t`.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod adapt;
mod filter;
mod hybrid;
mod joint;
pub mod math;
mod model;
pub mod monitor;
mod normal;
mod params;
mod phase;
pub mod safety;
mod sequencer;
mod supervisor;
mod task;
mod telemetry;
mod trajectory;
mod types;

pub use filter::{LowPass, LowPass2, VelocityEstimator};
pub use hybrid::{HybridController, HybridGains, HybridInputs, HybridOutput};
pub use joint::{JointGains, JointOutput, JointSpaceController};
pub use model::{ArmModel, ArmTerms, JointTrig};
pub use monitor::{MonitorCounts, MonitorLimits, SensorMonitor};
pub use normal::{NormalEstimator, NormalEstimatorOutput, NormalGains};
pub use params::{
    ControllerParams, EstimationParams, ForceParams, MonitorParams, MotionParams, ORDERED, PARAMS,
    Panel, ParamChange, ParamError, ParamSpec, RecoveryGains, RecoveryParams, SafetyParams,
    SequenceParams, SiParams, Source, TangentController, VelocityParams, param,
};
pub use phase::{Phase, Sensor, StopKind, StopReason};
pub use safety::SafetyLimits;
pub use sequencer::{Fixture, Reference, SequenceTiming, Sequencer};
pub use supervisor::{HOLD_RELEASE_SPEED_M_S, HOLD_SPEED_M_S, HOLD_TICKS, Supervisor};
pub use task::{TaskOutput, TaskSpaceController};
pub use telemetry::Telemetry;
pub use trajectory::{Trapezoid, TrapezoidSample};
pub use types::{DriveCommand, DriveLimits, SensorReadings, Vec2};
