//! A counting allocator: it counts allocations made while the current thread is inside a
//! control tick, so the claim "a tick allocates nothing" is measured, not hoped.
//!
//! The library does not install it: a binary (or a test root) does, with
//! `#[global_allocator] static GLOBAL: CountingAlloc = CountingAlloc;`, as `main.rs` does.
//! [`is_counting`] tells whether it is installed, so that a reading of 0 allocations is never
//! mistaken for a measurement when nothing was counting.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

/// The system allocator plus a counter of allocations made inside ticks.
pub struct CountingAlloc;

static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static IN_TICK: Cell<bool> = const { Cell::new(false) };
    static IN_TICK_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping only touches an atomic
// and const-initialised thread-local `Cell`s, none of which allocate.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[inline]
fn note() {
    INSTALLED.store(true, Ordering::Relaxed);
    if IN_TICK.try_with(Cell::get).unwrap_or(false) {
        let _ = IN_TICK_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }
}

/// Whether the counting allocator is installed as the global allocator (it has seen an
/// allocation; every Rust program allocates before `main`'s first line of user code runs
/// its threads).
pub fn is_counting() -> bool {
    INSTALLED.load(Ordering::Relaxed)
}

/// Marks the current thread as inside (or outside) a control tick.
#[inline]
pub fn set_in_tick(on: bool) {
    IN_TICK.with(|c| c.set(on));
}

/// Allocations and frees counted inside ticks on the current thread since it started; `None`
/// when the counting allocator is not installed.
pub fn in_tick_allocations() -> Option<u64> {
    is_counting().then(|| IN_TICK_ALLOCATIONS.try_with(Cell::get).unwrap_or(0))
}
