//! Running a sweep: every (episode, law) pair is independent, runs on any thread, and gives
//! one CSV record whose text depends only on the sweep file, the episode and the law. Records
//! are sorted before they are written, so the output is byte-identical whatever the thread
//! count, the shard split, or how often the sweep was interrupted and resumed.

use std::collections::HashSet;
use std::io::Write;
use std::sync::Mutex;

use rayon::prelude::*;
use wmr_scenario::Scenario;
use wmr_sim::metrics::Metrics;
use wmr_sim::{NullSink, Simulation, Status, Summary};

use crate::episode::{make_world, overrides, sample, value_text, WorldInfo};
use crate::navigation::{score, straight_t_opt, Columns, GOAL_METRICS};
use crate::spec::SweepSpec;

/// Replaces a scenario's controller with a named law preset.
pub type LawFn = dyn Fn(&mut Scenario, &str) -> Result<(), String> + Sync;

/// The name used in `episodes.csv` for "the base scenario's own controller".
pub const OWN_LAW: &str = "scenario";

/// The values of `episodes.csv`'s `failure` column for a run that failed, in the order
/// [`Plan::failure`] tries them (a success has an empty `failure`). `timeout` is only for runs
/// with a goal.
pub const FAILURES: [&str; 6] = ["diverged", "collided", "violated", "timeout", "stuck", "final_error"];

/// The `status` and `failure` of an episode whose scenario could not be built.
pub const INVALID: &str = "invalid";

/// Everything needed to run any episode of a sweep.
pub struct Plan<'a> {
    /// The sweep.
    pub spec: SweepSpec,
    /// The base scenario's text and where it came from.
    pub base_text: String,
    /// Origin of the base text for messages.
    pub base_origin: String,
    /// Laws in table order (`[OWN_LAW]` when the sweep names none).
    pub laws: Vec<String>,
    /// Law presets.
    pub law_fn: &'a LawFn,
    /// `(index, count)`: run only episodes with `episode % count == index`.
    pub shard: Option<(u64, u64)>,
}

/// Why a sweep could not be planned ([`Plan::from_text`]).
#[derive(Debug)]
pub enum PlanError {
    /// The sweep does not parse, a `--set` is malformed, or the base cannot be read: the
    /// message, naming the sweep file.
    Usage(String),
    /// A law of the sweep is not a preset: the preset function's message.
    Law(String),
    /// The base scenario does not load with the sweep's fixed overrides.
    Scenario(wmr_scenario::load::ScenarioError),
}

