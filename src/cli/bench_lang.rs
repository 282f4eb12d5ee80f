//! cli/bench_lang: the language benchmark (compiled network vs hand-written Rust).
//!
//! Owns: a 36-oscillator Hopf ring built directly as a [`Network`] value, the same equations
//! written by hand in plain Rust with the same RK4, and the timing report comparing both
//! (they must agree to 1e-9; they do the same floating-point operations in the same order).

use crate::compile::compile;
use crate::integrate::Runner;
use crate::ir::{BinOp, Expr};
use crate::model::network::{Action, ActionKind, Flags, Method, Network, Node, NodeId, VarId, Variable};
use crate::source::Span;
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// Number of oscillators.
const N: usize = 36;
/// Step.
const H: f64 = 1e-3;
const GAMMA: f64 = 1.0;
const MU: f64 = 1.0;
const K: f64 = 0.2;

fn omega(i: usize) -> f64 {
    2.0 * std::f64::consts::PI * (1.0 + 0.01 * i as f64)
}

fn init(i: usize) -> (f64, f64) {
    let phi = 2.0 * std::f64::consts::PI * i as f64 / N as f64;
    (0.5 * libm::cos(phi), 0.5 * libm::sin(phi))
}

fn var(v: VarId) -> Expr {
    Expr::Var(v)
}

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, Box::new(a), Box::new(b))
}

fn add_var(net: &mut Network, node: NodeId, name: &str, expr: Expr, integrated: bool) -> VarId {
    let prefix = &net.nodes[node.0 as usize].path;
    let path = if prefix.is_empty() { name.to_string() } else { format!("{prefix}.{name}") };
    let flags = Flags { integrated, ..Flags::default() };
    let v = Variable {
        name: name.into(),
        path,
        node,
        expr,
        flags,
        span: Span::DUMMY,
        doc: Vec::new(),
        element: None,
        constraint: None,
    };
    net.variables.push(v);
    VarId(net.variables.len() as u32 - 1)
}

fn add_action(net: &mut Network, target: VarId, expr: Expr, origin: String) {
    net.actions.push(Action { target, kind: ActionKind::Derivative, expr, span: Span::DUMMY, origin, gate: None });
}

/// The Hopf ring as a network, with the (x, y) ids of every oscillator.
fn network() -> (Network, Vec<(VarId, VarId)>) {
    let root = Node { path: String::new(), parent: None, span: Span::DUMMY, doc: Vec::new() };
    let mut net = Network {
        nodes: vec![root],
        variables: Vec::new(),
        actions: Vec::new(),
        method: Method::RungeKutta,
        method_declared: true,
        rand_count: 0,
        doc: Vec::new(),
        ..Network::default()
    };
    add_var(&mut net, NodeId(0), "t", Expr::Const(0.0), false);
    add_var(&mut net, NodeId(0), "dt", Expr::Const(0.0), false);
    let gamma = add_var(&mut net, NodeId(0), "gamma", Expr::Const(GAMMA), false);
    let mu = add_var(&mut net, NodeId(0), "mu", Expr::Const(MU), false);
    let k = add_var(&mut net, NodeId(0), "k", Expr::Const(K), false);
    let mut xy = Vec::new();
    for i in 0..N {
        net.nodes.push(Node { path: format!("osc{i}"), parent: Some(NodeId(0)), span: Span::DUMMY, doc: Vec::new() });
        let node = NodeId(net.nodes.len() as u32 - 1);
        let (x0, y0) = init(i);
        let x = add_var(&mut net, node, "x", Expr::Const(x0), true);
        let y = add_var(&mut net, node, "y", Expr::Const(y0), true);
        let w = add_var(&mut net, node, "omega", Expr::Const(omega(i)), false);
        let r2 = add_var(
            &mut net,
            node,
            "r2",
            bin(BinOp::Add, bin(BinOp::Mul, var(x), var(x)), bin(BinOp::Mul, var(y), var(y))),
            false,
        );
        let a = add_var(&mut net, node, "a", bin(BinOp::Mul, var(gamma), bin(BinOp::Sub, var(mu), var(r2))), false);
        let dx = bin(BinOp::Sub, bin(BinOp::Mul, var(a), var(x)), bin(BinOp::Mul, var(w), var(y)));
        let dy = bin(BinOp::Add, bin(BinOp::Mul, var(a), var(y)), bin(BinOp::Mul, var(w), var(x)));
        add_action(&mut net, x, dx, format!("osc{i}.x'"));
        add_action(&mut net, y, dy, format!("osc{i}.y'"));
        xy.push((x, y));
    }
    for i in 0..N {
        let (xp, _) = xy[(i + N - 1) % N];
        let (x, _) = xy[i];
        let e = bin(BinOp::Mul, var(k), bin(BinOp::Sub, var(xp), var(x)));
        add_action(&mut net, x, e, format!("ring{i}"));
    }
    (net, xy)
}

