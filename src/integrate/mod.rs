//! integrate: runs a compiled [`Program`] in time with fixed-step RK4 or Euler.
//!
//! Owns: the slot array and integrator scratch ([`Runner`]), the stage schedule of `t` and
//! `dt` (reference 3.4, 3.5), time as `t_n = t_base + n·h` counted by integer steps (no drift),
//! the random draws (ChaCha8, made at begin and after every step), discrete states
//! ([`rk`]), constraint projections (run by the blocks), `delayed` histories and file inputs
//! ([`history`]), state machines and events ([`events`]), and the runtime errors ([`error`]:
//! E401 non-finite state, E402/E403 matrix operations). Nothing is allocated per step
//! (nalgebra's `pinv`/`qr` excepted, see `vm::linalg`).
//!
//! Semantics per step from `t_n` with step `h`:
//! - Delays are set for the step (`history`); file inputs hold their `t_n` sample.
//! - RK4: stage 1 `t = t_n, dt = h`; stages 2, 3 `t = t_n + h/2, dt = h/2`; stage 4
//!   `t = t_n + h, dt = h`; `y = y0 + h/6·(k1 + 2k2 + 2k3 + k4)`.
//! - Euler: `t = t_n, dt = h`; `y = y0 + h·k1`.
//! - Every stage reads the states through their constraints (the stage block projects the
//!   states it needs in place), so `y0` is the projected state.
//! - Discrete states: `x += Σ actions` evaluated at stage 1 (not scaled by `h`).
//! - Then `t = t_{n+1}, dt = h`, new draws, file inputs sampled at `t_{n+1}`, and the post
//!   block re-evaluates every algebraic and direct variable and projects every constrained
//!   state, so values read after a step are consistent. Then events (`events`), then the
//!   delays record.
//!
//! The post block also computes the derivative sums at the new state; when the next step
//! starts at the same `t` and `dt` and nothing was written in between, they are reused as
//! stage 1 (they are bit-identical to what stage 1 would compute).

pub mod error;
mod events;
mod history;
mod rk;

use crate::compile::error::malformed;
use crate::diagnostic::Diagnostic;
use crate::ir::program::{Program, DT_SLOT, T_SLOT};
use crate::ir::{BlockOp, Method, VarId};
use crate::vm;
use crate::vm::linalg::{MatError, MatScratch};

pub use crate::vm::{Engine, Executable};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::sync::Arc;

/// Codyn's `minimum-timestep`: a step is not shortened below it.
const MIN_STEP: f64 = 1e-9;
/// Shortenings of one step at most (each takes the linear estimate of the crossing; Codyn
/// has no bound, and a stale reference can take it a few hundred).
const MAX_SHORTENINGS: usize = 10_000;

#[derive(Clone, Copy)]
enum Block {
    Init,
    Stage,
    Post,
    Probe,
}

/// A running simulation of one program.
pub struct Runner {
    program: Arc<Program>,
    method: Method,
    seed: u64,
    rng: ChaCha8Rng,
    slots: Vec<f64>,
    scratch: rk::Scratch,
    t: f64,
    h: f64,
    base_t: f64,
    base_n: u64,
    steps: u64,
    /// `(t, dt)` bits at which the derivative slots are valid for the current state.
    cache: Option<(u64, u64)>,
    begun: bool,
    /// Whether the program passed `vm::check` against `slots` (blocks run only then).
    valid: bool,
    /// Every block, prepared for the engine (shared by the runs of one compiled program).
    exec: Arc<Executable>,
    mat_scratch: Vec<MatScratch>,
    failed: Option<Diagnostic>,
    terminated: bool,
    machine: Vec<u32>,
    /// Per event: condition and distance after the last step (or firing).
    ev_ref: Vec<(bool, f64)>,
    /// Each event's comparisons' truths after the previous check (Codyn's "previous").
    leaf_ref: Vec<Vec<bool>>,
    /// Per event: fires now.
    ev_fire: Vec<bool>,
    /// The states at the start of the interval being integrated (events only).
    y_save: Vec<f64>,
    /// Codyn's `within`: a step whose event crossing lies inside it is redone shorter
    /// (see [`Runner::set_shorten_steps`]).
    shorten: bool,
    /// A shortened step was taken since `begin` (times are off the grid).
    off_grid: bool,
    rings: Vec<history::Ring>,
}

