//! The built-in functions: one table that expressions, compile and the vm all read.
//!
//! Owns [`Func`] (a built-in's identity, in `Expr::Call` and in the call instructions) and
//! [`BUILTINS`], one row per built-in: the name written in `.cdn`, the argument counts it
//! takes, the instruction a call becomes ([`Opcode`]) and its evaluation ([`Eval`]: `libm`
//! for everything transcendental, the [`super::scalar`] functions otherwise). Name lookup,
//! "did you mean" names, lowering a call to an instruction ([`lower`]), constant folding
//! ([`call`]) and the interpreter ([`call1`], [`call2`], [`call3`]) all go through the table,
//! so a built-in is added in one row. `rand` is the one built-in name outside it: a draw is
//! an expression of its own (`Expr::Rand`).

use super::scalar;

/// Built-in functions (reference section 2.3, scalar part), in table order.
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

/// The instruction a call with all its arguments becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opcode {
    /// `Instr::Call1`.
    Call1,
    /// `Instr::Call2`.
    Call2,
    /// `Instr::Call3`.
    Call3,
    /// `Instr::Pow`, the instruction of `a ^ b` (the same `libm::pow`).
    Pow,
}

/// The evaluation of a call with all its arguments.
#[derive(Clone, Copy, Debug)]
pub enum Eval {
    /// `f(a)`.
    Unary(fn(f64) -> f64),
    /// `f(a, b)`.
    Binary(fn(f64, f64) -> f64),
    /// `f(a, b, c)`.
    Ternary(fn(f64, f64, f64) -> f64),
}

/// What a call with one argument means for a built-in that takes one or two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Short {
    /// The argument itself (`min(a)`, `max(a)`).
    Identity,
    /// This one-argument built-in of it (`hypot(a)` is `abs(a)`).
    As(Func),
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// The function (its row is `BUILTINS[func as usize]`).
    pub func: Func,
    /// The name written in `.cdn` (and in listings).
    pub name: &'static str,
    /// Another accepted spelling (`√` for `sqrt`).
    pub alias: Option<&'static str>,
    /// Fewest arguments.
    pub min_args: usize,
    /// Most arguments: the count [`Builtin::opcode`] and [`Builtin::eval`] are for.
    pub max_args: usize,
    /// The instruction of a call with `max_args` arguments.
    pub opcode: Opcode,
    /// The value of a call with `max_args` arguments.
    pub eval: Eval,
    /// The meaning of a one-argument call when `min_args < max_args`.
    pub short: Option<Short>,
}

const fn f1(func: Func, name: &'static str, eval: fn(f64) -> f64) -> Builtin {
    Builtin {
        func,
        name,
        alias: None,
        min_args: 1,
        max_args: 1,
        opcode: Opcode::Call1,
        eval: Eval::Unary(eval),
        short: None,
    }
}

const fn f2(func: Func, name: &'static str, eval: fn(f64, f64) -> f64) -> Builtin {
    let eval = Eval::Binary(eval);
    Builtin { func, name, alias: None, min_args: 2, max_args: 2, opcode: Opcode::Call2, eval, short: None }
}

const fn f3(func: Func, name: &'static str, eval: fn(f64, f64, f64) -> f64) -> Builtin {
    let eval = Eval::Ternary(eval);
    Builtin { func, name, alias: None, min_args: 3, max_args: 3, opcode: Opcode::Call3, eval, short: None }
}

/// A two-argument built-in that also takes one argument, meaning `short`.
const fn f12(func: Func, name: &'static str, eval: fn(f64, f64) -> f64, short: Short) -> Builtin {
    Builtin { min_args: 1, short: Some(short), ..f2(func, name, eval) }
}

/// Every built-in, indexed by [`Func`]; the order is also the order of "did you mean" names.
pub const BUILTINS: [Builtin; 30] = {
    use Func::*;
    [
        f1(Sin, "sin", libm::sin),
        f1(Cos, "cos", libm::cos),
        f1(Tan, "tan", libm::tan),
        f1(Asin, "asin", libm::asin),
        f1(Acos, "acos", libm::acos),
        f1(Atan, "atan", libm::atan),
        f1(Sinh, "sinh", libm::sinh),
        f1(Cosh, "cosh", libm::cosh),
        f1(Tanh, "tanh", libm::tanh),
        f1(Exp, "exp", libm::exp),
        f1(Exp2, "exp2", libm::exp2),
        f1(Ln, "ln", libm::log),
        f1(Log10, "log10", libm::log10),
        Builtin { alias: Some("√"), ..f1(Sqrt, "sqrt", libm::sqrt) },
        f1(Invsqrt, "invsqrt", scalar::invsqrt),
        f1(Abs, "abs", libm::fabs),
        f1(Floor, "floor", libm::floor),
        f1(Ceil, "ceil", libm::ceil),
        f1(Round, "round", libm::round),
        f1(Erf, "erf", libm::erf),
        f1(Sign, "sign", scalar::sign),
        f2(Atan2, "atan2", libm::atan2),
        Builtin { opcode: Opcode::Pow, ..f2(Pow, "pow", libm::pow) },
        f2(Csign, "csign", libm::copysign),
        f12(Hypot, "hypot", libm::hypot, Short::As(Abs)),
        f12(Min, "min", scalar::min, Short::Identity),
        f12(Max, "max", scalar::max, Short::Identity),
        f3(Clip, "clip", scalar::clip),
        f3(Cycle, "cycle", scalar::cycle),
        f3(Lerp, "lerp", scalar::lerp),
    ]
};

