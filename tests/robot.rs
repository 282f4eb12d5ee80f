//! Tests of the robot plant: statics against an independent energy minimisation, physical
//! laws (energy, momentum), string and motor laws, terrains and sensors, determinism, and
//! golden diagnostics of bad model files (regenerate with TENSILE_BLESS=1).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use tensile::diagnostic::render;
use tensile::physics::laws::{string_force, Motor, MotorLimits};
use tensile::physics::{load_model, Direction, ModelFile, Plant, PortId};
use tensile::source::SourceMap;

const MODEL: &str = "models/icosahedron.toml";

fn model(overrides: &[&str], terrain: Option<&str>) -> ModelFile {
    let mut map = SourceMap::new();
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match load_model(&mut map, MODEL.as_ref(), &ov, terrain) {
        Ok(m) => m,
        Err(d) => panic!("{}", render(&map, &d.0, false)),
    }
}

fn out(p: &Plant, name: &str) -> PortId {
    p.bind(name, Direction::Output).unwrap()
}

fn inp(p: &Plant, name: &str) -> PortId {
    p.bind(name, Direction::Input).unwrap()
}

/// The node table of the symmetric family with strut offset `s` (L = 1).
fn family(s: f64) -> Vec<[f64; 3]> {
    let h = 0.5;
    vec![
        [-s, -h, 0.0],
        [-s, h, 0.0],
        [s, -h, 0.0],
        [s, h, 0.0],
        [0.0, -s, -h],
        [0.0, -s, h],
        [0.0, s, -h],
        [0.0, s, h],
        [-h, 0.0, s],
        [h, 0.0, s],
        [-h, 0.0, -s],
        [h, 0.0, -s],
    ]
}

/// A zero-gravity model starting from the cables-only geometry (s = L/4), away from the
/// loaded equilibrium.
fn floating(damping: f64) -> ModelFile {
    let mut m = model(&["world.gravity=0.0"], None);
    m.nodes.positions = family(0.25);
    m.strings.damping = damping;
    m.start.clearance = 1.0;
    m
}

// ---------- independent statics: Newton on the elastic energy (nalgebra, no rapier) ----------

/// Springs (a, b, k, rest, tension_only) over points 0-11 (nodes) and 12 (payload).
fn springs(m: &ModelFile) -> Vec<(usize, usize, f64, f64, bool)> {
    let k = m.strings.k;
    let mut s: Vec<_> = (0..12).map(|i| (12, i, k, m.strings.inner_rest, true)).collect();
    s.extend(m.strings.outer.iter().map(|p| (p[0] as usize, p[1] as usize, k, m.strings.outer_rest, true)));
    // Struts as very stiff two-sided springs.
    s.extend(m.struts.pairs.iter().map(|p| (p[0] as usize, p[1] as usize, 1e9, m.struts.length, false)));
    s
}

fn energy_grad_hess(x: &DVector<f64>, sp: &[(usize, usize, f64, f64, bool)]) -> (f64, DVector<f64>, DMatrix<f64>) {
    let n = x.len();
    let (mut e, mut g, mut h) = (0.0, DVector::zeros(n), DMatrix::zeros(n, n));
    for &(a, b, k, r, tension_only) in sp {
        let d = Vector3::new(x[3 * b] - x[3 * a], x[3 * b + 1] - x[3 * a + 1], x[3 * b + 2] - x[3 * a + 2]);
        let l = d.norm();
        if tension_only && l <= r {
            continue;
        }
        let u = d / l;
        let f = k * (l - r);
        e += 0.5 * k * (l - r) * (l - r);
        let kb = u * u.transpose() * k + (Matrix3::identity() - u * u.transpose()) * (f / l);
        for i in 0..3 {
            g[3 * b + i] += f * u[i];
            g[3 * a + i] -= f * u[i];
            for j in 0..3 {
                h[(3 * b + i, 3 * b + j)] += kb[(i, j)];
                h[(3 * a + i, 3 * a + j)] += kb[(i, j)];
                h[(3 * a + i, 3 * b + j)] -= kb[(i, j)];
                h[(3 * b + i, 3 * a + j)] -= kb[(i, j)];
            }
        }
    }
    (e, g, h)
}

