//! # contourlab
//!
//! The application crate: the 1 kHz loop thread ([`rt`]), the telemetry thread that fans every
//! tick and its events out to the window, the Rerun viewer and the recorder ([`telemetry`]),
//! Rerun logging and `.rrd` recordings ([`rerun_log`]), the hosted web viewer ([`web`]) and the
//! workbench window ([`gui`]). The binary `contourlab` is its command line (`docs/cli.md`).
//! Everything headless (plant, rig, events, metrics, presets, experiments, CSV) is in
//! `contourlab-sim`.
//!
//! Read first: [`rt::spawn`] and [`rt::Command`] (the loop and what it takes), then
//! [`telemetry::spawn`] (how every tick reaches the views, and where the live loop's one
//! `sim::MetricsObserver` runs), [`rerun_log::RerunLogger`], and [`gui::Workbench`] with its
//! panels. The threads, drawn: `docs/architecture.md`.

pub mod alloc_count;
pub mod figures;
pub mod formats;
pub mod gui;
pub mod rerun_log;
pub mod rt;
pub mod soak;
pub mod sweep_task;
pub mod telemetry;
pub mod tune_task;
pub mod web;

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// glibc malloc arenas the process may use ([`bound_malloc_arenas`]).
pub const MALLOC_ARENAS: i32 = 2;

/// Blocks of at least this many bytes are mapped on their own, and given back to the system
/// when freed ([`bound_malloc_arenas`]): 1 MiB.
pub const MALLOC_MMAP_THRESHOLD_BYTES: i32 = 1 << 20;

/// Bounds glibc's malloc to [`MALLOC_ARENAS`] arenas; call first thing in `main`, before any
/// thread starts. glibc gives a new thread a new arena while others are in use (up to eight per
/// core), and memory freed in one arena is not reused by threads of another: each part of a
/// long recording is written by a new file-writer thread, and without the bound every few parts
/// left the process a few MiB larger (at 20× over 96 simulated minutes, 179 → 189 MiB in steps;
/// with it, flat at 176.4 MiB; docs/recordings.md, "Memory"). The 1 kHz thread does not
/// allocate, so it never waits on an arena.
///
/// It also fixes glibc's mmap threshold at [`MALLOC_MMAP_THRESHOLD_BYTES`]. By default glibc
/// raises the threshold to the size of the largest mapped block freed (up to 32 MiB); after
/// the first 10 s batch of a recording (several MB, [`rerun_log::FILE_BATCH_TICKS`]) is freed,
/// the next ones come from the heap, and what they leave there is not given back: the 30-minute
/// soak grew in steps of 2-20 MiB, 41.5 MiB in all, and 13.1 MiB with the threshold fixed
/// (docs/faults.md, "The soak"). Returns whether both were set
/// (elsewhere than on glibc there is nothing to bound).
pub fn bound_malloc_arenas() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only sets tunables of the allocator; M_ARENA_MAX takes any positive
        // count, M_MMAP_THRESHOLD any size up to 32 MiB.
        #[allow(unsafe_code)]
        let set = unsafe {
            libc::mallopt(libc::M_ARENA_MAX, MALLOC_ARENAS) == 1
                && libc::mallopt(libc::M_MMAP_THRESHOLD, MALLOC_MMAP_THRESHOLD_BYTES) == 1
        };
        set
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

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

/// Today's date (UTC), YYYY-MM-DD, from the system clock.
pub fn today() -> String {
    let days = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() / 86_400) as i64;
    // Days since 1970-01-01 to a civil date (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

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
