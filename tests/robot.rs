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
        [-s, -h, 0.0], [-s, h, 0.0], [s, -h, 0.0], [s, h, 0.0],
        [0.0, -s, -h], [0.0, -s, h], [0.0, s, -h], [0.0, s, h],
        [-h, 0.0, s], [h, 0.0, s], [-h, 0.0, -s], [h, 0.0, -s],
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
    sp.iter().take(36).map(|&(a, b, k, r, _)| {
        let d = Vector3::new(x[3 * b] - x[3 * a], x[3 * b + 1] - x[3 * a + 1], x[3 * b + 2] - x[3 * a + 2]);
        (k * (d.norm() - r)).max(0.0)
    }).collect()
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
    eprintln!("equilibrium: plant inner {:.3} N outer {:.3} N, static inner {:.3} N outer {:.3} N, worst error {:.4}%", t[0], t[12], reference[0], reference[12], 100.0 * worst);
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
    e += 0.5 * m.payload.mass * sq(p.output(out(p, "payload.vel"))) + 0.5 * i_pay * sq(p.output(out(p, "payload.angvel")));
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

#[test]
fn payload_torque_changes_angular_momentum_by_torque_times_time() {
    let mut m = floating(0.0);
    m.payload.anchor_radius = m.payload.radius;
    let mut p = Plant::new(&m).unwrap();
    let tq = inp(&p, "payload.torque");
    p.write_input(tq, &[0.0, 2.0, 0.0]).unwrap();
    let steps = 30;
    for _ in 0..steps {
        p.step().unwrap();
    }
    // L = Σ m r × v + I ω about the origin, from the outputs.
    let (sp, sv, sw) = (p.output(out(&p, "struts.pos")), p.output(out(&p, "struts.vel")), p.output(out(&p, "struts.angvel")));
    let i_strut = m.struts.mass * m.struts.length.powi(2) / 12.0;
    let mut l = Vector3::zeros();
    for i in 0..6 {
        let r = Vector3::from_column_slice(&sp[3 * i..3 * i + 3]);
        let v = Vector3::from_column_slice(&sv[3 * i..3 * i + 3]);
        l += r.cross(&v) * m.struts.mass + Vector3::from_column_slice(&sw[3 * i..3 * i + 3]) * i_strut;
    }
    let r = Vector3::from_column_slice(p.output(out(&p, "payload.pos")));
    let v = Vector3::from_column_slice(p.output(out(&p, "payload.vel")));
    let w = Vector3::from_column_slice(p.output(out(&p, "payload.angvel")));
    l += r.cross(&v) * m.payload.mass + w * (0.4 * m.payload.mass * m.payload.radius.powi(2));
    let expect = 2.0 * steps as f64 * p.dt();
    assert!((l.y - expect).abs() < 0.02 * expect, "L_y = {} expected {expect}", l.y);
    assert!(l.x.abs() < 0.02 * expect && l.z.abs() < 0.02 * expect, "L = {l:?}");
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
    let (len, rest, ten) = (p.output(out(&p, "strings.length"))[20], p.output(out(&p, "strings.rest"))[20], p.output(out(&p, "strings.tension")));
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
        p.write_input(target, &vec![*value; 24]).unwrap();
        for _ in 0..180 {
            p.step().unwrap();
            hist.push(p.output(rest).to_vec());
        }
        let want = value.clamp(m.motors.min_rest, m.motors.max_rest);
        assert!((hist.last().unwrap()[12] - want).abs() < 1e-3, "phase {phase}: {:?}", hist.last().unwrap()[12]);
    }
    for w in hist.windows(3) {
        for i in 0..36 {
            let v = (w[2][i] - w[1][i]) / dt;
            let a = (w[2][i] - 2.0 * w[1][i] + w[0][i]) / (dt * dt);
            assert!(v.abs() <= vmax * (1.0 + 1e-6) + 1e-9, "string {i}: speed {v}");
            assert!(a.abs() <= amax * (1.0 + 1e-6) + 1e-6, "string {i}: acceleration {a}");
            assert!(w[2][i] >= m.motors.min_rest && w[2][i] <= m.motors.max_rest);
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