/// Minimises the elastic energy from the cables-only geometry; returns the string tensions.
fn static_tensions(m: &ModelFile) -> Vec<f64> {
    let sp = springs(m);
    let mut x = DVector::zeros(39);
    for (i, p) in family(0.25).iter().enumerate() {
        for j in 0..3 {
            x[3 * i + j] = p[j];
        }
    }
    for _ in 0..200 {
        let (e, g, h) = energy_grad_hess(&x, &sp);
        if g.norm() < 1e-7 {
            break;
        }
        let reg = h + DMatrix::identity(39, 39) * 1e-3;
        let dx = reg.lu().solve(&(-&g)).expect("solvable");
        let mut t = 1.0;
        while energy_grad_hess(&(&x + &dx * t), &sp).0 > e && t > 1e-8 {
            t *= 0.5;
        }
        x += dx * t;
    }
    let (_, g, _) = energy_grad_hess(&x, &sp);
    assert!(g.norm() < 1e-5, "static solve did not converge: |g| = {}", g.norm());
    sp.iter()
        .take(36)
        .map(|&(a, b, k, r, _)| {
            let d = Vector3::new(x[3 * b] - x[3 * a], x[3 * b + 1] - x[3 * a + 1], x[3 * b + 2] - x[3 * a + 2]);
            (k * (d.norm() - r)).max(0.0)
        })
        .collect()
}

#[test]
fn zero_gravity_equilibrium_matches_static_energy_minimum() {
    let m = floating(20.0);
    let reference = static_tensions(&m);
    // The reference document's values for the thesis' rest lengths.
    assert!((reference[0] - 86.5).abs() < 0.02 * 86.5, "inner {}", reference[0]);
    assert!((reference[12] - 87.4).abs() < 0.02 * 87.4, "outer {}", reference[12]);
    let mut p = Plant::new(&m).unwrap();
    for _ in 0..600 {
        p.step().unwrap();
    }
    let t = p.output(out(&p, "strings.tension")).to_vec();
    let worst = (0..36).map(|i| (t[i] - reference[i]).abs() / reference[i]).fold(0.0, f64::max);
    eprintln!(
        "equilibrium: plant inner {:.3} N outer {:.3} N, static inner {:.3} N outer {:.3} N, worst error {:.4}%",
        t[0],
        t[12],
        reference[0],
        reference[12],
        100.0 * worst
    );
    for i in 0..36 {
        let err = (t[i] - reference[i]).abs() / reference[i];
        assert!(err < 0.02, "string {i}: plant {} N, static {} N", t[i], reference[i]);
    }
    assert!(p.output(out(&p, "bodies.max_speed"))[0] < 1e-3);
}

// ---------- energy, momentum ----------

/// Kinetic + elastic energy from the output ports (isotropic strut inertia m L²/12, payload
/// ball 2/5 m r²), computed here, not by the plant.
fn total_energy(p: &Plant, m: &ModelFile) -> f64 {
    let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let (sv, sw) = (p.output(out(p, "struts.vel")), p.output(out(p, "struts.angvel")));
    let i_strut = m.struts.mass * m.struts.length.powi(2) / 12.0;
    let mut e = 0.0;
    for i in 0..6 {
        e += 0.5 * m.struts.mass * sq(&sv[3 * i..3 * i + 3]) + 0.5 * i_strut * sq(&sw[3 * i..3 * i + 3]);
    }
    let i_pay = 0.4 * m.payload.mass * m.payload.radius.powi(2);
    e += 0.5 * m.payload.mass * sq(p.output(out(p, "payload.vel")))
        + 0.5 * i_pay * sq(p.output(out(p, "payload.angvel")));
    let (l, r) = (p.output(out(p, "strings.length")), p.output(out(p, "strings.rest")));
    for i in 0..36 {
        let x = (l[i] - r[i]).max(0.0);
        e += 0.5 * m.strings.k * x * x;
    }
    e
}

#[test]
fn undamped_free_floating_energy_stays_bounded_for_60_s() {
    let m = floating(0.0);
    let floor: f64 = {
        let t = static_tensions(&m);
        t.iter().map(|f| f * f / (2.0 * m.strings.k)).sum()
    };
    let mut p = Plant::new(&m).unwrap();
    let excess0 = total_energy(&p, &m) - floor;
    assert!(excess0 > 0.5, "the start must be away from equilibrium ({excess0} J)");
    let (mut first, mut last) = (0.0f64, 0.0f64);
    for step in 0..3600 {
        p.step().unwrap();
        let x = total_energy(&p, &m) - floor;
        if step < 600 {
            first = first.max(x);
        } else if step >= 3000 {
            last = last.max(x);
        }
        assert!(x < 1.5 * excess0, "energy grew to {x} J (start {excess0} J) at step {step}");
    }
    eprintln!("energy excess: start {excess0:.4} J, max first 10 s {first:.4} J, max last 10 s {last:.4} J");
    assert!(last < 1.05 * first, "energy drifts up: {first} J -> {last} J");
}

