//! The flat network: the data-only result of model building, input of compile.
//!
//! Owns nothing but data: nodes, variables, actions, the integrator choice and annotations,
//! all addressed by ids, every object with the span of its source. Templates, generators,
//! includes and name lookup are already gone here.

use crate::expr::Expr;
use crate::source::Span;

/// Index of a variable in [`Network::variables`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarId(pub u32);

/// Index of a node in [`Network::nodes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// The integration methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Classic fourth-order Runge-Kutta (tensile's default).
    RungeKutta,
    /// Forward Euler (Codyn's default).
    Euler,
}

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
    /// Difference equation (not implemented by lang-core; rejected by compile).
    pub discrete: bool,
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
    /// Its `##` documentation lines (also the expected rows of a Codyn test annotation).
    pub doc: Vec<String>,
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
}

/// The whole flat network.
#[derive(Clone, Debug, PartialEq)]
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
