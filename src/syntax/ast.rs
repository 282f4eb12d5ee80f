//! The data-only syntax tree of a `.cdn` file, with spans.
//!
//! Values and names stay raw text ([`Text`]) here: the build-time macro layer (generators,
//! `@` references, `$(...)`) runs in `model`, because it needs the define and expansion
//! context of the place a statement is replayed in (templates are replayed many times).
//! Expressions get their own tree ([`ExprAst`]), parsed from a value after expansion.

use crate::ir::stack::deep;
use crate::source::Span;

/// A raw piece of text from the source: a quoted string (without quotes, escapes kept), or a
/// bare number, identifier, `@ref` or `$(...)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Text {
    /// The raw text.
    pub raw: String,
    /// Whether it was quoted.
    pub quoted: bool,
    /// Where it was written (for a quoted string: the inside, without quotes).
    pub span: Span,
}

/// One entry of a template list: a dotted path (`"lib"."osc"`), or `["a", "b"]`, which
/// cycles over the objects being filled by their index (codyn-selectors.md 5).
#[derive(Clone, Debug, PartialEq)]
pub struct TemplateRef(pub Vec<Vec<Text>>);

impl TemplateRef {
    /// The path for the object number `index`.
    pub fn pick(&self, index: usize) -> &[Text] {
        &self.0[index % self.0.len()]
    }
}

/// A right-hand side: one value or a multi-value `[v1, v2, ...]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// One value.
    Single(Text),
    /// One value per generated object, cycling by index.
    Multi(Vec<Text>),
}

impl Value {
    /// The value for the generated object number `index`.
    pub fn pick(&self, index: usize) -> &Text {
        match self {
            Value::Single(t) => t,
            Value::Multi(v) => &v[index % v.len()],
        }
    }
}

/// A flag change `| +out -integrated once`.
#[derive(Clone, Debug, PartialEq)]
pub struct FlagChange {
    /// The flag's name as written (lower-cased).
    pub name: String,
    /// Add (true) or remove (false).
    pub on: bool,
    /// Where.
    pub span: Span,
}

/// The operator of a variable statement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssignOp {
    /// `=`
    Set,
    /// `?=`: only if not defined yet
    Default,
    /// `+=`: additive action (derivative action when primed)
    AddAssign,
    /// `<=`: direct assignment action
    Transmit,
}

/// How a constraint is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// `("expr")`: the expression, in which the variable's name is its raw value.
    Expr,
    /// `("lo", "hi")`: clip.
    Clip,
    /// `("lo" : "hi")`: cycle (wrap).
    Cycle,
}

/// `(lo, hi)`, `(lo : hi)` or `(expr)` after a variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// The form.
    pub kind: ConstraintKind,
    /// The first (or only) value.
    pub a: Text,
    /// The second value of a clip or cycle.
    pub b: Option<Text>,
}

/// `target['...][index][(params)] op value | flags (constraint) state "s"`.
#[derive(Clone, Debug, PartialEq)]
pub struct VarStmt {
    /// The target name (raw, may generate several).
    pub target: Text,
    /// An index on the target, raw inside the brackets (`x'[0, 2] = ...`).
    pub index: Option<Text>,
    /// Parameter lists of a function definition `f(x, k = 2)(implicit)`, raw inside the
    /// parentheses; empty for a variable.
    pub params: Vec<Text>,
    /// A constraint.
    pub constraint: Option<Constraint>,
    /// A state tag: the equation or action is active only in these states.
    pub state: Option<Text>,
    /// Number of primes (or dots): 0 a value, 1 a first-order, 2 a second-order equation.
    pub order: u8,
    /// The operator and value; None for a flags-only statement.
    pub assign: Option<(AssignOp, Value)>,
    /// Flag changes.
    pub flags: Vec<FlagChange>,
}

/// A selector (codyn-selectors.md 1): steps applied in order to a list of objects.
#[derive(Clone, Debug, PartialEq)]
pub struct Selector {
    /// The steps; a `.` between items is a `children` step.
    pub steps: Vec<SelStep>,
    /// Where the whole selector is.
    pub span: Span,
}

