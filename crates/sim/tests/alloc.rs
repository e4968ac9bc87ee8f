//! The tick loop makes no heap allocation (Drake's `simulator_limit_malloc_test` in spirit): a
//! counting global allocator, and a whole `paper` run with and without CSV logging.

#![allow(unsafe_code)] // a counting global allocator needs `unsafe impl GlobalAlloc`

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use wmr_scenario::load;

use wmr_sim::{CsvSink, NullSink, Simulation};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only allocations of the thread that runs the simulation are counted: the test harness's
    /// own threads allocate at random moments.
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst) - before
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn tick_loop_does_not_allocate() {
    for name in ["paper", "paper-pd", "table1"] {
        let s = load::from_shipped(name).unwrap();
        let mut sim = Simulation::new(&s);
        let mut steps = 0;
        let during = allocations(|| steps = sim.run(&mut NullSink).unwrap().steps);
        assert_eq!(steps, 60_000);
        assert_eq!(during, 0, "{name}: {during} allocations in a run without logging");

        let mut sim = Simulation::new(&s);
        let mut csv = CsvSink::new(std::io::sink()).unwrap();
        let during = allocations(|| {
            sim.run(&mut csv).unwrap();
        });
        assert_eq!(during, 0, "{name}: {during} allocations in a run logging every tick to CSV");
    }
    // the counter does count: a Vec allocates
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}
