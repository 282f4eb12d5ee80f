//! session/golden: golden-output regression tests, as a library.
//!
//! Three kinds of expectations, each optional per network:
//! - Codyn annotations (`session::annotations`): a network annotation `## from:step:to`, and
//!   on a variable a block of `##` rows of numbers, one row per time point (matrices
//!   column-major); a single numeric row is compared once after the run, or right after
//!   compile (the values at t = 0) when the file has no range. As in Codyn, these run with the
//!   file's integrator, Euler when the file declares none. A `##` line that reads as a range
//!   but is not a valid network range is E718.
//! - A sibling golden CSV `NAME.golden.csv` (a trace with a header row, `time` first): the run
//!   range comes from its time column, the columns from its header; it runs with the file's
//!   integrator (RK4 unless declared). Blessing writes or updates it.
//! - A robot controller (a network with `robot.*` ports) has a coupled golden: the trace of
//!   its run on the robot model, as `tensile sim` records it; blessing a controller without
//!   one records [`COUPLED_GOLDEN_SECONDS`].
//!
//! [`check`] judges one file into a [`Verdict`]; `tensile test` walks folders and prints.

pub use super::annotations::annotation_range;
use super::simulate::{simulate, Range, RunWith};
use super::{Failed, SimSpec};
use crate::ir::Program;
use crate::model::network::Network;
use crate::source::SourceMap;
use crate::trace::Trace;
use std::path::{Path, PathBuf};

/// How files are judged.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Write or update the golden CSVs instead of comparing.
    pub bless: bool,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Seed of `rand()` draws.
    pub seed: u64,
    /// The robot model coupled controllers run on.
    pub model: PathBuf,
    /// The engine every network runs on.
    pub engine: crate::integrate::Engine,
    /// The loading budgets of every network.
    pub limits: crate::model::Limits,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            bless: false,
            rtol: 1e-9,
            atol: 1e-9,
            seed: super::spec::DEFAULT_SEED,
            model: PathBuf::from(super::data::DEFAULT_MODEL),
            engine: crate::integrate::Engine::default(),
            limits: crate::model::Limits::default(),
        }
    }
}

/// The judgement of one file.
#[derive(Debug)]
pub enum Verdict {
    /// Every expectation met (what was checked).
    Pass(String),
    /// What differed.
    Fail(Vec<String>),
    /// The file does not load or compile.
    Broken(Failed),
    /// No expectations.
    Skip,
}

/// A golden file that cannot be read, or cannot be written.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct GoldenError(pub String);

/// Simulated seconds of a new coupled golden (blessing a controller without one).
pub const COUPLED_GOLDEN_SECONDS: f64 = 1.0;

/// Whether a network is a robot controller (it has `robot.*` ports).
fn is_controller(net: &Network) -> bool {
    net.variables.iter().any(|v| v.path.starts_with("robot.") && (v.flags.input || v.flags.output))
}

/// A file without expectations: broken when it does not load, except that a file found in
/// a folder whose only errors are unknown defines (E201) is a fragment that loads when
/// included (`cdn/lib/ik.cdn` needs its includer's `n_inner`); else skipped.
fn unannotated(f: &Path, a: &Options, named: bool) -> Verdict {
    let mut map = SourceMap::new();
    match load_and_compile(&mut map, f, a.limits) {
        Ok(_) => Verdict::Skip,
        Err(ds)
            if !named
                && ds.iter().filter(|d| d.severity == crate::diagnostic::Severity::Error).all(|d| d.code == "E201") =>
        {
            Verdict::Skip
        }
        Err(ds) => Verdict::Broken(Failed::new(map, ds)),
    }
}

/// Loads and compiles a network with the shipped library on its include path.
fn load_and_compile(
    map: &mut SourceMap,
    f: &Path,
    limits: crate::model::Limits,
) -> Result<(Network, Program), Vec<crate::diagnostic::Diagnostic>> {
    let opts = crate::model::LoadOptions { library: super::controller::library_dirs(), limits, ..Default::default() };
    let net = crate::model::load_file(map, f, &opts)?;
    let program = crate::compile::compile(&net)?;
    Ok((net, program))
}

/// A controller's golden: its coupled run on the model, as `tensile sim` records it.
fn coupled_golden(f: &Path, a: &Options, fails: &mut Vec<String>, notes: &mut Vec<String>) -> Result<(), GoldenError> {
    let path = golden_path(f);
    let existing = if path.exists() { Some(read_golden(&path)?) } else { None };
    if existing.is_none() && !a.bless {
        return Ok(());
    }
    let duration = existing.as_ref().and_then(|(_, rows)| rows.last().map(|r| r[0])).unwrap_or(COUPLED_GOLDEN_SECONDS);
    let spec = coupled_spec(f, a, duration);
    let mut session = match super::Session::new(&spec) {
        Ok(s) => s,
        Err(e) => {
            fails.push(format!("the coupled run does not start: {}", e.render(false).trim_end()));
            return Ok(());
        }
    };
    session.run();
    let out = session.finish();
    if let Some(e) = &out.failure {
        fails.push(format!("the coupled run stopped at t = {:.3} s: {}", e.time, e.error));
        return Ok(());
    }
    let (header, rows) = (out.trace.columns.clone(), row_major(&out.trace));
    if a.bless {
        return bless(&path, &out.trace, existing.as_ref(), (&header, &rows), a, notes);
    }
    let (eh, erows) = existing.expect("checked above");
    compare(&path, (&eh, &erows), (&header, &rows), a, fails);
    notes.push(format!("coupled golden {} rows x {} columns on {}", rows.len(), header.len(), a.model.display()));
    Ok(())
}

