//! session/run: [`Session`], one robot run as a value: made from a [`SimSpec`], stepped,
//! queried, finished into an [`Outcome`].
//!
//! Owns: loading the model with the spec's overrides and terrain, starting the plant alone
//! (the passive robot) or with a [`Controller`] (compiled once per controller and plant
//! ports, see `sim::couple::Compiled`), the recorded columns, the run's figures, and the
//! failure that ends a run early (the rows up to it are kept).
//!
//! Columns of a controller run: `time`, centre of mass, payload, per-string rest length and
//! tension, node positions, the controller's commands (every variable bound to a plant
//! input), then the spec's `monitor` selection. Of a passive run: `time` then every output
//! port that is not a view of another. Rows: one at t = 0 and one after every step.

use super::manifest::{Params, RunInfo};
use super::record::{Record, Rows, Stream};
use super::{Controller, Failed, SimSpec};
use crate::diagnostic::Diagnostic;
use crate::model::network::VarId;
use crate::physics::{self, Direction, ModelFile, Plant, PortId};
use crate::sim::couple::{Compiled, Coupled, SimError};
use crate::sim::summary::{Summary, Tracker};
use crate::sim::RunSummary;
use crate::source::SourceMap;
use crate::trace::Trace;
use std::sync::Arc;

/// Why a run stopped early, and when.
#[derive(Clone, Debug)]
pub struct Failure {
    /// Simulated time of the failure, s.
    pub time: f64,
    /// What failed.
    pub error: SimError,
}

impl Failure {
    /// The failure as a coded diagnostic.
    pub fn diagnostic(&self) -> Diagnostic {
        self.error.diagnostic()
    }
}

/// What a finished run gives.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The rows recorded (empty when the spec records no trace).
    pub trace: Trace,
    /// The run's figures.
    pub summary: Summary,
    /// Why it stopped early, if it did.
    pub failure: Option<Failure>,
    /// Steps, time, start and end of the centre of mass, last body speed.
    pub end: RunSummary,
    /// The horizontal extent of the centre of mass over every step: [x min, x max, z min,
    /// z max] (zeros when it was never finite).
    pub com_extent: [f64; 4],
    /// Why a streamed trace could not be written whole (see [`Session::stream_to`]).
    pub trace_error: Option<String>,
    /// The simulated time at which a stop flag ended the run (see [`Session::stop_when`]).
    pub interrupted: Option<f64>,
}

enum Engine {
    Passive(Plant),
    Coupled(Box<Coupled>),
}

impl Engine {
    fn plant(&self) -> &Plant {
        match self {
            Engine::Passive(p) => p,
            Engine::Coupled(c) => &c.plant,
        }
    }
}

/// What one row holds.
struct Recorder {
    ports: Vec<PortId>,
    vars: Vec<VarId>,
    /// Passive runs: the first `n` plant outputs.
    passive: Option<usize>,
    row: Vec<f64>,
    /// A row every this many steps.
    every: usize,
}

/// One robot run.
pub struct Session {
    spec: SimSpec,
    model: ModelFile,
    controller: Option<Arc<Controller>>,
    engine: Engine,
    recorder: Recorder,
    trace: Trace,
    record: bool,
    rows: Rows,
    /// The step of the last row recorded.
    recorded: Option<usize>,
    tracker: Tracker,
    steps: usize,
    taken: usize,
    com_start: [f64; 3],
    failure: Option<Failure>,
    warnings: Vec<Diagnostic>,
    model_params: Vec<String>,
    controller_params: Vec<String>,
    /// Set from outside (a signal handler) to stop [`Session::run_with`] after the current step.
    stop: Option<Arc<std::sync::atomic::AtomicBool>>,
    /// The simulated time at which the stop flag ended the run.
    interrupted: Option<f64>,
}

/// Loads the spec's model with its model overrides, seed and terrain.
pub fn load_model(spec: &SimSpec, model_params: &[String]) -> Result<ModelFile, Failed> {
    let mut params = model_params.to_vec();
    if let Some(seed) = spec.seed {
        params.push(format!("terrain.random.seed={seed}"));
    }
    let mut map = SourceMap::new();
    let path = super::data::locate(&spec.model);
    physics::load_model(&mut map, &path, &params, spec.terrain.as_deref()).map_err(|d| Failed::new(map, d.0))
}

