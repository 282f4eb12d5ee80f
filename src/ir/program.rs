//! The compiled program: data only, the contract between `compile`, `vm` and `integrate`.
//!
//! Owns: the slot layout (where every variable, derivative sum, random draw, constant and
//! temporary lives in the flat `f64` slot array), the register-machine instruction set
//! ([`Instr`]) and the instruction lists ([`Block`]) run at begin, at every integrator stage
//! and after every step, with a side table from instruction ranges to the equations they
//! came from, and the kinds it shares with the network ([`Method`], [`EventTarget`],
//! [`BlockOp`]). Nothing here evaluates; `vm` executes and `integrate` drives.
//!
//! Every operand is a `u32` slot index, so a later JIT can consume the same lists. All values
//! are scalars today; a matrix-valued variable would get a run of consecutive slots and
//! instructions with a length, without changing the layout scheme.

use super::builtins::Func;
use super::ids::VarId;
use crate::source::Span;

/// A slot index into the slot array.
pub type Slot = u32;

/// One register-machine instruction: reads slots, writes slot `dst`. Operands are read
/// before `dst` is written, so `dst` may equal an operand.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub enum Instr {
    /// `dst = a`
    Copy {
        dst: Slot,
        a: Slot,
    },
    /// `dst = -a`
    Neg {
        dst: Slot,
        a: Slot,
    },
    /// `dst = !a` (1 when a is tolerantly 0, else 0)
    Not {
        dst: Slot,
        a: Slot,
    },
    Add {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Sub {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Mul {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Div {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    /// floored modulo
    Mod {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Pow {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Lt {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Gt {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Le {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Ge {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    /// tolerant `==`
    Eq {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    /// tolerant `!=`
    Ne {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    And {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    Or {
        dst: Slot,
        a: Slot,
        b: Slot,
    },
    /// `dst = a * b + c`, two roundings (exactly a `Mul` then an `Add`, fused for dispatch)
    MulAdd {
        dst: Slot,
        a: Slot,
        b: Slot,
        c: Slot,
    },
    /// `dst = a * b - c`, two roundings
    MulSub {
        dst: Slot,
        a: Slot,
        b: Slot,
        c: Slot,
    },
    /// `dst = c - a * b`, two roundings
    SubMul {
        dst: Slot,
        a: Slot,
        b: Slot,
        c: Slot,
    },
    /// `dst = f(a)`, `f` a built-in taking one argument
    Call1 {
        dst: Slot,
        f: Func,
        a: Slot,
    },
    /// `dst = f(a, b)`, `f` a built-in taking two
    Call2 {
        dst: Slot,
        f: Func,
        a: Slot,
        b: Slot,
    },
    /// `dst = f(a, b, c)`, `f` a built-in taking three
    Call3 {
        dst: Slot,
        f: Func,
        a: Slot,
        b: Slot,
        c: Slot,
    },
    /// `dst = truth(c) ? a : b` (both branches already evaluated; they have no effects)
    Select {
        dst: Slot,
        c: Slot,
        a: Slot,
        b: Slot,
    },
}

impl Instr {
    /// The slot written, for writing.
    pub fn dst_mut(&mut self) -> &mut Slot {
        use Instr::*;
        match self {
            Copy { dst, .. }
            | Neg { dst, .. }
            | Not { dst, .. }
            | Add { dst, .. }
            | Sub { dst, .. }
            | Mul { dst, .. }
            | Div { dst, .. }
            | Mod { dst, .. }
            | Pow { dst, .. }
            | Lt { dst, .. }
            | Gt { dst, .. }
            | Le { dst, .. }
            | Ge { dst, .. }
            | Eq { dst, .. }
            | Ne { dst, .. }
            | And { dst, .. }
            | Or { dst, .. }
            | MulAdd { dst, .. }
            | MulSub { dst, .. }
            | SubMul { dst, .. }
            | Call1 { dst, .. }
            | Call2 { dst, .. }
            | Call3 { dst, .. }
            | Select { dst, .. } => dst,
        }
    }

    /// The slot written.
    pub fn dst(&self) -> Slot {
        let mut copy = *self;
        *copy.dst_mut()
    }

    /// Calls `f` on every slot read.
    pub fn for_each_operand(&self, f: &mut impl FnMut(Slot)) {
        let mut copy = *self;
        copy.map_operands(&mut |s| {
            f(s);
            s
        });
    }

    /// Replaces every slot, read or written, by `f(slot)`.
    pub fn map_slots(&mut self, f: &mut impl FnMut(Slot) -> Slot) {
        self.map_operands(f);
        let dst = self.dst_mut();
        *dst = f(*dst);
    }

    /// Replaces every slot read by `f(slot)`.
    pub fn map_operands(&mut self, f: &mut impl FnMut(Slot) -> Slot) {
        use Instr::*;
        match self {
            Copy { a, .. } | Neg { a, .. } | Not { a, .. } | Call1 { a, .. } => *a = f(*a),
            Add { a, b, .. }
            | Sub { a, b, .. }
            | Mul { a, b, .. }
            | Div { a, b, .. }
            | Mod { a, b, .. }
            | Pow { a, b, .. }
            | Lt { a, b, .. }
            | Gt { a, b, .. }
            | Le { a, b, .. }
            | Ge { a, b, .. }
            | Eq { a, b, .. }
            | Ne { a, b, .. }
            | And { a, b, .. }
            | Or { a, b, .. }
            | Call2 { a, b, .. } => {
                *a = f(*a);
                *b = f(*b);
            }
            MulAdd { a, b, c, .. } | MulSub { a, b, c, .. } | SubMul { a, b, c, .. } | Call3 { a, b, c, .. } => {
                *a = f(*a);
                *b = f(*b);
                *c = f(*c);
            }
            Select { c, a, b, .. } => {
                *c = f(*c);
                *a = f(*a);
                *b = f(*b);
            }
        }
    }
}

/// The integration methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Classic fourth-order Runge-Kutta (tensile's default).
    #[default]
    RungeKutta,
    /// Forward Euler (Codyn's default).
    Euler,
}

/// Where an event takes its machine.
#[derive(Clone, Debug, PartialEq)]
pub enum EventTarget {
    /// Stay in the current state (`event when ...`).
    Stay,
    /// Switch to this state.
    State(u32),
    /// Stop the simulation (`to terminate`).
    Terminate,
}

/// Matrix operations that do not scalarize: evaluated as a whole, once per evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockOp {
    /// `inv(A)`, A square.
    Inv,
    /// `pinv(A)`: Moore-Penrose pseudo-inverse by SVD (singular values below
    /// max(rows, cols) * eps * largest are treated as zero).
    Pinv,
    /// `linsolve(A, B)`: X with A X = B (A square; LU with partial pivoting).
    Linsolve,
    /// `qr(A)`: the m x (m + n) matrix [Q, R] of A = Q R (Q orthogonal m x m, R upper m x n).
    Qr,
    /// `A * B` of large matrices (at least `model::lower::BLOCK_PRODUCT` multiply-adds):
    /// computed whole, each element summed in the order the scalarised product sums it, so
    /// the result is the same bits either way.
    MatMul,
}

/// What a run of instructions computes.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// The value of a variable (algebraic, direct, or an initial value).
    Value(VarId),
    /// The derivative sum of a state.
    Derivative(VarId),
    /// A delay buffer: its initial value (init) or its recorded value (probe).
    Delay(u32),
    /// The arguments of a matrix operation (the operation runs at the range's end).
    Mat(u32),
    /// An event's condition and distance (probe) or its set values (its fire block).
    Event(u32),
}

/// A side-table entry: instructions `start..end` of a block compute `target`, from the
/// equation at `span`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpanEntry {
    /// First instruction.
    pub start: u32,
    /// One past the last instruction.
    pub end: u32,
    /// What they compute.
    pub target: Target,
    /// The equation's source place.
    pub span: Span,
}

/// An instruction list with its span side table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Block {
    /// The instructions, run in order.
    pub code: Vec<Instr>,
    /// Which instruction ranges compute what.
    pub spans: Vec<SpanEntry>,
    /// Matrix operations run between instructions: `(at, m)` runs `Program::mats[m]` before
    /// instruction `at` (after all earlier ones), in order.
    pub calls: Vec<(u32, u32)>,
}

/// A state variable, in state order (state `i` lives at `layout.states + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct StateInfo {
    /// The variable.
    pub var: VarId,
    /// Its dotted path.
    pub path: String,
    /// The span of its equation (first derivative action, else the variable).
    pub span: Span,
    /// A difference equation (`discrete`): updated once per step, not integrated.
    pub discrete: bool,
}

/// Where everything lives in the slot array. Slots `0` and `1` are `t` and `dt`; the states
/// are contiguous at `states..states+n_states` (integrated ones first, then the `discrete`
/// ones) and their derivative sums directly after at `derivs..derivs+n_states`, so the
/// integrator works on plain slices. The slots of delays, file inputs, gates, matrix
/// operations and events follow the variables; their addresses are in the [`Program`]
/// tables.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Slot of each variable, indexed by `VarId`.
    pub var_slot: Vec<Slot>,
    /// First state slot.
    pub states: Slot,
    /// Number of states (integrated and discrete).
    pub n_states: u32,
    /// Number of discrete states (the last `n_discrete` of the states).
    pub n_discrete: u32,
    /// First derivative-sum slot.
    pub derivs: Slot,
    /// First random-draw slot (draw `k` at `rands + k`).
    pub rands: Slot,
    /// Number of draws.
    pub n_rands: u32,
    /// First constant slot.
    pub consts: Slot,
    /// The constant values, in slot order.
    pub const_values: Vec<f64>,
    /// First temporary slot.
    pub temps: Slot,
    /// Number of temporaries.
    pub n_temps: u32,
    /// Total number of slots.
    pub n_slots: u32,
    /// A printable name for every slot (for the disassembler and diagnostics).
    pub slot_names: Vec<String>,
}

/// Slot of `t`.
pub const T_SLOT: Slot = 0;
/// Slot of `dt`.
pub const DT_SLOT: Slot = 1;

/// A compiled network.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// The slot layout.
    pub layout: Layout,
    /// The states, in slot order.
    pub states: Vec<StateInfo>,
    /// Run once at begin (after `t`, `dt` and the draws are set): initial values of states,
    /// once, input, algebraic and direct variables, then derivative sums.
    pub init: Block,
    /// Run at every integrator stage: the algebraic and direct variables the derivatives
    /// need, in dependency order, then the derivative sums.
    pub stage: Block,
    /// Run after every step: every non-frozen algebraic and direct variable and every
    /// derivative sum, in dependency order. Its derivative sums equal what `stage` would
    /// compute at the same state and time.
    pub post: Block,
    /// Run after `post` (and after every event): the values `delayed` buffers record and
    /// every event's condition and distance.
    pub probe: Block,
    /// The state machines.
    pub machines: Vec<MachineInfo>,
    /// One slot per distinct action gate: 1 while its machine is in one of its states.
    pub gates: Vec<GateCode>,
    /// The events, in declaration order.
    pub events: Vec<EventCode>,
    /// The `delayed` buffers.
    pub delays: Vec<DelayCode>,
    /// The file inputs.
    pub inputs: Vec<InputCode>,
    /// The whole-matrix operations.
    pub mats: Vec<MatCode>,
    /// Whether any `stage` instruction reads `dt`.
    pub stage_reads_dt: bool,
    /// The network's integration method.
    pub method: Method,
}

/// A state machine (`Network::machines`).
#[derive(Clone, Debug, PartialEq)]
pub struct MachineInfo {
    /// State names; index = state id.
    pub states: Vec<String>,
    /// The state at begin.
    pub initial: u32,
}

/// The activity slot of an action gate.
#[derive(Clone, Debug, PartialEq)]
pub struct GateCode {
    /// The machine.
    pub machine: u32,
    /// The states in which the slot is 1.
    pub states: Vec<u32>,
    /// The slot (1.0 active, 0.0 inactive), written by the integrator.
    pub slot: Slot,
}

/// A compiled event (`Network::events`).
#[derive(Clone, Debug, PartialEq)]
pub struct EventCode {
    /// The machine.
    pub machine: u32,
    /// States in which it is armed (None: any).
    pub from: Option<Vec<u32>>,
    /// What happens when it fires.
    pub to: EventTarget,
    /// Crossing tolerance.
    pub within: Option<f64>,
    /// Whether the condition has a strict comparison (`<`, `>`): Codyn adds 1e-10 to the
    /// fraction a `within` step is shortened to, so the shorter step ends past the crossing.
    pub strict: bool,
    /// Slot of the condition's truth (1 or 0), computed by `probe`.
    pub cond: Slot,
    /// Slot of the condition's signed distance (positive when true), computed by `probe`.
    pub dist: Slot,
    /// The condition's `&&` / `||` structure over its comparisons, in postfix order; each
    /// leaf's truth is computed by `probe` into its slot. Codyn 7: a comparison happened when
    /// it holds now and did not before; `a && b` happened when both did, or one did and the
    /// other holds; `a || b` when either did.
    pub logic: Vec<Logic>,
    /// Computes every `set` value into its source slot.
    pub fire: Block,
    /// `(source, target)` slots of the sets, assigned after all are computed.
    pub sets: Vec<(Slot, Slot)>,
    /// Where it was written.
    pub span: Span,
}

/// One element of an event condition's postfix structure ([`EventCode::logic`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Logic {
    /// A comparison (or any other non-`&&`/`||` part) whose truth is in this slot.
    Leaf(Slot),
    /// Both of the two operands before it.
    And,
    /// Either of the two operands before it.
    Or,
}

/// A compiled `delayed[...]` buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayCode {
    /// The delay in seconds, or in steps when `per_step`.
    pub delay: f64,
    /// `delay` counts steps of the run's step size (`delayed[x](dt)`).
    pub per_step: bool,
    /// Slot read by `Expr::Delayed` (the `initial` value after `init`).
    pub value: Slot,
    /// Slot of the recorded expression, computed by `probe`.
    pub record: Slot,
    /// Where it was written.
    pub span: Span,
}

/// A compiled file input: its table and the slots of its columns.
#[derive(Clone, Debug, PartialEq)]
pub struct InputCode {
    /// Sample times (strictly increasing, at least one).
    pub times: Vec<f64>,
    /// One column of samples per input variable.
    pub columns: Vec<Vec<f64>>,
    /// Linear interpolation, or the nearest earlier sample.
    pub interpolate: bool,
    /// Wrap around after the last sample.
    pub repeat: bool,
    /// Slot of column 0 (column `c` at `base + c`).
    pub base: Slot,
}

/// A compiled whole-matrix operation.
#[derive(Clone, Debug, PartialEq)]
pub struct MatCode {
    /// The operation.
    pub op: BlockOp,
    /// Each argument: first slot (elements column-major), rows, columns.
    pub args: Vec<(Slot, u32, u32)>,
    /// First result slot (column-major).
    pub out: Slot,
    /// Result rows.
    pub rows: u32,
    /// Result columns.
    pub cols: u32,
    /// Where it was written.
    pub span: Span,
}
