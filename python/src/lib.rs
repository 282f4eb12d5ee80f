//! `tensile._tensile`: the native half of the `tensile` Python package, on the library's
//! session API (`tensile::session`).
//!
//! Owns: the Python-facing types that hold Rust values (`Network`: a loaded and compiled
//! network; `Sim`: a robot run's `SimSpec` with its controller loaded and compiled once;
//! `Stepper`: one live `Session` for step-by-step use), releasing the GIL while anything
//! simulates, and turning `Failed` diagnostics into `tensile.DiagnosticError` values (code,
//! message, file, line, column, the rendered text). Traces leave as `(columns, array)` with
//! the array `(columns, rows)` in C order, a copy of the trace's column-major data (the
//! Python side transposes the view). Everything else (the public classes, defaults,
//! pickling, warnings) is the pure-Python package `python/tensile/`.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use tensile::diagnostic::{render, Diagnostic, Severity};
use tensile::model::network::Network as Net;
use tensile::session::simulate::{method_for, simulate, Range, RunWith};
use tensile::session::{Controller, Failed, Manifest, Outcome, Overlay, Scenario, Session, SimSpec};
use tensile::source::SourceMap;
use tensile::trace::Trace;

/// One diagnostic as a dict: code, severity, message, file, line, column (1-based; None
/// without a place), hint, notes.
fn diagnostic_dict<'py>(py: Python<'py>, map: &SourceMap, d: &Diagnostic) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("code", d.code)?;
    out.set_item("severity", if d.severity == Severity::Error { "error" } else { "warning" })?;
    out.set_item("message", &d.message)?;
    let span = d.span();
    let place = map.file(span.file).filter(|_| !span.is_dummy()).and_then(|f| {
        let (line, col) = map.line_col(span.file, span.start as usize)?;
        Some((f.name.clone(), line, col))
    });
    match place {
        Some((file, line, col)) => {
            out.set_item("file", file)?;
            out.set_item("line", line)?;
            out.set_item("column", col)?;
        }
        None => {
            out.set_item("file", py.None())?;
            out.set_item("line", py.None())?;
            out.set_item("column", py.None())?;
        }
    }
    out.set_item("hint", d.hint.as_deref())?;
    out.set_item("notes", &d.notes)?;
    Ok(out)
}

/// A `tensile.DiagnosticError` value (not raised) for these diagnostics.
fn diagnostic_error<'py>(py: Python<'py>, map: &SourceMap, ds: &[Diagnostic]) -> PyResult<Bound<'py, PyAny>> {
    let list = PyList::empty(py);
    for d in ds {
        list.append(diagnostic_dict(py, map, d)?)?;
    }
    let cls = py.import("tensile._errors")?.getattr("DiagnosticError")?;
    cls.call1((render(map, ds, false), list))
}

/// The error to raise for a `Failed`.
fn failed(py: Python<'_>, f: &Failed) -> PyErr {
    match diagnostic_error(py, &f.sources, &f.diagnostics) {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// Warnings as `(code, rendered text)` pairs.
fn warnings(map: &SourceMap, ds: &[Diagnostic]) -> Vec<(String, String)> {
    ds.iter().map(|d| (d.code.to_string(), render(map, std::slice::from_ref(d), false))).collect()
}

/// `(columns, array)`: the array is `(columns, rows)`, each row of it one column of the trace.
fn trace_out<'py>(py: Python<'py>, t: &Trace) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
    let rows = t.rows();
    let mut flat = Vec::with_capacity(rows * t.columns.len());
    for c in &t.data {
        flat.extend_from_slice(c);
    }
    let arr = PyArray1::from_vec(py, flat).reshape([t.columns.len(), rows])?;
    Ok((t.columns.clone(), arr.into_any()))
}

/// What a network run hands to Python: columns, array, a runtime failure or None.
type NetOut<'py> = (Vec<String>, Bound<'py, PyAny>, Option<Bound<'py, PyAny>>);

/// A loaded and compiled network (`tensile.load`).
#[pyclass(frozen, module = "tensile._tensile")]
struct Network {
    net: Net,
    program: tensile::ir::Program,
    sources: SourceMap,
    warnings: Vec<Diagnostic>,
}

