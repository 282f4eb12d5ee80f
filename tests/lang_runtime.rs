//! Runtime-feature tests of compile, vm and integrate: constraints, discrete states,
//! `delayed`, whole-matrix operations, state machines with gates and events, and file inputs.
//! Expected values come from hand computations, analytic solutions, or nalgebra called here.

use crate::lang_vm::{add, bin, c, compile_err, mul, neg, sub, v, B};
use nalgebra::DMatrix;
use std::f64::consts::PI;
use tensile::ir::{BinOp, Expr, Func};
use tensile::model::network::{
    ActionKind, Block, BlockArg, BlockOp, Delay, Event, EventTarget, FileInput, Flags, Gate, Method, NodeId,
    StateMachine, VarId,
};
use tensile::source::Span;

const T: VarId = VarId(0);

fn call(f: Func, args: Vec<Expr>) -> Expr {
    Expr::Call(f, args)
}
fn lt(a: Expr, b: Expr) -> Expr {
    bin(BinOp::Lt, a, b)
}
fn gt(a: Expr, b: Expr) -> Expr {
    bin(BinOp::Gt, a, b)
}
fn constrain(b: &mut B, x: VarId, k: Expr) {
    b.net.variables[x.0 as usize].constraint = Some(k);
}
fn discrete(b: &mut B, name: &str, init: f64) -> VarId {
    b.flagged(name, c(init), Flags { discrete: true, ..Flags::default() })
}

// ---- constraints ----

#[test]
fn phase_wraps_and_follows_two_pi_t() {
    let mut b = B::new();
    let phi = b.state("phi", c(0.0));
    b.deriv(phi, c(2.0 * PI));
    constrain(&mut b, phi, call(Func::Cycle, vec![v(phi), c(0.0), c(2.0 * PI)]));
    let s = b.var("s", call(Func::Sin, vec![v(phi)]));
    let mut r = b.run(Method::RungeKutta, 0);
    for n in 1..=350 {
        r.step(0.01).unwrap();
        let (t, p) = (n as f64 * 0.01, r.value(phi));
        assert!((0.0..=2.0 * PI).contains(&p), "phi = {p} at {t}");
        let want = libm::fmod(2.0 * PI * t, 2.0 * PI);
        let d = (p - want).abs();
        assert!(d.min(2.0 * PI - d) < 1e-9, "phi = {p}, want {want} at {t}");
        assert!((r.value(s) - libm::sin(2.0 * PI * t)).abs() < 1e-9);
    }
}

#[test]
fn euler_starts_each_step_from_the_constrained_value() {
    // Hand computation, h = 0.1, x' = 1, cycle(x, 0, 0.26): 0.1, 0.2, 0.3 -> 0.04, 0.14,
    // 0.24, 0.34 -> 0.08.
    let mut b = B::new();
    let x = b.state("x", c(0.0));
    b.deriv(x, c(1.0));
    constrain(&mut b, x, call(Func::Cycle, vec![v(x), c(0.0), c(0.26)]));
    let mut r = b.run(Method::Euler, 0);
    for want in [0.1, 0.2, 0.04, 0.14, 0.24, 0.08] {
        r.step(0.1).unwrap();
        assert!((r.value(x) - want).abs() < 1e-12, "x = {} want {want}", r.value(x));
    }
}

#[test]
fn clipped_state_saturates_and_readers_see_the_clip() {
    let mut b = B::new();
    let lim = b.var("lim", c(0.5));
    let x = b.state("x", c(-2.0));
    b.deriv(x, c(1.0));
    constrain(&mut b, x, call(Func::Clip, vec![v(x), neg(v(lim)), v(lim)]));
    let twice = b.var("twice", mul(c(2.0), v(x)));
    // y' = x: integrates the clipped x.
    let y = b.state("y", c(0.0));
    b.deriv(y, v(x));
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!(r.value(x), -0.5, "the initial value is projected");
    assert_eq!(r.value(twice), -1.0);
    for n in 1..=200 {
        r.step(0.01).unwrap();
        let t = n as f64 * 0.01;
        let want = (-0.5 + t).min(0.5);
        assert!((r.value(x) - want).abs() < 1e-12, "x at {t}");
        assert!((r.value(twice) - 2.0 * want).abs() < 1e-12);
    }
    // y = ∫ x: -0.5 t + t²/2 up to t = 1, then + 0.5 (t - 1).
    assert!((r.value(y) - (-0.5 + 0.5 + 0.5)).abs() < 1e-9, "y = {}", r.value(y));
}

