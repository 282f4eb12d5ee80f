//! Studies: study-file diagnostics, sweeps identical for any jobs and shards, resume after a
//! kill, optimisation reproducible and resumable, a study's rows equal to `tensile sim` runs.

use crate::common::{scratch, stderr, tensile};
use std::path::{Path, PathBuf};

/// Each `tests/ui_study/NAME.toml` starts with `# expect: CODE LINE:COL`, written by hand;
/// the rendering is also kept as a golden (`TENSILE_BLESS=1` regenerates).
#[test]
fn bad_studies_give_located_diagnostics() {
    let bless = std::env::var("TENSILE_BLESS").is_ok_and(|v| v == "1");
    let mut cases: Vec<PathBuf> = std::fs::read_dir("tests/ui_study")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 20);
    let mut failed = Vec::new();
    for case in &cases {
        let rel = case.strip_prefix(std::env::current_dir().unwrap()).unwrap_or(case);
        let text = std::fs::read_to_string(rel).unwrap();
        let expect = text.lines().next().unwrap().strip_prefix("# expect: ").expect("an expect line");
        let (code, at) = expect.split_once(' ').unwrap();
        let f = tensile::study::Study::load(rel).expect_err("a bad study");
        let got = tensile::diagnostic::render(&f.sources, &f.diagnostics, false);
        assert!(got.contains(&format!("[{code}]")), "{}:\n{got}", rel.display());
        assert!(got.contains(&format!("{}:{at} ]", rel.display())), "{} at {at}:\n{got}", rel.display());
        let golden = rel.with_extension("stderr");
        crate::common::compare_golden(&golden, &got, bless, rel, &mut failed);
    }
    crate::common::assert_goldens_match(&failed);
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn run_ok(args: &[&str]) -> String {
    let o = tensile(args);
    assert!(o.status.success(), "tensile {}:\n{}", args.join(" "), stderr(&o));
    stderr(&o)
}

