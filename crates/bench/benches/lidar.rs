//! The simulated lidar's cost and the controller's on its scans (issue 21). The lidar is a
//! usual robot's: 720 beams over 270 degrees, 0.1 to 30 m, 1 cm noise, 1 % dropout, 20 Hz.
//!
//! Worlds:
//! - **narrow**: `scenarios/narrow.toml`, a BARN-like cellular world of 1,145 cylinders of
//!   radius 0.075 m on 0.15 m cells (a 9 m x 6 m field with a winding channel, walls around),
//!   a Jackal-like robot (17 kg, 0.42 m x 0.33 m box) seeing only through the lidar
//!   (`sensors.perception = "lidar"`, its local map), the `enhanced` law, a goal beyond the
//!   field 8 m away; the run ends there, or, held at the goal, lasts 100 s (100,001 ticks,
//!   2,001 scans).
//! - **clutter**: 100 obstacles of mixed shapes (discs, boxes, convex polygons, walls, 0.1 to
//!   0.5 m) at random over 20 m x 20 m (0.25 per m^2, the clutter sweeps' highest density),
//!   ten of them moving.
//!
//! Benchmarks:
//! - `lidar/cast_narrow`, `lidar/cast_clutter`: one scan's exact ranges through the world's
//!   ray index (`World::cast`), from the poses of the narrow episode and from free points of
//!   the clutter; `lidar/scan_narrow`: the same with the sensor model (noise, dropout, `f32`);
//!   `lidar/brute_force_narrow`: every beam against every obstacle, for comparison.
//! - `controller/replay_narrow`: the control session alone (local map, potential, safety
//!   layer, planners) over the narrow episode's recorded measurements and scans, every scan
//!   folded in.
//! - `episode/narrow_*`: the whole episode to the goal: without a lidar (the obstacles known),
//!   with the lidar scanning but the obstacles known, and seeing only through the lidar; and
//!   `narrow_100s_seeing_through_lidar`, held at the goal for the whole 100 s.
//!
//! `cargo bench -p wmr-bench --bench lidar` (throughput in scans or ticks, "elem/s");
//! `WMR_LIDAR_CPU=1 cargo bench -p wmr-bench --bench lidar -- cpu` prints CPU times (not wall
//! times, which swing on a busy machine): the episodes, a scan, and the controller's ticks with
//! and without a scan to fold.

use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_core::geometry::{Polygon, Segment};
use wmr_core::{Avoidance, Measurement, Obstacle, Shape};
use wmr_nav::scan::Scan;
use wmr_scenario::scenario::{LidarParams, Perception, ReferenceCfg};
use wmr_scenario::{build, laws, load, Scenario};
use wmr_sim::lidar::Lidar;
use wmr_sim::world::{Fan, FanCast, World};
use wmr_sim::{NullSink, Row, Simulation, Sink};

/// A reproducible number in `[0, 1)` from `k` (splitmix64).
fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 18_446_744_073_709_551_616.0
}

/// The narrow episode: `scenarios/narrow.toml` with the `enhanced` law, every tick logged;
/// `perception` `None` removes the lidar (the obstacles known, as without one). With `hold`
/// the goal's tolerance is 1 um, so that the run does not end when the robot gets there but
/// holds the goal, still scanning, for the whole 100 s.
fn narrow(perception: Option<Perception>, hold: bool) -> Scenario {
    let text = include_str!("../../../scenarios/narrow.toml");
    let mut s = load::from_str(text, "narrow", &[]).unwrap_or_else(|e| panic!("{e}")).scenario;
    laws::apply_law(&mut s, "enhanced").unwrap();
    s.simulation.log_every = 1;
    if hold {
        if let ReferenceCfg::Goal { tolerance, .. } = &mut s.reference {
            *tolerance = 1e-6;
        }
    }
    match perception {
        Some(p) => s.sensors.perception = p,
        None => {
            s.sensors.lidar = None;
            s.sensors.perception = Perception::Known;
        }
    }
    s.resolve()
}

