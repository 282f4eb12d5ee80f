//! study/eval: one candidate under one condition, and many of them on worker threads.
//!
//! Owns: the [`SimSpec`] of a run (the study's base, the candidate's values, the condition's
//! values on top), running it as a [`Session`] without a trace (or with one when traces are
//! kept), the controllers loaded once per set of defines and controller overrides and shared
//! by the threads, the [`Record`] of a run (its fields, score, status and diagnostic: a run
//! that fails is recorded and scored `failed`, never an error of the study), and [`map`],
//! the pool that runs indexed jobs on N threads and hands back the results in index order,
//! so nothing a study writes depends on the number of threads.

use super::file::{Condition, Study};
use super::objective::{summary_fields, Fields};
use super::space::{Dimension, Target};
use crate::session::{Controller, Failed, Overlay, Session, SimSpec};
use crate::trace::Trace;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// It ran its duration.
    Ok,
    /// It stopped early (diverged, a bad value): the diagnostic says why.
    Failed,
    /// It could not start (a candidate value the model or controller rejects).
    Error,
    /// A signal stopped it: not a result (never written to a table or a journal).
    Interrupted,
}

impl Status {
    /// As written in results.csv.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Error => "error",
            Status::Interrupted => "interrupted",
        }
    }

    /// Read back from results.csv.
    pub fn parse(s: &str) -> Option<Status> {
        Some(match s {
            "ok" => Status::Ok,
            "failed" => Status::Failed,
            "error" => Status::Error,
            _ => return None,
        })
    }
}

/// One run of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Run index: candidate × number of conditions + condition.
    pub run: usize,
    /// Candidate index.
    pub candidate: usize,
    /// Condition index.
    pub condition: usize,
    /// The candidate's values as given to the run.
    pub values: Vec<String>,
    /// The seed the run used.
    pub seed: u64,
    /// How it ended.
    pub status: Status,
    /// The diagnostic's code (empty when ok).
    pub code: String,
    /// The diagnostic's message (empty when ok).
    pub message: String,
    /// The summary's numbers (None when the run could not start).
    pub fields: Option<Fields>,
    /// The run's score, penalties included.
    pub score: f64,
}

/// Runs a study's candidates.
pub struct Evaluator<'a> {
    study: &'a Study,
    base: SimSpec,
    controllers: Mutex<BTreeMap<(Vec<(String, String)>, Vec<String>), Arc<Controller>>>,
    /// Where traces go (None: no trace is recorded).
    pub traces: Option<PathBuf>,
    /// Once set, every run in progress stops after its current step (as [`Status::Interrupted`]).
    stop: Option<Arc<AtomicBool>>,
}

/// Most controllers kept loaded at once (a study over controller overrides loads one per candidate).
const CACHE: usize = 64;

impl<'a> Evaluator<'a> {
    /// An evaluator of `study`'s runs.
    pub fn new(study: &'a Study) -> Evaluator<'a> {
        let mut base = study.base.spec();
        base.outputs = Default::default();
        base.record = crate::session::Record::none();
        Evaluator { study, base, controllers: Mutex::new(BTreeMap::new()), traces: None, stop: None }
    }

    /// The evaluator with every run on `engine`.
    pub fn with_engine(mut self, engine: crate::integrate::Engine) -> Evaluator<'a> {
        self.base.engine = engine;
        self
    }