#[test]
fn algebraic_constraint_applies_to_its_value() {
    let mut b = B::new();
    let y = b.var("y", mul(c(3.0), v(T)));
    constrain(&mut b, y, call(Func::Clip, vec![v(y), c(0.0), c(1.0)]));
    let z = b.var("z", add(v(y), c(1.0)));
    let x = b.state("x", c(0.0));
    b.deriv(x, v(y));
    let mut r = b.run(Method::RungeKutta, 0);
    for n in 1..=10 {
        r.step(0.1).unwrap();
        let t = n as f64 * 0.1;
        assert!((r.value(y) - (3.0 * t).min(1.0)).abs() < 1e-12);
        assert!((r.value(z) - (3.0 * t).min(1.0) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn constraint_through_a_dependent_is_an_algebraic_loop() {
    let mut b = B::new();
    let x = b.state("x", c(0.0));
    b.deriv(x, c(1.0));
    let hi = b.var("hi", add(v(x), c(1.0)));
    constrain(&mut b, x, call(Func::Clip, vec![v(x), c(0.0), v(hi)]));
    let errs = compile_err(&b);
    assert_eq!(errs[0].code, "E301");
    assert!(errs[0].message.contains("hi"), "{}", errs[0].message);
}

// ---- discrete ----

#[test]
fn discrete_difference_equations_reference_3_7() {
    for m in [Method::Euler, Method::RungeKutta] {
        let mut b = B::new();
        let a = discrete(&mut b, "a", 0.0);
        b.deriv(a, c(1.0));
        let bb = discrete(&mut b, "b", 0.0);
        b.deriv(bb, sub(v(bb), c(2.0)));
        // A continuous state reading the discrete one: a is held during each step.
        let y = b.state("y", c(0.0));
        b.deriv(y, v(a));
        let mut r = b.run(m, 0);
        let mut got = vec![(r.value(a), r.value(bb), r.value(y))];
        for _ in 0..3 {
            r.step(0.1).unwrap();
            got.push((r.value(a), r.value(bb), r.value(y)));
        }
        let want = [(0.0, 0.0, 0.0), (1.0, -2.0, 0.0), (2.0, -6.0, 0.1), (3.0, -14.0, 0.3)];
        for (g, w) in got.iter().zip(&want) {
            assert_eq!((g.0, g.1), (w.0, w.1), "{m:?}");
            assert!((g.2 - w.2).abs() < 1e-15, "{m:?}: y = {} want {}", g.2, w.2);
        }
    }
}

// ---- delayed ----

fn delay_net(delay: f64, initial: f64) -> (B, VarId, VarId) {
    let mut b = B::new();
    b.var("x", v(T));
    b.net.delays.push(Delay { expr: v(VarId(2)), delay, per_step: false, initial: c(initial), span: Span::DUMMY });
    let last = b.var("last_x", Expr::Delayed(0));
    let y = b.state("y", c(0.0));
    b.deriv(y, Expr::Delayed(0));
    (b, last, y)
}

#[test]
fn delayed_by_one_step_reference_3_7() {
    for m in [Method::Euler, Method::RungeKutta] {
        let (b, last, y) = delay_net(0.1, 0.0);
        let mut r = b.run(m, 0);
        let mut got = vec![r.value(last)];
        for _ in 0..4 {
            r.step(0.1).unwrap();
            got.push(r.value(last));
        }
        let want = [0.0, 0.0, 0.1, 0.2, 0.3];
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12, "{m:?}: {got:?}");
        }
        // Held within each step: y = 0.1 * (0 + 0 + 0.1 + 0.2) after 4 steps... the step
        // ending at t_k sees x(t_k - 0.1): 0, 0.1, 0.2, 0.3.
        assert!((r.value(y) - 0.1 * (0.0 + 0.1 + 0.2 + 0.3)).abs() < 1e-12, "{m:?}: y = {}", r.value(y));
    }
}

#[test]
fn delayed_interpolates_and_uses_initial_before_history() {
    let (b, last, _) = delay_net(0.15, 7.0);
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!(r.value(last), 7.0);
    // t = 0.1: τ = -0.05 (initial); 0.2: τ = 0.05, halfway between x(0) and x(0.1); ...
    for want in [7.0, 0.05, 0.15, 0.25, 0.35] {
        r.step(0.1).unwrap();
        assert!((r.value(last) - want).abs() < 1e-12, "last = {} want {want}", r.value(last));
    }
    // Long runs keep a bounded ring and stay exact.
    for _ in 0..1000 {
        r.step(0.1).unwrap();
    }
    assert!((r.value(last) - (r.time() - 0.15)).abs() < 1e-9);
}

// ---- matrix operations ----

fn block(b: &mut B, op: BlockOp, args: Vec<(Vec<Expr>, u32, u32)>, rows: u32, cols: u32) -> (u32, Span) {
    let span = b.span();
    let args = args.into_iter().map(|(elems, r, cc)| BlockArg { elems, rows: r, cols: cc }).collect();
    b.net.blocks.push(Block { op, args, rows, cols, span });
    (b.net.blocks.len() as u32 - 1, span)
}
fn outputs(b: &mut B, blk: u32, n: u32) -> Vec<VarId> {
    (0..n).map(|k| b.var(&format!("out{blk}_{k}"), Expr::BlockOut(blk, k))).collect()
}
fn consts(m: &DMatrix<f64>) -> Vec<Expr> {
    m.as_slice().iter().map(|&x| c(x)).collect()
}
fn values(r: &tensile::integrate::Runner, ids: &[VarId], rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_column_slice(rows, cols, &ids.iter().map(|&i| r.value(i)).collect::<Vec<_>>())
}
fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    a.shape() == b.shape() && a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn inverse_of_a_time_varying_2x2_by_hand() {
    // A = [2, 1 + t; 1, 3], inverse = [3, -(1 + t); -1, 2] / (5 - t).
    let mut b = B::new();
    let (blk, _) = block(&mut b, BlockOp::Inv, vec![(vec![c(2.0), c(1.0), add(c(1.0), v(T)), c(3.0)], 2, 2)], 2, 2);
    let out = outputs(&mut b, blk, 4);
    // x' = inv[0,0] = 3 / (5 - t): x = 3 ln(5 / (5 - t)).
    let x = b.state("x", c(0.0));
    b.deriv(x, Expr::BlockOut(blk, 0));
    let mut r = b.run(Method::RungeKutta, 0);
    for n in 0..=20 {
        if n > 0 {
            r.step(0.1).unwrap();
        }
        let t = n as f64 * 0.1;
        let d = 5.0 - t;
        let want = [3.0 / d, -1.0 / d, -(1.0 + t) / d, 2.0 / d];
        for (k, w) in want.iter().enumerate() {
            assert!((r.value(out[k]) - w).abs() < 1e-14, "inv[{k}] at {t}");
        }
    }
    assert!((r.value(x) - 3.0 * libm::log(5.0 / 3.0)).abs() < 1e-7);
}

#[test]
fn singular_inverse_is_e402_at_run_time() {
    // det = t - 0.5: singular at t = 0.5 (the end of step 5, a stage-4 time).
    let mut b = B::new();
    let (blk, span) = block(&mut b, BlockOp::Inv, vec![(vec![c(1.0), c(1.0), c(1.0), add(c(0.5), v(T))], 2, 2)], 2, 2);
    let x = b.state("x", c(0.0));
    b.deriv(x, Expr::BlockOut(blk, 0));
    let mut r = b.run(Method::RungeKutta, 0);
    let err = (0..10).find_map(|_| r.step(0.1).err()).expect("singular at t = 0.5");
    assert_eq!(err.code, "E402");
    assert!(err.message.contains("`inv`") && err.message.contains("0.5"), "{}", err.message);
    assert_eq!(err.span(), span);
    assert_eq!(r.step(0.1).unwrap_err().code, "E402");
}

fn test_matrix(rows: usize, cols: usize, seed: f64) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| libm::sin(seed + 0.7 * i as f64 + 1.3 * j as f64 + 0.01 * (i * j) as f64))
}

