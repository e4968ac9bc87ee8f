//! Building the scenario of one episode: deterministic sampling from the sweep's seed and the
//! episode's index only, so any episode can be rebuilt alone (shards, resume) and the result
//! does not depend on the order or the thread that runs it.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use wmr_scenario::scenario::ObstacleCfg;
use wmr_scenario::Scenario;

use crate::spec::{Dist, SweepSpec, CLEAR_END_SECONDS, POLYGON_VERTICES, WALL_HALF_LENGTH, WALL_THICKNESS};

/// SplitMix64: a well-mixed 64-bit hash, used to derive independent seeds.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The random stream of one (episode, purpose) pair.
fn rng(seed: u64, purpose: u64, episode: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(splitmix64(seed ^ splitmix64(purpose)));
    r.set_stream(episode);
    r
}

/// The sampled values of one episode, as `(key, TOML value)` in the order of `spec.vary`.
pub fn sample(spec: &SweepSpec, episode: u64) -> Vec<(String, toml::Value)> {
    let mut grid_index = episode % spec.grid_size().max(1);
    spec.vary
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut r = rng(spec.seed, 1 + i as u64, episode);
            let value = match &v.dist {
                Dist::Uniform { low, high } => {
                    toml::Value::Float(if low == high { *low } else { r.random_range(*low..=*high) })
                }
                Dist::Normal { mean, std, min, max } => {
                    let mut x =
                        if *std > 0.0 { Normal::new(*mean, *std).map_or(*mean, |n| n.sample(&mut r)) } else { *mean };
                    if let Some(lo) = min {
                        x = x.max(*lo);
                    }
                    if let Some(hi) = max {
                        x = x.min(*hi);
                    }
                    toml::Value::Float(x)
                }
                Dist::Choice { values } => values[r.random_range(0..values.len())].clone(),
                Dist::Grid { values } => {
                    let n = values.len() as u64;
                    let j = grid_index % n;
                    grid_index /= n;
                    values[j as usize].clone()
                }
            };
            (v.key.clone(), value)
        })
        .collect()
}

/// The simulation seed of an episode (used unless the sweep sets or varies `simulation.seed`).
pub fn episode_seed(spec: &SweepSpec, episode: u64) -> u64 {
    splitmix64(splitmix64(spec.seed) ^ episode)
}

/// Format a TOML value the way it appears in `episodes.csv` and in an override.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        // Debug is the shortest round-trip form and always marks a float ("1.0", "1e-7")
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// The overrides of one episode: the fixed `set`, the seed, then the sampled values.
pub fn overrides(spec: &SweepSpec, sampled: &[(String, toml::Value)], episode: u64) -> Vec<String> {
    let mut o: Vec<String> = spec.set.iter().map(|(k, v)| format!("{k}={}", value_text(v))).collect();
    let seeded = spec.set.contains_key("simulation.seed") || spec.vary.iter().any(|v| v.key == "simulation.seed");
    if !seeded {
        o.push(format!("simulation.seed={}", episode_seed(spec, episode) >> 1));
    }
    o.extend(sampled.iter().map(|(k, v)| format!("{k}={}", value_text(v))));
    o
}

/// The reference points a kept-clear end stays away from (`keep_clear_end`): the reference
/// every 10 ms over the run's last [`CLEAR_END_SECONDS`] (the whole run if it is shorter),
/// and half the largest distance between consecutive samples (m), which the clearance is
/// widened by so that the reference between two samples is covered too.
pub fn clear_end_samples(s: &Scenario) -> (Vec<[f64; 2]>, f64) {
    let reference = wmr_scenario::build::reference(&s.reference);
    let t1 = s.simulation.duration;
    let t0 = (t1 - CLEAR_END_SECONDS).max(0.0);
    let n = ((t1 - t0) / 0.01).ceil().clamp(1.0, 1e7) as usize;
    let pts: Vec<[f64; 2]> = (0..=n).map(|k| reference.sample(t0 + (t1 - t0) * k as f64 / n as f64).pos).collect();
    let gap = pts.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).fold(0.0, f64::max);
    (pts, 0.5 * gap)
}