fn world(s: &Scenario) -> World {
    World::new(build::obstacles(s), s.robot.footprint_radius).with_rays()
}

/// The clutter world: 100 mixed shapes over `[-10, 10]^2` m, every tenth moving.
fn clutter() -> Vec<Obstacle> {
    let mut obs = Vec::new();
    for i in 0..100u64 {
        let u = |k: u64| unit(10_000 + 16 * i + k);
        let (x, y) = (-10.0 + 20.0 * u(0), -10.0 + 20.0 * u(1));
        let size = 0.1 + 0.4 * u(2);
        let a = std::f64::consts::TAU * u(3);
        let shape = match i % 4 {
            0 => Shape::Circle { center: [x, y], radius: 0.5 * size },
            1 => {
                let (h, w) = (0.5 * size, 0.5 * size * (0.5 + u(4)));
                let (c, s) = (a.cos(), a.sin());
                let v: Vec<[f64; 2]> = [[-h, -w], [h, -w], [h, w], [-h, w]]
                    .iter()
                    .map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]])
                    .collect();
                Shape::Polygon(Polygon::new(&v).unwrap())
            }
            2 => {
                let k = 5 + (i / 4) as usize % 4;
                let v: Vec<[f64; 2]> = (0..k)
                    .map(|j| {
                        let b = a + std::f64::consts::TAU * j as f64 / k as f64;
                        [x + 0.5 * size * b.cos(), y + 0.5 * size * b.sin()]
                    })
                    .collect();
                Shape::Polygon(Polygon::new(&v).unwrap())
            }
            _ => Shape::Segment(Segment::new([x, y], [x + 4.0 * size * a.cos(), y + 4.0 * size * a.sin()], 0.05)),
        };
        let mut o = Obstacle::new(shape, Avoidance::default());
        if i % 10 == 5 {
            o.velocity = [0.6 * (u(5) - 0.5), 0.6 * (u(6) - 0.5)];
            o.turn_back_every = 4.0;
        }
        obs.push(o);
    }
    obs
}

/// Sensor poses at free points of the clutter (at least 0.4 m from every obstacle at t = 0).
fn clutter_poses(w: &World) -> Vec<[f64; 3]> {
    (0..4000u64)
        .map(|k| {
            [
                -9.0 + 18.0 * unit(50_000 + 3 * k),
                -9.0 + 18.0 * unit(50_001 + 3 * k),
                std::f64::consts::TAU * unit(50_002 + 3 * k),
            ]
        })
        .filter(|p| w.contact([p[0], p[1]], 0.0, 0.25).distance > 0.4)
        .take(64)
        .collect()
}

/// Every row and scan of a run.
#[derive(Default)]
struct Recording {
    rows: Vec<Row>,
    /// (time s, ranges m)
    scans: Vec<(f64, Vec<f32>)>,
}

impl Sink for Recording {
    fn row(&mut self, row: &Row) -> std::io::Result<()> {
        self.rows.push(*row);
        Ok(())
    }
    fn scan(&mut self, scan: &Scan<'_>, _pose: [f64; 3]) -> std::io::Result<()> {
        self.scans.push((scan.time, scan.ranges.to_vec()));
        Ok(())
    }
}

/// The narrow episode seeing through the lidar, recorded.
fn record_narrow() -> (Scenario, Recording) {
    let s = narrow(Some(Perception::Lidar), false);
    let mut rec = Recording::default();
    Simulation::new(&s).run(&mut rec).unwrap();
    (s, rec)
}

/// The sensor poses of a recording's scan ticks.
fn scan_poses(rec: &Recording) -> Vec<[f64; 3]> {
    let mut poses = Vec::new();
    let mut j = 0;
    for (t, _) in &rec.scans {
        while j < rec.rows.len() && rec.rows[j].t < *t {
            j += 1;
        }
        if let Some(r) = rec.rows.get(j) {
            poses.push([r.x, r.y, r.theta]);
        }
    }
    poses
}

