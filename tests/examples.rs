//! The example networks and their golden traces, checked against independent values: the same
//! equations integrated by a hand-written RK4 in this file, and the physics they must show
//! (limit-cycle radius and period, learned frequency, phase lag, anti-phase alternation).

use std::process::Command;

type Table = (Vec<String>, Vec<Vec<f64>>);

fn golden(name: &str) -> Table {
    let path = format!("cdn/examples/{name}.golden.csv");
    let mut rd = csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let header = rd.headers().expect("header").iter().map(String::from).collect();
    let rows = rd.records().map(|r| r.expect("row").iter().map(|c| c.parse().expect("number")).collect()).collect();
    (header, rows)
}

fn col(t: &Table, name: &str) -> Vec<f64> {
    let i = t.0.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {:?}", t.0));
    t.1.iter().map(|r| r[i]).collect()
}

/// Classic RK4 with the same stage times as Codyn's, on a state vector.
fn rk4(f: &dyn Fn(f64, &[f64]) -> Vec<f64>, y0: &[f64], h: f64, steps: usize) -> Vec<Vec<f64>> {
    let mut out = vec![y0.to_vec()];
    let mut y = y0.to_vec();
    let add = |y: &[f64], k: &[f64], s: f64| y.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    for n in 0..steps {
        let t = n as f64 * h;
        let k1 = f(t, &y);
        let k2 = f(t + h / 2.0, &add(&y, &k1, h / 2.0));
        let k3 = f(t + h / 2.0, &add(&y, &k2, h / 2.0));
        let k4 = f(t + h, &add(&y, &k3, h));
        for i in 0..y.len() {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out.push(y.clone());
    }
    out
}

fn assert_close(name: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{name}: row count");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tol * (1.0 + w.abs()), "{name} row {i}: golden {g}, reference {w}");
    }
}

fn upward_crossings(t: &[f64], x: &[f64], after: f64) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| t[i] > after && x[i - 1] < 0.0 && x[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (-x[i - 1]) / (x[i] - x[i - 1]))
        .collect()
}

#[test]
fn hopf_golden_matches_reference_and_limit_cycle() {
    let g = golden("hopf");
    let (gamma, mu, w) = (5.0, 1.0, 2.0 * std::f64::consts::PI);
    let f = |_t: f64, s: &[f64]| {
        let r2 = s[0] * s[0] + s[1] * s[1];
        vec![gamma * (mu - r2) * s[0] - w * s[1], gamma * (mu - r2) * s[1] + w * s[0]]
    };
    let r = rk4(&f, &[0.0, 1.0], 0.01, 1000);
    assert_close("hopf x", &col(&g, "oscillator.x"), &r.iter().map(|s| s[0]).collect::<Vec<_>>(), 1e-9);
    assert_close("hopf y", &col(&g, "oscillator.y"), &r.iter().map(|s| s[1]).collect::<Vec<_>>(), 1e-9);
    let t = col(&g, "time");
    let radius = col(&g, "oscillator.r");
    assert!(
        radius.iter().zip(&t).filter(|(_, &t)| t > 5.0).all(|(r, _)| (r - mu.sqrt()).abs() < 1e-5),
        "radius settles on sqrt(mu)"
    );
    let c = upward_crossings(&t, &col(&g, "oscillator.x"), 3.0);
    let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
    assert!((period - 1.0).abs() < 1e-4, "period {period} s, target_frequency 1 Hz");
}

#[test]
fn vanderpol_golden_matches_reference_and_amplitude() {
    let g = golden("vanderpol");
    let mu = 1.5;
    let f = |_t: f64, s: &[f64]| vec![s[1], mu * (1.0 - s[0] * s[0]) * s[1] - s[0]];
    let r = rk4(&f, &[0.5, 0.0], 0.01, 2000);
    assert_close("vdp x", &col(&g, "vdp.x"), &r.iter().map(|s| s[0]).collect::<Vec<_>>(), 1e-9);
    let x = col(&g, "vdp.x");
    let peak = x[1000..].iter().cloned().fold(f64::MIN, f64::max);
    assert!((peak - 2.0).abs() < 0.05, "Van der Pol amplitude about 2, got {peak}");
}

