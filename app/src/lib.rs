//! # contourlab
//!
//! The application crate: it joins the controllers (`control`) and the simulated rig (`sim`)
//! into a [`Rig`], computes the thesis's metrics over runs ([`Metrics`]), knows the shipped
//! presets and the five experiment sets of Section 3.3 ([`experiments`]), and writes CSV
//! recordings. The binary `contourlab` is its command line.

pub mod alloc_count;
pub mod bench;
pub mod config;
pub mod csv;
pub mod experiments;
pub mod gui;
mod metrics;
mod rig;
pub mod rt;

pub use config::{ConfigError, RunConfig};
pub use metrics::{Metrics, MetricsAccumulator};
pub use rig::{CONTROL_DT_SECS, Rig, RunOutcome, run};