impl Session {
    /// Loads everything the spec names and starts the run at t = 0 (the first row recorded).
    pub fn new(spec: &SimSpec) -> Result<Session, Failed> {
        let split = spec.split_params();
        let controller = match &spec.controller {
            Some(path) => Some(Arc::new(Controller::load_within(path, &spec.defines, &split.1, spec.limits)?)),
            None => None,
        };
        Session::start(spec, controller, split)
    }

    /// A run of an already loaded controller. Its defines and variable overrides are the
    /// ones it was loaded with: a spec whose `defines` or controller `params` differ fails
    /// (E714) rather than run without them (load a [`Controller`] with them instead). The
    /// first run on a plant compiles the controller; later ones on plants with the same ports
    /// reuse that program.
    pub fn with_controller(spec: &SimSpec, controller: &Arc<Controller>) -> Result<Session, Failed> {
        let split = spec.split_params();
        let params = &split.1;
        if spec.defines != controller.define_overrides || *params != controller.params {
            return Err(Failed::message(
                "E714",
                format!(
                    "the spec's controller overrides (defines {:?}, params {:?}) differ from those `{}` was loaded with (defines {:?}, params {:?})",
                    spec.defines,
                    params,
                    controller.file_name(),
                    controller.define_overrides,
                    controller.params
                ),
            ));
        }
        Session::start(spec, Some(Arc::clone(controller)), split)
    }

    /// Starts a run with the `-p` overrides already split into (model, controller).
    fn start(
        spec: &SimSpec,
        controller: Option<Arc<Controller>>,
        (model_params, controller_params): (Vec<String>, Vec<String>),
    ) -> Result<Session, Failed> {
        if !spec.duration_ok() {
            let max = super::spec::MAX_DURATION;
            return Err(Failed::usage(Diagnostic::error(
                "E710",
                format!("--duration must be between 0 and {max} s, got {}", spec.duration),
                crate::source::Span::DUMMY,
            )));
        }
        if controller.is_none() && !controller_params.is_empty() {
            let keys = controller_params.join(", ");
            return Err(Failed::message("E711", format!("unknown model key(s) for the passive robot: {keys}")));
        }
        let model = load_model(spec, &model_params)?;
        if let Some(c) = controller.as_ref().filter(|_| spec.check_requires) {
            c.check_requires(&model)?;
        }
        let plant = Plant::new(&model).map_err(|e| Failed::new(SourceMap::new(), vec![e.diagnostic()]))?;
        let mut warnings = Vec::new();
        let (engine, mut recorder) = match &controller {
            None => passive(plant, &spec.record),
            Some(c) => {
                warnings.extend(c.warnings.iter().cloned());
                coupled(c, plant, spec, &mut warnings)?
            }
        };
        let tracker = Tracker::new(engine.plant()).map_err(|e| Failed::message("E521", e.to_string()))?;
        let com_start = com(engine.plant());
        let steps = (spec.duration / engine.plant().dt()).round().max(0.0) as usize;
        recorder.every = spec.record.every.max(1) as usize;
        let columns = match spec.record.any() {
            true => columns(engine.plant(), &recorder, controller.as_deref()),
            false => Vec::new(),
        };
        let mut s = Session {
            spec: spec.clone(),
            model,
            controller,
            engine,
            recorder,
            trace: Trace::new(columns),
            record: spec.record.any(),
            rows: Rows::Keep,
            recorded: None,
            tracker,
            steps,
            taken: 0,
            com_start,
            failure: None,
            warnings,
            model_params,
            controller_params,
            stop: None,
            interrupted: None,
        };
        s.observe();
        Ok(s)
    }

    /// One controller step (plant and controller). After a failure every further step returns it.
    pub fn step(&mut self) -> Result<(), Failure> {
        if let Some(f) = &self.failure {
            return Err(f.clone());
        }
        let result = match &mut self.engine {
            Engine::Passive(p) => p.step().map_err(SimError::from),
            Engine::Coupled(c) => c.step(),
        };
        if let Err(error) = result {
            let f = Failure { time: self.time(), error };
            self.failure = Some(f.clone());
            return Err(f);
        }
        self.taken += 1;
        self.observe();
        Ok(())
    }