#[pymethods]
impl Network {
    /// Loads and compiles `path` with define overrides and `node.var=value` overrides.
    #[new]
    #[pyo3(signature = (path, defines = Vec::new(), params = Vec::new(), limits = Vec::new()))]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        defines: Vec<(String, String)>,
        params: Vec<String>,
        limits: Vec<String>,
    ) -> PyResult<Network> {
        let mut budgets = tensile::model::Limits::default();
        for l in &limits {
            budgets.set(l).map_err(|why| PyValueError::new_err(format!("limits: {why}")))?;
        }
        let loaded = py.detach(|| -> Result<_, Failed> {
            let mut map = SourceMap::new();
            let mut opts = tensile::session::controller::load_options(&defines, &params).map_err(Failed::usage)?;
            opts.limits = budgets;
            let net = match tensile::model::load_file(&mut map, &tensile::session::data::locate(&path), &opts) {
                Ok(n) => n,
                Err(ds) => return Err(Failed::new(map, ds)),
            };
            let warnings = tensile::session::controller::unused_defines(&net);
            match tensile::compile::compile(&net) {
                Ok(program) => Ok(Network { net, program, sources: map, warnings }),
                Err(ds) => Err(Failed::new(map, ds)),
            }
        });
        loaded.map_err(|f| failed(py, &f))
    }

    /// Runs over `range` (`to`, `from:to` or `from:step:to`, default step 0.001) recording
    /// `monitor` (default: the `| out` variables, else the states); `(columns, array,
    /// error or None)` where the error is a DiagnosticError of a runtime failure (the rows
    /// before it are in the trace).
    #[pyo3(signature = (range, monitor = Vec::new(), integrator = None, seed = 1))]
    #[allow(clippy::result_large_err)] // simulate's error carries the rows before it
    fn run<'py>(
        &self,
        py: Python<'py>,
        range: &str,
        monitor: Vec<String>,
        integrator: Option<String>,
        seed: u64,
    ) -> PyResult<NetOut<'py>> {
        let range = Range::parse(range, 0.001).map_err(PyValueError::new_err)?;
        if let Some(i) = integrator.as_deref().filter(|i| !["rk4", "euler"].contains(i)) {
            return Err(PyValueError::new_err(format!("integrator must be \"rk4\" or \"euler\", got {i:?}")));
        }
        let cols = tensile::session::select::columns(&self.net, &monitor)
            .map_err(|m| PyValueError::new_err(format!("monitor: {m}")))?;
        let method = method_for(&self.net, integrator.as_deref());
        let how = RunWith { method, seed, engine: Default::default(), within: Default::default() };
        let result = py.detach(|| simulate(&self.net, self.program.clone(), how, range, &cols));
        match result {
            Ok(trace) => {
                let (c, a) = trace_out(py, &trace)?;
                Ok((c, a, None))
            }
            Err((d, partial)) => {
                let (c, a) = trace_out(py, &partial)?;
                Ok((c, a, Some(diagnostic_error(py, &self.sources, &[d])?)))
            }
        }
    }

    /// Every variable's path, in id order.
    #[getter]
    fn variables(&self) -> Vec<String> {
        self.net.variables.iter().map(|v| v.path.clone()).collect()
    }

    /// The paths of the state variables.
    #[getter]
    fn states(&self) -> Vec<String> {
        tensile::session::select::states(&self.net).into_iter().map(|v| self.net.var(v).path.clone()).collect()
    }

    /// What `run` records without `monitor`.
    #[getter]
    fn default_monitor(&self) -> Vec<String> {
        tensile::session::select::default_columns(&self.net).into_iter().map(|v| self.net.var(v).path.clone()).collect()
    }

    /// The resolved defines, `(name, value)` sorted by name.
    #[getter]
    fn defines(&self) -> Vec<(String, String)> {
        self.net.defines.clone()
    }

    /// The load's warnings as `(code, rendered text)`.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        warnings(&self.sources, &self.warnings)
    }
}

/// A robot run's spec with its controller loaded (and compiled on the first run), for any
/// number of runs (`tensile.Simulation`).
#[pyclass(frozen, module = "tensile._tensile")]
struct Sim {
    spec: SimSpec,
    controller: Option<Arc<Controller>>,
    warnings: Vec<(String, String)>,
}

/// What a finished run hands to Python: columns, array, summary JSON, manifest JSON,
/// failure (`DiagnosticError` with a `time`) or None.
type RunOut<'py> = (Vec<String>, Bound<'py, PyAny>, String, String, Option<Bound<'py, PyAny>>);

impl Sim {
    /// A session of the spec with `duration`, the trace kept or not, `monitor` added.
    fn session(&self, duration: f64, record: bool, monitor: &[String]) -> Result<Session, Failed> {
        let mut spec = self.spec.clone();
        spec.duration = duration;
        spec.record = if record { tensile::session::Record::default() } else { tensile::session::Record::none() };
        spec.monitor.extend(monitor.iter().cloned());
        match &self.controller {
            Some(c) => Session::with_controller(&spec, c),
            None => Session::new(&spec),
        }
    }
}