/// Total angular momentum about the origin, Σ m r × v + I ω, from the outputs.
fn angular_momentum(p: &Plant, m: &ModelFile) -> Vector3<f64> {
    let (sp, sv, sw) =
        (p.output(out(p, "struts.pos")), p.output(out(p, "struts.vel")), p.output(out(p, "struts.angvel")));
    let i_strut = m.struts.mass * m.struts.length.powi(2) / 12.0;
    let mut l = Vector3::zeros();
    for i in 0..6 {
        let r = Vector3::from_column_slice(&sp[3 * i..3 * i + 3]);
        let v = Vector3::from_column_slice(&sv[3 * i..3 * i + 3]);
        l += r.cross(&v) * m.struts.mass + Vector3::from_column_slice(&sw[3 * i..3 * i + 3]) * i_strut;
    }
    let r = Vector3::from_column_slice(p.output(out(p, "payload.pos")));
    let v = Vector3::from_column_slice(p.output(out(p, "payload.vel")));
    let w = Vector3::from_column_slice(p.output(out(p, "payload.angvel")));
    l + r.cross(&v) * m.payload.mass + w * (0.4 * m.payload.mass * m.payload.radius.powi(2))
}

#[test]
fn payload_torque_changes_angular_momentum_by_torque_times_time() {
    // World-frame torque: dL/dt = τ exactly (the strings are internal forces).
    let mut m = floating(0.0);
    m.payload.anchor_radius = m.payload.radius;
    let mut p = Plant::new(&m).unwrap();
    p.write_input(inp(&p, "payload.torque"), &[0.0, 2.0, 0.0]).unwrap();
    let steps = 30;
    for _ in 0..steps {
        p.step().unwrap();
    }
    let l = angular_momentum(&p, &m);
    let expect = 2.0 * steps as f64 * p.dt();
    assert!((l.y - expect).abs() < 0.02 * expect, "L_y = {} expected {expect}", l.y);
    assert!(l.x.abs() < 0.02 * expect && l.z.abs() < 0.02 * expect, "L = {l:?}");
    // Body-frame torque: dL/dt = R(q) τ_body with the payload's orientation q of each step.
    let mut p = Plant::new(&m).unwrap();
    p.write_input(inp(&p, "payload.torque_body"), &[2.0, 0.0, 0.0]).unwrap();
    let q = out(&p, "payload.quat");
    let mut expect = Vector3::zeros();
    for _ in 0..steps {
        let (w, x, y, z) = {
            let v = p.output(q);
            (v[0], v[1], v[2], v[3])
        };
        let axis = Vector3::new(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y));
        expect += axis * 2.0 * p.dt();
        p.step().unwrap();
    }
    let l = angular_momentum(&p, &m);
    assert!((l - expect).norm() < 0.03 * expect.norm(), "L = {l:?}, expected {expect:?}");
}

// ---------- strings and motors ----------

#[test]
fn string_law_is_tension_only_and_clamps_damping() {
    let (k, c) = (1000.0, 50.0);
    for &(l, rest, rate) in &[(0.5, 0.53, 0.0), (0.53, 0.53, 10.0), (0.4, 0.53, -100.0), (0.4, 0.53, 100.0)] {
        assert_eq!(string_force(k, c, l, rest, rate), 0.0, "slack string l={l} rest={rest} rate={rate}");
    }
    // Taut: spring + damping, damping clamped to the spring part.
    assert!((string_force(k, c, 0.6, 0.5, 0.1) - (100.0 + 5.0)).abs() < 1e-9);
    assert!((string_force(k, c, 0.6, 0.5, -100.0) - 0.0).abs() < 1e-9);
    assert!((string_force(k, c, 0.6, 0.5, 100.0) - 200.0).abs() < 1e-9);
    for i in 0..1000 {
        let l = 0.3 + 0.0005 * i as f64;
        let rate = -50.0 + 0.1 * i as f64;
        let f = string_force(k, c, l, 0.53, rate);
        assert!(f >= 0.0 && f <= 2.0 * k * (l - 0.53).max(0.0) + 1e-12, "l={l} rate={rate} f={f}");
    }
}

#[test]
fn slack_strings_never_push() {
    // All rest lengths at the upper bound: every string is slack, so nothing may move.
    let mut m = floating(1.0);
    m.nodes.positions = family(0.1946);
    m.strings.inner_rest = 0.8;
    m.strings.outer_rest = 0.8;
    let mut p = Plant::new(&m).unwrap();
    let n0 = p.output(out(&p, "nodes.pos")).to_vec();
    for _ in 0..120 {
        p.step().unwrap();
        assert!(p.output(out(&p, "strings.tension")).iter().all(|&t| t == 0.0));
    }
    let n1 = p.output(out(&p, "nodes.pos"));
    let moved = n0.iter().zip(n1).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(moved < 1e-6, "slack strings moved the nodes by {moved} m");
    // One string slackened on the loaded robot: zero tension although taut ones pull.
    let m = model(&["world.gravity=0.0", "start.clearance=1.0", "motors.max_rest=1.2"], None);
    let mut p = Plant::new(&m).unwrap();
    let target = inp(&p, "strings.target");
    let mut t = p.input(target).to_vec();
    t[20] = 1.2;
    p.write_input(target, &t).unwrap();
    for _ in 0..300 {
        p.step().unwrap();
    }
    let (len, rest, ten) = (
        p.output(out(&p, "strings.length"))[20],
        p.output(out(&p, "strings.rest"))[20],
        p.output(out(&p, "strings.tension")),
    );
    assert!(len < rest, "string 20 should be slack: length {len}, rest {rest}");
    assert_eq!(ten[20], 0.0);
    assert!(ten[12] > 10.0);
}

