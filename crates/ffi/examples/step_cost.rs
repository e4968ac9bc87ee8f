//! The cost of one control step, Rust session against the C ABI, robust to a loaded machine:
//! rounds of 1000 paper steps through each, alternated, and the fastest round of each kept (a
//! minimum is what the code costs; interference only adds). Complements the criterion bench
//! (`benches/step.rs`). `cargo run --release -p wmr-ffi --example step_cost [rounds]`.

use std::hint::black_box;
use std::time::Instant;

use wmr::{wmr_controller_free, wmr_controller_new_from_name, wmr_controller_reset, wmr_controller_step, wmr_status};
use wmr_scenario::build::{scenario_from_name, session};
use wmr_sim::SimPlant;

fn main() {
    let rounds: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(300);
    let s = scenario_from_name("paper", None).expect("paper");
    let (mut plant, mut session) = (SimPlant::new(&s), session(&s));
    let seq: Vec<(f64, [f64; 5])> = (0..1000u64)
        .map(|k| {
            let t = k as f64 * s.simulation.step;
            let m = plant.measure();
            plant.step(session.step(t, &m).wheels);
            (t, [m.x, m.y, m.theta, m.v, m.omega])
        })
        .collect();
    let mut h = std::ptr::null_mut();
    // SAFETY: a NUL-terminated name, NULL law, a writable out-pointer.
    assert_eq!(
        unsafe { wmr_controller_new_from_name(c"paper".as_ptr(), std::ptr::null(), &mut h) },
        wmr_status::WMR_OK
    );
    let (mut best_rust, mut best_c) = (f64::INFINITY, f64::INFINITY);
    let mut check = (0.0, 0.0);
    for _ in 0..rounds {
        session.reset();
        let t0 = Instant::now();
        let mut last = [0.0; 2];
        for (t, m) in &seq {
            let m = wmr_core::Measurement { x: m[0], y: m[1], theta: m[2], v: m[3], omega: m[4] };
            last = session.step(*t, black_box(&m)).wheels;
        }
        best_rust = best_rust.min(t0.elapsed().as_secs_f64());
        check.0 = black_box(last[0]);
        // SAFETY: a live handle.
        unsafe { wmr_controller_reset(h) };
        let t0 = Instant::now();
        let mut tau = [0.0; 2];
        for (t, m) in &seq {
            // SAFETY: a live handle; 5 readable and 2 writable doubles.
            let r = unsafe { wmr_controller_step(h, *t, black_box(m).as_ptr(), 5, tau.as_mut_ptr(), 2) };
            black_box(r);
        }
        best_c = best_c.min(t0.elapsed().as_secs_f64());
        check.1 = black_box(tau[0]);
    }
    assert_eq!(check.0.to_bits(), check.1.to_bits(), "both paths compute the same torques");
    // SAFETY: the live handle, freed once.
    unsafe { wmr_controller_free(h) };
    let (r, c) = (best_rust * 1e6, best_c * 1e6);
    println!("rust session: {r:.1} ns per step");
    println!("c abi:        {c:.1} ns per step ({:+.1} %)", (c / r - 1.0) * 100.0);
}
