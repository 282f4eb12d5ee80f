//! The fuzz harness shared by `examples/fuzz.rs` (the command) and `tests/fuzz.rs` (the bounded
//! run of the test suite and the replay of `tests/fuzz/`).
//!
//! A run makes case after case (`cases::make(corpus, seed, n)`: a seed file mutated, its
//! command line's flags mutated, or both), runs each against the release `tensile` binary
//! (`exec`), and for every new failure signature shrinks the case (`minimize`) and keeps it in
//! `tests/fuzz/` (`store`). `--seed S` with case number N always makes the same case.

#![allow(dead_code)]

pub mod cases;
pub mod corpus;
pub mod exec;
pub mod minimize;
pub mod mutate;
pub mod rng;
pub mod store;

use cases::Case;
use exec::{Outcome, Runner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What a run does.
#[derive(Clone, Debug)]
pub struct Config {
    /// How cases are run.
    pub runner: Runner,
    /// A scratch folder (emptied).
    pub work: PathBuf,
    /// How long to make new cases.
    pub duration: Duration,
    /// At most this many cases (None: until the time is up).
    pub max_cases: Option<u64>,
    /// The run's seed.
    pub seed: u64,
    /// Parallel workers.
    pub jobs: usize,
    /// Where to keep failing cases (None: keep none).
    pub keep: Option<PathBuf>,
    /// Time to shrink one failing case.
    pub minimize_budget: Duration,
    /// Print each failure as it is found.
    pub verbose: bool,
    /// Stems of known failures (`tests/fuzz/known.txt`): recorded, not confirmed or shrunk.
    pub known: Vec<String>,
}

/// One failure found.
#[derive(Clone, Debug)]
pub struct Finding {
    /// `KIND_HASH`, the name it is kept under.
    pub stem: String,
    /// The (shrunk) case.
    pub case: Case,
    /// How it ended.
    pub outcome: Outcome,
    /// The case number.
    pub index: u64,
    /// The file kept in `tests/fuzz/`, if any.
    pub kept: Option<PathBuf>,
}

impl Finding {
    /// One line: stem, command, symptom.
    pub fn describe(&self) -> String {
        let args: Vec<String> = self.case.args.iter().map(|a| store::quote(a)).collect();
        let args = args.join(" ");
        let args: String =
            if args.len() > 200 { format!("{}…", &args[..args.floor_char_boundary(200)]) } else { args };
        format!("{} [{}]: tensile {}: {}", self.stem, self.case.origin, args, self.outcome.symptom())
    }
}

/// What a run did.
#[derive(Debug, Default)]
pub struct Summary {
    /// Cases run.
    pub cases: u64,
    /// Wall time.
    pub elapsed: Duration,
    /// Failures by kind (every case, not only new signatures).
    pub failing_cases: u64,
    /// One finding per signature.
    pub findings: Vec<Finding>,
}

impl Summary {
    /// Cases per second.
    pub fn rate(&self) -> f64 {
        self.cases as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

fn normalize(s: &str) -> String {
    let mut out = String::new();
    let mut in_tick = false;
    let mut last_digit = false;
    for c in s.chars() {
        if c == '`' {
            in_tick = !in_tick;
            if in_tick {
                out.push_str("`_`");
            }
            continue;
        }
        if in_tick {
            continue;
        }
        if c.is_ascii_digit() {
            if !last_digit {
                out.push('#');
            }
            last_digit = true;
            continue;
        }
        last_digit = false;
        out.push(c);
    }
    out.chars().take(160).collect()
}

/// What identifies a failure: its kind, the command and what the failure says (a panic's
/// place and message, an uncoded error's text with numbers and quoted names blanked; for a
/// timeout or an out-of-memory, the order of magnitude of the input's longest line).
pub fn signature(case: &Case, o: &Outcome) -> String {
    let kind = o.failure.unwrap_or("ok");
    let cmd = case.args.first().map(String::as_str).unwrap_or("");
    let lines: Vec<&str> = o.stderr.lines().collect();
    let detail = match kind {
        "panic" => match lines.iter().position(|l| l.contains("panicked at")) {
            Some(i) => {
                let at = lines[i].split("panicked at").nth(1).unwrap_or("").trim().to_string();
                format!("{at} {}", normalize(lines.get(i + 1).copied().unwrap_or("")))
            }
            None => normalize(&exec::key_line(&o.stderr)),
        },
        // The start of the message: what failed, not the parser's words about the input.
        "uncoded" => normalize(&exec::key_line(&o.stderr)).chars().take(60).collect(),
        "signal" => format!("{:?}", o.signal),
        "nan-plot" => String::new(),
        // A timeout or an out-of-memory says nothing about where: the shape of the input
        // (the order of magnitude of its longest line) tells the usual suspects apart, and
        // keeps one name for one bug whichever seed file it was mutated from.
        _ => {
            let longest =
                case.main.map_or(0, |m| case.files[m].1.split(|&c| c == b'\n').map(<[u8]>::len).max().unwrap_or(0));
            format!("line~1e{}", (longest.max(1) as f64).log10().floor())
        }
    };
    format!("{kind}|{cmd}|{detail}")
}

/// The name a failure is kept under: `KIND_HASH`.
pub fn stem(case: &Case, o: &Outcome) -> String {
    let kind = o.failure.unwrap_or("ok");
    format!("{kind}_{:08x}", rng::fnv(signature(case, o).as_bytes()) as u32)
}

/// Makes a `tensile sim` output folder for the `view` seeds; None when that fails.
fn sim_seed(runner: &Runner, work: &Path) -> Option<PathBuf> {
    let dir = work.join("sim-seed");
    let case = Case {
        files: Vec::new(),
        args: ["sim", "--duration", "0.3", "-o", "out", "-q"].iter().map(|s| s.to_string()).collect(),
        main: None,
        origin: "sim seed".into(),
    };
    let o = runner.run(&dir, &case);
    (o.code == Some(0)).then(|| dir.join("out"))
}

/// A failing case: confirmed (a timeout is run again), shrunk and kept once per signature.
fn found(cfg: &Config, dir: &Path, case: Case, o: Outcome, index: u64, seen: &Mutex<Vec<Finding>>) {
    let sig = stem(&case, &o);
    if seen.lock().unwrap().iter().any(|f| f.stem == sig) {
        return;
    }
    if cfg.known.contains(&sig) {
        let mut s = seen.lock().unwrap();
        if !s.iter().any(|f| f.stem == sig) {
            s.push(Finding { stem: sig, case, outcome: o, index, kept: None });
        }
        return;
    }
    if o.failure == Some("timeout") {
        // Confirmed with three times the time, so a starved child on a busy machine is not
        // taken for a hang.
        let patient = Runner { timeout: cfg.runner.timeout * 3, ..cfg.runner.clone() };
        let again = patient.run(dir, &case);
        if again.failure != Some("timeout") {
            return;
        }
    }
    {
        let mut s = seen.lock().unwrap();
        if s.iter().any(|f| f.stem == sig) {
            return;
        }
        // Reserve the name while shrinking.
        s.push(Finding { stem: sig.clone(), case: case.clone(), outcome: o.clone(), index, kept: None });
    }
    let (small, out) = minimize::minimize(&cfg.runner, dir, &case, &o, cfg.minimize_budget);
    let comment = format!("{}: seed {} case {index}, from {}", out.failure.unwrap_or(""), cfg.seed, case.origin);
    let kept = cfg.keep.as_ref().and_then(|k| store::save(k, &sig, &small, &comment).ok());
    let f = Finding { stem: sig.clone(), case: small, outcome: out, index, kept };
    if cfg.verbose {
        eprintln!("fuzz: FAIL {}", f.describe());
    }
    let mut s = seen.lock().unwrap();
    if let Some(slot) = s.iter_mut().find(|x| x.stem == sig) {
        *slot = f;
    }
}

/// Runs the fuzzer; returns what it found.
pub fn run(cfg: &Config) -> Summary {
    let _ = std::fs::remove_dir_all(&cfg.work);
    let _ = std::fs::create_dir_all(&cfg.work);
    let sim_dir = sim_seed(&cfg.runner, &cfg.work);
    let corpus = corpus::load(&cfg.runner.repo, sim_dir.as_deref());
    assert!(!corpus.seeds.is_empty(), "no corpus under {}", cfg.runner.repo.display());
    let start = Instant::now();
    let next = AtomicU64::new(0);
    let done = AtomicU64::new(0);
    let failing = AtomicU64::new(0);
    let seen = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for job in 0..cfg.jobs.max(1) {
            let (corpus, next, done, failing, seen) = (&corpus, &next, &done, &failing, &seen);
            s.spawn(move || {
                let dir = cfg.work.join(format!("job{job}"));
                while start.elapsed() < cfg.duration {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if cfg.max_cases.is_some_and(|m| i >= m) {
                        break;
                    }
                    let case = cases::make(corpus, cfg.seed, i);
                    let o = cfg.runner.run(&dir, &case);
                    done.fetch_add(1, Ordering::Relaxed);
                    if o.failure.is_some() {
                        failing.fetch_add(1, Ordering::Relaxed);
                        found(cfg, &dir, case, o, i, seen);
                    }
                }
            });
        }
    });
    let mut findings = seen.into_inner().unwrap();
    findings.sort_by(|a, b| a.stem.cmp(&b.stem));
    Summary { cases: done.into_inner(), elapsed: start.elapsed(), failing_cases: failing.into_inner(), findings }
}

/// Case number `index` of seed `seed` (to reproduce one case), with the corpus of `cfg`.
pub fn one(cfg: &Config, index: u64) -> (Case, Outcome) {
    let _ = std::fs::create_dir_all(&cfg.work);
    let sim_dir = sim_seed(&cfg.runner, &cfg.work);
    let corpus = corpus::load(&cfg.runner.repo, sim_dir.as_deref());
    let case = cases::make(&corpus, cfg.seed, index);
    let o = cfg.runner.run(&cfg.work.join("one"), &case);
    (case, o)
}

/// The replay of a kept case.
pub struct Replayed {
    /// Its stem.
    pub stem: String,
    /// Listed in known.txt (and why).
    pub known: Option<String>,
    /// The case.
    pub case: Case,
    /// How it ended now.
    pub outcome: Outcome,
}

/// Replays every case kept in `dir` (two at a time).
pub fn replay(runner: &Runner, dir: &Path, work: &Path) -> Vec<Replayed> {
    let kept = store::load(dir);
    let known = store::known(dir);
    let next = AtomicU64::new(0);
    let out = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for job in 0..2 {
            let (kept, known, next, out) = (&kept, &known, &next, &out);
            s.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                let Some(k) = kept.get(i) else { break };
                let o = runner.run(&work.join(format!("replay{job}")), &k.case);
                let why = known.iter().find(|(f, _)| store::is_known(&[(f.clone(), String::new())], &k.stem));
                out.lock().unwrap().push(Replayed {
                    stem: k.stem.clone(),
                    known: why.map(|(_, w)| w.clone()),
                    case: k.case.clone(),
                    outcome: o,
                });
            });
        }
    });
    let mut v = out.into_inner().unwrap();
    v.sort_by(|a, b| a.stem.cmp(&b.stem));
    v
}

/// The `tensile` binary: `$TENSILE_BIN`, else `target/release/tensile` beside `examples/`.
pub fn find_binary() -> Option<PathBuf> {
    if let Some(b) = std::env::var_os("TENSILE_BIN") {
        return Some(PathBuf::from(b));
    }
    let exe = std::env::current_exe().ok()?;
    for dir in exe.ancestors().skip(1).take(3) {
        let b = dir.join("tensile");
        if b.is_file() {
            return Some(b);
        }
    }
    None
}
