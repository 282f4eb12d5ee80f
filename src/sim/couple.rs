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
use crate::integrate::Runner;
use crate::ir::Expr;
use crate::model::network::Network;
use crate::physics::{Plant, PlantError};
use std::sync::Arc;

/// Why a coupled run stopped.
#[derive(Debug, thiserror::Error)]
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
    pub fn new(mut net: Network, plant: Plant, seed: u64) -> Result<Coupled, SimError> {
        let bindings = bind(&net, plant.ports()).map_err(SimError::Bind)?;
        for b in &bindings.reads {
            for (v, x) in b.vars.iter().zip(plant.output(b.id)) {
                net.variables[v.0 as usize].expr = Expr::Const(*x);
            }
        }
        let program = crate::compile::compile(&net).map_err(SimError::Compile)?;
        let mut runner = Runner::new(Arc::new(program), net.method, seed);
        runner.begin(0.0).map_err(SimError::Controller)?;
        let mut c = Coupled { runner, plant, bindings, buf: Vec::new() };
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
    fn write(&mut self) -> Result<(), SimError> {
        for b in &self.bindings.writes {
            self.buf.clear();
            self.buf.extend(b.vars.iter().map(|v| self.runner.value(*v)));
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