fn sweep(dir: &Path, extra: &[&str]) -> String {
    let mut args = vec!["sweep", "tests/studies/tiny.toml", "-o", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    run_ok(&args)
}

/// The rows of a CSV file as maps from header to field.
fn rows(p: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut rd = csv::Reader::from_path(p).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    rd.records().map(|r| h.iter().cloned().zip(r.unwrap().iter().map(str::to_string)).collect()).collect()
}

fn num(r: &std::collections::BTreeMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

#[test]
fn sweeps_are_identical_for_any_jobs_and_any_sharding() {
    let root = scratch("study_jobs");
    let (one, two) = (root.join("one"), root.join("two"));
    sweep(&one, &["--jobs", "1"]);
    sweep(&two, &["--jobs", "2"]);
    let results = read(&one.join("results.csv"));
    assert_eq!(results.lines().count(), 1 + 6 * 2, "6 candidates × 2 conditions");
    assert_eq!(results, read(&two.join("results.csv")));
    assert_eq!(read(&one.join("candidates.csv")), read(&two.join("candidates.csv")));
    let shards: Vec<PathBuf> = (1..=4).map(|k| root.join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        sweep(s, &["--shard", &format!("{}/4", k + 1), "--jobs", "2"]);
    }
    // Shard 1 of 4 holds candidates 0 and 4.
    let first: Vec<String> = rows(&shards[0].join("results.csv")).iter().map(|r| r["candidate"].clone()).collect();
    assert_eq!(first, ["0", "0", "4", "4"]);
    let merged = root.join("merged");
    let mut args = vec!["sweep", "tests/studies/tiny.toml", "-o", merged.to_str().unwrap(), "--merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    run_ok(&args);
    assert_eq!(results, read(&merged.join("results.csv")));
    assert_eq!(read(&one.join("candidates.csv")), read(&merged.join("candidates.csv")));
    // A merge with a shard missing is refused.
    let o = tensile(&[
        "sweep",
        "tests/studies/tiny.toml",
        "-o",
        root.join("bad").to_str().unwrap(),
        "--merge",
        shards[0].to_str().unwrap(),
    ]);
    assert!(!o.status.success() && stderr(&o).contains("E727"), "{}", stderr(&o));
}

#[test]
fn a_row_is_the_run_tensile_sim_gives_and_scores_as_written() {
    let dir = scratch("study_row");
    sweep(&dir, &[]);
    let rs = rows(&dir.join("results.csv"));
    // Run 3: candidate 1 (w = 5, γ = -0.3) heading north with seed 7.
    let r = &rs[3];
    assert_eq!((r["candidate"].as_str(), r["condition"].as_str(), r["seed"].as_str()), ("1", "north", "7"));
    assert_eq!((r["reactive.w"].as_str(), r["reactive.γ"].as_str()), ("5", "-0.3"));
    let sim = dir.join("sim");
    run_ok(&[
        "-q",
        "sim",
        "cdn/controllers/reactive.cdn",
        "--duration",
        "1",
        "--seed",
        "7",
        "-D",
        "hx=0",
        "-D",
        "hz=1",
        "-p",
        "motors.max_velocity=0.5",
        "-p",
        "motors.max_acceleration=5",
        "-p",
        "reactive.w=5",
        "-p",
        "reactive.γ=-0.3",
        "-o",
        sim.to_str().unwrap(),
    ]);
    let s: serde_json::Value = serde_json::from_str(&read(&sim.join("summary.json"))).unwrap();
    for k in ["distance", "motor_energy_j", "path_length", "heading_error_deg"] {
        assert_eq!(num(r, k).to_bits(), s[k].as_f64().unwrap().to_bits(), "{k}");
    }
    // The objective by hand: the worst over both headings of distance - 0.001 energy.
    let score = |r: &std::collections::BTreeMap<String, String>| num(r, "distance") - 0.001 * num(r, "motor_energy_j");
    assert_eq!(num(r, "score"), score(r));
    let c = &rows(&dir.join("candidates.csv"))[1];
    assert_eq!(num(c, "score"), score(&rs[2]).min(score(&rs[3])));
    let m: serde_json::Value = serde_json::from_str(&read(&dir.join("manifest.json"))).unwrap();
    assert_eq!(m["complete"], true);
    assert_eq!(m["candidates"], 6);
}

/// Runs `args` until `ready` holds, then kills the process (SIGKILL: nothing gets to clean up).
fn kill_when(args: &[&str], ready: impl Fn() -> bool) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !ready() {
        assert!(child.try_wait().unwrap().is_none(), "finished before it could be interrupted");
        assert!(start.elapsed().as_secs() < 120, "never got ready");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn a_killed_sweep_resumes_to_the_same_results() {
    let root = scratch("study_resume");
    let whole = root.join("whole");
    sweep(&whole, &["--jobs", "1"]);
    let dir = root.join("killed");
    let journal = dir.join("results.partial.csv");
    let rows_in = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    kill_when(&["sweep", "tests/studies/tiny.toml", "-o", dir.to_str().unwrap(), "--jobs", "1"], || {
        rows_in(&journal) >= 4
    });
    assert!(!dir.join("results.csv").exists(), "a killed sweep writes no results.csv");
    // A row cut short as by a kill in the middle of a write is never read back.
    let mut j = std::fs::OpenOptions::new().append(true).open(&journal).unwrap();
    std::io::Write::write_all(&mut j, b"11,5,north,25,-0.1,7,ok").unwrap();
    let done = rows_in(&journal) - 2;
    let err = sweep(&dir, &["--jobs", "2", "--resume"]);
    assert!(err.contains(&format!("{done} resumed")), "{err}");
    assert_eq!(read(&whole.join("results.csv")), read(&dir.join("results.csv")));
    assert!(!journal.exists());
    // Resuming into the folder of another study is refused.
    let o = tensile(&["sweep", "cdn/studies/reactive-gain.toml", "-o", dir.to_str().unwrap(), "--resume"]);
    assert!(!o.status.success() && stderr(&o).contains("E726"), "{}", stderr(&o));
}

fn optimize(dir: &Path, extra: &[&str]) -> String {
    let mut args = vec!["optimize", "tests/studies/tiny.toml", "-o", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    run_ok(&args)
}

#[test]
fn optimisation_is_the_same_for_any_jobs_and_after_a_resume() {
    let root = scratch("study_optimize");
    let (one, two, resumed, killed) = (root.join("one"), root.join("two"), root.join("resumed"), root.join("killed"));
    optimize(&one, &["--jobs", "1"]);
    optimize(&two, &["--jobs", "2"]);
    let history = read(&one.join("history.csv"));
    assert_eq!(history.lines().count(), 1 + 24, "4 generations of 6");
    assert_eq!(history, read(&two.join("history.csv")));
    assert_eq!(read(&one.join("best.toml")), read(&two.join("best.toml")));
    // Stopped after two generations, then resumed: the same four generations.
    optimize(&resumed, &["--budget", "12"]);
    assert_eq!(read(&resumed.join("history.csv")).lines().count(), 1 + 12);
    assert!(optimize(&resumed, &["--resume", "--jobs", "2"]).contains("(resumed)"));
    assert_eq!(history, read(&resumed.join("history.csv")));
    // Killed once the first generation's checkpoint is written.
    let cp = killed.join("checkpoint.json");
    kill_when(&["optimize", "tests/studies/tiny.toml", "-o", killed.to_str().unwrap(), "--jobs", "1"], || cp.is_file());
    optimize(&killed, &["--resume"]);
    assert_eq!(history, read(&killed.join("history.csv")));
    assert!(read(&one.join("convergence.svg")).contains("best so far"));
    // Another seed searches differently.
    optimize(&root.join("seed"), &["--seed", "4"]);
    assert_ne!(history, read(&root.join("seed").join("history.csv")));
}

#[test]
fn best_toml_reproduces_the_best_score_with_tensile_sim() {
    let dir = scratch("study_best");
    optimize(&dir, &["--budget", "12"]);
    let m: serde_json::Value = serde_json::from_str(&read(&dir.join("manifest.json"))).unwrap();
    let best = m["best"]["score"].as_f64().unwrap();
    let best_toml = dir.join("best.toml");
    let figure = |extra: &[&str], name: &str| {
        let out = dir.join(name);
        let mut args = vec!["-q", "sim", best_toml.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        run_ok(&args);
        let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
        s["distance"].as_f64().unwrap() - 0.001 * s["motor_energy_j"].as_f64().unwrap()
    };
    // best.toml is the first condition (east); the second is north with seed 7.
    let east = figure(&[], "east");
    let north = figure(&["-D", "hx=0", "-D", "hz=1", "--seed", "7"], "north");
    assert_eq!(best, east.min(north));
}

#[test]
fn a_failing_candidate_is_recorded_and_penalised_without_stopping_the_study() {
    let root = scratch("study_failing");
    let study = root.join("failing.toml");
    let text = read(Path::new("tests/studies/tiny.toml"))
        .replace(
            "controller = \"cdn/controllers/reactive.cdn\"",
            "controller = \"cdn/controllers/reactive.cdn\"\n# strings.k = -5 is refused by the model",
        )
        .replace("\"reactive.γ\" = { min = -0.5, max = -0.1, levels = 3 }", "\"strings.k\" = { choices = [800, -5] }");
    std::fs::write(&study, text).unwrap();
    let out = root.join("out");
    run_ok(&["sweep", study.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let rs = rows(&out.join("results.csv"));
    assert_eq!(rs.len(), 8);
    let bad: Vec<_> = rs.iter().filter(|r| r["strings.k"] == "-5").collect();
    assert_eq!(bad.len(), 4);
    for r in bad {
        assert_eq!(r["status"], "error");
        assert!(r["code"].starts_with("E5"), "{r:?}");
        assert_eq!(num(r, "score"), -1e6);
    }
    assert!(rs.iter().filter(|r| r["strings.k"] == "800").all(|r| r["status"] == "ok"));
}
