//! `wmr._wmr`: the Python extension module behind the `wmr` package.
//!
//! Everything here wraps the Rust crates; nothing is reimplemented. Scenarios are read by
//! `wmr_scenario::load` (the same parser, overrides and messages as the CLI's `--set`), runs are
//! `wmr_sim::Simulation::run` into a sink that keeps one `Vec<f64>` per column (handed to NumPy
//! without a copy), comparisons and sweeps are `wmr_scenario::laws` and `wmr_sweep::Plan`. Every run
//! releases the GIL (`Python::detach`), so Python threads run episodes in parallel.

use std::collections::HashSet;
use std::ffi::CString;
use std::io;
use std::path::{Path, PathBuf};

use numpy::IntoPyArray;
use pyo3::exceptions::{
    PyImportError, PyKeyError, PyOSError, PyRuntimeError, PyTypeError, PyUserWarning, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyMapping, PyString, PyTuple};
use rayon::prelude::*;
use wmr_scenario::Scenario;
use wmr_sim::metrics::Metrics;
use wmr_sim::{Row, Simulation, Sink, Status, Summary, COLUMNS};

mod external;

pyo3::create_exception!(
    wmr,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be used. The message is the one `wmr run` prints: every finding, \
     located in the file or in the override that caused it. Attributes: `origin` (where the text \
     came from) and `diagnostics` (a list of dicts with `severity`, `key`, `message`, `set`)."
);

pyo3::create_exception!(
    wmr,
    ScenarioWarning,
    PyUserWarning,
    "A scenario that runs, but probably not as meant (the CLI prints these as `warning: ...`)."
);

// ---------------------------------------------------------------------------------------------
// Errors

fn scenario_error(py: Python<'_>, e: &wmr_scenario::load::ScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let decorate = || -> PyResult<()> {
        let value = err.value(py);
        value.setattr("origin", &e.origin)?;
        let diags = PyList::empty(py);
        for d in &e.diagnostics {
            let item = PyDict::new(py);
            let severity = match d.severity {
                wmr_scenario::Severity::Error => "error",
                wmr_scenario::Severity::Warning => "warning",
            };
            item.set_item("severity", severity)?;
            item.set_item("key", &d.key)?;
            item.set_item("message", &d.message)?;
            item.set_item("set", d.set.as_deref())?;
            diags.append(item)?;
        }
        value.setattr("diagnostics", diags)?;
        Ok(())
    };
    // Attributes are a convenience; the message is what matters.
    let _ = decorate();
    err
}

fn law_error(msg: String) -> PyErr {
    PyValueError::new_err(msg)
}

// ---------------------------------------------------------------------------------------------
// Overrides: Python values to the text of `--set key=value`

/// True if `k` can be written as a bare TOML key.
fn bare_key(k: &str) -> bool {
    !k.is_empty() && k.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

fn float_text(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Debug is the shortest round-trip form and always marks a float ("1.0", "1e-7").
        format!("{f:?}")
    }
}

/// A Python value as TOML text. At the top level (`nested == false`) a `str` is passed through
/// verbatim, exactly as the text after `=` in `--set key=TEXT`; inside lists and dicts it is
/// quoted.
fn toml_text(v: &Bound<'_, PyAny>, nested: bool) -> PyResult<String> {
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(if b.is_true() { "true" } else { "false" }.into());
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(float_text(f.value()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_str()?;
        return Ok(if nested { toml::Value::String(s.to_string()).to_string() } else { s.to_string() });
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(m) = v.cast::<PyMapping>() {
        let mut parts = Vec::new();
        for item in m.items()?.iter() {
            let (k, val): (String, Bound<'_, PyAny>) = item.extract()?;
            let key = if bare_key(&k) { k } else { toml::Value::String(k).to_string() };
            parts.push(format!("{key} = {}", toml_text(&val, true)?));
        }
        return Ok(format!("{{ {} }}", parts.join(", ")));
    }
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() {
        let mut parts = Vec::new();
        for item in v.try_iter()? {
            parts.push(toml_text(&item?, true)?);
        }
        return Ok(format!("[{}]", parts.join(", ")));
    }
    // NumPy scalars and arrays: np.bool_, np.float32, np.ndarray ...
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return toml_text(&plain, nested);
        }
    }
    Err(PyTypeError::new_err(format!(
        "cannot use a value of type `{}` as a scenario value; use bool, int, float, str, a list or a dict",
        v.get_type().name()?
    )))
}

/// One override as `--set` would receive it.
fn override_text(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(format!("{key}={}", toml_text(value, false)?))
}

/// Overrides from an optional mapping (or a sequence of `"key=value"` strings) and keyword
/// arguments, whose `__` stands for `.`.
fn collect_overrides(
    overrides: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<String>> {
    let mut out = Vec::new();
    if let Some(o) = overrides {
        if o.is_none() {
        } else if let Ok(m) = o.cast::<PyMapping>() {
            for item in m.items()?.iter() {
                let (k, v): (String, Bound<'_, PyAny>) = item.extract()?;
                out.push(override_text(&k, &v)?);
            }
        } else if o.cast::<PyString>().is_ok() {
            return Err(PyTypeError::new_err(
                "overrides must be a mapping {\"key.path\": value} or a list of \"key.path=value\" strings, not a str",
            ));
        } else {
            for item in o.try_iter()? {
                let item = item?;
                let s: String = item.extract().map_err(|_| {
                    PyTypeError::new_err("a sequence of overrides must hold \"key.path=value\" strings")
                })?;
                out.push(s);
            }
        }
    }
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            let k: String = k.extract()?;
            out.push(override_text(&k.replace("__", "."), &v)?);
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Scenario

/// A loaded, validated scenario: the text it came from, where from, and the overrides applied
/// to it (in order). Build one with `wmr.load` or `wmr.loads`.
#[pyclass(module = "wmr", name = "Scenario")]
#[derive(Clone)]
struct PyScenario {
    source: String,
    origin: String,
    overrides: Vec<String>,
    scenario: Scenario,
    warnings: Vec<String>,
}

impl PyScenario {
    /// Read `source` with `overrides`, exactly as `wmr_scenario::load` does for the CLI.
    fn build(py: Python<'_>, source: String, origin: String, overrides: Vec<String>) -> PyResult<Self> {
        let loaded = wmr_scenario::load::from_str(&source, &origin, &overrides).map_err(|e| scenario_error(py, &e))?;
        Ok(Self::from_loaded(loaded, overrides))
    }

    fn from_loaded(loaded: wmr_scenario::load::Loaded, overrides: Vec<String>) -> Self {
        let warnings =
            loaded.warnings.iter().map(|w| wmr_scenario::load::render(&loaded.origin, &loaded.source, w)).collect();
        Self { source: loaded.source, origin: loaded.origin, overrides, scenario: loaded.scenario, warnings }
    }

    fn emit_warnings(&self, py: Python<'_>) -> PyResult<()> {
        let category = py.get_type::<ScenarioWarning>();
        for w in &self.warnings {
            let msg = CString::new(w.replace('\0', " ")).unwrap_or_default();
            PyErr::warn(py, category.as_any(), &msg, 1)?;
        }
        Ok(())
    }

    /// A scenario already resolved (e.g. after a law preset), as its own TOML text.
    fn resolved(scenario: Scenario) -> Self {
        let source = scenario.to_toml();
        Self { origin: scenario.name.clone(), source, overrides: Vec::new(), scenario, warnings: Vec::new() }
    }
}

/// A Python argument that is a `Scenario`, a shipped name or a path.
fn scenario_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.borrow().clone());
    }
    let s = load_scenario(py, obj, Vec::new())?;
    s.emit_warnings(py)?;
    Ok(s)
}

fn name_or_path(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(s.to_str()?.to_string());
    }
    let p: PathBuf = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "expected a Scenario, a shipped scenario name or a path, not `{}`",
            obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    Ok(p.to_string_lossy().into_owned())
}

