//! The simulated lidar (issue 21): the indexed cast against a brute-force one over every
//! obstacle, REP 117's edge cases, hand-computed ranges through the mount, dropouts at their
//! rate, noise of its standard deviation, determinism, the scan schedule, and the scans reaching
//! the control session and the sink.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr_core::geometry::{Polygon, Segment};
use wmr_core::{Avoidance, Obstacle, Shape};
use wmr_nav::scan::Scan;
use wmr_scenario::scenario::LidarParams;
use wmr_scenario::{load, Scenario};
use wmr_sim::lidar::Lidar;
use wmr_sim::world::{Fan, FanCast, World};
use wmr_sim::{Row, Simulation, Sink};

fn circle(x: f64, y: f64, r: f64) -> Obstacle {
    Obstacle::new(Shape::Circle { center: [x, y], radius: r }, Avoidance::default())
}

/// A random world of `n` obstacles in a 12 m square: mostly discs, some boxes, polygons and
/// walls, a few moving (straight on or back and forth).
fn random_world(seed: u64, n: usize) -> Vec<Obstacle> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = Vec::with_capacity(n);
    for i in 0..n {
        let (x, y) = (rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
        let shape = match rng.random_range(0..10) {
            0 => Shape::Polygon(
                Polygon::rectangle(
                    [x, y],
                    [rng.random_range(0.1..1.5), rng.random_range(0.1..0.8)],
                    rng.random_range(0.0..PI),
                )
                .unwrap(),
            ),
            1 => {
                let r = rng.random_range(0.1..0.6);
                let k = rng.random_range(3..8);
                let a0 = rng.random_range(0.0..TAU);
                let v: Vec<[f64; 2]> = (0..k)
                    .map(|j| {
                        let a = a0 + TAU * j as f64 / k as f64;
                        [x + r * a.cos(), y + r * a.sin()]
                    })
                    .collect();
                Shape::Polygon(Polygon::new(&v).unwrap())
            }
            2 => {
                let (l, a) = (rng.random_range(0.0..4.0), rng.random_range(0.0..TAU));
                Shape::Segment(Segment::new([x, y], [x + l * a.cos(), y + l * a.sin()], rng.random_range(0.0..0.1)))
            }
            _ => Shape::Circle { center: [x, y], radius: rng.random_range(0.0..0.4) },
        };
        let mut o = Obstacle::new(shape, Avoidance::default());
        if i % 7 == 3 {
            o.velocity = [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)];
            if i % 2 == 0 {
                o.turn_back_every = rng.random_range(1.0..6.0);
            }
        }
        obs.push(o);
    }
    obs
}

/// The bench's world: discs of radius 0.075 m on a 0.15 m lattice, `fill` of the cells taken,
/// with a free corridor 0.9 m wide along y = 0, and two people walking across it.
fn lattice_world(seed: u64, fill: f64) -> Vec<Obstacle> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = Vec::new();
    for i in 0..56 {
        for j in 0..56 {
            let (x, y) = (-4.0 + 0.15 * i as f64, -4.0 + 0.15 * j as f64);
            if y.abs() > 0.45 && rng.random::<f64>() < fill {
                obs.push(circle(x, y, 0.075));
            }
        }
    }
    for (x, v) in [(-1.0, 0.3), (2.0, -0.25)] {
        let mut p = circle(x, -0.4, 0.2);
        p.velocity = [0.0, v];
        p.turn_back_every = 3.0;
        obs.push(p);
    }
    obs
}