/// One step of a selector, optionally capturing its expansion as a define (`<name>:`).
#[derive(Clone, Debug, PartialEq)]
pub struct SelStep {
    /// `<name>:` before the step.
    pub capture: Option<String>,
    /// What the step does.
    pub kind: StepKind,
    /// Where.
    pub span: Span,
}

/// The kinds of selector steps.
#[derive(Clone, Debug, PartialEq)]
pub enum StepKind {
    /// A name (string, identifier, `@ref`, `$(...)`; may generate several names).
    Name(Text),
    /// `/regex/`, anchored, capture groups pushed as an expansion.
    Regex(Text),
    /// A pseudo-selector (lower-cased) with its arguments.
    Pseudo(String, Vec<SelArg>),
}

/// An argument of a pseudo-selector.
#[derive(Clone, Debug, PartialEq)]
pub enum SelArg {
    /// A bare number (`subset(1, 2)`).
    Number(Text),
    /// A selector (also a string or a flag name, read as text where a text is expected).
    Sel(Selector),
}

impl Selector {
    /// The name when the selector is exactly one plain name step (a header that creates).
    pub fn plain_name(&self) -> Option<&Text> {
        match self.steps.as_slice() {
            [SelStep { capture: None, kind: StepKind::Name(t), .. }] => Some(t),
            _ => None,
        }
    }
}

/// `sel` or `[sel1, sel2, ...]` (a list picks one selector per object, cycling).
#[derive(Clone, Debug, PartialEq)]
pub struct MultiSel {
    /// The selectors.
    pub items: Vec<Selector>,
    /// Whether it was written as a bracket list.
    pub list: bool,
    /// Where.
    pub span: Span,
}

/// One `layout [SEL] at X, Y [of SEL]` item (`:` instead of `,` is polar: r : theta).
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutItem {
    /// The objects placed (None: the scope).
    pub sel: Option<Selector>,
    /// X (or r).
    pub x: Value,
    /// Y (or theta, radians).
    pub y: Value,
    /// `r : theta` rather than `x, y`.
    pub polar: bool,
    /// `of SEL`: relative to the mean position of these objects.
    pub of: Option<Selector>,
}

/// `node NAME [: templates] { body }`.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeDecl {
    /// The name (may generate several nodes); for a selector header its source text.
    pub name: Text,
    /// A selector header (`node | nodes { }`, `node /re/ { }`): reopens what it selects.
    pub sel: Option<Selector>,
    /// Templates applied in order (each a dotted path of raw parts).
    pub templates: Vec<TemplateRef>,
    /// The body.
    pub body: Vec<Item>,
}

/// The shape of an edge header.
#[derive(Clone, Debug, PartialEq)]
pub enum EdgeHead {
    /// `edge self`: the enclosing node's own self-edge.
    SelfEdge,
    /// `edge [NAME] on SEL`: a new self-loop on each selected node.
    On(Option<Text>, MultiSel),
    /// `edge [NAME] all SEL`: every ordered pair of the selected nodes.
    All(Option<Text>, MultiSel),
    /// `edge [NAME] from SEL to SEL`.
    FromTo {
        /// Optional name.
        name: Option<Text>,
        /// The input node selector.
        from: MultiSel,
        /// The output node selector.
        to: MultiSel,
    },
    /// `edge SEL { }` (a selector that cannot be a name): reopens the selected edges (a node
    /// stands for its self-edge).
    Select(Selector),
    /// `edge NAME`: a template edge (inside `templates {}`), or a bare named edge.
    Named(Option<Text>),
}

/// An edge declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeDecl {
    /// `<bidirectional>`, `<no-self>`, ... as written (lower-cased).
    pub attrs: Vec<(String, Span)>,
    /// The header.
    pub head: EdgeHead,
    /// `state "s"` on the header: every action is active only in these states.
    pub state: Option<Text>,
    /// Templates applied in order.
    pub templates: Vec<TemplateRef>,
    /// The body: actions and edge-local variables.
    pub body: Vec<Item>,
}

