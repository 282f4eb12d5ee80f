//! Resolved expressions: the data-only DAG that model hands to compile.
//!
//! Owns: the operators ([`UnOp`], [`BinOp`]: symbols, precedence), the [`Term`]s and the
//! [`Expr`] handle over variable ids, with its printing. Names are already resolved here; no
//! phase after model looks a name up. The built-ins are [`super::builtins`], the operators'
//! values [`super::scalar`], the memoised walks over the DAG [`super::dag`].
//!
//! An [`Expr`] is a shared, immutable node (`Arc<Term>`): cloning one is O(1) and a clone is
//! the same node, so `x * x`, an inlined function's parameter used three times or a
//! derivative's reuse of its operands share their subexpressions instead of copying them.
//! Every walk over expressions memoises by node identity ([`Expr::id`]), so a shared node is
//! visited (and its code emitted) once. The constructors are named as the terms
//! (`Expr::Const(1.0)`, `Expr::Binary(op, a, b)`); matching goes through [`Expr::term`].

use super::builtins::Func;
use super::ids::VarId;
use super::number::format_number;
use super::stack::deep;
use std::sync::Arc;

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnOp {
    /// `-a`
    Neg,
    /// `+a`
    Plus,
    /// `!a` (1 when a is tolerantly 0, else 0)
    Not,
}

/// Binary operators (reference section 2.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `a ^ b`, `a ** b` (right-associative)
    Pow,
    /// `a * b`, `a ∙ b`, `a .* b`
    Mul,
    /// `a / b`
    Div,
    /// `a % b`: floored modulo (fmod, then + b when the result is negative)
    Mod,
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a < b` (1 or 0)
    Lt,
    /// `a > b`
    Gt,
    /// `a <= b`
    Le,
    /// `a >= b`
    Ge,
    /// `a == b`, tolerant: |a - b| < 1e-11
    Eq,
    /// `a != b`, tolerant
    Ne,
    /// `a && b` (truth: not tolerantly 0)
    And,
    /// `a || b`
    Or,
}

/// The kinds of expression node; children are shared [`Expr`] handles.
#[derive(Debug)]
pub enum Term {
    /// A number (constants such as `pi` are already folded to numbers).
    Const(f64),
    /// The current value of a variable (`t` and `dt` are variables too).
    Var(VarId),
    /// `x'` for a state x: the sum of its active derivative actions at this stage.
    Deriv(VarId),
    /// A unary operation.
    Unary(UnOp, Expr),
    /// A binary operation.
    Binary(BinOp, Expr, Expr),
    /// `c ? a : b` (c true when not tolerantly 0).
    Cond(Expr, Expr, Expr),
    /// A built-in call; the argument count is within the function's arity.
    Call(Func, Vec<Expr>),
    /// Uniform draw on [0, 1] number `k` of the network: drawn once per integration step
    /// (every RK stage sees the same value) from the run's seeded generator.
    /// `rand(b)` and `rand(a, b)` are lowered to `lerp(Rand, 0, b)` / `lerp(Rand, a, b)`.
    Rand(u32),
    /// The value of delay buffer `k` of the network (held constant within a step).
    Delayed(u32),
    /// Element `k` (column-major) of the result of block `b`.
    BlockOut(u32, u32),
    /// Column `c` of file input `k`, sampled at the step's start time.
    Input(u32, u32),
}

/// A resolved expression: a shared node of the expression DAG (see the module doc).
/// `Send + Sync`, as networks are shared across threads.
#[derive(Clone)]
pub struct Expr(Arc<Term>);

#[allow(non_snake_case)]
impl Expr {
    /// A node of its own for `t`.
    pub fn new(t: Term) -> Expr {
        Expr(Arc::new(t))
    }
    /// [`Term::Const`].
    pub fn Const(v: f64) -> Expr {
        Expr::new(Term::Const(v))
    }
    /// [`Term::Var`].
    pub fn Var(v: VarId) -> Expr {
        Expr::new(Term::Var(v))
    }
    /// [`Term::Deriv`].
    pub fn Deriv(v: VarId) -> Expr {
        Expr::new(Term::Deriv(v))
    }
    /// [`Term::Unary`].
    pub fn Unary(op: UnOp, a: Expr) -> Expr {
        Expr::new(Term::Unary(op, a))
    }
    /// [`Term::Binary`].
    pub fn Binary(op: BinOp, a: Expr, b: Expr) -> Expr {
        Expr::new(Term::Binary(op, a, b))
    }
    /// [`Term::Cond`].
    pub fn Cond(c: Expr, a: Expr, b: Expr) -> Expr {
        Expr::new(Term::Cond(c, a, b))
    }
    /// [`Term::Call`].
    pub fn Call(f: Func, args: Vec<Expr>) -> Expr {
        Expr::new(Term::Call(f, args))
    }
    /// [`Term::Rand`].
    pub fn Rand(k: u32) -> Expr {
        Expr::new(Term::Rand(k))
    }
    /// [`Term::Delayed`].
    pub fn Delayed(k: u32) -> Expr {
        Expr::new(Term::Delayed(k))
    }
    /// [`Term::BlockOut`].
    pub fn BlockOut(b: u32, k: u32) -> Expr {
        Expr::new(Term::BlockOut(b, k))
    }
    /// [`Term::Input`].
    pub fn Input(k: u32, c: u32) -> Expr {
        Expr::new(Term::Input(k, c))
    }

