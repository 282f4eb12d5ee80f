//! Runtime error constructors, and the table of their codes.
//!
//! Owns the wording of every diagnostic a run reports (E4xx):
//!
//! - `E401` a state became NaN or infinite.
//! - `E402` `inv` or `linsolve` of a singular matrix.
//! - `E403` `pinv`: the singular value decomposition did not converge (a matrix with NaN or
//!   infinite elements).
//!
//! The vm reports a failed matrix operation as plain data (`vm::linalg::MatError`); the
//! runner turns it into E402/E403 with the time and the operation's span.

use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// E401, with a hint for the cause: NaN comes from an operation outside its domain, an
/// infinity from growth without bound or a division by zero.
pub fn non_finite(path: &str, value: f64, t: f64, span: Span) -> Diagnostic {
    let hint = if value.is_nan() {
        "NaN comes from an operation outside its domain (`ln` or `sqrt` of a negative number, \
         `0/0`, `inf - inf`, `asin` beyond ±1) or from an input that was already NaN; check what \
         the equation reads at this time"
    } else {
        "the state grew without bound, or an operation gave an infinity (a division by zero, \
         `ln(0)`, `exp` of a large number); check the equation (a stiff one may need a smaller step)"
    };
    Diagnostic::error("E401", format!("state `{path}` became {value} at t = {t}"), span)
        .label(format!("the equation of `{path}`"))
        .hint(hint)
}

/// E402.
pub fn singular(op: &str, t: f64, span: Span) -> Diagnostic {
    Diagnostic::error("E402", format!("`{op}` of a singular matrix at t = {t}"), span)
        .label("this matrix is singular here")
        .hint("use `pinv` for matrices that can lose rank, or keep the matrix away from singular configurations")
}

/// E403.
pub fn svd_failed(t: f64, span: Span) -> Diagnostic {
    Diagnostic::error("E403", format!("`pinv`: the singular value decomposition did not converge at t = {t}"), span)
        .label("this matrix")
        .hint("the matrix probably has NaN or infinite elements")
}
