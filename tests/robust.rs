//! Hardening ([robust]): inputs that are not regular files, outputs that never destroy data,
//! interrupted runs, and run-time checks of the coupling.

use crate::common::{scratch, stderr, tensile};
use std::path::Path;
use std::process::Command;

fn mkfifo(p: &Path) {
    let ok = Command::new("mkfifo").arg(p).status().expect("mkfifo").success();
    assert!(ok, "mkfifo {}", p.display());
}

/// Every reader refuses a FIFO, a device and a folder at once with E002 naming the path (a
/// FIFO would block forever, `/dev/zero` would be read until memory runs out).
#[test]
fn only_regular_files_are_read() {
    let dir = scratch("robust-inputs");
    let fifo = dir.join("pipe.cdn");
    mkfifo(&fifo);
    let f = fifo.to_str().unwrap();
    let main = dir.join("main.cdn");
    std::fs::write(&main, format!("include \"{f}\"\nnode \"a\" {{ x = 1 }}\n")).unwrap();
    let m = main.to_str().unwrap();
    let out = dir.join("o");
    let cases: Vec<Vec<&str>> = vec![
        vec!["check", f],
        vec!["check", "/dev/zero"],
        vec!["check", "/tmp"],
        vec!["check", m],
        vec!["run", "/dev/zero", "-t", "0:0.1:1"],
        vec!["sim", "--passive", "--model", f, "--duration", "0.1", "-o", out.to_str().unwrap()],
        vec!["sim", "/dev/zero", "--duration", "0.1"],
    ];
    for args in cases {
        let o = tensile(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains("E002"), "{args:?}: {err}");
        assert!(
            err.contains("not a regular file")
                && (err.contains(f) || err.contains("/dev/zero") || err.contains("/tmp")),
            "{err}"
        );
    }
}

