//! Reproducibility: manifest.json against values computed here, scenario files against the
//! same run given by flags, `-q`, atomic output files, located scenario diagnostics.

use crate::common::{scratch, stderr, tensile};
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sha256(path: &str) -> String {
    let bytes = std::fs::read(path).unwrap();
    Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect()
}

fn manifest(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).expect("manifest.json")).unwrap()
}

fn sim(args: &[&str], out: &Path) -> Output {
    let mut all = vec!["sim"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", out.to_str().unwrap()]);
    let o = tensile(&all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// rapier3d's version as Cargo.lock records it.
fn locked_rapier() -> String {
    let lock = std::fs::read_to_string("Cargo.lock").unwrap();
    let block = lock.split("[[package]]").find(|b| b.contains("name = \"rapier3d\"")).expect("rapier3d in Cargo.lock");
    let line = block.lines().find(|l| l.starts_with("version = ")).unwrap();
    line.trim_start_matches("version = ").trim_matches('"').to_string()
}

#[test]
fn rapier_version_matches_cargo_lock() {
    assert_eq!(tensile::physics::RAPIER_VERSION, locked_rapier());
    let toml = std::fs::read_to_string("Cargo.toml").unwrap();
    let line = toml.lines().find(|l| l.starts_with("rapier3d")).unwrap();
    assert!(line.contains("enhanced-determinism"), "{line}");
    for f in ["enhanced-determinism", "dim3", "f32"] {
        assert!(tensile::physics::RAPIER_FEATURES.contains(&f), "{f}");
    }
}

#[test]
fn manifest_records_what_the_run_was_made_of() {
    let dir = scratch("repro_manifest");
    let args =
        ["cdn/controllers/reactive.cdn", "--duration", "0.5", "-D", "hx=-1", "-p", "strings.k=800", "--seed", "7"];
    sim(&args, &dir);
    let m = manifest(&dir);
    assert_eq!(m["tensile_version"], env!("CARGO_PKG_VERSION"));
    let rev = m["git_revision"].as_str().unwrap();
    let head = Command::new("git").args(["rev-parse", "HEAD"]).output().ok().filter(|o| o.status.success());
    match head {
        Some(h) => assert!(rev.starts_with(String::from_utf8_lossy(&h.stdout).trim()), "{rev}"),
        None => assert_eq!(rev, "unknown"),
    }
    let cmd: Vec<&str> = m["command_line"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(&cmd[1..args.len() + 2], [&["sim"][..], &args[..]].concat().as_slice());
    // The controller includes ../lib/robot.cdn (read here from its text).
    assert!(std::fs::read_to_string("cdn/controllers/reactive.cdn").unwrap().contains("include \"../lib/robot.cdn\""));
    let files: Vec<(&str, &str, &str)> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| (f["role"].as_str().unwrap(), f["path"].as_str().unwrap(), f["sha256"].as_str().unwrap()))
        .collect();
    let expect = [
        ("model", "models/icosahedron.toml"),
        ("controller", "cdn/controllers/reactive.cdn"),
        ("include", "cdn/lib/robot.cdn"),
        ("include", "cdn/lib/heading.cdn"),
        ("include", "cdn/lib/outer.cdn"),
    ];
    assert_eq!(files.len(), expect.len(), "{files:?}");
    for ((role, path, hash), (r, p)) in files.iter().zip(expect) {
        assert_eq!((*role, *path), (r, p));
        assert_eq!(*hash, sha256(p), "{p}");
    }
    // -D wins over the file's `hx ?= 1`; `hz ?= 0` is the file's default.
    assert_eq!(m["defines"]["hx"], "-1");
    assert_eq!(m["defines"]["hz"], "0");
    assert_eq!(m["params"]["model"], serde_json::json!(["strings.k=800"]));
    assert_eq!(m["params"]["controller"], serde_json::json!([]));
    assert_eq!(m["seed"], 7);
    assert_eq!(m["duration"], 0.5);
    assert_eq!(m["terrain"], "flat");
    let model: toml::Table = std::fs::read_to_string("models/icosahedron.toml").unwrap().parse().unwrap();
    let dt = model["world"]["controller_dt"].as_float().unwrap();
    let sub = model["world"]["substeps"].as_integer().unwrap();
    assert_eq!(m["time_steps"]["controller_dt"], dt);
    assert_eq!(m["time_steps"]["substeps"], sub);
    assert_eq!(m["time_steps"]["physics_dt"], dt / sub as f64);
    assert_eq!(m["rapier"]["version"], locked_rapier());
    // The keys in their documented order.
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let order = ["tensile_version", "git_revision", "command_line", "files", "defines", "params", "terrain", "seed"];
    let pos: Vec<usize> = order.iter().map(|k| text.find(&format!("\"{k}\"")).unwrap()).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}");
}

#[test]
fn identical_runs_write_identical_manifests_and_no_temporary_files() {
    let (a, b) = (scratch("repro_same_a"), scratch("repro_same_b"));
    let args = ["cdn/controllers/reactive.cdn", "--duration", "0.5", "-D", "hz=1", "-D", "hx=0"];
    sim(&args, &a);
    sim(&args, &b);
    let (mut ma, mut mb) = (manifest(&a), manifest(&b));
    assert_ne!(ma["command_line"], mb["command_line"], "the output folders differ");
    ma["command_line"] = Value::Null;
    mb["command_line"] = Value::Null;
    assert_eq!(ma, mb);
    assert_eq!(std::fs::read(a.join("trace.csv")).unwrap(), std::fs::read(b.join("trace.csv")).unwrap());
    for dir in [&a, &b] {
        assert_eq!(
            names_in(dir),
            ["manifest.json", "scene.json", "summary.json", "trace.csv"],
            "no temporary file left"
        );
    }
}

#[test]
fn passive_runs_get_a_manifest_too() {
    let dir = scratch("repro_passive");
    sim(&["--passive", "--duration", "0.2"], &dir);
    let m = manifest(&dir);
    assert_eq!(m["files"].as_array().unwrap().len(), 1);
    assert_eq!(m["files"][0]["sha256"], sha256("models/icosahedron.toml"));
    assert_eq!(m["seed"], Value::Null);
    assert_eq!(m["defines"], serde_json::json!({}));
}

#[test]
fn a_failing_write_leaves_no_half_file() {
    let dir = scratch("repro_failing_write");
    // A folder where trace.csv should go: the rename fails, the temporary file is removed.
    std::fs::create_dir_all(dir.join("trace.csv/keep")).unwrap();
    let o = tensile(&["sim", "--duration", "0.2", "-o", dir.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("trace.csv"), "{}", stderr(&o));
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["trace.csv"], "only the folder that was there");
    assert!(dir.join("trace.csv/keep").is_dir());
    // An output folder below a regular file cannot be made: nothing is written at all.
    std::fs::write(dir.join("file"), b"x").unwrap();
    let o = tensile(&["sim", "--duration", "0.2", "-o", dir.join("file/sub").to_str().unwrap()]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(dir.join("file")).unwrap(), b"x");
}

#[test]
fn a_scenario_run_equals_the_same_run_given_by_flags() {
    let (a, b) = (scratch("repro_scenario_a"), scratch("repro_scenario_b"));
    // The scenario's values, read here from its text.
    let text = std::fs::read_to_string("cdn/scenarios/reactive-uphill8.toml").unwrap();
    for line in ["terrain = \"slope:8\"", "hx = -1", "motors.max_velocity = 0.5", "motors.max_acceleration = 5"] {
        assert!(text.lines().any(|l| l == line), "{line}");
    }
    sim(&["cdn/scenarios/reactive-uphill8.toml", "--duration", "1"], &a);
    let flags = [
        "cdn/controllers/reactive.cdn",
        "--terrain",
        "slope:8",
        "-D",
        "hx=-1",
        "-p",
        "motors.max_velocity=0.5",
        "-p",
        "motors.max_acceleration=5",
        "--duration",
        "1",
    ];
    sim(&flags, &b);
    let trace = std::fs::read_to_string(a.join("trace.csv")).unwrap();
    assert_eq!(trace, std::fs::read_to_string(b.join("trace.csv")).unwrap());
    // --duration 1 overrode the scenario's 60 s: 60 rows after t = 0.
    assert_eq!(trace.lines().count(), 1 + 61);
    let m = manifest(&a);
    assert_eq!(m["files"][0]["role"], "scenario");
    assert_eq!(m["files"][0]["sha256"], sha256("cdn/scenarios/reactive-uphill8.toml"));
    assert_eq!(m["duration"], 1.0);
    assert!(m["terrain"].as_str().unwrap().contains("slope 8"), "{}", m["terrain"]);
}

#[test]
fn command_line_defines_and_params_override_the_scenario() {
    let dir = scratch("repro_override");
    sim(
        &["cdn/scenarios/reactive-uphill8.toml", "--duration", "0.2", "-D", "hx=1", "-p", "motors.max_velocity=0.3"],
        &dir,
    );
    let m = manifest(&dir);
    assert_eq!(m["defines"]["hx"], "1");
    let model: Vec<&str> = m["params"]["model"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(model.contains(&"motors.max_velocity=0.3") && !model.contains(&"motors.max_velocity=0.5"), "{model:?}");
    assert!(model.contains(&"motors.max_acceleration=5"), "{model:?}");
}

#[test]
fn quiet_prints_nothing_for_a_successful_run() {
    let dir = scratch("repro_quiet");
    let o = tensile(&["-q", "sim", "--duration", "0.3", "-o", dir.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "");
    let o = tensile(&["sim", "--passive", "--duration", "0.1", "-q", "-o", dir.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "");
    // Without -q the summary line is there, and errors are printed with -q.
    let o = tensile(&["sim", "--duration", "0.1", "-o", dir.to_str().unwrap()]);
    assert!(stderr(&o).starts_with("sim: "), "{}", stderr(&o));
    let o = tensile(&["-q", "sim", "tests/ui_scenario/unknown_key.toml"]);
    assert!(stderr(&o).contains("E702"), "{}", stderr(&o));
}

#[test]
fn every_experiment_is_a_scenario_with_the_shared_motor_limits() {
    let dir = "cdn/scenarios";
    let mut orders = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let t: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
        let Some(exp) = t.get("experiment") else { continue };
        orders.push(exp["order"].as_integer().unwrap());
        let motors = &t["params"]["motors"];
        assert_eq!(motors["max_velocity"].as_float(), Some(0.5), "{}", path.display());
        assert_eq!(motors["max_acceleration"].as_integer(), Some(5), "{}", path.display());
        let c = t["controller"].as_str().unwrap();
        assert!(Path::new(c).is_file(), "{c}");
    }
    orders.sort();
    assert!(orders.len() >= 13, "the thesis' 13 experiments at least");
    assert_eq!(orders, (1..=orders.len() as i64).collect::<Vec<i64>>(), "each experiment its own place");
}

#[test]
fn an_experiment_folder_gets_a_manifest() {
    let dir = scratch("repro_experiments");
    let o = tensile(&[
        "-q",
        "experiments",
        "--only",
        "reactive-bumps",
        "-o",
        dir.join("RESULTS.md").to_str().unwrap(),
        "--out-dir",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let m = manifest(&dir.join("reactive-bumps"));
    assert_eq!(m["files"][0]["path"], "cdn/scenarios/reactive-bumps.toml");
    assert_eq!(m["duration"], 60.0);
    assert!(m["terrain"].as_str().unwrap().starts_with("bumps"), "{}", m["terrain"]);
}

/// Each `tests/ui_scenario/NAME.toml` starts with `# expect: CODE LINE:COL`, written by hand;
/// the rendering is also kept as a golden (`TENSILE_BLESS=1` regenerates).
#[test]
fn bad_scenarios_give_located_diagnostics() {
    let bless = std::env::var("TENSILE_BLESS").is_ok_and(|v| v == "1");
    let mut cases: Vec<PathBuf> = std::fs::read_dir("tests/ui_scenario")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 6);
    let mut failed = Vec::new();
    for case in &cases {
        let rel = case.strip_prefix(std::env::current_dir().unwrap()).unwrap_or(case);
        let text = std::fs::read_to_string(rel).unwrap();
        let expect = text.lines().next().unwrap().strip_prefix("# expect: ").expect("an expect line");
        let (code, at) = expect.split_once(' ').unwrap();
        let mut map = tensile::source::SourceMap::new();
        let ds = tensile::session::scenario::load(&mut map, rel).expect_err("a bad scenario");
        let got = tensile::diagnostic::render(&map, &ds, false);
        assert!(got.contains(&format!("[{code}]")), "{}:\n{got}", rel.display());
        assert!(got.contains(&format!("{}:{at} ]", rel.display())), "{} at {at}:\n{got}", rel.display());
        let golden = rel.with_extension("stderr");
        crate::common::compare_golden(&golden, &got, bless, rel, &mut failed);
    }
    crate::common::assert_goldens_match(&failed);
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn a_reused_output_folder_never_mixes_two_runs() {
    let dir = scratch("repro_reuse");
    sim(&["--duration", "0.5", "--plot", "--view"], &dir);
    assert!(dir.join("view.html").is_file() && dir.join("trajectory.svg").is_file());
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    sim(&["--duration", "0.2"], &dir);
    // The plots and the page of the first run are gone; the user's own file stays.
    assert_eq!(names_in(&dir), ["manifest.json", "notes.txt", "scene.json", "summary.json", "trace.csv"]);
    let rows = std::fs::read_to_string(dir.join("trace.csv")).unwrap().lines().count();
    assert_eq!(rows, 1 + 13, "0.2 s at 60 Hz: rows at t = 0 and after each of 12 steps");
}

#[test]
fn passive_runs_write_a_summary() {
    let dir = scratch("repro_passive_summary");
    sim(&["--passive", "--duration", "1"], &dir);
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["duration"].as_f64(), Some(1.0));
    // The resting robot goes nowhere.
    assert!(s["distance"].as_f64().unwrap() < 0.01, "{s}");
}

#[test]
fn a_misspelled_define_is_warned_about_with_the_nearest_name() {
    let dir = scratch("repro_typo_define");
    let o = sim(&["cdn/controllers/hopf_cpg.cdn", "--duration", "0.1", "-D", "t_lern=3"], &dir);
    assert!(stderr(&o).contains("-D t_lern is not a define") && stderr(&o).contains("did you mean `t_learn`?"));
    let o = sim(&["cdn/controllers/hopf_cpg.cdn", "--duration", "0.1", "-D", "t_learn=3"], &dir);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn bad_output_folder_and_negative_duration_are_usage_errors() {
    let dir = scratch("repro_bad_out");
    let file = dir.join("afile");
    std::fs::write(&file, "x").unwrap();
    let o = tensile(&["sim", "--duration", "0.1", "-o", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is not a folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let o = tensile(&["sim", "--duration", "-1", "-o", dir.to_str().unwrap()]);
    assert!(stderr(&o).contains("--duration must be between 0 and"), "{}", stderr(&o));
}

#[test]
fn scenario_paths_are_found_beside_the_scenario_and_shipped_paths_from_anywhere() {
    let dir = scratch("repro_own_scenario");
    std::fs::copy("cdn/controllers/reactive.cdn", dir.join("mine.cdn")).unwrap();
    let text = std::fs::read_to_string("cdn/controllers/reactive.cdn").unwrap();
    assert!(text.contains("include"), "reactive.cdn includes the robot library");
    std::fs::write(dir.join("s.toml"), "controller = \"mine.cdn\"\nduration = 0.2\n").unwrap();
    // Run from another folder: the scenario's controller is beside it, its include is shipped.
    let elsewhere = scratch("repro_elsewhere");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_tensile")).args(args).current_dir(&elsewhere).output().unwrap()
    };
    let o = run(&["sim", dir.join("s.toml").to_str().unwrap(), "-o", "a"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["sim", "cdn/scenarios/reactive-flat.toml", "--duration", "0.2", "-o", "b"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["sim", "cdn/controllers/hybrid.cdn", "--duration", "0.2", "-o", "c"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(elsewhere.join("c/trace.csv").is_file());
}

#[test]
fn an_installed_binary_runs_the_shipped_defaults_from_an_empty_folder() {
    // As after `cargo install`: the binary alone under PREFIX/bin, no source tree beside it,
    // an empty current folder. The shipped model, controller, library and scenarios come
    // from the copy built into the binary, unpacked once into the data folder.
    let root = scratch("repro_installed");
    let (bin, empty, data) = (root.join("prefix/bin"), root.join("empty"), root.join("data"));
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&empty).unwrap();
    // Copied by a child process: a write handle opened here could be inherited by a
    // process another test thread forks at that moment, and exec would then fail with
    // ETXTBSY ("Text file busy").
    let cp = Command::new("cp").arg(env!("CARGO_BIN_EXE_tensile")).arg(bin.join("tensile")).status();
    assert!(cp.unwrap().success());
    let run = |args: &[&str]| {
        let mut tries = 0;
        loop {
            let o = Command::new(bin.join("tensile"))
                .args(args)
                .current_dir(&empty)
                .env("TENSILE_DATA_DIR", &data)
                .env_remove("TENSILE_PATH")
                .output();
            match o {
                Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy && tries < 50 => {
                    tries += 1;
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
                o => break o.unwrap(),
            }
        }
    };
    let o = run(&["sim", "--duration", "0.2", "-o", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(empty.join("out/trace.csv").is_file());
    let unpacked: Vec<_> = std::fs::read_dir(&data).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(unpacked.len(), 1, "one VERSION-HASH folder: {unpacked:?}");
    let tag = &unpacked[0];
    assert!(tag.join("cdn/lib/robot.cdn").is_file() && tag.join("models/icosahedron.toml").is_file());
    let manifest = std::fs::read_to_string(empty.join("out/manifest.json")).unwrap();
    assert!(manifest.contains("\"cdn/controllers/reactive.cdn\""), "{manifest}");
    let o = run(&["sim", "cdn/scenarios/hybrid-90.toml", "--duration", "0.1", "-o", "h", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A file the user has is taken from the current folder, before the shipped copy.
    std::fs::create_dir_all(empty.join("models")).unwrap();
    std::fs::write(empty.join("models/icosahedron.toml"), "not a model").unwrap();
    let o = run(&["ports"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}