    /// Steps for `t` simulated seconds (rounded to whole steps), stopping at a failure.
    pub fn run_for(&mut self, t: f64) -> Result<(), Failure> {
        let n = (t / self.dt()).round().max(0.0) as usize;
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Steps to the spec's duration, calling `each(steps taken, steps in all)` after every
    /// step (e.g. for a progress display); stops at a failure (see [`Session::failure`]).
    /// Stops early, at the end of a step, once the stop flag (see [`Session::stop_when`]) is set.
    pub fn run_with(&mut self, mut each: impl FnMut(usize, usize)) {
        use std::sync::atomic::Ordering;
        while self.taken < self.steps {
            if self.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)) {
                self.interrupted = Some(self.time());
                return;
            }
            if self.step().is_err() {
                return;
            }
            each(self.taken, self.steps);
        }
    }

    /// From now on [`Session::run_with`] (and [`Session::run`]) stop after the step during
    /// which `flag` becomes true, and the outcome says so ([`Outcome::interrupted`]): what a
    /// signal handler sets so an interrupted run keeps what it computed.
    pub fn stop_when(&mut self, flag: Arc<std::sync::atomic::AtomicBool>) {
        self.stop = Some(flag);
    }

    /// Steps to the spec's duration (stops at a failure).
    pub fn run(&mut self) {
        self.run_with(|_, _| {});
    }

    /// Whether the run reached the spec's duration or stopped at a failure.
    pub fn is_done(&self) -> bool {
        self.failure.is_some() || self.taken >= self.steps
    }

    /// Sets a controller variable (by path; a matrix element is `path[r,c]`) between steps,
    /// as a host write: a state or `once` variable keeps the value until the integrator
    /// changes it; a `| in` variable until the next step reads the plant into it; an
    /// algebraic variable keeps it only when it depends on nothing that changes (a
    /// parameter), else the next step recomputes it. Values computed from it
    /// at the start (initial states) are not recomputed. Returns false when there is no such
    /// variable (or no controller).
    pub fn set_value(&mut self, name: &str, value: f64) -> bool {
        let v = self.var(name);
        let (Some(v), Engine::Coupled(run)) = (v, &mut self.engine) else { return false };
        run.runner.set_value(v, value);
        true
    }

    /// The controller variable at `path`.
    fn var(&self, path: &str) -> Option<VarId> {
        let c = self.controller.as_deref()?;
        c.network.variables.iter().position(|v| v.path == path).map(|i| VarId(i as u32))
    }

    /// The current value of a controller variable (by its path, e.g. `reactive.w`; a matrix
    /// element is `path[r,c]`) or of a plant output column (e.g. `com.x`, `string3.tension`),
    /// looked up by name on each call.
    pub fn value(&self, name: &str) -> Option<f64> {
        if let (Some(v), Engine::Coupled(run)) = (self.var(name), &self.engine) {
            return Some(run.runner.value(v));
        }
        let plant = self.engine.plant();
        plant.ports().iter().filter(|p| p.dir == Direction::Output).find_map(|p| {
            let k = p.columns.iter().position(|c| c == name)?;
            Some(plant.output(p.id())[k])
        })
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.engine.plant().time()
    }

    /// The controller step, s.
    pub fn dt(&self) -> f64 {
        self.engine.plant().dt()
    }

    /// Steps taken, and the steps of the spec's duration.
    pub fn progress(&self) -> (usize, usize) {
        (self.taken, self.steps)
    }

    /// The failure that stopped the run, if any.
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// Warnings of the load and start (unused defines, a controller that drives nothing).
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.warnings
    }

    /// The spec the run was made from.
    pub fn spec(&self) -> &SimSpec {
        &self.spec
    }

    /// The loaded model (overrides and terrain applied).
    pub fn model(&self) -> &ModelFile {
        &self.model
    }

    /// The controller, when there is one.
    pub fn controller(&self) -> Option<&Controller> {
        self.controller.as_deref()
    }

    /// The `-p` overrides as split: (model, controller).
    pub fn params(&self) -> (&[String], &[String]) {
        (&self.model_params, &self.controller_params)
    }

    /// The sources of the controller, to render its diagnostics (empty for the passive robot).
    pub fn sources(&self) -> Option<&SourceMap> {
        self.controller.as_deref().map(|c| &c.sources)
    }

    /// What the run was made from, for its manifest.
    pub fn run_info(&self) -> RunInfo<'_> {
        let c = self.controller.as_deref();
        RunInfo {
            model_path: &self.spec.model,
            model: &self.model,
            controller_files: c.map_or(&[], |c| c.files.as_slice()),
            scenario: self.spec.scenario.as_deref(),
            defines: c.map_or(&[], |c| c.defines()),
            params: Params {
                model: self.model_params.clone(),
                controller: c.map_or_else(|| self.controller_params.clone(), |c| c.params.clone()),
            },
            seed: if c.is_some() { Some(self.spec.controller_seed()) } else { self.spec.seed },
            duration: self.spec.duration,
        }
    }

    /// What ran, for titles: the controller's file name (after the scenario's name when
    /// there is one), or `passive robot`.
    pub fn title(&self) -> String {
        let Some(c) = self.controller.as_deref() else { return "passive robot".into() };
        match self.spec.scenario.as_ref().and_then(|p| p.file_stem()) {
            Some(stem) => format!("{} ({})", stem.to_string_lossy(), c.file_name()),
            None => c.file_name(),
        }
    }

    /// The rows recorded so far (none once they stream, see [`Session::stream_to`]).
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// From now on writes the recorded rows as CSV to `out` while the run goes (the header
    /// and the rows recorded so far first) instead of keeping them: the trace then costs one
    /// buffer of memory whatever the duration, and [`Outcome::trace`] has the columns but no
    /// rows. A write error stops the writing, not the run ([`Outcome::trace_error`]).
    pub fn stream_to(&mut self, out: Box<dyn std::io::Write + Send>) {
        if self.record {
            self.rows = Rows::Stream(Stream::start(out, &self.trace));
            self.trace = Trace::new(self.trace.columns.clone());
        }
    }

    /// Ends the run: the trace, the figures and the failure, if any.
    pub fn finish(mut self) -> Outcome {
        if self.record && self.recorded != Some(self.taken) {
            self.record_row();
        }
        let trace_error = match &mut self.rows {
            Rows::Stream(s) => {
                s.finish();
                s.error.take()
            }
            Rows::Keep => None,
        };
        let plant = self.engine.plant();
        let speed = plant.bind("bodies.max_speed", Direction::Output).map(|id| plant.output(id)[0]);
        let end = RunSummary {
            steps: self.taken,
            time: plant.time(),
            com_start: self.com_start,
            com_end: com(plant),
            max_speed_end: speed.unwrap_or(f64::NAN),
        };
        let com_extent = self.tracker.com_extent();
        let summary = self.tracker.summary(plant);
        let interrupted = self.interrupted;
        Outcome { summary, trace: self.trace, failure: self.failure, end, com_extent, trace_error, interrupted }
    }

    fn observe(&mut self) {
        if self.record && self.taken % self.recorder.every == 0 {
            self.record_row();
        }
        self.tracker.observe(self.engine.plant());
    }

    fn record_row(&mut self) {
        let r = &mut self.recorder;
        r.row.clear();
        let plant = self.engine.plant();
        match r.passive {
            Some(n) => r.row.extend_from_slice(&plant.outputs()[..n]),
            None => {
                r.row.push(plant.time());
                for id in &r.ports {
                    r.row.extend_from_slice(plant.output(*id));
                }
            }
        }
        if let Engine::Coupled(c) = &self.engine {
            r.row.extend(r.vars.iter().map(|v| c.runner.value(*v)));
        }
        match &mut self.rows {
            Rows::Keep => self.trace.push(&r.row),
            Rows::Stream(s) => s.push(&r.row),
        }
        self.recorded = Some(self.taken);
    }
}

