//! integrate (temporary stub until the vm branch lands).
use crate::compile::Program;
use crate::diagnostic::Diagnostic;
use crate::model::network::{Method, VarId};
use std::sync::Arc;
/// Placeholder runner.
pub struct Runner;
#[allow(missing_docs)]
impl Runner {
    pub fn new(_p: Arc<Program>, _m: Method, _seed: u64) -> Runner { Runner }
    pub fn begin(&mut self, _t0: f64) -> Result<(), Diagnostic> { Ok(()) }
    pub fn step(&mut self, _h: f64) -> Result<(), Diagnostic> { Ok(()) }
    pub fn time(&self) -> f64 { 0.0 }
    pub fn value(&self, _v: VarId) -> f64 { 0.0 }
    pub fn set_value(&mut self, _v: VarId, _x: f64) {}
    pub fn steps_done(&self) -> u64 { 0 }
}