impl<'a> Plan<'a> {
    /// Plan the sweep whose TOML `text` came from `origin` (a path, for messages), its `base`
    /// relative to `dir` unless it is a shipped scenario, with `set` (`key=value`, as
    /// `wmr sweep --set`) added to its `[set]`. This is the one place of the checks every front
    /// end makes before a sweep runs: the base must load with the fixed overrides (so a typo
    /// fails before any episode runs) and every law must exist.
    ///
    /// Returns the plan and, when episode 0 cannot be built (a varied key that does not
    /// exist, say), why: a warning for the caller to show.
    pub fn from_text(
        text: &str,
        origin: &str,
        dir: &std::path::Path,
        set: &[String],
        law_fn: &'a LawFn,
        shard: Option<(u64, u64)>,
    ) -> Result<(Self, Option<String>), PlanError> {
        let mut spec = SweepSpec::parse(text).map_err(|m| PlanError::Usage(format!("{origin}: {m}")))?;
        for s in set {
            let Some((k, v)) = s.split_once('=') else {
                return Err(PlanError::Usage(format!("--set {s}: expected key.path=value")));
            };
            let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {v}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(v.to_string()));
            spec.set.insert(k.trim().to_string(), value);
        }
        let (base_text, base_origin) = match wmr_scenario::shipped::find(&spec.base) {
            Some(s) => (s.text.to_string(), s.name.to_string()),
            None => {
                let p = dir.join(&spec.base);
                let t = std::fs::read_to_string(&p).map_err(|e| {
                    PlanError::Usage(format!(
                        "{origin}: base `{}`: not a shipped scenario, and {}: {e}",
                        spec.base,
                        p.display()
                    ))
                })?;
                (t, p.display().to_string())
            }
        };
        let fixed: Vec<String> = spec.set.iter().map(|(k, v)| format!("{k}={}", value_text(v))).collect();
        wmr_scenario::load::from_str(&base_text, &base_origin, &fixed).map_err(PlanError::Scenario)?;
        let mut probe =
            wmr_scenario::load::from_str(&base_text, &base_origin, &[]).map_err(PlanError::Scenario)?.scenario;
        let laws = if spec.laws.is_empty() { vec![OWN_LAW.to_string()] } else { spec.laws.clone() };
        for l in &laws {
            if l != OWN_LAW {
                law_fn(&mut probe, l).map_err(PlanError::Law)?;
            }
            // a law's own overrides must load on its preset, beside the fixed ones
            if let Some(own) = spec.law_set.get(l) {
                let mut with_law = fixed.clone();
                with_law.extend(own.iter().map(|(k, v)| format!("{k}={}", value_text(v))));
                wmr_scenario::load::from_str(&probe.to_toml(), &base_origin, &with_law).map_err(|e| {
                    PlanError::Usage(format!("{origin}: [law_set.{l}]:\n{}", wmr_scenario::build::render_errors(&e)))
                })?;
            }
        }
        if let Some(stray) = spec.law_set.keys().find(|l| !laws.contains(l)) {
            return Err(PlanError::Usage(format!(
                "{origin}: law_set.{stray}: `{stray}` is not one of the sweep's laws ({})",
                laws.join(", ")
            )));
        }
        let plan = Plan { spec, base_text, base_origin, laws, law_fn, shard };
        let warning = plan.scenario(0, &plan.laws[0]).err().map(|m| format!("episode 0 cannot be built: {m}"));
        Ok((plan, warning))
    }
}

/// One row of `episodes.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Episode index.
    pub episode: u64,
    /// Position of the law in the plan's list (for sorting).
    pub law_index: usize,
    /// The row's fields, aligned with [`Plan::header`].
    pub fields: Vec<String>,
}

/// The metric columns of `episodes.csv`: every field of [`Summary`] but the ones that are not
/// metrics or not deterministic, and the goal's and moving obstacles' (in the navigation
/// columns instead: [`GOAL_METRICS`]).
pub fn metric_columns() -> Vec<String> {
    let s = Metrics::new(1.0, 1, 1.0, true).summary(0, 1.0, 0.0);
    match serde_json::to_value(&s) {
        Ok(serde_json::Value::Object(m)) => m
            .keys()
            .filter(|k| !matches!(k.as_str(), "status" | "reason" | "stopped_at" | "wall_seconds"))
            .filter(|k| !GOAL_METRICS.contains(&k.as_str()))
            .cloned()
            .collect(),
        _ => Vec::new(),
    }
}

/// A run's status as `episodes.csv` and `summary.json` write it (`completed`, `diverged`,
/// `reached_goal`).
pub fn status_text(s: &Status) -> String {
    match serde_json::to_value(s) {
        Ok(serde_json::Value::String(t)) => t,
        _ => format!("{s:?}").to_lowercase(),
    }
}

/// True if the summary says the run ended on the goal (status `reached_goal`).
pub fn reached_goal(s: &Summary) -> bool {
    status_text(&s.status) == "reached_goal"
}