#[test]
fn motor_law_respects_limits_at_every_substep() {
    let lim = MotorLimits { max_velocity: 0.2, max_acceleration: 2.0, min_rest: 0.2, max_rest: 0.8 };
    let h = 1.0 / 240.0;
    let mut m = Motor { rest: 0.5, velocity: 0.0 };
    let targets = [0.7, 0.1, 0.45, 0.9, 0.3, 0.31, 0.6];
    for (j, &target) in targets.iter().enumerate() {
        for _ in 0..(240 * 4) {
            let (r0, v0) = (m.rest, m.velocity);
            m.step(target, &lim, h);
            assert!(m.velocity.abs() <= lim.max_velocity + 1e-12);
            assert!((m.velocity - v0).abs() <= lim.max_acceleration * h * (1.0 + 1e-9) + 1e-12 || m.velocity == 0.0);
            assert!((m.rest - r0 - m.velocity * h).abs() < 1e-12 || m.rest == lim.min_rest || m.rest == lim.max_rest);
            assert!(m.rest >= lim.min_rest && m.rest <= lim.max_rest);
        }
        // 4 s is enough for any move within the bounds (0.6 m at 0.2 m/s plus braking).
        let want = target.clamp(lim.min_rest, lim.max_rest);
        assert!((m.rest - want).abs() < 1e-4, "target {j}: rest {} want {want}", m.rest);
    }
}

#[test]
fn plant_motors_respect_velocity_acceleration_and_bounds() {
    let m = model(&["strings.damping=20", "struts.angular_damping=2"], None);
    let mut p = Plant::new(&m).unwrap();
    let (target, rest) = (inp(&p, "outer.target"), out(&p, "strings.rest"));
    let (vmax, amax, dt) = (m.motors.max_velocity, m.motors.max_acceleration, p.dt());
    let mut hist: Vec<Vec<f64>> = vec![p.output(rest).to_vec()];
    for (phase, value) in [0.1, 0.65, 0.5].iter().enumerate() {
        p.write_input(target, &[*value; 24]).unwrap();
        for _ in 0..180 {
            p.step().unwrap();
            hist.push(p.output(rest).to_vec());
        }
        let want = value.clamp(m.motors.min_rest, m.motors.max_rest);
        assert!((hist.last().unwrap()[12] - want).abs() < 1e-3, "phase {phase}: {:?}", hist.last().unwrap()[12]);
    }
    for w in hist.windows(3) {
        for (i, ((&r0, &r1), &r2)) in w[0].iter().zip(&w[1]).zip(&w[2]).enumerate() {
            let v = (r2 - r1) / dt;
            let a = (r2 - 2.0 * r1 + r0) / (dt * dt);
            assert!(v.abs() <= vmax * (1.0 + 1e-6) + 1e-9, "string {i}: speed {v}");
            assert!(a.abs() <= amax * (1.0 + 1e-6) + 1e-6, "string {i}: acceleration {a}");
            assert!(r2 >= m.motors.min_rest && r2 <= m.motors.max_rest);
        }
    }
    // Inner strings were not commanded: they kept their rest length.
    assert!(hist.iter().all(|r| r[0] == m.strings.inner_rest));
}

#[test]
fn impedance_mode_holds_the_impedance_tension() {
    let mut m = floating(20.0);
    m.nodes.positions = family(0.1946);
    m.motors.mode = tensile::physics::model_file::MotorMode::Impedance;
    let mut p = Plant::new(&m).unwrap();
    for name in ["impedance.t0", "impedance.stiffness", "impedance.viscosity", "impedance.v0"] {
        inp(&p, name);
    }
    let target = inp(&p, "strings.target");
    p.write_input(target, &vec![0.55; 36]).unwrap();
    for _ in 0..600 {
        p.step().unwrap();
    }
    let im = &m.motors.impedance;
    let (l, t) = (p.output(out(&p, "strings.length")).to_vec(), p.output(out(&p, "strings.tension")).to_vec());
    for i in 0..36 {
        // At rest: T = T0 + K (l - l_ctrl), tension rising with length (NTRT sign).
        let want = (im.t0 + im.stiffness * (l[i] - 0.55)).clamp(0.0, im.max_tension);
        assert!((t[i] - want).abs() < 0.02 * want + 0.5, "string {i}: tension {} want {want} (l = {})", t[i], l[i]);
    }
}