/// The random streams of the generators (each episode has its own of each).
const FIELD_STREAM: u64 = 0xB0B;
/// The stream of the cellular worlds.
const CELLULAR_STREAM: u64 = 0xCE11;
/// The stream of the people.
const PEOPLE_STREAM: u64 = 0x9E09;

/// What the generators made of an episode's world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldInfo {
    /// The obstacles `[random_obstacles]` drew (either kind).
    pub drawn: usize,
    /// The cellular world (`kind = "cellular"`), with its way through.
    pub cellular: Option<crate::cellular::World>,
    /// How many people `[random_people]` added.
    pub people: Option<usize>,
}

/// The narrowest width of the robot's footprint, m: the smallest distance between two parallel
/// lines that hold `robot.footprint` between them (over the directions of its edges, which is
/// where the smallest is for a convex polygon), or the footprint circle's diameter.
pub fn footprint_width(s: &Scenario) -> f64 {
    match &s.robot.footprint {
        Some(v) if v.len() >= 3 => (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len = dx.hypot(dy);
                v.iter().map(|p| ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx).abs() / len).fold(0.0, f64::max)
            })
            .filter(|w| w.is_finite())
            .fold(f64::INFINITY, f64::min),
        _ => 2.0 * s.robot.footprint_radius,
    }
}

/// Make the episode's world in a loaded scenario: `[random_obstacles]` (a random field added
/// to the scenario's obstacles, or a cellular world in place of them, with the goal reference
/// and the start's heading it sets), then `[random_people]`. Each generator draws from a
/// stream of its own, seeded by the sweep's `seed` and the episode's index only.
pub fn make_world(spec: &SweepSpec, s: &mut Scenario, episode: u64) -> Result<WorldInfo, String> {
    let mut info = WorldInfo::default();
    match &spec.random_obstacles {
        None => {}
        Some(crate::spec::RandomWorld::Field(_)) => info.drawn = add_random_obstacles(spec, s, episode)?,
        Some(crate::spec::RandomWorld::Cellular(cfg)) => {
            let mut r = rng(spec.seed, CELLULAR_STREAM, episode);
            let start = [s.robot.initial.x, s.robot.initial.y];
            let world = crate::cellular::generate(cfg, start, footprint_width(s), &mut r)?;
            s.obstacles = world.obstacles();
            info.drawn = s.obstacles.len();
            s.robot.initial.heading_deg = 90.0;
            let goal = world.layout.goal();
            s.reference = match &s.reference {
                wmr_scenario::scenario::ReferenceCfg::Goal { heading_deg, tolerance, speed_limit, .. } => {
                    wmr_scenario::scenario::ReferenceCfg::Goal {
                        goal,
                        heading_deg: *heading_deg,
                        tolerance: *tolerance,
                        speed_limit: *speed_limit,
                    }
                }
                // a goal with its defaults, as a file that names only the goal gets
                _ => toml::from_str(&format!("kind = \"goal\"\ngoal = [{:?}, {:?}]\n", goal[0], goal[1]))
                    .map_err(|e| format!("random_obstacles (cellular): the goal reference: {e}"))?,
            };
            info.cellular = Some(world);
        }
    }
    if let Some(cfg) = &spec.random_people {
        let mut r = rng(spec.seed, PEOPLE_STREAM, episode);
        info.people = Some(crate::people::add_people(cfg, s, &mut r)?);
    }
    Ok(info)
}

/// A drawn value from `[lo, hi]` (`lo` itself, and no draw, when the range is one value).
fn draw(r: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if lo == hi {
        lo
    } else {
        r.random_range(lo..=hi)
    }
}