/// Replay a recording through a fresh control session: every row's true state as the
/// measurement (the narrow scenario's sensors are exact), every scan handed over at its tick.
/// Returns (when `timed`) the wall time of the steps with a scan to fold and of the others, s,
/// and the number of scans handed over.
fn replay(s: &Scenario, rec: &Recording, lidar: &LidarParams, timed: bool) -> (f64, f64, usize) {
    let mut session = build::session(s);
    let fov = lidar.fov_deg.to_radians();
    let (mut with, mut without, mut j) = (0.0, 0.0, 0);
    for r in &rec.rows {
        let m = Measurement { x: r.x, y: r.y, theta: r.theta, v: r.v, omega: r.omega };
        let start = timed.then(Instant::now);
        let scanned = rec.scans.get(j).is_some_and(|(t, _)| *t == r.t);
        if scanned {
            let (t, ranges) = &rec.scans[j];
            let scan = Scan {
                time: *t,
                angle_min: -0.5 * fov,
                angle_increment: fov / (lidar.beams - 1) as f64,
                range_min: lidar.range_min,
                range_max: lidar.range_max,
                mount: [lidar.mount[0], lidar.mount[1], lidar.mount[2].to_radians()],
                ranges,
            };
            session.scan(&scan).unwrap();
            j += 1;
        }
        std::hint::black_box(session.step(r.t, &m));
        if let Some(t0) = start {
            let dt = t0.elapsed().as_secs_f64();
            if scanned {
                with += dt;
            } else {
                without += dt;
            }
        }
    }
    (with, without, j)
}

fn scans(c: &mut Criterion) {
    let (s, rec) = record_narrow();
    let narrow_world = world(&s);
    let clutter_world = World::new(clutter(), 0.25).with_rays();
    let p = s.sensors.lidar.unwrap();
    let fov = p.fov_deg.to_radians();
    let fan = Fan::new(-0.5 * fov, fov / (p.beams - 1) as f64, p.beams);
    let mut g = c.benchmark_group("lidar");
    g.throughput(Throughput::Elements(1));
    let narrow_poses = scan_poses(&rec);
    let clutter_poses = clutter_poses(&clutter_world);
    for (name, w, poses) in
        [("cast_narrow", &narrow_world, &narrow_poses), ("cast_clutter", &clutter_world, &clutter_poses)]
    {
        assert!(poses.len() >= 32, "{name}: {} poses", poses.len());
        let mut cast = FanCast::new(&fan, w);
        let mut k = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                let q = poses[k % poses.len()];
                k += 1;
                w.cast([q[0], q[1]], q[2], 0.05 * k as f64, p.range_max, &fan, &mut cast);
                std::hint::black_box(cast.ranges()[360])
            })
        });
        let st = cast.stats();
        let per = |x: u64| x as f64 / st.casts.max(1) as f64;
        eprintln!(
            "{name}: {} obstacles; per scan {:.0} looked at, {:.0} exact tests, {:.0} cells",
            w.obstacles().len(),
            per(st.obstacles),
            per(st.tests),
            per(st.cells)
        );
    }
    let mut lidar = Lidar::new(&p, 1, &narrow_world);
    let mut k = 0usize;
    g.bench_function("scan_narrow", |b| {
        b.iter(|| {
            let q = narrow_poses[k % narrow_poses.len()];
            k += 1;
            lidar.scan(&narrow_world, q, 0.05 * k as f64);
            std::hint::black_box(lidar.view().ranges[360])
        })
    });
    let mut dirs = vec![[0.0; 2]; fan.len()];
    g.sample_size(10);
    g.bench_function("brute_force_narrow", |b| {
        b.iter(|| {
            let q = narrow_poses[k % narrow_poses.len()];
            k += 1;
            fan.directions(q[2], &mut dirs);
            let mut hits = 0usize;
            for d in &dirs {
                hits += usize::from(narrow_world.cast_ray([q[0], q[1]], *d, 1.0, p.range_max).is_some());
            }
            hits
        })
    });
    g.finish();
    let mut g = c.benchmark_group("controller");
    g.sample_size(10);
    g.throughput(Throughput::Elements(rec.rows.len() as u64));
    g.bench_function("replay_narrow", |b| b.iter(|| replay(&s, &rec, &p, false).2));
    g.finish();
}

