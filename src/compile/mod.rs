//! compile (temporary stub until the vm branch lands).
use crate::diagnostic::Diagnostic;
use crate::model::network::Network;
/// Placeholder program.
#[derive(Debug)]
pub struct Program;
/// Placeholder.
pub fn compile(_net: &Network) -> Result<Program, Vec<Diagnostic>> {
    Err(vec![Diagnostic::error("E399", "compile not available yet", crate::source::Span::DUMMY)])
}
