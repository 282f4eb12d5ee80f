//! Scalar semantics of every operator and built-in (reference section 2), shared by the
//! interpreter and by compile-time constant folding so both give bit-identical results.
//!
//! All transcendental functions come from `libm`, never from the platform, so output is the
//! same on every machine.

use crate::compile::program::{Fn1, Fn2, Fn3};

/// The tolerance of `==`, `!=` and of truth tests.
pub const EQ_TOL: f64 = 1e-11;

/// 1.0 or 0.0.
#[inline(always)]
pub fn b2f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// A value is true when it is not tolerantly 0 (NaN counts as true).
#[inline(always)]
pub fn truth(x: f64) -> bool {
    !(x.abs() < EQ_TOL)
}

/// Tolerant equality: `|a - b| < 1e-11` (so `inf == inf` is false, as in Codyn).
#[inline(always)]
pub fn eq(a: f64, b: f64) -> f64 {
    b2f((a - b).abs() < EQ_TOL)
}

/// Tolerant inequality.
#[inline(always)]
pub fn ne(a: f64, b: f64) -> f64 {
    b2f(!((a - b).abs() < EQ_TOL))
}

/// `!a`.
#[inline(always)]
pub fn not(a: f64) -> f64 {
    b2f(!truth(a))
}

/// Floored modulo: `fmod`, then `+ b` when the result is negative and `b` positive.
#[inline]
pub fn fmod_floored(a: f64, b: f64) -> f64 {
    let r = libm::fmod(a, b);
    if r < 0.0 && b > 0.0 {
        r + b
    } else {
        r
    }
}

/// `sign` by the sign bit: `sign(0) = 1`, `sign(-0) = -1`.
#[inline]
pub fn sign(a: f64) -> f64 {
    if a.is_sign_negative() {
        -1.0
    } else {
        1.0
    }
}

/// `cycle(x, lo, hi)`: wraps into `[lo, hi]`.
#[inline]
pub fn cycle(x: f64, lo: f64, hi: f64) -> f64 {
    if x > hi {
        lo + libm::fmod(x - lo, hi - lo)
    } else if x < lo {
        hi - libm::fmod(lo - x, hi - lo)
    } else {
        x
    }
}

/// `clip(x, lo, hi)`.
#[inline]
pub fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// `lerp(a, lo, hi) = lo + (hi - lo) * a`.
#[inline]
pub fn lerp(a: f64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * a
}

/// `min(a, b) = a < b ? a : b`.
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `max(a, b) = a > b ? a : b`.
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// A one-argument built-in.
#[inline]
pub fn call1(f: Fn1, a: f64) -> f64 {
    use Fn1::*;
    match f {
        Sin => libm::sin(a),
        Cos => libm::cos(a),
        Tan => libm::tan(a),
        Asin => libm::asin(a),
        Acos => libm::acos(a),
        Atan => libm::atan(a),
        Sinh => libm::sinh(a),
        Cosh => libm::cosh(a),
        Tanh => libm::tanh(a),
        Exp => libm::exp(a),
        Exp2 => libm::exp2(a),
        Ln => libm::log(a),
        Log10 => libm::log10(a),
        Sqrt => libm::sqrt(a),
        Invsqrt => 1.0 / libm::sqrt(a),
        Abs => libm::fabs(a),
        Floor => libm::floor(a),
        Ceil => libm::ceil(a),
        Round => libm::round(a),
        Erf => libm::erf(a),
        Sign => sign(a),
    }
}

/// A two-argument built-in.
#[inline]
pub fn call2(f: Fn2, a: f64, b: f64) -> f64 {
    match f {
        Fn2::Atan2 => libm::atan2(a, b),
        Fn2::Pow => libm::pow(a, b),
        Fn2::Csign => libm::copysign(a, b),
        Fn2::Hypot => libm::hypot(a, b),
        Fn2::Min => min(a, b),
        Fn2::Max => max(a, b),
    }
}

/// A three-argument built-in.
#[inline]
pub fn call3(f: Fn3, a: f64, b: f64, c: f64) -> f64 {
    match f {
        Fn3::Clip => clip(a, b, c),
        Fn3::Cycle => cycle(a, b, c),
        Fn3::Lerp => lerp(a, b, c),
    }
}

