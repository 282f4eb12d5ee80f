//! Scalar semantics of every operator (reference section 2) and of the built-ins that are
//! not a single `libm` function, shared by the interpreter and by compile-time constant
//! folding so both give bit-identical results.
//!
//! All transcendental functions come from `libm`, never from the platform, so output is the
//! same on every machine. The built-ins' table ([`super::builtins`]) names these functions.

use super::expr::{BinOp, UnOp};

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

/// Codyn's modulo: `fmod`, then `+ b` whenever the result is negative (codyn-language.md 2.1),
/// so `-7 % 3` is 2 (floored) but `-7 % -3` is -4 and `7 % -3` is 1.
#[inline]
pub fn fmod_floored(a: f64, b: f64) -> f64 {
    let r = libm::fmod(a, b);
    if r < 0.0 {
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

/// `invsqrt(a) = 1 / sqrt(a)`.
#[inline]
pub fn invsqrt(a: f64) -> f64 {
    1.0 / libm::sqrt(a)
}

/// A unary operator of the expression tree.
pub fn unop(op: UnOp, a: f64) -> f64 {
    use UnOp::*;
    match op {
        Neg => -a,
        Plus => a,
        Not => not(a),
    }
}

/// A binary operator of the expression tree.
pub fn binop(op: BinOp, a: f64, b: f64) -> f64 {
    use BinOp::*;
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
