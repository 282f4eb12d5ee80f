//! study/optimize: `tensile optimize`, CMA-ES over a study's unit cube.
//!
//! Owns: the optimisation loop (one [`Cmaes`] generation at a time, its candidates under
//! every condition on N threads, points repaired into the unit cube by reflection before
//! they are evaluated and told, a run that fails scored the objective's `failed` value),
//! the budget (a generation that would pass it is not started), the checkpoint written after
//! every generation (`checkpoint.json`: the optimiser's state, the history and the best so
//! far; `--resume` continues from it and ends where the uninterrupted run would have), and
//! the outputs: `history.csv` (one row per candidate), `convergence.svg` (best so far and the
//! generation's mean), `best.toml` (a scenario that reproduces the best candidate's run
//! under the first condition with `tensile sim`), `holdout.csv` (the best candidate under
//! the held-out conditions) and `manifest.json`.

use super::cmaes::Cmaes;
use super::eval::{map, map_until, spec_of, Evaluator, Record, Status};
use super::file::{Start, Study};
use super::results::{self, bad_folder, num};
use super::space::Rng;
use crate::session::{Failed, SimSpec};
use crate::trace::plot::{Figure, Panel, Series};
use crate::trace::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How an optimisation runs.
#[derive(Clone, Debug, Default)]
pub struct OptimizeOptions {
    /// Worker threads.
    pub jobs: usize,
    /// The output folder.
    pub out: PathBuf,
    /// Continue from the folder's checkpoint.
    pub resume: bool,
    /// Replaces the study's budget (candidates).
    pub budget: Option<usize>,
    /// Replaces the study's seed.
    pub seed: Option<u64>,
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

/// One candidate of the history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluated {
    /// Generation (from 0).
    pub generation: u64,
    /// Candidate index over the whole optimisation.
    pub candidate: usize,
    /// Unit coordinates.
    pub unit: Vec<f64>,
    /// Values as given to the runs.
    pub values: Vec<String>,
    /// Aggregated score.
    pub score: f64,
    /// Runs that failed or could not start.
    pub failed: usize,
    /// The first failure's diagnostic (code: message).
    pub failure: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Checkpoint {
    study_sha256: String,
    seed: u64,
    es: Cmaes,
    history: Vec<Evaluated>,
}

/// A generation finished.
pub struct Progress<'a> {
    /// Candidates evaluated.
    pub evaluations: usize,
    /// The budget.
    pub budget: usize,
    /// The best so far.
    pub best: &'a Evaluated,
    /// Runs finished in the current generation, and its number of runs.
    pub runs: (usize, usize),
}

/// What an optimisation found.
#[derive(Clone, Debug)]
pub struct OptimizeReport {
    /// The output folder.
    pub out: PathBuf,
    /// Generations run.
    pub generations: u64,
    /// Candidates evaluated.
    pub evaluations: usize,
    /// The best candidate.
    pub best: Evaluated,
    /// Its score under the held-out conditions (None without any).
    pub holdout: Option<f64>,
    /// Whether it continued a checkpoint.
    pub resumed: bool,
    /// Whether a signal stopped it: the generation in progress is dropped, and the files
    /// are those of the last whole generation (`--resume` continues from its checkpoint).
    pub interrupted: bool,
}

const CHECKPOINT: &str = "checkpoint.json";

/// Folds a coordinate into `[0, 1]` by reflection at the bounds.
pub fn reflect(x: f64) -> f64 {
    if !x.is_finite() {
        return 0.5;
    }
    let m = x.rem_euclid(2.0);
    if m > 1.0 {
        2.0 - m
    } else {
        m
    }
}

fn start(study: &Study, seed: u64) -> Vec<f64> {
    match &study.optimize.start {
        Start::Center => vec![0.5; study.dims.len()],
        Start::Random => {
            let mut rng = Rng::new(seed, 0);
            (0..study.dims.len()).map(|_| rng.uniform()).collect()
        }
        Start::Point(p) => p.clone(),
    }
}

