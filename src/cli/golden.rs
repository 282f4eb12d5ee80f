//! `tensile test`: golden-output regression tests as a user feature.
//!
//! Two kinds of expectations, both optional per network:
//! - Codyn annotations: a network annotation `## from:step:to`, and on a variable a block of
//!   `##` rows of numbers, one row per time point (matrices column-major); a single numeric row
//!   is compared once after the run. As in Codyn, these run with the file's integrator, Euler
//!   when the file declares none.
//! - A sibling golden CSV `NAME.golden.csv` (a trace with a header row, `time` first): the run
//!   range comes from its time column, the columns from its header; it runs with the file's
//!   integrator (RK4 unless declared). `--bless` writes or updates it.
//! - A robot controller (a network with `robot.*` ports) has a coupled golden: the trace of
//!   its run on the robot model (`--model`), as `tensile sim` records it; `--bless` on a
//!   controller without one records 1 s.

use super::check::load_and_compile;
use super::run::{columns, simulate, Range};
use super::{ModelOpts, Reported};
use crate::compile::Program;
use crate::model::network::{Method, Network, VarId};
use crate::source::SourceMap;
use crate::trace::CsvTrace;
use std::path::{Path, PathBuf};

/// Arguments of `tensile test`.
#[derive(clap::Args, Debug)]
pub struct TestArgs {
    /// Networks or folders to test (folders are searched for `.cdn` files).
    #[arg(default_value = "cdn")]
    pub paths: Vec<PathBuf>,
    /// Write or update the golden CSVs instead of comparing (says what changed).
    #[arg(long)]
    pub bless: bool,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub atol: f64,
    /// Seed of `rand()` draws.
    #[arg(long, default_value_t = super::run::DEFAULT_SEED)]
    pub seed: u64,
    /// The robot model coupled controllers run on.
    #[arg(long, default_value = super::robot::DEFAULT_MODEL)]
    pub model: PathBuf,
}

/// Simulated seconds of a new coupled golden (`--bless` on a controller without one).
pub const COUPLED_GOLDEN_SECONDS: f64 = 1.0;

/// Whether a network is a robot controller (it has `robot.*` ports).
fn is_controller(net: &Network) -> bool {
    net.variables.iter().any(|v| v.path.starts_with("robot.") && (v.flags.input || v.flags.output))
}

/// A controller's golden: its coupled run on the model, as `tensile sim` records it.
fn coupled_golden(
    f: &Path,
    a: &TestArgs,
    fails: &mut Vec<String>,
    notes: &mut Vec<String>,
    color: bool,
) -> anyhow::Result<()> {
    let path = golden_path(f);
    let existing = if path.exists() { Some(parse_csv(&std::fs::read(&path)?)?) } else { None };
    if existing.is_none() && !a.bless {
        return Ok(());
    }
    let duration = existing.as_ref().and_then(|(_, rows)| rows.last().map(|r| r[0])).unwrap_or(COUPLED_GOLDEN_SECONDS);
    let mut map = SourceMap::new();
    let model = crate::physics::load_model(&mut map, &super::robot::shipped(&a.model), &[], None).map_err(|d| {
        eprint!("{}", crate::diagnostic::render(&map, &d.0, color));
        anyhow::anyhow!("the model `{}` does not load", a.model.display())
    })?;
    let out = super::coupled::run_controller(f, &model, &Default::default(), duration, a.seed, &[], color)?;
    if let Some((e, t)) = &out.failure {
        fails.push(format!("the coupled run stopped at t = {t:.3} s: {e}"));
        return Ok(());
    }
    let (header, rows) = parse_csv(out.trace.as_bytes())?;
    if a.bless {
        return bless(&path, &out.trace, existing.as_ref(), (&header, &rows), a, notes);
    }
    let (eh, erows) = existing.expect("checked above");
    compare(&path, (&eh, &erows), (&header, &rows), a, fails);
    notes.push(format!("coupled golden {} rows x {} columns on {}", rows.len(), header.len(), a.model.display()));
    Ok(())
}

