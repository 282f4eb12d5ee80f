//! The two engines against each other: every example network and every controller gives the
//! same trace, bit for bit, on the interpreter and on the JIT; the command line's `--engine`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use tensile::integrate::{Engine, Runner};
use tensile::session::simulate::{simulate, Range, RunWith};
use tensile::session::{Session, SimSpec};
use tensile::trace::Trace;

fn cdn_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.retain(|p| p.extension().is_some_and(|x| x == "cdn"));
    files.sort();
    files
}

/// The rows of a trace as bits (NaN payloads included: both engines compute the same ones on
/// every shipped network).
fn bits(t: &Trace) -> Vec<Vec<u64>> {
    (0..t.rows()).map(|r| t.row(r).iter().map(|x| x.to_bits()).collect()).collect()
}

/// The time range of a golden trace (its first, second and last times).
fn golden_range(golden: &Path) -> Range {
    let text = std::fs::read_to_string(golden).unwrap();
    let times: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    let (from, step, to) = (times[0], times[1] - times[0], times[times.len() - 1]);
    // A run an event ended, or whose `within` steps left the grid, ends off the grid.
    let to = from + ((to - from) / step - 1e-6).ceil() * step;
    Range::parse(&format!("{from}:{step}:{to}"), 0.001).unwrap()
}

#[test]
fn the_jit_runs_on_this_machine() {
    // Without it every comparison below would compare the interpreter with itself.
    assert_eq!(Engine::jit_available(), Ok(()));
    assert_eq!(Engine::default(), Engine::Jit);
    let mut map = tensile::source::SourceMap::new();
    let net = tensile::model::load_file(&mut map, Path::new("cdn/examples/hopf.cdn"), &Default::default()).unwrap();
    let p = Arc::new(tensile::compile::compile(&net).unwrap());
    let r = Runner::with_engine(p, net.method, 1, Engine::Jit);
    assert_eq!(r.executable().engine(), Engine::Jit, "{:?}", r.executable().fallback());
}

#[test]
fn every_example_gives_the_same_bits_on_both_engines() {
    let opts =
        tensile::model::LoadOptions { library: tensile::session::controller::library_dirs(), ..Default::default() };
    let files: Vec<PathBuf> = ["cdn/examples", "cdn/conformance"].iter().flat_map(|d| cdn_files(d)).collect();
    assert!(files.len() >= 10, "{} networks", files.len());
    let mut ran = 0;
    for f in &files {
        let mut map = tensile::source::SourceMap::new();
        let Ok(net) = tensile::model::load_file(&mut map, f, &opts) else { continue };
        let Ok(program) = tensile::compile::compile(&net) else { continue };
        let golden = f.with_extension("golden.csv");
        let range = if golden.exists() { golden_range(&golden) } else { Range::parse("0:0.001:1", 0.001).unwrap() };
        let cols = tensile::session::select::columns(&net, &["*".to_string()]).unwrap();
        let run = |engine| {
            let how = RunWith { method: net.method, seed: 1, engine, within: Default::default() };
            match simulate(&net, program.clone(), how, range, &cols) {
                Ok(t) => (bits(&t), None),
                Err((d, t)) => (bits(&t), Some(d.message)),
            }
        };
        let (vm, jit) = (run(Engine::Vm), run(Engine::Jit));
        assert!(vm.0.len() > 1, "{}: {} rows", f.display(), vm.0.len());
        assert!(vm == jit, "{}: the engines' traces differ", f.display());
        ran += 1;
    }
    assert!(ran >= 10, "only {ran} networks ran");
}

fn controller_trace(f: &Path, engine: Engine) -> Vec<Vec<u64>> {
    // On the reference model whatever a controller requires, as its golden trace.
    let spec = SimSpec { duration: 2.0, engine, check_requires: false, ..SimSpec::controller(f) };
    let mut s = Session::new(&spec).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    s.run();
    let out = s.finish();
    assert!(out.failure.is_none(), "{}: the run failed", f.display());
    bits(&out.trace)
}

#[test]
fn every_controller_gives_the_same_coupled_trace_on_both_engines() {
    let files = cdn_files("cdn/controllers");
    assert!(files.len() >= 8, "{} controllers", files.len());
    for f in &files {
        let (vm, jit) = (controller_trace(f, Engine::Vm), controller_trace(f, Engine::Jit));
        assert!(vm.len() > 100, "{}: {} rows", f.display(), vm.len());
        assert!(vm == jit, "{}: the engines' coupled traces differ", f.display());
    }
}

#[test]
fn engine_flag_selects_the_engine_and_both_print_the_same_trace() {
    let args = |e: &'static str| ["run", "cdn/examples/vanderpol.cdn", "-t", "0:0.01:5", "-m", "*", "--engine", e];
    let vm = crate::common::tensile(&args("vm"));
    let jit = crate::common::tensile(&args("jit"));
    assert!(vm.status.success() && jit.status.success(), "{}", crate::common::stderr(&vm));
    assert!(vm.stdout.len() > 1000);
    assert_eq!(vm.stdout, jit.stdout);
    let bad = crate::common::tensile(&["run", "cdn/examples/hopf.cdn", "--engine", "llvm"]);
    assert_eq!(bad.status.code(), Some(2), "an unknown engine is a usage error");
}