fn load_scenario(py: Python<'_>, obj: &Bound<'_, PyAny>, overrides: Vec<String>) -> PyResult<PyScenario> {
    let name = name_or_path(obj)?;
    let loaded = wmr_scenario::load::load(&name, &overrides, None).map_err(|e| scenario_error(py, &e))?;
    Ok(PyScenario::from_loaded(loaded, overrides))
}

#[pymethods]
impl PyScenario {
    /// The scenario's `name` (the default output folder of `wmr run`).
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The scenario's one-line `description`.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.description
    }

    /// Where the text came from: a shipped name, a path, or the `origin` given to `loads`.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The overrides applied so far, in order, as the CLI's `--set` arguments (`key=value`).
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// Warnings found when loading (rendered as the CLI prints them).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// The text the scenario was read from (before overrides).
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// Override one key, exactly as `--set key=value`; returns the scenario itself.
    ///
    /// `key` is a dotted path (`robot.mass`, `obstacles[0].radius`). `value` is a bool, int,
    /// float, list or dict, written as TOML, or a str passed through as the text after `=`
    /// (so `"pd"` is the string pd and `"[1, 2]"` an array, as on the command line). The whole
    /// scenario is validated again; on error `ScenarioError` is raised and nothing changes.
    fn set<'py>(slf: Bound<'py, Self>, key: &str, value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        let py = slf.py();
        let arg = override_text(key, value)?;
        let new = {
            let me = slf.borrow();
            let mut overrides = me.overrides.clone();
            overrides.push(arg);
            PyScenario::build(py, me.source.clone(), me.origin.clone(), overrides)?
        };
        new.emit_warnings(py)?;
        *slf.borrow_mut() = new;
        Ok(slf)
    }

    /// A copy of this scenario with more overrides (a mapping and/or keywords, `__` for `.`).
    #[pyo3(signature = (overrides=None, /, **kwargs))]
    fn replace(
        &self,
        py: Python<'_>,
        overrides: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut all = self.overrides.clone();
        all.extend(collect_overrides(overrides, kwargs)?);
        let new = PyScenario::build(py, self.source.clone(), self.origin.clone(), all)?;
        new.emit_warnings(py)?;
        Ok(new)
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    #[pyo3(signature = (_memo=None))]
    fn __deepcopy__(&self, _memo: Option<&Bound<'_, PyAny>>) -> Self {
        self.clone()
    }

    /// The resolved scenario as TOML text (what `wmr show` prints; running it gives identical results).
    fn to_toml(&self) -> String {
        self.scenario.to_toml()
    }

    /// The resolved scenario as nested dicts and lists.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.scenario).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        json_to_py(py, &v)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyScenario>().is_ok_and(|o| o.borrow().scenario == self.scenario)
    }

    fn __repr__(&self) -> String {
        let mut s = format!("wmr.Scenario({:?}", self.scenario.name);
        if self.origin != self.scenario.name {
            s.push_str(&format!(", origin={:?}", self.origin));
        }
        if !self.overrides.is_empty() {
            s.push_str(&format!(", overrides={:?}", self.overrides));
        }
        s.push(')');
        s
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Parts)> {
        let restore = py.import("wmr")?.getattr("_restore_scenario")?;
        Ok((restore, (self.source.clone(), self.origin.clone(), self.overrides.clone())))
    }
}

/// What a pickled scenario is rebuilt from: its text, origin and overrides.
type Parts = (String, String, Vec<String>);

/// Rebuild a pickled scenario (used by `Scenario.__reduce__`).
#[pyfunction]
fn _scenario_from_parts(
    py: Python<'_>,
    source: String,
    origin: String,
    overrides: Vec<String>,
) -> PyResult<PyScenario> {
    PyScenario::build(py, source, origin, overrides)
}

// ---------------------------------------------------------------------------------------------
// JSON values to Python

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Runs

/// Keeps every logged row, one `Vec<f64>` per column of [`COLUMNS`].
struct Columns {
    cols: Vec<Vec<f64>>,
}

impl Columns {
    fn with_capacity(rows: usize) -> Self {
        Self { cols: (0..COLUMNS.len()).map(|_| Vec::with_capacity(rows)).collect() }
    }
}

impl Sink for Columns {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        for (c, v) in self.cols.iter_mut().zip(row.values()) {
            c.push(v);
        }
        Ok(())
    }
}

/// What one simulation produced (no Python objects: built without the GIL).
struct Outcome {
    scenario: Scenario,
    summary: Summary,
    columns: Option<Columns>,
}

/// Run one scenario (already with its law applied). Needs no GIL.
fn simulate(s: &Scenario, keep: bool) -> Result<Outcome, String> {
    let mut sim = Simulation::new(s);
    let (summary, columns) = if keep {
        let rows = sim.steps() / sim.scenario.simulation.log_every.max(1) + 2;
        let mut cols = Columns::with_capacity(usize::try_from(rows).unwrap_or(0).min(1 << 26));
        let summary = sim.run(&mut cols).map_err(|e| e.to_string())?;
        (summary, Some(cols))
    } else {
        (sim.run(&mut wmr_sim::NullSink).map_err(|e| e.to_string())?, None)
    };
    Ok(Outcome { scenario: sim.scenario, summary, columns })
}

fn with_law(mut s: Scenario, law: Option<&str>) -> PyResult<Scenario> {
    if let Some(l) = law {
        wmr_scenario::laws::apply_law(&mut s, l).map_err(law_error)?;
    }
    Ok(s)
}

fn summary_dict<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let v = serde_json::to_value(s).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(json_to_py(py, &v)?.cast_into::<PyDict>()?)
}

fn trajectory_dict(py: Python<'_>, cols: Columns) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (name, c) in COLUMNS.iter().zip(cols.cols) {
        d.set_item(*name, c.into_pyarray(py))?;
    }
    Ok(d)
}

/// The outcome of one run: `summary` (SPEC S9's metrics under their names, as in
/// `summary.json`), `trajectory` (one NumPy float64 array per column of `trajectory.csv`,
/// SPEC S11), the scenario as run, and whether `wmr run` would have called it a failure.
#[pyclass(module = "wmr", name = "Result", frozen)]
struct PyRunResult {
    /// SPEC S9's metrics (and `status`, `reason`, `stopped_at`, `steps`, `wall_seconds`).
    #[pyo3(get)]
    summary: Py<PyDict>,
    /// Column name to NumPy float64 array, in `wmr.COLUMNS` order (empty if `trajectory=False`).
    #[pyo3(get)]
    trajectory: Py<PyDict>,
    /// The scenario as run: resolved, with the law preset applied.
    #[pyo3(get)]
    scenario: Py<PyScenario>,
    /// The law preset given to `run` (None: the scenario's own controller).
    #[pyo3(get)]
    law: Option<String>,
    /// Why `wmr run` would exit with status 1 (diverged; avoidance violated when the scenario
    /// fails on it), or None.
    #[pyo3(get)]
    failure: Option<String>,
    status: String,
    rows: usize,
    name: String,
}

