//! `tensile run`: simulate a network and write a CSV trace, as Codyn's cdn-monitor does:
//! a header row, `time` first, one row at `from` and one after each step.

use super::check::load_and_compile;
use super::{EngineOpt, ModelOpts, Reported, Reporter, UsageError};
use crate::model::network::Method;
use crate::session::select::columns;
use crate::session::simulate::{method_for, simulate, Range, RunWith};
use crate::session::spec::DEFAULT_SEED;
use crate::source::SourceMap;
use crate::trace::csv::write_to;
use std::path::PathBuf;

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
    /// The engine.
    #[command(flatten)]
    pub engine: EngineOpt,
}

/// Runs `tensile run`.
pub fn run(a: &RunArgs, r: &Reporter) -> anyhow::Result<i32> {
    let range = Range::parse(&a.time, 0.001).map_err(UsageError)?;
    let mut map = SourceMap::new();
    let Some((net, program)) = load_and_compile(&mut map, &a.file, &a.model, r)? else {
        return Err(Reported(1).into());
    };
    let cols = columns(&net, &a.monitor).map_err(|m| UsageError(format!("-m: {m}")))?;
    let method = method_for(&net, a.integrator.as_deref());
    let how = RunWith { method, seed: a.seed, engine: a.engine.engine(r) };
    match simulate(&net, program, how, range, &cols) {
        Ok(trace) => {
            write_to(&trace, &a.output)?;
            if a.output.as_os_str() != "-" {
                r.info(format!(
                    "tensile: {} steps of {} from t={} ({}, seed {}), {} columns written to {}",
                    range.steps,
                    range.step,
                    range.from,
                    if method == Method::Euler { "Euler" } else { "RK4" },
                    a.seed,
                    cols.len() + 1,
                    a.output.display()
                ));
            }
            Ok(0)
        }
        Err((d, partial)) => {
            r.diagnostics(&map, &[d]);
            if a.output.as_os_str() != "-" {
                let mut p = a.output.clone().into_os_string();
                p.push(".partial");
                let p = PathBuf::from(p);
                write_to(&partial, &p)?;
                eprintln!("note: the rows up to the failure were written to {}", p.display());
            }
            Err(Reported(1).into())
        }
    }
}
