//! The `tensile` command line as a user drives it: exit codes, streams, options, goldens.

use crate::common::{scratch, stderr, stdout, tensile};
use std::process::Command;

#[test]
fn check_exit_codes() {
    let ok = tensile(&["check", "cdn/examples/hopf.cdn"]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    assert!(stderr(&ok).contains("ok ("));
    let bad = tensile(&["check", "tests/ui/resolve_unknown_name.cdn"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(stderr(&bad).contains("E220"), "{}", stderr(&bad));
    assert!(stdout(&bad).is_empty(), "diagnostics go to stderr");
    let usage = tensile(&["check"]);
    assert_eq!(usage.status.code(), Some(2));
    let usage = tensile(&["run", "cdn/examples/hopf.cdn", "-t", "0:abc"]);
    assert_eq!(usage.status.code(), Some(2), "{}", stderr(&usage));
}

#[test]
fn run_writes_one_row_at_from_and_one_per_step() {
    let o = tensile(&["run", "cdn/examples/hopf.cdn", "-t", "0:0.1:1", "-m", "oscillator.x", "-m", "oscillator.{y,r}"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,oscillator.x,oscillator.y,oscillator.r");
    assert_eq!(lines.len(), 1 + 11);
    assert_eq!(lines[1], "0,0,1,1");
    let last_t: f64 = lines[11].split(',').next().unwrap().parse().unwrap();
    assert_eq!(last_t, 1.0, "steps are counted, not accumulated");
}

#[test]
fn run_to_file_and_seeds() {
    let dir = scratch("cli_seeds");
    let run = |seed: &str, name: &str| {
        let out = dir.join(name);
        let o = tensile(&[
            "run",
            "cdn/examples/phase_chain.cdn",
            "-t",
            "0:0.01:1",
            "--seed",
            seed,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains(&format!("seed {seed}")), "the seed is reported: {}", stderr(&o));
        std::fs::read(out).expect("trace written")
    };
    let a = run("7", "a.csv");
    let b = run("7", "b.csv");
    let c = run("8", "c.csv");
    assert_eq!(a, b, "same seed, bit-identical output");
    assert_ne!(a, c, "another seed draws other initial phases");
}

#[test]
fn defines_and_params_from_the_command_line() {
    let o = tensile(&["run", "cdn/examples/phase_chain.cdn", "-D", "n=3", "-t", "0:0.1:0.1", "-m", "*.x"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().next().unwrap(), "time,h1.x,h2.x,h3.x");
    let o = tensile(&[
        "run",
        "cdn/examples/hopf.cdn",
        "-p",
        "oscillator.target_amplitude=2",
        "-t",
        "0:0.01:10",
        "-m",
        "oscillator.r",
    ]);
    let text = stdout(&o);
    let r: f64 = text.lines().last().unwrap().split(',').nth(1).unwrap().parse().unwrap();
    assert!((r - 2.0).abs() < 1e-4, "radius follows the overridden amplitude: {r}");
    let o = tensile(&["run", "cdn/examples/hopf.cdn", "-p", "oscillator.amplitude=2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("E260") && stderr(&o).contains("target_amplitude"), "{}", stderr(&o));
}

#[test]
fn blow_up_stops_and_keeps_the_rows_so_far() {
    let dir = scratch("cli_blowup");
    let out = dir.join("trace.csv");
    let o = tensile(&["run", "tests/ui/runtime_blowup.cdn", "-t", "0:0.01:2", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("E401") && err.contains("a.x") && err.contains("runtime_blowup.cdn:4:3"), "{err}");
    assert!(!out.exists(), "no trace that looks whole");
    let partial = std::fs::read_to_string(dir.join("trace.csv.partial")).expect("partial rows kept");
    assert!(partial.lines().count() > 50);
}

#[test]
fn golden_test_detects_a_change_and_bless_updates_it() {
    let dir = scratch("cli_golden");
    let net = dir.join("decay.cdn");
    std::fs::write(&net, "## 0:0.5:2\n\nx' = \"-x\"\nx = 1 | out\n").unwrap();
    let o = tensile(&["test", "--bless", net.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("created"), "{}", stderr(&o));
    let golden = dir.join("decay.golden.csv");
    let text = std::fs::read_to_string(&golden).unwrap();
    // RK4 on x' = -x with h = 0.5: one step multiplies by 1 - h + h²/2 - h³/6 + h⁴/24.
    let g = 1.0 - 0.5 + 0.125 - 0.125 / 6.0 + 0.0625 / 24.0;
    let x1: f64 = text.lines().nth(2).unwrap().split(',').nth(1).unwrap().parse().unwrap();
    assert!((x1 - g).abs() < 1e-15, "blessed value {x1} vs hand-computed {g}");
    let tampered = text.replacen(&format!("{x1}"), "0.61", 1);
    std::fs::write(&golden, tampered).unwrap();
    let o = tensile(&["test", net.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("decay.golden.csv")
            && err.contains("`x`")
            && err.contains("t=0.5")
            && err.contains("expected 0.61"),
        "{err}"
    );
    let o = tensile(&["test", "--bless", net.to_str().unwrap()]);
    assert!(stderr(&o).contains("updated"), "{}", stderr(&o));
    assert!(tensile(&["test", net.to_str().unwrap()]).status.success());
}

#[test]
fn codyn_annotations_are_checked_and_can_fail() {
    let ok = tensile(&["test", "cdn/conformance"]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert!(
        stderr(&ok).contains("7 passed, 0 failed"),
        "every Codyn-format conformance network passes: {}",
        stderr(&ok)
    );
    let dir = scratch("cli_annotations");
    let src = std::fs::read_to_string("cdn/conformance/annotations.cdn").unwrap().replace("## 0.81", "## 0.8");
    let f = dir.join("wrong.cdn");
    std::fs::write(&f, src).unwrap();
    let o = tensile(&["test", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("`y` at t=0.2: expected 0.8, got 0.81"), "{}", stderr(&o));
}

#[test]
fn includes_use_the_search_path() {
    let dir = scratch("cli_include");
    let lib = dir.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    std::fs::write(lib.join("osc.cdn"), "templates { node \"osc\" { x' = \"-x\"  x = 1 | out } }\n").unwrap();
    let net = dir.join("main.cdn");
    std::fs::write(&net, "include \"osc.cdn\"\nnode \"a\" : \"osc\" { }\n").unwrap();
    let o = tensile(&["check", net.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "not found without the search path");
    assert!(stderr(&o).contains("E240"));
    let o = Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(["check", net.to_str().unwrap()])
        .env("TENSILE_PATH", &lib)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn display_shows_resolved_equations_and_values() {
    let o = tensile(&["check", "cdn/examples/hopf.cdn", "--display", "oscillator.{μ,x}"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("oscillator.μ = oscillator.target_amplitude ^ 2"), "{text}");
    assert!(text.contains("oscillator.x' +="), "{text}");
    assert!(text.contains("value at t=0: 1"), "{text}");
}

#[test]
fn experiments_write_what_they_print() {
    let dir = scratch("cli_experiments");
    let results = dir.join("RESULTS.md");
    let o = tensile(&[
        "experiments",
        "--only",
        "gyroscopic",
        "-o",
        results.to_str().unwrap(),
        "--out-dir",
        dir.join("runs").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let written = std::fs::read_to_string(&results).unwrap();
    assert_eq!(written, stdout(&o), "RESULTS.md holds exactly what the command prints");
    assert!(written.contains("| gyroscopic-flat |") && dir.join("runs/gyroscopic-flat/summary.json").exists());
    // The notes quote the run's own figures (filled in, not typed in) and `?` for a run left out.
    let summary = std::fs::read_to_string(dir.join("runs/gyroscopic-flat/summary.json")).unwrap();
    let path: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let path = format!("its path length is {:.1} m", path["path_length"].as_f64().unwrap());
    assert!(written.contains(&path), "notes without `{path}`:\n{written}");
    assert!(written.contains("Reactive: ? m in 60 s"), "{written}");
}

#[test]
fn a_partial_experiments_run_leaves_the_write_up_alone() {
    let dir = scratch("cli_experiments_only");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(["experiments", "--only", "gyroscopic", "--out-dir", "runs"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("runs/gyroscopic-flat/trace.csv").exists());
    assert!(!dir.join("RESULTS.md").exists(), "`--only` without `-o` wrote RESULTS.md");
    assert!(stderr(&o).contains("left as it was"), "{}", stderr(&o));
}
