//! Ticks per second of the whole loop (sensors, controller, true-world contact, RK4) on the
//! paper's run with 1, 10 and 200 obstacles: the paper's obstacle plus circles, boxes,
//! pentagons and walls on a 2 m grid away from the robot's path, which the bounding-circle
//! test skips; and the shipped `complex` and `corridor` worlds.
//! Also the grid's potential and contact query alone.
//! Run: `cargo bench -p wmr-bench --bench worlds` (throughput is in ticks, "elem/s").

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_scenario::scenario::ObstacleCfg;
use wmr_scenario::{load, Scenario};
use wmr_sim::{NullSink, Simulation};

fn mixed(i: usize) -> ObstacleCfg {
    let (x, y) = (12.0 + 2.0 * (i % 16) as f64, -15.0 + 2.0 * (i / 16) as f64);
    let name = Some(format!("o{i}"));
    match i % 4 {
        0 => ObstacleCfg::Circle {
            name,
            center: [x, y],
            radius: 0.3,
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        },
        1 => ObstacleCfg::Rectangle {
            name,
            center: [x, y],
            size: [0.8, 0.4],
            rotation_deg: 17.0 * i as f64,
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        },
        2 => ObstacleCfg::Polygon {
            name,
            vertices: vec![
                [x, y - 0.4],
                [x + 0.4, y - 0.1],
                [x + 0.25, y + 0.35],
                [x - 0.25, y + 0.35],
                [x - 0.4, y - 0.1],
            ],
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        },
        _ => ObstacleCfg::Segment {
            name,
            start: [x - 0.6, y],
            end: [x + 0.6, y + 0.3],
            thickness: 0.1,
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        },
    }
}

fn paper_with(n: usize) -> Scenario {
    let mut s = load::from_shipped("paper").unwrap();
    s.obstacles.extend((1..n).map(mixed));
    s.resolve()
}

fn worlds(c: &mut Criterion) {
    let mut g = c.benchmark_group("ticks");
    g.sample_size(20);
    let mut cases: Vec<(String, Scenario)> =
        [1usize, 10, 200].iter().map(|&n| (format!("paper_{n}_obstacles"), paper_with(n))).collect();
    cases.push(("complex".into(), load::from_shipped("complex").unwrap()));
    cases.push(("corridor".into(), load::from_shipped("corridor").unwrap()));
    for (name, s) in &cases {
        g.throughput(Throughput::Elements(s.ticks() + 1));
        g.bench_function(name.as_str(), |b| b.iter(|| Simulation::new(s).run(&mut NullSink).unwrap()));
    }
    g.finish();
}

/// The controller's potential and the true-world contact through the grid of
/// [`wmr_nav::ObstacleMap`], at a point in the paper obstacle's detection region.
fn grid(c: &mut Criterion) {
    use wmr_core::PotentialField;
    let mut g = c.benchmark_group("world");
    let z = [3.0, 2.3];
    for n in [1usize, 10, 200] {
        let s = paper_with(n);
        let w = wmr_nav::ObstacleMap::new(wmr_scenario::build::obstacles(&s), None, 0.25);
        g.bench_function(format!("potential_{n}_obstacles"), |b| {
            b.iter(|| std::hint::black_box(&w).potential(std::hint::black_box(z), [0.1, -0.05], 0.0))
        });
        g.bench_function(format!("contact_{n}_obstacles"), |b| {
            b.iter(|| std::hint::black_box(&w).contact(std::hint::black_box(z), 0.0, 0.25))
        });
    }
    g.finish();
}

criterion_group!(benches, grid, worlds);
criterion_main!(benches);
