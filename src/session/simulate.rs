//! session/simulate: plain networks run over a time range, as Codyn's cdn-monitor does: a
//! row at `from` and one after each step, `time` first.
//!
//! Owns: the time range `to`, `from:to` or `from:step:to` ([`Range`]: a whole number of
//! steps), the run loop of a compiled network (a runtime error returns the rows so far; an
//! event `to terminate` ends it after the step it fired in) and the choice of integrator.

use crate::diagnostic::Diagnostic;
use crate::integrate::{Engine, Runner};
use crate::ir::Program;
use crate::model::network::{Method, Network, VarId};
use crate::trace::Trace;
use std::sync::Arc;

/// A time range with a whole number of steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Start time.
    pub from: f64,
    /// Step.
    pub step: f64,
    /// Number of steps.
    pub steps: u64,
}

impl Range {
    /// Parses `to`, `from:to` or `from:step:to`.
    pub fn parse(s: &str, default_step: f64) -> Result<Range, String> {
        let nums: Result<Vec<f64>, _> = s.split(':').map(|p| p.trim().parse::<f64>()).collect();
        let nums = nums.map_err(|_| format!("bad time range `{s}`: expected to, from:to or from:step:to"))?;
        let (from, step, to) = match nums.as_slice() {
            [to] => (0.0, default_step, *to),
            [from, to] => (*from, default_step, *to),
            [from, step, to] => (*from, *step, *to),
            _ => return Err(format!("bad time range `{s}`: expected to, from:to or from:step:to")),
        };
        if !(step > 0.0) || !from.is_finite() || !to.is_finite() || to < from {
            return Err(format!("bad time range `{s}`: need from <= to and a positive step"));
        }
        let n = ((to - from) / step).round();
        if ((from + n * step) - to).abs() > 1e-9 * to.abs().max(1.0) {
            return Err(format!("time range `{s}` is not a whole number of steps of {step}"));
        }
        if n > 1e9 {
            return Err(format!("time range `{s}` has {n} steps (limit 1e9)"));
        }
        Ok(Range { from, step, steps: n as u64 })
    }
}

/// How a network runs: integrator, seed of its draws, engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunWith {
    /// The integration method.
    pub method: Method,
    /// The seed of `rand()` draws.
    pub seed: u64,
    /// The engine.
    pub engine: Engine,
}

/// Runs a compiled network over a range, recording `cols`; on a runtime error returns it with
/// the rows recorded so far.
pub fn simulate(
    net: &Network,
    program: Program,
    how: RunWith,
    range: Range,
    cols: &[VarId],
) -> Result<Trace, (Diagnostic, Trace)> {
    let RunWith { method, seed, engine } = how;
    let mut header = vec!["time".to_string()];
    header.extend(cols.iter().map(|&v| net.var(v).path.clone()));
    let mut trace = Trace::new(header);
    let mut runner = Runner::with_engine(Arc::new(program), method, seed, engine);
    let mut row = vec![0.0; cols.len() + 1];
    let record = |r: &Runner, row: &mut Vec<f64>, trace: &mut Trace| {
        row[0] = r.time();
        for (i, &v) in cols.iter().enumerate() {
            row[i + 1] = r.value(v);
        }
        trace.push(row);
    };
    if let Err(d) = runner.begin(range.from) {
        return Err((d, trace));
    }
    record(&runner, &mut row, &mut trace);
    for _ in 0..range.steps {
        if let Err(d) = runner.step(range.step) {
            return Err((d, trace));
        }
        record(&runner, &mut row, &mut trace);
        // An event `to terminate` ends the run after recording the step it fired in.
        if runner.terminated() {
            break;
        }
    }
    Ok(trace)
}

/// The method to use: the command line's, else the file's (RK4 when it declares none).
pub fn method_for(net: &Network, flag: Option<&str>) -> Method {
    match flag {
        Some("euler") => Method::Euler,
        Some(_) => Method::RungeKutta,
        None => net.method,
    }
}