/// The operator of a define.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefineOp {
    /// `=`
    Set,
    /// `?=`: default, an earlier define wins
    Default,
    /// `$=`: read an environment variable
    Env,
    /// `?$=`: read an environment variable, only if the define is not set yet
    EnvDefault,
}

/// `name = value` inside `defines {}`.
#[derive(Clone, Debug, PartialEq)]
pub struct Define {
    /// The name.
    pub name: Text,
    /// The operator.
    pub op: DefineOp,
    /// The value.
    pub value: Value,
    /// A selector value (`v = | children | variables`): the define holds the selected names.
    pub sel: Option<Selector>,
}

/// Where an event takes its node.
#[derive(Clone, Debug, PartialEq)]
pub enum EventTo {
    /// `event when ...`: no state change.
    Stay,
    /// `to "s"`.
    State(Text),
    /// `to terminate`.
    Terminate,
}

/// `event ["from" | any] [to "to" | terminate] when "cond" [within eps] { set v = "e" }`.
#[derive(Clone, Debug, PartialEq)]
pub struct EventDecl {
    /// The states it is armed in (None: any; the text may generate several).
    pub from: Option<Text>,
    /// The target.
    pub to: EventTo,
    /// The condition.
    pub when: Text,
    /// The crossing tolerance.
    pub within: Option<Text>,
    /// `set` assignments: the variables selected from the event's node (Codyn 1.5), the value.
    pub sets: Vec<(MultiSel, Value)>,
}

/// `alias = var in child` (or `?=`: only if the child has the variable).
#[derive(Clone, Debug, PartialEq)]
pub struct InterfaceItem {
    /// The name seen on the parent.
    pub alias: Text,
    /// Whether `?=` was used.
    pub optional: bool,
    /// The child's variable.
    pub var: Text,
    /// The child (a dotted path).
    pub child: Text,
}

/// `piece from a to b = c_n, ..., c_0` (coefficients high to low, in x - a).
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Start of the piece.
    pub from: Text,
    /// End of the piece.
    pub to: Text,
    /// Coefficients, highest order first.
    pub coeffs: Vec<Text>,
}

/// One statement with its place and documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// What it is.
    pub kind: ItemKind,
    /// Where the whole statement is.
    pub span: Span,
    /// The `##` lines attached to it.
    pub doc: Vec<String>,
}

/// The statements.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// A node.
    Node(NodeDecl),
    /// An edge.
    Edge(EdgeDecl),
    /// `templates { ... }`.
    Templates(Vec<Item>),
    /// `defines { ... }`.
    Defines(Vec<Define>),
    /// `include "file"` (or `require`: at most once).
    Include {
        /// The file name (raw, may generate several).
        path: Text,
        /// `require` rather than `include`.
        once: bool,
    },
    /// `integrator { name = value ... }`.
    Integrator(Vec<(Text, Value)>),
    /// A variable, equation or action.
    Var(VarStmt),
    /// A construct of the full language not supported by this version (its keyword).
    Unsupported(String),
    /// `initial-state "s"`.
    InitialState(Text),
    /// `interface { alias = var in child }`.
    Interface(Vec<InterfaceItem>),
    /// `import "file.cdn" as "name"`.
    Import {
        /// The file.
        path: Text,
        /// The namespace node (or template namespace inside `templates {}`).
        name: Text,
    },
    /// `polynomial "name" { piece from a to b = c_n, ..., c_0 }`.
    Polynomial {
        /// The function name.
        name: Text,
        /// The pieces.
        pieces: Vec<Piece>,
    },
    /// `input "name" type "file" { settings { ... } }`.
    Input {
        /// The node the columns become variables of.
        name: Text,
        /// The input type (`file`).
        kind: Text,
        /// Its settings.
        settings: Vec<(Text, Value)>,
    },
    /// `delete SEL` or `delete { SEL ... }`: removes what each selects.
    Delete(Vec<MultiSel>),
    /// `set SELECTOR [= value] [| flags]`.
    Set {
        /// The selector over variables (a dotted name with generators and globs, a regex or
        /// any selector).
        selector: MultiSel,
        /// The value.
        value: Option<Value>,
        /// Flag changes.
        flags: Vec<FlagChange>,
    },
    /// An event.
    Event(EventDecl),
    /// `object SEL [: templates] { }`: reopens any selected object.
    Object(NodeDecl),
    /// `layout ...`: items (`LayoutAt`) and the defines and includes of a layout block.
    Layout(Vec<Item>),
    /// One layout item.
    LayoutAt(LayoutItem),
    /// `apply T, ... [to SEL]`: applies templates to existing objects.
    Apply {
        /// The templates.
        templates: Vec<TemplateRef>,
        /// The objects (None: the scope).
        to: Option<Selector>,
    },
    /// A statement accepted and ignored (`debug-print`).
    Ignored,
    /// A doc block that attaches to the enclosing object (it was followed by another block).
    Doc,
}

