//! The core pieces one tick is made of: the plant derivative (one RK4 stage), the ESO update,
//! and a whole controller step (observer, kinematic law, dynamic law, mapping) on the paper's
//! world. `cargo bench -p wmr-bench --bench core_pieces`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wmr_core::potential::NoObstacles;
use wmr_core::reference::Line;
use wmr_core::{
    Avoidance, Controller, ControllerParams, Eso, EsoParams, Measurement, Obstacle, Plant, PlantState, Shape,
};

fn pieces(c: &mut Criterion) {
    let plant = Plant::default();
    let s = PlantState { x: 1.0, y: 1.5, theta: 1.047, v: 0.35, omega: 0.2 };
    c.bench_function("plant_derivative", |b| {
        b.iter(|| plant.derivative(black_box(&s), black_box([-40.0, 3.9]), black_box([0.7, 0.1])))
    });
    let mut eso = Eso::new(EsoParams::default(), [0.35, 0.2]);
    c.bench_function("eso_step", |b| b.iter(|| eso.step(black_box([0.351, 0.199]), black_box([-4.0, 5.2]), 1e-3)));
    let m = Measurement { x: 2.6, y: 2.3, theta: 3.9, v: -0.2, omega: 0.1 };
    let r = Line::default().sample(10.0);
    let world = [Obstacle::new(Shape::Circle { center: [3.0, 1.8], radius: 0.2 }, Avoidance::default())];
    let mut ctl = Controller::new(ControllerParams::default(), &m);
    c.bench_function("control_law_paper_world", |b| {
        b.iter(|| ctl.step(black_box(&m), black_box(&r), &world[..], 10.0, 1e-3))
    });
    let mut ctl = Controller::new(ControllerParams::default(), &m);
    c.bench_function("control_law_no_obstacles", |b| {
        b.iter(|| ctl.step(black_box(&m), black_box(&r), &NoObstacles, 10.0, 1e-3))
    });
}

criterion_group!(benches, pieces);
criterion_main!(benches);
