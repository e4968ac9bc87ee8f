//! What a plant written outside wmr (the MuJoCo plant of `wmr.mujoco`, docs/mujoco.md) needs
//! from the Rust crates to run a scenario and report it as `wmr.run` does: the scenario's
//! disturbance `tau_d(t)` at given times, and the `Result` of a run whose states came from that
//! plant, with the reference, the true surface distances, the S11 trajectory and the S9 summary
//! computed by the same `wmr_sim` code as `wmr.run`'s. Nothing here knows MuJoCo.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wmr_core::footprint::Footprint;
use wmr_core::math::wrap_angle;
use wmr_scenario::build::{controller_params, obstacles};
use wmr_scenario::scenario::ReferenceCfg;
use wmr_sim::disturbance::Disturbance;
use wmr_sim::metrics::{Metrics, TickFacts};
use wmr_sim::sim::FINAL_WINDOW;
use wmr_sim::world::World;
use wmr_sim::{Row, Sink, Status};

use super::{make_result, scenario_arg, with_law, Columns, Outcome, PyRunResult};

/// Two float64 arrays.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The scenario's disturbance `tau_d` (SPEC S1) at the times `t` (s): two float64 arrays, the
/// forward force (N) and the turning torque (N m), exactly as wmr's own plant evaluates them.
#[pyfunction]
fn _disturbance<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<ArrayPair<'py>> {
    let s = scenario_arg(py, scenario)?.scenario.resolve();
    let d = Disturbance::from_cfg(&s.disturbance, s.simulation.seed);
    let t = t.as_slice()?;
    let (mut f, mut m) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
    for &ti in t {
        let [a, b] = d.eval(ti);
        f.push(a);
        m.push(b);
    }
    Ok((f.into_pyarray(py), m.into_pyarray(py)))
}

/// The columns an external plant and its controller supply, one value per tick.
const GIVEN: [&str; 18] = [
    "t",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "v_r",
    "omega_r",
    "tau_r",
    "tau_l",
    "eso_v",
    "eso_omega",
    "eso_f_v",
    "eso_f_omega",
    "f_v",
    "f_omega",
    "e_heading",
    "potential",
];

