//! The simulated lidar's cost (issue 21): 720 beams over 270 degrees, out to 30 m, in a narrow
//! world: 0.075 m discs on a 0.15 m lattice over 8.4 m x 8.4 m with 35 % of the cells filled
//! (about 900 discs), walls of discs around it (220 more), a corridor 0.9 m wide through the
//! middle, and three people (0.2 m discs) walking back and forth in it.
//!
//! - `lidar/cast_corridor`, `lidar/cast_clutter`: one scan's exact ranges through the world's
//!   ray index ([`World::cast`]), from poses along the corridor (where beams run far down it)
//!   and from free lattice points inside the clutter (where every beam closes near).
//! - `lidar/scan_corridor`: the same with the sensor model (1 cm noise, 1 % dropout, `f32`).
//! - `lidar/brute_force`: one scan testing every beam against every obstacle, for comparison.
//! - `episode/*`: the whole 100 s episode (100,001 ticks, 2,001 scans): without a lidar, with
//!   the lidar scanning (the controller told the obstacles), and seeing through it
//!   (`sensors.perception = "lidar"`, the controller's local map fed by the scans).
//!
//! Run: `cargo bench -p wmr-bench --bench lidar` (throughput in scans or ticks, "elem/s").

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_scenario::scenario::{LidarParams, ObstacleCfg, Perception, ReferenceCfg};
use wmr_scenario::{build, load, Scenario};
use wmr_sim::lidar::Lidar;
use wmr_sim::world::{Fan, FanCast, World};
use wmr_sim::{NullSink, Simulation};

/// A reproducible number in `[0, 1)` from `k` (splitmix64).
fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 18_446_744_073_709_551_616.0
}

fn disc(center: [f64; 2], radius: f64, velocity: Option<[f64; 2]>, turn_back_every: Option<f64>) -> ObstacleCfg {
    ObstacleCfg::Circle {
        name: None,
        center,
        radius,
        velocity,
        turn_back_every,
        safe_distance: None,
        detection_distance: None,
    }
}

/// The lattice's cell centres, with whether each is filled.
fn lattice() -> Vec<([f64; 2], bool)> {
    let mut cells = Vec::new();
    for i in 0..56 {
        for j in 0..56 {
            let p = [-4.125 + 0.15 * i as f64, -4.125 + 0.15 * j as f64];
            let corridor = p[1].abs() < 0.45;
            cells.push((p, !corridor && unit((i * 56 + j) as u64) < 0.35));
        }
    }
    cells
}

/// The narrow world: the paper's robot and controller (the `enhanced` law, which drives nose
/// first with feed-forward) tracking a line down the corridor at 0.07 m/s for 100 s.
fn narrow(perception: Option<Perception>) -> Scenario {
    let mut s = load::from_shipped("paper").unwrap();
    wmr_scenario::laws::apply_law(&mut s, "enhanced").unwrap();
    s.name = "narrow".into();
    s.obstacles = lattice().into_iter().filter(|c| c.1).map(|(p, _)| disc(p, 0.075, None, None)).collect();
    // walls of discs around the lattice
    for k in 0..55 {
        let a = -4.2 + 0.15 * k as f64;
        for p in [[a, -4.2], [-a, 4.2], [4.2, a], [-4.2, -a]] {
            s.obstacles.push(disc(p, 0.075, None, None));
        }
    }
    // three people walking up and down the corridor
    for (x, v) in [(-1.5, 0.25), (0.8, -0.2), (2.5, 0.3)] {
        s.obstacles.push(disc([x, 0.25], 0.2, Some([v, 0.0]), Some(4.0)));
    }
    s.robot.initial.x = -3.6;
    s.robot.initial.y = 0.0;
    s.robot.initial.heading_deg = 0.0;
    s.robot.initial.v = 0.0;
    s.robot.initial.omega = 0.0;
    s.reference = ReferenceCfg::Line { start: [-3.6, 0.0], heading_deg: 0.0, speed: 0.07 };
    s.simulation.duration = 100.0;
    if let Some(p) = perception {
        s.sensors.lidar = Some(LidarParams::default());
        s.sensors.perception = p;
    }
    s.resolve()
}

fn world(s: &Scenario) -> World {
    World::new(build::obstacles(s), s.robot.footprint_radius).with_rays()
}

/// Sensor poses `[x, y, yaw]` along the corridor.
fn corridor_poses() -> Vec<[f64; 3]> {
    (0..64)
        .map(|k| [-3.6 + 7.0 * k as f64 / 63.0, 0.1 * (unit(1000 + k) - 0.5), 0.4 * (unit(2000 + k) - 0.5)])
        .collect()
}

/// Sensor poses at free lattice points inside the clutter (no disc in the cell or next to it).
fn clutter_poses() -> Vec<[f64; 3]> {
    let cells = lattice();
    let filled = |p: [f64; 2]| cells.iter().any(|(q, f)| *f && (q[0] - p[0]).hypot(q[1] - p[1]) < 0.16);
    cells
        .iter()
        .filter(|(p, f)| !f && p[1].abs() > 0.6 && p[0].abs() < 3.8 && p[1].abs() < 3.8 && !filled(*p))
        .take(64)
        .enumerate()
        .map(|(k, (p, _))| [p[0], p[1], std::f64::consts::TAU * unit(3000 + k as u64)])
        .collect()
}

