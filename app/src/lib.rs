//! # contourlab
//!
//! The application crate: the 1 kHz loop thread ([`rt`]), the telemetry thread that fans every
//! tick out to the window, the Rerun viewer and the recorder ([`telemetry`]), Rerun logging and
//! `.rrd` recordings ([`rerun_log`]), and the workbench window ([`gui`]). The binary
//! `contourlab` is its command line. Everything headless (plant, rig, metrics, presets,
//! experiments, CSV) is in `contourlab-sim`.

pub mod alloc_count;
pub mod figures;
pub mod gui;
pub mod rerun_log;
pub mod rt;
pub mod soak;
pub mod sweep_task;
pub mod telemetry;
pub mod web;

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs a Ctrl+C handler that sets [`interrupted`] (runs and the window then end cleanly,
/// completing their files). Safe to call more than once.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Release));
}

/// Whether Ctrl+C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Acquire)
}

/// The unit tests count tick allocations too.
#[cfg(test)]
#[global_allocator]
static TEST_ALLOCATOR: alloc_count::CountingAlloc = alloc_count::CountingAlloc;

#[cfg(test)]
mod tests {
    use super::alloc_count::*;

    #[test]
    fn counts_only_inside_ticks() {
        assert!(is_counting());
        let before = in_tick_allocations().unwrap();
        let v: Vec<u8> = Vec::with_capacity(16);
        drop(v);
        assert_eq!(in_tick_allocations(), Some(before));
        set_in_tick(true);
        let v: Vec<u8> = Vec::with_capacity(16);
        set_in_tick(false);
        drop(v);
        assert!(in_tick_allocations().unwrap() > before);
    }
}