// ---------- ground, terrains, sensors ----------

/// Runs `secs` seconds, calling `f` after every step.
fn run(p: &mut Plant, secs: f64, mut f: impl FnMut(&Plant)) {
    for _ in 0..(secs / p.dt()).round() as usize {
        p.step().unwrap();
        f(p);
    }
}

#[test]
fn passive_drop_on_flat_ground_settles() {
    // The annex' damping (c = 1, no body damping) leaves a slow rocking mode (see the model
    // file); with c = 20 N·s/m and strut angular damping 2 /s the robot must come to rest.
    let m = model(&["strings.damping=20", "struts.angular_damping=2"], None);
    let mut p = Plant::new(&m).unwrap();
    let speed = out(&p, "bodies.max_speed");
    let mut late: f64 = 0.0;
    let mut settled_at = None;
    run(&mut p, 10.0, |p| {
        let v = p.output(speed)[0];
        if v >= 1e-3 {
            settled_at = None;
        } else if settled_at.is_none() {
            settled_at = Some(p.time());
        }
        if p.time() > 8.0 {
            late = late.max(v);
        }
    });
    eprintln!("settling: below 1 mm/s from t = {settled_at:?} s, max speed over 8-10 s {late:.2e} m/s");
    assert!(late < 1e-3, "still moving at {late} m/s");
    // At rest on closed face 0 with its three nodes touching (ray reads about the cap radius).
    assert_eq!(p.output(out(&p, "contact.face"))[0], 0.0);
    assert_eq!(p.output(out(&p, "contact.closed"))[0], 1.0);
    let h = p.output(out(&p, "nodes.height"));
    for n in [0, 4, 10] {
        assert!((h[n] - m.struts.radius).abs() < 2e-3, "node {n} height {}", h[n]);
    }
}

#[test]
fn annex_damping_keeps_the_drop_bounded_and_in_place() {
    let m = model(&[], None);
    let mut p = Plant::new(&m).unwrap();
    let (speed, com) = (out(&p, "bodies.max_speed"), out(&p, "com.pos"));
    let c0 = p.output(com).to_vec();
    let mut late: f64 = 0.0;
    run(&mut p, 10.0, |p| {
        if p.time() > 8.0 {
            late = late.max(p.output(speed)[0]);
        }
    });
    let c1 = p.output(com);
    let moved = ((c1[0] - c0[0]).powi(2) + (c1[2] - c0[2]).powi(2)).sqrt();
    eprintln!("annex damping: max speed over 8-10 s {late:.2e} m/s, com moved {moved:.4} m");
    assert!(late < 0.2 && moved < 0.05, "late speed {late}, moved {moved}");
}

#[test]
fn robot_at_rest_on_the_8_degree_slope_does_not_creep() {
    let m = model(&[], Some("slope:8"));
    let mut p = Plant::new(&m).unwrap();
    let com = out(&p, "com.pos");
    let c0 = p.output(com).to_vec();
    let mut c2 = c0.clone();
    run(&mut p, 12.0, |p| {
        if (p.time() - 2.0).abs() < 1e-9 {
            c2 = p.output(com).to_vec();
        }
    });
    let c12 = p.output(com);
    let d = |a: &[f64], b: &[f64]| ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    eprintln!("slope 8°: com moved {:.4} m in 12 s, {:.4} m between 2 s and 12 s", d(&c0, c12), d(&c2, c12));
    assert!(d(&c0, c12) < 0.06, "moved {} m", d(&c0, c12));
    assert!(d(&c2, c12) < 0.03, "crept {} m in 10 s", d(&c2, c12));
    // Rays are vertical: a node touching the incline reads r / cos(8°).
    let h = p.output(out(&p, "nodes.height"));
    let lowest = h.iter().cloned().fold(f64::INFINITY, f64::min);
    let want = m.struts.radius / 8f64.to_radians().cos();
    assert!((lowest - want).abs() < 2e-3, "lowest node height {lowest}, want {want}");
}