fn scans(c: &mut Criterion) {
    let s = narrow(Some(Perception::Known));
    let w = world(&s);
    let p = LidarParams::default();
    let fov = p.fov_deg.to_radians();
    let fan = Fan::new(-0.5 * fov, fov / (p.beams - 1) as f64, p.beams);
    let mut g = c.benchmark_group("lidar");
    g.throughput(Throughput::Elements(1));
    for (name, poses) in [("cast_corridor", corridor_poses()), ("cast_clutter", clutter_poses())] {
        assert!(poses.len() >= 32, "{name}: {} poses", poses.len());
        let mut cast = FanCast::new(&fan, &w);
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
    let poses = corridor_poses();
    let mut lidar = Lidar::new(&p, 1, &w);
    let mut k = 0usize;
    g.bench_function("scan_corridor", |b| {
        b.iter(|| {
            let q = poses[k % poses.len()];
            k += 1;
            lidar.scan(&w, q, 0.05 * k as f64);
            std::hint::black_box(lidar.view().ranges[360])
        })
    });
    let mut dirs = vec![[0.0; 2]; fan.len()];
    g.sample_size(10);
    g.bench_function("brute_force", |b| {
        b.iter(|| {
            let q = poses[k % poses.len()];
            k += 1;
            fan.directions(q[2], &mut dirs);
            let mut hits = 0usize;
            for d in &dirs {
                hits += usize::from(w.cast_ray([q[0], q[1]], *d, 1.0, p.range_max).is_some());
            }
            hits
        })
    });
    g.finish();
}

fn episode(c: &mut Criterion) {
    let mut g = c.benchmark_group("episode");
    g.sample_size(10);
    for (name, perception) in [
        ("no_lidar", None),
        ("lidar_scanning", Some(Perception::Known)),
        ("seeing_through_lidar", Some(Perception::Lidar)),
    ] {
        let s = narrow(perception);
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

/// `WMR_LIDAR_CPU=1 cargo bench -p wmr-bench --bench lidar -- cpu`: the CPU time (not wall time)
/// of the 100 s episodes and of the lidar alone over the poses of the episode, for a busy
/// machine where criterion's wall times swing.
fn cpu(c: &mut Criterion) {
    if std::env::var("WMR_LIDAR_CPU").is_err() {
        return;
    }
    let _ = c;
    for (name, perception) in [
        ("no_lidar", None),
        ("lidar_scanning", Some(Perception::Known)),
        ("seeing_through_lidar", Some(Perception::Lidar)),
    ] {
        let s = narrow(perception);
        let mut keep = wmr_sim::Decimator::with_stride(50);
        let t = cpu_seconds();
        let summary = Simulation::new(&s).run(&mut keep).unwrap();
        let episode = cpu_seconds() - t;
        let w = world(&s);
        let mut lidar = Lidar::new(&LidarParams::default(), 1, &w);
        let mut cast = FanCast::new(lidar.fan(), &w);
        let repeats = 10;
        let t = cpu_seconds();
        for _ in 0..repeats {
            for r in &keep.rows {
                let q = lidar.sensor_pose([r.x, r.y, r.theta]);
                w.cast([q[0], q[1]], q[2], r.t, 30.0, lidar.fan(), &mut cast);
            }
        }
        let casts = cpu_seconds() - t;
        let t = cpu_seconds();
        for _ in 0..repeats {
            for r in &keep.rows {
                lidar.scan(&w, [r.x, r.y, r.theta], r.t);
            }
        }
        let scans = cpu_seconds() - t;
        let n = (repeats * keep.rows.len()) as f64;
        eprintln!(
            "{name}: episode {episode:.2} s CPU ({:?}, ends at x = {:.2} m); over its {} scan poses: cast {:.1} us, scan with noise {:.1} us CPU per scan",
            summary.status,
            keep.rows.last().map_or(f64::NAN, |r| r.x),
            keep.rows.len(),
            casts / n * 1e6,
            scans / n * 1e6
        );
    }
}

criterion_group!(benches, scans, episode, cpu);
criterion_main!(benches);

#[allow(dead_code)]
fn probe() {
    use std::time::Instant;
    let Ok(d) = std::env::var("WMR_PROBE") else { return };
    let d: f64 = d.parse().unwrap();
    for (name, perception) in
        [("no_lidar", None), ("lidar_scanning", Some(Perception::Known)), ("seeing", Some(Perception::Lidar))]
    {
        let mut s = narrow(perception);
        s.simulation.duration = d;
        let t = Instant::now();
        let mut keep = wmr_sim::Decimator::with_stride(50);
        let sum = Simulation::new(&s).run(&mut keep).unwrap();
        let el = t.elapsed().as_secs_f64();
        // the lidar alone over the episode's poses
        let w = world(&s);
        let mut lidar = Lidar::new(&LidarParams::default(), 1, &w);
        let t2 = Instant::now();
        for r in &keep.rows {
            lidar.scan(&w, [r.x, r.y, r.theta], r.t);
        }
        let el2 = t2.elapsed().as_secs_f64();
        let st = lidar.stats();
        eprintln!("{name}: episode {el:.3} s ({:?}, collided {}), lidar alone {:.1} us/scan over {} scans: {:.0} looked at {:.0} tests {:.0} cells; end at ({:.2}, {:.2})",
            sum.status, sum.collided, el2 / keep.rows.len() as f64 * 1e6, keep.rows.len(), st.obstacles as f64 / st.casts as f64, st.tests as f64 / st.casts as f64, st.cells as f64 / st.casts as f64, keep.rows.last().unwrap().x, keep.rows.last().unwrap().y);
    }
}