/// Runs the optimisation of `study`.
pub fn optimize(
    study: &Study,
    opts: &OptimizeOptions,
    mut progress: impl FnMut(&Progress),
) -> Result<OptimizeReport, Failed> {
    let seed = opts.seed.unwrap_or(study.optimize.seed);
    let budget = opts.budget.unwrap_or(study.optimize.budget);
    let ev = Evaluator::new(study).with_engine(opts.engine).with_limits(opts.limits).with_stop(opts.stop.clone());
    let x0 = start(study, seed);
    ev.preflight(&ev.values(&x0), &study.conditions[0])?;
    std::fs::create_dir_all(&opts.out).map_err(|e| bad_folder(&opts.out, e))?;
    let (mut cp, resumed) = match opts.resume.then(|| read_checkpoint(&opts.out)).flatten() {
        Some(cp) if cp.study_sha256 == study.hash && cp.seed == seed => (cp, true),
        Some(_) => return Err(results::another_study(&opts.out, "study or seed")),
        None => {
            let es = Cmaes::new(x0, study.optimize.sigma, study.optimize.population);
            (Checkpoint { study_sha256: study.hash.clone(), seed, es, history: Vec::new() }, false)
        }
    };
    let per = study.conditions.len();
    let mut interrupted = false;
    while cp.history.len() + cp.es.lambda <= budget && !cp.es.converged(1e-12) {
        let g = cp.es.generation;
        let points: Vec<Vec<f64>> =
            cp.es.ask(&mut Rng::new(seed, g + 1)).into_iter().map(|p| p.into_iter().map(reflect).collect()).collect();
        let values: Vec<Vec<String>> = points.iter().map(|p| ev.values(p)).collect();
        let first = cp.history.len();
        let items: Vec<usize> = (0..points.len() * per).collect();
        let mut finished = 0;
        let best_before = best_of(study, &cp.history).cloned();
        let records = map_until(
            opts.jobs,
            &items,
            opts.stop.as_deref(),
            |k| ev.run(first + k / per, k % per, &values[k / per]),
            |_| {
                finished += 1;
                if let Some(b) = &best_before {
                    progress(&Progress { evaluations: first, budget, best: b, runs: (finished, items.len()) });
                }
            },
        );
        if records.len() < items.len() || records.iter().any(|r| r.status == Status::Interrupted) {
            interrupted = true;
            break;
        }
        let gen: Vec<Evaluated> = records
            .chunks(per)
            .zip(points.iter().zip(&values))
            .enumerate()
            .map(|(i, (rs, (p, v)))| evaluated(study, g, first + i, p, v, rs))
            .collect();
        let losses: Vec<f64> = gen.iter().map(|e| study.objective.loss(e.score)).collect();
        cp.es.tell(&points, &losses);
        cp.history.extend(gen);
        write_generation(study, &opts.out, &cp)?;
        let best = best_of(study, &cp.history).expect("a generation was evaluated");
        progress(&Progress { evaluations: cp.history.len(), budget, best, runs: (items.len(), items.len()) });
    }
    if interrupted {
        return interrupted_report(study, opts, &cp, resumed);
    }
    if cp.history.is_empty() {
        return Err(Failed::message(
            "E723",
            format!("the budget ({budget}) is smaller than one generation ({} candidates)", cp.es.lambda),
        ));
    }
    write_generation(study, &opts.out, &cp)?;
    let best = best_of(study, &cp.history).expect("not empty").clone();
    let holdout = holdout(study, &ev, &best, &opts.out, opts.jobs)?;
    if opts.stop.as_ref().is_some_and(|s| s.load(std::sync::atomic::Ordering::SeqCst)) {
        return interrupted_report(study, opts, &cp, resumed);
    }
    write_best(study, &opts.out, &best, holdout)?;
    write_manifest(study, opts, &cp, &best, holdout, seed, budget)?;
    Ok(OptimizeReport {
        out: opts.out.clone(),
        generations: cp.es.generation,
        evaluations: cp.history.len(),
        best,
        holdout,
        resumed,
        interrupted: false,
    })
}

/// The report of an optimisation a signal stopped (E728 before any generation finished).
fn interrupted_report(
    study: &Study,
    opts: &OptimizeOptions,
    cp: &Checkpoint,
    resumed: bool,
) -> Result<OptimizeReport, Failed> {
    let Some(best) = best_of(study, &cp.history) else {
        return Err(Failed::message("E728", "interrupted before the first generation finished; nothing to keep"));
    };
    Ok(OptimizeReport {
        out: opts.out.clone(),
        generations: cp.es.generation,
        evaluations: cp.history.len(),
        best: best.clone(),
        holdout: None,
        resumed,
        interrupted: true,
    })
}

fn read_checkpoint(out: &Path) -> Option<Checkpoint> {
    serde_json::from_str(&std::fs::read_to_string(out.join(CHECKPOINT)).ok()?).ok()
}

