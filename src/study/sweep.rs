//! study/sweep: `tensile sweep`, a design of candidates run under every condition.
//!
//! Owns: the candidates of a study's design (grid, random, Latin hypercube), the share of a
//! shard (`K/N` takes the candidates whose index is K-1 modulo N), running them on N
//! threads through the journal (so an interrupted sweep keeps every finished run and
//! `--resume` skips them), the final `results.csv`, `candidates.csv` and `manifest.json`
//! (rows in run order: the same bytes for any number of jobs, and a merge of all shards is
//! the unsharded sweep), and merging shard folders.

use super::eval::{map_until, Evaluator, Record};
use super::file::{Design, Study};
use super::results::{self, bad_folder, CandidateRow, Journal};
use super::space;
use crate::session::Failed;
use crate::trace::write_atomic;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How a sweep runs.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Worker threads.
    pub jobs: usize,
    /// The output folder.
    pub out: PathBuf,
    /// Write each run's trace to `out/traces/`.
    pub keep_traces: bool,
    /// Skip the runs a previous, interrupted sweep into `out` finished.
    pub resume: bool,
    /// `(K, N)`: run only shard K of N (1-based).
    pub shard: Option<(usize, usize)>,
    /// The command line, for the manifest.
    pub command_line: Vec<String>,
    /// The engine of every run.
    pub engine: crate::integrate::Engine,
    /// The loading budgets of the controller.
    pub limits: crate::model::Limits,
    /// Once set (by a signal), no new run starts: the runs in progress finish, what is done
    /// is kept, and the report says it was interrupted.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct SweepReport {
    /// The output folder.
    pub out: PathBuf,
    /// Runs in this sweep (or shard).
    pub runs: usize,
    /// Runs a resumed sweep found done.
    pub resumed: usize,
    /// Runs that failed or could not start.
    pub failed: usize,
    /// Candidates.
    pub candidates: usize,
    /// The best candidate: values and score.
    pub best: Option<(Vec<String>, f64)>,
    /// Whether a signal stopped it before every run was done (the journal keeps the runs
    /// done; `--resume` continues).
    pub interrupted: bool,
}

/// A run finished.
pub struct Progress<'a> {
    /// Runs done (resumed ones included).
    pub done: usize,
    /// Runs in all.
    pub total: usize,
    /// The run.
    pub record: &'a Record,
}

/// The candidates of the study's design, in unit coordinates.
pub fn design(study: &Study) -> Result<Vec<Vec<f64>>, Failed> {
    let (n, s) = (study.dims.len(), &study.sweep);
    Ok(match s.design {
        Design::Grid => space::grid(&study.dims).ok_or_else(|| {
            Failed::message(
                "E723",
                format!("the grid has more than {} points; use fewer `levels` or design = \"lhs\"", space::MAX_GRID),
            )
        })?,
        Design::Random => space::random(n, s.samples, s.seed),
        Design::Lhs => space::latin_hypercube(n, s.samples, s.seed),
    })
}

/// Runs the sweep of `study`.
pub fn sweep(study: &Study, opts: &SweepOptions, mut progress: impl FnMut(&Progress)) -> Result<SweepReport, Failed> {
    let points = design(study)?;
    let (k, n) = opts.shard.unwrap_or((1, 1));
    let mine: Vec<usize> = (0..points.len()).filter(|i| i % n == k - 1).collect();
    let names: Vec<String> = study.conditions.iter().map(|c| c.name.clone()).collect();
    let per = names.len();
    let mut ev = Evaluator::new(study).with_engine(opts.engine).with_limits(opts.limits).with_stop(opts.stop.clone());
    let values: Vec<Vec<String>> = points.iter().map(|p| ev.values(p)).collect();
    if let Some(&first) = mine.first() {
        ev.preflight(&values[first], &study.conditions[0])?;
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| bad_folder(&opts.out, e))?;
    check_resume(study, opts)?;
    if opts.keep_traces {
        let dir = opts.out.join("traces");
        std::fs::create_dir_all(&dir).map_err(|e| bad_folder(&dir, e))?;
        ev.traces = Some(dir);
    }
    let jpath = opts.out.join(results::JOURNAL);
    let mut done: BTreeMap<usize, Record> =
        if opts.resume { results::read_records(&jpath, study, &names, true) } else { BTreeMap::new() };
    done.retain(|run, r| {
        r.candidate < points.len() && r.candidate % n == k - 1 && r.candidate * per + r.condition == *run
    });
    let resumed = done.len();
    for stale in [results::RESULTS, results::CANDIDATES] {
        let _ = std::fs::remove_file(opts.out.join(stale));
    }
    write_manifest(study, opts, &opts.out, points.len(), None, false)?;
    let mut journal = Journal::open(&opts.out, study, opts.resume).map_err(|e| bad_folder(&opts.out, e))?;
    let todo: Vec<usize> =
        mine.iter().flat_map(|&c| (0..per).map(move |j| c * per + j)).filter(|r| !done.contains_key(r)).collect();
    let total = mine.len() * per;
    let mut count = resumed;
    let mut write_error = None;
    let fresh = map_until(
        opts.jobs,
        &todo,
        opts.stop.as_deref(),
        |run| ev.run(run / per, run % per, &values[run / per]),
        |r| {
            if r.status == super::eval::Status::Interrupted {
                return;
            }
            count += 1;
            if let Err(e) = journal.append(r, &names) {
                write_error.get_or_insert(e);
            }
            progress(&Progress { done: count, total, record: r });
        },
    );
    if let Some(e) = write_error {
        return Err(bad_folder(&jpath, e));
    }
    let fresh: Vec<Record> = fresh.into_iter().filter(|r| r.status != super::eval::Status::Interrupted).collect();
    let interrupted = fresh.len() < todo.len();
    done.extend(fresh.into_iter().map(|r| (r.run, r)));
    if interrupted {
        // The journal stays for `--resume`; no table claims to be the sweep's.
        let runs = done.len();
        let failed = done.values().filter(|r| r.status != super::eval::Status::Ok).count();
        let candidates = points.len();
        return Ok(SweepReport { out: opts.out.clone(), runs, resumed, failed, candidates, best: None, interrupted });
    }
    let report = finish(study, opts, &opts.out, &done, points.len(), resumed)?;
    let _ = std::fs::remove_file(&jpath);
    Ok(report)
}