/// A unary operator of the expression tree.
pub fn unop(op: crate::expr::UnOp, a: f64) -> f64 {
    use crate::expr::UnOp::*;
    match op {
        Neg => -a,
        Plus => a,
        Not => not(a),
    }
}

/// A binary operator of the expression tree.
pub fn binop(op: crate::expr::BinOp, a: f64, b: f64) -> f64 {
    use crate::expr::BinOp::*;
    match op {
        Pow => libm::pow(a, b),
        Mul => a * b,
        Div => a / b,
        Mod => fmod_floored(a, b),
        Add => a + b,
        Sub => a - b,
        Lt => b2f(a < b),
        Gt => b2f(a > b),
        Le => b2f(a <= b),
        Ge => b2f(a >= b),
        Eq => eq(a, b),
        Ne => ne(a, b),
        And => b2f(truth(a) && truth(b)),
        Or => b2f(truth(a) || truth(b)),
    }
}

/// How a built-in of the expression tree maps onto the instruction set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lowered {
    /// The value of the (single) argument itself: `min(a)`, `max(a)`.
    Identity,
    /// A one-argument built-in.
    F1(Fn1),
    /// A two-argument built-in.
    F2(Fn2),
    /// A three-argument built-in.
    F3(Fn3),
}

/// Lowers a built-in called with `n` arguments (`n` already checked against its arity).
pub fn lower(f: crate::expr::Func, n: usize) -> Lowered {
    use crate::expr::Func as F;
    use Lowered::*;
    match (f, n) {
        (F::Min | F::Max, 1) => Identity,
        (F::Hypot, 1) => F1(Fn1::Abs),
        (F::Sin, _) => F1(Fn1::Sin),
        (F::Cos, _) => F1(Fn1::Cos),
        (F::Tan, _) => F1(Fn1::Tan),
        (F::Asin, _) => F1(Fn1::Asin),
        (F::Acos, _) => F1(Fn1::Acos),
        (F::Atan, _) => F1(Fn1::Atan),
        (F::Sinh, _) => F1(Fn1::Sinh),
        (F::Cosh, _) => F1(Fn1::Cosh),
        (F::Tanh, _) => F1(Fn1::Tanh),
        (F::Exp, _) => F1(Fn1::Exp),
        (F::Exp2, _) => F1(Fn1::Exp2),
        (F::Ln, _) => F1(Fn1::Ln),
        (F::Log10, _) => F1(Fn1::Log10),
        (F::Sqrt, _) => F1(Fn1::Sqrt),
        (F::Invsqrt, _) => F1(Fn1::Invsqrt),
        (F::Abs, _) => F1(Fn1::Abs),
        (F::Floor, _) => F1(Fn1::Floor),
        (F::Ceil, _) => F1(Fn1::Ceil),
        (F::Round, _) => F1(Fn1::Round),
        (F::Erf, _) => F1(Fn1::Erf),
        (F::Sign, _) => F1(Fn1::Sign),
        (F::Atan2, _) => F2(Fn2::Atan2),
        (F::Pow, _) => F2(Fn2::Pow),
        (F::Csign, _) => F2(Fn2::Csign),
        (F::Hypot, _) => F2(Fn2::Hypot),
        (F::Min, _) => F2(Fn2::Min),
        (F::Max, _) => F2(Fn2::Max),
        (F::Clip, _) => F3(Fn3::Clip),
        (F::Cycle, _) => F3(Fn3::Cycle),
        (F::Lerp, _) => F3(Fn3::Lerp),
    }
}

/// A built-in on constant arguments (arity already checked).
pub fn call(f: crate::expr::Func, args: &[f64]) -> f64 {
    match (lower(f, args.len()), args) {
        (Lowered::Identity, [a, ..]) => *a,
        (Lowered::F1(g), [a, ..]) => call1(g, *a),
        (Lowered::F2(g), [a, b, ..]) => call2(g, *a, *b),
        (Lowered::F3(g), [a, b, c, ..]) => call3(g, *a, *b, *c),
        _ => f64::NAN,
    }
}
