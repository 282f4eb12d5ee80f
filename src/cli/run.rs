//! `tensile run`: simulate a network and write a CSV trace, as Codyn's cdn-monitor does:
//! a header row, `time` first, one row at `from` and one after each step.

use super::check::{load_and_compile, states};
use super::{ModelOpts, Reported, UsageError};
use crate::compile::Program;
use crate::diagnostic::{render, Diagnostic};
use crate::integrate::Runner;
use crate::model::network::{Method, Network, VarId};
use crate::source::SourceMap;
use crate::trace::CsvTrace;
use std::path::PathBuf;
use std::sync::Arc;

/// The seed used when `--seed` is not given (deterministic by default).
pub const DEFAULT_SEED: u64 = 1;

/// Arguments of `tensile run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The network.
    pub file: PathBuf,
    /// Time range `to`, `from:to` or `from:step:to` (default step 0.001, as Codyn).
    #[arg(short = 't', long = "time", default_value = "0:0.001:1", value_name = "RANGE")]
    pub time: String,
    /// Variables to record (repeatable): `h1.x`, `"h{1:5}".x`, `h*.x`, `*`.
    /// Default: every `| out` variable, or every state when none is marked.
    #[arg(short = 'm', long = "monitor", value_name = "SELECTOR")]
    pub monitor: Vec<String>,
    /// Output file, `-` for stdout.
    #[arg(short = 'o', long = "output", default_value = "-")]
    pub output: PathBuf,
    /// Seed of `rand()` draws.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Override the integrator: rk4 or euler (default: the file's, else RK4).
    #[arg(long, value_parser = ["rk4", "euler"])]
    pub integrator: Option<String>,
    /// Defines and parameters.
    #[command(flatten)]
    pub model: ModelOpts,
}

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

/// The variables recorded when no `-m` is given.
pub fn default_columns(net: &Network) -> Vec<VarId> {
    let outs: Vec<VarId> = (0..net.variables.len() as u32).map(VarId).filter(|&v| net.var(v).flags.output).collect();
    if outs.is_empty() {
        states(net)
    } else {
        outs
    }
}

/// Resolves `-m` selectors (or the default set).
pub fn columns(net: &Network, sels: &[String]) -> Result<Vec<VarId>, UsageError> {
    if sels.is_empty() {
        return Ok(default_columns(net));
    }
    let mut out = Vec::new();
    for s in sels {
        for id in super::select::select(net, s).map_err(|m| UsageError(format!("-m: {m}")))? {
            if !out.contains(&id) {
                out.push(id);
            }
        }
    }
    Ok(out)
}

/// Runs a compiled network over a range, recording `cols`; on a runtime error returns it with
/// the rows recorded so far.
pub fn simulate(
    net: &Network,
    program: Program,
    method: Method,
    seed: u64,
    range: Range,
    cols: &[VarId],
) -> Result<CsvTrace, (Diagnostic, CsvTrace)> {
    let mut header = vec!["time".to_string()];
    header.extend(cols.iter().map(|&v| net.var(v).path.clone()));
    let mut trace = CsvTrace::new(header);
    let mut runner = Runner::new(Arc::new(program), method, seed);
    let mut row = vec![0.0; cols.len() + 1];
    let record = |r: &Runner, row: &mut Vec<f64>, trace: &mut CsvTrace| {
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

/// Runs `tensile run`.
pub fn run(a: &RunArgs, color: bool) -> anyhow::Result<i32> {
    let range = Range::parse(&a.time, 0.001).map_err(UsageError)?;
    let mut map = SourceMap::new();
    let Some((net, program)) = load_and_compile(&mut map, &a.file, &a.model, color)? else {
        return Err(Reported(1).into());
    };
    let cols = columns(&net, &a.monitor)?;
    let method = method_for(&net, a.integrator.as_deref());
    match simulate(&net, program, method, a.seed, range, &cols) {
        Ok(trace) => {
            trace.write_to(&a.output)?;
            if a.output.as_os_str() != "-" && !super::quiet() {
                eprintln!(
                    "tensile: {} steps of {} from t={} ({}, seed {}), {} columns written to {}",
                    range.steps,
                    range.step,
                    range.from,
                    if method == Method::Euler { "Euler" } else { "RK4" },
                    a.seed,
                    cols.len() + 1,
                    a.output.display()
                );
            }
            Ok(0)
        }
        Err((d, partial)) => {
            eprint!("{}", render(&map, &[d], color));
            if a.output.as_os_str() != "-" {
                let mut p = a.output.clone().into_os_string();
                p.push(".partial");
                let p = PathBuf::from(p);
                partial.write_to(&p)?;
                eprintln!("note: the rows up to the failure were written to {}", p.display());
            }
            Err(Reported(1).into())
        }
    }
}
