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
//! [law_set.pd]                   # fixed overrides of one law's episodes
//! "controller.pd.kp" = 9.0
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
    /// Fixed overrides for one law's episodes only, `[law_set.<law>] "key.path" = value`,
    /// applied after `set` and the sampled values: a law's own tuning for the sweep's worlds
    /// that would change another law if it were in `set` (a `controller.safety` key gives a
    /// law without a safety layer one). Every law named must be in `laws`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub law_set: BTreeMap<String, BTreeMap<String, toml::Value>>,
    /// Distributions, one per key.
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// A random world per episode: a field of obstacles (`kind = "field"`, the default) or a
    /// narrow world of cylinders from a cellular automaton (`kind = "cellular"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_obstacles: Option<RandomWorld>,
    /// People crossing the robot's way, drawn per episode (after `random_obstacles`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_people: Option<RandomPeople>,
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

/// What `[random_obstacles]` draws, by its `kind`: a field of obstacles (`"field"`, the
/// default, written without `kind` so that the files of sweeps from before kinds existed stay
/// as they were) or a narrow world from a cellular automaton (`"cellular"`).
#[derive(Clone, Debug, PartialEq)]
pub enum RandomWorld {
    /// A random field of circles, polygons and walls ([`RandomObstacles`]).
    Field(RandomObstacles),
    /// A narrow world of cylinders grown by a cellular automaton ([`Cellular`]).
    Cellular(Cellular),
}

/// The kinds `[random_obstacles]` takes.
pub const WORLD_KINDS: [&str; 2] = ["field", "cellular"];

impl RandomWorld {
    /// The random field, if this is one.
    pub fn field(&self) -> Option<&RandomObstacles> {
        match self {
            RandomWorld::Field(f) => Some(f),
            RandomWorld::Cellular(_) => None,
        }
    }

    /// The random field, if this is one (mutable).
    pub fn field_mut(&mut self) -> Option<&mut RandomObstacles> {
        match self {
            RandomWorld::Field(f) => Some(f),
            RandomWorld::Cellular(_) => None,
        }
    }

    /// The cellular world, if this is one.
    pub fn cellular(&self) -> Option<&Cellular> {
        match self {
            RandomWorld::Cellular(c) => Some(c),
            RandomWorld::Field(_) => None,
        }
    }

    /// Checks that need no scenario.
    pub fn check(&self) -> Result<(), String> {
        match self {
            RandomWorld::Field(f) => f.check(),
            RandomWorld::Cellular(c) => c.check(),
        }
    }
}

impl Serialize for RandomWorld {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Tagged<'a> {
            kind: &'static str,
            #[serde(flatten)]
            cellular: &'a Cellular,
        }
        match self {
            RandomWorld::Field(f) => f.serialize(s),
            RandomWorld::Cellular(c) => Tagged { kind: "cellular", cellular: c }.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for RandomWorld {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut table = toml::Table::deserialize(d)?;
        let kind = match table.remove("kind") {
            None => "field".to_string(),
            Some(toml::Value::String(k)) => k,
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "random_obstacles.kind = {other}: expected a string, one of \"field\", \"cellular\""
                )))
            }
        };
        let table = toml::Value::Table(table);
        let located =
            |e: toml::de::Error| D::Error::custom(format!("random_obstacles (kind \"{kind}\"): {}", e.message()));
        match kind.as_str() {
            "field" => table.clone().try_into().map(RandomWorld::Field).map_err(located),
            "cellular" => table.clone().try_into().map(RandomWorld::Cellular).map_err(located),
            other => {
                let hint = wmr_scenario::load::did_you_mean(other, WORLD_KINDS)
                    .map(|m| format!(" (did you mean \"{m}\"?)"))
                    .unwrap_or_default();
                Err(D::Error::custom(format!(
                    "random_obstacles.kind: unknown kind \"{other}\"{hint}; the kinds are \"field\" (the default) and \
                     \"cellular\""
                )))
            }
        }
    }
}

/// One number, or a range `[min, max]` that each episode draws a value from, uniformly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Span {
    /// The same value in every episode.
    Fixed(f64),
    /// A value drawn per episode, uniformly from `[min, max]`.
    Range([f64; 2]),
}

impl Span {
    /// `[min, max]` (both the value when it is fixed).
    pub fn bounds(&self) -> [f64; 2] {
        match *self {
            Span::Fixed(v) => [v, v],
            Span::Range(r) => r,
        }
    }

