//! Controllers driving the robot: behaviour on longer runs (release mode), determinism, the
//! order of reads and writes, coupled goldens and binding errors.

use std::path::Path;
use tensile::cli::coupled::{run_controller, Outcome};
use tensile::cli::experiments::displacement_after;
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
    let opts =
        LoadOptions { defines: defines.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect(), params: vec![] };
    let out =
        run_controller(Path::new(controller), &model(params, terrain), &opts, seconds, 1, &[], false).expect("runs");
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
fn ik1_rolls_at_half_a_metre_per_second_along_two_headings() {
    // Thesis 6.4.1: up to 0.57 m/s. 0.4 m/s over 60 s is 24 m, along the heading within 20°.
    for (hx, hz) in [("1", "0"), ("0", "1")] {
        let s = run("cdn/controllers/ik1.cdn", FAST, None, &[("hx", hx), ("hz", hz)], 60.0).summary;
        let (dx, dz) = (s.com_end[0] - s.com_start[0], s.com_end[2] - s.com_start[2]);
        let along = if hx == "1" { dx } else { dz };
        assert!(along >= 24.0, "heading ({hx}, {hz}): {along:.1} m along it in 60 s");
        assert!(s.heading_error_deg < 20.0, "heading ({hx}, {hz}): error {:.1}°", s.heading_error_deg);
    }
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
        (
            "unknown",
            "node \"robot\" { node \"strings\" { tensoin = \"zeros(36, 1)\" | in } }",
            "E601",
            "strings.tension",
        ),
        ("shape", "node \"robot\" { node \"strings\" { target = \"zeros(12, 1)\" | out } }", "E602", "36x1"),
        ("flag", "node \"robot\" { node \"com\" { pos = \"zeros(1, 3)\" } }", "E603", "| in"),
        ("direction", "node \"robot\" { node \"com\" { pos = \"zeros(1, 3)\" | out } }", "E604", "| in"),
    ];
    for (name, src, code, hint) in cases {
        let f = dir.join(format!("{name}.cdn"));
        std::fs::write(&f, src).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
            .args(["sim", f.to_str().unwrap(), "--duration", "0.1", "-o"])
            .arg(dir.join(name))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(code) && err.contains(hint), "{name}: expected {code} mentioning {hint}:\n{err}");
    }
}

#[test]
fn every_controller_has_a_matching_coupled_golden() {
    let o =
        std::process::Command::new(env!("CARGO_BIN_EXE_tensile")).args(["test", "cdn/controllers"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let controllers = std::fs::read_dir("cdn/controllers")
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "cdn"))
        .count();
    assert!(err.contains(&format!("{controllers} passed, 0 failed")), "every controller carries a golden: {err}");
}

/// Columns of a trace by name.
fn columns(out: &Outcome, names: &[String]) -> Vec<Vec<f64>> {
    let text = String::from_utf8(out.trace.as_bytes().to_vec()).unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let idx: Vec<usize> =
        names.iter().map(|n| header.iter().position(|h| h == n).unwrap_or_else(|| panic!("no column {n}"))).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for rec in rd.records() {
        let rec = rec.unwrap();
        for (c, &i) in idx.iter().enumerate() {
            cols[c].push(rec[i].parse::<f64>().unwrap());
        }
    }
    cols
}

/// The pulsation (rad/s) with the most power in the summed, normalised spectra of the signals
/// (a plain DFT on a grid: the gait frequency of the commands, measured independently of
/// the oscillators).
fn dominant_pulsation(signals: &[Vec<f64>], dt: f64) -> f64 {
    let grid: Vec<f64> = (0..=300).map(|k| 0.5 + k as f64 * 0.01).collect();
    let mut power = vec![0.0; grid.len()];
    for s in signals {
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        let spec: Vec<f64> = grid
            .iter()
            .map(|w| {
                let (mut re, mut im) = (0.0, 0.0);
                for (n, x) in s.iter().enumerate() {
                    let ph = w * n as f64 * dt;
                    re += (x - mean) * ph.cos();
                    im += (x - mean) * ph.sin();
                }
                re * re + im * im
            })
            .collect();
        let total: f64 = spec.iter().sum::<f64>().max(1e-300);
        power.iter_mut().zip(&spec).for_each(|(p, q)| *p += q / total);
    }
    let best = power.iter().enumerate().max_by(|a, b| a.1.partial_cmp(b.1).unwrap()).unwrap().0;
    grid[best]
}