#[test]
fn matsuoka_golden_matches_reference_and_alternates() {
    let g = golden("matsuoka");
    let (tau, tauv, beta, s_in, w) = (0.25, 0.5, 2.5, 1.0, 2.5);
    let f = |_t: f64, s: &[f64]| {
        let (y1, y2) = (s[0].max(0.0), s[2].max(0.0));
        vec![
            (-s[0] - beta * s[1] + s_in - w * y2) / tau,
            (-s[1] + y1) / tauv,
            (-s[2] - beta * s[3] + s_in - w * y1) / tau,
            (-s[3] + y2) / tauv,
        ]
    };
    let r = rk4(&f, &[0.1, 0.0, 0.0, 0.0], 0.01, 1000);
    assert_close("y1", &col(&g, "n1.y"), &r.iter().map(|s| s[0].max(0.0)).collect::<Vec<_>>(), 1e-9);
    assert_close("y2", &col(&g, "n2.y"), &r.iter().map(|s| s[2].max(0.0)).collect::<Vec<_>>(), 1e-9);
    let t = col(&g, "time");
    let out = col(&g, "out");
    let c = upward_crossings(&t, &out, 2.0);
    assert!(c.len() >= 3, "the half-centre keeps alternating: {c:?}");
    let periods: Vec<f64> = c.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(periods.iter().all(|p| (p - periods[0]).abs() < 0.05), "a steady rhythm: {periods:?}");
}

#[test]
fn adaptive_hopf_learns_the_teaching_frequency() {
    let g = golden("adaptive_hopf");
    let (gamma, mu, eps) = (10.0, 1.0, 0.9);
    let f = |t: f64, s: &[f64]| {
        let big_f = libm::sin(2.0 * t);
        let r2 = s[0] * s[0] + s[1] * s[1];
        vec![
            gamma * (mu - r2) * s[0] - s[2] * s[1] + eps * big_f,
            gamma * (mu - r2) * s[1] + s[2] * s[0],
            -eps * big_f * s[1] / r2,
        ]
    };
    let r = rk4(&f, &[1.0, 0.0, 1.0], 0.05, 1200);
    assert_close("omega", &col(&g, "hopf.ω"), &r.iter().map(|s| s[2]).collect::<Vec<_>>(), 1e-9);
    let t = col(&g, "time");
    let omega = col(&g, "hopf.ω");
    let late: Vec<f64> = omega.iter().zip(&t).filter(|(_, &t)| t >= 30.0).map(|(w, _)| *w).collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!((mean - 2.0).abs() < 0.02, "mean learned pulsation {mean}, teaching 2 rad/s");
    assert!(
        omega.iter().zip(&t).filter(|(_, &t)| t >= 20.0).all(|(w, _)| (w - 2.0).abs() < 0.2),
        "omega stays near 2 after 20 s"
    );
    assert!((omega[0] - 1.0).abs() < 1e-12, "starts at 1 rad/s");
}

#[test]
fn phase_chain_locks_into_a_travelling_wave() {
    let g = golden("phase_chain");
    let n = 6;
    let lag = 2.0 * std::f64::consts::PI / n as f64;
    let last = g.1.len() - 1;
    for i in 1..n {
        let a = col(&g, &format!("h{i}.φ"))[last];
        let b = col(&g, &format!("h{}.φ", i + 1))[last];
        let d = (a - b - lag).rem_euclid(2.0 * std::f64::consts::PI);
        let d = d.min(2.0 * std::f64::consts::PI - d);
        assert!(d < 1e-3, "h{i} leads h{} by 2π/n (off by {d})", i + 1);
    }
    // All oscillators turn at 1 Hz once locked.
    let t = col(&g, "time");
    let phi = col(&g, "h3.φ");
    let rate = (phi[last] - phi[last - 100]) / (t[last] - t[last - 100]);
    assert!((rate - 2.0 * std::f64::consts::PI).abs() < 1e-3, "phase rate {rate}");
}

#[test]
fn tensile_test_passes_on_the_examples() {
    let out = Command::new(env!("CARGO_BIN_EXE_tensile")).args(["test", "cdn/examples"]).output().expect("run tensile");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "tensile test failed:\n{err}");
    assert!(err.contains("8 passed, 0 failed"), "{err}");
}

