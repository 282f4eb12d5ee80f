//! The flat network: the data-only result of model building, input of compile.
//!
//! Owns nothing but data: nodes, variables, actions, the integrator choice and annotations,
//! all addressed by ids, every object with the span of its source. Templates, generators,
//! includes and name lookup are already gone here.

use crate::ir::Expr;
use crate::source::Span;

// The ids and the kinds the compiled program shares live in `ir`; named here too, since the
// network's fields use them.
pub use crate::ir::{BlockOp, EventTarget, Method, NodeId, VarId};

/// Variable flags (`| in out once integrated discrete`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Flags {
    /// A state, integrated by the integrator.
    pub integrated: bool,
    /// Set from outside (host or plant); its expression is its initial value.
    pub input: bool,
    /// An observable output.
    pub output: bool,
    /// Evaluated once at begin, then frozen.
    pub once: bool,
    /// Difference equation: x[n+1] = x[n] + sum of its derivative actions (not scaled by dt),
    /// the actions evaluated at the state of step n.
    pub discrete: bool,
}

/// Where one element of a matrix variable sits (matrices are scalarized by model: each element
/// is its own variable, created in column-major order, named `path[r,c]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Element {
    /// Row (0-based).
    pub row: u32,
    /// Column (0-based).
    pub col: u32,
    /// Rows of the whole matrix.
    pub rows: u32,
    /// Columns of the whole matrix.
    pub cols: u32,
}

/// A node (the root network is node 0, with an empty path).
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Full dotted path from the network (`"chain.h1"`), empty for the network.
    pub path: String,
    /// The enclosing node, None for the network.
    pub parent: Option<NodeId>,
    /// Where it was (first) declared.
    pub span: Span,
    /// Its `##` documentation lines.
    pub doc: Vec<String>,
}

/// A variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its own name (`x`).
    pub name: String,
    /// Full dotted path (`"h1.x"`; `"x"` at top level; `"t"`, `"dt"` for the integrator's).
    pub path: String,
    /// The owning node.
    pub node: NodeId,
    /// Its expression: the value of an algebraic variable, the initial value of a state.
    pub expr: Expr,
    /// Its flags.
    pub flags: Flags,
    /// Where its (last) definition is.
    pub span: Span,
    /// Its `##` documentation lines (also the expected rows of a Codyn test annotation; a
    /// matrix's are on its first element only).
    pub doc: Vec<String>,
    /// For an element of a matrix variable: which one (`name` is the matrix's name then).
    pub element: Option<Element>,
    /// A constraint (reference 1.3): reading the variable gives this expression, in which
    /// `Expr::Var(self)` is the raw value. For a state the integrator also starts each step,
    /// and each RK stage, from the constrained value (a projection: `cycle(x, 0, 2π)` wraps a
    /// phase). For an algebraic variable it is applied to its expression's value.
    pub constraint: Option<Expr>,
}

/// What an action does to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionKind {
    /// `x' += e`: adds e to the derivative of the state x.
    Derivative,
    /// `x += e`: x is the sum of all its `+=` actions (starting from 0).
    Add,
    /// `x <= e`: x is set to e.
    Assign,
}

/// An action of an edge (or of a node's self-edge) on a variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// The target variable (on the edge's output node).
    pub target: VarId,
    /// The kind.
    pub kind: ActionKind,
    /// The expression, resolved in the edge's scope.
    pub expr: Expr,
    /// Where it was written.
    pub span: Span,
    /// The edge's path for messages (`"h1.x'"` for a node's own equation).
    pub origin: String,
    /// Active only while a state machine is in one of these states (None: always active).
    pub gate: Option<Gate>,
}

/// State gating of an action (reference 1.13).
#[derive(Clone, Debug, PartialEq)]
pub struct Gate {
    /// The state machine (index into [`Network::machines`]).
    pub machine: u32,
    /// The states in which the action is active.
    pub states: Vec<u32>,
}

/// A node's discrete state (`initial-state "air"` and the states its events name).
#[derive(Clone, Debug, PartialEq)]
pub struct StateMachine {
    /// The owning node.
    pub node: NodeId,
    /// State names; index = state id.
    pub states: Vec<String>,
    /// The state at begin.
    pub initial: u32,
}