/// The coupled run of controller `f` a golden pins: `duration` s on the model of `a`, with
/// its engine and budgets. The seed drives the controller's `rand()`; the model's terrain
/// keeps its own. A golden pins the run on the reference model whatever the controller
/// `requires`.
pub(super) fn coupled_spec(f: &Path, a: &Options, duration: f64) -> SimSpec {
    SimSpec {
        duration,
        model: a.model.clone(),
        rand_seed: Some(a.seed),
        engine: a.engine,
        limits: a.limits,
        check_requires: false,
        ..SimSpec::controller(f)
    }
}

/// A trace's rows.
fn row_major(t: &Trace) -> Vec<Vec<f64>> {
    (0..t.rows()).map(|r| t.row(r)).collect()
}

/// A golden CSV read back: (header, rows).
fn read_golden(path: &Path) -> Result<Table, GoldenError> {
    let t = crate::trace::csv::read_file(path).map_err(|e| GoldenError(format!("{}: {e}", path.display())))?;
    Ok((t.columns.clone(), row_major(&t)))
}

/// Judges the file `f`; `named` says whether it was named itself (blessing creates new
/// goldens only for files named; inside folders it updates the goldens that exist).
pub fn check(f: &Path, a: &Options, named: bool) -> Result<Verdict, GoldenError> {
    if !(a.bless && named) && !carries_expectations(f) {
        return Ok(unannotated(f, a, named));
    }
    let bless_summary = a.bless && (named || super::golden_summary::summary_path(f).exists());
    let a = &Options { bless: a.bless && (named || golden_path(f).exists()), model: a.model.clone(), ..*a };
    let mut map = SourceMap::new();
    let (net, program) = match load_and_compile(&mut map, f, a.limits) {
        Ok(x) => x,
        Err(ds) => return Ok(Verdict::Broken(Failed::new(map, ds))),
    };
    let annotated = match super::annotations::test_range(&map, f, &net) {
        Ok(r) => r,
        Err(d) => return Ok(Verdict::Broken(Failed::new(map, vec![d]))),
    };
    let golden = golden_path(f);
    let mut notes = Vec::new();
    let mut fails = Vec::new();
    if is_controller(&net) {
        coupled_golden(f, a, &mut fails, &mut notes)?;
        super::golden_summary::check(f, a, bless_summary, &mut fails, &mut notes)?;
        if notes.is_empty() && fails.is_empty() {
            return Ok(Verdict::Skip);
        }
        return Ok(if fails.is_empty() { Verdict::Pass(notes.join(", ")) } else { Verdict::Fail(fails) });
    }
    let (expected, malformed) = super::annotations::expectations(&net);
    fails.extend(malformed.into_iter().map(|m| format!("{}: {m}", f.display())));
    if !expected.is_empty() {
        super::annotations::check(&mut map, f, (&net, &program), annotated, &expected, a, &mut fails);
        let when = if annotated.is_some() { "" } else { " at t=0" };
        notes.push(format!("{} annotated variables{when}", expected.len()));
    }
    if golden.exists() || (a.bless && annotated.is_some()) {
        golden_csv(&mut map, f, (&net, &program), annotated, a, &mut fails, &mut notes)?;
    }
    if notes.is_empty() && fails.is_empty() {
        return Ok(Verdict::Skip);
    }
    Ok(if fails.is_empty() { Verdict::Pass(notes.join(", ")) } else { Verdict::Fail(fails) })
}

/// The golden CSV beside a network: `x.cdn` → `x.golden.csv`.
pub fn golden_path(f: &Path) -> PathBuf {
    f.with_extension("golden.csv")
}

/// Whether a file carries expectations, judged from its text: a golden beside it, or Codyn
/// annotations (a `##` row of numbers, or a `##` line that reads as a test range `a:b:c`). Files without (include libraries such as `cdn/lib/*.cdn`)
/// are skipped rather than built on their own.
fn carries_expectations(f: &Path) -> bool {
    if golden_path(f).exists() || super::golden_summary::summary_path(f).exists() {
        return true;
    }
    let text = crate::source::read_text(f, crate::source::MAX_SOURCE_BYTES).unwrap_or_default();
    super::annotations::carries_annotations(&text)
}

pub(super) fn close(actual: f64, expected: f64, a: &Options) -> bool {
    (actual.is_nan() && expected.is_nan())
        || actual == expected
        || (actual - expected).abs() <= a.atol + a.rtol * expected.abs()
}

type Table = (Vec<String>, Vec<Vec<f64>>);