    /// The node's term.
    #[inline]
    pub fn term(&self) -> &Term {
        &self.0
    }

    /// The node's identity: equal for clones of one node, distinct for distinct live nodes.
    #[inline]
    pub fn id(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }

    /// Whether another handle to this node exists. A node that is not shared has one
    /// parent, so a walk that reaches its parent once reaches it once: walks memoise only
    /// shared nodes.
    #[inline]
    pub fn is_shared(&self) -> bool {
        Arc::strong_count(&self.0) > 1
    }

    /// Whether both are the same node.
    #[inline]
    pub fn same(&self, other: &Expr) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// The constant, when this is one.
    #[inline]
    pub fn as_const(&self) -> Option<f64> {
        match self.term() {
            Term::Const(v) => Some(*v),
            _ => None,
        }
    }

    /// Number of children.
    pub fn arity(&self) -> usize {
        match self.term() {
            Term::Unary(..) => 1,
            Term::Binary(..) => 2,
            Term::Cond(..) => 3,
            Term::Call(_, args) => args.len(),
            _ => 0,
        }
    }

    /// Child `i` (operands in order; a condition before its branches).
    pub fn child(&self, i: usize) -> Option<&Expr> {
        match (self.term(), i) {
            (Term::Unary(_, a), 0) | (Term::Binary(_, a, _), 0) | (Term::Cond(a, _, _), 0) => Some(a),
            (Term::Binary(_, _, b), 1) | (Term::Cond(_, b, _), 1) => Some(b),
            (Term::Cond(_, _, c), 2) => Some(c),
            (Term::Call(_, args), i) => args.get(i),
            _ => None,
        }
    }

    /// The same operation over new children (as many as [`Expr::arity`]); this very node
    /// when every child is the same node as before.
    pub fn with_children(&self, kids: Vec<Expr>) -> Expr {
        debug_assert_eq!(kids.len(), self.arity());
        if kids.iter().enumerate().all(|(i, k)| self.child(i).is_some_and(|c| c.same(k))) {
            return self.clone();
        }
        let mut it = kids.into_iter();
        let mut next = || it.next().expect("arity");
        match self.term() {
            Term::Unary(op, _) => Expr::Unary(*op, next()),
            Term::Binary(op, _, _) => {
                let a = next();
                Expr::Binary(*op, a, next())
            }
            Term::Cond(..) => {
                let (c, a) = (next(), next());
                Expr::Cond(c, a, next())
            }
            Term::Call(f, args) => Expr::Call(*f, (0..args.len()).map(|_| next()).collect()),
            _ => self.clone(),
        }
    }

    /// Calls `f` on every variable this expression reads (`Var` and `Deriv`, with a flag
    /// telling which), once per distinct node.
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId, bool)) {
        super::dag::post_order(std::slice::from_ref(self), |e| match e.term() {
            Term::Var(v) => f(*v, false),
            Term::Deriv(v) => f(*v, true),
            _ => {}
        })
    }
}

impl std::ops::Deref for Expr {
    type Target = Term;
    #[inline]
    fn deref(&self) -> &Term {
        &self.0
    }
}

impl std::fmt::Debug for Expr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = self.display(&|v| format!("v{}", v.0));
        f.write_str(&text)
    }
}

impl UnOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            UnOp::Neg => "-",
            UnOp::Plus => "+",
            UnOp::Not => "!",
        }
    }
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        use BinOp::*;
        match self {
            Pow => "^",
            Mul => "*",
            Div => "/",
            Mod => "%",
            Add => "+",
            Sub => "-",
            Lt => "<",
            Gt => ">",
            Le => "<=",
            Ge => ">=",
            Eq => "==",
            Ne => "!=",
            And => "&&",
            Or => "||",
        }
    }
}

