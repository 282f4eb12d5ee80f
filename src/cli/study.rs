//! cli/study: `tensile sweep` and `tensile optimize` (the study library's command line).
//!
//! Owns: their flags, the progress bar of a study (runs done, the best score so far), and
//! the closing lines. Everything else is `crate::study`.

use super::Reporter;
use crate::study::{self, Study};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

/// `tensile sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The study file (`cdn/studies/*.toml`).
    pub study: PathBuf,
    /// Output folder (default `out/STUDY-sweep`).
    #[arg(short, long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Runs at once (default: every core). Results do not depend on it.
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Write every run's trace to DIR/traces/run-NNNNNN.csv.
    #[arg(long)]
    pub keep_traces: bool,
    /// Continue an interrupted sweep in DIR, skipping the runs it finished.
    #[arg(long)]
    pub resume: bool,
    /// Run only shard K of N (candidates K-1, K-1+N, ...), e.g. for a cluster job array.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Merge the folders of a sharded sweep into -o instead of running.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub merge: Vec<PathBuf>,
    /// The engine.
    #[command(flatten)]
    pub engine: super::EngineOpt,
    /// The loading budgets of the controller.
    #[command(flatten)]
    pub limit: super::LimitOpt,
}

/// `tensile optimize`.
#[derive(clap::Args, Debug)]
pub struct OptimizeArgs {
    /// The study file (`cdn/studies/*.toml`).
    pub study: PathBuf,
    /// Output folder (default `out/STUDY-optimize`).
    #[arg(short, long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Runs at once (default: every core). Results do not depend on it.
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Candidates to evaluate at most (replaces the study's `budget`).
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// The optimiser's seed (replaces the study's `seed`).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Continue from DIR/checkpoint.json.
    #[arg(long)]
    pub resume: bool,
    /// The engine.
    #[command(flatten)]
    pub engine: super::EngineOpt,
    /// The loading budgets of the controller.
    #[command(flatten)]
    pub limit: super::LimitOpt,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard expects K/N with 1 <= K <= N, got `{s}`");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

fn jobs(j: Option<usize>) -> anyhow::Result<usize> {
    match j {
        Some(0) => Err(super::UsageError::new("--jobs must be at least 1").into()),
        Some(n) => Ok(n),
        None => Ok(study::eval::default_jobs()),
    }
}

fn bar(r: &Reporter, total: usize) -> Option<ProgressBar> {
    if r.quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    b.set_style(style);
    Some(b)
}

fn command_line() -> Vec<String> {
    std::env::args().collect()
}

/// The first few searched values, `name=value`.
fn named(study: &Study, values: &[String]) -> String {
    const SHOWN: usize = 4;
    let mut s: Vec<String> =
        study.dims.iter().zip(values).take(SHOWN).map(|(d, v)| format!("{}={v}", d.target.name())).collect();
    if values.len() > SHOWN {
        s.push(format!("and {} more", values.len() - SHOWN));
    }
    s.join(" ")
}

/// `tensile sweep`.
pub fn sweep(a: &SweepArgs, r: &Reporter) -> anyhow::Result<i32> {
    let study = Study::load(&a.study).map_err(|f| r.failed(f))?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{}-sweep", study.name)));
    if !a.merge.is_empty() {
        let rep = study::merge(&study, &a.merge, &out, command_line()).map_err(|f| r.failed(f))?;
        report_sweep(r, &study, &rep, "merged");
        return Ok(0);
    }
    let opts = study::SweepOptions {
        jobs: jobs(a.jobs)?,
        out,
        keep_traces: a.keep_traces,
        resume: a.resume,
        shard: a.shard,
        command_line: command_line(),
        engine: a.engine.engine(r),
        limits: a.limit.limits()?,
        stop: Some(super::signal::interrupt_flag()),
    };
    let mut pb: Option<Option<ProgressBar>> = None;
    let mut best: Option<f64> = None;
    let rep = study::sweep(&study, &opts, |p| {
        let b = pb.get_or_insert_with(|| bar(r, p.total));
        if p.record.status == study::eval::Status::Ok && best.is_none_or(|b| study.objective.better(p.record.score, b))
        {
            best = Some(p.record.score);
        }
        if let Some(b) = b {
            b.set_prefix("sweep");
            b.set_position(p.done as u64);
            b.set_message(best.map_or_else(String::new, |s| format!("best run {s:.4}")));
        }
    })
    .map_err(|f| r.failed(f))?;
    if let Some(Some(b)) = pb {
        b.finish_and_clear();
    }
    if rep.interrupted {
        let msg = format!(
            "after {} of the sweep's runs ({} failed); they are in {}/{} and `--resume` runs the rest",
            rep.runs,
            rep.failed,
            rep.out.display(),
            study::results::JOURNAL
        );
        return Err(super::signal::Interrupted(msg).into());
    }
    report_sweep(r, &study, &rep, "wrote");
    Ok(0)
}

fn report_sweep(r: &Reporter, study: &Study, rep: &study::SweepReport, verb: &str) {
    let best = rep.best.as_ref().map_or_else(String::new, |(v, s)| format!(", best {s} ({})", named(study, v)));
    let resumed = if rep.resumed > 0 { format!(", {} resumed", rep.resumed) } else { String::new() };
    r.info(format!(
        "sweep: {} runs of {} candidates × {} conditions ({} failed{resumed}){best}, {verb} {}",
        rep.runs,
        rep.candidates,
        study.conditions.len(),
        rep.failed,
        rep.out.display()
    ));
}

/// `tensile optimize`.
pub fn optimize(a: &OptimizeArgs, r: &Reporter) -> anyhow::Result<i32> {
    let study = Study::load(&a.study).map_err(|f| r.failed(f))?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{}-optimize", study.name)));
    let stop = super::signal::interrupt_flag();
    let opts = study::OptimizeOptions {
        jobs: jobs(a.jobs)?,
        out,
        resume: a.resume,
        budget: a.budget,
        seed: a.seed,
        command_line: command_line(),
        engine: a.engine.engine(r),
        limits: a.limit.limits()?,
        stop: Some(stop.clone()),
    };
    let mut pb: Option<Option<ProgressBar>> = None;
    let rep = study::optimize(&study, &opts, |p| {
        let b = pb.get_or_insert_with(|| bar(r, p.budget));
        if let Some(b) = b {
            b.set_prefix("optimize");
            b.set_position(p.evaluations as u64);
            b.set_message(format!("best {:.4}, generation runs {}/{}", p.best.score, p.runs.0, p.runs.1));
        }
    });
    if let Some(Some(b)) = pb {
        b.finish_and_clear();
    }
    let rep = match rep {
        Err(f) if f.code() == Some("E728") && stop.load(std::sync::atomic::Ordering::SeqCst) => {
            return Err(
                super::signal::Interrupted("before the first generation finished; nothing was kept".into()).into()
            )
        }
        other => other.map_err(|f| r.failed(f))?,
    };
    if rep.interrupted {
        let msg = format!(
            "after {} generations ({} candidates; the generation in progress is dropped); {} holds them and `--resume` continues",
            rep.generations,
            rep.evaluations,
            rep.out.display()
        );
        return Err(super::signal::Interrupted(msg).into());
    }
    let holdout = rep.holdout.map_or_else(String::new, |h| format!(", held out {h}"));
    let resumed = if rep.resumed { " (resumed)" } else { "" };
    r.info(format!(
        "optimize: {} candidates in {} generations{resumed}, best {} ({}){holdout}, wrote {}",
        rep.evaluations,
        rep.generations,
        rep.best.score,
        named(&study, &rep.best.values),
        rep.out.display()
    ));
    Ok(0)
}