/// A parsed file.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    /// Its statements.
    pub items: Vec<Item>,
    /// The network's own annotation (a first `##` block followed by a blank line).
    pub doc: Vec<String>,
}

/// Unary operators of expressions.
pub use crate::ir::{BinOp, UnOp};

/// An expression as written, names unresolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprAst {
    /// What it is.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// The expression forms.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number.
    Num(f64),
    /// A (dotted) name: `x`, `input.x`, `h1.x`.
    Name(Vec<String>),
    /// A unary operation.
    Unary(UnOp, Box<ExprAst>),
    /// A binary operation.
    Binary(BinOp, Box<ExprAst>, Box<ExprAst>),
    /// `c ? a : b`.
    Cond(Box<ExprAst>, Box<ExprAst>, Box<ExprAst>),
    /// A call `f(a, b)`.
    Call(String, Vec<ExprAst>),
    /// Postfix `'`: time derivative.
    Prime(Box<ExprAst>),
    /// Postfix `²`.
    Square(Box<ExprAst>),
    /// Postfix `ᵀ`.
    Transpose(Box<ExprAst>),
    /// `a .* b`: elementwise product (`*` is the matrix product when both sides are matrices).
    ElemMul(Box<ExprAst>, Box<ExprAst>),
    /// A matrix literal: rows of elements (elements may be blocks).
    Matrix(Vec<Vec<ExprAst>>),
    /// `m[i]`, `m[i, j]`, with ranges.
    Index(Box<ExprAst>, Vec<IndexArg>),
    /// `delayed[expr, initial](delay)`.
    Delayed {
        /// The delayed expression.
        expr: Box<ExprAst>,
        /// The value before enough history exists.
        initial: Option<Box<ExprAst>>,
        /// The delay (a build-time constant).
        delay: Box<ExprAst>,
    },
}

/// One index of `m[...]`.
#[derive(Clone, Debug, PartialEq)]
pub enum IndexArg {
    /// An index expression (a number or a matrix of indices).
    At(ExprAst),
    /// `a:b` (half-open), `:` (all), `a:` or `:b`.
    Range(Option<ExprAst>, Option<ExprAst>),
}

impl Drop for ExprKind {
    fn drop(&mut self) {
        // The children are dropped inside `deep`, one level per call, so dropping a tree
        // thousands of levels deep never runs out of stack.
        use ExprKind::*;
        let take = |e: &mut Box<ExprAst>| std::mem::replace(&mut e.kind, Num(0.0));
        match self {
            Num(_) | Name(_) => {}
            Unary(_, a) | Prime(a) | Square(a) | Transpose(a) => {
                let a = take(a);
                deep(|| drop(a))
            }
            Binary(_, a, b) | ElemMul(a, b) => {
                let children = (take(a), take(b));
                deep(|| drop(children))
            }
            Cond(c, a, b) => {
                let children = (take(c), take(a), take(b));
                deep(|| drop(children))
            }
            Call(_, args) => {
                let args = std::mem::take(args);
                deep(|| drop(args))
            }
            Matrix(rows) => {
                let rows = std::mem::take(rows);
                deep(|| drop(rows))
            }
            Index(a, args) => {
                let children = (take(a), std::mem::take(args));
                deep(|| drop(children))
            }
            Delayed { expr, initial, delay } => {
                let children = (take(expr), initial.as_mut().map(take), take(delay));
                deep(|| drop(children))
            }
        }
    }
}
