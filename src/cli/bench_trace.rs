//! cli/bench_trace: `tensile bench trace`, what recording and writing a trace costs.
//!
//! In one process, interleaved, fastest of a few repetitions: the default controller's run
//! as `tensile sim` does it (the default recording streamed to `trace.csv` while the run goes,
//! then summary, manifest and scene) against the same session recording nothing and writing
//! nothing; the same with `--record summary`; and the number writer alone (`ryu` digits
//! against `std`'s formatting, on the trace's own numbers).

use crate::ir::number::{write_float, write_float_std};
use crate::session::{Manifest, OutputDir, Record, Session, SimSpec};
use std::time::Instant;

/// The report of the trace benchmark.
pub fn trace_bench(quick: bool) -> anyhow::Result<String> {
    let (secs, reps) = if quick { (3.0, 1) } else { (30.0, 3) };
    let dir = std::env::temp_dir().join(format!("tensile-bench-trace-{}", std::process::id()));
    let out = OutputDir::new(&dir)?;
    let base = SimSpec { duration: secs, ..SimSpec::default() };
    let summary =
        SimSpec { record: Record { sets: vec![crate::session::ColumnSet::Summary], every: 1 }, ..base.clone() };
    let bare = SimSpec { record: Record::none(), ..base.clone() };
    let (mut t_default, mut t_summary, mut t_bare, mut bytes) = (f64::MAX, f64::MAX, f64::MAX, 0);
    for _ in 0..reps {
        t_bare = t_bare.min(time_bare(&bare)?);
        t_default = t_default.min(time_sim(&base, &out)?);
        bytes = std::fs::metadata(dir.join("trace.csv")).map(|m| m.len()).unwrap_or(0);
        t_summary = t_summary.min(time_sim(&summary, &out)?);
    }
    let (fast, slow, n) = time_writer(&base)?;
    let _ = std::fs::remove_dir_all(&dir);
    let mb = bytes as f64 / 1e6;
    Ok(format!(
        "trace benchmark: the default controller, flat, {secs} simulated s, fastest of {reps} interleaved run(s)\n  \
         sim, default trace:    {t_default:8.3} s   {:5.2}x bare   ({mb:.1} MB trace.csv, streamed)\n  \
         sim, --record summary: {t_summary:8.3} s   {:5.2}x bare\n  \
         session, no output:    {t_bare:8.3} s\n  \
         number writer:         {:6.1} ns/number (ryu)   {:6.1} ns/number (std)   {:4.2}x faster, {n} numbers\n  \
         goal: default trace at most 1.15x bare: {}\n",
        t_default / t_bare,
        t_summary / t_bare,
        fast * 1e9 / n as f64,
        slow * 1e9 / n as f64,
        slow / fast,
        if t_default / t_bare <= 1.15 { "met" } else { "NOT met" },
    ))
}

/// A session that records nothing and writes nothing.
fn time_bare(spec: &SimSpec) -> anyhow::Result<f64> {
    let start = Instant::now();
    let mut s = Session::new(spec)?;
    s.run();
    std::hint::black_box(s.finish());
    Ok(start.elapsed().as_secs_f64())
}

/// A run as `tensile sim` makes it: the trace streamed into the folder, then the other files.
fn time_sim(spec: &SimSpec, out: &OutputDir) -> anyhow::Result<f64> {
    let start = Instant::now();
    let mut s = Session::new(spec)?;
    let (file, tmp) = out.trace_stream()?;
    s.stream_to(Box::new(file));
    s.run();
    let manifest = Manifest::of(&s.run_info(), vec!["tensile".into(), "bench".into()])?;
    let scene_model = s.model().clone();
    let title = s.title();
    let outcome = s.finish();
    let scene = crate::sim::scene::scene(&scene_model, &title, outcome.com_extent);
    out.write_run(&outcome, &manifest, &scene, Some(&tmp), &[])?;
    Ok(start.elapsed().as_secs_f64())
}

/// The number writer on a recorded trace's numbers: (ryu time, std time, numbers).
fn time_writer(spec: &SimSpec) -> anyhow::Result<(f64, f64, usize)> {
    let mut s = Session::new(&SimSpec { duration: spec.duration.min(10.0), ..spec.clone() })?;
    s.run();
    let trace = s.finish().trace;
    let numbers: Vec<f64> = trace.data.iter().flatten().copied().collect();
    let mut buf = Vec::with_capacity(numbers.len() * 20);
    let mut time = |f: fn(&mut Vec<u8>, f64)| {
        let start = Instant::now();
        for _ in 0..3 {
            buf.clear();
            numbers.iter().for_each(|&v| f(&mut buf, v));
            std::hint::black_box(&buf);
        }
        start.elapsed().as_secs_f64() / 3.0
    };
    let slow = time(write_float_std);
    let fast = time(write_float);
    Ok((fast, slow, numbers.len()))
}
