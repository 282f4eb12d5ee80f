//! cli/bench_plant: the plant benchmark (plant vs a minimal direct rapier loop).
//!
//! Owns: timing the passive robot for 60 simulated seconds on flat and on random terrain,
//! once through the [`Plant`] (ports, f64 laws, all sensors) and once as a minimal loop over
//! the same rapier scene with hand-coded f32 string forces and the 12 height rays only.
//! Speed is measured here, never in tests.

use crate::physics::baseline::Direct;
use crate::physics::{load_model, ModelFile, Plant};
use crate::source::SourceMap;
use std::fmt::Write as _;
use std::time::Instant;

/// Runs the plant benchmark and returns its printable report.
pub fn plant_bench(quick: bool) -> String {
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 9) };
    let mut out = format!("plant benchmark: passive robot, {secs} simulated s, fastest of {reps} interleaved run(s)\n");
    for (label, terrain) in [("flat", "flat"), ("random", "random:1")] {
        let m = match bench_model(terrain) {
            Ok(m) => m,
            Err(e) => return format!("{out}plant benchmark: {e}\n"),
        };
        // Interleaved, so a load change on the machine hits both alike.
        let (mut tp, mut td) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            tp.push(time_plant(&m, secs));
            td.push(time_direct(&m, secs));
        }
        // The fastest run is the least disturbed by other work on the machine.
        let (plant, direct) = (fastest(tp), fastest(td));
        let _ = writeln!(
            out,
            "  {label:<7} plant {:>8.1} ms ({:>5.0}x real time, {:>5.1} us/step)   direct {:>8.1} ms ({:>5.0}x)   ratio {:.3}",
            plant * 1e3,
            secs / plant,
            plant * 1e6 / (secs * 60.0),
            direct * 1e3,
            secs / direct,
            plant / direct
        );
    }
    out
}

fn bench_model(terrain: &str) -> Result<ModelFile, String> {
    let mut map = SourceMap::new();
    let path = crate::session::data::locate(std::path::Path::new(crate::session::data::DEFAULT_MODEL));
    load_model(&mut map, &path, &[], Some(terrain)).map_err(|d| d.to_string())
}

fn fastest(t: Vec<f64>) -> f64 {
    t.into_iter().fold(f64::INFINITY, f64::min)
}

fn time_plant(m: &ModelFile, secs: f64) -> f64 {
    let mut p = match Plant::new(m) {
        Ok(p) => p,
        Err(_) => return f64::NAN,
    };
    let steps = (secs / p.dt()).round() as usize;
    let t0 = Instant::now();
    for _ in 0..steps {
        if p.step().is_err() {
            return f64::NAN;
        }
    }
    std::hint::black_box(p.outputs());
    t0.elapsed().as_secs_f64()
}

/// The reference loop of `physics::baseline`, timed without its setup.
fn time_direct(m: &ModelFile, secs: f64) -> f64 {
    let mut d = Direct::new(m);
    let steps = (secs / d.dt()).round() as usize;
    let t0 = Instant::now();
    std::hint::black_box(d.run(steps));
    t0.elapsed().as_secs_f64()
}