fn com(plant: &Plant) -> [f64; 3] {
    plant.bind("com.pos", Direction::Output).map_or([f64::NAN; 3], |id| {
        let v = plant.output(id);
        [v[0], v[1], v[2]]
    })
}

fn passive(plant: Plant, record: &Record) -> (Engine, Recorder) {
    let n = crate::sim::trace_columns(&plant).len();
    let ports = if record.passive_rows() { Vec::new() } else { recorded_ports(&plant, record) };
    let passive = record.passive_rows().then_some(n);
    (Engine::Passive(plant), Recorder { ports, vars: Vec::new(), passive, row: Vec::new(), every: 1 })
}

/// The output ports a recording takes, bound (view ports left out).
fn recorded_ports(plant: &Plant, record: &Record) -> Vec<PortId> {
    let names: Vec<&str> = plant
        .ports()
        .iter()
        .filter(|p| p.dir == Direction::Output && p.alias_of.is_none())
        .map(|p| p.name.as_str())
        .collect();
    record.ports(&names).into_iter().filter_map(|n| plant.bind(n, Direction::Output).ok()).collect()
}

fn coupled(
    c: &Controller,
    plant: Plant,
    spec: &SimSpec,
    warnings: &mut Vec<Diagnostic>,
) -> Result<(Engine, Recorder), Failed> {
    let fail = |ds: Vec<Diagnostic>| Failed::new(c.sources.clone(), ds);
    // With no `-m`, the default columns are the commands: recorded only when asked for.
    let monitored = match spec.monitor.is_empty() && !spec.record.commands() {
        true => Ok(Vec::new()),
        false => super::select::columns(&c.network, &spec.monitor),
    };
    let monitored = monitored
        .map_err(|m| Failed::usage(Diagnostic::error("E712", format!("-m: {m}"), crate::source::Span::DUMMY)))?;
    let compiled = compiled_for(c, &plant, spec.engine).map_err(|e| fail(e.diagnostics()))?;
    let run = Coupled::start(&compiled, plant, spec.controller_seed()).map_err(|e| fail(e.diagnostics()))?;
    if run.bindings.writes.is_empty() {
        warnings.push(super::warning(
            "W601",
            format!(
                "`{}` drives no plant input (no `robot.*` variable marked `| out`): the robot stays passive",
                c.path.display()
            ),
        ));
    }
    let ports = recorded_ports(&run.plant, &spec.record);
    let mut commands: Vec<VarId> = run.bindings.writes.iter().flat_map(|b| b.vars.iter().copied()).collect();
    if !spec.record.commands() {
        commands.clear();
    }
    let extra = monitored.into_iter().filter(|v| !commands.contains(v));
    let vars = commands.iter().copied().chain(extra).collect();
    Ok((Engine::Coupled(Box::new(run)), Recorder { ports, vars, passive: None, row: Vec::new(), every: 1 }))
}

