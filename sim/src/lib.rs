//! # contourlab-sim
//!
//! The simulated rig of Özdamar (2016): a two-link direct-drive planar arm (Table 3.1 plus the
//! tool's mass), joint friction with stiction, torque-limited drives (3.1)-(3.2), quantised
//! encoders, a biased and noisy wrist force sensor that also feels the tool's inertia, a
//! circular rolling tool with small contact friction, and a stiff workpiece with rough edges
//! whose contour is read from a file of line and arc segments.
//!
//! The plant meets the controller only through [`control::SensorReadings`] and
//! [`control::DriveCommand`]; its true state ([`Plant::truth`]) is for telemetry and tests.
//! Every value the thesis leaves open lives in [`PlantParams`], loaded from `assets/rig.toml`.
//! Noise is drawn from a seeded xoshiro256++ generator: same inputs and seed, same bits.

mod contour;
mod error;
mod params;
mod plant;

pub use contour::{Contact, Contour, Fixture, Roughness, Segment, Workpiece};
pub use error::FileError;
pub use params::{ContactParams, FrictionParams, PlantParams, SensorParams};
pub use plant::{Plant, PlantTruth};
