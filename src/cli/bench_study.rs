//! cli/bench_study: `tensile bench study`, the throughput of a parameter study.
//!
//! Runs the reactive sweep `cdn/studies/reactive-gain.toml` (9 candidates × 3 headings) with
//! 60 simulated s per run: as a sweep on 1 job and on 2 jobs, and as the same 27 runs made one
//! by one as bare sessions over the same loaded controllers (`Session::with_controller`, one
//! `Controller` per set of overrides, as the sweep shares them: the difference is the study's
//! own work, its threads, journal, tables and scores) and as fresh `Session::new` runs (each
//! loading and compiling its controller, as a naive loop does). Reports the
//! evaluations per second, the 2-job speed-up (goal: at least 1.8x on 2 cores) and the
//! per-evaluation overhead of the sweep against the bare runs (goal: under 5 %), fastest of
//! the repetitions, interleaved.

use crate::integrate::Engine;
use crate::session::{Controller, Session};
use crate::study::{self, Study};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

/// The study benchmarked.
const STUDY: &str = "cdn/studies/reactive-gain.toml";

/// The benchmark's report.
pub fn study_bench(quick: bool, engine: Engine) -> anyhow::Result<String> {
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 3) };
    let mut s = Study::load(std::path::Path::new(STUDY)).map_err(|f| anyhow::anyhow!("{f}"))?;
    s.base.duration = Some(secs);
    let dir = std::env::temp_dir().join(format!("tensile-bench-study-{}", std::process::id()));
    let (mut one, mut two, mut bare, mut fresh) = (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut runs = 0;
    for _ in 0..reps {
        bare = bare.min(time_bare(&s, true, engine)?);
        fresh = fresh.min(time_bare(&s, false, engine)?);
        for (jobs, best) in [(1, &mut one), (2, &mut two)] {
            let opts = study::SweepOptions { jobs, out: dir.join(format!("j{jobs}")), engine, ..Default::default() };
            let t = Instant::now();
            let rep = study::sweep(&s, &opts, |_| {}).map_err(|f| anyhow::anyhow!("{f}"))?;
            *best = best.min(t.elapsed().as_secs_f64());
            runs = rep.runs;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let rate = |t: f64| runs as f64 / t;
    let speedup = one / two;
    let overhead = (one - bare) / bare * 100.0;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok(format!(
        "study benchmark: {STUDY}, {runs} runs of {secs} simulated s, fastest of {reps}, {cores} core(s)\n  \
         fresh sessions, one by one: {fresh:.2} s ({:.2} runs/s: each loads and compiles its controller)\n  \
         bare sessions, one by one:  {bare:.2} s ({:.2} runs/s: the controllers loaded once, as the sweep does)\n  \
         sweep, 1 job:               {one:.2} s ({:.2} runs/s), overhead against the bare runs {overhead:+.1} % (goal < 5 %)\n  \
         sweep, 2 jobs:              {two:.2} s ({:.2} runs/s), {speedup:.2}x the 1-job sweep (goal >= 1.8x) {}\n",
        rate(fresh),
        rate(bare),
        rate(one),
        rate(two),
        if speedup >= 1.8 && overhead < 5.0 { "[goals met]" } else { "[goal missed]" }
    ))
}

/// The study's runs as bare sessions, one after the other: over controllers loaded once per
/// set of overrides (`shared`) or each a fresh `Session::new`.
fn time_bare(s: &Study, shared: bool, engine: Engine) -> anyhow::Result<f64> {
    let ev = study::eval::Evaluator::new(s).with_engine(engine);
    let points = study::sweep::design(s).map_err(|f| anyhow::anyhow!("{f}"))?;
    let mut loaded: BTreeMap<(Vec<(String, String)>, Vec<String>), Arc<Controller>> = BTreeMap::new();
    let t = Instant::now();
    for p in &points {
        let values = ev.values(p);
        for c in &s.conditions {
            let spec = ev.spec(&values, c);
            let session = match (&spec.controller, shared) {
                (Some(path), true) => {
                    let params = spec.split_params().1;
                    let key = (spec.defines.clone(), params.clone());
                    let c = match loaded.get(&key) {
                        Some(c) => Arc::clone(c),
                        None => {
                            let c = Arc::new(
                                Controller::load(path, &spec.defines, &params).map_err(|f| anyhow::anyhow!("{f}"))?,
                            );
                            loaded.insert(key, Arc::clone(&c));
                            c
                        }
                    };
                    Session::with_controller(&spec, &c)
                }
                _ => Session::new(&spec),
            };
            let mut session = session.map_err(|f| anyhow::anyhow!("{f}"))?;
            session.run();
            std::hint::black_box(session.finish().summary.distance);
        }
    }
    Ok(t.elapsed().as_secs_f64())
}
