//! # contourlab-sim
//!
//! Everything headless about a simulated run of the rig of Özdamar (2016):
//!
//! - the plant ([`Plant`]): a two-link direct-drive planar arm (Table 3.1 plus the tool's
//!   mass), joint friction with stiction, torque-limited drives (3.1)-(3.2), quantised
//!   encoders, a biased and noisy wrist force sensor that also feels the tool's inertia, a
//!   circular rolling tool with small contact friction;
//! - the workpiece ([`Workpiece`]): a contour of line and arc segments read from a file, with
//!   rough edges, and the fixture that goes with it;
//! - the rig ([`Rig`]): the controller of `contourlab-control` driving the plant, one
//!   [`Rig::step`] per tick, which also decides the end of the contour;
//! - a run ([`RunSetup`]: parameters, rig, workpiece, fixture, seed), its story as data
//!   ([`RunEvent`], decided in [`Rig::step`]) and its [`Metrics`] (one table, [`METRICS`],
//!   and one [`MetricsObserver`] that every driver feeds);
//! - the shipped presets ([`RunConfig`]) and the experiment sets of Section 3.3
//!   ([`experiments`]);
//! - what-if sweeps of one or two parameters over seeds ([`sweep`]);
//! - where ticks go ([`TickSink`], [`CsvSink`], [`Recording`]), the one table of signals
//!   ([`signals`]) and the workspace [`Scene`] that the window and Rerun draw.
//!
//! Nothing here knows of a GUI or of Rerun. The plant meets the controller only through
//! [`control::SensorReadings`] and [`control::DriveCommand`]; its true state
//! ([`PlantTruth`]) is for telemetry, metrics and tests. Every value the thesis leaves open
//! lives in [`PlantParams`] (`assets/rig.toml`). Noise is drawn from a seeded xoshiro256++
//! generator: same setup and seed, same bits.
//!
//! Read first: [`RunSetup::run`] (a whole headless run), [`Rig::step`] (one tick and the run's
//! events, decided there), [`MetricsObserver`] (where a run's metrics start and end) and the
//! tables every view is generated from: [`METRICS`], [`signals::SIGNALS`] and, in
//! `contourlab-control`, `PARAMS`.

pub mod bench;
pub mod beyond;
pub mod calibrate;
pub mod capture;
mod error;
pub mod events;
pub mod experiments;
pub mod faults;
pub mod metrics;
mod plant;
mod presets;
mod rig;
mod rig_params;
mod sample;
pub mod scene;
mod setup;
pub mod shape;
pub mod signals;
pub mod sink;
pub mod sweep;
pub mod tune;
mod workpiece;

pub use error::{FileError, RecordError, report};
pub use events::{EventKind, RunEvent};
pub use faults::{Fault, FaultKind, FaultPlan};
pub use metrics::{METRICS, MetricValue, Metrics, MetricsObserver};
pub use plant::{IntegratorTicks, Plant, PlantTruth};
pub use presets::{ConfigError, DEFAULT_PRESET, PRESETS, PresetMeta, RunConfig, to_toml};
pub use rig::{END_MARGIN_M, EVENTS_PER_TICK, REST_SPEED_M_S, Rig, TickOutput};
pub use rig_params::{
    ContactGeometry, ContactParams, DEFAULT_CONTACT_HOLD_M, DEFAULT_MIDPOINT_TOLERANCE_M_S,
    FrictionParams, Integrator, PlantParams, RIG_TOML, SensorParams,
};
pub use sample::{CONTROL_DT_SECS, Sample};
pub use scene::{PathTrace, Scene};
pub use setup::{REST_TIMEOUT_SECS, RunOutcome, RunSetup, WorkpieceGone};
pub use shape::RecoveredShape;
pub use sink::{CsvOut, CsvSink, EventsSink, Recording, RecordingSummary, Tee, TickSink};
pub use workpiece::{
    Contact, Contour, Fixture, LIBRARY as WORKPIECES, ROUGHNESS_TABLE_STEP_M, Roughness,
    SVG_TOLERANCE_MM, Segment, THESIS_WORKPIECE_TOML, Workpiece,
};
