//! `tensile run`: simulate a network and write a CSV trace, as Codyn's cdn-monitor does:
//! a header row, `time` first, one row at `from` and one after each step.

use super::check::load_and_compile;
use super::{EngineOpt, ModelOpts, Reported, Reporter, UsageError};
use crate::model::network::Method;
use crate::session::select::columns;
use crate::session::simulate::{header, method_for, simulate_rows, Ended, Range, RunWith, Within};
use crate::session::spec::DEFAULT_SEED;
use crate::source::SourceMap;
use crate::trace::check_replaceable;
use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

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
    /// How a `within` event refines its crossing: `shorten` redoes the step so that it ends
    /// there, adding a row off the grid (Codyn's reading); `grid` locates it inside the step
    /// and keeps the rows on the grid (what coupled runs do).
    #[arg(long, value_parser = ["shorten", "grid"], default_value = "shorten")]
    pub within: String,
    /// Defines and parameters.
    #[command(flatten)]
    pub model: ModelOpts,
    /// The engine.
    #[command(flatten)]
    pub engine: EngineOpt,
}

/// Runs `tensile run`: the rows go to the output while the run goes (a temporary file beside
/// it, renamed into place at the end; `-` streams to stdout).
pub fn run(a: &RunArgs, r: &Reporter) -> anyhow::Result<i32> {
    let range = Range::parse(&a.time, 0.001).map_err(|m| UsageError(m, Some("E717")))?;
    let mut map = SourceMap::new();
    let Some((net, program)) = load_and_compile(&mut map, &a.file, &a.model, r)? else {
        return Err(Reported(1).into());
    };
    let cols = columns(&net, &a.monitor).map_err(|m| UsageError::new(format!("-m: {m}")))?;
    let method = method_for(&net, a.integrator.as_deref());
    let within = if a.within == "grid" { Within::Grid } else { Within::Shorten };
    let how = RunWith { method, seed: a.seed, engine: a.engine.engine(r), within };
    let mut out = RowOut::open(&a.output, &header(&net, &cols))?;
    let stop = super::signal::interrupt_flag();
    let mut first: Option<Vec<f64>> = None;
    let ended = simulate_rows(program, how, range, &cols, Some(&stop), |row| {
        first.get_or_insert_with(|| row.to_vec());
        out.push(row)
    });
    if let Some(first) = &first {
        r.diagnostics(&map, &crate::session::simulate::nan_at_start(&net, &cols, first));
    }
    let to_file = a.output.as_os_str() != "-";
    match ended {
        Ok(Ended::Complete) => {
            out.finish(&a.output)?;
            if to_file {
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
        Ok(Ended::Interrupted(t)) => {
            let p = partial_path(&a.output);
            out.finish(&p)?;
            Err(super::signal::Interrupted::at(t, &p).into())
        }
        Err(d) => {
            r.diagnostics(&map, &[d]);
            let p = partial_path(&a.output);
            out.finish(&p)?;
            if to_file {
                eprintln!("note: the rows up to the failure were written to {}", p.display());
            }
            Err(Reported(1).into())
        }
    }
}

/// `FILE.partial` (stdout stays stdout).
fn partial_path(output: &Path) -> PathBuf {
    if output.as_os_str() == "-" {
        return output.to_path_buf();
    }
    let mut p = output.as_os_str().to_owned();
    p.push(".partial");
    PathBuf::from(p)
}

/// The rows of `tensile run` on their way out.
struct RowOut {
    w: Box<dyn Write>,
    /// The temporary file (none for stdout).
    tmp: Option<PathBuf>,
    buf: Vec<u8>,
    error: Option<std::io::Error>,
}

impl RowOut {
    /// Stdout for `-`, else a new temporary file beside `output` (so an unwritable folder
    /// or an output that is not a regular file fails before the run), the header written.
    fn open(output: &Path, columns: &[String]) -> anyhow::Result<RowOut> {
        let mut buf = Vec::new();
        crate::trace::csv::write_header(&mut buf, columns);
        if output.as_os_str() == "-" {
            let mut o = RowOut { w: Box::new(std::io::stdout()), tmp: None, buf: Vec::new(), error: None };
            o.write(&buf);
            return Ok(o);
        }
        let cannot = || format!("cannot write `{}`", output.display());
        check_replaceable(output).with_context(cannot)?;
        check_replaceable(&partial_path(output)).with_context(cannot)?;
        let dir = output.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).with_context(cannot)?;
        let name = output.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tmp = dir.join(format!(".{name}.{}.run.tmp", std::process::id()));
        let file = std::fs::File::create(&tmp).with_context(cannot)?;
        let w = Box::new(std::io::BufWriter::with_capacity(1 << 16, file));
        let mut o = RowOut { w, tmp: Some(tmp), buf: Vec::new(), error: None };
        o.write(&buf);
        Ok(o)
    }

    fn write(&mut self, bytes: &[u8]) {
        if self.error.is_none() {
            self.error = self.w.write_all(bytes).err();
        }
    }

    fn push(&mut self, row: &[f64]) {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        crate::trace::csv::write_row(&mut buf, row);
        self.write(&buf);
        self.buf = buf;
    }

    /// Flushes and moves the rows to `to` (stdout: flushes; a closed pipe is not an error).
    fn finish(mut self, to: &Path) -> anyhow::Result<()> {
        let flushed = self.w.flush();
        let error = self.error.take().or(flushed.err());
        let Some(tmp) = self.tmp.take() else {
            return match error {
                Some(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("cannot write to stdout"),
                _ => Ok(()),
            };
        };
        drop(std::mem::replace(&mut self.w, Box::new(std::io::sink())));
        let placed = match error {
            Some(e) => Err(e),
            None => std::fs::File::open(&tmp)
                .and_then(|f| f.sync_all())
                .and_then(|_| check_replaceable(to))
                .and_then(|_| std::fs::rename(&tmp, to)),
        };
        if placed.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        placed.with_context(|| format!("cannot write `{}`", to.display()))
    }
}

impl Drop for RowOut {
    /// A run that ended without [`RowOut::finish`] leaves no temporary file.
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}
