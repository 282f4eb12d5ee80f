//! session/simulate: plain networks run over a time range, as Codyn's cdn-monitor does: a
//! row at `from` and one after each step, `time` first.
//!
//! Owns: the time range `to`, `from:to` or `from:step:to` ([`Range`]: a whole number of
//! steps), the run loop of a compiled network (rows handed out as they are made, so a run's
//! memory does not grow with its length; a runtime error returns the rows so far; an event
//! `to terminate` ends it after the step it fired in; a stop flag ends it after a step) and
//! the choice of integrator.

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

/// How a `within ε` event refines its crossing in a plain run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Within {
    /// Codyn's reading: the step is redone shorter so that it ends at the crossing, which
    /// adds a row off the grid; the next steps are the range's step again, the last one cut
    /// to the range's end.
    #[default]
    Shorten,
    /// The crossing is located inside the step and the rows stay on the grid (what a coupled
    /// run does, whose steps are the plant's).
    Grid,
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
    /// How `within` events refine their crossing.
    pub within: Within,
}

/// How a run over a range ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ended {
    /// It reached the end of the range (or an event ended it: `to terminate`).
    Complete,
    /// The stop flag was set; the time of the last row.
    Interrupted(f64),
}

/// Runs a compiled network over a range, handing each row (`time`, then `cols`) to `sink`
/// as it is made, so nothing grows with the run's length. Checks `stop` after every step and
/// stops there when it is set. On a runtime error returns its diagnostic (the rows up to it
/// went to `sink`).
pub fn simulate_rows(
    program: Program,
    how: RunWith,
    range: Range,
    cols: &[VarId],
    stop: Option<&std::sync::atomic::AtomicBool>,
    mut sink: impl FnMut(&[f64]),
) -> Result<Ended, Diagnostic> {
    let RunWith { method, seed, engine, within } = how;
    let mut runner = Runner::with_engine(Arc::new(program), method, seed, engine);
    runner.set_shorten_steps(within == Within::Shorten);
    let mut row = vec![0.0; cols.len() + 1];
    let mut record = |r: &Runner| {
        row[0] = r.time();
        for (i, &v) in cols.iter().enumerate() {
            row[i + 1] = r.value(v);
        }
        sink(&row);
    };
    runner.begin(range.from)?;
    record(&runner);
    let end = range.from + range.steps as f64 * range.step;
    let mut k = 0;
    loop {
        // On the grid, a whole number of steps; after a shortened step (Codyn's `within`),
        // steps of the range's step from there, the last cut to the end, as Codyn's run does.
        let h = if runner.off_grid() {
            let left = end - runner.time();
            if left <= 1e-9 * range.step {
                break;
            }
            left.min(range.step)
        } else if k < range.steps {
            range.step
        } else {
            break;
        };
        k += 1;
        if stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
            return Ok(Ended::Interrupted(runner.time()));
        }
        runner.step(h)?;
        record(&runner);
        // An event `to terminate` ends the run after recording the step it fired in.
        if runner.terminated() {
            break;
        }
    }
    Ok(Ended::Complete)
}

/// W403 for each recorded `| out` variable that is NaN in the first row: its value cannot be
/// computed at all (a NaN state is E401; an output is only a formula and would run on
/// silently), located at its definition.
pub fn nan_at_start(net: &Network, cols: &[VarId], first: &[f64]) -> Vec<Diagnostic> {
    cols.iter()
        .zip(first.iter().skip(1))
        .filter(|(&v, x)| x.is_nan() && net.var(v).flags.output)
        .map(|(&v, _)| {
            let var = net.var(v);
            let mut d = Diagnostic::error(
                "W403",
                format!("output `{}` is NaN from t = {}", var.path, first[0]),
                var.span,
            )
            .label("this value is not a number")
            .hint(
                "an operation outside its domain (`ln` or `sqrt` of a negative number, `0/0`) or an input that is NaN",
            );
            d.severity = crate::diagnostic::Severity::Warning;
            d
        })
        .collect()
}

/// The column names of a run's rows: `time`, then the paths of `cols`.
pub fn header(net: &Network, cols: &[VarId]) -> Vec<String> {
    std::iter::once("time".to_string()).chain(cols.iter().map(|&v| net.var(v).path.clone())).collect()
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
    let mut trace = Trace::new(header(net, cols));
    match simulate_rows(program, how, range, cols, None, |row| trace.push(row)) {
        Ok(_) => Ok(trace),
        Err(d) => Err((d, trace)),
    }
}

/// The method to use: the command line's, else the file's (RK4 when it declares none).
pub fn method_for(net: &Network, flag: Option<&str>) -> Method {
    match flag {
        Some("euler") => Method::Euler,
        Some(_) => Method::RungeKutta,
        None => net.method,
    }
}