fn episode(c: &mut Criterion) {
    let mut g = c.benchmark_group("episode");
    g.sample_size(10);
    for (name, perception, hold) in [
        ("narrow_no_lidar", None, false),
        ("narrow_lidar_scanning", Some(Perception::Known), false),
        ("narrow_seeing_through_lidar", Some(Perception::Lidar), false),
        ("narrow_100s_seeing_through_lidar", Some(Perception::Lidar), true),
    ] {
        let s = narrow(perception, hold);
        g.throughput(Throughput::Elements(s.ticks() + 1));
        g.bench_function(name, |b| b.iter(|| Simulation::new(&s).run(&mut NullSink).unwrap()));
    }
    g.finish();
}

/// This thread's CPU time so far, s (user + system, from `/proc/thread-self/stat`, in clock
/// ticks of 10 ms): unlike wall time, not inflated by other programs on a busy machine.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    // after the name: state is field 0, utime 11, stime 12
    (ticks(11) + ticks(12)) / 100.0
}

/// `WMR_LIDAR_CPU=1 cargo bench -p wmr-bench --bench lidar -- cpu`: CPU times (module docs).
fn cpu(c: &mut Criterion) {
    if std::env::var("WMR_LIDAR_CPU").is_err() {
        return;
    }
    let _ = c;
    let repeats = 5;
    for (name, perception, hold) in [
        ("no_lidar", None, false),
        ("lidar_scanning", Some(Perception::Known), false),
        ("seeing_through_lidar", Some(Perception::Lidar), false),
        ("100s_seeing_through_lidar", Some(Perception::Lidar), true),
    ] {
        let s = narrow(perception, hold);
        let t = cpu_seconds();
        let mut summary = None;
        for _ in 0..repeats {
            summary = Some(Simulation::new(&s).run(&mut NullSink).unwrap());
        }
        let episode = (cpu_seconds() - t) / repeats as f64;
        let summary = summary.unwrap();
        eprintln!(
            "episode narrow {name}: {episode:.3} s CPU for {} ticks ({:?}, time to goal {:?} s, collided {}, min clearance {:.4} m)",
            summary.steps,
            summary.status,
            summary.time_to_goal,
            summary.collided,
            summary.min_clearance.unwrap_or(f64::NAN)
        );
    }
    let (s, rec) = record_narrow();
    let w = world(&s);
    let p = s.sensors.lidar.unwrap();
    let poses = scan_poses(&rec);
    let mut lidar = Lidar::new(&p, 1, &w);
    let t = cpu_seconds();
    for _ in 0..repeats {
        for (k, q) in poses.iter().enumerate() {
            lidar.scan(&w, *q, 0.05 * k as f64);
        }
    }
    let per_scan = (cpu_seconds() - t) / (repeats * poses.len()) as f64;
    eprintln!(
        "scan narrow: {:.1} us CPU per scan (720 beams, noise and dropout), {} scans",
        per_scan * 1e6,
        poses.len()
    );
    let t = cpu_seconds();
    for _ in 0..repeats {
        replay(&s, &rec, &p, false);
    }
    let session = (cpu_seconds() - t) / repeats as f64;
    let (with, without, n) = replay(&s, &rec, &p, true);
    let ticks = rec.rows.len();
    eprintln!(
        "controller on scans, narrow: {session:.3} s CPU for {ticks} steps and {n} scans; per tick {:.2} us with a scan to fold, {:.2} us without (wall, one pass)",
        with / n as f64 * 1e6,
        without / (ticks - n) as f64 * 1e6
    );
}

criterion_group!(benches, scans, episode, cpu);
criterion_main!(benches);