/// The same equations by hand: `s` holds x0, y0, x1, y1, ...
fn deriv(s: &[f64], d: &mut [f64]) {
    for i in 0..N {
        let (x, y) = (s[2 * i], s[2 * i + 1]);
        let xp = s[2 * ((i + N - 1) % N)];
        let w = omega(i);
        let r2 = x * x + y * y;
        let a = GAMMA * (MU - r2);
        d[2 * i] = (a * x - w * y) + K * (xp - x);
        d[2 * i + 1] = a * y + w * x;
    }
}

fn hand_run(steps: u64) -> Vec<f64> {
    let n = 2 * N;
    let mut y = vec![0.0; n];
    for i in 0..N {
        (y[2 * i], y[2 * i + 1]) = init(i);
    }
    let (mut y0, mut k1, mut k2, mut k3, mut k4) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let h = std::hint::black_box(H);
    let (h2, h6) = (0.5 * h, h / 6.0);
    for _ in 0..steps {
        y0.copy_from_slice(&y);
        deriv(&y, &mut k1);
        (0..n).for_each(|i| y[i] = y0[i] + h2 * k1[i]);
        deriv(&y, &mut k2);
        (0..n).for_each(|i| y[i] = y0[i] + h2 * k2[i]);
        deriv(&y, &mut k3);
        (0..n).for_each(|i| y[i] = y0[i] + h * k3[i]);
        deriv(&y, &mut k4);
        (0..n).for_each(|i| y[i] = y0[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    y
}

/// Final states and the seconds spent stepping (compile and begin excluded).
fn vm_run(net: &Network, xy: &[(VarId, VarId)], steps: u64) -> Result<(Vec<f64>, f64), String> {
    let program = compile(net).map_err(|e| format!("compile failed: {:?}", e.first().map(|d| &d.message)))?;
    if std::env::var_os("TENSILE_BENCH_LISTING").is_some() {
        eprintln!("{program}");
    }
    let mut r = Runner::new(Arc::new(program), Method::RungeKutta, 1);
    r.begin(0.0).map_err(|d| d.message)?;
    let h = std::hint::black_box(H);
    let t = Instant::now();
    for _ in 0..steps {
        r.step(h).map_err(|d| d.message)?;
    }
    let secs = t.elapsed().as_secs_f64();
    Ok((xy.iter().flat_map(|&(x, y)| [r.value(x), r.value(y)]).collect(), secs))
}

/// Runs the language benchmark and returns its printable report.
pub fn lang_bench(quick: bool) -> String {
    let steps: u64 = if quick { 10_000 } else { 100_000 };
    let (net, xy) = network();
    let mut out = String::new();
    // Alternate the two runs and keep the fastest of each: the machine may be shared.
    let rounds = if quick { 1 } else { 5 };
    let (mut t_vm, mut t_hand) = (f64::INFINITY, f64::INFINITY);
    let (mut compiled, mut hand) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (c, t) = match vm_run(&net, &xy, steps) {
            Ok(v) => v,
            Err(e) => return format!("language benchmark failed: {e}\n"),
        };
        (compiled, t_vm) = (c, t_vm.min(t));
        let t = Instant::now();
        hand = hand_run(steps);
        t_hand = t_hand.min(t.elapsed().as_secs_f64());
    }
    let diff = compiled.iter().zip(&hand).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let ns = |s: f64| s * 1e9 / steps as f64;
    let _ = writeln!(
        out,
        "language benchmark: Hopf ring, {N} oscillators ({} states), RK4, h = {H}, {steps} steps, best of {rounds}",
        2 * N
    );
    let _ = writeln!(out, "  compiled (register VM): {:8.3} s  {:9.1} ns/step", t_vm, ns(t_vm));
    let _ = writeln!(out, "  hand-written Rust:      {:8.3} s  {:9.1} ns/step", t_hand, ns(t_hand));
    let _ = writeln!(out, "  ratio compiled/hand:    {:8.2}x", t_vm / t_hand);
    let verdict = if diff <= 1e-9 { "agree" } else { "DISAGREE" };
    let _ = writeln!(out, "  max |difference| of final states: {diff:.3e} ({verdict})");
    out
}