/// Whether every gate and event names an existing machine (and existing states).
fn machines_ok(p: &Program) -> bool {
    let n_states = |m: u32| p.machines.get(m as usize).map(|x| x.states.len());
    let ok = |m: u32, s: &[u32]| n_states(m).is_some_and(|n| s.iter().all(|&x| (x as usize) < n));
    let initial = p.machines.iter().all(|m| (m.initial as usize) < m.states.len());
    let to = |e: &crate::ir::program::EventCode| match e.to {
        crate::ir::EventTarget::State(s) => ok(e.machine, &[s]),
        _ => ok(e.machine, &[]),
    };
    initial
        && p.gates.iter().all(|g| ok(g.machine, &g.states))
        && p.events.iter().all(|e| to(e) && ok(e.machine, e.from.as_deref().unwrap_or(&[])))
}

impl Runner {
    /// A runner for `program` with an explicit method (pass `program.method` for the
    /// network's own choice, or use [`Runner::with_network_method`]) and the seed of its
    /// random draws, on the default engine. A program whose slots do not fit (a compiler
    /// bug) makes `begin` fail.
    pub fn new(program: Arc<Program>, method: Method, seed: u64) -> Runner {
        Runner::with_engine(program, method, seed, Engine::default())
    }

    /// [`Runner::new`] on `engine` (the interpreter when the JIT is not available, see
    /// [`Runner::executable`]).
    pub fn with_engine(program: Arc<Program>, method: Method, seed: u64, engine: Engine) -> Runner {
        Runner::build(program, method, seed, Err(engine))
    }

    /// [`Runner::new`] with blocks already prepared (for any constant table of the same
    /// program, so runs share one compilation); prepared anew with the same engine when
    /// they are not `program`'s.
    pub fn with_executable(program: Arc<Program>, method: Method, seed: u64, exec: Arc<Executable>) -> Runner {
        Runner::build(program, method, seed, Ok(exec))
    }

    /// A runner on prepared blocks, or on blocks prepared here for an engine.
    fn build(program: Arc<Program>, method: Method, seed: u64, exec: Result<Arc<Executable>, Engine>) -> Runner {
        let l = &program.layout;
        let n = l.n_slots as usize;
        let failed = vm::check(&program)
            .err()
            .map(|e| malformed(format!("compiled program is inconsistent: {e}"), crate::source::Span::DUMMY));
        let nd = l.n_discrete.min(l.n_states) as usize;
        let scratch = rk::Scratch::new(l.n_states as usize - nd, nd);
        // Allocation order: slots, then the code (the memory layout measurably affects the
        // interpreter's speed).
        let slots = vec![0.0; n];
        let exec = match exec {
            Ok(e) if e.fits(&program) => e,
            Ok(e) => Arc::new(Executable::new(&program, e.requested())),
            Err(engine) => Arc::new(Executable::new(&program, engine)),
        };
        let ne = program.events.len();
        Runner {
            method,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            slots,
            scratch,
            t: 0.0,
            h: 0.0,
            base_t: 0.0,
            base_n: 0,
            steps: 0,
            cache: None,
            begun: false,
            valid: failed.is_none() && l.n_discrete <= l.n_states && machines_ok(&program),
            exec,
            mat_scratch: program.mats.iter().map(MatScratch::new).collect(),
            failed,
            terminated: false,
            machine: program.machines.iter().map(|m| m.initial).collect(),
            ev_ref: vec![(false, 0.0); ne],
            leaf_ref: program.events.iter().map(|e| vec![false; e.logic.len()]).collect(),
            ev_fire: vec![false; ne],
            y_save: vec![0.0; l.n_states as usize],
            shorten: false,
            off_grid: false,
            rings: vec![history::Ring::default(); program.delays.len()],
            program,
        }
    }