#[test]
fn pinv_3x36_satisfies_moore_penrose_and_matches_nalgebra() {
    let a = test_matrix(3, 36, 0.3);
    let mut b = B::new();
    let (blk, _) = block(&mut b, BlockOp::Pinv, vec![(consts(&a), 3, 36)], 36, 3);
    let out = outputs(&mut b, blk, 108);
    let r = b.run(Method::RungeKutta, 0);
    let p = values(&r, &out, 36, 3);
    assert!(close(&(&a * &p * &a), &a, 1e-12), "A A+ A = A");
    assert!(close(&(&p * &a * &p), &p, 1e-12), "A+ A A+ = A+");
    let ap = &a * &p;
    assert!(close(&ap.transpose(), &ap, 1e-12) && close(&(&p * &a).transpose(), &(&p * &a), 1e-12));
    let want = a.clone().pseudo_inverse(1e-12).unwrap();
    assert!(close(&p, &want, 1e-12));
    // A rank-deficient square matrix (third row = first + second).
    let mut d = test_matrix(3, 3, 1.0);
    for j in 0..3 {
        d[(2, j)] = d[(0, j)] + d[(1, j)];
    }
    let mut b = B::new();
    let (blk, _) = block(&mut b, BlockOp::Pinv, vec![(consts(&d), 3, 3)], 3, 3);
    let out = outputs(&mut b, blk, 9);
    let p = values(&b.run(Method::RungeKutta, 0), &out, 3, 3);
    assert!(close(&(&d * &p * &d), &d, 1e-12));
    assert!(close(&p, &d.clone().pseudo_inverse(1e-10).unwrap(), 1e-10));
}