/// Every beam of `fan` from `origin` turned by `yaw` at `t`: the indexed cast (with and without
/// the index) against every obstacle tested one by one, bit for bit.
fn check_exact(obs: &[Obstacle], fan: &Fan, origin: [f64; 2], yaw: f64, t: f64, max: f64) -> usize {
    let indexed = World::new(obs.to_vec(), 0.25).with_rays();
    let plain = World::new(obs.to_vec(), 0.25);
    let mut hits = 0;
    for w in [&indexed, &plain] {
        let mut cast = FanCast::new(fan, w);
        w.cast(origin, yaw, t, max, fan, &mut cast);
        for (i, (&got, d)) in cast.ranges().iter().zip(cast.directions()).enumerate() {
            let want = w.cast_ray(origin, *d, t, max).unwrap_or(f64::INFINITY);
            assert_eq!(got.to_bits(), want.to_bits(), "beam {i} from {origin:?} yaw {yaw} at t = {t}: {got} vs {want}");
            hits += usize::from(got.is_finite());
        }
    }
    hits
}

#[test]
fn indexed_casts_equal_casting_against_every_obstacle() {
    let fans =
        [Fan::new(-0.75 * PI, 1.5 * PI / 719.0, 720), Fan::new(-PI, TAU / 360.0, 361), Fan::new(-0.25, 0.5 / 63.0, 64)];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut hits, mut beams) = (0, 0);
    for seed in 0..12u64 {
        let obs = if seed % 3 == 2 {
            lattice_world(seed, 0.35)
        } else {
            random_world(seed, [5, 40, 200, 600][seed as usize % 4])
        };
        for _ in 0..6 {
            let origin = [rng.random_range(-7.0..7.0), rng.random_range(-7.0..7.0)];
            let (yaw, t) = (rng.random_range(-10.0..10.0), rng.random_range(0.0..20.0));
            let fan = &fans[rng.random_range(0..fans.len())];
            let max = [30.0, 3.0, 0.5][rng.random_range(0..3)];
            hits += check_exact(&obs, fan, origin, yaw, t, max);
            beams += 2 * fan.len();
        }
        // from the corridor of the lattice, where most beams close near and some run far
        if seed % 3 == 2 {
            check_exact(&obs, &fans[0], [0.3, 0.05], 0.2, 1.0, 30.0);
        }
    }
    // the worlds are seen: a good share of the beams hit something
    assert!(hits * 4 > beams, "{hits} hits of {beams} beams");
}

/// In the dense lattice the rings stop early: from the corridor and from inside the clutter,
/// every beam as the brute force gives it, with a fraction of the obstacles looked at.
#[test]
fn dense_worlds_stop_early_and_stay_exact() {
    let fan = Fan::new(-0.75 * PI, 1.5 * PI / 719.0, 720);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for seed in 0..3 {
        let obs = lattice_world(100 + seed, 0.35);
        let world = World::new(obs.clone(), 0.25).with_rays();
        let mut cast = FanCast::new(&fan, &world);
        for k in 0..40 {
            let origin = if k % 2 == 0 {
                [rng.random_range(-3.5..3.5), rng.random_range(-0.3..0.3)]
            } else {
                [rng.random_range(-4.0..4.5), rng.random_range(-4.0..4.5)]
            };
            let (yaw, t) = (rng.random_range(-PI..PI), rng.random_range(0.0..10.0));
            world.cast(origin, yaw, t, 30.0, &fan, &mut cast);
            for (i, (&got, d)) in cast.ranges().iter().zip(cast.directions()).enumerate() {
                let want = world.cast_ray(origin, *d, t, 30.0).unwrap_or(f64::INFINITY);
                assert_eq!(got.to_bits(), want.to_bits(), "beam {i} from {origin:?} at t = {t}: {got} vs {want}");
            }
        }
        let st = cast.stats();
        // about 1,000 obstacles; far fewer looked at per scan, and about a beam's worth of tests
        let per = |x: u64| x as f64 / st.casts as f64;
        eprintln!(
            "lattice {seed}: {} obstacles, per cast {:.0} looked at, {:.0} tests, {:.0} cells",
            obs.len(),
            per(st.obstacles),
            per(st.tests),
            per(st.cells)
        );
        assert!(per(st.obstacles) < 0.5 * obs.len() as f64);
        assert!(per(st.tests) < 4.0 * 720.0);
    }
}