    /// Check that `lo <= min <= max <= hi`, all finite; the message names `key` and `unit`.
    pub fn check(&self, key: &str, unit: &str, lo: f64, hi: f64) -> Result<(), String> {
        let [a, b] = self.bounds();
        if !(a.is_finite() && b.is_finite() && lo <= a && a <= b && b <= hi) {
            let what = match self {
                Span::Fixed(_) => format!("{key} = {a:?}"),
                Span::Range(_) => format!("{key} = [{a:?}, {b:?}]"),
            };
            return Err(format!(
                "{what}: must be a number or [min, max] with {lo} <= min <= max <= {hi}{}",
                if unit.is_empty() { String::new() } else { format!(" ({unit})") }
            ));
        }
        Ok(())
    }
}

/// One whole number, or a range `[min, max]` that each episode draws from, uniformly (both
/// ends included).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Count {
    /// The same number in every episode.
    Fixed(u64),
    /// A number drawn per episode, uniformly from `min..=max`.
    Range([u64; 2]),
}

impl Count {
    /// `[min, max]` (both the number when it is fixed).
    pub fn bounds(&self) -> [u64; 2] {
        match *self {
            Count::Fixed(v) => [v, v],
            Count::Range(r) => r,
        }
    }

    /// Check that `min <= max <= hi`; the message names `key`.
    pub fn check(&self, key: &str, hi: u64) -> Result<(), String> {
        let [a, b] = self.bounds();
        if a > b || b > hi {
            return Err(format!("{key} = [{a}, {b}]: must be a whole number or [min, max] with min <= max <= {hi}"));
        }
        Ok(())
    }
}

/// The cells of a cellular world are squares of this side, m; an occupied cell is a cylinder
/// of half this radius at its centre, so that two occupied neighbours touch.
pub const CELL: f64 = 0.15;

/// A narrow world (`[random_obstacles] kind = "cellular"`): a field of `CELL` cells above the
/// robot's start, filled at random and smoothed by a cellular automaton, closed by walls of
/// cylinders on both sides and behind the start, with the goal beyond it. Only worlds with a way
/// through for the robot's footprint are kept. `docs/navigation-benchmark.md` has the details.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cellular {
    /// The field's width across the way, m (rounded to whole cells). Default 4.5 (30 cells).
    #[serde(default = "default_field_size")]
    pub width: f64,
    /// The field's depth along the way, m (rounded to whole cells). Default 4.5 (30 cells).
    #[serde(default = "default_field_size")]
    pub depth: f64,
    /// The share of the field's cells filled before smoothing: a fraction, or `[min, max]`
    /// drawn per episode. The first difficulty knob: more fill, narrower gaps.
    pub fill: Span,
    /// The number of smoothing iterations of the automaton, or `[min, max]` drawn per episode.
    /// The second difficulty knob: each iteration merges obstacles into larger ones and removes
    /// lone cells.
    pub smoothing: Count,
    /// From the robot's start to the centres of the field's first row of cells, m (rounded to
    /// whole cells, at least one). Default 1.05 (7 cells).
    #[serde(default = "default_start_gap")]
    pub start_gap: f64,
    /// From the centres of the field's last row to the goal, m (rounded to whole cells, at least
    /// one). Default 1.05 (7 cells).
    #[serde(default = "default_start_gap")]
    pub goal_gap: f64,
    /// From the robot's start back to the centres of the wall behind it, m (rounded to whole
    /// cells, at least one). Default 0.6 (4 cells).
    #[serde(default = "default_behind")]
    pub behind: f64,
    /// Worlds drawn per episode before the episode gives up (each a new draw of the cells from
    /// the episode's stream, with the same fill and smoothing). Default 200.
    #[serde(default = "default_tries")]
    pub max_tries: u32,
}

fn default_field_size() -> f64 {
    4.5
}

fn default_start_gap() -> f64 {
    1.05
}

fn default_behind() -> f64 {
    0.6
}

fn default_tries() -> u32 {
    200
}

/// A length rounded to whole cells (at least `min`).
pub fn cells(len: f64, min: usize) -> usize {
    ((len / CELL).round().max(0.0) as usize).max(min)
}