fn make_result(py: Python<'_>, o: Outcome, law: Option<String>) -> PyResult<PyRunResult> {
    let failure = o.summary.failure(&o.scenario);
    let summary = summary_dict(py, &o.summary)?;
    let rows = o.columns.as_ref().map_or(0, |c| c.cols[0].len());
    let trajectory = match o.columns {
        Some(c) => trajectory_dict(py, c)?,
        None => PyDict::new(py),
    };
    let status = match o.summary.status {
        Status::Completed => "completed",
        Status::Diverged => "diverged",
        Status::ReachedGoal => "reached_goal",
    }
    .to_string();
    let name = o.scenario.name.clone();
    let scenario = Py::new(py, PyScenario::resolved(o.scenario))?;
    Ok(PyRunResult {
        summary: summary.unbind(),
        trajectory: trajectory.unbind(),
        scenario,
        law,
        failure,
        status,
        rows,
        name,
    })
}

#[pymethods]
impl PyRunResult {
    /// `"completed"` or `"diverged"`.
    #[getter]
    fn status(&self) -> &str {
        &self.status
    }

    /// True unless `failure` says why `wmr run` would fail.
    #[getter]
    fn ok(&self) -> bool {
        self.failure.is_none()
    }

    /// The trajectory as a `pandas.DataFrame` (needs pandas; the package does not).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            PyImportError::new_err("Result.to_pandas() needs pandas (pip install pandas); Result.trajectory is a plain dict of NumPy arrays")
        })?;
        pd.getattr("DataFrame")?.call1((self.trajectory.bind(py),))
    }

    /// Write the trajectory as an MCAP recording for Foxglove or Lichtblick (docs/recordings.md).
    ///
    /// The writer is wmr-record's, the one behind `wmr run --mcap`: the same run gives the same
    /// bytes as its `run.mcap`. Every column of `trajectory` is a field of one of eight topics
    /// grouped by meaning (`/wmr/error` = `{"e_x": .., "e_y": .., "e_theta": .., "e_heading":
    /// ..}`, schema `wmr.Error`; plot `/wmr/error.e_x`), beside the robot's
    /// and the reference's poses and the transform world -> robot (`foxglove.FrameTransform`,
    /// `foxglove.PoseInFrame`), the obstacles with their avoidance and detection regions, the
    /// footprint and the paths (`foxglove.SceneUpdate`). Log times are the simulation clock.
    ///
    /// `every`: record every `every`-th row (the last one always). The file is written
    /// atomically (a temporary file renamed into place) without the GIL. Raises `ValueError`
    /// for a Result run with `trajectory=False` or `every < 1`, `OSError` if the file cannot
    /// be written.
    #[pyo3(signature = (path, *, every=1))]
    fn to_mcap(&self, py: Python<'_>, path: PathBuf, every: u64) -> PyResult<()> {
        if every == 0 {
            return Err(PyValueError::new_err("every must be at least 1"));
        }
        let traj = self.trajectory.bind(py);
        if traj.is_empty() {
            return Err(PyValueError::new_err(
                "this Result has no trajectory (it was run with trajectory=False); run with trajectory=True to record it",
            ));
        }
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(COLUMNS.len());
        for name in COLUMNS {
            let a = traj
                .get_item(name)?
                .ok_or_else(|| PyKeyError::new_err(format!("trajectory has no column `{name}`")))?;
            let a: numpy::PyReadonlyArray1<'_, f64> = a.extract()?;
            cols.push(a.as_array().iter().copied().collect());
        }
        let n = cols[0].len();
        if let Some((name, c)) = COLUMNS.iter().zip(&cols).find(|(_, c)| c.len() != n) {
            return Err(PyValueError::new_err(format!("trajectory column `{name}` has {} rows, `t` has {n}", c.len())));
        }
        let scenario = self.scenario.borrow(py).scenario.clone();
        let options = wmr_record::McapOptions { every };
        py.detach(|| -> io::Result<()> {
            let rows = (0..n).map(|i| Row::from_values(&std::array::from_fn(|c| cols[c][i])));
            let file = wmr_sim::output::AtomicFile::create(&path)?;
            wmr_record::write_rows(file, &scenario, rows, &options)?.commit()
        })
        .map_err(|e| PyOSError::new_err(format!("cannot write {}: {e}", path.display())))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.summary.bind(py);
        let get = |k: &str| -> String {
            s.get_item(k)
                .ok()
                .flatten()
                .and_then(|v| v.extract::<f64>().ok())
                .map_or_else(|| "-".to_string(), |x| format!("{x:.4}"))
        };
        let name = &self.name;
        let law = self.law.as_deref().map(|l| format!(" under {l}")).unwrap_or_default();
        Ok(format!(
            "<wmr.Result {name}{law}: {}, {} rows, final e_x {} m, e_y {} m, min clearance {} m>",
            self.status,
            self.rows,
            get("final_e_x"),
            get("final_e_y"),
            get("min_clearance")
        ))
    }
}

/// Run one scenario, as `wmr run` does, and return a `Result`.
///
/// `scenario` is a `Scenario` (from `load`/`loads`), a shipped name (`"paper"`) or a path to
/// a scenario file. `law` replaces the scenario's controller with a preset (`wmr.laws()`), as
/// `wmr run --law`; an unknown name raises `ValueError`. With `trajectory=False` no row is kept
/// (the run logs into nothing, for speed and memory) and `Result.trajectory` is empty.
///
/// The simulation runs without the GIL: other Python threads run meanwhile, so a
/// `ThreadPoolExecutor` runs episodes in parallel. A run that diverges returns normally with
/// `Result.status == "diverged"` and `Result.failure` saying why (the CLI's exit status 1).
#[pyfunction]
#[pyo3(signature = (scenario, law=None, *, trajectory=true))]
fn run(py: Python<'_>, scenario: &Bound<'_, PyAny>, law: Option<&str>, trajectory: bool) -> PyResult<PyRunResult> {
    let s = with_law(scenario_arg(py, scenario)?.scenario, law)?;
    let outcome = py.detach(|| simulate(&s, trajectory)).map_err(PyRuntimeError::new_err)?;
    make_result(py, outcome, law.map(String::from))
}

// ---------------------------------------------------------------------------------------------
// Listings

/// The shipped scenarios, as `wmr scenarios` lists them: a dict of name to one-line summary.
#[pyfunction]
fn scenarios(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for s in wmr_scenario::shipped::SHIPPED {
        d.set_item(s.name, s.summary)?;
    }
    Ok(d)
}

/// The control-law presets, as `wmr laws` lists them: a dict of name to one-line description.
/// Any of them runs on any scenario: `wmr.run("complex", law="enhanced")`.
#[pyfunction]
fn laws(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for l in wmr_scenario::laws::LAWS {
        d.set_item(l.name, l.description)?;
    }
    Ok(d)
}