    /// A runner using the method the network declared.
    pub fn with_network_method(program: Arc<Program>, seed: u64) -> Runner {
        let m = program.method;
        Runner::new(program, m, seed)
    }

    /// Evaluates the initial values (with fresh draws from the seed, the machines in their
    /// initial states, file inputs at `t0`, delays at their `initial`), sets `t = t0`,
    /// `dt = 0`.
    pub fn begin(&mut self, t0: f64) -> Result<(), Diagnostic> {
        if !self.valid {
            return Err(self
                .failed
                .clone()
                .unwrap_or_else(|| malformed("invalid program".into(), crate::source::Span::DUMMY)));
        }
        (self.failed, self.terminated) = (None, false);
        self.slots.iter_mut().for_each(|s| *s = 0.0);
        let l = &self.program.layout;
        let c = l.consts as usize;
        self.slots[c..c + l.const_values.len()].copy_from_slice(&l.const_values);
        self.slots[T_SLOT as usize] = t0;
        self.slots[DT_SLOT as usize] = 0.0;
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.draw();
        for (m, info) in self.machine.iter_mut().zip(&self.program.machines) {
            *m = info.initial;
        }
        self.set_gates();
        self.t = t0;
        self.sample_inputs();
        self.exec(Block::Init);
        self.exec(Block::Probe);
        self.store_refs();
        for (r, d) in self.rings.iter_mut().zip(&self.program.delays) {
            r.reset(self.slots[d.value as usize], t0, self.slots[d.record as usize]);
        }
        (self.t, self.h, self.base_t, self.base_n, self.steps) = (t0, 0.0, t0, 0, 0);
        self.off_grid = false;
        self.cache = Some((t0.to_bits(), 0f64.to_bits()));
        self.begun = true;
        self.check_finite()
    }

    /// One RK4 or Euler step of size `h`, then events. Calls `begin(0)` first if the run
    /// has not begun. After an error every further step returns the same error until
    /// `begin`; after a terminating event every further step does nothing (see
    /// [`Runner::terminated`]).
    pub fn step(&mut self, h: f64) -> Result<(), Diagnostic> {
        if !self.begun {
            self.begin(0.0)?;
        }
        if let Some(d) = &self.failed {
            return Err(d.clone());
        }
        if self.terminated {
            return Ok(());
        }
        if h.to_bits() != self.h.to_bits() {
            (self.base_t, self.base_n, self.h) = (self.t, self.steps, h);
            let p = Arc::clone(&self.program);
            self.rings.iter_mut().zip(&p.delays).for_each(|(r, d)| r.size_for(d, h));
        }
        let tn = self.t;
        let (mut dt, mut regular) = (h, true);
        // The last allowed attempt is kept whatever it overshoots, so a step always ends.
        for k in 0..=MAX_SHORTENINGS {
            match self.attempt(tn, dt, regular, k < MAX_SHORTENINGS) {
                Some(f) => (dt, regular) = ((f * dt).max(MIN_STEP), false),
                None => break,
            }
        }
        if !regular {
            // Codyn's `within`: the step ended at the crossing; later steps of `h` start here.
            (self.base_t, self.base_n, self.off_grid) = (self.t, self.steps, true);
        }
        self.record_delays();
        self.check_finite()
    }

