//! The control session as a component: a loop outside the simulator (the scenario's plant
//! measured, the session stepped, the plant stepped) ends where `Simulation::run` ends, bit for
//! bit; `step` allocates nothing; every bad input gets zero torque and a status saying why.

#![allow(unsafe_code)] // a counting global allocator needs `unsafe impl GlobalAlloc`

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use wmr_core::Measurement;
use wmr_nav::session::StepStatus;
use wmr_scenario::build::{scenario_from_name, scenario_from_text};
use wmr_sim::{NullSink, SimPlant, Simulation};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Close the loop of `scenario` outside the simulator; returns the final true state's bits
/// and the number of allocations made inside the loop.
fn close_loop(name: &str, sets: &[&str]) -> ([u64; 5], [u64; 5], usize) {
    let text = wmr_scenario::shipped::find(name).unwrap().text;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = wmr_scenario::load::from_str(text, name, &sets).unwrap().scenario;
    let mut sim = Simulation::new(&s);
    sim.run(&mut NullSink).unwrap();
    let bits = |p: &wmr_core::PlantState| [p.x, p.y, p.theta, p.v, p.omega].map(f64::to_bits);
    let want = bits(sim.state());

    let mut plant = SimPlant::new(&s);
    let mut session = wmr_scenario::build::session(&s);
    let n = s.ticks();
    let before = allocs();
    for k in 0..=n {
        let t = k as f64 * s.simulation.step;
        let m = plant.measure();
        let step = session.step(t, &m);
        assert_eq!(step.status, StepStatus::Ok, "tick {k}");
        if k < n {
            plant.step(step.wheels);
        }
    }
    let made = allocs() - before;
    (want, bits(plant.state()), made)
}

#[test]
fn an_outside_loop_ends_where_the_simulator_ends_without_allocating() {
    // the paper; a noisy, delayed, disturbed run; obstacles without a detection range
    let cases: [(&str, &[&str]); 3] = [
        ("paper", &[]),
        ("paper", &["sensors.noise_std_xy=0.001", "sensors.delay_ticks=3", "sensors.encoder_counts_per_rev=2048"]),
        ("complex", &[]),
    ];
    for (name, sets) in cases {
        let (want, got, made) = close_loop(name, sets);
        assert_eq!(want, got, "{name} {sets:?}");
        assert_eq!(made, 0, "{name} {sets:?}: allocations in the loop");
    }
}

#[test]
fn bad_inputs_get_zero_torque_and_a_status() {
    let s = scenario_from_name("paper", None).unwrap();
    let mut c = wmr_scenario::build::session(&s);
    let dt = s.simulation.step;
    let m = Measurement { x: 1.0, y: 1.5, theta: 1.0, v: 0.3, omega: 0.1 };
    assert_eq!(c.status(), StepStatus::NotStarted);
    let bad = Measurement { v: f64::NAN, ..m };
    assert_eq!(c.step(0.0, &bad).status, StepStatus::NonFiniteMeasurement);
    assert_eq!(c.step(f64::INFINITY, &m).status, StepStatus::NonFiniteTime);
    // nothing started: the first good step starts the observer at its measurement
    let first = c.step(0.0, &m);
    assert_eq!(first.status, StepStatus::Ok);
    assert!(first.wheels[0] != 0.0);
    assert_eq!(c.diagnostics().command.eso.x1, [m.v, m.omega]);
    for (t, want) in [(0.0, StepStatus::TimeNotIncreasing), (-dt, StepStatus::TimeNotIncreasing)] {
        let r = c.step(t, &m);
        assert_eq!((r.wheels, r.status), ([0.0; 2], want));
        assert_eq!(c.diagnostics().steps, 1);
        assert_eq!(c.controller().state.u_prev, [0.0; 2], "the observer assumes zero torque after a rejection");
    }
    let inf = Measurement { omega: f64::NEG_INFINITY, ..m };
    assert_eq!(c.step(dt, &inf).status, StepStatus::NonFiniteMeasurement);
    assert_eq!(c.step(dt, &m).status, StepStatus::Ok);
    // a skip of 2 periods: refused, and the clock moves to it
    let r = c.step(3.0 * dt, &m);
    assert_eq!((r.wheels, r.status), ([0.0; 2], StepStatus::TimeSkipped));
    assert_eq!(c.step(4.0 * dt, &m).status, StepStatus::Ok);
    // a small jitter is fine
    assert_eq!(c.step(5.4 * dt, &m).status, StepStatus::Ok);
    assert_eq!(c.diagnostics().steps, 4);
    // a measurement far beyond anything physical drives the command to infinity
    let huge = Measurement { v: f64::MAX, omega: f64::MAX, ..m };
    let r = c.step(6.4 * dt, &huge);
    assert_eq!((r.wheels, r.status), ([0.0; 2], StepStatus::NonFiniteCommand));
    c.reset();
    assert_eq!(c.status(), StepStatus::NotStarted);
    let again = c.step(0.0, &m);
    assert_eq!(again.wheels.map(f64::to_bits), first.wheels.map(f64::to_bits), "reset restarts exactly");
}

#[test]
fn diagnostics_report_reference_observer_and_clearance() {
    let s = scenario_from_name("complex", Some("pd")).unwrap();
    let mut c = wmr_scenario::build::session(&s);
    let mut plant = SimPlant::new(&s);
    let m = plant.measure();
    c.step(0.0, &m);
    let d = c.diagnostics();
    let r = c.reference().sample(0.0);
    assert_eq!(d.reference, r);
    assert_eq!(d.measurement, m);
    let contact = c.world().contact([m.x, m.y], 0.0, c.footprint());
    assert_eq!(d.clearance, contact.distance - c.footprint());
    assert!(d.clearance.is_finite() && d.clearance > 0.0);
    assert_eq!(d.known_obstacles, s.obstacles.len());
    // the PD law has no observer: its estimates are reported as zero
    assert_eq!(d.command.eso.x1, [0.0; 2]);
    assert!(scenario_from_text("[robot]\nmass = -1\n", "bad.toml", None).unwrap_err().contains("bad.toml"));
    assert!(scenario_from_name("paper", Some("nope")).is_err());
    assert!(scenario_from_name("papr", None).unwrap_err().contains("paper"));
}