/// Load a shipped scenario (`wmr.scenarios()`) or a scenario file, with overrides.
///
/// Overrides are the CLI's `--set key.path=value`, with the same keys and validation. Give
/// them as keywords, where `__` stands for `.` (`robot__mass=12.0`), or as a dict of dotted
/// keys, either positionally or unpacked: `load("paper", {"obstacles[0].radius": 0.3})`,
/// `load("paper", **{"robot.mass": 12.0})`. A list of `"key=value"` strings is taken verbatim,
/// as on the command line. Values: bool, int, float, list, dict (written as TOML), or a str
/// that is the text after `=` (`"pd"`, `"[1.0, 2.0]"`).
///
/// Raises `ScenarioError` (a `ValueError`) with the message `wmr run` prints, and issues a
/// `ScenarioWarning` for each warning the CLI would print.
#[pyfunction]
#[pyo3(signature = (name_or_path, overrides=None, /, **kwargs))]
fn load(
    py: Python<'_>,
    name_or_path: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyScenario> {
    let o = collect_overrides(overrides, kwargs)?;
    let s = load_scenario(py, name_or_path, o)?;
    s.emit_warnings(py)?;
    Ok(s)
}

/// Read a scenario from TOML text (the format of `scenarios/*.toml`), with overrides as for
/// `load`. `origin` names the text in messages. Raises `ScenarioError`.
#[pyfunction]
#[pyo3(signature = (text, overrides=None, /, *, origin="<string>".to_string(), **kwargs))]
fn loads(
    py: Python<'_>,
    text: String,
    overrides: Option<&Bound<'_, PyAny>>,
    origin: String,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyScenario> {
    let o = collect_overrides(overrides, kwargs)?;
    let s = PyScenario::build(py, text, origin, o)?;
    s.emit_warnings(py)?;
    Ok(s)
}

// ---------------------------------------------------------------------------------------------
// Tables of many runs

fn pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| PyRuntimeError::new_err(e.to_string())),
    }
}