/// Bad UTF-8 is located at its first invalid byte (line 2, column 5 here).
#[test]
fn invalid_utf8_is_located() {
    let dir = scratch("robust-utf8");
    let p = dir.join("bad.cdn");
    std::fs::write(&p, b"node \"a\" {\n  x\xc3\xa9 = \xff1\n}\n").unwrap();
    let o = tensile(&["check", p.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(err.contains("E004") && err.contains("bad.cdn:2:8"), "{err}");
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

/// Starts `tensile ARGS`, sends SIGINT after `after` once stderr shows it started, and
/// returns (exit code, stderr).
fn interrupt(args: &[&str], after: std::time::Duration) -> (Option<i32>, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn tensile");
    std::thread::sleep(after);
    let ok = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success();
    assert!(ok);
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// SIGINT 3 s into a 3 600 s sim: the run stops after the step, exits 130 and leaves the
/// trace so far (partial), the summary and manifest marked interrupted with the time reached;
/// the earlier complete run's files in the reused folder are gone, so nothing older looks
/// like this run.
#[test]
fn an_interrupted_sim_keeps_what_it_computed() {
    let dir = scratch("robust-signal");
    let d = dir.to_str().unwrap();
    let o = tensile(&["sim", "--passive", "--duration", "1", "-o", d, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("trace.csv").is_file() && dir.join("summary.json").is_file());
    let (code, err) =
        interrupt(&["sim", "--passive", "--duration", "3600", "-o", d], std::time::Duration::from_secs(3));
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted at t ="), "{err}");
    assert!(!dir.join("trace.csv").exists() && !dir.join("summary.json").exists(), "the older run's files stayed");
    let trace = std::fs::read_to_string(dir.join("trace.partial.csv")).unwrap();
    let rows = trace.lines().count() - 1;
    let summary = json(&dir.join("summary.partial.json"));
    let manifest = json(&dir.join("manifest.json"));
    assert_eq!(summary["interrupted"], true);
    assert_eq!(manifest["interrupted"], true);
    let reached = manifest["time_reached"].as_f64().unwrap();
    assert_eq!(summary["time_reached"].as_f64(), Some(reached));
    assert!(reached > 0.0 && reached < 3600.0, "{reached}");
    // One row per controller step of 1/60 s from t = 0 to the time reached.
    assert_eq!(rows, (reached * 60.0).round() as usize + 1, "rows {rows}, reached {reached}");
    let last: f64 = trace.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!((last - reached).abs() < 1e-9, "last row {last}, reached {reached}");
    let listed: Vec<&str> = manifest["outputs"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(listed, ["trace.partial.csv", "summary.partial.json", "scene.json", "manifest.json"]);
}

/// `tensile run` streams its rows: interrupted, its partial file holds every row up to the
/// time reached, each one step of h after the last.
#[test]
fn an_interrupted_run_keeps_its_rows() {
    let dir = scratch("robust-signal-run");
    let out = dir.join("hopf.csv");
    let args = ["run", "cdn/examples/hopf.cdn", "-t", "0:1e-6:1000", "-o", out.to_str().unwrap()];
    let (code, err) = interrupt(&args, std::time::Duration::from_secs(2));
    assert_eq!(code, Some(130), "{err}");
    assert!(!out.exists());
    let text = std::fs::read_to_string(dir.join("hopf.csv.partial")).unwrap();
    let times: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert!(times.len() > 1000, "{}", times.len());
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 * 1e-6).abs() < 1e-12, "row {k} at {t}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
}

/// A write that fails (the file-size limit here) leaves the earlier results whole, with a
/// coded error naming the file; no temporary file stays.
#[test]
fn a_failed_write_keeps_the_earlier_results() {
    let dir = scratch("robust-fsize");
    let d = dir.to_str().unwrap();
    let o = tensile(&["sim", "--passive", "--duration", "0.5", "-o", d, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before: Vec<(String, Vec<u8>)> = ["trace.csv", "summary.json", "manifest.json", "scene.json"]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(dir.join(n)).unwrap()))
        .collect();
    // 200 blocks of 512 bytes: the 20 s trace (about 3 MB) cannot be written.
    let script = format!("trap '' XFSZ; ulimit -f 200; exec \"$0\" sim --passive --duration 20 -o {d}");
    let o = Command::new("sh").args(["-c", &script, env!("CARGO_BIN_EXE_tensile")]).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("E716") && err.contains("trace.csv"), "{err}");
    for (name, bytes) in &before {
        assert_eq!(&std::fs::read(dir.join(name)).unwrap(), bytes, "{name} changed");
    }
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 4, "{names:?}");
}

/// An output name that is a symlink or a FIFO is refused before the run (E716), and left as
/// it was; a file the user put in the folder under an output name tensile does not write
/// this time, and no manifest claims, stays.
#[test]
fn outputs_replace_only_regular_files_tensile_wrote() {
    let dir = scratch("robust-targets");
    let d = dir.to_str().unwrap();
    let target = dir.join("precious.txt");
    std::fs::write(&target, "mine").unwrap();
    std::os::unix::fs::symlink(&target, dir.join("trace.csv")).unwrap();
    let o = tensile(&["sim", "--passive", "--duration", "0.1", "-o", d]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("E716") && err.contains("symbolic link"), "{err}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "mine");
    assert!(std::fs::symlink_metadata(dir.join("trace.csv")).unwrap().file_type().is_symlink());
    std::fs::remove_file(dir.join("trace.csv")).unwrap();
    mkfifo(&dir.join("summary.json"));
    let o = tensile(&["sim", "--passive", "--duration", "0.1", "-o", d]);
    assert!(stderr(&o).contains("E716"), "{}", stderr(&o));
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    // `tensile run -o` too.
    std::os::unix::fs::symlink(&target, dir.join("run.csv")).unwrap();
    let o = tensile(&["run", "cdn/examples/hopf.cdn", "-t", "1", "-o", dir.join("run.csv").to_str().unwrap()]);
    assert!(stderr(&o).contains("symbolic link") && stderr(&o).contains("run.csv"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "mine");
    // The user's own outputs.svg is not this run's and no manifest lists it: it stays.
    std::fs::write(dir.join("outputs.svg"), "<svg/>").unwrap();
    let o = tensile(&["sim", "--passive", "--duration", "0.1", "-o", d, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.join("outputs.svg")).unwrap(), "<svg/>");
}

/// A scenario's `[outputs] dir` stays below the working folder (E708 located at the value).
#[test]
fn scenario_outputs_stay_inside() {
    let dir = scratch("robust-scenario");
    for bad in ["/tmp/elsewhere", "../up", "a/../../up"] {
        let p = dir.join("s.toml");
        std::fs::write(&p, format!("passive = true\nduration = 0.1\n\n[outputs]\ndir = \"{bad}\"\n")).unwrap();
        let o = tensile(&["sim", p.to_str().unwrap()]);
        let err = stderr(&o);
        assert!(err.contains("E708") && err.contains("s.toml:5:7"), "{bad}: {err}");
    }
}

/// A command that becomes infinite stops the run with E605 naming the port, the element and
/// the time (t_n = n/60 s: the first step after 0.5 s is n = 31, 0.5167 s), located at the
/// variable; the rows before it are kept.
#[test]
fn a_non_finite_command_stops_the_run() {
    let dir = scratch("robust-nan");
    let p = dir.join("nan.cdn");
    let lib = std::fs::canonicalize("cdn/lib/robot.cdn").unwrap();
    let text = format!(
        "include \"{}\"\nnode \"robot\" {{\n  node \"payload\" {{\n    torque = \"[0, t > 0.5 ? 1/0 : 0, 0]\" | out\n  }}\n}}\n",
        lib.display()
    );
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let o = tensile(&["sim", p.to_str().unwrap(), "--duration", "2", "-o", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("E605") && err.contains("`robot.payload.torque[1]` is inf at t = 0.5167 s"), "{err}");
    assert!(err.contains("nan.cdn:4:15"), "{err}");
    // The rows before the step whose command failed: t_0 to t_30 = 0.5 s.
    let text = std::fs::read_to_string(out.join("trace.partial.csv")).unwrap();
    assert_eq!(text.lines().count() - 1, 31);
    assert!(text.lines().last().unwrap().starts_with("0.5,"));
}

/// Commands the motors cannot follow are counted in summary.json and said once (W602):
/// every one of 36 strings × 4 substeps × 60 steps in 1 s has a target of 1e300, far past
/// `motors.max_rest`; a passive run counts none.
#[test]
fn clamped_commands_are_counted_and_reported() {
    let dir = scratch("robust-clamp");
    let p = dir.join("far.cdn");
    let text = "node \"robot\" {\n  node \"strings\" {\n    target = \"zeros(36, 1) + 1e300\" | out\n  }\n}\n";
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let o = tensile(&["sim", p.to_str().unwrap(), "--duration", "1", "-o", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("W602").count(), 1, "{err}");
    assert!(err.contains("100.0% of motor substeps had a target outside"), "{err}");
    let m = &json(&out.join("summary.json"))["motors"];
    assert_eq!(m["motor_substeps"], 36 * 4 * 60);
    assert_eq!(m["targets_clamped"], 36 * 4 * 60);
    let limited = m["speed_limited"].as_u64().unwrap();
    assert!(limited > 0 && limited <= 36 * 4 * 60, "{limited}");
    let o = tensile(&["sim", "--passive", "--duration", "1", "-o", out.to_str().unwrap()]);
    assert!(!stderr(&o).contains("W602"));
    assert_eq!(json(&out.join("summary.json"))["motors"]["targets_clamped"], 0);
}

/// A controller that states what it needs from the model refuses a model without it (E606,
/// located at the requirement), and runs with it.
#[test]
fn a_controller_states_the_model_it_needs() {
    let dir = scratch("robust-requires");
    let out = dir.to_str().unwrap();
    let o = tensile(&["sim", "cdn/controllers/gyroscopic.cdn", "--duration", "0.2", "-o", out]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("E606") && err.contains("payload.anchor_radius = 0") && err.contains("gyroscopic.cdn:"),
        "{err}"
    );
    let args =
        ["sim", "cdn/controllers/gyroscopic.cdn", "--duration", "0.2", "-o", out, "-p", "payload.anchor_radius=0.05"];
    assert!(tensile(&args).status.success());
    let o = tensile(&["sim", "cdn/scenarios/gyroscopic-flat.toml", "--duration", "0.2", "-o", out]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A failing `tensile test` leads with the earliest divergence over all columns, then gives
/// each column's first divergence with how many rows differ.
#[test]
fn a_failing_golden_leads_with_the_earliest_divergence() {
    let dir = scratch("robust-golden");
    std::fs::copy("cdn/examples/hopf.cdn", dir.join("hopf.cdn")).unwrap();
    let text = std::fs::read_to_string("cdn/examples/hopf.golden.csv").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Row 10 (t = 0.1) of `oscillator.x` and rows 4 and 5 (t = 0.04, 0.05) of `oscillator.y`.
    let bump = |line: &mut String, col: usize| {
        let mut f: Vec<String> = line.split(',').map(String::from).collect();
        f[col] = format!("{}", f[col].parse::<f64>().unwrap() + 0.5);
        *line = f.join(",");
    };
    bump(&mut lines[11], 1);
    bump(&mut lines[5], 2);
    bump(&mut lines[6], 2);
    std::fs::write(dir.join("hopf.golden.csv"), lines.join("\n") + "\n").unwrap();
    let o = tensile(&["test", dir.join("hopf.cdn").to_str().unwrap()]);
    let all = format!("{}{}", crate::common::stdout(&o), stderr(&o));
    assert_eq!(o.status.code(), Some(1), "{all}");
    let first = all.find("diverges first at `oscillator.y` at t=0.04").unwrap_or_else(|| panic!("{all}"));
    let x = all.find("`oscillator.x` at t=0.1: expected").unwrap_or_else(|| panic!("{all}"));
    assert!(first < x, "{all}");
    assert!(all.contains("2 of 1001 rows differ") && all.contains("1 of 1001 rows differ"), "{all}");
}

/// A study file running the reactive controller for `duration` s: 9 candidates × 3 headings.
fn long_study(dir: &Path, duration: f64) -> std::path::PathBuf {
    let text = std::fs::read_to_string("cdn/studies/reactive-gain.toml").unwrap();
    let root = std::fs::canonicalize(".").unwrap();
    let text = text
        .replace("duration = 20.0", &format!("duration = {duration:?}"))
        .replace("\"cdn/controllers/", &format!("\"{}/cdn/controllers/", root.display()))
        .replace("\"models/", &format!("\"{}/models/", root.display()));
    assert!(text.contains(&format!("duration = {duration:?}")), "the study's duration line moved");
    let p = dir.join("long.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// SIGINT 2 s into a sweep of 27 runs: no new run starts, the runs in progress stop after
/// their step and are not recorded, it exits 130 naming the journal, the manifest says
/// incomplete and no results table claims to be the sweep's; `--resume` then gives the
/// same results.csv, byte for byte, as a sweep never interrupted.
#[test]
fn an_interrupted_sweep_keeps_its_finished_runs() {
    let dir = scratch("robust-signal-sweep");
    let study = long_study(&dir, 60.0);
    let (s, cut, whole) = (study.to_str().unwrap(), dir.join("cut"), dir.join("whole"));
    let (code, err) =
        interrupt(&["sweep", s, "-o", cut.to_str().unwrap(), "-j", "1"], std::time::Duration::from_secs(2));
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let journal = std::fs::read_to_string(cut.join("results.partial.csv")).unwrap();
    let kept = journal.lines().count() - 1;
    assert!(kept < 27, "all {kept} runs finished within 2 s: the test no longer interrupts anything");
    assert!(!journal.contains("interrupted"), "{journal}");
    assert!(!cut.join("results.csv").exists());
    assert_eq!(json(&cut.join("manifest.json"))["complete"], false);
    let o = tensile(&["sweep", s, "-o", cut.to_str().unwrap(), "-j", "2", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{kept} resumed")), "{}", stderr(&o));
    let o = tensile(&["sweep", s, "-o", whole.to_str().unwrap(), "-j", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(cut.join("results.csv")).unwrap();
    assert_eq!(a, std::fs::read_to_string(whole.join("results.csv")).unwrap());
    assert_eq!(a.lines().count(), 28);
}

/// SIGINT during the first generation of an optimisation: exit 130, and nothing claims to
/// be a result.
#[test]
fn an_interrupted_optimisation_exits_130() {
    let dir = scratch("robust-signal-optimize");
    let study = long_study(&dir, 200.0);
    let out = dir.join("out");
    let args = ["optimize", study.to_str().unwrap(), "-o", out.to_str().unwrap(), "-j", "2", "--budget", "40"];
    let (code, err) = interrupt(&args, std::time::Duration::from_secs(2));
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("before the first generation finished"), "{err}");
    assert!(!out.join("best.toml").exists() && !out.join("history.csv").exists());
}

/// `--limit` reaches every command that loads a controller: sim, test, sweep and check.
#[test]
fn limits_apply_to_every_command_that_loads_a_network() {
    let dir = scratch("robust-limits");
    let study = long_study(&dir, 1.0);
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    for args in [
        vec!["sim", "--duration", "0.1", "-o", o, "-q", "--limit", "variables=10"],
        vec!["check", "cdn/controllers/reactive.cdn", "--limit", "variables=10"],
        vec!["sweep", study.to_str().unwrap(), "-o", o, "--limit", "variables=10"],
        vec!["test", "cdn/controllers/reactive.cdn", "--limit", "variables=10"],
    ] {
        let r = tensile(&args);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {}", stderr(&r));
        assert!(
            stderr(&r).contains("E281") && stderr(&r).contains("`--limit variables=N`"),
            "{args:?}: {}",
            stderr(&r)
        );
    }
    let r = tensile(&["sim", "--duration", "0.1", "-o", o, "-q", "--limit", "variables=nine"]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    let r = tensile(&["sim", "--duration", "0.1", "-o", o, "-q", "--limit", "variables=1000"]);
    assert!(r.status.success(), "{}", stderr(&r));
}

/// An `| out` that is NaN from t = 0 is flagged once (W403, at its definition), and an
/// output that is fine is not; E401's hint for a NaN state names the domain, not the step.
#[test]
fn a_nan_output_from_the_start_is_flagged() {
    let dir = scratch("robust-nan-out");
    let p = dir.join("n.cdn");
    std::fs::write(&p, "node \"a\" {\n  y = \"sqrt(-1 - t)\" | out\n  z = \"sqrt(1 + t)\" | out\n}\n").unwrap();
    let out = dir.join("o.csv");
    let o = tensile(&["run", p.to_str().unwrap(), "-t", "0:0.1:1", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.matches("W403").count(), 1, "{e}");
    assert!(e.contains("output `a.y` is NaN from t = 0") && e.contains("n.cdn:2:8"), "{e}");
    assert!(!e.contains("`a.z`"), "{e}");
    let nan = dir.join("nan.cdn");
    std::fs::write(&nan, "node \"a\" {\n  x' = \"ln(0.503 - t)\"\n  x = 0\n}\n").unwrap();
    let o = tensile(&["run", nan.to_str().unwrap(), "-t", "0:0.01:1", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("outside its domain") && !stderr(&o).contains("reduce the step"), "{}", stderr(&o));
}
