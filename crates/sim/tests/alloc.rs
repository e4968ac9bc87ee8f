//! The tick loop makes no heap allocation (Drake's `simulator_limit_malloc_test` in spirit): a
//! counting global allocator, and a whole `paper` run with and without CSV logging.

#![allow(unsafe_code)] // a counting global allocator needs `unsafe impl GlobalAlloc`

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use wmr_sim::{load, CsvSink, NullSink, Simulation};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn tick_loop_does_not_allocate() {
    for name in ["paper", "paper-pd", "table1"] {
        let s = load::from_shipped(name).unwrap();
        let mut sim = Simulation::new(&s);
        let before = ALLOCS.load(Ordering::SeqCst);
        let summary = sim.run(&mut NullSink).unwrap();
        let during = ALLOCS.load(Ordering::SeqCst) - before;
        assert_eq!(summary.steps, 60_000);
        assert_eq!(during, 0, "{name}: {during} allocations in a run without logging");

        let mut sim = Simulation::new(&s);
        let mut csv = CsvSink::new(std::io::sink()).unwrap();
        let before = ALLOCS.load(Ordering::SeqCst);
        sim.run(&mut csv).unwrap();
        let during = ALLOCS.load(Ordering::SeqCst) - before;
        assert_eq!(during, 0, "{name}: {during} allocations in a run logging every tick to CSV");
    }
}
