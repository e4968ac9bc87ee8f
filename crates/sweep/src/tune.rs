//! Gain tuning: minimise a configurable cost over a sweep's episodes with argmin's Nelder-Mead
//! or particle swarm. Every evaluation runs the same episodes (common random numbers), so cost
//! differences come from the gains, not from the draw.
//!
//! ```toml
//! sweep = "my-sweep.toml"        # the episodes to tune over (its first law is tuned)
//! method = "nelder-mead"         # or "particle-swarm"
//! iterations = 40
//!
//! [[param]]
//! key = "controller.kinematic.k1"
//! low = 0.1
//! high = 3.0
//!
//! [cost]
//! iae = 1.0                      # weight of the IAE of the position error (m s)
//! collision = 1000.0
//! ```

use std::sync::Mutex;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use serde::{Deserialize, Serialize};

use crate::run::{Plan, Record};

/// The tune file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// Path of the sweep file whose episodes the cost is averaged over (relative to the tune file).
    pub sweep: String,
    /// `"nelder-mead"` or `"particle-swarm"`.
    #[serde(default = "default_method")]
    pub method: String,
    /// Solver iterations.
    #[serde(default = "default_iterations")]
    pub iterations: u64,
    /// Particles (particle swarm only).
    #[serde(default = "default_particles")]
    pub particles: usize,
    /// The tuned keys.
    pub param: Vec<TuneParam>,
    /// Cost weights.
    #[serde(default)]
    pub cost: CostWeights,
}

fn default_method() -> String {
    "nelder-mead".into()
}
fn default_iterations() -> u64 {
    40
}
fn default_particles() -> usize {
    12
}

/// One tuned scenario key and its bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneParam {
    /// Dotted scenario key (e.g. `controller.eso.k3`).
    pub key: String,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// Starting value (default: the middle of the bounds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<f64>,
}

/// Weights of the cost of one episode; the cost of a gain set is the mean over episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostWeights {
    /// Weight of the integral of the position error `∫ |e| dt` (m s).
    pub iae: f64,
    /// Weight of the effort `∫ tau_r^2 + tau_l^2 dt` (N^2 m^2 s).
    pub effort: f64,
    /// Weight of the jitter (N m/s).
    pub jitter: f64,
    /// Added when the episode collides.
    pub collision: f64,
    /// Added when the episode enters an avoidance region.
    pub violation: f64,
    /// Added when the episode diverges or cannot be built.
    pub failure: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self { iae: 1.0, effort: 0.0, jitter: 0.0, collision: 1000.0, violation: 100.0, failure: 1e6 }
    }
}

impl TuneSpec {
    /// Parse and check a tune file.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t: TuneSpec = toml::from_str(text).map_err(|e| e.to_string())?;
        if t.param.is_empty() {
            return Err("give at least one [[param]] to tune".into());
        }
        for (i, p) in t.param.iter().enumerate() {
            if !(p.low.is_finite() && p.high.is_finite() && p.low < p.high) {
                return Err(format!("param[{i}] (`{}`): needs finite low < high", p.key));
            }
            if let Some(x) = p.initial {
                if !(p.low..=p.high).contains(&x) {
                    return Err(format!("param[{i}] (`{}`): initial {x} is outside [{}, {}]", p.key, p.low, p.high));
                }
            }
        }
        if !matches!(t.method.as_str(), "nelder-mead" | "particle-swarm") {
            return Err(format!("unknown method `{}`; use \"nelder-mead\" or \"particle-swarm\"", t.method));
        }
        if t.iterations == 0 {
            return Err("`iterations` must be at least 1".into());
        }
        Ok(t)
    }

    /// The starting point.
    pub fn initial(&self) -> Vec<f64> {
        self.param.iter().map(|p| p.initial.unwrap_or(0.5 * (p.low + p.high))).collect()
    }
}

/// One evaluation of the cost.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// 1-based evaluation number.
    pub n: usize,
    /// The gains (clamped to the bounds).
    pub params: Vec<f64>,
    /// Mean cost over the episodes.
    pub cost: f64,
    /// Best cost so far.
    pub best: f64,
}

/// The cost of one record (episode) under `w`.
pub fn record_cost(header: &[String], r: &Record, w: &CostWeights) -> f64 {
    let get = |name: &str| header.iter().position(|h| h == name).and_then(|i| r.fields.get(i));
    let num = |name: &str| get(name).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let flag = |name: &str| get(name).is_some_and(|v| v == "true");
    if get("status").is_none_or(|s| s != "completed") {
        return w.failure;
    }
    let mut c = w.iae * num("iae_e_xy") + w.effort * num("effort") + w.jitter * num("jitter");
    if flag("collided") {
        c += w.collision;
    }
    if flag("avoidance_violated") {
        c += w.violation;
    }
    if c.is_finite() {
        c
    } else {
        w.failure
    }
}