#[test]
fn linsolve_and_qr_match_nalgebra() {
    let a = test_matrix(3, 3, 0.5) + DMatrix::identity(3, 3) * 2.0;
    let rhs = test_matrix(3, 2, 2.0);
    let mut b = B::new();
    let (ls, _) = block(&mut b, BlockOp::Linsolve, vec![(consts(&a), 3, 3), (consts(&rhs), 3, 2)], 3, 2);
    let xs = outputs(&mut b, ls, 6);
    let q = test_matrix(4, 2, 0.9);
    let (qb, _) = block(&mut b, BlockOp::Qr, vec![(consts(&q), 4, 2)], 4, 6);
    let qrs = outputs(&mut b, qb, 24);
    let r = b.run(Method::RungeKutta, 0);
    let x = values(&r, &xs, 3, 2);
    assert!(close(&x, &a.clone().lu().solve(&rhs).unwrap(), 1e-13));
    assert!(close(&(&a * &x), &rhs, 1e-13));
    let full = values(&r, &qrs, 4, 6);
    let (qm, rm) = (full.columns(0, 4).into_owned(), full.columns(4, 2).into_owned());
    assert!(close(&(qm.transpose() * &qm), &DMatrix::identity(4, 4), 1e-14), "Q orthogonal");
    assert!((0..2).all(|j| (j + 1..4).all(|i| rm[(i, j)] == 0.0)), "R upper triangular");
    assert!(close(&(&qm * &rm), &q, 1e-14), "Q R = A");
    let nr = q.clone().qr().r();
    assert!((0..2).all(|j| (0..2).all(|i| (rm[(i, j)] - nr[(i, j)]).abs() < 1e-14)), "R as nalgebra's");
}

#[test]
fn nested_blocks_and_shape_errors() {
    // inv(inv(A)) = A, the inner block read by the outer one's arguments.
    let a = test_matrix(3, 3, 0.1) + DMatrix::identity(3, 3) * 3.0;
    let mut b = B::new();
    let (inner, _) = block(&mut b, BlockOp::Inv, vec![(consts(&a), 3, 3)], 3, 3);
    let (outer, _) =
        block(&mut b, BlockOp::Inv, vec![((0..9).map(|k| Expr::BlockOut(inner, k)).collect(), 3, 3)], 3, 3);
    let out = outputs(&mut b, outer, 9);
    assert!(close(&values(&b.run(Method::Euler, 0), &out, 3, 3), &a, 1e-13));
    let mut b = B::new();
    block(&mut b, BlockOp::Inv, vec![((0..6).map(|_| c(1.0)).collect(), 2, 3)], 2, 3);
    assert_eq!(compile_err(&b)[0].code, "E309");
}

// ---- state machines, gates, events ----