#[test]
fn hopf_learning_finds_the_gait_frequency() {
    let opts = LoadOptions::default();
    let monitor = vec!["cpg.ω̄".to_string()];
    let out =
        run_controller(Path::new("cdn/controllers/hopf_cpg.cdn"), &model(&[], None), &opts, 50.0, 1, &monitor, false)
            .expect("runs");
    assert!(out.failure.is_none());
    let commands: Vec<String> = (0..36).map(|i| format!("robot.strings.target[{i},0]")).collect();
    let cmd = columns(&out, &commands);
    let dt = 1.0 / 60.0;
    let window: Vec<Vec<f64>> = cmd.iter().map(|c| c[600..3000].to_vec()).collect();
    let gait = dominant_pulsation(&window, dt);
    let learned: Vec<String> = (0..36).map(|i| format!("cpg.ω̄[{i},0]")).collect();
    let omega: Vec<f64> = columns(&out, &learned).iter().map(|w| *w.last().unwrap()).collect();
    let mean = omega.iter().sum::<f64>() / 36.0;
    assert!((mean - gait).abs() <= 0.10 * gait, "mean learned {mean:.3} rad/s, gait {gait:.3} rad/s");
    // Every string within 10% (issue 5). The 36 frequencies are held together by the consensus
    // term (c_ω = 5: within ±2% of their mean); here (+x, t_learn = 50) they are 4-7% below
    // this spectral estimate. With heading +z they are 11-20% below it, and 3-20% above the
    // rolling rate measured from the motion (see the header of hopf_cpg.cdn): not checked here.
    for (i, w) in omega.iter().enumerate() {
        assert!((w - gait).abs() <= 0.10 * gait, "string {i}: learned {w:.3} rad/s, gait {gait:.3} rad/s");
    }
}

#[test]
fn hybrid_cpg_follows_the_heading_after_learning() {
    // Thesis 6.7.2: the hybrid holds the heading after the switch (t_learn = 50 s). For +x and
    // +z the 40 s of CPG phase must carry the centre of mass at least 10 m along the heading
    // and the displacement must stay within 30° of it (a straight line from the switch point).
    for (hx, hz) in [(1.0, 0.0), (0.0, 1.0)] {
        let defines = [("hx", if hx > 0.5 { "1" } else { "0" }), ("hz", if hz > 0.5 { "1" } else { "0" })];
        let out = run("cdn/controllers/hybrid.cdn", &[], None, &defines, 90.0);
        let cols = columns(&out, &["time".into(), "com.x".into(), "com.z".into()]);
        let a = cols[0].iter().position(|&t| t >= 50.0).unwrap();
        let b = cols[0].len() - 1;
        let (dx, dz) = (cols[1][b] - cols[1][a], cols[2][b] - cols[2][a]);
        let along = dx * hx + dz * hz;
        let across = dz * hx - dx * hz;
        let angle = across.atan2(along).to_degrees();
        assert!(along >= 10.0, "heading ({hx}, {hz}): {along:.2} m along it in the 40 s after the switch");
        assert!(angle.abs() <= 30.0, "heading ({hx}, {hz}): path {angle:.1}° off it (dx = {dx:.2}, dz = {dz:.2} m)");
    }
}

#[test]
fn hopf_cpg_keeps_rolling_after_learning() {
    let out = run("cdn/controllers/hopf_cpg.cdn", &[], None, &[], 90.0);
    let d = displacement_after(&out.trace, 50.0).expect("rows after 50 s");
    assert!(d > 10.0, "the CPG alone moved the robot {d:.2} m in the 40 s after learning");
}

#[test]
fn awo_cpg_keeps_rolling_after_learning() {
    let out = run("cdn/controllers/awo_cpg.cdn", &[], None, &[], 90.0);
    let d = displacement_after(&out.trace, 50.0).expect("rows after 50 s");
    assert!(d > 10.0, "the AWO CPG alone moved the robot {d:.2} m in the 40 s after learning");
}
