//! The sweep file: a base scenario, distributions over scenario keys, episodes and laws.
//!
//! ```toml
//! base = "paper"                 # a shipped name, or a scenario file relative to the sweep file
//! episodes = 1000
//! seed = 1
//! laws = ["paper", "pd"]         # law presets (`wmr laws`); default: the base scenario's own law
//!
//! [set]                          # fixed overrides, as with --set
//! "simulation.duration" = 30.0
//!
//! [[vary]]
//! key = "robot.mass"
//! dist = "uniform"
//! low = 8.0
//! high = 15.0
//! ```

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A whole sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The base scenario: a shipped name or a path (relative to the sweep file's folder).
    pub base: String,
    /// Number of episodes. Each episode runs once under every law.
    pub episodes: u64,
    /// Seed of the sampling; each episode also gets its own simulation seed from it (unless
    /// `simulation.seed` is set or varied).
    #[serde(default)]
    pub seed: u64,
    /// Law presets to compare (names of `wmr laws`); empty: the base scenario's own controller.
    #[serde(default)]
    pub laws: Vec<String>,
    /// Fixed overrides applied to every episode, `"key.path" = value`.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Distributions, one per key.
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// A random field of obstacles per episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_obstacles: Option<RandomObstacles>,
    /// What counts as a successful episode.
    #[serde(default)]
    pub success: SuccessCfg,
}

/// One varied key and its distribution. (Unknown keys are rejected by [`Dist`].)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vary {
    /// Dotted scenario key, as for `--set` (e.g. `robot.mass`, `obstacles[0].center[1]`).
    pub key: String,
    /// The distribution.
    #[serde(flatten)]
    pub dist: Dist,
}

/// A distribution of values for one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Dist {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal with `mean` and `std`, clipped to `[min, max]` when given.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
        /// Lower clip.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min: Option<f64>,
        /// Upper clip.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max: Option<f64>,
    },
    /// One of `values`, uniformly at random.
    Choice {
        /// The candidates (any TOML values).
        values: Vec<toml::Value>,
    },
    /// A grid axis: all grid axes form a Cartesian product that the episodes cycle through
    /// (episode `i` takes combination `i mod G`; make `episodes` a multiple of `G`).
    Grid {
        /// The grid values.
        values: Vec<toml::Value>,
    },
}

/// The obstacle shapes `[random_obstacles]` can draw, by the names `shapes` takes.
pub const SHAPES: [&str; 3] = ["circle", "polygon", "wall"];

/// Number of vertices of a random polygon: drawn uniformly from this range.
pub const POLYGON_VERTICES: std::ops::RangeInclusive<usize> = 3..=8;

/// A random wall's half-length is its drawn radius times a factor drawn uniformly from this
/// range.
pub const WALL_HALF_LENGTH: [f64; 2] = [2.0, 5.0];

/// A random wall's full thickness is its drawn radius times this factor.
pub const WALL_THICKNESS: f64 = 0.5;

/// `keep_clear_end` keeps the reference clear over this last stretch of the run, s.
pub const CLEAR_END_SECONDS: f64 = 10.0;

/// A random field of obstacles, drawn per episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomObstacles {
    /// Number of obstacles (use this or `density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Obstacles per square metre of `region` (use this or `count`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// The rectangle `[[x_min, y_min], [x_max, y_max]]` the centres are drawn in, m.
    pub region: [[f64; 2]; 2],
    /// Radius range `[min, max]`, m.
    pub radius: [f64; 2],
    /// Keep centres this far (surface distance, m) beyond the avoidance region from the robot's
    /// start, so that no episode starts inside an obstacle's avoidance region. Default 0.1.
    #[serde(default = "default_margin")]
    pub start_margin: f64,
    /// Keep the base scenario's obstacles (default) or replace them.
    #[serde(default = "yes")]
    pub keep_base: bool,
    /// The shapes to draw from, each obstacle's uniformly (a name listed twice is drawn twice
    /// as often): `circle` (radius drawn from `radius`), `polygon` (convex, 3 to 8 vertices
    /// around a centre, circumradius drawn from `radius`), `wall` (a thick segment: half-length
    /// 2 to 5 times a radius drawn from `radius`, thickness half that radius, any
    /// orientation). Default `["circle"]`, which draws exactly what sweeps drew before shapes
    /// existed.
    #[serde(default = "default_shapes", skip_serializing_if = "is_default_shapes")]
    pub shapes: Vec<String>,
    /// Keep every drawn obstacle's surface at least its own `d_d` plus the robot's footprint
    /// radius (m) away from the reference over the run's last 10 s, so that every episode can
    /// end on the reference (a draw that comes closer is rejected and drawn again). Default
    /// false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub keep_clear_end: bool,
}

fn default_shapes() -> Vec<String> {
    vec!["circle".into()]
}

fn is_default_shapes(s: &[String]) -> bool {
    s.len() == 1 && s[0] == "circle"
}

/// The shape names as a message lists them.
fn shape_list() -> String {
    SHAPES.map(|s| format!("\"{s}\"")).join(", ")
}