fn evaluated(
    study: &Study,
    generation: u64,
    candidate: usize,
    unit: &[f64],
    values: &[String],
    rs: &[Record],
) -> Evaluated {
    let scores: Vec<f64> = rs.iter().map(|r| r.score).collect();
    let bad: Vec<&Record> = rs.iter().filter(|r| r.status != Status::Ok).collect();
    Evaluated {
        generation,
        candidate,
        unit: unit.to_vec(),
        values: values.to_vec(),
        score: study.objective.aggregate(&scores),
        failed: bad.len(),
        failure: bad.first().map_or_else(String::new, |r| format!("{}: {}", r.code, r.message)),
    }
}

/// The best candidate so far (the earliest of equals).
pub fn best_of<'h>(study: &Study, history: &'h [Evaluated]) -> Option<&'h Evaluated> {
    history.iter().fold(None, |b: Option<&Evaluated>, e| match b {
        Some(b) if !study.objective.better(e.score, b.score) => Some(b),
        _ => Some(e),
    })
}

/// history.csv, convergence.svg and the checkpoint, each written whole.
fn write_generation(study: &Study, out: &Path, cp: &Checkpoint) -> Result<(), Failed> {
    let mut h = vec!["generation".to_string(), "candidate".into()];
    h.extend(study.dims.iter().map(|d| d.target.name().to_string()));
    h.extend(["score", "best_so_far", "runs_failed", "failure"].iter().map(|s| s.to_string()));
    let mut best: Option<f64> = None;
    let rows = cp.history.iter().map(|e| {
        best = Some(match best {
            Some(b) if !study.objective.better(e.score, b) => b,
            _ => e.score,
        });
        let mut r = vec![e.generation.to_string(), e.candidate.to_string()];
        r.extend(e.values.iter().cloned());
        r.extend([num(e.score), num(best.unwrap_or(e.score)), e.failed.to_string(), e.failure.clone()]);
        r
    });
    let text = results::csv_text(&h, rows.collect::<Vec<_>>());
    write_atomic(&out.join("history.csv"), &text).map_err(|e| bad_folder(out, e))?;
    let svg = crate::trace::plot::to_svg(&convergence(study, &cp.history));
    write_atomic(&out.join("convergence.svg"), svg.as_bytes()).map_err(|e| bad_folder(out, e))?;
    let json = serde_json::to_string(cp).unwrap_or_default();
    write_atomic(&out.join(CHECKPOINT), json.as_bytes()).map_err(|e| bad_folder(out, e))
}

/// Best so far and the generation's mean score, per generation.
pub fn convergence(study: &Study, history: &[Evaluated]) -> Figure {
    let (mut xs, mut best, mut mean) = (Vec::new(), Vec::new(), Vec::new());
    let mut b: Option<f64> = None;
    for chunk in history.chunk_by(|a, c| a.generation == c.generation) {
        let ok: Vec<f64> =
            chunk.iter().map(|e| e.score).filter(|s| s.is_finite() && *s != study.objective.failed).collect();
        for e in chunk {
            b = Some(match b {
                Some(v) if !study.objective.better(e.score, v) => v,
                _ => e.score,
            });
        }
        xs.push(chunk[0].generation as f64 + 1.0);
        best.push(b.unwrap_or(f64::NAN));
        mean.push(if ok.is_empty() { f64::NAN } else { ok.iter().sum::<f64>() / ok.len() as f64 });
    }
    let panel = Panel {
        x_label: "generation".into(),
        y_label: format!("score: {}", study.objective.expr.text),
        series: vec![
            Series::new("generation mean", xs.clone(), mean, crate::trace::plot::PALETTE[1]),
            Series::new("best so far", xs, best, crate::trace::plot::PALETTE[0]),
        ],
        ..Panel::default()
    };
    Figure {
        title: format!("tensile optimize {}: convergence", study.name),
        width: 800,
        height: 450,
        panels: vec![panel],
    }
}