/// The `wmr.Result` of a run on an external plant.
///
/// `columns` maps each name of the ticks' values (`t, x, y, theta, v, omega` of the plant's true
/// state, `v_r, omega_r, tau_r, tau_l, eso_v, eso_omega, eso_f_v, eso_f_omega, e_heading,
/// potential` of the controller, `f_v, f_omega` the true lumped terms `nu' - u`) to a float64
/// array, one value per tick from tick 0; `collided` says per tick whether the plant saw the
/// robot touch an obstacle (it replaces the footprint test of wmr's own plant). The reference,
/// the errors and the surface distances are computed here, as `wmr.run` computes them; rows are
/// kept every `simulation.log_every` ticks and at the last. `stopped` = `(t, reason)` marks a
/// run that ended early (status `diverged`). Raises KeyError for a missing column and
/// ValueError for arrays of different lengths or more ticks than the scenario has.
#[pyfunction]
#[pyo3(signature = (scenario, law, columns, collided, wall_seconds, stopped=None))]
fn _external_result(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    law: Option<&str>,
    columns: &Bound<'_, PyDict>,
    collided: PyReadonlyArray1<'_, bool>,
    wall_seconds: f64,
    stopped: Option<(f64, String)>,
) -> PyResult<PyRunResult> {
    let s = with_law(scenario_arg(py, scenario)?.scenario, law)?.resolve();
    let mut given: Vec<PyReadonlyArray1<'_, f64>> = Vec::with_capacity(GIVEN.len());
    for name in GIVEN {
        let col = columns.get_item(name)?.ok_or_else(|| PyKeyError::new_err(format!("columns: no `{name}`")))?;
        given.push(
            col.extract().map_err(|_| PyValueError::new_err(format!("columns[`{name}`]: expected a float64 array")))?,
        );
    }
    let vals: Vec<&[f64]> = given.iter().map(|a| a.as_slice()).collect::<Result<_, _>>()?;
    let collided = collided.as_slice()?;
    let rows = vals[0].len();
    if let Some((i, _)) = vals.iter().enumerate().find(|(_, v)| v.len() != rows) {
        return Err(PyValueError::new_err(format!(
            "columns[`{}`] has {} values, `t` has {rows}",
            GIVEN[i],
            vals[i].len()
        )));
    }
    if collided.len() != rows {
        return Err(PyValueError::new_err(format!("collided has {} values, `t` has {rows}", collided.len())));
    }
    let n = s.ticks();
    if rows as u64 > n + 1 {
        return Err(PyValueError::new_err(format!("{rows} ticks, but the scenario has {}", n + 1)));
    }
    let dt = s.simulation.step;
    // the true world and footprint as `Simulation` judges them: distances from P0 for a round
    // robot, from the footprint polygon at the pose otherwise
    let footprint = if s.robot.footprint.is_some() { 0.0 } else { s.robot.footprint_radius };
    let body = wmr_scenario::build::footprint(&s);
    let reference = wmr_scenario::build::reference(&s.reference);
    let world = World::new(obstacles(&s), wmr_sim::sim::world_reach(&s));
    let goal = match s.reference {
        ReferenceCfg::Goal { goal, tolerance, .. } => Some((goal, tolerance)),
        _ => None,
    };
    let has_observer = controller_params(&s).law.uses_observer();
    let mut metrics = Metrics::new(dt, n, FINAL_WINDOW, has_observer);
    if world.obstacles().iter().any(|o| o.velocity != [0.0; 2]) {
        metrics = metrics.with_contacts();
    }
    if goal.is_some() {
        metrics = metrics.with_early_end(Vec::new());
    }
    let mut reached = false;
    let log_every = s.simulation.log_every.max(1);
    let mut cols = Columns::with_capacity(rows / log_every as usize + 2);
    let last = rows.saturating_sub(1);
    for k in 0..rows {
        let c = |i: usize| vals[i][k];
        let (t, x, y, theta) = (c(0), c(1), c(2), c(3));
        let r = reference.sample(t);
        let contact = match &body {
            Footprint::Point => world.contact([x, y], t, footprint),
            fp => world.contact_body(&fp.place([x, y], libm::sincos(theta)), t),
        };
        let row = Row {
            t,
            x,
            y,
            theta,
            v: c(4),
            omega: c(5),
            x_ref: r.pos[0],
            y_ref: r.pos[1],
            theta_ref: r.heading,
            e_x: x - r.pos[0],
            e_y: y - r.pos[1],
            e_theta: wrap_angle(theta - r.heading),
            v_r: c(6),
            omega_r: c(7),
            tau_r: c(8),
            tau_l: c(9),
            eso_v: c(10),
            eso_omega: c(11),
            eso_f_v: c(12),
            eso_f_omega: c(13),
            clearance: contact.distance - footprint,
            f_v: c(14),
            f_omega: c(15),
            distance: contact.distance,
            e_heading: c(16),
            potential: c(17),
        };
        let facts = TickFacts {
            collided: collided[k],
            violated: contact.violated,
            in_detection: contact.in_detection,
            integrates: (k as u64) < n,
        };
        metrics.add(k as u64, &row, facts);
        // a goal run ends at the tick the true position is within the tolerance, as
        // `Simulation::run` ends it (the plant's loop stops there too)
        reached = goal.is_some_and(|(g, tol)| (x - g[0]).hypot(y - g[1]) <= tol);
        if k as u64 % log_every == 0 || k == last || reached {
            cols.row(&row).map_err(|e| PyValueError::new_err(e.to_string()))?;
        }
        if reached {
            metrics.reached_goal(t);
            break;
        }
    }
    let steps = (rows as u64).saturating_sub(1).min(n);
    let mut summary = metrics.summary(steps, s.simulation.duration, wall_seconds);
    if let Some((t, reason)) = stopped.filter(|_| !reached) {
        summary.status = Status::Diverged;
        summary.stopped_at = Some(t);
        summary.reason = Some(reason);
    } else if reached {
        summary.status = Status::ReachedGoal;
        summary.stopped_at = summary.time_to_goal;
    }
    make_result(py, Outcome { scenario: s, summary, columns: Some(cols) }, law.map(String::from))
}

fn apply_law(s: &mut wmr_scenario::Scenario, l: &str) -> Result<(), String> {
    wmr_scenario::laws::apply_law(s, l)
}

/// A sweep's plan, read with the CLI's own checks and messages (`wmr_sweep::Plan::from_text`).
fn sweep_plan<'a>(py: Python<'_>, path_or_text: &Bound<'_, PyAny>) -> PyResult<wmr_sweep::Plan<'a>> {
    let (text, dir, origin) = super::sweep_source(path_or_text)?;
    let (plan, _warning) =
        wmr_sweep::Plan::from_text(&text, &origin, &dir, &[], &apply_law, None).map_err(|e| match e {
            wmr_sweep::run::PlanError::Usage(m) => PyValueError::new_err(m),
            wmr_sweep::run::PlanError::Law(m) => super::law_error(m),
            wmr_sweep::run::PlanError::Scenario(e) => super::scenario_error(py, &e),
        })?;
    Ok(plan)
}