impl RandomObstacles {
    /// Checks that need no scenario ([`SweepSpec::check`] calls it); messages name the key.
    pub fn check(&self) -> Result<(), String> {
        if self.count.is_some() == self.density.is_some() {
            return Err("random_obstacles: give exactly one of `count` and `density`".into());
        }
        if let Some(d) = self.density {
            if !(d.is_finite() && d >= 0.0) {
                return Err(format!(
                    "random_obstacles.density = {d}: must be a finite number >= 0 (obstacles per m\u{b2})"
                ));
            }
        }
        let [[x0, y0], [x1, y1]] = self.region;
        if !(x0 < x1 && y0 < y1 && [x0, y0, x1, y1].iter().all(|v| v.is_finite())) {
            return Err("random_obstacles.region must be [[x_min, y_min], [x_max, y_max]] with min < max".into());
        }
        if !(self.radius[0] >= 0.0 && self.radius[0] <= self.radius[1] && self.radius[1].is_finite()) {
            return Err("random_obstacles.radius must be [min, max] with 0 <= min <= max".into());
        }
        if !self.start_margin.is_finite() {
            return Err("random_obstacles.start_margin must be a finite number (m)".into());
        }
        if self.shapes.is_empty() {
            return Err(format!("random_obstacles.shapes is empty: list at least one of {}", shape_list()));
        }
        for name in &self.shapes {
            if !SHAPES.contains(&name.as_str()) {
                let hint = wmr_scenario::load::did_you_mean(name, SHAPES)
                    .map(|m| format!(" (did you mean \"{m}\"?)"))
                    .unwrap_or_default();
                return Err(format!(
                    "random_obstacles.shapes: unknown shape \"{name}\"{hint}; the shapes are {}",
                    shape_list()
                ));
            }
        }
        for kind in ["polygon", "wall"] {
            if self.shapes.iter().any(|s| s == kind) && self.radius[0] <= 0.0 {
                let what = if kind == "wall" { "a wall's length and thickness are" } else { "a polygon's size is" };
                return Err(format!(
                    "random_obstacles.radius = [{:?}, {:?}] can draw 0 m, but {what} drawn from it: make the smallest \
                     radius above 0 to draw \"{kind}\"",
                    self.radius[0], self.radius[1]
                ));
            }
        }
        Ok(())
    }

    /// The number of obstacles an episode draws: `count`, or `density` times the region's area,
    /// rounded.
    pub fn count(&self) -> u64 {
        let [[x0, y0], [x1, y1]] = self.region;
        match (self.count, self.density) {
            (Some(c), _) => c,
            (None, Some(d)) => (d * (x1 - x0) * (y1 - y0)).round().max(0.0) as u64,
            _ => 0,
        }
    }
}

fn default_margin() -> f64 {
    0.1
}

fn yes() -> bool {
    true
}

/// Success criteria of an episode (all must hold).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuccessCfg {
    /// Largest final position error `hypot(final_e_x, final_e_y)`, m (absent: not checked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_final_error: Option<f64>,
    /// A collision fails the episode.
    pub no_collision: bool,
    /// Entering an avoidance region fails the episode.
    pub no_avoidance_violation: bool,
}

impl Default for SuccessCfg {
    fn default() -> Self {
        Self { max_final_error: None, no_collision: true, no_avoidance_violation: true }
    }
}

impl SweepSpec {
    /// Parse a sweep file's text.
    pub fn parse(text: &str) -> Result<Self, String> {
        let spec: SweepSpec = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let (l, c) = wmr_scenario::load::line_col(text, s.start);
                    format!(" at line {l}, column {c}")
                })
                .unwrap_or_default();
            format!("{}{at}", e.message())
        })?;
        spec.check()?;
        Ok(spec)
    }

    /// Checks that need no scenario.
    pub fn check(&self) -> Result<(), String> {
        if self.episodes == 0 {
            return Err("`episodes` must be at least 1".into());
        }
        for (i, v) in self.vary.iter().enumerate() {
            let bad = |m: &str| Err(format!("vary[{i}] (`{}`): {m}", v.key));
            match &v.dist {
                Dist::Uniform { low, high } if !(low.is_finite() && high.is_finite() && low <= high) => {
                    return bad("needs finite low <= high");
                }
                Dist::Normal { mean, std, .. } if !(mean.is_finite() && std.is_finite() && *std >= 0.0) => {
                    return bad("needs a finite mean and a std >= 0");
                }
                Dist::Choice { values } | Dist::Grid { values } if values.is_empty() => {
                    return bad("needs at least one value");
                }
                _ => {}
            }
            if self.vary[..i].iter().any(|w| w.key == v.key) {
                return bad("the key is varied twice");
            }
        }
        if let Some(r) = &self.random_obstacles {
            r.check()?;
        }
        Ok(())
    }

    /// The number of grid combinations `G` (1 without grid axes).
    pub fn grid_size(&self) -> u64 {
        self.vary
            .iter()
            .map(|v| match &v.dist {
                Dist::Grid { values } => values.len() as u64,
                _ => 1,
            })
            .product()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_misspelt_keys() {
        let e = SweepSpec::parse(
            "base='paper'\nepisodes=2\n[[vary]]\nkey='robot.mass'\ndist='uniform'\nlow=1.0\nhig=2.0\n",
        )
        .unwrap_err();
        assert!(e.contains("hig"), "{e}");
        let e = SweepSpec::parse("base='paper'\nepisode=2\n").unwrap_err();
        assert!(e.contains("episode"), "{e}");
    }
}
