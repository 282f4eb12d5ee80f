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

/// E401.
pub fn non_finite(path: &str, value: f64, t: f64, span: Span) -> Diagnostic {
    Diagnostic::error("E401", format!("state `{path}` became {value} at t = {t}"), span)
        .label(format!("the equation of `{path}`"))
        .hint("the state diverged; check the equation or reduce the step")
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
