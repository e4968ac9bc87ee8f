//! The avoidance potential (value, gradient, Hessian-vector product) of worlds of 1, 10 and
//! 200 obstacles of mixed shapes, at a point inside one obstacle's detection region, the rest
//! farther away (a realistic tick: the robot is near one or two obstacles at a time), and the
//! cost of one evaluation per shape kind.
//! Run: `cargo bench -p wmr-bench --bench potential`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use wmr_core::geometry::{Polygon, Segment};
use wmr_core::{Avoidance, Obstacle, PotentialField, Shape};

/// Obstacle `i` of a mixed world: circles, boxes, pentagons and walls on a 2 m grid east of
/// the paper's obstacle.
pub fn mixed(i: usize) -> Obstacle {
    let (x, y) = (12.0 + 2.0 * (i % 16) as f64, -15.0 + 2.0 * (i / 16) as f64);
    let shape = match i % 4 {
        0 => Shape::Circle { center: [x, y], radius: 0.3 },
        1 => Shape::Polygon(Polygon::rectangle([x, y], [0.8, 0.4], 0.3 * i as f64).unwrap()),
        2 => Shape::Polygon(
            Polygon::new(&[
                [x, y - 0.4],
                [x + 0.4, y - 0.1],
                [x + 0.25, y + 0.35],
                [x - 0.25, y + 0.35],
                [x - 0.4, y - 0.1],
            ])
            .unwrap(),
        ),
        _ => Shape::Segment(Segment::new([x - 0.6, y], [x + 0.6, y + 0.3], 0.05)),
    };
    Obstacle::new(shape, Avoidance::default())
}

fn world(n: usize) -> Vec<Obstacle> {
    let mut w = vec![Obstacle::new(Shape::Circle { center: [3.0, 1.8], radius: 0.2 }, Avoidance::default())];
    w.extend((1..n).map(mixed));
    w
}

fn potential(c: &mut Criterion) {
    let z = [3.0, 2.3]; // 0.3 m from the paper obstacle's surface: inside its detection region
    let w = [0.1, -0.05];
    let mut g = c.benchmark_group("potential");
    for n in [1usize, 10, 200] {
        let obs = world(n);
        g.bench_function(format!("{n}_obstacles"), |b| {
            b.iter(|| black_box(obs.as_slice()).potential(black_box(z), w, 0.0))
        });
    }
    // one evaluation of each kind with the point in its detection region
    for (name, i) in [("circle", 4usize), ("rectangle", 5), ("pentagon", 6), ("wall", 7)] {
        let ob = [mixed(i)];
        let (c0, r) = ob[0].shape.bounding_circle();
        let z = [c0[0] + r + 0.2, c0[1] + 0.05];
        assert!(ob[0].shape.distance(z) < 0.6);
        g.bench_function(format!("one_{name}_near"), |b| b.iter(|| black_box(&ob[..]).potential(black_box(z), w, 0.0)));
    }
    g.finish();
}

criterion_group!(benches, potential);
criterion_main!(benches);