/// One random obstacle of kind `kind` (a name of [`crate::spec::SHAPES`]) around centre `c` with drawn
/// size `rad` (m); polygons and walls draw the rest of their geometry from `r`.
fn random_obstacle(r: &mut ChaCha8Rng, kind: &str, name: String, c: [f64; 2], rad: f64) -> ObstacleCfg {
    use std::f64::consts::{PI, TAU};
    match kind {
        "polygon" => {
            // n vertices on the circle of radius `rad`, in order around it, each within a
            // quarter of its sector from the sector's middle: convex, the centre inside
            let n = r.random_range(POLYGON_VERTICES);
            let phase = r.random_range(0.0..TAU);
            let vertices = (0..n)
                .map(|k| {
                    let a = phase + TAU * (k as f64 + r.random_range(-0.25..=0.25)) / n as f64;
                    [c[0] + rad * a.cos(), c[1] + rad * a.sin()]
                })
                .collect();
            ObstacleCfg::Polygon {
                name: Some(name),
                vertices,
                velocity: None,
                turn_back_every: None,
                safe_distance: None,
                detection_distance: None,
            }
        }
        "wall" => {
            let half = rad * draw(r, WALL_HALF_LENGTH);
            let a = r.random_range(0.0..PI);
            let (dx, dy) = (half * a.cos(), half * a.sin());
            ObstacleCfg::Segment {
                name: Some(name),
                start: [c[0] - dx, c[1] - dy],
                end: [c[0] + dx, c[1] + dy],
                thickness: WALL_THICKNESS * rad,
                velocity: None,
                turn_back_every: None,
                safe_distance: None,
                detection_distance: None,
            }
        }
        _ => ObstacleCfg::Circle {
            name: Some(name),
            center: c,
            radius: rad,
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        },
    }
}