    /// One attempt at the step from `tn` of size `h` (`regular`: on the grid of `h`). With
    /// [`Runner::set_shorten_steps`], when a `within` event's crossing lies inside the step,
    /// undoes it and returns the fraction of `h` to retry with; else keeps it (events fired).
    fn attempt(&mut self, tn: f64, h: f64, regular: bool, may_shorten: bool) -> Option<f64> {
        self.set_delays(tn + h, h);
        let has_events = !self.program.events.is_empty();
        if has_events {
            self.save_states();
        }
        self.advance(tn, h, rk::Part { capture: true, apply: true });
        self.steps += 1;
        self.t = if regular { self.base_t + (self.steps - self.base_n) as f64 * h } else { tn + h };
        self.draw();
        self.sample_inputs();
        self.settle(self.t, h);
        if has_events {
            // Codyn 7: Euler checks the conditions on the new states with `t` still at the
            // step's start (RK4 with `t` at its end); the values are then those of the end.
            let euler = self.method == Method::Euler;
            if euler {
                self.settle(tn, h);
            }
            if let Some(f) = (self.shorten && may_shorten).then(|| self.shortened(h)).flatten() {
                self.restore_states();
                (self.steps, self.t) = (self.steps - 1, tn);
                return Some(f);
            }
            self.process_events(tn, h);
            if euler {
                self.settle(self.t, h);
            }
        }
        None
    }

    /// Codyn's `within` (codyn-selectors.md 7, 3.4): a step whose firing `within` event
    /// overshoots its tolerance is redone with a shorter step, ending at the estimated
    /// crossing, so the run's times leave the grid of `h` there (the next steps are `h` long
    /// again, the last one cut to the range's end). Off by default: the crossing is then
    /// located inside the step and the times stay on the grid (what a coupled run needs).
    pub fn set_shorten_steps(&mut self, on: bool) {
        self.shorten = on;
    }