fn params(beams: usize, fov_deg: f64) -> LidarParams {
    LidarParams { beams, fov_deg, noise_std: 0.0, dropout: 0.0, ..LidarParams::default() }
}

#[test]
fn ranges_through_the_mount_by_hand() {
    // the robot at (1, 2) heading +90 deg; the sensor 0.2 m ahead of P0 and turned -90 deg, so
    // it looks along +x from (1, 2.2); a disc of radius 0.5 centred at (4, 2.2) is 2.5 m away
    let world = World::new(vec![circle(4.0, 2.2, 0.5)], 0.25).with_rays();
    let p = LidarParams { mount: [0.2, 0.0, -90.0], ..params(181, 180.0) };
    let mut l = Lidar::new(&p, 0, &world);
    l.scan(&world, [1.0, 2.0, FRAC_PI_2], 0.0);
    let s = l.view();
    assert_eq!((s.ranges.len(), s.angle_min, s.angle_increment), (181, -FRAC_PI_2, PI / 180.0));
    assert_eq!(s.mount, [0.2, 0.0, -FRAC_PI_2]);
    assert!((f64::from(s.ranges[90]) - 2.5).abs() < 1e-6, "{}", s.ranges[90]);
    // the beam 5 deg to the left meets the disc where |(1 + r cos 5, 2.2 + r sin 5) - c| = 0.5
    let a = 5f64.to_radians();
    let b = -3.0 * a.cos();
    let r = -b - (b * b - (9.0 - 0.25)).sqrt();
    assert!((f64::from(s.ranges[95]) - r).abs() < 1e-6, "{} vs {r}", s.ranges[95]);
    // the disc subtends asin(0.5 / 3) = 9.6 deg each side: beam 9 deg off hits, 10 deg misses
    assert!(s.ranges[99].is_finite() && s.ranges[81].is_finite());
    assert_eq!((s.ranges[100], s.ranges[80]), (f32::INFINITY, f32::INFINITY));
    assert_eq!(s.ranges[0], f32::INFINITY);
}

#[test]
fn rep_117_too_near_nothing_in_range_and_inside() {
    let p = LidarParams { range_min: 0.3, range_max: 5.0, ..params(360, 360.0) };
    // a disc 0.2 m from the sensor (too near), another 6 m away (beyond range)
    let obs = vec![circle(0.3, 0.0, 0.1), circle(-6.5, 0.0, 0.5)];
    let world = World::new(obs, 0.25).with_rays();
    let mut l = Lidar::new(&p, 0, &world);
    l.scan(&world, [0.0, 0.0, 0.0], 0.0);
    let s = l.view();
    let ahead = 180; // -180 deg + 180 * (360 / 359) deg: about 0.5 deg left of straight ahead
    assert_eq!(s.ranges[ahead], f32::NEG_INFINITY);
    assert!((l.exact_ranges()[ahead] - 0.2).abs() < 1e-4);
    // behind, the far disc is beyond range_max: +inf, and so is everything else
    assert_eq!(s.ranges[0], f32::INFINITY);
    assert!(s.ranges.iter().all(|r| *r == f32::INFINITY || *r == f32::NEG_INFINITY));
    assert_eq!(s.check(360, 0.0), Ok(()));
    // inside an obstacle every beam is too near
    l.scan(&world, [0.3, 0.05, 1.0], 0.1);
    assert!(l.view().ranges.iter().all(|r| *r == f32::NEG_INFINITY));
    assert!(l.exact_ranges().iter().all(|r| *r == 0.0));
    // an empty world: nothing in range
    let empty = World::new(Vec::new(), 0.25).with_rays();
    let mut l = Lidar::new(&p, 0, &empty);
    l.scan(&empty, [0.0, 0.0, 0.0], 0.0);
    assert!(l.view().ranges.iter().all(|r| *r == f32::INFINITY));
    // a non-finite pose sees nothing (a diverged run), never a panic
    l.scan(&empty, [f64::NAN, 0.0, 0.0], 0.2);
    assert!(l.view().ranges.iter().all(|r| *r == f32::INFINITY));
}