fn machine(b: &mut B, states: &[&str], initial: u32) -> u32 {
    b.net.machines.push(StateMachine {
        node: NodeId(0),
        states: states.iter().map(|s| s.to_string()).collect(),
        initial,
    });
    b.net.machines.len() as u32 - 1
}
fn gated(b: &mut B, target: VarId, kind: ActionKind, e: Expr, m: u32, states: &[u32]) {
    b.act(target, kind, e);
    b.net.actions.last_mut().unwrap().gate = Some(Gate { machine: m, states: states.to_vec() });
}
fn event(
    b: &mut B,
    m: u32,
    from: Option<Vec<u32>>,
    to: EventTarget,
    cond: Expr,
    within: Option<f64>,
    sets: Vec<(VarId, Expr)>,
) {
    let span = b.span();
    b.net.events.push(Event { machine: m, from, to, condition: cond, within, sets, span });
}

fn triangle(t: f64) -> f64 {
    let p = libm::fmod(t, 2.0);
    if p <= 1.0 {
        p
    } else {
        2.0 - p
    }
}

#[test]
fn state_gated_actions_switch_by_located_events() {
    let mut b = B::new();
    let m = machine(&mut b, &["up", "down"], 0);
    let x = b.state("x", c(0.0));
    gated(&mut b, x, ActionKind::Derivative, c(1.0), m, &[0]);
    gated(&mut b, x, ActionKind::Derivative, c(-1.0), m, &[1]);
    // A direct variable: 10 in "down", its own expression (5) otherwise.
    let d = b.var("d", c(5.0));
    gated(&mut b, d, ActionKind::Assign, c(10.0), m, &[1]);
    event(&mut b, m, Some(vec![0]), EventTarget::State(1), gt(v(x), c(1.0)), Some(1e-12), vec![]);
    event(&mut b, m, Some(vec![1]), EventTarget::State(0), lt(v(x), c(0.0)), Some(1e-12), vec![]);
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!((r.machine_state(0), r.value(d)), (0, 5.0));
    for n in 1..=200 {
        r.step(0.03).unwrap();
        let t = n as f64 * 0.03;
        assert!((r.time() - t).abs() < 1e-12, "a regular grid");
        assert!((r.value(x) - triangle(t)).abs() < 1e-9, "x = {} want {} at {t}", r.value(x), triangle(t));
        let (p, down) = (libm::fmod(t, 2.0), libm::fmod(t, 2.0) > 1.0);
        if (p - 1.0).abs() < 1e-9 || !(1e-9..=2.0 - 1e-9).contains(&p) {
            continue; // on a switching instant
        }
        assert_eq!(r.machine_state(0), down as u32, "state at {t}");
        assert_eq!(r.value(d), if down { 10.0 } else { 5.0 });
    }
    assert_eq!(r.machine_state(7), u32::MAX);
}

#[test]
fn bouncing_ball_bounce_times_match_free_fall() {
    let (g, y0, e) = (9.81, 1.0, 0.8);
    let mut b = B::new();
    let m = machine(&mut b, &["air", "ground"], 0);
    let y = b.state("y", c(y0));
    let dy = b.state("dy", c(0.0));
    b.deriv(y, v(dy));
    gated(&mut b, dy, ActionKind::Derivative, c(-g), m, &[0]);
    let bounces = b.var("bounces", c(0.0));
    let last = b.var("last", c(0.0));
    let sets = vec![(dy, mul(c(-e), v(dy))), (bounces, add(v(bounces), c(1.0))), (last, v(T))];
    event(&mut b, m, Some(vec![0]), EventTarget::State(1), lt(v(y), c(0.0)), Some(1e-10), sets);
    event(&mut b, m, Some(vec![1]), EventTarget::State(0), gt(v(y), c(1e-9)), Some(1e-12), vec![]);
    let mut r = b.run(Method::RungeKutta, 0);
    let mut times = Vec::new();
    for _ in 0..2000 {
        r.step(0.001).unwrap();
        if r.value(bounces) as usize > times.len() {
            times.push(r.value(last));
        }
    }
    // Analytic: t1 = sqrt(2 y0 / g), then flights of 2 e^k v1 / g.
    let t1 = (2.0 * y0 / g).sqrt();
    let v1 = g * t1;
    let mut want = vec![t1];
    for k in 1..times.len() {
        want.push(want[k - 1] + 2.0 * e.powi(k as i32) * v1 / g);
    }
    assert!(times.len() >= 3, "{times:?}");
    for (got, w) in times.iter().zip(&want) {
        assert!((got - w).abs() < 1e-6, "bounce at {got}, want {w}");
    }
    assert!(r.value(y) >= -1e-9);
}

