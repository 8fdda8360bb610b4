//! `contourlab`: the command line of the contour-tracking workbench.

mod cli;

use contourlab::alloc_count::CountingAlloc;

/// Counts allocations inside control ticks (`rt-check`'s `tick_allocations`).
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn main() {
    contourlab::bound_malloc_arenas();
    contourlab::install_interrupt_handler();
    if let Err(e) = cli::main() {
        // `contourlab ... | head`: the reader went away; that is not an error of ours.
        if e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        }) {
            std::process::exit(0);
        }
        eprintln!("error: {}", sim::report(e.as_ref()));
        std::process::exit(1);
    }
}
