//! A counting global allocator: it counts allocations made while the current thread is inside
//! a control tick, so the claim "a tick allocates nothing" is measured, not hoped.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator plus a counter of allocations made inside ticks.
pub struct CountingAlloc;

thread_local! {
    static IN_TICK: Cell<bool> = const { Cell::new(false) };
    static IN_TICK_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping only touches
// const-initialised thread-local `Cell`s, which do not allocate.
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
    if IN_TICK.try_with(Cell::get).unwrap_or(false) {
        let _ = IN_TICK_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// Marks the current thread as inside (or outside) a control tick.
#[inline]
pub fn set_in_tick(on: bool) {
    IN_TICK.with(|c| c.set(on));
}

/// Allocations and frees counted inside ticks on the current thread since it started.
pub fn in_tick_allocations() -> u64 {
    IN_TICK_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_only_inside_ticks() {
        let before = in_tick_allocations();
        let v: Vec<u8> = Vec::with_capacity(16);
        drop(v);
        assert_eq!(in_tick_allocations(), before);
        set_in_tick(true);
        let v: Vec<u8> = Vec::with_capacity(16);
        set_in_tick(false);
        drop(v);
        assert!(in_tick_allocations() > before);
    }
}
