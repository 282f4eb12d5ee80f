//! sim/couple: a controller network driving the plant, step by step.
//!
//! The order within one controller step n (t_n to t_n + h, h the plant's controller step):
//! 1. read: every bound plant output (the state at t_n) is written into its `| in` variable;
//! 2. refresh: the controller's algebraic and direct variables are recomputed with them;
//! 3. write: every `| out` variable is copied to its plant input, held for all physics
//!    substeps of this step;
//! 4. record: the caller sees a consistent row at t_n (plant outputs, commands, controller);
//! 5. the plant steps to t_n + h;
//! 6. the controller takes one RK4 (or Euler) step to t_n + h with the inputs of 1 held.
//! So a reactive command computed from the sensors at t_n acts over [t_n, t_n + h], and a
//! controller state integrates with the sensor values of the step's start. After the last
//! step 1-4 run once more, so a run of N steps records N + 1 rows.

use super::bind::{bind, Bindings};
use crate::diagnostic::Diagnostic;
use crate::integrate::{Engine, Executable, Runner};
use crate::ir::Expr;
use crate::model::network::Network;
use crate::physics::{Plant, PlantError};
use std::sync::Arc;

/// Why a coupled run stopped.
#[derive(Clone, Debug, thiserror::Error)]
pub enum SimError {
    /// The controller does not compile (after its `| in` variables took the plant's values).
    #[error("the controller does not compile ({} error(s))", .0.len())]
    Compile(Vec<Diagnostic>),
    /// The controller's ports do not bind.
    #[error("the controller does not bind to the plant ({} error(s))", .0.len())]
    Bind(Vec<Diagnostic>),
    /// The controller diverged or failed at run time.
    #[error("{}", .0.message)]
    Controller(Diagnostic),
    /// The plant failed.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

impl SimError {
    /// The error as coded diagnostics (a plant error becomes one without a place).
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            SimError::Compile(ds) | SimError::Bind(ds) => ds.clone(),
            SimError::Controller(d) => vec![d.clone()],
            SimError::Plant(e) => vec![e.diagnostic()],
        }
    }

    /// The first diagnostic of [`SimError::diagnostics`].
    pub fn diagnostic(&self) -> Diagnostic {
        self.diagnostics()
            .into_iter()
            .next()
            .unwrap_or_else(|| Diagnostic::error("E600", self.to_string(), crate::source::Span::DUMMY))
    }
}

/// A controller compiled for a plant's ports, reusable for any number of runs on plants with
/// the same ports.
///
/// The `| in` variables' initial values are the plant's outputs at t = 0, which differ from
/// run to run (terrain, model overrides). They are compiled as placeholder constants (NaNs
/// with distinct payloads, so no two share a constant slot) and each run patches them in
/// the program's constant table before it begins: the run computes exactly what a program
/// compiled with those values as constants would.
#[derive(Clone, Debug)]
pub struct Compiled {
    program: Arc<crate::ir::Program>,
    /// Its blocks prepared for the engine, shared by every run (they read constants from
    /// the slots, so they serve any patched constant table).
    exec: Arc<Executable>,
    /// The bindings to the plant's ports.
    pub bindings: Bindings,
    /// Per read binding, per variable: the index of its placeholder in the constant table.
    placeholders: Vec<Vec<usize>>,
    /// The plant's ports it was bound to (name, direction, shape), to check a new plant.
    ports: Vec<(String, bool, usize, usize)>,
}

/// The placeholder constant of the `k`-th `| in` value: a quiet NaN with payload `k + 1`.
fn placeholder(k: usize) -> f64 {
    f64::from_bits(0x7FF8_0000_0000_0000 | (k as u64 + 1))
}

fn port_shapes(ports: &[crate::physics::PortInfo]) -> Vec<(String, bool, usize, usize)> {
    ports.iter().map(|p| (p.name.clone(), p.dir == crate::physics::Direction::Output, p.rows, p.cols)).collect()
}

impl Compiled {
    /// Binds `net` to `ports` and compiles it once, for `engine`.
    pub fn new(net: &Network, ports: &[crate::physics::PortInfo], engine: Engine) -> Result<Compiled, SimError> {
        let bindings = bind(net, ports).map_err(SimError::Bind)?;
        let mut net = net.clone();
        let mut k = 0;
        for b in &bindings.reads {
            for v in &b.vars {
                net.variables[v.0 as usize].expr = Expr::Const(placeholder(k));
                k += 1;
            }
        }
        let program = crate::compile::compile(&net).map_err(SimError::Compile)?;
        let consts = &program.layout.const_values;
        let find = |x: f64| consts.iter().position(|c| c.to_bits() == x.to_bits());
        let mut k = 0;
        let mut placeholders = Vec::new();
        for b in &bindings.reads {
            let mut idx = Vec::new();
            for _ in &b.vars {
                // A value no code reads has no constant; it still gets its value each step.
                idx.push(find(placeholder(k)).unwrap_or(usize::MAX));
                k += 1;
            }
            placeholders.push(idx);
        }
        let exec = Arc::new(Executable::new(&program, engine));
        Ok(Compiled { program: Arc::new(program), exec, bindings, placeholders, ports: port_shapes(ports) })
    }