/// The controller compiled for the plant's ports and the engine: the cached program when
/// both match.
fn compiled_for(c: &Controller, plant: &Plant, engine: crate::integrate::Engine) -> Result<Compiled, SimError> {
    let mut cache = c.compiled.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(hit) = cache.as_ref().filter(|k| k.fits(plant) && k.executable().requested() == engine) {
        return Ok(hit.clone());
    }
    let fresh = Compiled::new(&c.network, plant.ports(), engine)?;
    *cache = Some(fresh.clone());
    Ok(fresh)
}

/// The column names: a passive run's output ports (`time` first), or time, the recorded
/// ports' columns and the variables.
fn columns(plant: &Plant, r: &Recorder, controller: Option<&Controller>) -> Vec<String> {
    let mut out = Vec::new();
    match r.passive {
        Some(_) => out.extend(crate::sim::trace_columns(plant)),
        None => {
            out.push("time".to_string());
            for id in &r.ports {
                let info = plant.ports().iter().find(|p| p.dir == Direction::Output && p.id() == *id);
                out.extend(info.into_iter().flat_map(|p| p.columns.iter().cloned()));
            }
        }
    }
    if let Some(c) = controller {
        out.extend(r.vars.iter().map(|v| c.network.var(*v).path.clone()));
    }
    out
}
