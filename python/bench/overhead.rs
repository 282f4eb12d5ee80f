//! The Rust side of the Python overhead benchmark (`python/bench/overhead.py` runs both sides
//! and prints the comparison; BENCHMARKS.md "Python" has the figures): the same calls the
//! Python package makes, through `tensile::session` directly, each timed as the median of
//! repeated calls. Prints one JSON object per case: `{"case": ..., "us": ...}`.
//!
//! ```text
//! cargo build --release -p tensile-python --example overhead
//! target/release/examples/overhead
//! ```

use std::sync::Arc;
use std::time::Instant;
use tensile::session::simulate::{method_for, simulate, Range, RunWith};
use tensile::session::{Controller, Session, SimSpec};
use tensile::source::SourceMap;

/// The fastest wall time of `f` over `n` calls (after one warm-up call), µs.
fn best_us(n: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut ts: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    ts.sort_by(|a, b| a.total_cmp(b));
    ts[0]
}

fn report(case: &str, us: f64) {
    println!("{{\"case\": \"{case}\", \"us\": {us:.3}}}");
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 5 } else { 21 };

    // Networks: `tensile.load(...).run(t=..., monitor=[...])`.
    let mut map = SourceMap::new();
    let opts = tensile::session::controller::load_options(&[], &[]).expect("options");
    let net = tensile::model::load_file(&mut map, "cdn/examples/hopf.cdn".as_ref(), &opts).expect("hopf loads");
    let program = tensile::compile::compile(&net).expect("hopf compiles");
    let cols = tensile::session::select::columns(&net, &["oscillator.x".into(), "oscillator.r".into()]).unwrap();
    let method = method_for(&net, None);
    for (case, range) in [("network hopf 10 steps", "0:0.01:0.1"), ("network hopf 1000 steps", "0:0.01:10")] {
        let range = Range::parse(range, 0.001).unwrap();
        report(
            case,
            best_us(reps * 10, || {
                drop(simulate(
                    &net,
                    program.clone(),
                    RunWith { method, seed: 1, engine: Default::default(), within: Default::default() },
                    range,
                    &cols,
                ))
            }),
        );
    }

    // Robot runs: `tensile.Simulation()` then `.run(duration, record=...)`, one compiled controller.
    let path = "cdn/controllers/reactive.cdn";
    report(
        "sim construct (load, compile, bind)",
        best_us(reps, || {
            let c = Arc::new(Controller::load(path.as_ref(), &[], &[]).expect("loads"));
            let spec =
                SimSpec { duration: 0.0, terrain: Some("flat".into()), seed: Some(1), ..SimSpec::controller(path) };
            drop(Session::with_controller(&spec, &c).expect("starts"));
        }),
    );
    let controller = Arc::new(Controller::load(path.as_ref(), &[], &[]).expect("loads"));
    for (case, duration, record) in [
        ("sim run 0.1 s, trace", 0.1, true),
        ("sim run 1 s, trace", 1.0, true),
        ("sim run 1 s, no trace", 1.0, false),
        ("sim run 10 s, trace", 10.0, true),
    ] {
        let spec = SimSpec {
            duration,
            terrain: Some("flat".into()),
            seed: Some(1),
            record_trace: record,
            ..SimSpec::controller(path)
        };
        let n = if duration > 5.0 { reps.min(7) } else { reps };
        report(
            case,
            best_us(n, || {
                let mut s = Session::with_controller(&spec, &controller).expect("starts");
                s.run();
                let info = s.run_info();
                let manifest = tensile::session::Manifest::of(&info, Vec::new()).expect("manifest");
                let out = s.finish();
                drop((tensile::session::output::summary_json(&out.summary), manifest.to_json(), out));
            }),
        );
    }

    // Step by step: `sim.step()` and `sim.value("com.x")`, per call.
    let spec = SimSpec { duration: 60.0, terrain: Some("flat".into()), seed: Some(1), ..SimSpec::controller(path) };
    let mut s = Session::with_controller(&spec, &controller).expect("starts");
    report("step (one 1/60 s step)", best_us(reps * 20, || s.step().expect("steps")));
    let mut sink = 0.0;
    report("value(com.x)", best_us(reps * 100, || sink += s.value("com.x").unwrap()));
    assert!(sink.is_finite());
}