    /// The blocks as prepared: the engine that runs them, and why the JIT fell back if it did.
    pub fn executable(&self) -> &Arc<Executable> {
        &self.exec
    }

    /// Whether a plant has the ports this controller was compiled for.
    pub fn fits(&self, plant: &Plant) -> bool {
        port_shapes(plant.ports()) == self.ports
    }

    /// The program with the placeholders replaced by the plant's outputs at its current time.
    fn program_for(&self, plant: &Plant) -> Arc<crate::ir::Program> {
        let mut p = (*self.program).clone();
        for (b, idx) in self.bindings.reads.iter().zip(&self.placeholders) {
            for (&i, x) in idx.iter().zip(plant.output(b.id)) {
                if let Some(c) = p.layout.const_values.get_mut(i) {
                    *c = *x;
                }
            }
        }
        Arc::new(p)
    }
}

/// A controller bound to a plant.
pub struct Coupled {
    /// The controller.
    pub runner: Runner,
    /// The plant.
    pub plant: Plant,
    /// Its bindings.
    pub bindings: Bindings,
    buf: Vec<f64>,
}

impl Coupled {
    /// Binds a controller to a plant, compiles it and starts both at t = 0. The `| in`
    /// variables start from the plant's outputs at t = 0 (so initial values may use them,
    /// e.g. `l = "robot.strings.rest"` for a state).
    pub fn new(net: Network, plant: Plant, seed: u64) -> Result<Coupled, SimError> {
        Coupled::with_engine(net, plant, seed, Engine::default())
    }

    /// [`Coupled::new`] on `engine`.
    pub fn with_engine(net: Network, plant: Plant, seed: u64, engine: Engine) -> Result<Coupled, SimError> {
        let compiled = Compiled::new(&net, plant.ports(), engine)?;
        Coupled::start(&compiled, plant, seed)
    }

    /// Starts a compiled controller on a plant (which must have the ports it was compiled
    /// for, see [`Compiled::fits`]) at the plant's time.
    pub fn start(compiled: &Compiled, plant: Plant, seed: u64) -> Result<Coupled, SimError> {
        let program = compiled.program_for(&plant);
        let method = program.method;
        let mut runner = Runner::with_executable(program, method, seed, Arc::clone(&compiled.exec));
        runner.begin(0.0).map_err(SimError::Controller)?;
        let mut c = Coupled { runner, plant, bindings: compiled.bindings.clone(), buf: Vec::new() };
        c.write()?;
        Ok(c)
    }

    /// Step 1: plant outputs into the controller's `| in` variables.
    fn read(&mut self) {
        for b in &self.bindings.reads {
            let values = self.plant.output(b.id);
            for (v, x) in b.vars.iter().zip(values) {
                self.runner.set_value(*v, *x);
            }
        }
    }

    /// Step 3: the controller's `| out` variables into the plant's inputs.
    /// A command that is NaN or infinite stops the run (E605): the plant would ignore a NaN
    /// rest length and clamp an infinite one, so the run would go on silently wrong.
    fn write(&mut self) -> Result<(), SimError> {
        for b in &self.bindings.writes {
            self.buf.clear();
            self.buf.extend(b.vars.iter().map(|v| self.runner.value(*v)));
            if let Some(k) = self.buf.iter().position(|x| !x.is_finite()) {
                return Err(SimError::Controller(bad_command(b, k, self.buf[k], self.plant.time())));
            }
            self.plant.write_input(b.id, &self.buf).map_err(PlantError::from)?;
        }
        Ok(())
    }

    /// Steps 5, 6, then 1-3 of the next step: after it the row at the new time is ready.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.plant.step()?;
        self.controller_step()
    }

    /// [`Coupled::step`], returning the wall time the plant's step took (for benchmarks).
    pub fn step_timed(&mut self) -> Result<std::time::Duration, SimError> {
        let t0 = std::time::Instant::now();
        self.plant.step()?;
        let plant = t0.elapsed();
        self.controller_step()?;
        Ok(plant)
    }

    /// Step 6, then 1-3 of the next step (the plant has already stepped).
    fn controller_step(&mut self) -> Result<(), SimError> {
        self.runner.step(self.plant.dt()).map_err(SimError::Controller)?;
        self.read();
        self.runner.refresh();
        self.write()
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.plant.time()
    }
}

/// E605: element `k` of the command bound by `b` is `x` (not finite) at time `t`.
fn bad_command(b: &super::bind::Binding, k: usize, x: f64, t: f64) -> Diagnostic {
    let element = match b.vars.len() {
        1 => String::new(),
        n if b.cols == 1 || b.cols == n => format!("[{k}]"),
        _ => format!("[{}, {}]", k / b.cols, k % b.cols),
    };
    let value = crate::ir::number::format_number(x);
    Diagnostic::error("E605", format!("the command `robot.{}{element}` is {value} at t = {t:.4} s", b.port), b.span)
        .label(format!("{value} here"))
        .hint(
            "a command must be a finite number; look for a division by zero or an overflow in what it is computed from",
        )
}