/// `event "from" to "to" when "cond" [within eps] { set v = "e" }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// The state machine of the owning node.
    pub machine: u32,
    /// States in which the event is armed (None: any).
    pub from: Option<Vec<u32>>,
    /// What happens when it fires.
    pub to: EventTarget,
    /// The condition; the event fires when it goes from false to true between two steps
    /// (edge-triggered). Built from comparisons with `&&` and `||`.
    pub condition: Expr,
    /// Locate the crossing within this tolerance by splitting the step (None: fire at the
    /// end of the step where it became true).
    pub within: Option<f64>,
    /// Assignments done when it fires; all values are computed before any is assigned.
    pub sets: Vec<(VarId, Expr)>,
    /// Where it was written.
    pub span: Span,
}

/// `delayed[expr, initial](delay)`: the value of `expr` `delay` seconds ago.
#[derive(Clone, Debug, PartialEq)]
pub struct Delay {
    /// The delayed expression (recorded after begin and after every step).
    pub expr: Expr,
    /// The delay in seconds (a build-time constant, > 0), or in steps when `per_step`.
    pub delay: f64,
    /// `delayed[x](dt)`: `delay` counts steps (`k * dt`), the step size known once the run starts.
    pub per_step: bool,
    /// The value used before `delay` seconds of history exist.
    pub initial: Expr,
    /// Where it was written.
    pub span: Span,
}

/// One matrix argument of a block: its elements in column-major order.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockArg {
    /// The elements, column-major.
    pub elems: Vec<Expr>,
    /// Rows.
    pub rows: u32,
    /// Columns.
    pub cols: u32,
}

/// A whole-matrix operation; its results are read with `Expr::BlockOut(block, k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// The operation.
    pub op: BlockOp,
    /// Its matrix arguments.
    pub args: Vec<BlockArg>,
    /// Result rows.
    pub rows: u32,
    /// Result columns.
    pub cols: u32,
    /// Where it was written.
    pub span: Span,
}

/// A table read from a file (`input "name" type "file"`), sampled by `Expr::Input`.
#[derive(Clone, Debug, PartialEq)]
pub struct FileInput {
    /// Sample times (strictly increasing).
    pub times: Vec<f64>,
    /// One column of samples per input variable.
    pub columns: Vec<Vec<f64>>,
    /// Linear interpolation (true) or the nearest earlier sample (false).
    pub interpolate: bool,
    /// Wrap around after the last sample (true), or hold the last value.
    pub repeat: bool,
    /// Where it was declared.
    pub span: Span,
}

/// The whole flat network.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Network {
    /// Nodes; index 0 is the network itself.
    pub nodes: Vec<Node>,
    /// Variables; index 0 is `t`, index 1 is `dt`.
    pub variables: Vec<Variable>,
    /// Actions in declaration order (the order direct `<=`/`+=` are applied in).
    pub actions: Vec<Action>,
    /// The integrator method.
    pub method: Method,
    /// Whether the file declared an `integrator` block.
    pub method_declared: bool,
    /// Number of `rand()` draw sites (`Expr::Rand(0..rand_count)`).
    pub rand_count: u32,
    /// The network's own `##` annotation (e.g. a test range `0:0.1:1`).
    pub doc: Vec<String>,
    /// Discrete states of nodes.
    pub machines: Vec<StateMachine>,
    /// Events.
    pub events: Vec<Event>,
    /// `delayed[...]` history buffers (`Expr::Delayed(k)`).
    pub delays: Vec<Delay>,
    /// Whole-matrix operations (`Expr::BlockOut(b, k)`).
    pub blocks: Vec<Block>,
    /// File inputs (`Expr::Input(k, column)`); sampled at the step's start time, held within a step.
    pub inputs: Vec<FileInput>,
    /// Every define's final value (the file's last assignment, or the `-D` one), sorted by name.
    pub defines: Vec<(String, String)>,
    /// `-D` names that no file declares and nothing refers to (likely typos; the CLI warns).
    pub unused_defines: Vec<String>,
    /// Build-time warnings (W2xx: a Codyn quirk that changes what a text means).
    pub warnings: Vec<crate::diagnostic::Diagnostic>,
    /// `layout` positions (display only): node path, x, y, in node order.
    pub layout: Vec<(String, i64, i64)>,
    /// The budgets it was loaded with (compile checks `instructions`).
    pub limits: super::limits::Limits,
}

impl Network {
    /// The time variable.
    pub const TIME: VarId = VarId(0);
    /// The step variable.
    pub const DT: VarId = VarId(1);

    /// The variable with this id.
    pub fn var(&self, id: VarId) -> &Variable {
        &self.variables[id.0 as usize]
    }

    /// Looks a variable up by full dotted path.
    pub fn find(&self, path: &str) -> Option<VarId> {
        self.variables.iter().position(|v| v.path == path).map(|i| VarId(i as u32))
    }
}
