//! cli/golden: `tensile test`, golden-output regression tests as a user feature.
//!
//! Owns: the arguments, walking folders for `.cdn` files (sorted), and printing one line per
//! file and the totals; the judging is `session::golden`'s (Codyn `##` annotations, sibling
//! `.golden.csv` traces, coupled goldens of controllers; `--bless` writes them).

use super::{Reported, Reporter};
use crate::session::golden::{self, Verdict};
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
    /// Seed of `rand()` draws (and of the random terrain of coupled goldens).
    #[arg(long, default_value_t = crate::session::spec::DEFAULT_SEED)]
    pub seed: u64,
    /// The robot model coupled controllers run on.
    #[arg(long, default_value = crate::session::data::DEFAULT_MODEL)]
    pub model: PathBuf,
    /// The engine.
    #[command(flatten)]
    pub engine: super::EngineOpt,
    /// The loading budgets.
    #[command(flatten)]
    pub limit: super::LimitOpt,
}

/// Runs `tensile test`.
pub fn test(a: &TestArgs, r: &Reporter) -> anyhow::Result<i32> {
    let mut files = Vec::new();
    // Shipped paths (`cdn`, `cdn/examples/hopf.cdn`) are found from any folder.
    let paths: Vec<PathBuf> = a.paths.iter().map(|p| crate::session::data::locate(p)).collect();
    if let Some(p) = paths.iter().find(|p| a.bless && crate::session::data::is_unpacked(p)) {
        let msg = format!("--bless would write into tensile's unpacked copy of its shipped files ({}); bless in a checkout of the repository", p.display());
        return Err(super::UsageError::new(msg).into());
    }
    for p in &paths {
        collect(p, &mut files)?;
    }
    let engine = a.engine.engine(r);
    let limits = a.limit.limits()?;
    let opts = golden::Options {
        bless: a.bless,
        rtol: a.rtol,
        atol: a.atol,
        seed: a.seed,
        model: a.model.clone(),
        engine,
        limits,
    };
    let (mut passed, mut failed, mut skipped) = (0, 0, 0);
    for f in &files {
        // `--bless` creates new goldens only for files named on the command line; inside
        // folders it updates the goldens that exist.
        let named = paths.iter().any(|p| p == f);
        let verdict = golden::check(f, &opts, named).map_err(anyhow::Error::new)?;
        match verdict {
            Verdict::Pass(msg) => {
                passed += 1;
                r.info(format!("ok    {} ({msg})", f.display()));
            }
            Verdict::Broken(broken) => {
                r.diagnostics(&broken.sources, &broken.diagnostics);
                let n = broken.errors();
                eprintln!("error: {n} error{} found", if n == 1 { "" } else { "s" });
                let why = if broken.code() == Some(crate::session::annotations::E_RANGE) {
                    "its test time range is wrong (diagnostics above)"
                } else {
                    "does not compile (diagnostics above)"
                };
                failed_files(f, &[why.into()]);
                failed += 1;
            }
            Verdict::Fail(lines) => {
                failed += 1;
                failed_files(f, &lines);
            }
            Verdict::Skip => skipped += 1,
        }
    }
    if failed > 0 || !r.quiet {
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
        return Err(super::UsageError::new(format!("no such file or folder: {}", p.display())).into());
    }
    Ok(())
}

fn failed_files(f: &Path, lines: &[String]) {
    eprintln!("FAIL  {}", f.display());
    for l in lines {
        eprintln!("      {l}");
    }
}