/// Compares every node's ray height with `y - ground(x, z)` for `secs` of passive motion.
fn check_rays(m: &ModelFile, ground: impl Fn(f64, f64) -> f64, secs: f64, tol: f64) {
    let mut p = Plant::new(m).unwrap();
    let (pos, h) = (out(&p, "nodes.pos"), out(&p, "nodes.height"));
    let mut worst: f64 = 0.0;
    let mut spread = (f64::INFINITY, f64::NEG_INFINITY);
    run(&mut p, secs, |p| {
        let (x, hh) = (p.output(pos), p.output(h));
        for n in 0..12 {
            let g = ground(x[3 * n], x[3 * n + 2]);
            spread = (spread.0.min(g), spread.1.max(g));
            worst = worst.max((hh[n] - (x[3 * n + 1] - g)).abs());
        }
    });
    eprintln!("rays: worst |height - (y - ground)| = {worst:.2e} m over ground heights {spread:.3?}");
    assert!(worst < tol, "ray heights differ from the terrain by {worst} m");
    assert!(spread.1 - spread.0 > 0.02, "the nodes saw no relief: {spread:?}");
}

#[test]
fn ray_heights_match_the_bump_function() {
    let m = model(&["terrain.cell=0.05", "terrain.size=20", "start.position=[0.6, 0.3]"], Some("bumps:0.1:2.5"));
    let k = 2.0 * std::f64::consts::PI / 2.5;
    check_rays(&m, |x, z| 0.1 * (k * x).sin() * (k * z).cos(), 3.0, 2e-3);
}

#[test]
fn ray_heights_match_the_random_terrain_and_slope() {
    let m = model(&["terrain.cell=0.05", "terrain.size=20"], Some("random:7:0.08:1.0+slope:5"));
    let t = tensile::physics::terrain::Terrain::new(&m.terrain, m.start.position);
    check_rays(&m, |x, z| t.height(x, z), 3.0, 2e-3);
    // The random relief itself: bounded by its amplitude, seed-dependent, not constant.
    let (a, b) = (model(&[], Some("random:7")), model(&[], Some("random:8")));
    let (ta, tb) = (
        tensile::physics::terrain::Terrain::new(&a.terrain, [0.0; 2]),
        tensile::physics::terrain::Terrain::new(&b.terrain, [0.0; 2]),
    );
    let samples: Vec<(f64, f64)> = (0..400)
        .map(|i| (ta.height(i as f64 * 0.37, i as f64 * 0.11), tb.height(i as f64 * 0.37, i as f64 * 0.11)))
        .collect();
    assert!(samples.iter().all(|s| s.0.abs() <= 0.05 && s.1.abs() <= 0.05));
    assert!(samples.iter().any(|s| s.0 != s.1));
    assert!(samples.iter().map(|s| s.0).fold(f64::NEG_INFINITY, f64::max) > 0.02);
}

#[test]
fn box_obstacles_are_seen_by_the_rays() {
    let mut m = model(&[], None);
    m.terrain.boxes.push(tensile::physics::model_file::BoxObstacle {
        center: [0.0, -0.5, 0.0],
        half_extents: [5.0, 0.6, 5.0],
        yaw_deg: 30.0,
    });
    let p = Plant::new(&m).unwrap();
    // The robot was placed on the flat ground (y = 0) but the box top is at 0.1 m, so the
    // lowest node (0.03 m above y = 0) is inside the box: its solid ray reads 0.
    let h = p.output(out(&p, "nodes.height"));
    assert!(h.iter().cloned().fold(f64::INFINITY, f64::min) < 1e-6);
    assert!(p.output(out(&p, "payload.height"))[0] < 0.5);
}

#[test]
fn contact_face_and_heading_velocity() {
    let m = model(&["start.pose=symmetric"], None);
    let p = Plant::new(&m).unwrap();
    // The symmetric pose rests on edge 0-2 (y = -0.5): an open face containing nodes 0 and 2.
    let f = p.output(out(&p, "contact.nodes")).to_vec();
    assert!(p.output(out(&p, "contact.face"))[0] >= 8.0 && f.contains(&0.0) && f.contains(&2.0), "{f:?}");
    assert_eq!(p.output(out(&p, "contact.closed"))[0], 0.0);
    // Eq. 6.1 on a robot rolling down a slope, heading (0.6, 0, 0.8).
    let m = model(&[], Some("slope:25"));
    let mut p = Plant::new(&m).unwrap();
    p.write_input(inp(&p, "heading"), &[3.0, 0.0, 4.0]).unwrap();
    let (com, hv) = (out(&p, "com.pos"), out(&p, "com.heading_vel"));
    let mut prev = p.output(com).to_vec();
    let mut fastest: f64 = 0.0;
    run(&mut p, 2.0, |p| {
        let c = p.output(com);
        let want = (0.6 * (c[0] - prev[0]) + 0.8 * (c[2] - prev[2])) / p.dt();
        assert!((p.output(hv)[0] - want).abs() < 1e-9);
        fastest = fastest.max(want.abs());
        prev = c.to_vec();
    });
    assert!(fastest > 0.05, "the robot should roll down a 25° slope");
}

// ---------- determinism, ports, command line ----------

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

