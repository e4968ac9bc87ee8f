//! Building the scenario of one episode: deterministic sampling from the sweep's seed and the
//! episode's index only, so any episode can be rebuilt alone (shards, resume) and the result
//! does not depend on the order or the thread that runs it.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use wmr_sim::scenario::ObstacleCfg;
use wmr_sim::Scenario;

use crate::spec::{Dist, SweepSpec};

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

/// Add the episode's random obstacle field to a loaded scenario.
pub fn add_random_obstacles(spec: &SweepSpec, s: &mut Scenario, episode: u64) -> Result<usize, String> {
    let Some(cfg) = &spec.random_obstacles else { return Ok(0) };
    let [[x0, y0], [x1, y1]] = cfg.region;
    let count = match (cfg.count, cfg.density) {
        (Some(c), _) => c,
        (None, Some(d)) => (d * (x1 - x0) * (y1 - y0)).round().max(0.0) as u64,
        _ => 0,
    };
    if !cfg.keep_base {
        s.obstacles.clear();
    }
    let start = [s.robot.initial.x, s.robot.initial.y];
    let d_s = s.avoidance.safe_distance;
    let keep = s.robot.footprint_radius.max(d_s) + cfg.start_margin;
    let mut r = rng(spec.seed, 0xB0B, episode);
    let mut placed = 0;
    let mut tries = 0;
    while placed < count {
        tries += 1;
        if tries > 1000 * (count + 1) {
            return Err(format!(
                "could not place {count} obstacles clear of the start in region {:?} ({placed} placed)",
                cfg.region
            ));
        }
        let c = [r.random_range(x0..=x1), r.random_range(y0..=y1)];
        let rad =
            if cfg.radius[0] == cfg.radius[1] { cfg.radius[0] } else { r.random_range(cfg.radius[0]..=cfg.radius[1]) };
        if ((c[0] - start[0]).hypot(c[1] - start[1]) - rad) <= keep {
            continue;
        }
        let text = format!(
            "kind = \"circle\"\nname = \"random {}\"\ncenter = [{}, {}]\nradius = {}\n",
            placed + 1,
            value_text(&toml::Value::Float(c[0])),
            value_text(&toml::Value::Float(c[1])),
            value_text(&toml::Value::Float(rad))
        );
        let ob: ObstacleCfg = toml::from_str(&text).map_err(|e| e.to_string())?;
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

    proptest::proptest! {
        #[test]
        fn normal_respects_clips(seed in 0u64..1000, e in 0u64..1000) {
            let s = spec(&format!("base='paper'\nepisodes=1\nseed={seed}\n[[vary]]\nkey='k'\ndist='normal'\nmean=1.0\nstd=5.0\nmin=0.5\nmax=2.0\n"));
            let x = sample(&s, e)[0].1.as_float().unwrap();
            proptest::prop_assert!((0.5..=2.0).contains(&x));
        }
    }
}