/// Outcome of one network.
enum Outcome {
    Pass(String),
    Fail(Vec<String>),
    Skip,
}

/// Runs `tensile test`.
pub fn test(a: &TestArgs, color: bool) -> anyhow::Result<i32> {
    let mut files = Vec::new();
    for p in &a.paths {
        collect(p, &mut files)?;
    }
    let (mut passed, mut failed, mut skipped) = (0, 0, 0);
    for f in &files {
        // `--bless` creates new goldens only for files named on the command line; inside
        // folders it updates the goldens that exist.
        let named = a.paths.iter().any(|p| p == f);
        match one(f, a, named, color)? {
            Outcome::Pass(msg) => {
                passed += 1;
                if !super::quiet() {
                    eprintln!("ok    {} ({msg})", f.display());
                }
            }
            Outcome::Fail(lines) => {
                failed += 1;
                eprintln!("FAIL  {}", f.display());
                for l in lines {
                    eprintln!("      {l}");
                }
            }
            Outcome::Skip => skipped += 1,
        }
    }
    if failed > 0 || !super::quiet() {
        eprintln!("tensile test: {passed} passed, {failed} failed, {skipped} without expectations");
    }
    if failed > 0 {
        return Err(Reported(failed).into());
    }
    Ok(0)
}

fn collect(p: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    if p.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(p)?.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for e in entries {
            if e.is_dir() || e.extension().is_some_and(|x| x == "cdn") {
                collect(&e, out)?;
            }
        }
    } else if p.exists() {
        out.push(p.to_path_buf());
    } else {
        return Err(super::UsageError(format!("no such file or folder: {}", p.display())).into());
    }
    Ok(())
}

/// The golden CSV beside a network: `x.cdn` → `x.golden.csv`.
pub fn golden_path(f: &Path) -> PathBuf {
    f.with_extension("golden.csv")
}

/// Whether a file carries expectations, judged from its text: a golden beside it, or a
/// Codyn test range `## a:b:c`. Files without (include libraries such as `cdn/lib/*.cdn`)
/// are skipped rather than built on their own.
fn carries_expectations(f: &Path) -> bool {
    if golden_path(f).exists() {
        return true;
    }
    let text = std::fs::read_to_string(f).unwrap_or_default();
    text.lines().any(|l| {
        let l = l.trim();
        l.strip_prefix("##").is_some_and(|r| {
            let parts: Vec<&str> = r.trim().split(':').collect();
            parts.len() == 3 && parts.iter().all(|p| p.trim().parse::<f64>().is_ok())
        })
    })
}

fn one(f: &Path, a: &TestArgs, named: bool, color: bool) -> anyhow::Result<Outcome> {
    if !(a.bless && named) && !carries_expectations(f) {
        return Ok(Outcome::Skip);
    }
    let a =
        &TestArgs { bless: a.bless && (named || golden_path(f).exists()), paths: vec![], model: a.model.clone(), ..*a };
    let mut map = SourceMap::new();
    let Some((net, program)) = load_and_compile(&mut map, f, &ModelOpts::default(), color)? else {
        return Ok(Outcome::Fail(vec!["does not compile (diagnostics above)".into()]));
    };
    let annotated = annotation_range(&net);
    let golden = golden_path(f);
    let mut notes = Vec::new();
    let mut fails = Vec::new();
    if is_controller(&net) {
        coupled_golden(f, a, &mut fails, &mut notes, color)?;
        if notes.is_empty() && fails.is_empty() {
            return Ok(Outcome::Skip);
        }
        return Ok(if fails.is_empty() { Outcome::Pass(notes.join(", ")) } else { Outcome::Fail(fails) });
    }
    if let Some(range) = annotated {
        let expected = expectations(&net);
        if !expected.is_empty() {
            let method = if net.method_declared { net.method } else { Method::Euler };
            check_annotations(&mut map, f, (&net, &program), method, range, &expected, a, &mut fails)?;
            notes.push(format!("{} annotated variables", expected.len()));
        }
    }
    if golden.exists() || (a.bless && annotated.is_some()) {
        golden_csv(&mut map, f, (&net, &program), annotated, a, &mut fails, &mut notes)?;
    }
    if notes.is_empty() && fails.is_empty() {
        return Ok(Outcome::Skip);
    }
    Ok(if fails.is_empty() { Outcome::Pass(notes.join(", ")) } else { Outcome::Fail(fails) })
}