fn trace_hash(terrain: &str) -> u64 {
    let mut p = Plant::new(&model(&[], Some(terrain))).unwrap();
    let (trace, _) = tensile::sim::run_passive(&mut p, 3.0).unwrap();
    fnv(&trace.to_csv())
}

#[test]
fn two_runs_give_bit_identical_traces() {
    let a = trace_hash("random:3");
    assert_eq!(a, trace_hash("random:3"));
    assert_ne!(a, trace_hash("random:4"), "a different seed must change the trace");
}

#[test]
fn ports_are_unique_named_and_cover_the_trace() {
    let m = model(&[], None);
    let p = Plant::new(&m).unwrap();
    let ports = p.ports();
    for (i, a) in ports.iter().enumerate() {
        assert!(ports[..i].iter().all(|b| b.name != a.name || b.dir != a.dir), "duplicate port {}", a.name);
        assert!(!a.meaning.is_empty() && !a.unit.is_empty());
        assert_eq!(a.columns.len(), a.len(), "{}", a.name);
    }
    for name in [
        "time",
        "nodes.pos",
        "nodes.height",
        "strings.length",
        "strings.rest",
        "strings.tension",
        "strings.dir",
        "strings.height",
        "payload.pos",
        "payload.vel",
        "payload.quat",
        "payload.angvel",
        "com.pos",
        "com.vel",
        "com.heading_vel",
        "contact.face",
        "inner.dir",
        "outer.height",
    ] {
        out(&p, name);
    }
    for name in ["strings.target", "inner.target", "outer.target", "payload.torque", "payload.torque_body", "heading"] {
        inp(&p, name);
    }
    assert_eq!(p.port_table().info("nodes.pos").map(|i| (i.rows, i.cols)), Some((12, 3)));
    assert!(p.bind("impedance.t0", Direction::Input).is_err(), "impedance ports only in impedance mode");
    let cols = tensile::sim::trace_columns(&p);
    assert_eq!(cols.len(), p.outputs().len());
    assert_eq!(cols[0], "time");
    for c in ["com.x", "string12.tension", "node3.height", "string0.dir.x", "payload.qw"] {
        assert!(cols.iter().any(|x| x == c), "missing column {c}");
    }
    // Views alias the same values.
    let (all, inner) = (p.output(out(&p, "strings.dir")), p.output(out(&p, "inner.dir")));
    assert_eq!(&all[..36], inner);
    let e = p.bind("strings.tensoin", Direction::Output).unwrap_err().to_string();
    assert!(e.contains("strings.tension"), "{e}");
    let mut p = p;
    let id = inp(&p, "payload.torque");
    assert!(p.write_input(id, &[1.0]).is_err());
    assert!(p.write_input(out(&p, "time"), &[1.0]).is_err());
}

#[test]
fn a_passive_session_records_every_output_port_and_writes_its_folder() {
    use tensile::session::{Manifest, OutputDir, Session, SimSpec};
    let dir = std::env::temp_dir().join(format!("tensile-robot-{}", std::process::id()));
    let spec = |terrain: &str| SimSpec {
        model: MODEL.into(),
        terrain: Some(terrain.into()),
        duration: 0.5,
        params: vec!["strings.k=900".into()],
        seed: Some(3),
        ..SimSpec::passive()
    };
    let mut s = Session::new(&spec("bumps")).unwrap();
    s.run();
    let info = Manifest::of(&s.run_info(), vec!["test".into()]).unwrap();
    let scene = tensile::sim::scene::scene(s.model(), &s.title(), [0.0; 4]);
    let out = s.finish();
    assert!(out.failure.is_none());
    let folder = OutputDir::new(&dir).unwrap();
    folder.write_run(&out, &info, &scene, None, &[]).unwrap();
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("time,node0.x,"), "{}", &lines[0][..40]);
    // 0.5 s at 1/60 s: 30 steps, 31 rows.
    assert_eq!(lines.len(), 1 + 31);
    assert_eq!(out.trace.rows(), 31);
    assert_eq!(info.params.model, ["strings.k=900"]);
    // A bad terrain is refused before anything runs, with a coded diagnostic.
    let e = Session::new(&spec("hills")).err().expect("hills is no terrain");
    assert!(e.diagnostics.iter().any(|d| d.code == "E508"), "{}", e.render(false));
    let _ = std::fs::remove_dir_all(&dir);
    let listing = tensile::physics::layout::listing(&model(&["motors.mode=impedance"], None));
    assert!(listing.contains("impedance.stiffness") && listing.contains("12x3"), "{listing}");
}

