//! Controllers driving the robot: behaviour on longer runs (release mode), determinism, the
//! order of reads and writes, coupled goldens and binding errors.

use std::path::Path;
use tensile::cli::coupled::{run_controller, Outcome};
use tensile::model::LoadOptions;
use tensile::source::SourceMap;

/// The motor limits of the experiments (RESULTS.md).
const FAST: &[&str] = &["motors.max_velocity=0.5", "motors.max_acceleration=5"];

fn model(params: &[&str], terrain: Option<&str>) -> tensile::physics::ModelFile {
    let mut map = SourceMap::new();
    let p: Vec<String> = params.iter().map(|s| s.to_string()).collect();
    tensile::physics::load_model(&mut map, Path::new("models/icosahedron.toml"), &p, terrain).expect("model loads")
}

fn run(controller: &str, params: &[&str], terrain: Option<&str>, defines: &[(&str, &str)], seconds: f64) -> Outcome {
    let opts = LoadOptions { defines: defines.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect(), params: vec![] };
    let out = run_controller(Path::new(controller), &model(params, terrain), &opts, seconds, 1, &[], false).expect("runs");
    assert!(out.failure.is_none(), "{controller} stopped early");
    out
}

#[test]
fn reactive_rolls_ten_metres_in_twenty_seconds_along_the_heading() {
    let s = run("cdn/controllers/reactive.cdn", FAST, None, &[], 20.0).summary;
    let dx = s.com_end[0] - s.com_start[0];
    assert!(dx >= 10.0, "rolled {dx:.2} m along +x in 20 s (distance {:.2} m)", s.distance);
    assert!(s.heading_error_deg < 20.0, "heading error {:.1}°", s.heading_error_deg);
}

#[test]
fn reactive_climbs_the_eight_degree_slope() {
    // The slope descends toward +x; heading -x is uphill.
    let s = run("cdn/controllers/reactive.cdn", FAST, Some("slope:8"), &[("hx", "-1")], 20.0).summary;
    let climbed = s.com_end[1] - s.com_start[1];
    assert!(s.com_end[0] - s.com_start[0] < -2.0, "moved {:.2} m along -x", s.com_end[0] - s.com_start[0]);
    assert!(climbed > 0.25, "climbed {climbed:.2} m");
}

#[test]
fn changing_the_heading_turns_the_path() {
    let s = run("cdn/controllers/reactive.cdn", FAST, None, &[("hx", "0"), ("hz", "1")], 20.0).summary;
    let (dx, dz) = (s.com_end[0] - s.com_start[0], s.com_end[2] - s.com_start[2]);
    assert!(dz > 5.0 && dz > 3.0 * dx.abs(), "heading +z: moved dx = {dx:.2} m, dz = {dz:.2} m");
}

#[test]
fn coupled_runs_are_bit_identical() {
    let a = run("cdn/controllers/reactive.cdn", &[], None, &[], 2.0);
    let b = run("cdn/controllers/reactive.cdn", &[], None, &[], 2.0);
    assert_eq!(a.trace.as_bytes(), b.trace.as_bytes());
}

#[test]
fn sensors_are_read_before_the_commands_they_drive() {
    // A command that copies a sensor: within one row the command equals the sensor of the
    // same row (read, refresh, write, record), and the plant's rest lengths follow it.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ctl_order");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("echo.cdn");
    let lib = std::fs::canonicalize("cdn/lib/robot.cdn").unwrap();
    std::fs::write(&f, format!("include \"{}\"\nnode \"robot\" {{ node \"strings\" {{ target = \"robot.strings.rest + 0.01 * sin(robot.time)\" | out }} }}\n", lib.display())).unwrap();
    let out = run(f.to_str().unwrap(), &[], None, &[], 0.5);
    let text = String::from_utf8(out.trace.as_bytes().to_vec()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rest0 = header.iter().position(|h| *h == "string0.rest").expect("rest column");
    let cmd0 = header.iter().position(|h| h.starts_with("\"robot.strings.target[0")).expect("command column");
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let want = v[rest0] + 0.01 * v[0].sin();
        assert!((v[cmd0] - want).abs() < 1e-12, "t = {}: command {} vs rest + 0.01 sin t = {want}", v[0], v[cmd0]);
    }
}

#[test]
fn binding_errors_name_both_sides() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ctl_bind");
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("unknown", "node \"robot\" { node \"strings\" { tensoin = \"zeros(36, 1)\" | in } }", "E601", "strings.tension"),
        ("shape", "node \"robot\" { node \"strings\" { target = \"zeros(12, 1)\" | out } }", "E602", "36x1"),
        ("flag", "node \"robot\" { node \"com\" { pos = \"zeros(1, 3)\" } }", "E603", "| in"),
        ("direction", "node \"robot\" { node \"com\" { pos = \"zeros(1, 3)\" | out } }", "E604", "| in"),
    ];
    for (name, src, code, hint) in cases {
        let f = dir.join(format!("{name}.cdn"));
        std::fs::write(&f, src).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile")).args(["sim", f.to_str().unwrap(), "--duration", "0.1", "-o"]).arg(dir.join(name)).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(code) && err.contains(hint), "{name}: expected {code} mentioning {hint}:\n{err}");
    }
}

#[test]
fn every_controller_has_a_matching_coupled_golden() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile")).args(["test", "cdn/controllers"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let controllers = std::fs::read_dir("cdn/controllers").unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "cdn")).count();
    assert!(err.contains(&format!("{controllers} passed, 0 failed")), "every controller carries a golden: {err}");
}
