//! A mutation fuzzer for the `tensile` command (stable toolchain, no cargo-fuzz).
//!
//! Mutates the repository's inputs (every file under `cdn/`, `tests/ui*/`, `tests/codyn/`,
//! `tests/studies/`, `models/*.toml`, golden traces, a sim output folder) and command-line flag
//! values, runs the release `tensile` binary on each case in a scratch folder (10 s wall
//! timeout, 2 GB address space, stdin from /dev/null), and keeps every new failure (panic,
//! signal, out of memory, timeout, an error without a code, NaN in a plot), shrunk, in
//! `tests/fuzz/` as `KIND_HASH.EXT` with its `KIND_HASH.cmd`. See `examples/fuzz/exec.rs` for
//! what counts as a failure.
//!
//! ```text
//! cargo build --release && cargo run --release --example fuzz -- --minutes 30 [--seed N] [--jobs N]
//! cargo run --release --example fuzz -- --seed 7 --case 1234     # reproduce one case, print it
//! cargo run --release --example fuzz -- --replay                  # replay tests/fuzz/
//! ```
//!
//! Options: `--minutes M` / `--seconds S` (default 1 minute), `--seed N` (default 1), `--jobs N`
//! (default 2), `--keep DIR` (default `tests/fuzz`; `--no-keep` keeps nothing), `--timeout S`
//! (default 10), `--memory-mb N` (default 2048), `--quiet`. The binary is `$TENSILE_BIN`, else
//! `target/release/tensile` beside this example. Run from the repository root.

#[path = "fuzz/mod.rs"]
mod fuzz;

use std::path::PathBuf;
use std::time::Duration;

fn value<T: std::str::FromStr>(args: &[String], flag: &str) -> Option<T> {
    let i = args.iter().position(|a| a == flag)?;
    match args.get(i + 1).and_then(|v| v.parse().ok()) {
        Some(v) => Some(v),
        None => {
            eprintln!("fuzz: {flag} needs a value");
            std::process::exit(2);
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(bin) = fuzz::find_binary() else {
        eprintln!("fuzz: no tensile binary: run `cargo build --release` or set TENSILE_BIN");
        std::process::exit(2);
    };
    let repo = std::env::current_dir().expect("current folder");
    let work = std::env::temp_dir().join(format!("tensile-fuzz-{}", std::process::id()));
    let runner = fuzz::exec::Runner {
        bin,
        repo: repo.clone(),
        data_dir: work.join("data"),
        timeout: Duration::from_secs_f64(value(&args, "--timeout").unwrap_or(10.0)),
        memory: value::<u64>(&args, "--memory-mb").unwrap_or(2048) << 20,
    };
    if args.iter().any(|a| a == "--replay") {
        let dir = value::<PathBuf>(&args, "--keep").unwrap_or(repo.join("tests/fuzz"));
        let mut bad = 0;
        for r in fuzz::replay(&runner, &dir, &work) {
            let state = match (r.outcome.failure, &r.known) {
                (None, None) => "ok   ".to_string(),
                (None, Some(_)) => "FIXED (still in known.txt)".to_string(),
                (Some(k), Some(_)) => format!("known {k}"),
                (Some(k), None) => {
                    bad += 1;
                    format!("FAIL {k}")
                }
            };
            println!("{state} {}: {}", r.stem, r.outcome.symptom());
        }
        let _ = std::fs::remove_dir_all(&work);
        std::process::exit(if bad > 0 { 1 } else { 0 });
    }
    let minutes: f64 = value(&args, "--minutes").unwrap_or(1.0);
    let seconds: f64 = value(&args, "--seconds").unwrap_or(minutes * 60.0);
    let keep = if args.iter().any(|a| a == "--no-keep") {
        None
    } else {
        Some(value::<PathBuf>(&args, "--keep").unwrap_or(repo.join("tests/fuzz")))
    };
    let cfg = fuzz::Config {
        runner,
        work: work.clone(),
        duration: Duration::from_secs_f64(seconds),
        max_cases: value(&args, "--cases"),
        seed: value(&args, "--seed").unwrap_or(1),
        jobs: value(&args, "--jobs").unwrap_or(2),
        keep,
        minimize_budget: Duration::from_secs(30),
        verbose: !args.iter().any(|a| a == "--quiet"),
        known: fuzz::store::known(&repo.join("tests/fuzz")).into_iter().map(|(f, _)| f).collect(),
    };
    if let Some(index) = value::<u64>(&args, "--case") {
        let (case, o) = fuzz::one(&cfg, index);
        println!("case {index} of seed {} (from {}): tensile {}", cfg.seed, case.origin, case.args.join(" "));
        for (name, bytes) in &case.files {
            println!(
                "--- {name} ({} bytes)\n{}",
                bytes.len(),
                String::from_utf8_lossy(&bytes[..bytes.len().min(4000)])
            );
        }
        println!("--- {:?}: {}\n{}", o.failure, o.symptom(), o.stderr);
        let _ = std::fs::remove_dir_all(&work);
        return;
    }
    eprintln!("fuzz: seed {}, {} job(s), {:.0} s, binary {}", cfg.seed, cfg.jobs, seconds, cfg.runner.bin.display());
    let s = fuzz::run(&cfg);
    println!(
        "fuzz: {} cases in {:.1} s ({:.1} cases/s), {} failing, {} distinct failure(s)",
        s.cases,
        s.elapsed.as_secs_f64(),
        s.rate(),
        s.failing_cases,
        s.findings.len()
    );
    for f in &s.findings {
        println!("  {}", f.describe());
    }
    let _ = std::fs::remove_dir_all(&work);
}