/// Runs the best candidate under the held-out conditions, writing holdout.csv.
fn holdout(study: &Study, ev: &Evaluator, best: &Evaluated, out: &Path, jobs: usize) -> Result<Option<f64>, Failed> {
    if study.holdout.is_empty() {
        return Ok(None);
    }
    let per = study.holdout.len();
    let items: Vec<usize> = (0..per).collect();
    let rs: Vec<Record> = map(jobs, &items, |j| ev.run_under(0, j, &study.holdout[j], per, &best.values), |_| {});
    if rs.iter().any(|r| r.status == Status::Interrupted) {
        return Ok(None);
    }
    let names: Vec<String> = study.holdout.iter().map(|c| c.name.clone()).collect();
    let text = results::csv_text(&results::header(study), rs.iter().map(|r| results::row(r, &names)));
    write_atomic(&out.join("holdout.csv"), &text).map_err(|e| bad_folder(out, e))?;
    Ok(Some(study.objective.aggregate(&rs.iter().map(|r| r.score).collect::<Vec<_>>())))
}

/// best.toml: the base scenario with the best values and the first condition.
fn write_best(study: &Study, out: &Path, best: &Evaluated, holdout: Option<f64>) -> Result<(), Failed> {
    let spec = spec_of(&study.base.spec(), &study.dims, &best.values, &study.conditions[0]);
    let note = format!(
        "# Written by `tensile optimize {}`: candidate {} of generation {}, score {} ({} over {} condition(s){}).\n# This scenario is its run under the first condition ({}).\n",
        crate::session::manifest::display_path(&study.path),
        best.candidate,
        best.generation + 1,
        num(best.score),
        if study.objective.over == super::objective::Over::Mean { "mean" } else { "worst" },
        study.conditions.len(),
        holdout.map_or_else(String::new, |h| format!("; held out: {}", num(h))),
        study.conditions[0].name,
    );
    let text = note + &scenario_toml(&spec, &format!("out/{}-best", study.name));
    write_atomic(&out.join("best.toml"), text.as_bytes()).map_err(|e| bad_folder(out, e))
}

fn quote(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

/// A `-p` key as a TOML key: dotted bare keys (`motors.max_velocity`, the scenarios' own
/// form) when every part is a bare key, else the whole key quoted (`"gyro.τ_max"`).
fn toml_key(k: &str) -> String {
    let bare = |p: &str| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if k.split('.').all(bare) {
        k.to_string()
    } else {
        quote(k)
    }
}

/// A spec as scenario text.
pub fn scenario_toml(spec: &SimSpec, dir: &str) -> String {
    use crate::session::manifest::display_path;
    let mut t = String::new();
    if let Some(title) = &spec.title {
        t += &format!("title = {}\n", quote(title));
    }
    match &spec.controller {
        Some(c) => t += &format!("controller = {}\n", quote(&display_path(c))),
        None => t += "passive = true\n",
    }
    t += &format!("model = {}\n", quote(&display_path(&spec.model)));
    if let Some(terrain) = &spec.terrain {
        t += &format!("terrain = {}\n", quote(terrain));
    }
    t += &format!("duration = {}\n", num(spec.duration));
    if let Some(seed) = spec.seed {
        t += &format!("seed = {seed}\n");
    }
    if !spec.defines.is_empty() {
        t += "\n[defines]\n";
        for (k, v) in &spec.defines {
            t += &format!("{} = {}\n", quote(k), quote(v));
        }
    }
    if !spec.params.is_empty() {
        t += "\n[params]\n";
        for p in &spec.params {
            let (k, v) = crate::session::spec::key_value(p).unwrap_or_default();
            let v = if v.trim().parse::<f64>().is_ok_and(f64::is_finite) { v } else { quote(&v) };
            t += &format!("{} = {v}\n", toml_key(&k));
        }
    }
    t + &format!("\n[outputs]\ndir = {}\n", quote(dir))
}

fn write_manifest(
    study: &Study,
    opts: &OptimizeOptions,
    cp: &Checkpoint,
    best: &Evaluated,
    holdout: Option<f64>,
    seed: u64,
    budget: usize,
) -> Result<(), Failed> {
    let names: Vec<&str> = study.dims.iter().map(|d| d.target.name()).collect();
    let finite = |v: f64| if v.is_finite() { serde_json::json!(v) } else { serde_json::Value::Null };
    let fields = serde_json::json!({
        "kind": "optimize",
        "seed": seed,
        "budget": budget,
        "population": cp.es.lambda,
        "generations": cp.es.generation,
        "evaluations": cp.history.len(),
        "holdout_conditions": study.holdout.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "best": {
            "candidate": best.candidate,
            "generation": best.generation,
            "values": names.iter().zip(&best.values).map(|(k, v)| (k.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
            "score": finite(best.score),
            "holdout_score": holdout.map(finite),
        },
    });
    results::write_manifest(study, &opts.out, &opts.command_line, fields)
}
