//! The fuzz harness (`examples/fuzz/`, also `cargo run --release --example fuzz`) as part of
//! the suite: a bounded run with a fixed seed (about 60 s under `CI=true`, 10 s otherwise;
//! `TENSILE_FUZZ_SECONDS` overrides) must find no failure that `tests/fuzz/known.txt` does not
//! list, and every case kept in `tests/fuzz/` must replay without a panic, a signal, a timeout
//! or an uncoded error, unless `known.txt` lists it (a bug in a module someone else owns).
//! The harness' own unit tests (`exec::has_code`, `store` quoting) run here too.

#[path = "../examples/fuzz/mod.rs"]
mod harness;

use harness::exec::Runner;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn runner(work: &Path) -> Runner {
    Runner {
        bin: PathBuf::from(env!("CARGO_BIN_EXE_tensile")),
        repo: repo(),
        data_dir: work.join("data"),
        timeout: Duration::from_secs(10),
        memory: 2 << 30,
    }
}

fn seconds() -> f64 {
    if let Some(s) = std::env::var("TENSILE_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()) {
        return s;
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        60.0
    } else {
        10.0
    }
}

#[test]
fn kept_cases_replay_without_failures() {
    let work = crate::common::scratch("fuzz-replay");
    let dir = repo().join("tests/fuzz");
    let replayed = harness::replay(&runner(&work), &dir, &work);
    assert!(!replayed.is_empty(), "tests/fuzz/ holds no kept cases");
    let mut bad = Vec::new();
    for r in &replayed {
        match (r.outcome.failure, &r.known) {
            (Some(kind), None) => bad.push(format!("{} ({kind}): {}", r.stem, r.outcome.symptom())),
            (None, Some(_)) => eprintln!("fuzz: {} passes now: remove it from tests/fuzz/known.txt", r.stem),
            _ => {}
        }
    }
    assert!(
        bad.is_empty(),
        "kept fuzz cases fail (replay: cargo run --release --example fuzz -- --replay):\n{}",
        bad.join("\n")
    );
}

#[test]
fn a_bounded_fuzz_run_finds_nothing_new() {
    let work = crate::common::scratch("fuzz-run");
    let found = work.join("found");
    let known = harness::store::known(&repo().join("tests/fuzz"));
    let cfg = harness::Config {
        runner: runner(&work),
        work: work.join("cases"),
        duration: Duration::from_secs_f64(seconds()),
        max_cases: None,
        seed: 20261217,
        jobs: 2,
        keep: Some(found.clone()),
        minimize_budget: Duration::from_secs(10),
        verbose: false,
        known: known.iter().map(|(f, _)| f.clone()).collect(),
    };
    let s = harness::run(&cfg);
    eprintln!(
        "fuzz: {} cases in {:.1} s ({:.1}/s), {} failing, {} distinct",
        s.cases,
        s.elapsed.as_secs_f64(),
        s.rate(),
        s.failing_cases,
        s.findings.len()
    );
    assert!(s.cases > 0, "the fuzzer ran no case");
    let new: Vec<String> =
        s.findings.iter().filter(|f| !harness::store::is_known(&known, &f.stem)).map(|f| f.describe()).collect();
    assert!(
        new.is_empty(),
        "the fuzzer found failures (cases kept in {}; copy them to tests/fuzz/ and fix, or list them in known.txt):\n{}",
        found.display(),
        new.join("\n")
    );
}