/// The built-in name outside the table (see the module doc).
pub const RAND: &str = "rand";

impl Func {
    /// The function's row of [`BUILTINS`].
    #[inline(always)]
    pub fn builtin(self) -> &'static Builtin {
        &BUILTINS[self as usize]
    }

    /// Looks a built-in up by the name written in a `.cdn` expression, with its allowed
    /// argument counts (min, max).
    pub fn lookup(name: &str) -> Option<(Func, usize, usize)> {
        let b = BUILTINS.iter().find(|b| b.name == name || b.alias == Some(name))?;
        Some((b.func, b.min_args, b.max_args))
    }

    /// Every built-in name, `rand` last, for "did you mean" hints.
    pub fn names() -> impl Iterator<Item = &'static str> {
        BUILTINS.iter().map(|b| b.name).chain([RAND])
    }

    /// The name as written in `.cdn`.
    pub fn name(self) -> &'static str {
        self.builtin().name
    }
}

/// How a call of a built-in becomes an instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lowered {
    /// The value of the (single) argument itself: `min(a)`, `max(a)`.
    Identity,
    /// `Instr::Call1` of this built-in.
    Call1(Func),
    /// `Instr::Call2` of this built-in.
    Call2(Func),
    /// `Instr::Call3` of this built-in.
    Call3(Func),
    /// `Instr::Pow`.
    Pow,
}

/// Lowers a built-in called with `n` arguments (`n` already checked against its arity).
pub fn lower(f: Func, n: usize) -> Lowered {
    let b = f.builtin();
    match b.short {
        Some(Short::Identity) if n == 1 => return Lowered::Identity,
        Some(Short::As(g)) if n == 1 => return lower(g, 1),
        _ => {}
    }
    match b.opcode {
        Opcode::Call1 => Lowered::Call1(f),
        Opcode::Call2 => Lowered::Call2(f),
        Opcode::Call3 => Lowered::Call3(f),
        Opcode::Pow => Lowered::Pow,
    }
}

/// A built-in on constant arguments (arity already checked): exactly what the instruction
/// it lowers to computes.
pub fn call(f: Func, args: &[f64]) -> f64 {
    match (lower(f, args.len()), args) {
        (Lowered::Identity, [a, ..]) => *a,
        (Lowered::Call1(g), [a, ..]) => call1(g, *a),
        (Lowered::Call2(g), [a, b, ..]) => call2(g, *a, *b),
        (Lowered::Pow, [a, b, ..]) => libm::pow(*a, *b),
        (Lowered::Call3(g), [a, b, c, ..]) => call3(g, *a, *b, *c),
        _ => f64::NAN,
    }
}

/// A built-in that takes one argument (NaN for any other: never emitted).
#[inline(always)]
pub fn call1(f: Func, a: f64) -> f64 {
    match f.builtin().eval {
        Eval::Unary(g) => g(a),
        _ => f64::NAN,
    }
}

/// A built-in that takes two arguments (NaN for any other: never emitted).
#[inline(always)]
pub fn call2(f: Func, a: f64, b: f64) -> f64 {
    match f.builtin().eval {
        Eval::Binary(g) => g(a, b),
        _ => f64::NAN,
    }
}

/// A built-in that takes three arguments (NaN for any other: never emitted).
#[inline(always)]
pub fn call3(f: Func, a: f64, b: f64, c: f64) -> f64 {
    match f.builtin().eval {
        Eval::Ternary(g) => g(a, b, c),
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_indexed_by_func_and_consistent() {
        for (i, b) in BUILTINS.iter().enumerate() {
            assert_eq!(b.func as usize, i, "{}", b.name);
            assert_eq!(format!("{:?}", b.func).to_lowercase(), b.name);
            let arity = match b.eval {
                Eval::Unary(_) => 1,
                Eval::Binary(_) => 2,
                Eval::Ternary(_) => 3,
            };
            let op_arity = match b.opcode {
                Opcode::Call1 => 1,
                Opcode::Call2 | Opcode::Pow => 2,
                Opcode::Call3 => 3,
            };
            assert_eq!((arity, op_arity), (b.max_args, b.max_args), "{}", b.name);
            assert_eq!(b.short.is_some(), b.min_args < b.max_args, "{}", b.name);
        }
    }
}