#[test]
fn event_sets_are_computed_before_any_is_assigned() {
    let mut b = B::new();
    let m = machine(&mut b, &["only"], 0);
    let p = b.flagged("p", c(1.0), Flags { integrated: true, ..Flags::default() });
    let q = b.flagged("q", c(2.0), Flags { integrated: true, ..Flags::default() });
    // Euler checks `t` at the step's start (Codyn 7): t > 0.25 first holds in the step
    // from 0.3, so the event fires at its end, t = 0.4.
    event(&mut b, m, None, EventTarget::Stay, gt(v(T), c(0.25)), None, vec![(p, v(q)), (q, v(p))]);
    let mut r = b.run(Method::Euler, 0);
    r.step(0.1).unwrap();
    r.step(0.1).unwrap();
    r.step(0.1).unwrap();
    assert_eq!((r.value(p), r.value(q)), (1.0, 2.0));
    r.step(0.1).unwrap();
    assert_eq!((r.value(p), r.value(q)), (2.0, 1.0), "swapped");
    r.step(0.1).unwrap();
    assert_eq!((r.value(p), r.value(q)), (2.0, 1.0), "edge-triggered: fires once");
}

#[test]
fn terminate_stops_the_run() {
    let mut b = B::new();
    let m = machine(&mut b, &["run"], 0);
    let x = b.state("x", c(0.0));
    b.deriv(x, c(1.0));
    event(&mut b, m, None, EventTarget::Terminate, gt(v(x), c(0.55)), None, vec![]);
    let mut r = b.run(Method::RungeKutta, 0);
    let mut n = 0;
    while !r.terminated() && n < 100 {
        r.step(0.1).unwrap();
        n += 1;
    }
    assert_eq!(n, 6);
    assert!((r.time() - 0.6).abs() < 1e-12 && (r.value(x) - 0.6).abs() < 1e-12);
    r.step(0.1).unwrap();
    assert!((r.time() - 0.6).abs() < 1e-12, "no step after termination");
    // With `within`, the run stops at the crossing.
    b.net.events[0].within = Some(1e-12);
    let mut r = b.run(Method::RungeKutta, 0);
    (0..10).for_each(|_| r.step(0.1).unwrap());
    assert!(r.terminated());
    assert!((r.value(x) - 0.55).abs() < 1e-11 && (r.time() - 0.55).abs() < 1e-11, "t = {}", r.time());
}

// ---- file inputs ----

fn input_net(interpolate: bool, repeat: bool) -> (B, VarId, VarId) {
    let mut b = B::new();
    b.net.inputs.push(FileInput {
        times: vec![0.0, 1.0, 2.0],
        columns: vec![vec![0.0, 10.0, 40.0], vec![1.0, 2.0, 3.0]],
        interpolate,
        repeat,
        span: Span::DUMMY,
    });
    let u = b.var("u", Expr::Input(0, 0));
    let s = b.state("s", c(0.0));
    b.deriv(s, Expr::Input(0, 1));
    (b, u, s)
}

#[test]
fn file_input_interpolates_wraps_and_holds() {
    let cases: [(bool, bool, [f64; 4]); 3] = [
        // u at t = 0.5, 1.5, 2.5, 3.75
        (true, true, [5.0, 25.0, 5.0, 32.5]),
        (true, false, [5.0, 25.0, 40.0, 40.0]),
        (false, true, [0.0, 10.0, 0.0, 10.0]),
    ];
    for (interp, repeat, want) in cases {
        let (b, u, s) = input_net(interp, repeat);
        let mut r = b.run(Method::RungeKutta, 0);
        assert_eq!(r.value(u), 0.0);
        let mut got = Vec::new();
        for n in 1..=15 {
            r.step(0.25).unwrap();
            if [2, 6, 10, 15].contains(&n) {
                got.push(r.value(u));
            }
        }
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12, "interpolate {interp} repeat {repeat}: {got:?}");
        }
        assert!(r.value(s) > 0.0);
    }
    // Held within a step: s' = column 1 sampled at each step's start, s = Σ h·u1(t_n).
    let (b, _, s) = input_net(true, false);
    let mut r = b.run(Method::RungeKutta, 0);
    r.step(0.5).unwrap();
    r.step(0.5).unwrap();
    assert!((r.value(s) - 0.5 * (1.0 + 1.5)).abs() < 1e-15, "s = {}", r.value(s));
}