/// A resumed sweep must continue the same study (and shard) in that folder.
fn check_resume(study: &Study, opts: &SweepOptions) -> Result<(), Failed> {
    if !opts.resume {
        return Ok(());
    }
    let Ok(text) = std::fs::read_to_string(opts.out.join("manifest.json")) else { return Ok(()) };
    let m: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let same = m["study_sha256"].as_str() == Some(&study.hash) && m["shard"] == shard_json(opts.shard);
    if same {
        Ok(())
    } else {
        Err(results::another_study(&opts.out, "study or shard"))
    }
}

fn shard_json(shard: Option<(usize, usize)>) -> serde_json::Value {
    shard.map_or(serde_json::Value::Null, |(k, n)| serde_json::json!(format!("{k}/{n}")))
}

/// Writes the final tables and manifest of the runs `done`.
fn finish(
    study: &Study,
    opts: &SweepOptions,
    out: &Path,
    done: &BTreeMap<usize, Record>,
    candidates: usize,
    resumed: usize,
) -> Result<SweepReport, Failed> {
    let names: Vec<String> = study.conditions.iter().map(|c| c.name.clone()).collect();
    let text = results::csv_text(&results::header(study), done.values().map(|r| results::row(r, &names)));
    write_atomic(&out.join(results::RESULTS), &text).map_err(|e| bad_folder(out, e))?;
    let rows = results::candidates(study, done);
    write_atomic(&out.join(results::CANDIDATES), &results::candidates_csv(study, &rows))
        .map_err(|e| bad_folder(out, e))?;
    let best = results::best(study, &rows);
    write_manifest(study, opts, out, candidates, best, true)?;
    Ok(SweepReport {
        out: out.to_path_buf(),
        runs: done.len(),
        resumed,
        failed: done.values().filter(|r| r.status != super::eval::Status::Ok).count(),
        candidates: rows.len(),
        best: best.map(|b| (b.values.clone(), b.score)),
        interrupted: false,
    })
}

fn write_manifest(
    study: &Study,
    opts: &SweepOptions,
    out: &Path,
    candidates: usize,
    best: Option<&CandidateRow>,
    complete: bool,
) -> Result<(), Failed> {
    let names: Vec<&str> = study.dims.iter().map(|d| d.target.name()).collect();
    let fields = serde_json::json!({
        "kind": "sweep",
        "design": format!("{:?}", study.sweep.design).to_lowercase(),
        "design_seed": study.sweep.seed,
        "candidates": candidates,
        "searched": names,
        "shard": shard_json(opts.shard),
        "complete": complete,
        "best": best.map(|b| serde_json::json!({
            "candidate": b.candidate,
            "values": names.iter().zip(&b.values).map(|(k, v)| (k.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
            "score": if b.score.is_finite() { serde_json::json!(b.score) } else { serde_json::Value::Null },
        })),
    });
    results::write_manifest(study, out, &opts.command_line, fields)
}

/// Merges the folders of a sharded sweep of `study` into `out`; fails (E727) when a shard is
/// missing, incomplete or of another study.
pub fn merge(study: &Study, dirs: &[PathBuf], out: &Path, command_line: Vec<String>) -> Result<SweepReport, Failed> {
    let names: Vec<String> = study.conditions.iter().map(|c| c.name.clone()).collect();
    let fail = |msg: String| Failed::message("E727", msg);
    let mut done = BTreeMap::new();
    let mut shards = Vec::new();
    for d in dirs {
        let text = std::fs::read_to_string(d.join("manifest.json"))
            .map_err(|e| fail(format!("`{}` is not a sweep folder: {e}", d.display())))?;
        let m: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        if m["study_sha256"].as_str() != Some(&study.hash) {
            return Err(fail(format!("`{}` holds another study's results (or the study changed since)", d.display())));
        }
        if m["complete"] != serde_json::json!(true) {
            return Err(fail(format!("the sweep in `{}` did not finish; finish it with --resume first", d.display())));
        }
        shards.push(m["shard"].as_str().unwrap_or("1/1").to_string());
        done.extend(results::read_records(&d.join(results::RESULTS), study, &names, false));
    }
    let points = design(study)?.len();
    let expected = points * names.len();
    if done.len() != expected {
        return Err(fail(format!(
            "the folders hold {} of the study's {expected} runs (shards {}); is one missing?",
            done.len(),
            shards.join(", ")
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| bad_folder(out, e))?;
    let opts = SweepOptions { out: out.to_path_buf(), command_line, ..SweepOptions::default() };
    finish(study, &opts, out, &done, points, 0)
}