/// A square room of walls 4 m wide around the sensor: every beam hits.
fn room() -> World {
    let w = |a: [f64; 2], b: [f64; 2]| Obstacle::new(Shape::Segment(Segment::new(a, b, 0.05)), Avoidance::default());
    World::new(
        vec![
            w([-2.0, -2.0], [2.0, -2.0]),
            w([2.0, -2.0], [2.0, 2.0]),
            w([2.0, 2.0], [-2.0, 2.0]),
            w([-2.0, 2.0], [-2.0, -2.0]),
        ],
        0.25,
    )
    .with_rays()
}

#[test]
fn dropouts_and_noise_have_their_rates() {
    let world = room();
    let p = LidarParams { noise_std: 0.02, dropout: 0.2, ..params(720, 270.0) };
    let mut l = Lidar::new(&p, 11, &world);
    let (mut n, mut dropped, mut sum, mut sq) = (0usize, 0usize, 0.0, 0.0);
    for k in 0..200 {
        l.scan(&world, [0.3, -0.2, 0.01 * k as f64], 0.05 * k as f64);
        for (r, exact) in l.view().ranges.iter().zip(l.exact_ranges()) {
            n += 1;
            if r.is_nan() {
                dropped += 1;
            } else {
                let e = f64::from(*r) - exact;
                sum += e;
                sq += e * e;
            }
        }
    }
    let rate = dropped as f64 / n as f64;
    // 144,000 beams: the rate's standard error is sqrt(0.2 * 0.8 / n) = 0.00105; 5 sigma
    assert!((rate - 0.2).abs() < 5.0 * (0.16 / n as f64).sqrt(), "dropout rate {rate}");
    let m = (n - dropped) as f64;
    let (mean, std) = (sum / m, (sq / m - (sum / m).powi(2)).sqrt());
    assert!(mean.abs() < 5.0 * 0.02 / m.sqrt(), "noise mean {mean}");
    assert!((std - 0.02).abs() < 5.0 * 0.02 / (2.0 * m).sqrt() + 1e-6, "noise std {std}");
    // no noise and no dropout: the exact ranges, as f32
    let mut l = Lidar::new(&params(720, 270.0), 11, &world);
    l.scan(&world, [0.3, -0.2, 0.4], 0.0);
    for (r, exact) in l.view().ranges.iter().zip(l.exact_ranges()) {
        assert_eq!(*r, *exact as f32);
    }
    // everything dropped
    let mut l = Lidar::new(&LidarParams { dropout: 1.0, ..params(100, 90.0) }, 0, &world);
    l.scan(&world, [0.0; 3], 0.0);
    assert!(l.view().ranges.iter().all(|r| r.is_nan()));
}

/// A noisy lidar on the `complex` world, seeing through it (`sensors.perception = "lidar"`).
fn lidar_scenario(sets: &[&str]) -> Scenario {
    let text = format!(
        "{}\n[sensors]\nperception = \"lidar\"\n[sensors.lidar]\nbeams = 360\nnoise_std = 0.01\ndropout = 0.02\n",
        wmr_scenario::shipped::find("complex").unwrap().text
    );
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load::from_str(&text, "complex-lidar", &sets).unwrap_or_else(|e| panic!("{e}")).scenario
}

/// Keeps every scan it is given, with the pose, and the rows' poses by time.
#[derive(Default)]
struct Scans {
    scans: Vec<(f64, Vec<f32>, [f64; 3])>,
    rows: Vec<Row>,
}

