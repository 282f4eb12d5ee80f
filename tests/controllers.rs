//! Controllers driving the robot: behaviour on longer runs (release mode), determinism, the
//! order of reads and writes, coupled goldens and binding errors.

use nalgebra::{Matrix3, Rotation3, Vector3};
use std::path::Path;
use tensile::model::LoadOptions;
use tensile::session::{Outcome, Session, SimSpec};
use tensile::sim::summary::displacement_after;
use tensile::source::SourceMap;

/// The motor limits of the experiments (RESULTS.md).
const FAST: &[&str] = &["motors.max_velocity=0.5", "motors.max_acceleration=5"];

fn model(params: &[&str], terrain: Option<&str>) -> tensile::physics::ModelFile {
    let mut map = SourceMap::new();
    let p: Vec<String> = params.iter().map(|s| s.to_string()).collect();
    tensile::physics::load_model(&mut map, Path::new("models/icosahedron.toml"), &p, terrain).expect("model loads")
}

const HOPF: &str = "cdn/controllers/hopf_cpg.cdn";

/// The spec's controller, loaded with its defines.
fn controller(spec: &SimSpec) -> std::sync::Arc<tensile::session::Controller> {
    let path = spec.controller.as_deref().expect("a controller");
    std::sync::Arc::new(tensile::session::Controller::load(path, &spec.defines, &[]).expect("loads"))
}