fn json_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => format!("{f:?}"),
            _ => n.to_string(),
        },
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// CSV-quote a field if it needs it.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl Plan<'_> {
    /// True if the sweep's episodes go to a goal: a cellular world (which sets the goal), or a
    /// base scenario whose reference (with the sweep's fixed overrides) is a goal.
    pub fn has_goal(&self) -> bool {
        if self.spec.random_obstacles.as_ref().is_some_and(|r| r.cellular().is_some()) {
            return true;
        }
        let fixed: Vec<String> = self.spec.set.iter().map(|(k, v)| format!("{k}={}", value_text(v))).collect();
        wmr_scenario::load::from_str(&self.base_text, &self.base_origin, &fixed)
            .is_ok_and(|l| matches!(l.scenario.reference, wmr_scenario::scenario::ReferenceCfg::Goal { .. }))
    }

    /// Which columns follow `failure`: the navigation columns in a sweep with a goal, the
    /// people columns in a sweep with `[random_people]` and no goal, none otherwise.
    pub fn columns(&self) -> Columns {
        if self.has_goal() {
            Columns::Navigation
        } else if self.spec.random_people.is_some() {
            Columns::People
        } else {
            Columns::None
        }
    }

    /// The columns of `episodes.csv`.
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["episode", "law", "status", "reason"].iter().map(|s| s.to_string()).collect();
        h.extend(self.spec.vary.iter().map(|v| v.key.clone()));
        h.push("obstacles".into());
        h.extend(metric_columns());
        h.push("final_e_xy".into());
        h.push("success".into());
        h.push("failure".into());
        h.extend(self.columns().names().iter().map(|c| c.to_string()));
        h
    }

    /// The episodes this plan (or shard) runs.
    pub fn episodes(&self) -> Vec<u64> {
        (0..self.spec.episodes).filter(|e| self.shard.is_none_or(|(i, n)| e % n == i)).collect()
    }

    /// The scenario of an episode under a law, or why it cannot be built. The law preset is
    /// applied first and the overrides (`set`, the sampled values) after it, so a sweep or a
    /// tuner can vary the gains of a preset.
    pub fn scenario(&self, episode: u64, law: &str) -> Result<(Scenario, usize), String> {
        self.episode(episode, law).map(|(s, w)| (s, w.drawn))
    }

    /// [`Plan::scenario`] with everything the generators made of the episode's world (the
    /// cellular world and its way through, the number of people).
    pub fn episode(&self, episode: u64, law: &str) -> Result<(Scenario, WorldInfo), String> {
        let messages = |e: wmr_scenario::load::ScenarioError| {
            e.diagnostics.iter().map(|d| format!("{}: {}", d.key, d.message)).collect::<Vec<_>>().join("; ")
        };
        let law_text;
        let text = if law == OWN_LAW {
            self.base_text.as_str()
        } else {
            let mut base =
                wmr_scenario::load::from_str(&self.base_text, &self.base_origin, &[]).map_err(messages)?.scenario;
            (self.law_fn)(&mut base, law)?;
            law_text = base.to_toml();
            law_text.as_str()
        };
        let sampled = sample(&self.spec, episode);
        let mut o = overrides(&self.spec, &sampled, episode);
        if let Some(own) = self.spec.law_set.get(law) {
            o.extend(own.iter().map(|(k, v)| format!("{k}={}", value_text(v))));
        }
        let mut s = wmr_scenario::load::from_str(text, &self.base_origin, &o).map_err(messages)?.scenario;
        let world = make_world(&self.spec, &mut s, episode)?;
        let s = s.resolve();
        let errors: Vec<String> = wmr_scenario::validate::validate(&s)
            .into_iter()
            .filter(|d| d.severity == wmr_scenario::Severity::Error)
            .map(|d| format!("{}: {}", d.key, d.message))
            .collect();
        if !errors.is_empty() {
            return Err(errors.join("; "));
        }
        Ok((s, world))
    }

    /// Why an episode failed under the sweep's criteria, or `None` for a success: the first
    /// of [`FAILURES`] that holds. `diverged` (the run stopped early), `collided` and
    /// `violated` (when `[success]` counts them), then, for a final error above
    /// `success.max_final_error`, `stuck` if the run stopped making progress (the summary's
    /// `stuck`) and `final_error` if not. This is the one place that says what a failed episode
    /// is: `episodes.csv`'s `success` and `failure` columns, the aggregates and the report's
    /// worst episodes all come from it.
    pub fn failure(&self, s: &Summary) -> Option<&'static str> {
        self.failure_of(s, self.has_goal())
    }

    /// [`Plan::failure`] of a run that goes to a goal (`goal`) or not: with a goal, a run that
    /// did not reach it fails with `timeout`, after `diverged`, `collided` and `violated` and
    /// before the final error.
    pub fn failure_of(&self, s: &Summary, goal: bool) -> Option<&'static str> {
        let c = &self.spec.success;
        // false for a NaN error too
        let within = |m: f64| s.final_e_x.hypot(s.final_e_y) <= m;
        if s.status == Status::Diverged {
            Some("diverged")
        } else if c.no_collision && s.collided {
            Some("collided")
        } else if c.no_avoidance_violation && s.avoidance_violated {
            Some("violated")
        } else if goal && !reached_goal(s) {
            Some("timeout")
        } else if c.max_final_error.is_some_and(|m| !within(m)) {
            Some(if s.stuck { "stuck" } else { "final_error" })
        } else {
            None
        }
    }

    /// Whether a summary counts as a success under the sweep's criteria ([`Plan::failure`] is
    /// `None`).
    pub fn success(&self, s: &Summary) -> bool {
        self.failure(s).is_none()
    }

    /// Run one (episode, law) pair.
    pub fn run_one(&self, episode: u64, law_index: usize) -> Record {
        let law = &self.laws[law_index];
        let sampled = sample(&self.spec, episode);
        let mut fields = vec![episode.to_string(), law.clone()];
        let values: Vec<String> = sampled.iter().map(|(_, v)| value_text(v)).collect();
        let metrics = metric_columns();
        let columns = self.columns();
        match self.episode(episode, law) {
            Ok((s, world)) => {
                let summary = Simulation::new(&s).run(&mut NullSink).unwrap_or_else(|e| unreachable!("NullSink: {e}"));
                fields.push(status_text(&summary.status));
                fields.push(summary.reason.clone().unwrap_or_default());
                fields.extend(values);
                fields.push(s.obstacles.len().to_string());
                let v = serde_json::to_value(&summary).unwrap_or_default();
                for m in &metrics {
                    fields.push(v.get(m).map(json_text).unwrap_or_default());
                }
                fields.push(format!("{:?}", summary.final_e_x.hypot(summary.final_e_y)));
                let failure = self.failure_of(&summary, columns == Columns::Navigation);
                fields.push(failure.is_none().to_string());
                fields.push(failure.unwrap_or_default().to_string());
                fields.extend(extra_fields(columns, &s, &world, &summary, &v, failure.is_none()));
            }
            Err(reason) => {
                fields.push(INVALID.into());
                fields.push(reason);
                fields.extend(values);
                fields.push(String::new());
                fields.extend(metrics.iter().map(|_| String::new()));
                fields.push(String::new());
                fields.push("false".into());
                fields.push(INVALID.into());
                fields.extend(columns.names().iter().map(|_| String::new()));
            }
        }
        Record { episode, law_index, fields }
    }

    /// Run every (episode, law) pair of the plan not in `done`, in parallel on the current rayon
    /// pool. Each finished record is appended to `journal` (if any) at once, and `progress` is
    /// called. Returns the new records, sorted.
    pub fn run(
        &self,
        done: &HashSet<(u64, usize)>,
        journal: Option<&Mutex<Box<dyn Write + Send>>>,
        progress: &(dyn Fn() + Sync),
    ) -> std::io::Result<Vec<Record>> {
        let work: Vec<(u64, usize)> = self
            .episodes()
            .into_iter()
            .flat_map(|e| (0..self.laws.len()).map(move |l| (e, l)))
            .filter(|w| !done.contains(w))
            .collect();
        let results: Vec<std::io::Result<Record>> = work
            .par_iter()
            .map(|&(e, l)| {
                let r = self.run_one(e, l);
                if let Some(j) = journal {
                    let line = record_line(&r);
                    let mut j = j.lock().unwrap_or_else(|p| p.into_inner());
                    j.write_all(line.as_bytes())?;
                    j.flush()?;
                }
                progress();
                Ok(r)
            })
            .collect();
        let mut out = results.into_iter().collect::<std::io::Result<Vec<_>>>()?;
        out.sort_by_key(|r| (r.episode, r.law_index));
        Ok(out)
    }
}