fn in_pool<T: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// A column of summary values: a bool, int64 or float64 array when every value fits (None as
/// NaN in a float column), else (`text`, or strings) a list.
fn column<'py>(py: Python<'py>, values: &[serde_json::Value], text: bool) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    if !text && !values.is_empty() && values.iter().all(Value::is_boolean) {
        let v: Vec<bool> = values.iter().map(|x| x.as_bool().unwrap_or(false)).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    if !text && !values.is_empty() && values.iter().all(|x| x.is_u64() || x.is_i64()) {
        let v: Vec<i64> = values.iter().map(|x| x.as_i64().unwrap_or(i64::MAX)).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    if !text && values.iter().all(|x| x.is_number() || x.is_null()) {
        let v: Vec<f64> = values.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    let l = PyList::empty(py);
    for x in values {
        l.append(json_to_py(py, x)?)?;
    }
    Ok(l.into_any())
}

/// Every key of a serialised [`Summary`], in its order (with the optional ones).
fn summary_keys() -> Vec<String> {
    let mut s = Metrics::new(1.0, 1, 1.0, true).summary(0, 1.0, 0.0);
    s.reason = Some(String::new());
    s.stopped_at = Some(0.0);
    match serde_json::to_value(&s) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

fn law_list(laws: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    let Some(l) = laws else { return Ok(None) };
    if l.is_none() {
        return Ok(None);
    }
    if let Ok(s) = l.cast::<PyString>() {
        let s = s.to_str()?;
        return Ok(Some(s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect()));
    }
    let mut out = Vec::new();
    for item in l.try_iter()? {
        out.push(item?.extract::<String>()?);
    }
    Ok(Some(out))
}

fn scenario_list(py: Python<'_>, scenarios: &Bound<'_, PyAny>) -> PyResult<Vec<PyScenario>> {
    let single = scenarios.cast::<PyScenario>().is_ok()
        || scenarios.cast::<PyString>().is_ok()
        || scenarios.hasattr("__fspath__")?;
    if single {
        return Ok(vec![scenario_arg(py, scenarios)?]);
    }
    let mut out = Vec::new();
    for item in scenarios.try_iter()? {
        out.push(scenario_arg(py, &item?)?);
    }
    Ok(out)
}

/// Every chosen law on every chosen scenario with the same seeds, as `wmr compare` does.
///
/// `scenarios`: one or a list of `Scenario`s, names or paths (default: `"table1"`, the paper's
/// Table I). `laws`: a list of presets or a comma-separated str (default: the scenario's
/// `[compare] laws`, else every preset). The runs go in parallel on all cores (or `threads`),
/// without the GIL.
///
/// Returns a dict of columns, one entry per (scenario, law) in order: `scenario` and `law`
/// (lists of str), every metric of `Result.summary` (SPEC S9 names; NumPy arrays: float64 with
/// NaN for None, bool, int64; `status` and `reason` as lists) and `final_e_xy`. With
/// `trajectories=True`, also `trajectory`: a list of trajectory dicts as in `Result`.
/// `pandas.DataFrame(d)` works on it once `trajectory` is left out.
#[pyfunction]
#[pyo3(signature = (scenarios=None, laws=None, *, trajectories=false, threads=None))]
fn compare<'py>(
    py: Python<'py>,
    scenarios: Option<&Bound<'py, PyAny>>,
    laws: Option<&Bound<'py, PyAny>>,
    trajectories: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let list = match scenarios {
        Some(s) if !s.is_none() => scenario_list(py, s)?,
        _ => vec![scenario_arg(py, PyString::new(py, "table1").as_any())?],
    };
    let laws = law_list(laws)?;
    let mut jobs: Vec<(String, String, Scenario)> = Vec::new();
    for base in &list {
        let names: Vec<String> = match (&laws, &base.scenario.compare) {
            (Some(l), _) if !l.is_empty() => l.clone(),
            (_, Some(c)) => c.laws.clone(),
            _ => wmr_scenario::laws::names().into_iter().map(String::from).collect(),
        };
        for law in names {
            let s = with_law(base.scenario.clone(), Some(&law))?;
            jobs.push((base.scenario.name.clone(), law, s));
        }
    }
    let pool = pool(threads)?;
    let outcomes: Vec<Result<Outcome, String>> =
        py.detach(|| in_pool(&pool, || jobs.par_iter().map(|(_, _, s)| simulate(s, trajectories)).collect()));
    let mut summaries = Vec::new();
    let mut trajs = Vec::new();
    for o in outcomes {
        let o = o.map_err(PyRuntimeError::new_err)?;
        let mut v = serde_json::to_value(&o.summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        if let serde_json::Value::Object(m) = &mut v {
            let exy = o.summary.final_e_x.hypot(o.summary.final_e_y);
            m.insert(
                "final_e_xy".into(),
                serde_json::Number::from_f64(exy).map_or(serde_json::Value::Null, Into::into),
            );
        }
        summaries.push(v);
        trajs.push(o.columns);
    }
    let out = PyDict::new(py);
    out.set_item("scenario", jobs.iter().map(|j| j.0.clone()).collect::<Vec<_>>())?;
    out.set_item("law", jobs.iter().map(|j| j.1.clone()).collect::<Vec<_>>())?;
    let mut keys = summary_keys();
    keys.push("final_e_xy".into());
    for k in keys {
        let values: Vec<serde_json::Value> =
            summaries.iter().map(|s| s.get(&k).cloned().unwrap_or(serde_json::Value::Null)).collect();
        let text = matches!(k.as_str(), "status" | "reason");
        out.set_item(&k, column(py, &values, text)?)?;
    }
    if trajectories {
        let l = PyList::empty(py);
        for c in trajs.into_iter().flatten() {
            l.append(trajectory_dict(py, c)?)?;
        }
        out.set_item("trajectory", l)?;
    }
    Ok(out)
}

/// A sweep's text, the folder its `base` is relative to, and its name for messages.
fn sweep_source(obj: &Bound<'_, PyAny>) -> PyResult<(String, PathBuf, String)> {
    let path: PathBuf = if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        let looks_like_text = s.contains('\n') || (s.contains('=') && !Path::new(s).is_file());
        if looks_like_text {
            return Ok((s.to_string(), PathBuf::from("."), "<string>".into()));
        }
        PathBuf::from(s)
    } else {
        obj.extract().map_err(|_| PyTypeError::new_err("expected a sweep file's path or its TOML text"))?
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| PyValueError::new_err(format!("cannot read the sweep file {}: {e}", path.display())))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    Ok((text, dir, path.display().to_string()))
}

/// Run a Monte Carlo sweep (docs/many-runs.md), as `wmr sweep` does, and return its episodes
/// and aggregates.
///
/// `path_or_text` is a sweep file (its `base` is relative to the file's folder) or the TOML
/// text of one (its `base` relative to the current folder). Overrides (a mapping and/or
/// keywords, `__` for `.`) are added to the sweep's `[set]`, as `wmr sweep --set`. Episodes run
/// in parallel on all cores (or `threads`), without the GIL; the results do not depend on the
/// thread count.
///
/// Returns a dict: `base` (the base scenario's origin), `laws` (list), `episodes` (a dict of
/// the columns of `episodes.csv`: episode, law, status, reason, the varied keys, obstacles,
/// every metric, final_e_xy, success; NumPy arrays where the values are numbers or booleans,
/// empty values as NaN, else lists of str as written in the CSV) and `aggregate` (law to its
/// aggregate, as in `aggregate.json`: success rate and Wilson interval, counts, percentiles).
///
/// As with the CLI: a sweep file that cannot be read or parsed, an unreadable base or an
/// unknown law raise `ValueError` with the CLI's message; a base that does not load with the
/// fixed overrides raises `ScenarioError`; an episode whose scenario is invalid is recorded
/// with status `invalid`, and a `ScenarioWarning` says so when episode 0 cannot be built.
#[pyfunction]
#[pyo3(signature = (path_or_text, overrides=None, /, *, threads=None, **kwargs))]
fn sweep<'py>(
    py: Python<'py>,
    path_or_text: &Bound<'py, PyAny>,
    overrides: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (text, dir, origin) = sweep_source(path_or_text)?;
    let set = collect_overrides(overrides, kwargs)?;
    let law_fn = |s: &mut Scenario, l: &str| wmr_scenario::laws::apply_law(s, l);
    // the CLI's own checks (wmr_sweep::Plan::from_text), with the CLI's messages
    let (plan, warning) =
        wmr_sweep::Plan::from_text(&text, &origin, &dir, &set, &law_fn, None).map_err(|e| match e {
            wmr_sweep::run::PlanError::Usage(m) => PyValueError::new_err(m),
            wmr_sweep::run::PlanError::Law(m) => law_error(m),
            wmr_sweep::run::PlanError::Scenario(e) => scenario_error(py, &e),
        })?;
    if let Some(w) = warning {
        let msg = CString::new(w.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, py.get_type::<ScenarioWarning>().as_any(), &msg, 1)?;
    }
    let pool = pool(threads)?;
    let records = py
        .detach(|| in_pool(&pool, || plan.run(&HashSet::new(), None, &|| {})))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let header = plan.header();
    let aggregates = wmr_sweep::aggregate::aggregate(&header, &records, &plan.laws);

    let mut metrics: HashSet<String> = wmr_sweep::run::metric_columns().into_iter().collect();
    metrics.insert("final_e_xy".into());
    let episodes = PyDict::new(py);
    for (i, name) in header.iter().enumerate() {
        let texts: Vec<&str> = records.iter().map(|r| r.fields.get(i).map_or("", String::as_str)).collect();
        episodes.set_item(name, text_column(py, &texts, metrics.contains(name))?)?;
    }
    let agg = PyDict::new(py);
    for a in &aggregates {
        let v = serde_json::to_value(a).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        agg.set_item(&a.law, json_to_py(py, &v)?)?;
    }
    let out = PyDict::new(py);
    out.set_item("base", &plan.base_origin)?;
    out.set_item("laws", &plan.laws)?;
    out.set_item("episodes", episodes)?;
    out.set_item("aggregate", agg)?;
    Ok(out)
}

/// A column of `episodes.csv` text: bool, int64 or float64 (empty as NaN) when every value
/// parses, else a list of str. A `metric` column is never a list (all empty: all NaN).
fn text_column<'py>(py: Python<'py>, texts: &[&str], metric: bool) -> PyResult<Bound<'py, PyAny>> {
    let filled: Vec<&&str> = texts.iter().filter(|t| !t.is_empty()).collect();
    if !filled.is_empty()
        && filled.iter().all(|t| **t == "true" || **t == "false")
        && (metric || filled.len() == texts.len())
    {
        if filled.len() < texts.len() {
            // invalid episodes leave flags empty: keep them as NaN in a float column
            let v: Vec<f64> = texts
                .iter()
                .map(|t| match *t {
                    "true" => 1.0,
                    "false" => 0.0,
                    _ => f64::NAN,
                })
                .collect();
            return Ok(v.into_pyarray(py).into_any());
        }
        let v: Vec<bool> = texts.iter().map(|t| *t == "true").collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    if !texts.is_empty() && texts.iter().all(|t| t.parse::<i64>().is_ok()) {
        let v: Vec<i64> = texts.iter().map(|t| t.parse().unwrap_or(0)).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    let parsed: Vec<Option<f64>> = texts.iter().map(|t| if t.is_empty() { None } else { t.parse().ok() }).collect();
    let numeric = texts.iter().zip(&parsed).all(|(t, p)| t.is_empty() || p.is_some());
    if !texts.is_empty() && numeric && (metric || parsed.iter().any(Option::is_some)) {
        let v: Vec<f64> = parsed.iter().map(|p| p.unwrap_or(f64::NAN)).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    Ok(PyList::new(py, texts)?.into_any())
}

// ---------------------------------------------------------------------------------------------
// Controller and Plant: the control session and the scenario's plant, stepped from Python

/// A scenario argument for `Controller` / `Plant`: a Scenario, a shipped name or a path, then
/// the law preset.
fn session_scenario(py: Python<'_>, obj: &Bound<'_, PyAny>, law: Option<&str>) -> PyResult<Scenario> {
    with_law(scenario_arg(py, obj)?.scenario, law)
}

fn to_measurement(t: [f64; 5]) -> wmr_core::Measurement {
    wmr_core::Measurement { x: t[0], y: t[1], theta: t[2], v: t[3], omega: t[4] }
}

/// The scenario's controller (every law, its reference and its obstacle world) as a component:
/// call `step` once per control period with the time and the measurement, apply the returned
/// wheel torques until the next step. Built exactly as `wmr run` builds it (`wmr_nav::Session`).
///
/// Tick order: measure at `t_k`, `step(t_k, ...)`, apply the torques over `[t_k, t_k + Ts)`.
/// The observer assumes the torques the previous step returned were applied (zero after a
/// rejected step). Times must increase, at most 1.5 `Ts` apart.
///
/// Bad input does not raise: a NaN or infinite time or measurement, a time that does not
/// increase or skips more than 1.5 periods, or a non-finite command give `(0.0, 0.0)` (the
/// safe output), and `status` says why. A wrong-length array raises `ValueError`.
#[pyclass(module = "wmr", name = "Controller")]
struct PyController {
    session: wmr_nav::Session,
    /// The scans' geometry (`set_lidar`; the scenario's `[sensors.lidar]` at first).
    lidar: Option<LidarGeometry>,
    /// A float64 scan's ranges rounded to float32 (as `LaserScan` carries them), made when the
    /// controller was built: no allocation per call.
    ranges: Vec<f32>,
}

/// How a scan's ranges are laid out: REP 117 / `LaserScan` (`wmr_nav::scan::Scan`).
#[derive(Clone, Copy, Debug)]
struct LidarGeometry {
    angle_min: f64,
    angle_increment: f64,
    angle_max: Option<f64>,
    range_min: f64,
    range_max: f64,
    mount: [f64; 3],
}

impl LidarGeometry {
    fn of_scenario(s: &Scenario) -> Option<Self> {
        s.sensors.lidar.map(|p| {
            let (angle_min, angle_increment) = p.angles();
            Self {
                angle_min,
                angle_increment,
                angle_max: Some(angle_min + (p.beams.max(1) - 1) as f64 * angle_increment),
                range_min: p.range_min,
                range_max: p.range_max,
                mount: p.mount_rad(),
            }
        })
    }
}

fn scan_error(e: wmr_nav::scan::ScanError) -> PyErr {
    PyValueError::new_err(format!("the scan is refused ({}): {e}; the controller is unchanged", e.name()))
}

impl PyController {
    /// `step` with a scan (`Session::step_with_scan`): the ranges read in place from a float32
    /// array, or rounded from a float64 one into the controller's buffer.
    fn step_scan(
        &mut self,
        t: f64,
        m: &wmr_core::Measurement,
        scan: &Bound<'_, PyAny>,
        time: f64,
    ) -> PyResult<wmr_nav::session::Step> {
        let g = self.lidar.ok_or_else(|| {
            PyValueError::new_err(
                "the scan's geometry is unknown: the scenario has no [sensors.lidar]; call set_lidar(...) first",
            )
        })?;
        let contiguous =
            |e: numpy::AsSliceError| PyValueError::new_err(format!("the scan must be a contiguous 1-D array ({e})"));
        use numpy::PyArrayMethods;
        let borrowed =
            |e: numpy::BorrowError| PyValueError::new_err(format!("the scan's array is being written elsewhere ({e})"));
        let f64s = scan.cast::<numpy::PyArray1<f64>>();
        let f32s = scan.cast::<numpy::PyArray1<f32>>();
        let (g64, g32);
        let ranges: &[f32] = if let Ok(a) = f64s {
            g64 = a.try_readonly().map_err(borrowed)?;
            let src = g64.as_slice().map_err(contiguous)?;
            self.ranges.clear();
            self.ranges.extend(src.iter().map(|&r| r as f32));
            &self.ranges
        } else if let Ok(a) = f32s {
            g32 = a.try_readonly().map_err(borrowed)?;
            g32.as_slice().map_err(contiguous)?
        } else {
            return Err(PyTypeError::new_err(format!(
                "the scan must be a 1-D NumPy array of float64 or float32, not {}",
                scan.get_type().name()?
            )));
        };
        let view = wmr_nav::scan::Scan {
            time,
            angle_min: g.angle_min,
            angle_increment: g.angle_increment,
            range_min: g.range_min,
            range_max: g.range_max,
            mount: g.mount,
            ranges,
        };
        if let Some(angle_max) = g.angle_max {
            view.check_angle_max(angle_max).map_err(scan_error)?;
        }
        self.session.step_with_scan(t, m, &view).map_err(scan_error)
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (scenario_or_name, law=None))]
    fn new(py: Python<'_>, scenario_or_name: &Bound<'_, PyAny>, law: Option<&str>) -> PyResult<Self> {
        let s = session_scenario(py, scenario_or_name, law)?;
        let session = wmr_scenario::build::session(&s);
        let beams = session.local_map().map_or(0, |m| m.params().max_beams);
        Ok(Self { session, lidar: LidarGeometry::of_scenario(&s), ranges: Vec::with_capacity(beams) })
    }

    /// One control step at time `t` (s) with the measurement of P0 (`x`, `y` m, `theta` rad,
    /// `v` m/s, `omega` rad/s): the wheel torques `(tau_r, tau_l)`, N m. Raises `ValueError`
    /// for a velocity-driven scenario (`drive == "velocity"`: use `step_velocity`).
    ///
    /// `scan`: the ranges of a scan taken for this step (m, one per beam, REP 117: `inf` no
    /// return, `-inf` too near, NaN no reading), a 1-D contiguous NumPy array of float64 or
    /// float32, read in place (float64 is rounded to float32, as `LaserScan` carries ranges,
    /// into a buffer made with the controller); its geometry is `lidar` (`set_lidar`), its time
    /// `scan_time` (s, default `t`). A scan it refuses (too many or too few ranges for the
    /// angles, a negative range, a time later than `t`, bad geometry) raises `ValueError` and
    /// changes nothing: the step is not made. With the scenario's `Plant`, give each
    /// `Plant.scan()` to the step of the same tick: the run is `wmr run`'s, bit for bit.
    #[pyo3(signature = (t, x, y, theta, v, omega, scan=None, scan_time=None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        t: f64,
        x: f64,
        y: f64,
        theta: f64,
        v: f64,
        omega: f64,
        scan: Option<&Bound<'_, PyAny>>,
        scan_time: Option<f64>,
    ) -> PyResult<(f64, f64)> {
        self.require_drive(false, "step", "step_velocity")?;
        let m = to_measurement([x, y, theta, v, omega]);
        let r = match scan {
            None => self.session.step(t, &m),
            Some(scan) => self.step_scan(t, &m, scan, scan_time.unwrap_or(t))?,
        };
        Ok((r.wheels[0], r.wheels[1]))
    }

    /// One control step of a velocity-driven scenario (`robot.drive = "velocity"`,
    /// docs/velocity.md) at time `t` (s) with the measurement as for `step`: the body velocity
    /// command `(v, omega)` (m/s, rad/s) to send to the robot and hold until the next step, one
    /// `period` (the command period) later; `(0.0, 0.0)` for a rejected step, as `step`'s safe
    /// output. Raises `ValueError` for a torque-driven scenario.
    fn step_velocity(&mut self, t: f64, x: f64, y: f64, theta: f64, v: f64, omega: f64) -> PyResult<(f64, f64)> {
        self.require_drive(true, "step_velocity", "step")?;
        let r = self.session.step(t, &to_measurement([x, y, theta, v, omega]));
        let nu = r.velocity.unwrap_or([0.0; 2]);
        Ok((nu[0], nu[1]))
    }

    /// What the scenario's robot takes as its command: `"torque"` (wheel torques, `step`) or
    /// `"velocity"` (a body velocity, `step_velocity`).
    #[getter]
    fn drive(&self) -> &'static str {
        if self.session.params().drive == wmr_core::Drive::Torque {
            "torque"
        } else {
            "velocity"
        }
    }

    /// The geometry the scans given to `step` have, as a dict (`angle_min`, `angle_increment`,
    /// `angle_max` or None, rad; `range_min`, `range_max`, m; `mount` `(x m, y m, yaw rad)` on
    /// the robot about P0), or None before `set_lidar` when the scenario has no
    /// `[sensors.lidar]`.
    #[getter]
    fn lidar<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(g) = &self.lidar else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("angle_min", g.angle_min)?;
        d.set_item("angle_increment", g.angle_increment)?;
        d.set_item("angle_max", g.angle_max)?;
        d.set_item("range_min", g.range_min)?;
        d.set_item("range_max", g.range_max)?;
        d.set_item("mount", (g.mount[0], g.mount[1], g.mount[2]))?;
        Ok(Some(d))
    }

    /// Describe the scans `step` will be given (a real sensor's `LaserScan` fields; angles in
    /// rad, ranges in m, `mount` = `(x, y, yaw)` of the sensor on the robot, m and rad). With
    /// `angle_max`, every scan must have `round((angle_max - angle_min) / angle_increment) + 1`
    /// ranges. Checked at each scan, not here.
    #[pyo3(signature = (angle_min, angle_increment, range_min, range_max, mount=(0.0, 0.0, 0.0), angle_max=None))]
    fn set_lidar(
        &mut self,
        angle_min: f64,
        angle_increment: f64,
        range_min: f64,
        range_max: f64,
        mount: (f64, f64, f64),
        angle_max: Option<f64>,
    ) {
        self.lidar = Some(LidarGeometry {
            angle_min,
            angle_increment,
            angle_max,
            range_min,
            range_max,
            mount: [mount.0, mount.1, mount.2],
        });
    }

    /// Go to `(x, y)` (m), arriving with `heading` (rad; None: any), from the next step on, with
    /// the scenario's tolerance and speed limit: the goal planner plans anew at once. Raises
    /// `ValueError` (changing nothing) for a controller whose scenario follows a clock's
    /// reference (goals need `[reference] kind = "goal"`) or a non-finite goal. `reset()`
    /// goes back to the scenario's goal.
    #[pyo3(signature = (x, y, heading=None))]
    fn set_goal(&mut self, x: f64, y: f64, heading: Option<f64>) -> PyResult<()> {
        let err = |e: wmr_nav::session::GoalError| PyValueError::new_err(e.message());
        let old = *self.session.goal().ok_or(wmr_nav::session::GoalError::NotAGoalSession).map_err(err)?.goal();
        self.session.set_goal(wmr_nav::goal::Goal { position: [x, y], heading, ..old }).map_err(err)
    }

    /// The goal, as a dict (`x`, `y` m, `heading` rad or None, `tolerance` m, `speed_limit`
    /// m/s), or None for a controller that follows a clock's reference.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(g) = self.session.goal().map(|g| *g.goal()) else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("x", g.position[0])?;
        d.set_item("y", g.position[1])?;
        d.set_item("heading", g.heading)?;
        d.set_item("tolerance", g.tolerance)?;
        d.set_item("speed_limit", g.speed_limit)?;
        Ok(Some(d))
    }

    /// `step` with the measurement as a sequence of 5 floats `[x, y, theta, v, omega]` (a NumPy
    /// array works); returns a NumPy array `[tau_r, tau_l]`.
    fn step_array<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        measurement: Vec<f64>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let m: [f64; 5] = measurement.as_slice().try_into().map_err(|_| {
            PyValueError::new_err(format!(
                "the measurement has {} values; expected 5: x, y, theta, v, omega",
                measurement.len()
            ))
        })?;
        self.require_drive(false, "step_array", "step_velocity")?;
        let r = self.session.step(t, &to_measurement(m));
        Ok(r.wheels.to_vec().into_pyarray(py))
    }

    /// Back to the state just after construction (the next step restarts the observer).
    fn reset(&mut self) {
        self.session.reset();
    }

    /// The last step's status: `ok`, `not_started`, `non_finite_time`,
    /// `non_finite_measurement`, `time_not_increasing`, `time_skipped`, `non_finite_command`.
    #[getter]
    fn status(&self) -> &'static str {
        self.session.status().name()
    }

    /// The control period `Ts` the controller is designed for, s.
    #[getter]
    fn period(&self) -> f64 {
        self.session.period()
    }

    /// What the last accepted step computed, as a dict: `status`, `message` (why the last step
    /// gave zero torque, or empty), `steps`, `t` (s), `measurement` (x, y, theta, v, omega),
    /// `reference` (x, y, vx, vy, ax, ay, heading), `v_r`, `omega_r`, `e_heading`, `tau_r`,
    /// `tau_l` (N m), `saturated`, `eso_v`, `eso_omega` (observer velocity estimates),
    /// `eso_f_v`, `eso_f_omega` (lumped disturbance estimates, m/s^2 and rad/s^2; zero for laws
    /// without an observer), `potential`, `clearance` (m, from the measured position; inf
    /// without obstacles), `known_obstacles`.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.session.diagnostics();
        let c = &d.command;
        let out = PyDict::new(py);
        out.set_item("status", d.status.name())?;
        out.set_item("message", d.status.message())?;
        out.set_item("steps", d.steps)?;
        out.set_item("t", d.t)?;
        let m = PyDict::new(py);
        let mm = &d.measurement;
        for (k, v) in [("x", mm.x), ("y", mm.y), ("theta", mm.theta), ("v", mm.v), ("omega", mm.omega)] {
            m.set_item(k, v)?;
        }
        out.set_item("measurement", m)?;
        let r = PyDict::new(py);
        let rr = &d.reference;
        for (k, v) in [
            ("x", rr.pos[0]),
            ("y", rr.pos[1]),
            ("vx", rr.vel[0]),
            ("vy", rr.vel[1]),
            ("ax", rr.acc[0]),
            ("ay", rr.acc[1]),
            ("heading", rr.heading),
        ] {
            r.set_item(k, v)?;
        }
        out.set_item("reference", r)?;
        for (k, v) in [
            ("v_r", c.kin.v_r),
            ("omega_r", c.kin.omega_r),
            ("e_heading", c.kin.e_th),
            ("tau_r", c.wheels[0]),
            ("tau_l", c.wheels[1]),
            ("eso_v", c.eso.x1[0]),
            ("eso_omega", c.eso.x1[1]),
            ("eso_f_v", c.eso.x2[0]),
            ("eso_f_omega", c.eso.x2[1]),
            ("potential", c.potential.value),
            ("clearance", d.clearance),
        ] {
            out.set_item(k, v)?;
        }
        out.set_item("saturated", c.saturated)?;
        out.set_item("known_obstacles", d.known_obstacles)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(drive={:?}, status={:?}, steps={})",
            self.drive(),
            self.session.status().name(),
            self.session.diagnostics().steps
        )
    }
}