#[test]
fn table_errors() {
    let (mut b, _, _) = input_net(true, true);
    b.net.inputs[0].times = vec![0.0, 2.0, 1.0];
    assert_eq!(compile_err(&b)[0].code, "E311");
    let (mut b, _, _) = delay_net(0.0, 0.0);
    assert_eq!(compile_err(&b)[0].code, "E310");
    b.net.delays[0].delay = 0.1;
    let m = machine(&mut b, &["a"], 0);
    // A negative or non-finite tolerance is E312 (0 is Codyn's strictest and allowed).
    event(&mut b, m, None, EventTarget::Stay, gt(v(T), c(1.0)), Some(-1e-3), vec![]);
    assert_eq!(compile_err(&b)[0].code, "E312");
    b.net.events[0].within = Some(f64::NAN);
    assert_eq!(compile_err(&b)[0].code, "E312");
    b.net.events[0].within = None;
    b.net.events[0].machine = 3;
    assert_eq!(compile_err(&b)[0].code, "E307");
}

#[test]
fn gated_direct_actions_in_order_with_fallback() {
    // m in "a" (0) for t < 0.25, then "b" (1). Actions of `d`, in order:
    //   d += 1 (ungated); d <= 10 (only in b); d += t (only in a); d += 100 (only in b).
    // In a: 1 + t. In b: 10 + 100 = 110. `e` has only a gated action: 2 in b, else 7 + t.
    let mut b = B::new();
    let m = machine(&mut b, &["a", "b"], 0);
    let d = b.var("d", c(-1.0));
    b.act(d, ActionKind::Add, c(1.0));
    gated(&mut b, d, ActionKind::Assign, c(10.0), m, &[1]);
    gated(&mut b, d, ActionKind::Add, v(T), m, &[0]);
    gated(&mut b, d, ActionKind::Add, c(100.0), m, &[1]);
    let e = b.var("e", add(c(7.0), v(T)));
    gated(&mut b, e, ActionKind::Assign, c(2.0), m, &[1]);
    event(&mut b, m, Some(vec![0]), EventTarget::State(1), gt(v(T), c(0.25)), None, vec![]);
    let mut r = b.run(Method::Euler, 0);
    assert_eq!((r.value(d), r.value(e)), (1.0, 7.0));
    // Euler checks `t` at the step's start (Codyn 7): still "a" at t = 0.3.
    r.step(0.1).unwrap();
    r.step(0.1).unwrap();
    r.step(0.1).unwrap();
    assert!((r.value(d) - 1.3).abs() < 1e-15 && (r.value(e) - 7.3).abs() < 1e-15);
    r.step(0.1).unwrap();
    assert_eq!(r.machine_state_name(0), Some("b"));
    assert_eq!((r.value(d), r.value(e)), (110.0, 2.0));
}

#[test]
fn listing_shows_matrix_calls_and_the_probe() {
    let mut b = B::new();
    let x = b.state("x", c(1.0));
    b.deriv(x, neg(v(x)));
    let (blk, _) = block(&mut b, BlockOp::Inv, vec![(vec![v(x)], 1, 1)], 1, 1);
    let y = b.var("y", Expr::BlockOut(blk, 0));
    let m = machine(&mut b, &["s"], 0);
    event(&mut b, m, None, EventTarget::Stay, lt(v(x), c(0.5)), None, vec![]);
    let p = tensile::compile::compile(&b.net).unwrap();
    let text = p.to_string();
    assert!(text.contains("mat0 = Inv(mat0.arg0[0]..+1 (1x1)) -> 1x1"), "{text}");
    assert!(text.contains("event0.dist = sub 0.5, x"), "{text}");
    // 1/x at t = 1 through the block: x = e^-1 after 10 RK4 steps of 0.1.
    let mut r = b.run(Method::RungeKutta, 0);
    (0..10).for_each(|_| r.step(0.1).unwrap());
    assert!((r.value(y) - libm::exp(1.0)).abs() < 1e-5, "y = {}", r.value(y));
}