fn run(controller: &str, params: &[&str], terrain: Option<&str>, defines: &[(&str, &str)], seconds: f64) -> Outcome {
    let spec = SimSpec {
        defines: defines.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect(),
        params: params.iter().map(|s| s.to_string()).collect(),
        terrain: terrain.map(str::to_string),
        duration: seconds,
        ..SimSpec::controller(controller)
    };
    let mut session = Session::new(&spec).unwrap_or_else(|f| panic!("{controller}: {}", f.render(false)));
    session.run();
    let out = session.finish();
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
    assert_eq!(a.trace.to_csv(), b.trace.to_csv());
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
    let text = String::from_utf8(out.trace.to_csv()).unwrap();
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

/// The binding diagnostics of a controller against the default plant, rendered.
fn bind_diagnostics(path: &Path) -> String {
    let mut map = SourceMap::new();
    let net = tensile::model::load_file(&mut map, path, &LoadOptions::default()).expect("the network loads");
    let plant = tensile::physics::Plant::new(&model(&[], None)).expect("plant");
    match tensile::sim::couple::Coupled::new(net, plant, 1) {
        Err(tensile::sim::couple::SimError::Bind(ds)) => tensile::diagnostic::render(&map, &ds, false),
        Err(e) => panic!("{}: not a binding error: {e}", path.display()),
        Ok(_) => panic!("{}: binds", path.display()),
    }
}

#[test]
fn binding_errors_match_their_golden_diagnostics() {
    // tests/ui_bind/*.cdn: each names both sides (the variable and the port) with a code; the
    // rendered text must equal its .stderr (TENSILE_BLESS=1 regenerates; review by eye).
    let bless = std::env::var_os("TENSILE_BLESS").is_some();
    let mut files: Vec<_> = std::fs::read_dir("tests/ui_bind").unwrap().map(|e| e.unwrap().path()).collect();
    files.retain(|p| p.extension().is_some_and(|x| x == "cdn"));
    files.sort();
    assert!(files.len() >= 6, "the binding corpus has {} files", files.len());
    let mut failed = Vec::new();
    for f in &files {
        let text = bind_diagnostics(f);
        for code in text.lines().filter_map(|l| l.strip_prefix('[')).map(|l| &l[..4]) {
            assert!(["E601", "E602", "E603", "E604"].contains(&code), "{}: {code}", f.display());
        }
        crate::common::compare_golden(&f.with_extension("stderr"), &text, bless, f, &mut failed);
    }
    crate::common::assert_goldens_match(&failed);
}

#[test]
fn a_binding_error_stops_sim_with_exit_code_one() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(["sim", "tests/ui_bind/unknown_port.cdn", "--duration", "0.1", "-o"])
        .arg(Path::new(env!("CARGO_TARGET_TMPDIR")).join("ctl_bind"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("E601") && err.contains("robot.strings.tension"), "{err}");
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
    let text = String::from_utf8(out.trace.to_csv()).unwrap();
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

/// The node positions of every row (12 x 3 per row) and the centre of mass (x, z).
fn body_frames(out: &Outcome) -> (Vec<f64>, Vec<Vec<Vector3<f64>>>, Vec<[f64; 2]>) {
    let mut names = vec!["time".to_string(), "com.x".into(), "com.z".into()];
    names.extend((0..12).flat_map(|k| ["x", "y", "z"].map(|a| format!("node{k}.{a}"))));
    let c = columns(out, &names);
    let rows = c[0].len();
    let nodes = (0..rows)
        .map(|r| (0..12).map(|k| Vector3::new(c[3 + 3 * k][r], c[4 + 3 * k][r], c[5 + 3 * k][r])).collect())
        .collect();
    let com = (0..rows).map(|r| [c[1][r], c[2][r]]).collect();
    (c[0].clone(), nodes, com)
}

/// The rotation (axis times angle, rad) that best carries the point set `p` onto `q`
/// (Kabsch: least squares over the centred points).
fn rotation_between(p: &[Vector3<f64>], q: &[Vector3<f64>]) -> Vector3<f64> {
    let (cp, cq) = (p.iter().sum::<Vector3<f64>>() / 12.0, q.iter().sum::<Vector3<f64>>() / 12.0);
    let h: Matrix3<f64> = p.iter().zip(q).map(|(a, b)| (a - cp) * (b - cq).transpose()).sum();
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let d = (vt.transpose() * u.transpose()).determinant().signum();
    let r = vt.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    Rotation3::from_matrix_unchecked(r).scaled_axis()
}

/// The rolling gait's pulsation (rad/s) over [from, to], measured from the motion alone. Every
/// string's reactive command is a function of the body's orientation, so one revolution of
/// the rolling body is one period of every command: the gait's pulsation is the rolling rate,
/// the body's rotation (from the 12 node positions, frame to frame) about the horizontal axis
/// across the direction of travel, summed over the frames in which the robot rolls and
/// divided by their time (a stall pauses the gait; it is not a slower gait). The direction of
/// travel is the centre of mass' displacement over `smooth` s around each frame: about one
/// gait cycle, since the path zig-zags once per cycle (for +x its direction wiggles by 36°
/// rms with peaks at 1.5 and 2.0 rad/s). The robot rolls when that displacement is at least
/// 0.2 m/s. Returns the pulsation and the share of the time rolled.
fn rolling_pulsation(out: &Outcome, from: f64, to: f64, smooth: f64) -> (f64, f64) {
    let (t, nodes, com) = body_frames(out);
    let dt = t[1] - t[0];
    let half = (smooth / 2.0 / dt).round() as usize;
    let (a, b) = (t.iter().position(|&x| x >= from).unwrap(), t.iter().position(|&x| x >= to).unwrap());
    let (mut angle, mut rolling) = (0.0, 0.0);
    for r in a..b {
        let (i, j) = (r.saturating_sub(half), (r + half).min(t.len() - 1));
        let travel = Vector3::new(com[j][0] - com[i][0], 0.0, com[j][1] - com[i][1]);
        if travel.norm() >= 0.2 * (t[j] - t[i]) {
            angle += rotation_between(&nodes[r], &nodes[r + 1]).dot(&Vector3::y().cross(&travel.normalize()));
            rolling += dt;
        }
    }
    (angle / rolling.max(dt), rolling / (t[b] - t[a]))
}

#[test]
fn hopf_learning_finds_the_rolling_frequency_for_every_heading() {
    // Issue 5: the learning phase (reactive drive, 50 s) brings every ω within 10 % of the
    // rolling gait's frequency. The gait is measured from the motion over 20-50 s (the thesis:
    // regular rolling after about 20 s). Eight headings, 45° apart.
    let monitor = vec!["cpg.ω̄".to_string()];
    let learned: Vec<String> = (0..36).map(|i| format!("cpg.ω̄[{i},0]")).collect();
    // A ninth run starts ω at 3 rad/s instead of 1.5 (+x), far above every gait measured.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut report = Vec::new();
    for k in 0..9 {
        let (hx, hz) = match k % 2 {
            _ if k == 8 => (1.0, 0.0),
            0 => ([1.0, 0.0, -1.0, 0.0][k / 2], [0.0, 1.0, 0.0, -1.0][k / 2]),
            _ => ([s, -s, -s, s][k / 2], [s, s, -s, -s][k / 2]),
        };
        let mut defines = vec![("hx".to_string(), hx.to_string()), ("hz".to_string(), hz.to_string())];
        let init = if k == 8 { "3" } else { "1.5" };
        defines.push(("ω_init".to_string(), init.to_string()));
        let spec = SimSpec { defines, duration: 50.0, monitor: monitor.clone(), ..SimSpec::controller(HOPF) };
        let mut session = Session::with_controller(&spec, &controller(&spec)).expect("starts");
        session.run();
        let out = session.finish();
        assert!(out.failure.is_none());
        let (gait, share) = rolling_pulsation(&out, 20.0, 50.0, 3.0);
        let omega: Vec<f64> = columns(&out, &learned).iter().map(|w| *w.last().unwrap()).collect();
        let worst = omega.iter().map(|w| w / gait - 1.0).max_by(|a, b| a.abs().total_cmp(&b.abs())).unwrap();
        report.push(format!(
            "({hx:+.2}, {hz:+.2}), ω(0) = {init}: gait {gait:.3} rad/s (rolling {:.0} % of 20-50 s), ω {:.3}-{:.3}, worst {:+.1} %",
            100.0 * share,
            omega.iter().copied().fold(f64::INFINITY, f64::min),
            omega.iter().copied().fold(0.0, f64::max),
            100.0 * worst
        ));
        assert!(gait > 1.0, "{}", report.join("\n"));
        assert!(worst.abs() <= 0.10, "{}", report.join("\n"));
    }
    println!("{}", report.join("\n"));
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

#[test]
fn a_controller_compiled_once_reruns_bit_identical_to_a_fresh_load() {
    // One loaded controller on two terrains: the second run reuses the program compiled for the
    // first, with its own `| in` start values (node heights differ on a slope). Each must equal
    // a run that loads and compiles the controller afresh (whose output the coupled goldens,
    // recorded before programs were reused, pin down).
    let spec = |terrain: &str| SimSpec { terrain: Some(terrain.into()), duration: 1.0, ..SimSpec::controller(HOPF) };
    let shared = controller(&spec("flat"));
    for terrain in ["flat", "slope:8", "bumps"] {
        let mut reused = Session::with_controller(&spec(terrain), &shared).unwrap();
        reused.run();
        let mut fresh = Session::new(&spec(terrain)).unwrap();
        fresh.run();
        let (a, b) = (reused.finish().trace, fresh.finish().trace);
        assert_eq!(a.rows(), 61);
        assert!(a.to_csv() == b.to_csv(), "{terrain}: the reused program differs from a fresh compile");
    }
    let first = |t: &str| {
        let s = Session::with_controller(&spec(t), &shared).unwrap();
        s.value("node0.y").unwrap()
    };
    assert_ne!(first("flat"), first("slope:8"), "the terrains start the robot differently");
}

#[test]
fn sessions_move_between_threads_and_refuse_overrides_they_would_not_apply() {
    fn send<T: Send>(_: &T) {}
    let spec = SimSpec { duration: 0.1, ..SimSpec::controller("cdn/controllers/reactive.cdn") };
    let shared = controller(&spec);
    // A study runs sessions on worker threads: a session and the shared controller are Send.
    let handle = {
        let (spec, shared) = (spec.clone(), shared.clone());
        std::thread::spawn(move || {
            let mut s = Session::with_controller(&spec, &shared).unwrap();
            send(&s);
            s.run();
            assert!(s.is_done());
            s.finish().trace.rows()
        })
    };
    assert_eq!(handle.join().unwrap(), 7, "0.1 s at 1/60 s: 6 steps, 7 rows");
    // Overrides the controller was not loaded with are an error, not silently dropped.
    let other = SimSpec { params: vec!["reactive.w=4".into()], ..spec.clone() };
    let e = Session::with_controller(&other, &shared).err().expect("refused");
    assert_eq!(e.diagnostics[0].code, "E714");
    let other = SimSpec { defines: vec![("hx".into(), "0".into())], ..spec.clone() };
    assert!(Session::with_controller(&other, &shared).is_err());
    // A host write between steps: a parameter keeps the value it is given.
    let mut s = Session::with_controller(&spec, &shared).unwrap();
    assert!(s.set_value("reactive.w", 4.0));
    s.step().unwrap();
    assert_eq!(s.value("reactive.w"), Some(4.0));
    assert!(!s.set_value("reactive.nothing", 1.0));
}

#[test]
fn the_sine_controller_commands_its_formula() {
    // cdn/controllers/sine.cdn: ℓ_i = ℓ̄_i + A sin(ω t + φ_i), defaults ℓ̄ = 0.45 (inner 0-11),
    // 0.53 (outer 12-35), A = 0.1, ω = 3, φ = 0; the golden's commands against that by hand.
    let mut rd = csv::Reader::from_path("cdn/controllers/sine.golden.csv").unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let time = h.iter().position(|c| c == "time").unwrap();
    let mut rows = 0;
    for r in rd.records() {
        let r = r.unwrap();
        let t: f64 = r[time].parse().unwrap();
        for i in 0..36 {
            let c = h.iter().position(|c| *c == format!("robot.strings.target[{i},0]")).unwrap();
            let want = if i < 12 { 0.45 } else { 0.53 } + 0.1 * (3.0 * t).sin();
            let got: f64 = r[c].parse().unwrap();
            assert!((got - want).abs() < 1e-12, "t = {t}, string {i}: {got} against {want}");
        }
        rows += 1;
    }
    assert_eq!(rows, 61);
}