#[test]
fn awo_golden_matches_reference_and_learns() {
    let g = golden("awo");
    let (a, gamma, eps, kappa, tau) = (1.0, 4.0, 0.6, 0.8, 5.0);
    // state: f̄, φ, ω, l ; f(t) = 0.5 + sin 2t ; g(φ)' = A cos φ φ'.
    let f = |t: f64, s: &[f64]| {
        let ft = 0.5 + libm::sin(2.0 * t);
        let dphi = s[2] + kappa * (ft - s[0]) * libm::cos(s[1]);
        vec![
            (ft - s[0]) / tau,
            dphi,
            eps * (ft - s[0]) * a * libm::sin(s[1] + std::f64::consts::PI / 2.0) / a,
            gamma * (a * libm::sin(s[1]) - s[3]) + a * libm::cos(s[1]) * dphi,
        ]
    };
    let r = rk4(&f, &[0.0, 0.0, 1.2, 0.0], 0.05, 1600);
    assert_close("awo ω", &col(&g, "awo.ω"), &r.iter().map(|s| s[2]).collect::<Vec<_>>(), 1e-9);
    assert_close("awo l", &col(&g, "awo.l"), &r.iter().map(|s| s[3]).collect::<Vec<_>>(), 1e-9);
    let t = col(&g, "time");
    let late: Vec<f64> = col(&g, "awo.ω").into_iter().zip(&t).filter(|(_, &t)| t >= 40.0).map(|(w, _)| w).collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!((mean - 2.0).abs() < 0.01, "learned pulsation {mean}, teaching 2 rad/s");
    let peak =
        col(&g, "awo.l").into_iter().zip(&t).filter(|(_, &t)| t >= 40.0).map(|(l, _)| l).fold(f64::MIN, f64::max);
    assert!((peak - 1.0).abs() < 1e-3, "the output follows g(φ) = A sin φ, amplitude A: {peak}");
}

#[test]
fn bouncing_ball_follows_the_analytic_flight() {
    let g_ = golden("bouncing_ball");
    let (g, e, h): (f64, f64, f64) = (9.81, 0.8, 1.0);
    // Impact times and take-off velocities of the analytic motion.
    let mut flights = vec![(0.0, h, 0.0)];
    let mut t = (2.0 * h / g).sqrt();
    let mut v = e * g * t;
    for _ in 0..20 {
        flights.push((t, 0.0, v));
        t += 2.0 * v / g;
        v *= e;
    }
    let y_at = |t: f64| {
        let &(t0, y0, v0) = flights.iter().rev().find(|f| f.0 <= t).expect("a flight");
        y0 + v0 * (t - t0) - 0.5 * g * (t - t0) * (t - t0)
    };
    let times = col(&g_, "time");
    let ys = col(&g_, "ball.y");
    for (t, y) in times.iter().zip(&ys) {
        assert!((y - y_at(*t)).abs() < 1e-6, "y({t}) = {y}, analytic {}", y_at(*t));
    }
    let bounces = col(&g_, "ball.bounces");
    assert_eq!(*bounces.last().unwrap(), 8.0, "the run stops after eight impacts");
    let apex_after_8 = flights[8].0 + flights[8].2 / g;
    let last = *times.last().unwrap();
    assert!(last >= apex_after_8 && last < apex_after_8 + 0.011, "terminated at the apex: {last} vs {apex_after_8}");
}

#[test]
fn arm_ik_error_decays_exactly_exponentially() {
    // With J J⁺ = I (full row rank), tip' = J q' = k (target - tip): the error is e(0) e^{-k t}.
    let g = golden("arm_ik");
    let t = col(&g, "time");
    let err = col(&g, "arm.err");
    for (ti, ei) in t.iter().zip(&err) {
        let want = err[0] * (-2.0 * ti).exp();
        assert!((ei - want).abs() < 1e-7 * want, "err({ti}) = {ei}, analytic {want} (RK4 error at h = 0.01)");
    }
    let tip = (col(&g, "arm.tip[0,0]"), col(&g, "arm.tip[1,0]"));
    let n = t.len() - 1;
    assert!((tip.0[n] - 0.3).abs() < 1e-4 && (tip.1[n] - 0.7).abs() < 1e-4, "the tip reaches the target");
}