/// The network annotation `from:step:to`, if any.
pub fn annotation_range(net: &Network) -> Option<Range> {
    net.doc.iter().find_map(|l| {
        let l = l.trim();
        (l.matches(':').count() == 2 && !l.contains(' ')).then(|| Range::parse(l, 0.001).ok()).flatten()
    })
}

/// Variables whose doc lines are all rows of numbers, with the expected value of each row.
/// A matrix's rows list its elements column-major; each element variable takes its own.
fn expectations(net: &Network) -> Vec<(VarId, Vec<f64>)> {
    let mut out = Vec::new();
    for (i, v) in net.variables.iter().enumerate() {
        if v.doc.is_empty() {
            continue;
        }
        let k = v.element.map(|e| (e.col * e.rows + e.row) as usize).unwrap_or(0);
        let rows: Option<Vec<f64>> = v
            .doc
            .iter()
            .map(|l| l.split_whitespace().map(parse_num).collect::<Option<Vec<f64>>>().and_then(|r| r.get(k).copied()))
            .collect();
        if let Some(rows) = rows.filter(|r| !r.is_empty()) {
            out.push((VarId(i as u32), rows));
        }
    }
    out
}

fn parse_num(s: &str) -> Option<f64> {
    match s {
        "nan" | "NaN" => Some(f64::NAN),
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => s.parse().ok(),
    }
}

fn close(actual: f64, expected: f64, a: &TestArgs) -> bool {
    (actual.is_nan() && expected.is_nan())
        || actual == expected
        || (actual - expected).abs() <= a.atol + a.rtol * expected.abs()
}

#[allow(clippy::too_many_arguments)]
fn check_annotations(
    map: &mut SourceMap,
    f: &Path,
    (net, program): (&Network, &Program),
    method: Method,
    range: Range,
    expected: &[(VarId, Vec<f64>)],
    a: &TestArgs,
    fails: &mut Vec<String>,
) -> anyhow::Result<()> {
    let cols: Vec<VarId> = expected.iter().map(|(v, _)| *v).collect();
    let trace = match simulate(net, program.clone(), method, a.seed, range, &cols) {
        Ok(t) => t,
        Err((d, _)) => {
            fails.push(format!("runtime error: {}", crate::diagnostic::render(map, &[d], false).trim_end()));
            return Ok(());
        }
    };
    let rows = parse_csv(trace.as_bytes())?.1;
    for (c, (v, exp)) in expected.iter().enumerate() {
        let name = &net.var(*v).path;
        let pick: Vec<usize> = if exp.len() == 1 { vec![rows.len() - 1] } else { (0..rows.len()).collect() };
        if exp.len() != 1 && exp.len() != rows.len() {
            fails.push(format!(
                "{}: `{name}` has {} expected rows, the range {}:{}:{} gives {}",
                f.display(),
                exp.len(),
                range.from,
                range.step,
                range.from + range.step * range.steps as f64,
                rows.len()
            ));
            continue;
        }
        for (k, &r) in pick.iter().enumerate() {
            let (e, got) = (exp[k], rows[r][c + 1]);
            if !close(got, e, a) {
                fails.push(format!(
                    "{}: `{name}` at t={}: expected {e}, got {got} (diff {:e})",
                    f.display(),
                    rows[r][0],
                    (got - e).abs()
                ));
                break;
            }
        }
    }
    Ok(())
}