#[test]
fn quick_plant_benchmark_reports_both_terrains() {
    // A smoke run only: the numbers are not checked (speed is measured by `tensile bench`).
    let r = crate::common::stdout(&crate::common::tensile(&["bench", "plant", "--quick"]));
    for word in ["flat", "random", "ratio", "real time"] {
        assert!(r.contains(word), "{r}");
    }
    assert!(!r.contains("NaN"), "{r}");
}

#[test]
fn replaying_a_controllers_commands_reproduces_its_run_bit_for_bit() {
    // The coupled benchmark's baseline: the plant fed the commands the reactive and Hopf controllers
    // sent must end in exactly the coupled run's state (its times are not checked here).
    let r = crate::common::stdout(&crate::common::tensile(&["bench", "sim", "--quick"]));
    assert_eq!(r.matches("bit-identical to the coupled run").count(), 2, "{r}");
    assert!(r.contains("ratio coupled/replay") && !r.contains("NaN"), "{r}");
}

// ---------- golden diagnostics of bad model files ----------

/// Renders the diagnostics of `tests/ui_model/NAME.toml`, or of `NAME.args` (a model path
/// then `-p`/`--terrain` arguments, one per line).
fn ui_render(path: &std::path::Path) -> String {
    let mut map = SourceMap::new();
    let text = std::fs::read_to_string(path).unwrap();
    let r = if path.extension().is_some_and(|e| e == "args") {
        let lines: Vec<&str> = text.lines().collect();
        let (mut params, mut terrain) = (Vec::new(), None);
        for pair in lines[1..].chunks(2) {
            match pair[0] {
                "-p" => params.push(pair[1].to_string()),
                "--terrain" => terrain = Some(pair[1]),
                other => panic!("unknown argument {other}"),
            }
        }
        load_model(&mut map, lines[0].as_ref(), &params, terrain)
    } else {
        load_model(&mut map, path, &[], None)
    };
    match r {
        Ok(_) => "(no error)\n".to_string(),
        Err(d) => render(&map, &d.0, false),
    }
}

#[test]
fn bad_model_files_give_golden_diagnostics() {
    let bless = std::env::var("TENSILE_BLESS").is_ok_and(|v| v == "1");
    let mut cases: Vec<_> = std::fs::read_dir("tests/ui_model")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "args"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 10);
    let mut failed = Vec::new();
    for case in &cases {
        // Paths relative to the crate root, as the user would type them.
        let rel = case.strip_prefix(std::env::current_dir().unwrap()).unwrap_or(case);
        let got = ui_render(rel);
        assert!(got.contains("] Error:"), "{} gave no error:\n{got}", rel.display());
        let golden = case.with_extension("stderr");
        crate::common::compare_golden(&golden, &got, bless, rel, &mut failed);
    }
    crate::common::assert_goldens_match(&failed);
}

// ---------- bad input never panics ----------

mod never_panics {
    use super::*;
    use proptest::prelude::*;

    const KEYS: &[&str] = &[
        "strings.k",
        "strings.damping",
        "struts.mass",
        "struts.length",
        "payload.radius",
        "payload.anchor_radius",
        "world.substeps",
        "world.controller_dt",
        "motors.min_rest",
        "motors.max_velocity",
        "terrain.cell",
        "terrain.slope_deg",
        "start.clearance",
        "nodes.positions[3][1]",
        "strings.outer[2][0]",
        "struts.pairs[1]",
        "world.heading",
        "start.pose",
        "nope.key",
    ];
    const VALUES: &[&str] =
        &["0", "-1", "1e300", "nan", "inf", "3", "0.7", "[1, 2]", "\"x\"", "true", "[]", "12", "symmetric", "1e-9"];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        #[test]
        fn random_overrides_give_a_result_not_a_panic(picks in proptest::collection::vec((0..KEYS.len(), 0..VALUES.len()), 1..4)) {
            let ov: Vec<String> = picks.iter().map(|&(k, v)| format!("{}={}", KEYS[k], VALUES[v])).collect();
            let mut map = SourceMap::new();
            if let Ok(m) = load_model(&mut map, MODEL.as_ref(), &ov, None) {
                let mut p = Plant::new(&m).unwrap();
                for _ in 0..3 {
                    if p.step().is_err() {
                        break;
                    }
                }
            }
        }

        #[test]
        fn mangled_model_lines_give_a_result_not_a_panic(line in 0usize..200, junk in "[a-z_=\\[\\]0-9. \"-]{0,12}") {
            let text = std::fs::read_to_string(MODEL).unwrap();
            let mut lines: Vec<&str> = text.lines().collect();
            let i = line % lines.len();
            lines[i] = &junk;
            let mut map = SourceMap::new();
            let r = tensile::physics::load_model_str(&mut map, "mangled.toml", lines.join("\n"), &[], None);
            if let Err(d) = r {
                prop_assert!(!render(&map, &d.0, false).is_empty());
            }
        }
    }
}
