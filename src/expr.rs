//! Resolved expressions: the data-only tree that model hands to compile.
//!
//! Owns: operators, the table of built-in functions (names, arity) and the [`Expr`] tree over
//! variable ids. Names are already resolved here; no phase after model looks a name up.
//! Evaluation lives in `vm`; this module only describes.

use crate::model::network::VarId;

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

/// Built-in functions (reference section 2.3, scalar part).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// sin
    Sin,
    /// cos
    Cos,
    /// tan
    Tan,
    /// asin
    Asin,
    /// acos
    Acos,
    /// atan
    Atan,
    /// sinh
    Sinh,
    /// cosh
    Cosh,
    /// tanh
    Tanh,
    /// exp
    Exp,
    /// exp2
    Exp2,
    /// natural log
    Ln,
    /// log10
    Log10,
    /// sqrt, `√`
    Sqrt,
    /// 1/sqrt
    Invsqrt,
    /// abs
    Abs,
    /// floor
    Floor,
    /// ceil
    Ceil,
    /// C round: halves away from zero
    Round,
    /// error function
    Erf,
    /// sign by the sign bit: sign(0) = 1, sign(-0) = -1
    Sign,
    /// atan2(y, x)
    Atan2,
    /// pow(a, b)
    Pow,
    /// copysign(a, b)
    Csign,
    /// hypot(a, b); hypot(a) is |a| for a scalar
    Hypot,
    /// min(a, b); min(a) is a for a scalar
    Min,
    /// max(a, b); max(a) is a for a scalar
    Max,
    /// clip(x, lo, hi)
    Clip,
    /// cycle(x, lo, hi): wrap into [lo, hi]
    Cycle,
    /// lerp(a, lo, hi) = lo + (hi - lo) * a
    Lerp,
}

impl Func {
    /// Looks a built-in up by the name written in a `.cdn` expression, with its allowed
    /// argument counts (min, max).
    pub fn lookup(name: &str) -> Option<(Func, usize, usize)> {
        use Func::*;
        let f = match name {
            "sin" => (Sin, 1, 1),
            "cos" => (Cos, 1, 1),
            "tan" => (Tan, 1, 1),
            "asin" => (Asin, 1, 1),
            "acos" => (Acos, 1, 1),
            "atan" => (Atan, 1, 1),
            "sinh" => (Sinh, 1, 1),
            "cosh" => (Cosh, 1, 1),
            "tanh" => (Tanh, 1, 1),
            "exp" => (Exp, 1, 1),
            "exp2" => (Exp2, 1, 1),
            "ln" => (Ln, 1, 1),
            "log10" => (Log10, 1, 1),
            "sqrt" | "√" => (Sqrt, 1, 1),
            "invsqrt" => (Invsqrt, 1, 1),
            "abs" => (Abs, 1, 1),
            "floor" => (Floor, 1, 1),
            "ceil" => (Ceil, 1, 1),
            "round" => (Round, 1, 1),
            "erf" => (Erf, 1, 1),
            "sign" => (Sign, 1, 1),
            "atan2" => (Atan2, 2, 2),
            "pow" => (Pow, 2, 2),
            "csign" => (Csign, 2, 2),
            "hypot" => (Hypot, 1, 2),
            "min" => (Min, 1, 2),
            "max" => (Max, 1, 2),
            "clip" => (Clip, 3, 3),
            "cycle" => (Cycle, 3, 3),
            "lerp" => (Lerp, 3, 3),
            _ => return None,
        };
        Some(f)
    }

    /// All built-in names, for "did you mean" hints.
    pub const NAMES: &'static [&'static str] = &[
        "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "exp2", "ln", "log10", "sqrt",
        "invsqrt", "abs", "floor", "ceil", "round", "erf", "sign", "atan2", "pow", "csign", "hypot", "min", "max",
        "clip", "cycle", "lerp", "rand",
    ];
}

/// A resolved expression.
#[derive(Clone, Debug, PartialEq)]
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
        match self {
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
        }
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

impl Func {
    /// The name as written in `.cdn`.
    pub fn name(self) -> String {
        format!("{self:?}").to_lowercase()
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
        let (text, prec) = match self {
            Expr::Const(v) => (crate::model::expand::format_number(*v), if *v < 0.0 { 8 } else { 10 }),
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