type Table = (Vec<String>, Vec<Vec<f64>>);

fn parse_csv(bytes: &[u8]) -> anyhow::Result<Table> {
    let mut rd = csv::ReaderBuilder::new().has_headers(true).from_reader(bytes);
    let header: Vec<String> = rd.headers()?.iter().map(|s| s.to_string()).collect();
    let mut rows = Vec::new();
    for rec in rd.records() {
        let rec = rec?;
        let row: Option<Vec<f64>> = rec.iter().map(parse_num).collect();
        rows.push(row.ok_or_else(|| anyhow::anyhow!("a cell is not a number in row {}", rows.len() + 2))?);
    }
    Ok((header, rows))
}

#[allow(clippy::too_many_arguments)]
fn golden_csv(
    map: &mut SourceMap,
    f: &Path,
    (net, program): (&Network, &Program),
    annotated: Option<Range>,
    a: &TestArgs,
    fails: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> anyhow::Result<()> {
    let path = golden_path(f);
    let existing = if path.exists() {
        Some(parse_csv(&std::fs::read(&path)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?)
    } else {
        None
    };
    let (range, sels) = match &existing {
        Some((header, rows)) if rows.len() >= 2 => {
            let step = rows[1][0] - rows[0][0];
            let to = rows[rows.len() - 1][0];
            (
                Range::parse(&format!("{}:{step}:{to}", rows[0][0]), step).map_err(super::UsageError)?,
                header[1..].to_vec(),
            )
        }
        _ => (annotated.ok_or_else(|| anyhow::anyhow!("{}: golden needs at least two rows", path.display()))?, vec![]),
    };
    let cols = columns(net, &sels)?;
    let trace = match simulate(net, program.clone(), net.method, a.seed, range, &cols) {
        Ok(t) => t,
        Err((d, _)) => {
            fails.push(format!("runtime error: {}", crate::diagnostic::render(map, &[d], false).trim_end()));
            return Ok(());
        }
    };
    let (header, rows) = parse_csv(trace.as_bytes())?;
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
    a: &TestArgs,
    fails: &mut Vec<String>,
) {
    if erows.len() != rows.len() {
        fails.push(format!("{}: {} rows expected, {} produced", path.display(), erows.len(), rows.len()));
        return;
    }
    for (c, name) in eh.iter().enumerate() {
        if header.get(c) != Some(name) {
            fails.push(format!(
                "{}: column {c} is `{name}` in the golden but `{}` now",
                path.display(),
                header.get(c).map(|s| s.as_str()).unwrap_or("missing")
            ));
            return;
        }
        if let Some(r) = (0..rows.len()).find(|&r| !close(rows[r][c], erows[r][c], a)) {
            let (e, got) = (erows[r][c], rows[r][c]);
            fails.push(format!(
                "{}: `{name}` at t={}: expected {e}, got {got} (diff {:e})",
                path.display(),
                rows[r][0],
                (got - e).abs()
            ));
        }
    }
}

fn bless(
    path: &Path,
    trace: &CsvTrace,
    existing: Option<&Table>,
    (header, rows): (&[String], &[Vec<f64>]),
    a: &TestArgs,
    notes: &mut Vec<String>,
) -> anyhow::Result<()> {
    let msg = match existing {
        None => format!("created {} ({} rows x {} columns)", path.display(), rows.len(), header.len()),
        Some((eh, erows)) => {
            let mut fails = Vec::new();
            compare(path, (eh, erows), (header, rows), a, &mut fails);
            if fails.is_empty() {
                format!("{} unchanged", path.display())
            } else {
                format!("updated {}: {} column(s) changed, first: {}", path.display(), fails.len(), fails[0])
            }
        }
    };
    crate::trace::write_atomic(path, trace.as_bytes())?;
    notes.push(msg);
    Ok(())
}
