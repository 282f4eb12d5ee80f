//! Resolved expressions: the data-only tree that model hands to compile.
//!
//! Owns: the operators ([`UnOp`], [`BinOp`]: symbols, precedence) and the [`Expr`] tree over
//! variable ids, with its printing. Names are already resolved here; no phase after model
//! looks a name up. The built-ins are [`super::builtins`], the operators' values
//! [`super::scalar`].

use super::builtins::Func;
use super::ids::VarId;
use super::number::format_number;
use super::stack::deep;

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

/// A resolved expression. Cloning, comparing and dropping one are ordinary (the derived
/// meaning), written out only to run through [`deep`] at every level.
#[derive(Debug)]
pub enum Expr {
    /// A number (constants such as `pi` are already folded to numbers).
    Const(f64),
    /// The current value of a variable (`t` and `dt` are variables too).
    Var(VarId),
    /// `x'` for a state x: the sum of its active derivative actions at this stage.
    Deriv(VarId),
    /// A unary operation.
    Unary(UnOp, Box<Expr>),
    /// A binary operation.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `c ? a : b` (c true when not tolerantly 0).
    Cond(Box<Expr>, Box<Expr>, Box<Expr>),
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

impl Expr {
    /// Calls `f` on every variable this expression reads (`Var` and `Deriv`, with a flag
    /// telling which).
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId, bool)) {
        deep(|| match self {
            Expr::Const(_) | Expr::Rand(_) | Expr::Delayed(_) | Expr::BlockOut(..) | Expr::Input(..) => {}
            Expr::Var(v) => f(*v, false),
            Expr::Deriv(v) => f(*v, true),
            Expr::Unary(_, a) => a.visit_vars(f),
            Expr::Binary(_, a, b) => {
                a.visit_vars(f);
                b.visit_vars(f);
            }
            Expr::Cond(c, a, b) => {
                c.visit_vars(f);
                a.visit_vars(f);
                b.visit_vars(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.visit_vars(f)),
        })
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

impl Expr {
    /// Prints the expression with the fewest parentheses that keep its meaning, naming
    /// variables through `name`.
    pub fn display(&self, name: &dyn Fn(VarId) -> String) -> String {
        self.show(name, 0)
    }

    fn show(&self, name: &dyn Fn(VarId) -> String, outer: u8) -> String {
        deep(|| self.show_here(name, outer))
    }

    fn show_here(&self, name: &dyn Fn(VarId) -> String, outer: u8) -> String {
        let (text, prec) = match self {
            Expr::Const(v) => (format_number(*v), if *v < 0.0 { 8 } else { 10 }),
            Expr::Var(v) => (name(*v), 10),
            Expr::Deriv(v) => (format!("{}'", name(*v)), 10),
            Expr::Unary(op, a) => (format!("{}{}", op.symbol(), a.show(name, 9)), 8),
            Expr::Binary(op, a, b) => {
                let p = op.precedence();
                // Left-associative levels need a tighter right side; `^` is right-associative.
                let (lp, rp) = if *op == BinOp::Pow { (p + 1, p) } else { (p, p + 1) };
                (format!("{} {} {}", a.show(name, lp), op.symbol(), b.show(name, rp)), p)
            }
            Expr::Cond(c, a, b) => (format!("{} ? {} : {}", c.show(name, 2), a.show(name, 1), b.show(name, 1)), 1),
            Expr::Call(f, args) => {
                let a: Vec<String> = args.iter().map(|x| x.show(name, 0)).collect();
                (format!("{}({})", f.name(), a.join(", ")), 10)
            }
            Expr::Rand(k) => (format!("rand#{k}()"), 10),
            Expr::Delayed(k) => (format!("delayed#{k}"), 10),
            Expr::BlockOut(b, k) => (format!("block#{b}[{k}]"), 10),
            Expr::Input(k, c) => (format!("input#{k}[{c}]"), 10),
        };
        if prec < outer {
            format!("({text})")
        } else {
            text
        }
    }
}

impl Clone for Expr {
    fn clone(&self) -> Expr {
        use Expr::*;
        deep(|| match self {
            Const(v) => Const(*v),
            Var(v) => Var(*v),
            Deriv(v) => Deriv(*v),
            Unary(op, a) => Unary(*op, a.clone()),
            Binary(op, a, b) => Binary(*op, a.clone(), b.clone()),
            Cond(c, a, b) => Cond(c.clone(), a.clone(), b.clone()),
            Call(f, args) => Call(*f, args.clone()),
            Rand(k) => Rand(*k),
            Delayed(k) => Delayed(*k),
            BlockOut(b, k) => BlockOut(*b, *k),
            Input(k, c) => Input(*k, *c),
        })
    }
}

impl PartialEq for Expr {
    fn eq(&self, other: &Expr) -> bool {
        use Expr::*;
        deep(|| match (self, other) {
            (Const(x), Const(y)) => x == y,
            (Var(x), Var(y)) | (Deriv(x), Deriv(y)) => x == y,
            (Unary(o, a), Unary(p, b)) => o == p && a == b,
            (Binary(o, a, b), Binary(p, c, d)) => o == p && a == c && b == d,
            (Cond(c, a, b), Cond(d, e, f)) => c == d && a == e && b == f,
            (Call(f, a), Call(g, b)) => f == g && a == b,
            (Rand(x), Rand(y)) | (Delayed(x), Delayed(y)) => x == y,
            (BlockOut(a, b), BlockOut(c, d)) | (Input(a, b), Input(c, d)) => a == c && b == d,
            _ => false,
        })
    }
}

impl Drop for Expr {
    fn drop(&mut self) {
        // A child with children of its own is dropped inside `deep`, one level per call;
        // leaves are left to the ordinary drop.
        fn sub(e: &mut Expr) {
            if matches!(e, Expr::Unary(..) | Expr::Binary(..) | Expr::Cond(..) | Expr::Call(..)) {
                let e = std::mem::replace(e, Expr::Const(0.0));
                deep(|| drop(e))
            }
        }
        match self {
            Expr::Unary(_, a) => sub(a),
            Expr::Binary(_, a, b) => {
                sub(a);
                sub(b)
            }
            Expr::Cond(c, a, b) => {
                sub(c);
                sub(a);
                sub(b)
            }
            Expr::Call(_, args) => args.iter_mut().for_each(sub),
            _ => {}
        }
    }
}