/// The outcome of a session for Python (`manifest_duration`: the duration the manifest states).
fn finish<'py>(
    py: Python<'py>,
    session: Session,
    command_line: Vec<String>,
    manifest_duration: Option<f64>,
) -> PyResult<RunOut<'py>> {
    let empty = SourceMap::new();
    let (outcome, manifest, sources) = py
        .detach(|| -> Result<(Outcome, Manifest, SourceMap), String> {
            let mut manifest = Manifest::of(&session.run_info(), command_line).map_err(|e| e.to_string())?;
            if let Some(d) = manifest_duration {
                manifest.duration = d;
            }
            let sources = session.sources().cloned().unwrap_or_default();
            let outcome = session.finish();
            manifest.finished(&outcome);
            Ok((outcome, manifest, sources))
        })
        .map_err(PyValueError::new_err)?;
    let (c, a) = trace_out(py, &outcome.trace)?;
    let failure = match &outcome.failure {
        None => None,
        Some(f) => {
            let map = if matches!(f.error, tensile::sim::couple::SimError::Controller(_)) { &sources } else { &empty };
            let e = diagnostic_error(py, map, &[f.diagnostic()])?;
            e.setattr("time", f.time)?;
            Some(e)
        }
    };
    let summary = tensile::session::output::summary_json(&outcome.summary, outcome.interrupted);
    Ok((c, a, summary, manifest.to_json(), failure))
}

#[pymethods]
impl Sim {
    /// The spec: a scenario's (when `scenario` is given) or `controller`'s (None: the shipped
    /// default; `passive`: none), with the explicit values laid over it; loads the controller
    /// and starts (and drops) one run at t = 0, so that every load, compile and binding
    /// error is raised here.
    #[new]
    #[pyo3(signature = (controller=None, scenario=None, passive=false, model=None, terrain=None, seed=None, duration=None, defines=Vec::new(), params=Vec::new(), monitor=Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        controller: Option<PathBuf>,
        scenario: Option<PathBuf>,
        passive: bool,
        model: Option<PathBuf>,
        terrain: Option<String>,
        seed: Option<u64>,
        duration: Option<f64>,
        defines: Vec<(String, String)>,
        params: Vec<String>,
        monitor: Vec<String>,
    ) -> PyResult<Sim> {
        let made = py.detach(|| -> Result<Sim, Failed> {
            let base = match (&scenario, &controller) {
                (Some(s), _) => Scenario::load(s)?.spec(),
                (None, _) if passive => SimSpec::passive(),
                (None, Some(c)) => SimSpec::controller(c),
                (None, None) => SimSpec::default(),
            };
            let overlay = Overlay {
                passive: passive && scenario.is_some(),
                model,
                terrain,
                seed,
                duration,
                defines,
                params,
                monitor,
                ..Overlay::default()
            };
            let spec = base.overlay(&overlay);
            let controller = match &spec.controller {
                Some(path) => {
                    Some(Arc::new(Controller::load_within(path, &spec.defines, &spec.split_params().1, spec.limits)?))
                }
                None => None,
            };
            let mut sim = Sim { spec, controller, warnings: Vec::new() };
            // A run started and dropped: the values, the model, the plant and the binding are
            // checked (and the controller compiled once, for every later run).
            let probe = sim.session(sim.spec.duration, false, &[])?;
            let empty = SourceMap::new();
            sim.warnings = warnings(probe.sources().unwrap_or(&empty), probe.warnings());
            Ok(sim)
        });
        made.map_err(|f| failed(py, &f))
    }

    /// One run of `duration` s (None: the spec's) from t = 0, the GIL released.
    #[pyo3(signature = (duration=None, record=true, monitor=Vec::new(), command_line=Vec::new()))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        duration: Option<f64>,
        record: bool,
        monitor: Vec<String>,
        command_line: Vec<String>,
    ) -> PyResult<RunOut<'py>> {
        let duration = duration.unwrap_or(self.spec.duration);
        let session = py
            .detach(|| {
                let mut s = self.session(duration, record, &monitor)?;
                s.run();
                Ok::<_, Failed>(s)
            })
            .map_err(|f| failed(py, &f))?;
        finish(py, session, command_line, None)
    }

    /// A live session for step-by-step use.
    #[pyo3(signature = (record=true, monitor=Vec::new()))]
    fn start(&self, py: Python<'_>, record: bool, monitor: Vec<String>) -> PyResult<Stepper> {
        let session = py.detach(|| self.session(self.spec.duration, record, &monitor)).map_err(|f| failed(py, &f))?;
        Ok(Stepper { session: Mutex::new(Some(session)) })
    }

    /// The spec's duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.spec.duration
    }

    /// The controller file (None for the passive robot).
    #[getter]
    fn controller(&self) -> Option<String> {
        self.spec.controller.as_deref().map(text)
    }

    /// The spec as a dict (what runs: controller, model, terrain, seed, duration, defines,
    /// params, monitor, scenario).
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.spec;
        let d = PyDict::new(py);
        d.set_item("controller", s.controller.as_deref().map(text))?;
        d.set_item("model", text(&s.model))?;
        d.set_item("terrain", s.terrain.clone())?;
        d.set_item("seed", s.seed)?;
        d.set_item("duration", s.duration)?;
        d.set_item("defines", s.defines.clone())?;
        d.set_item("params", s.params.clone())?;
        d.set_item("monitor", s.monitor.clone())?;
        d.set_item("scenario", s.scenario.as_deref().map(text))?;
        Ok(d)
    }

    /// The load's and start's warnings as `(code, rendered text)`.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        self.warnings.clone()
    }
}