/// Add the episode's random obstacle field to a loaded scenario; returns how many were drawn.
///
/// Each obstacle draws, from the episode's own stream: its centre in `region`, its size from
/// `radius`, its shape from `shapes` (no draw when there is one), then what the shape needs.
/// A draw whose surface is within `max(footprint, d_s) + start_margin` of the robot's start,
/// or (with `keep_clear_end`) within its `d_d` plus the footprint radius of the reference over
/// the last 10 s, is rejected and drawn again; after `1000 (count + 1)` draws the episode
/// gives up with a message saying how many were placed and what rejected the rest.
pub fn add_random_obstacles(spec: &SweepSpec, s: &mut Scenario, episode: u64) -> Result<usize, String> {
    let Some(cfg) = spec.random_obstacles.as_ref().and_then(|r| r.field()) else { return Ok(0) };
    let [[x0, y0], [x1, y1]] = cfg.region;
    let count = cfg.count();
    if !cfg.keep_base {
        s.obstacles.clear();
    }
    let start = [s.robot.initial.x, s.robot.initial.y];
    let d_s = s.avoidance.safe_distance;
    let foot = s.robot.footprint_radius;
    let keep = foot.max(d_s) + cfg.start_margin;
    let end = cfg.keep_clear_end.then(|| clear_end_samples(s));
    let mut r = rng(spec.seed, FIELD_STREAM, episode);
    let (mut placed, mut tries) = (0, 0);
    let (mut near_start, mut near_end) = (0u64, 0u64);
    while placed < count {
        tries += 1;
        if tries > 1000 * (count + 1) {
            let mut why = vec![format!(
                "{near_start} within {} m of the start (max(footprint, d_s) + start_margin, from the surface)",
                value_text(&toml::Value::Float(keep))
            )];
            if end.is_some() {
                why.push(format!(
                    "{near_end} within d_d + footprint of the reference over its last {CLEAR_END_SECONDS} s (keep_clear_end)"
                ));
            }
            return Err(format!(
                "random_obstacles: placed {placed} of {count} obstacles in region {:?} after {} draws; rejected: {}. \
                 Enlarge or move `region`, or draw fewer obstacles",
                cfg.region,
                tries - 1,
                why.join(", ")
            ));
        }
        let c = [r.random_range(x0..=x1), r.random_range(y0..=y1)];
        let rad = draw(&mut r, cfg.radius);
        let kind = match cfg.shapes.len() {
            1 => cfg.shapes[0].as_str(),
            n => cfg.shapes[r.random_range(0..n)].as_str(),
        };
        let ob = random_obstacle(&mut r, kind, format!("random {}", placed + 1), c, rad);
        let shape = ob.try_shape().map_err(|e| format!("random_obstacles: a drawn {kind} is not valid: {e}"))?;
        let from_start = match shape {
            // the expression sweeps have always used for circles, to the last bit
            wmr_core::Shape::Circle { .. } => (c[0] - start[0]).hypot(c[1] - start[1]) - rad,
            _ => shape.distance(start),
        };
        if from_start <= keep {
            near_start += 1;
            continue;
        }
        if let Some((pts, widen)) = &end {
            let limit = ob.radii(&s.avoidance).1 + foot + widen;
            if pts.iter().any(|p| !shape.surely_beyond(*p, limit) && shape.distance(*p) < limit) {
                near_end += 1;
                continue;
            }
        }
        s.obstacles.push(ob);
        placed += 1;
    }
    Ok(placed as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> SweepSpec {
        SweepSpec::parse(text).unwrap()
    }

    #[test]
    fn sampling_is_a_function_of_seed_and_index() {
        let s =
            spec("base='paper'\nepisodes=10\nseed=3\n[[vary]]\nkey='robot.mass'\ndist='uniform'\nlow=8.0\nhigh=12.0\n");
        let a = sample(&s, 7);
        let b = sample(&s, 7);
        assert_eq!(a, b);
        assert_ne!(sample(&s, 6), a);
        let x = a[0].1.as_float().unwrap();
        assert!((8.0..=12.0).contains(&x));
    }

    #[test]
    fn grid_cycles_through_the_product() {
        let s = spec("base='paper'\nepisodes=6\n[[vary]]\nkey='a'\ndist='grid'\nvalues=[1,2]\n[[vary]]\nkey='b'\ndist='grid'\nvalues=[10,20,30]\n");
        assert_eq!(s.grid_size(), 6);
        let combos: Vec<(i64, i64)> = (0..6)
            .map(|e| {
                let v = sample(&s, e);
                (v[0].1.as_integer().unwrap(), v[1].1.as_integer().unwrap())
            })
            .collect();
        assert_eq!(combos, vec![(1, 10), (2, 10), (1, 20), (2, 20), (1, 30), (2, 30)]);
    }

    #[test]
    fn float_text_round_trips() {
        for x in [0.1, 1.0, 1e-7, 12345.678, -0.0] {
            let t = value_text(&toml::Value::Float(x));
            let back: toml::Value = toml::from_str::<toml::Table>(&format!("a = {t}")).unwrap()["a"].clone();
            assert_eq!(back.as_float().unwrap(), x, "{t}");
        }
    }

    /// The paper scenario with the field of `extra` (TOML lines of `[random_obstacles]`)
    /// drawn for `episode`.
    fn world(extra: &str, episode: u64) -> (Scenario, Result<usize, String>) {
        let sp = spec(&format!(
            "base='paper'\nepisodes=1\nseed=4\n[random_obstacles]\nkeep_base=false\n{extra}\n{}",
            if extra.contains("region") { "" } else { "region=[[0.0, 0.0], [12.0, 12.0]]\n" }
        ));
        let mut s = wmr_scenario::load::from_shipped("paper").unwrap();
        let n = add_random_obstacles(&sp, &mut s, episode);
        (s, n)
    }

    #[test]
    fn shapes_are_valid_and_sized_as_documented() {
        let (s, n) = world("count=600\nradius=[0.1, 0.3]\nshapes=['circle', 'polygon', 'wall']", 0);
        assert_eq!(n, Ok(600));
        let mut kinds = [0usize; 3];
        for ob in &s.obstacles {
            match ob {
                ObstacleCfg::Circle { radius, .. } => {
                    kinds[0] += 1;
                    assert!((0.1..=0.3).contains(radius));
                }
                ObstacleCfg::Polygon { vertices, .. } => {
                    kinds[1] += 1;
                    assert!(POLYGON_VERTICES.contains(&vertices.len()), "{}", vertices.len());
                    wmr_core::geometry::Polygon::new(vertices).unwrap();
                    // every vertex on one circle (the circumcircle of the first three) whose
                    // radius is within `radius` and whose centre is inside the polygon
                    let [a, b, c] = [vertices[0], vertices[1], vertices[2]];
                    let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
                    let n2 = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1];
                    let o = [
                        (n2(a) * (b[1] - c[1]) + n2(b) * (c[1] - a[1]) + n2(c) * (a[1] - b[1])) / d,
                        (n2(a) * (c[0] - b[0]) + n2(b) * (a[0] - c[0]) + n2(c) * (b[0] - a[0])) / d,
                    ];
                    let rho = (a[0] - o[0]).hypot(a[1] - o[1]);
                    assert!((0.1 - 1e-9..=0.3 + 1e-9).contains(&rho), "{rho}");
                    for v in vertices {
                        assert!(((v[0] - o[0]).hypot(v[1] - o[1]) - rho).abs() < 1e-9);
                    }
                    assert!(ob.shape().distance(o) < 0.0, "the centre is inside");
                }
                ObstacleCfg::Segment { start, end, thickness, .. } => {
                    kinds[2] += 1;
                    // thickness = rad / 2 and half-length = (2..5) rad, so half-length / thickness is in 4..10
                    let rad = thickness / WALL_THICKNESS;
                    assert!((0.1 - 1e-12..=0.3 + 1e-12).contains(&rad), "{rad}");
                    let half = 0.5 * (end[0] - start[0]).hypot(end[1] - start[1]);
                    assert!(half >= 2.0 * rad - 1e-12 && half <= 5.0 * rad + 1e-12, "{half} {rad}");
                }
                ObstacleCfg::Rectangle { .. } => panic!("no rectangles are drawn"),
            }
        }
        // uniform choice: 200 expected of each; 4 standard deviations is about 46
        for k in kinds {
            assert!((154..=246).contains(&k), "{kinds:?}");
        }
        let (s, _) = world("count=50\nradius=[0.2, 0.2]\nshapes=['wall']", 1);
        assert!(s.obstacles.iter().all(|o| o.kind() == "segment"));
    }

    #[test]
    fn every_shape_keeps_clear_of_the_start() {
        let (s, n) = world("count=400\nradius=[0.1, 0.5]\nshapes=['polygon', 'wall']\nstart_margin=0.2\nregion=[[-1.0, -1.0], [3.0, 4.0]]", 2);
        assert_eq!(n, Ok(400));
        let start = [s.robot.initial.x, s.robot.initial.y];
        let keep = s.robot.footprint_radius.max(s.avoidance.safe_distance) + 0.2;
        for ob in &s.obstacles {
            assert!(ob.shape().distance(start) > keep, "{ob:?}");
        }
    }

    #[test]
    fn keep_clear_end_keeps_the_last_ten_seconds_clear() {
        // the paper's line ends at (1.2, 0) + 12 m (cos 45, sin 45) at 60 s: a region around it
        let extra = "count=300\nradius=[0.1, 0.3]\nshapes=['circle', 'polygon', 'wall']\nkeep_clear_end=true\nregion=[[6.0, 6.0], [12.0, 12.0]]";
        let (s, n) = world(extra, 3);
        assert_eq!(n, Ok(300));
        let foot = s.robot.footprint_radius;
        let reference = wmr_scenario::build::reference(&s.reference);
        let mut nearest = f64::INFINITY;
        for k in 0..=10_000 {
            // every millisecond of [50 s, 60 s], ten times finer than the draw checks
            let p = reference.sample(50.0 + k as f64 * 1e-3).pos;
            for ob in &s.obstacles {
                let d_d = ob.radii(&s.avoidance).1;
                let l = ob.shape().distance(p);
                assert!(
                    l >= d_d + foot,
                    "{} at L = {l} from the reference at t = {}",
                    ob.name(),
                    50.0 + k as f64 * 1e-3
                );
                nearest = nearest.min(l - d_d - foot);
            }
        }
        // the constraint binds: without it the same stream puts obstacles on the line
        assert!(nearest < 0.2, "{nearest}");
        let (s, _) = world(&extra.replace("keep_clear_end=true", "keep_clear_end=false"), 3);
        let on_line = s
            .obstacles
            .iter()
            .any(|ob| (0..=1000).any(|k| ob.shape().distance(reference.sample(50.0 + k as f64 * 1e-2).pos) < 0.85));
        assert!(on_line);
    }

    #[test]
    fn a_crowded_region_says_how_many_were_placed_and_why() {
        // a region hugging the reference's end: nothing fits with keep_clear_end
        let (_, n) = world("count=5\nradius=[0.1, 0.3]\nkeep_clear_end=true\nregion=[[9.5, 8.3], [9.7, 8.5]]", 0);
        let e = n.unwrap_err();
        assert!(e.contains("placed 0 of 5") && e.contains("keep_clear_end") && e.contains("0 within"), "{e}");
        let (_, n) = world("count=5\nradius=[0.1, 0.3]\nregion=[[0.9, 1.4], [1.1, 1.6]]", 0);
        let e = n.unwrap_err();
        assert!(e.contains("placed 0 of 5") && e.contains("6000 within") && e.contains("of the start"), "{e}");
        assert!(!e.contains("keep_clear_end"), "{e}");
    }

    #[test]
    fn shape_names_and_sizes_are_validated() {
        let bad = |extra: &str| {
            SweepSpec::parse(&format!(
                "base='paper'\nepisodes=1\n[random_obstacles]\ncount=3\nregion=[[0.0, 0.0], [1.0, 1.0]]\n{extra}\n"
            ))
            .unwrap_err()
        };
        let e = bad("radius=[0.1, 0.2]\nshapes=['circle', 'polgon']");
        assert!(e.contains("unknown shape \"polgon\"") && e.contains("did you mean \"polygon\"?"), "{e}");
        let e = bad("radius=[0.1, 0.2]\nshapes=['square']");
        assert!(e.contains("unknown shape \"square\"") && !e.contains("did you mean"), "{e}");
        let e = bad("radius=[0.1, 0.2]\nshapes=[]");
        assert!(e.contains("shapes is empty"), "{e}");
        let e = bad("radius=[0.0, 0.2]\nshapes=['circle', 'wall']");
        assert!(e.contains("radius = [0.0, 0.2]") && e.contains("\"wall\""), "{e}");
        let e = bad("radius=[0.0, 0.0]\nshapes=['polygon']");
        assert!(e.contains("\"polygon\""), "{e}");
        let e = bad("radius=[0.1, 0.2]\nkeep_clear_end=1");
        assert!(e.contains("keep_clear_end") || e.contains("bool"), "{e}");
        // points are fine as circles
        SweepSpec::parse("base='paper'\nepisodes=1\n[random_obstacles]\ncount=3\nregion=[[0.0, 0.0], [1.0, 1.0]]\nradius=[0.0, 0.0]\n")
            .unwrap();
    }

    #[test]
    fn defaults_serialise_as_before() {
        // a sweep that does not name the new keys writes the manifest it always wrote
        let s = spec("base='paper'\nepisodes=1\n[random_obstacles]\ncount=3\nregion=[[0.0, 0.0], [1.0, 1.0]]\nradius=[0.1, 0.2]\n");
        let j = serde_json::to_string(&s).unwrap();
        assert!(!j.contains("shapes") && !j.contains("keep_clear_end"), "{j}");
        let s = spec("base='paper'\nepisodes=1\n[random_obstacles]\ncount=3\nregion=[[0.0, 0.0], [1.0, 1.0]]\nradius=[0.1, 0.2]\nshapes=['wall']\nkeep_clear_end=true\n");
        let j = serde_json::to_string(&s).unwrap();
        assert!(j.contains("\"shapes\":[\"wall\"]") && j.contains("\"keep_clear_end\":true"), "{j}");
    }

    proptest::proptest! {
        #[test]
        fn normal_respects_clips(seed in 0u64..1000, e in 0u64..1000) {
            let s = spec(&format!("base='paper'\nepisodes=1\nseed={seed}\n[[vary]]\nkey='k'\ndist='normal'\nmean=1.0\nstd=5.0\nmin=0.5\nmax=2.0\n"));
            let x = sample(&s, e)[0].1.as_float().unwrap();
            proptest::prop_assert!((0.5..=2.0).contains(&x));
        }
    }
}