    /// The evaluator whose runs stop after their current step once `stop` is set.
    pub fn with_stop(mut self, stop: Option<Arc<AtomicBool>>) -> Evaluator<'a> {
        self.stop = stop;
        self
    }

    /// The evaluator with every controller loaded under the budgets `limits`.
    pub fn with_limits(mut self, limits: crate::model::Limits) -> Evaluator<'a> {
        self.base.limits = limits;
        self
    }

    /// The texts of a candidate's values at unit coordinates `unit`.
    pub fn values(&self, unit: &[f64]) -> Vec<String> {
        self.study.dims.iter().zip(unit).map(|(d, &u)| d.text(u)).collect()
    }

    /// The spec of a run of `values` under `cond`.
    pub fn spec(&self, values: &[String], cond: &Condition) -> SimSpec {
        spec_of(&self.base, &self.study.dims, values, cond)
    }

    /// Loads what the run of `values` under `cond` needs without running it, so a study whose
    /// every run would fail the same way (a misspelt key) stops before it starts.
    pub fn preflight(&self, values: &[String], cond: &Condition) -> Result<(), Failed> {
        self.session(&self.spec(values, cond)).map(|_| ())
    }

    fn session(&self, spec: &SimSpec) -> Result<Session, Failed> {
        let Some(path) = &spec.controller else { return Session::new(spec) };
        let (_, params) = spec.split_params();
        let key = (spec.defines.clone(), params.clone());
        let cached = self.controllers.lock().unwrap_or_else(|e| e.into_inner()).get(&key).cloned();
        let c = match cached {
            Some(c) => c,
            None => {
                let c = Arc::new(Controller::load_within(path, &spec.defines, &params, spec.limits)?);
                let mut cache = self.controllers.lock().unwrap_or_else(|e| e.into_inner());
                if cache.len() >= CACHE {
                    cache.clear();
                }
                cache.insert(key, Arc::clone(&c));
                c
            }
        };
        Session::with_controller(spec, &c)
    }

    /// Runs candidate `candidate` (values `values`) under condition `condition`.
    pub fn run(&self, candidate: usize, condition: usize, values: &[String]) -> Record {
        let cond = &self.study.conditions[condition];
        self.run_under(candidate, condition, cond, self.study.conditions.len(), values)
    }

    /// Runs a candidate under any condition (the held-out ones too); `per` is the number of
    /// conditions of its set (for the run index).
    pub fn run_under(
        &self,
        candidate: usize,
        condition: usize,
        cond: &Condition,
        per: usize,
        values: &[String],
    ) -> Record {
        let mut spec = self.spec(values, cond);
        spec.record =
            if self.traces.is_some() { crate::session::Record::default() } else { crate::session::Record::none() };
        let seed = spec.seed.unwrap_or(crate::session::spec::DEFAULT_SEED);
        let run = candidate * per + condition;
        let mut rec = Record {
            run,
            candidate,
            condition,
            values: values.to_vec(),
            seed,
            status: Status::Ok,
            code: String::new(),
            message: String::new(),
            fields: None,
            score: self.study.objective.failed,
        };
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.session(&spec).map(|mut s| {
                if let Some(flag) = &self.stop {
                    s.stop_when(flag.clone());
                }
                s.run();
                s.finish()
            })
        }));
        match outcome {
            Err(_) => {
                rec.status = Status::Error;
                rec.code = "E790".into();
                rec.message = "internal error: the run panicked".into();
            }
            Ok(Err(f)) => {
                rec.status = Status::Error;
                if let Some(d) = f.diagnostics.iter().find(|d| d.severity == crate::diagnostic::Severity::Error) {
                    rec.code = d.code.to_string();
                    rec.message = d.message.clone();
                }
            }
            Ok(Ok(out)) if out.interrupted.is_some() => {
                rec.status = Status::Interrupted;
                rec.code = "E130".into();
                rec.message = "interrupted".into();
            }
            Ok(Ok(out)) => {
                let mut fields = summary_fields(&out.summary);
                for (d, v) in self.study.dims.iter().zip(values) {
                    if let Ok(x) = v.trim().parse::<f64>() {
                        fields.insert(d.target.name().to_string(), x);
                    }
                }
                for (k, v) in cond
                    .defines
                    .iter()
                    .cloned()
                    .chain(cond.params.iter().filter_map(|p| crate::session::spec::key_value(p)))
                {
                    if let Ok(x) = v.trim().parse::<f64>() {
                        fields.insert(k, x);
                    }
                }
                if let Some(f) = &out.failure {
                    rec.status = Status::Failed;
                    let d = f.diagnostic();
                    rec.code = d.code.to_string();
                    rec.message = format!("at t = {} s: {}", f.time, d.message);
                } else {
                    rec.score = self.study.objective.score(Some(&fields));
                }
                rec.fields = Some(fields);
                if let Some(dir) = &self.traces {
                    write_trace(dir, run, &out.trace, &mut rec);
                }
            }
        }
        rec
    }
}

fn write_trace(dir: &std::path::Path, run: usize, trace: &Trace, rec: &mut Record) {
    let path = dir.join(format!("run-{run:06}.csv"));
    if let Err(e) = crate::trace::csv::write_to(trace, &path) {
        rec.message = format!("{} (the trace could not be written to {}: {e})", rec.message, path.display());
    }
}

/// The spec of one run: `base`, then the candidate's values, then the condition's.
pub fn spec_of(base: &SimSpec, dims: &[Dimension], values: &[String], cond: &Condition) -> SimSpec {
    let mut defines = Vec::new();
    let mut params = Vec::new();
    for (d, v) in dims.iter().zip(values) {
        match &d.target {
            Target::Param(k) => params.push(format!("{k}={v}")),
            Target::Define(k) => defines.push((k.clone(), v.clone())),
        }
    }
    let o = Overlay { defines, params, ..Overlay::default() };
    let c = Overlay {
        defines: cond.defines.clone(),
        params: cond.params.clone(),
        seed: cond.seed,
        terrain: cond.terrain.clone(),
        duration: cond.duration,
        ..Overlay::default()
    };
    base.clone().overlay(&o).overlay(&c)
}

/// Runs `f` on `jobs` threads for every index in `items`, calling `done` on the calling
/// thread as each finishes (in completion order), and returns the results in the order of
/// `items`.
pub fn map<R: Send>(jobs: usize, items: &[usize], f: impl Fn(usize) -> R + Sync, done: impl FnMut(&R)) -> Vec<R> {
    map_until(jobs, items, None, f, done)
}

/// [`map`] that starts no new item once `stop` is set: the items in progress finish, and
/// the results of those that ran are returned in the order of `items` (fewer than `items`
/// when it stopped early).
pub fn map_until<R: Send>(
    jobs: usize,
    items: &[usize],
    stop: Option<&AtomicBool>,
    f: impl Fn(usize) -> R + Sync,
    mut done: impl FnMut(&R),
) -> Vec<R> {
    let jobs = jobs.clamp(1, items.len().max(1));
    let next = AtomicUsize::new(0);
    let mut out: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, f) = (&next, &f);
            s.spawn(move || loop {
                if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= items.len() {
                    break;
                }
                if tx.send((k, f(items[k]))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (k, r) in rx {
            done(&r);
            out[k] = Some(r);
        }
    });
    out.into_iter().flatten().collect()
}

/// The number of jobs when none is given: every core.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    #[test]
    fn map_keeps_order_for_any_jobs() {
        let items: Vec<usize> = (0..50).collect();
        let square = |i: usize| i * i;
        let one = super::map(1, &items, square, |_| {});
        let mut seen = 0;
        let four = super::map(4, &items, square, |_| seen += 1);
        assert_eq!(one, four);
        assert_eq!(seen, 50);
        assert_eq!(one[7], 49);
    }
}