#[allow(clippy::too_many_arguments)]
fn golden_csv(
    map: &mut SourceMap,
    f: &Path,
    (net, program): (&Network, &Program),
    annotated: Option<Range>,
    a: &Options,
    fails: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> Result<(), GoldenError> {
    let path = golden_path(f);
    let existing = if path.exists() { Some(read_golden(&path)?) } else { None };
    let (range, sels) = match &existing {
        Some((header, rows)) if rows.len() >= 2 => {
            let (from, step) = (rows[0][0], rows[1][0] - rows[0][0]);
            // A run that an event ended, or whose `within` steps left the grid, ends off
            // the grid: the range is the whole steps that reach its last time.
            let to = rows[rows.len() - 1][0];
            let n = ((to - from) / step - 1e-6).ceil().max(1.0);
            let to = from + n * step;
            (
                Range::parse(&format!("{from}:{step}:{to}"), step).map_err(|m| GoldenError(format!("E717: {m}")))?,
                header[1..].to_vec(),
            )
        }
        _ => (
            annotated
                .ok_or_else(|| GoldenError(format!("E803: {}: golden needs at least two rows", path.display())))?,
            vec![],
        ),
    };
    let cols = super::select::columns(net, &sels).map_err(|m| GoldenError(format!("E806: {}: {m}", path.display())))?;
    let trace = match simulate(
        net,
        program.clone(),
        RunWith { method: net.method, seed: a.seed, engine: a.engine, within: Default::default() },
        range,
        &cols,
    ) {
        Ok(t) => t,
        Err((d, _)) => {
            fails.push(format!("runtime error: {}", crate::diagnostic::render(map, &[d], false).trim_end()));
            return Ok(());
        }
    };
    let (header, rows) = (trace.columns.clone(), row_major(&trace));
    if a.bless {
        bless(&path, &trace, existing.as_ref(), (&header, &rows), a, notes)?;
        return Ok(());
    }
    let (eh, erows) = existing.expect("exists when not blessing");
    compare(&path, (&eh, &erows), (&header, &rows), a, fails);
    notes.push(format!("golden {} rows x {} columns", rows.len(), header.len()));
    Ok(())
}

fn compare(
    path: &Path,
    (eh, erows): (&[String], &[Vec<f64>]),
    (header, rows): (&[String], &[Vec<f64>]),
    a: &Options,
    fails: &mut Vec<String>,
) {
    if erows.len() != rows.len() {
        fails.push(format!("{}: {} rows expected, {} produced", path.display(), erows.len(), rows.len()));
        return;
    }
    let mut earliest: Option<(usize, String)> = None;
    let mut columns = Vec::new();
    for (c, name) in eh.iter().enumerate() {
        if header.get(c) != Some(name) {
            fails.push(format!(
                "{}: column {c} is `{name}` in the golden but `{}` now",
                path.display(),
                header.get(c).map(|s| s.as_str()).unwrap_or("missing")
            ));
            return;
        }
        let bad: Vec<usize> = (0..rows.len()).filter(|&r| !close(rows[r][c], erows[r][c], a)).collect();
        let Some(&r) = bad.first() else { continue };
        let (e, got) = (erows[r][c], rows[r][c]);
        let worst = bad.iter().map(|&r| (rows[r][c] - erows[r][c]).abs()).fold(0.0, f64::max);
        let first = format!("`{name}` at t={}: expected {e}, got {got} (diff {:e})", rows[r][0], (got - e).abs());
        if earliest.as_ref().is_none_or(|(er, _)| r < *er) {
            earliest = Some((r, first.clone()));
        }
        columns.push(format!(
            "{}: {first}; {} of {} rows differ, largest diff {worst:e}",
            path.display(),
            bad.len(),
            rows.len()
        ));
    }
    // The earliest divergence leads (the cause is usually there); then each column's count.
    if let (Some((_, first)), true) = (earliest, columns.len() > 1) {
        fails.push(format!("{}: diverges first at {first}", path.display()));
    }
    fails.extend(columns);
}

fn bless(
    path: &Path,
    trace: &Trace,
    existing: Option<&Table>,
    (header, rows): (&[String], &[Vec<f64>]),
    a: &Options,
    notes: &mut Vec<String>,
) -> Result<(), GoldenError> {
    let msg = match existing {
        None => format!("created {} ({} rows x {} columns)", path.display(), rows.len(), header.len()),
        Some((eh, erows)) => {
            let mut fails = Vec::new();
            compare(path, (eh, erows), (header, rows), a, &mut fails);
            if fails.is_empty() {
                format!("{} unchanged", path.display())
            } else {
                format!(
                    "updated {}: {} column(s) changed, first: {}",
                    path.display(),
                    fails.iter().filter(|f| !f.contains(": diverges first at ")).count(),
                    fails[0]
                )
            }
        }
    };
    crate::trace::write_atomic(path, &trace.to_csv())
        .map_err(|e| GoldenError(format!("E714: cannot write {}: {e}", path.display())))?;
    notes.push(msg);
    Ok(())
}
