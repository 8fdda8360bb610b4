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
pub mod record;
mod rig;
pub mod rt;
pub mod telemetry;

pub use config::{ConfigError, RunConfig};
pub use metrics::{Metrics, MetricsAccumulator};
pub use rig::{CONTROL_DT_SECS, Rig, RunOutcome, run, run_until};

static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Installs a Ctrl+C handler that sets [`interrupted`] (runs and the window then end cleanly,
/// completing their files). Safe to call more than once.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::Release));
}

/// Whether Ctrl+C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::Acquire)
}