/// `t_opt` of an episode, s: the cellular world's shortest way at 2 m/s, or else the straight
/// line from the start to the goal at 2 m/s (NaN without a goal).
pub fn t_opt(s: &Scenario, world: &WorldInfo) -> f64 {
    match (&world.cellular, &s.reference) {
        (Some(w), _) => w.t_opt(),
        (None, wmr_scenario::scenario::ReferenceCfg::Goal { goal, .. }) => {
            straight_t_opt([s.robot.initial.x, s.robot.initial.y], *goal)
        }
        _ => f64::NAN,
    }
}

/// The fields of the columns after `failure` ([`Columns`]) of a run: `v` is its summary as
/// JSON (for the fields only some summaries have), `success` what [`Plan::failure_of`] said.
fn extra_fields(
    columns: Columns,
    s: &Scenario,
    world: &WorldInfo,
    summary: &Summary,
    v: &serde_json::Value,
    success: bool,
) -> Vec<String> {
    let get = |k: &str| v.get(k).map(json_text).unwrap_or_default();
    let float = |x: f64| if x.is_finite() { format!("{x:?}") } else { String::new() };
    let people = world.people.map(|n| n.to_string()).unwrap_or_default();
    match columns {
        Columns::None => Vec::new(),
        Columns::People => vec![people, get("contacts_driving"), get("contacts_at_rest")],
        Columns::Navigation => {
            let reached = reached_goal(summary);
            let t = v.get("time_to_goal").and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
            let t_opt = t_opt(s, world);
            let timeout = !reached && !summary.collided && summary.status != Status::Diverged;
            let cellular = world.cellular.as_ref();
            vec![
                reached.to_string(),
                get("time_to_goal"),
                float(t_opt),
                float(score(success, t, t_opt)),
                timeout.to_string(),
                get("contacts_driving"),
                get("contacts_at_rest"),
                cellular.map_or(String::new(), |w| float(w.narrowest_gap)),
                cellular.map_or(String::new(), |w| float(w.path_length)),
                cellular.map_or(String::new(), |w| float(w.fill)),
                cellular.map_or(String::new(), |w| w.smoothing.to_string()),
                people,
            ]
        }
    }
}

