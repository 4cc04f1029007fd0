//! The memory budget is checked before allocation: a hierarchical solve that would pass
//! `solver.memory_budget_mib` is refused with the figure it needs, and the process never held
//! much more than the budget (measured by a counting allocator).

use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene::{self, SolverMethod};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the bytes held now and the most held at once.
struct Counting;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded to the system allocator with the caller's layout
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = HELD.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above with this layout
        unsafe { System.dealloc(ptr, layout) };
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn a_solve_over_the_budget_is_refused_before_it_allocates() {
    // two offices at 0.25 m: about 23,000 leaves and 13 million links (some 700 MiB)
    let text = radiosity::generate::office(2, 0.25, 0).unwrap();
    let mut s = scene::parse_str(&text, "office.toml", None).unwrap();
    s.solver.method = SolverMethod::Hierarchical;
    s.solver.memory_budget_mib = 48;
    let before = HELD.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let err = pipeline::solve_scene(&s, &Silent).map(|_| ()).unwrap_err().to_string();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    eprintln!("{err}\npeak {:.1} MiB", peak as f64 / (1 << 20) as f64);
    assert!(
        err.contains("would need about") && err.contains("solver.memory_budget_mib = 48"),
        "{err}"
    );
    // the budget covers nodes and links; the geometry and BVH come on top (a few MiB here)
    assert!(peak < 64 << 20, "held {peak} bytes at most, for a budget of 48 MiB");
}