/// The scenarios of a sweep's episodes under one law, exactly as `wmr sweep` builds them
/// (`wmr sweep FILE --episode N --law LAW` runs the same one): a list with one `Scenario` per
/// episode (resolved, law applied, random obstacles added), or the message saying why the
/// episode cannot be built. `law` None: the sweep's first law. `path_or_text` as in `wmr.sweep`.
#[pyfunction]
#[pyo3(signature = (path_or_text, law=None))]
fn _sweep_scenarios(py: Python<'_>, path_or_text: &Bound<'_, PyAny>, law: Option<&str>) -> PyResult<Vec<Py<PyAny>>> {
    let plan = sweep_plan(py, path_or_text)?;
    let law = law.map_or_else(|| plan.laws[0].clone(), String::from);
    if !plan.laws.contains(&law) {
        let mut probe = wmr_scenario::Scenario::default();
        apply_law(&mut probe, &law).map_err(super::law_error)?;
    }
    plan.episodes()
        .into_iter()
        .map(|e| match plan.scenario(e, &law) {
            Ok((s, _)) => Ok(Py::new(py, super::PyScenario::resolved(s))?.into_any()),
            Err(m) => Ok(pyo3::types::PyString::new(py, &m).into_any().unbind()),
        })
        .collect()
}

/// Judge run summaries by a sweep's `[success]` criteria, as `wmr sweep` judges its episodes:
/// for each summary (the JSON text of a `Result.summary`), None for a success, else the
/// failure (`diverged`, `collided`, `violated`, `stuck`, `final_error`).
#[pyfunction]
fn _sweep_failures(
    py: Python<'_>,
    path_or_text: &Bound<'_, PyAny>,
    summaries: Vec<String>,
) -> PyResult<Vec<Option<&'static str>>> {
    let plan = sweep_plan(py, path_or_text)?;
    summaries
        .iter()
        .enumerate()
        .map(|(i, text)| {
            let bad = |e: serde_json::Error| PyValueError::new_err(format!("summaries[{i}]: not a run summary: {e}"));
            let v: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
            // a run that stopped early has no final errors (null): it failed as diverged;
            // a goal run that reached its goal stopped early too, and is judged as `wmr sweep`
            // judges it
            let status = v.get("status").and_then(|s| s.as_str());
            if status != Some("completed") && status != Some("reached_goal") {
                return Ok(Some("diverged"));
            }
            let s: wmr_sim::Summary = serde_json::from_value(v).map_err(bad)?;
            Ok(plan.failure(&s))
        })
        .collect()
}

/// `Controller.step` and, from the same step, what `wmr.mujoco` logs per tick, in one call (no
/// dict per tick): `[tau_r, tau_l, ok, v_r, omega_r, eso_v, eso_omega, eso_f_v, eso_f_omega,
/// e_heading, potential, u_v, u_omega]`, where `ok` is 1.0 when the step was accepted (else
/// `Controller.status` says why the torques are zero) and `u` is the applied
/// `C0^-1 tau_bar` (m/s^2, rad/s^2) the observer assumes.
///
/// `scan`: the ranges of a scan taken at `t` (as `Controller.step(..., scan=...)`, its
/// geometry `Controller.lidar`); a refused scan raises ValueError and changes nothing.
#[pyfunction]
#[pyo3(signature = (c, t, x, y, theta, v, omega, scan=None))]
#[allow(clippy::too_many_arguments)]
fn _step_logged(
    mut c: PyRefMut<'_, super::PyController>,
    t: f64,
    x: f64,
    y: f64,
    theta: f64,
    v: f64,
    omega: f64,
    scan: Option<&Bound<'_, PyAny>>,
) -> PyResult<[f64; 13]> {
    let m = wmr_core::Measurement { x, y, theta, v, omega };
    let r = match scan {
        None => c.session.step(t, &m),
        Some(scan) => c.step_scan(t, &m, scan, t)?,
    };
    let ok = r.status == wmr_nav::session::StepStatus::Ok;
    let d = c.session.diagnostics().command;
    Ok([
        r.wheels[0],
        r.wheels[1],
        if ok { 1.0 } else { 0.0 },
        d.kin.v_r,
        d.kin.omega_r,
        d.eso.x1[0],
        d.eso.x1[1],
        d.eso.x2[0],
        d.eso.x2[1],
        d.kin.e_th,
        d.potential.value,
        d.u[0],
        d.u[1],
    ])
}

/// Add this module's functions to `wmr._wmr`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_disturbance, m)?)?;
    m.add_function(wrap_pyfunction!(_external_result, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_failures, m)?)?;
    m.add_function(wrap_pyfunction!(_step_logged, m)?)?;
    Ok(())
}