impl PyController {
    /// `Ok` if the scenario's drive is velocity (`velocity`) or torque (`!velocity`), else a
    /// `ValueError` naming the method to call instead.
    fn require_drive(&self, velocity: bool, called: &str, instead: &str) -> PyResult<()> {
        let is_velocity = self.session.params().drive != wmr_core::Drive::Torque;
        if is_velocity == velocity {
            return Ok(());
        }
        let (drive, takes) = if is_velocity { ("velocity", "velocity commands") } else { ("torque", "wheel torques") };
        Err(PyValueError::new_err(format!(
            "Controller.{called}: the scenario's robot takes {takes} (robot.drive = \"{drive}\"): call {instead}"
        )))
    }
}

/// The scenario's robot as a simulated plant: its true dynamics, disturbances, sensors (noise,
/// encoders, delay) and clock, integrated by RK4 with the torques held over each period, as
/// `wmr run` integrates it. `measure()` then `step(tau_r, tau_l)`, once per period `Ts`.
#[pyclass(module = "wmr", name = "Plant")]
struct PyPlant {
    plant: wmr_sim::SimPlant,
    /// `robot.drive = "velocity"`: stepped with `step_velocity`.
    velocity_driven: bool,
    /// The scenario's lidar and the true world it scans (`[sensors.lidar]`).
    lidar: Option<PlantLidar>,
}

