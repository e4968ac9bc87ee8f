//! The cost of one control step: the Rust session against the C ABI (`wmr_controller_step`
//! called through its `extern "C"` symbol), on the measurements of the paper's first second.
//! `cargo bench -p wmr-bench --bench ffi_step`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use wmr::{wmr_controller, wmr_controller_free, wmr_controller_new_from_name, wmr_controller_step, wmr_status};
use wmr_scenario::build::{scenario_from_name, session};
use wmr_sim::SimPlant;

/// The (t, measurement) of the paper's first `n` ticks, closed-loop.
fn ticks(n: u64) -> Vec<(f64, [f64; 5])> {
    let s = scenario_from_name("paper", None).unwrap();
    let (mut plant, mut session) = (SimPlant::new(&s), session(&s));
    (0..n)
        .map(|k| {
            let t = k as f64 * s.simulation.step;
            let m = plant.measure();
            plant.step(session.step(t, &m).wheels);
            (t, [m.x, m.y, m.theta, m.v, m.omega])
        })
        .collect()
}

struct Handle(*mut wmr_controller);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: a live handle from wmr_controller_new_from_name, freed once.
        unsafe { wmr_controller_free(self.0) }
    }
}

fn bench(c: &mut Criterion) {
    let n = 1000;
    let seq = ticks(n);
    let s = scenario_from_name("paper", None).unwrap();
    let mut g = c.benchmark_group("step x1000");
    g.bench_function("rust session", |b| {
        b.iter_batched_ref(
            || session(&s),
            |session| {
                for (t, m) in &seq {
                    let m = wmr_core::Measurement { x: m[0], y: m[1], theta: m[2], v: m[3], omega: m[4] };
                    black_box(session.step(*t, black_box(&m)).wheels);
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("c abi", |b| {
        b.iter_batched_ref(
            || {
                let mut h = std::ptr::null_mut();
                // SAFETY: a NUL-terminated name, NULL law, a writable out-pointer.
                let r = unsafe { wmr_controller_new_from_name(c"paper".as_ptr(), std::ptr::null(), &mut h) };
                assert_eq!(r, wmr_status::WMR_OK);
                Handle(h)
            },
            |h| {
                let mut tau = [0.0; 2];
                for (t, m) in &seq {
                    // SAFETY: a live handle; 5 readable and 2 writable doubles.
                    let r = unsafe { wmr_controller_step(h.0, *t, black_box(m).as_ptr(), 5, tau.as_mut_ptr(), 2) };
                    black_box((r, tau));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