impl Cellular {
    /// Checks that need no scenario; messages name the key.
    pub fn check(&self) -> Result<(), String> {
        let k = |name: &str| format!("random_obstacles.{name}");
        self.fill.check(&k("fill"), "a fraction of the cells", 0.0, 1.0)?;
        self.smoothing.check(&k("smoothing"), 100)?;
        for (name, v, lo, hi) in [
            ("width", self.width, 3.0 * CELL, 60.0),
            ("depth", self.depth, CELL, 60.0),
            ("start_gap", self.start_gap, CELL, 30.0),
            ("goal_gap", self.goal_gap, CELL, 30.0),
            ("behind", self.behind, CELL, 30.0),
        ] {
            if !(v.is_finite() && v >= lo - 1e-9 && v <= hi) {
                return Err(format!("{} = {v:?}: must be between {lo} and {hi} m", k(name)));
            }
        }
        if self.max_tries == 0 {
            return Err(format!("{} must be at least 1", k("max_tries")));
        }
        Ok(())
    }
}

/// People crossing the robot's way (`[random_people]`): circles that walk across the line
/// from the start to the goal (or across a timed reference), straight on or back and forth,
/// timed to meet the robot's way while the robot is there. `docs/navigation-benchmark.md` has
/// the details.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomPeople {
    /// The number of people, or `[min, max]` drawn per episode.
    pub count: Count,
    /// Walking speed, m/s: a value or `[min, max]`, drawn per person. Default [0.3, 1.2].
    #[serde(default = "default_person_speed")]
    pub speed: Span,
    /// A person's radius, m: a value or `[min, max]`, drawn per person. Default [0.2, 0.3].
    #[serde(default = "default_person_radius")]
    pub radius: Span,
    /// The share of people who go back and forth across the way (`turn_back_every`); the others
    /// cross it once, straight on. Default 0.5.
    #[serde(default = "default_pacing")]
    pub pacing: f64,
    /// How far a person going back and forth walks before turning back, m: a value or
    /// `[min, max]`, drawn per person. Default [1.5, 4.0].
    #[serde(default = "default_pace_length")]
    pub pace_length: Span,
    /// The angle between a person's way and the robot's, degrees (90: square across), drawn per
    /// person, from either side. Default [45, 135].
    #[serde(default = "default_crossing")]
    pub crossing_deg: Span,
    /// Where a person meets the robot's way, as a fraction of the robot's trip (of the way from
    /// the start to the goal, or of the run for a timed reference), drawn per person. Default
    /// [0.15, 0.85].
    #[serde(default = "default_meet")]
    pub meet: Span,
    /// The robot's assumed speed along the way from its start to the goal, m/s, which times the
    /// meetings (absent: half the goal reference's `speed_limit`). Not used with a timed
    /// reference, whose own timing is used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_speed: Option<f64>,
    /// No person's surface comes within `max(footprint, d_s) + start_margin` of the robot's
    /// start at `t = 0` (such a draw is drawn again), m. Default 0.5.
    #[serde(default = "default_people_margin")]
    pub start_margin: f64,
}

fn default_person_speed() -> Span {
    Span::Range([0.3, 1.2])
}

fn default_person_radius() -> Span {
    Span::Range([0.2, 0.3])
}

fn default_pacing() -> f64 {
    0.5
}

fn default_pace_length() -> Span {
    Span::Range([1.5, 4.0])
}

fn default_crossing() -> Span {
    Span::Range([45.0, 135.0])
}

fn default_meet() -> Span {
    Span::Range([0.15, 0.85])
}

fn default_people_margin() -> f64 {
    0.5
}

impl RandomPeople {
    /// Checks that need no scenario; messages name the key.
    pub fn check(&self) -> Result<(), String> {
        let k = |name: &str| format!("random_people.{name}");
        self.count.check(&k("count"), 1000)?;
        self.speed.check(&k("speed"), "m/s", 1e-3, 20.0)?;
        self.radius.check(&k("radius"), "m", 1e-3, 5.0)?;
        self.pace_length.check(&k("pace_length"), "m", 1e-2, 100.0)?;
        self.crossing_deg.check(&k("crossing_deg"), "degrees", 1.0, 179.0)?;
        self.meet.check(&k("meet"), "a fraction of the trip", 0.0, 1.0)?;
        if !(0.0..=1.0).contains(&self.pacing) {
            return Err(format!("{} = {:?}: must be a share between 0 and 1", k("pacing"), self.pacing));
        }
        if let Some(v) = self.robot_speed {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{} = {v:?}: must be a speed above 0 (m/s)", k("robot_speed")));
            }
        }
        if !self.start_margin.is_finite() {
            return Err(format!("{} must be a finite number (m)", k("start_margin")));
        }
        Ok(())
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
        if let Some(p) = &self.random_people {
            p.check()?;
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