impl BinOp {
    /// Binding strength (reference 2.1): higher binds tighter.
    pub fn precedence(self) -> u8 {
        use BinOp::*;
        match self {
            Pow => 9,
            Mul | Div | Mod => 7,
            Add | Sub => 6,
            Lt | Gt | Le | Ge => 5,
            Eq | Ne => 4,
            And => 3,
            Or => 2,
        }
    }
}

/// Printing stops after about this many characters (a DAG can print exponentially long).
const PRINT_LIMIT: usize = 100_000;

impl Expr {
    /// Prints the expression with the fewest parentheses that keep its meaning, naming
    /// variables through `name` (cut with `…` past [`PRINT_LIMIT`] characters: a shared
    /// node prints once per use).
    pub fn display(&self, name: &dyn Fn(VarId) -> String) -> String {
        let mut left = PRINT_LIMIT;
        self.show(name, 0, &mut left)
    }

    fn show(&self, name: &dyn Fn(VarId) -> String, outer: u8, left: &mut usize) -> String {
        if *left == 0 {
            return "…".into();
        }
        let s = deep(|| self.show_here(name, outer, left));
        // What this level adds: a leaf's text, an operator's few characters.
        *left = left.saturating_sub(if self.arity() == 0 { s.len() } else { 3 });
        s
    }

    fn show_here(&self, name: &dyn Fn(VarId) -> String, outer: u8, left: &mut usize) -> String {
        let (text, prec) = match self.term() {
            Term::Const(v) => (format_number(*v), if *v < 0.0 { 8 } else { 10 }),
            Term::Var(v) => (name(*v), 10),
            Term::Deriv(v) => (format!("{}'", name(*v)), 10),
            Term::Unary(op, a) => (format!("{}{}", op.symbol(), a.show(name, 9, left)), 8),
            Term::Binary(op, a, b) => {
                let p = op.precedence();
                // Left-associative levels need a tighter right side; `^` is right-associative.
                let (lp, rp) = if *op == BinOp::Pow { (p + 1, p) } else { (p, p + 1) };
                let a = a.show(name, lp, left);
                (format!("{a} {} {}", op.symbol(), b.show(name, rp, left)), p)
            }
            Term::Cond(c, a, b) => {
                let (c, a) = (c.show(name, 2, left), a.show(name, 1, left));
                (format!("{c} ? {a} : {}", b.show(name, 1, left)), 1)
            }
            Term::Call(f, args) => {
                let a: Vec<String> = args.iter().map(|x| x.show(name, 0, left)).collect();
                (format!("{}({})", f.name(), a.join(", ")), 10)
            }
            Term::Rand(k) => (format!("rand#{k}()"), 10),
            Term::Delayed(k) => (format!("delayed#{k}"), 10),
            Term::BlockOut(b, k) => (format!("block#{b}[{k}]"), 10),
            Term::Input(k, c) => (format!("input#{k}[{c}]"), 10),
        };
        if prec < outer {
            format!("({text})")
        } else {
            text
        }
    }
}

impl PartialEq for Expr {
    /// Structural equality (the same node is equal at once; a pair of nodes is compared once).
    fn eq(&self, other: &Expr) -> bool {
        super::dag::same_structure(self, other)
    }
}

impl Drop for Term {
    /// Drops the children this node owns alone one after the other (not recursively), so a
    /// chain of any length is freed without a deep stack.
    fn drop(&mut self) {
        let mut owned = Vec::new();
        self.take_owned(&mut owned);
        while let Some(e) = owned.pop() {
            if let Some(mut t) = Arc::into_inner(e.0) {
                t.take_owned(&mut owned);
            }
        }
    }
}

impl Term {
    /// Moves out the children held by this node alone (leaving constants).
    fn take_owned(&mut self, out: &mut Vec<Expr>) {
        let mut take = |e: &mut Expr| {
            if Arc::strong_count(&e.0) == 1 && e.arity() > 0 {
                out.push(std::mem::replace(e, leaf()));
            }
        };
        match self {
            Term::Unary(_, a) => take(a),
            Term::Binary(_, a, b) => {
                take(a);
                take(b)
            }
            Term::Cond(c, a, b) => {
                take(c);
                take(a);
                take(b)
            }
            Term::Call(_, args) => args.iter_mut().for_each(take),
            _ => {}
        }
    }
}

/// The shared placeholder a dropped node leaves behind.
fn leaf() -> Expr {
    static LEAF: std::sync::OnceLock<Expr> = std::sync::OnceLock::new();
    LEAF.get_or_init(|| Expr::Const(0.0)).clone()
}