/// A plant's simulated lidar, as `wmr run`'s simulator has it.
struct PlantLidar {
    params: wmr_scenario::scenario::LidarParams,
    seed: u64,
    world: wmr_sim::world::World,
    lidar: wmr_sim::lidar::Lidar,
    /// The tick whose scan question was answered last, and whether it took a scan.
    asked: Option<(u64, bool)>,
}

impl PlantLidar {
    fn of(s: &Scenario) -> Option<Self> {
        let s = s.clone().resolve();
        s.sensors.lidar.map(|params| {
            let obstacles = wmr_scenario::build::obstacles(&s);
            let world = wmr_sim::world::World::new(obstacles, wmr_sim::sim::world_reach(&s)).with_rays();
            let seed = s.simulation.seed;
            Self { lidar: wmr_sim::lidar::Lidar::new(&params, seed, &world), params, seed, world, asked: None }
        })
    }

    fn restart(&mut self) {
        self.lidar = wmr_sim::lidar::Lidar::new(&self.params, self.seed, &self.world);
        self.asked = None;
    }
}

#[pymethods]
impl PyPlant {
    #[new]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = session_scenario(py, scenario, None)?;
        let velocity_driven = s.robot.drive == wmr_scenario::scenario::Drive::Velocity;
        Ok(Self { plant: wmr_sim::SimPlant::new(&s), velocity_driven, lidar: PlantLidar::of(&s) })
    }

    /// The scenario's simulated lidar at the current time, exactly as `wmr run` casts it (scan
    /// `k` due at `k / rate`, taken at the first tick at or after it, from the true pose,
    /// against every obstacle of the true world, with the scenario's noise and dropouts): the
    /// ranges as a new float32 NumPy array (m, REP 117) when this tick takes a scan, else None.
    /// Asking again at the same tick gives the same answer. Give the ranges to this tick's
    /// `Controller.step(..., scan=ranges)`: the loop is then `wmr run`'s, bit for bit. Raises
    /// `ValueError` when the scenario has no `[sensors.lidar]`.
    fn scan<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, numpy::PyArray1<f32>>>> {
        let l =
            self.lidar.as_mut().ok_or_else(|| PyValueError::new_err("the scenario has no lidar ([sensors.lidar])"))?;
        let k = self.plant.tick_index();
        let took = match l.asked {
            Some((tick, took)) if tick == k => took,
            _ => {
                let s = self.plant.state();
                let took = l.lidar.scan_if_due(&l.world, [s.x, s.y, s.theta], self.plant.time());
                l.asked = Some((k, took));
                took
            }
        };
        Ok(took.then(|| numpy::PyArray1::from_slice(py, l.lidar.view().ranges)))
    }

    /// What the sensors report at the current time: `(x, y, theta, v, omega)` (m, rad, m/s,
    /// rad/s). Sampled once per period: a second call before `step` returns the same values.
    fn measure(&mut self) -> (f64, f64, f64, f64, f64) {
        let m = self.plant.measure();
        (m.x, m.y, m.theta, m.v, m.omega)
    }

    /// Apply the wheel torques (N m) over one period and integrate to the next time. Raises
    /// `ValueError` for a NaN or infinite torque (the plant is left unchanged), and for a
    /// velocity-driven robot (use `step_velocity`).
    fn step(&mut self, tau_r: f64, tau_l: f64) -> PyResult<()> {
        if self.velocity_driven {
            return Err(PyValueError::new_err(
                "Plant.step: the scenario's robot takes velocity commands (robot.drive = \"velocity\"): call step_velocity",
            ));
        }
        if !(tau_r.is_finite() && tau_l.is_finite()) {
            return Err(PyValueError::new_err(format!("the torques must be finite, not ({tau_r}, {tau_l})")));
        }
        self.plant.step([tau_r, tau_l]);
        Ok(())
    }

    /// Command the body velocity `v` (m/s), `omega` (rad/s) over one period to a velocity-driven
    /// robot (`robot.drive = "velocity"`): its wheel-speed loop turns it into wheel torques,
    /// applied as by `step`; returns those torques `(tau_r, tau_l)`, N m. Call it every period
    /// with the command held since the last controller step. Raises `ValueError` for a NaN or
    /// infinite velocity (the plant is left unchanged) and for a torque-driven robot.
    fn step_velocity(&mut self, v: f64, omega: f64) -> PyResult<(f64, f64)> {
        if !self.velocity_driven {
            return Err(PyValueError::new_err(
                "Plant.step_velocity: the scenario's robot takes wheel torques (robot.drive = \"torque\"): call step",
            ));
        }
        if !(v.is_finite() && omega.is_finite()) {
            return Err(PyValueError::new_err(format!("the velocity must be finite, not ({v}, {omega})")));
        }
        let tau = self.plant.step_velocity([v, omega]);
        Ok((tau[0], tau[1]))
    }

    /// Back to `t = 0` and the initial state (the lidar's noise and schedule restart too).
    fn reset(&mut self) {
        self.plant.reset();
        if let Some(l) = self.lidar.as_mut() {
            l.restart();
        }
    }

    /// The current time `k Ts`, s.
    #[getter]
    fn t(&self) -> f64 {
        self.plant.time()
    }

    /// The integration period `Ts`, s.
    #[getter]
    fn period(&self) -> f64 {
        self.plant.period()
    }

    /// The true state `(x, y, theta, v, omega)` (what a noise-free sensor would report).
    #[getter]
    fn state(&self) -> (f64, f64, f64, f64, f64) {
        let s = self.plant.state();
        (s.x, s.y, s.theta, s.v, s.omega)
    }

    fn __repr__(&self) -> String {
        format!("Plant(t={})", self.plant.time())
    }
}