/// A record as one CSV line (with newline).
pub fn record_line(r: &Record) -> String {
    let mut s = r.fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(",");
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(success: &str) -> Plan<'static> {
        Plan {
            spec: SweepSpec::parse(&format!("base='paper'\nepisodes=1\n[success]\n{success}\n")).unwrap(),
            base_text: String::new(),
            base_origin: "paper".into(),
            laws: vec![OWN_LAW.into()],
            law_fn: &|_, _| Ok(()),
            shard: None,
        }
    }

    fn summary(f: impl FnOnce(&mut Summary)) -> Summary {
        let mut s = Metrics::new(1.0, 1, 1.0, true).summary(0, 1.0, 0.0);
        s.final_e_x = 0.03;
        s.final_e_y = 0.04; // |e| = 0.05 m
        f(&mut s);
        s
    }

    #[test]
    fn the_first_failure_is_named() {
        let p = plan("max_final_error = 0.05");
        assert_eq!(p.failure(&summary(|_| {})), None, "0.05 m is within 0.05 m");
        let all = summary(|s| {
            s.status = Status::Diverged;
            s.collided = true;
            s.avoidance_violated = true;
            s.stuck = true;
            s.final_e_x = 1.0;
        });
        assert_eq!(p.failure(&all), Some("diverged"));
        let hit = summary(|s| {
            s.collided = true;
            s.avoidance_violated = true;
            s.stuck = true;
        });
        assert_eq!(p.failure(&hit), Some("collided"));
        let entered = summary(|s| s.avoidance_violated = true);
        assert_eq!(p.failure(&entered), Some("violated"));
        let far = summary(|s| s.final_e_y = 0.0401);
        assert_eq!(p.failure(&far), Some("final_error"));
        let stuck = summary(|s| {
            s.final_e_y = 2.0;
            s.stuck = true;
        });
        assert_eq!(p.failure(&stuck), Some("stuck"));
        let nan = summary(|s| s.final_e_x = f64::NAN);
        assert_eq!(p.failure(&nan), Some("final_error"));
        assert!(!p.success(&nan) && p.success(&summary(|_| {})));
        // what [success] does not count is no failure
        let lenient = plan("no_collision = false\nno_avoidance_violation = false");
        assert_eq!(lenient.failure(&hit), None, "no final error bound: stuck but not failed");
        assert_eq!(lenient.failure(&stuck), None);
        assert_eq!(lenient.failure(&all), Some("diverged"));
    }
}