/// The tuning problem: evaluates a gain vector over the plan's episodes.
#[derive(Clone, Copy)]
pub struct Problem<'a, 'b> {
    /// The sweep plan (its first law is tuned).
    pub plan: &'a Plan<'b>,
    /// The tune file.
    pub spec: &'a TuneSpec,
    /// Every evaluation so far.
    pub history: &'a Mutex<Vec<Evaluation>>,
    /// Called after each evaluation.
    pub progress: &'a (dyn Fn(&Evaluation) + Sync),
}

impl Problem<'_, '_> {
    /// Clamp to the bounds and return the distance outside them (a penalty for Nelder-Mead,
    /// which has no bounds of its own).
    fn clamp(&self, p: &[f64]) -> (Vec<f64>, f64) {
        let mut out = Vec::with_capacity(p.len());
        let mut outside = 0.0;
        for (x, b) in p.iter().zip(&self.spec.param) {
            let c = x.clamp(b.low, b.high);
            outside += ((x - c) / (b.high - b.low)).abs();
            out.push(c);
        }
        (out, outside)
    }

    /// The mean cost of a gain vector.
    pub fn evaluate(&self, p: &[f64]) -> f64 {
        let (params, outside) = self.clamp(p);
        let mut spec = self.plan.spec.clone();
        for (v, b) in params.iter().zip(&self.spec.param) {
            spec.set.insert(b.key.clone(), toml::Value::Float(*v));
        }
        let plan = Plan {
            spec,
            base_text: self.plan.base_text.clone(),
            base_origin: self.plan.base_origin.clone(),
            laws: self.plan.laws[..1].to_vec(),
            law_fn: self.plan.law_fn,
            shard: None,
        };
        let header = plan.header();
        let records = plan.run(&Default::default(), None, &|| {}).unwrap_or_default();
        let n = records.len().max(1) as f64;
        let mean = records.iter().map(|r| record_cost(&header, r, &self.spec.cost)).sum::<f64>() / n;
        let cost = mean * (1.0 + outside) + outside * self.spec.cost.failure.min(1e3);
        let mut h = self.history.lock().unwrap_or_else(|e| e.into_inner());
        let best = h.last().map_or(cost, |e| e.best.min(cost));
        let e = Evaluation { n: h.len() + 1, params, cost, best };
        (self.progress)(&e);
        h.push(e);
        cost
    }
}

impl CostFunction for Problem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Self::Param) -> Result<f64, ArgminError> {
        Ok(self.evaluate(p))
    }
}

/// The outcome of a tuning run.
#[derive(Clone, Debug, Serialize)]
pub struct TuneResult {
    /// Best gains found, in the order of the tune file's params.
    pub best: Vec<f64>,
    /// Their cost.
    pub best_cost: f64,
    /// The cost of the starting point.
    pub initial_cost: f64,
    /// Every evaluation.
    pub history: Vec<Evaluation>,
}

/// Run the optimiser.
pub fn tune(problem: Problem) -> Result<TuneResult, String> {
    let spec = problem.spec;
    let history = problem.history;
    let x0 = spec.initial();
    let initial_cost = problem.evaluate(&x0);
    let (best, best_cost) = match spec.method.as_str() {
        "particle-swarm" => {
            let lower: Vec<f64> = spec.param.iter().map(|p| p.low).collect();
            let upper: Vec<f64> = spec.param.iter().map(|p| p.high).collect();
            let solver = ParticleSwarm::new((lower, upper), spec.particles.max(2));
            let res = Executor::new(problem, solver)
                .configure(|s| s.max_iters(spec.iterations))
                .run()
                .map_err(|e| e.to_string())?;
            let st = res.state();
            let p = st.get_best_param().map(|p| p.position.clone()).unwrap_or_else(|| x0.clone());
            (p, st.get_best_cost())
        }
        _ => {
            let mut simplex = vec![x0.clone()];
            for (i, p) in spec.param.iter().enumerate() {
                let mut v = x0.clone();
                let step = 0.15 * (p.high - p.low);
                v[i] = if v[i] + step <= p.high { v[i] + step } else { v[i] - step };
                simplex.push(v);
            }
            let solver = NelderMead::new(simplex).with_sd_tolerance(1e-9).map_err(|e| e.to_string())?;
            let res = Executor::new(problem, solver)
                .configure(|s| s.max_iters(spec.iterations))
                .run()
                .map_err(|e| e.to_string())?;
            let st = res.state();
            (st.get_best_param().cloned().unwrap_or_else(|| x0.clone()), st.get_best_cost())
        }
    };
    let best: Vec<f64> = best.iter().zip(&spec.param).map(|(x, b)| x.clamp(b.low, b.high)).collect();
    let history = history.lock().unwrap_or_else(|e| e.into_inner()).clone();
    Ok(TuneResult { best, best_cost, initial_cost, history })
}