/// A path as text.
fn text(p: &std::path::Path) -> String {
    p.to_string_lossy().into_owned()
}

/// One live robot run, stepped from Python.
#[pyclass(frozen, module = "tensile._tensile")]
struct Stepper {
    session: Mutex<Option<Session>>,
}

impl Stepper {
    fn with<T>(&self, f: impl FnOnce(&mut Session) -> T) -> PyResult<T> {
        let mut guard = self.session.lock().unwrap_or_else(|e| e.into_inner());
        match guard.as_mut() {
            Some(s) => Ok(f(s)),
            None => Err(PyValueError::new_err("this run is finished")),
        }
    }
}

#[pymethods]
impl Stepper {
    /// `n` controller steps, the GIL released; a failure (DiagnosticError with `time`) or None.
    #[pyo3(signature = (n=1))]
    fn step<'py>(&self, py: Python<'py>, n: usize) -> PyResult<Option<Bound<'py, PyAny>>> {
        let failure = py.detach(|| {
            self.with(|s| {
                for _ in 0..n {
                    if let Err(f) = s.step() {
                        let map = s.sources().cloned().unwrap_or_default();
                        return Some((f, map));
                    }
                }
                None
            })
        })?;
        match failure {
            None => Ok(None),
            Some((f, map)) => {
                let map = if matches!(f.error, tensile::sim::couple::SimError::Controller(_)) {
                    map
                } else {
                    SourceMap::new()
                };
                let e = diagnostic_error(py, &map, &[f.diagnostic()])?;
                e.setattr("time", f.time)?;
                Ok(Some(e))
            }
        }
    }

    /// A controller variable or a plant output column, or None.
    fn value(&self, name: &str) -> PyResult<Option<f64>> {
        self.with(|s| s.value(name))
    }

    /// Sets a controller variable between steps; False when there is none of that name.
    fn set_value(&self, name: &str, value: f64) -> PyResult<bool> {
        self.with(|s| s.set_value(name, value))
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        self.with(|s| s.time())
    }

    /// The controller step, s.
    #[getter]
    fn dt(&self) -> PyResult<f64> {
        self.with(|s| s.dt())
    }

    /// The recorded column names.
    #[getter]
    fn columns(&self) -> PyResult<Vec<String>> {
        self.with(|s| s.trace().columns.clone())
    }

    /// Ends the run; the same tuple as `Sim.run` (the manifest's duration: the time reached).
    #[pyo3(signature = (command_line=Vec::new()))]
    fn finish<'py>(&self, py: Python<'py>, command_line: Vec<String>) -> PyResult<RunOut<'py>> {
        let session = self.session.lock().unwrap_or_else(|e| e.into_inner()).take();
        let Some(session) = session else { return Err(PyValueError::new_err("this run is finished")) };
        let t = session.time();
        finish(py, session, command_line, Some(t))
    }
}

/// The native module.
#[pymodule]
fn _tensile(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Network>()?;
    m.add_class::<Sim>()?;
    m.add_class::<Stepper>()?;
    m.add("GIT_REVISION", tensile::session::manifest::GIT_REVISION)?;
    m.add("MAX_DURATION", tensile::session::spec::MAX_DURATION)?;
    Ok(())
}