/// A velocity-driven robot's wheel-speed loop (`robot.drive = "velocity"`,
/// `crates/sim/src/wheel_loop.rs`): the per-wheel PI with anti-windup and the torque limit that
/// `Plant.step_velocity` runs, for a plant of another simulator (`wmr.mujoco`) to run on its
/// motors.
#[pyclass(module = "wmr", name = "WheelLoop")]
struct PyWheelLoop {
    inner: wmr_sim::wheel_loop::WheelLoop,
}

#[pymethods]
impl PyWheelLoop {
    /// The loop of `scenario`'s robot: `[robot.wheel_loop]` (its defaults when absent),
    /// `robot.torque_limit`, `simulation.step` and the robot's half track and wheel radius.
    #[new]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = scenario_arg(py, scenario)?.scenario.resolve();
        Ok(Self { inner: wmr_sim::wheel_loop::WheelLoop::of(&s) })
    }

    /// One step: the wheel torques `(tau_r, tau_l)` (N m) to hold over the next step for the
    /// body-velocity command `(v, omega)` (m/s, rad/s) and the wheels' measured speeds
    /// `(w_r, w_l)` (rad/s).
    fn step(&mut self, command: (f64, f64), wheel_speeds: (f64, f64)) -> (f64, f64) {
        let tau = self.inner.step_wheels([command.0, command.1], [wheel_speeds.0, wheel_speeds.1]);
        (tau[0], tau[1])
    }

    /// The wheel speeds `(w_r, w_l)` (rad/s) of rolling without slip at `(v, omega)` (m/s, rad/s).
    fn wheel_speeds(&self, v: f64, omega: f64) -> (f64, f64) {
        let w = self.inner.wheel_speeds([v, omega]);
        (w[0], w[1])
    }

    /// The integrators back to zero.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The per-wheel torque limit, N m (None: none).
    #[getter]
    fn limit(&self) -> Option<f64> {
        self.inner.limit()
    }

    /// The integrators `(right, left)`, N m.
    #[getter]
    fn integral(&self) -> (f64, f64) {
        (self.inner.integral[0], self.inner.integral[1])
    }

    fn __repr__(&self) -> String {
        format!("WheelLoop(limit={:?})", self.inner.limit())
    }
}

// ---------------------------------------------------------------------------------------------

#[pymodule]
fn _wmr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ScenarioWarning", py.get_type::<ScenarioWarning>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyRunResult>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyPlant>()?;
    m.add_class::<PyWheelLoop>()?;
    m.add("COLUMNS", PyTuple::new(py, COLUMNS)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(laws, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(loads, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_scenario_from_parts, m)?)?;
    external::register(m)?;
    Ok(())
}
