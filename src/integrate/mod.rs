//! integrate: runs a compiled [`Program`] in time with fixed-step RK4 or Euler.
//!
//! Owns: the slot array and integrator scratch ([`Runner`]), the stage schedule of `t` and
//! `dt` (reference 3.4, 3.5), time as `t_n = t_base + n·h` counted by integer steps (no drift),
//! the random draws (ChaCha8, made at begin and after every step), and the non-finite state
//! check (E401). Nothing is allocated per step.
//!
//! Semantics per step from `t_n` with step `h`:
//! - RK4: stage 1 `t = t_n, dt = h`; stages 2, 3 `t = t_n + h/2, dt = h/2`; stage 4
//!   `t = t_n + h, dt = h`; `y = y0 + h/6·(k1 + 2k2 + 2k3 + k4)`.
//! - Euler: `t = t_n, dt = h`; `y = y0 + h·k1`.
//! - Then `t = t_{n+1}, dt = h`, new draws, and the post block re-evaluates every algebraic
//!   and direct variable at the new state, so values read after a step are consistent.
//!
//! The post block also computes the derivative sums at the new state; when the next step
//! starts at the same `t` and `dt` and the host wrote nothing in between, they are reused as
//! stage 1 (they are bit-identical to what stage 1 would compute).

mod rk;

use crate::compile::error;
use crate::compile::program::{Program, DT_SLOT, T_SLOT};
use crate::diagnostic::Diagnostic;
use crate::model::network::{Method, VarId};
use crate::vm;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::sync::Arc;

#[derive(Clone, Copy)]
enum Block {
    Init,
    Stage,
    Post,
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
    /// The init, stage and post blocks, prepared.
    code: [vm::Code; 3],
    failed: Option<Diagnostic>,
}

impl Runner {
    /// A runner for `program` with an explicit method (pass `program.method` for the
    /// network's own choice, or use [`Runner::with_network_method`]) and the seed of its
    /// random draws. A program whose slots do not fit (a compiler bug) makes `begin` fail.
    pub fn new(program: Arc<Program>, method: Method, seed: u64) -> Runner {
        let n = program.layout.n_slots as usize;
        let failed = vm::check(&program)
            .err()
            .map(|e| error::malformed(format!("compiled program is inconsistent: {e}"), crate::source::Span::DUMMY));
        let scratch = rk::Scratch::new(program.layout.n_states as usize);
        Runner {
            method,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            slots: vec![0.0; n],
            scratch,
            t: 0.0,
            h: 0.0,
            base_t: 0.0,
            base_n: 0,
            steps: 0,
            cache: None,
            begun: false,
            valid: failed.is_none(),
            code: [vm::Code::new(&program.init.code), vm::Code::new(&program.stage.code), vm::Code::new(&program.post.code)],
            failed,
            program,
        }
    }

    /// A runner using the method the network declared.
    pub fn with_network_method(program: Arc<Program>, seed: u64) -> Runner {
        let m = program.method;
        Runner::new(program, m, seed)
    }

    /// Evaluates the initial values (with fresh draws from the seed), sets `t = t0`, `dt = 0`.
    pub fn begin(&mut self, t0: f64) -> Result<(), Diagnostic> {
        if !self.valid {
            return Err(self.failed.clone().unwrap_or_else(|| error::malformed("invalid program".into(), crate::source::Span::DUMMY)));
        }
        self.failed = None;
        self.slots.iter_mut().for_each(|s| *s = 0.0);
        let l = &self.program.layout;
        let c = l.consts as usize;
        self.slots[c..c + l.const_values.len()].copy_from_slice(&l.const_values);
        self.slots[T_SLOT as usize] = t0;
        self.slots[DT_SLOT as usize] = 0.0;
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.draw();
        self.exec(Block::Init);
        (self.t, self.h, self.base_t, self.base_n, self.steps) = (t0, 0.0, t0, 0, 0);
        self.cache = Some((t0.to_bits(), 0f64.to_bits()));
        self.begun = true;
        self.check_finite()
    }

    /// One RK4 or Euler step of size `h`. Calls `begin(0)` first if the run has not begun.
    /// After an error every further step returns the same error until `begin`.
    pub fn step(&mut self, h: f64) -> Result<(), Diagnostic> {
        if !self.begun {
            self.begin(0.0)?;
        }
        if let Some(d) = &self.failed {
            return Err(d.clone());
        }
        if h.to_bits() != self.h.to_bits() {
            (self.base_t, self.base_n, self.h) = (self.t, self.steps, h);
        }
        let tn = self.t;
        match self.method {
            Method::RungeKutta => self.rk4(tn, h),
            Method::Euler => self.euler(tn, h),
        }
        self.steps += 1;
        self.t = self.base_t + (self.steps - self.base_n) as f64 * h;
        self.slots[T_SLOT as usize] = self.t;
        self.slots[DT_SLOT as usize] = h;
        self.draw();
        self.exec(Block::Post);
        self.cache = Some((self.t.to_bits(), h.to_bits()));
        self.check_finite()
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.t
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
        self.exec(Block::Post);
        self.cache = Some((self.t.to_bits(), self.slots[DT_SLOT as usize].to_bits()));
    }

    /// Steps done since `begin`.
    pub fn steps_done(&self) -> u64 {
        self.steps
    }

    /// The program.
    pub fn program(&self) -> &Arc<Program> {
        &self.program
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
        let code = match b {
            Block::Init => &self.code[0],
            Block::Stage => &self.code[1],
            Block::Post => &self.code[2],
        };
        if self.valid {
            code.run(&mut self.slots);
        }
    }

    fn check_finite(&mut self) -> Result<(), Diagnostic> {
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