impl Sink for Scans {
    fn row(&mut self, row: &Row) -> std::io::Result<()> {
        self.rows.push(*row);
        Ok(())
    }
    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> std::io::Result<()> {
        self.scans.push((scan.time, scan.ranges.to_vec(), pose));
        Ok(())
    }
}

#[test]
fn scans_are_deterministic_and_reach_the_session_and_the_sink() {
    let s = lidar_scenario(&["simulation.duration=6.0"]);
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s);
        let mut sink = Scans::default();
        let summary = sim.run(&mut sink).unwrap();
        (sim, sink, summary)
    };
    let (sim, a, summary) = run(&s);
    assert_eq!(summary.steps, s.ticks());
    // 20 Hz over 6 s from t = 0: 121 scans, at 0, 0.05, ... 6.0
    assert_eq!(a.scans.len(), 121);
    assert_eq!(sim.lidar().unwrap().scans(), 121);
    for (k, (t, ranges, _)) in a.scans.iter().enumerate() {
        assert!((t - 0.05 * k as f64).abs() < 1e-12, "scan {k} at {t}");
        assert_eq!(ranges.len(), 360);
    }
    // the session folded every scan into its local map, none refused
    assert_eq!(sim.refused_scans(), 0);
    assert_eq!(sim.session().local_map().unwrap().scans(), 121);
    // the pose given with a scan is the true pose of that tick's row
    for (t, _, pose) in &a.scans {
        let row = a.rows.iter().find(|r| r.t == *t).unwrap();
        assert_eq!(*pose, [row.x, row.y, row.theta]);
    }
    // the robot sees the world: some scans have returns
    assert!(a.scans.iter().any(|(_, r, _)| r.iter().any(|v| v.is_finite())));
    // the same seed gives the same scans and rows, byte for byte, also from other threads at once
    let (_, b, _) = run(&s);
    let bits = |x: &Scans| x.scans.iter().flat_map(|(_, r, _)| r.iter().map(|v| v.to_bits())).collect::<Vec<u32>>();
    assert_eq!(bits(&a), bits(&b));
    let threads: Vec<_> = (0..3)
        .map(|_| {
            std::thread::spawn({
                let s = s.clone();
                move || bits(&run(&s).1)
            })
        })
        .collect();
    for t in threads {
        assert_eq!(t.join().unwrap(), bits(&a));
    }
    // another seed, other noise
    let (_, c, _) = run(&lidar_scenario(&["simulation.duration=6.0", "simulation.seed=99"]));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn scan_count_is_rate_times_duration_plus_the_first() {
    for (rate, duration, step) in
        [(20.0f64, 2.0f64, 0.001f64), (7.0, 1.0, 0.001), (10.0, 1.0, 0.02), (3.0, 2.5, 0.01), (1000.0, 0.05, 0.001)]
    {
        let s = lidar_scenario(&[
            &format!("sensors.lidar.rate={rate}"),
            &format!("simulation.duration={duration}"),
            &format!("simulation.step={step}"),
            "sensors.perception=\"known\"",
        ]);
        let mut sim = Simulation::new(&s);
        let mut sink = Scans::default();
        sim.run(&mut sink).unwrap();
        let want = (rate * duration + 1e-9).floor() as usize + 1;
        assert_eq!(sink.scans.len(), want, "{rate} Hz for {duration} s every {step} s");
        // scan j at the first tick at or after j / rate
        for (j, (t, _, _)) in sink.scans.iter().enumerate() {
            let due = j as f64 / rate;
            let tick = (due / step - 1e-9).ceil() * step;
            assert!((t - tick).abs() < 1e-9, "{rate} Hz: scan {j} at {t}, due {due}, tick {tick}");
        }
    }
}

#[test]
fn without_a_lidar_nothing_is_scanned() {
    let s = load::from_shipped("complex").unwrap();
    let mut sim = Simulation::new(&s);
    let mut sink = Scans::default();
    sim.run(&mut sink).unwrap();
    assert!(sim.lidar().is_none() && sink.scans.is_empty());
}