    /// Whether a step was shortened since `begin` (see [`Runner::set_shorten_steps`]).
    pub fn off_grid(&self) -> bool {
        self.off_grid
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Whether a terminating event fired (steps do nothing after it, until `begin`).
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// The current state (an index into the machine's state names, see
    /// `program().machines`) of state machine `m` (u32::MAX for a machine that does not exist).
    pub fn machine_state(&self, m: usize) -> u32 {
        self.machine.get(m).copied().unwrap_or(u32::MAX)
    }

    /// The name of the current state of machine `m` (None for a machine that does not exist).
    pub fn machine_state_name(&self, m: usize) -> Option<&str> {
        let s = *self.machine.get(m)?;
        self.program.machines.get(m)?.states.get(s as usize).map(String::as_str)
    }

    /// Current value of any variable (NaN for an id outside the network).
    pub fn value(&self, v: VarId) -> f64 {
        let l = &self.program.layout;
        l.var_slot.get(v.0 as usize).map(|&s| self.slots[s as usize]).unwrap_or(f64::NAN)
    }

    /// Host write. A state or an `in`/`once` variable keeps the value until the integrator
    /// (or the host) changes it; an algebraic variable is recomputed at the next stage unless
    /// it is invariant (depends on nothing that changes), in which case it keeps the value as
    /// in Codyn. Dependents see the new value from the next step on (or after
    /// [`Runner::refresh`]). Ids outside the network are ignored.
    pub fn set_value(&mut self, v: VarId, x: f64) {
        if let Some(&s) = self.program.layout.var_slot.get(v.0 as usize) {
            self.slots[s as usize] = x;
            self.cache = None;
        }
    }

    /// Re-evaluates the algebraic and direct variables at the current state (after host
    /// writes), without stepping.
    pub fn refresh(&mut self) {
        let dt = self.slots[DT_SLOT as usize];
        self.settle(self.t, dt);
    }

    /// Steps done since `begin`.
    pub fn steps_done(&self) -> u64 {
        self.steps
    }

    /// The program.
    pub fn program(&self) -> &Arc<Program> {
        &self.program
    }

    /// The blocks as prepared (their engine, and why the JIT fell back if it did).
    pub fn executable(&self) -> &Arc<Executable> {
        &self.exec
    }

    /// The integration method in use.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The raw slot array (layout in `program().layout`).
    pub fn slots(&self) -> &[f64] {
        &self.slots
    }

    fn draw(&mut self) {
        let l = &self.program.layout;
        let r = l.rands as usize;
        for s in &mut self.slots[r..r + l.n_rands as usize] {
            *s = (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        }
    }

    /// Sets `t = tx`, `dt = h` and runs post and probe: every value consistent with the
    /// current state.
    fn settle(&mut self, tx: f64, h: f64) {
        self.slots[T_SLOT as usize] = tx;
        self.slots[DT_SLOT as usize] = h;
        self.exec(Block::Post);
        self.exec(Block::Probe);
        self.cache = Some((tx.to_bits(), h.to_bits()));
    }

    /// Sets `t`, `dt` and evaluates the derivative sums, unless they are cached for these.
    fn stage(&mut self, t: f64, dt: f64) {
        self.slots[T_SLOT as usize] = t;
        self.slots[DT_SLOT as usize] = dt;
        if let Some((ct, cdt)) = self.cache {
            if ct == t.to_bits() && (cdt == dt.to_bits() || !self.program.stage_reads_dt) {
                return;
            }
        }
        self.exec(Block::Stage);
    }

    /// Runs one block. The program was checked against its slot count in `new` (a failed
    /// check stops `begin`), and `slots` has exactly `n_slots` entries.
    fn exec(&mut self, b: Block) {
        let code = &self.exec.blocks[b as usize];
        if self.valid {
            if let Err((m, e)) = code.run(&mut self.slots, &self.program.mats, &mut self.mat_scratch) {
                self.mat_failed(m, e);
            }
        }
    }

    /// Runs event `i`'s fire block.
    fn run_fire(&mut self, i: usize) {
        if let Err((m, e)) = self.exec.fire[i].run(&mut self.slots, &self.program.mats, &mut self.mat_scratch) {
            self.mat_failed(m, e);
        }
    }

    fn mat_failed(&mut self, m: u32, e: MatError) {
        if self.failed.is_some() {
            return;
        }
        let mc = &self.program.mats[m as usize];
        let t = self.slots[T_SLOT as usize];
        let op = match mc.op {
            BlockOp::Inv => "inv",
            BlockOp::Pinv => "pinv",
            BlockOp::Linsolve => "linsolve",
            BlockOp::Qr => "qr",
            BlockOp::MatMul => "*",
        };
        self.failed = Some(match e {
            MatError::Singular => error::singular(op, t, mc.span),
            MatError::NoConvergence => error::svd_failed(t, mc.span),
        });
    }

    /// Writes each delay's value for the step ending at `t_end`.
    fn set_delays(&mut self, t_end: f64, h: f64) {
        if self.rings.is_empty() {
            return;
        }
        for (r, d) in self.rings.iter().zip(&self.program.delays) {
            let delay = if d.per_step { d.delay * h } else { d.delay };
            self.slots[d.value as usize] = r.at(t_end - delay, 1e-9 * h.abs());
        }
        self.cache = None;
    }

    fn record_delays(&mut self) {
        for (r, d) in self.rings.iter_mut().zip(&self.program.delays) {
            r.record(self.t, self.slots[d.record as usize]);
        }
    }

    fn sample_inputs(&mut self) {
        for inp in &self.program.inputs {
            history::sample(inp, self.t, &mut self.slots);
        }
    }

    fn check_finite(&mut self) -> Result<(), Diagnostic> {
        if let Some(d) = &self.failed {
            return Err(d.clone());
        }
        let l = &self.program.layout;
        let st = &self.slots[l.states as usize..(l.states + l.n_states) as usize];
        let Some(i) = st.iter().position(|x| !x.is_finite()) else {
            return Ok(());
        };
        let s = &self.program.states[i];
        let d = error::non_finite(&s.path, st[i], self.t, s.span);
        self.failed = Some(d.clone());
        Err(d)
    }
}
