//! cli/bench_lang: the language benchmark (compiled network on either engine vs hand-written
//! Rust).
//!
//! Owns: a Hopf ring of n oscillators built directly as a [`Network`] value, the same
//! equations written by hand in plain Rust with the same RK4, and the report: the 36-ring on
//! the interpreter, on the JIT and by hand, with their ratios (the engines must give the same
//! bits; the hand-written loop agrees to 1e-9, it does the same operations in the same order
//! but may round constants differently), the JIT's compile time against the steps it saves,
//! and the time per step of rings of 36, 360 and 3 600 oscillators.

use crate::compile::compile;
use crate::integrate::{Engine, Executable, Runner};
use crate::ir::Program;
use crate::ir::{BinOp, Expr};
use crate::model::network::{Action, ActionKind, Flags, Method, Network, Node, NodeId, VarId, Variable};
use crate::source::Span;
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// Number of oscillators of the main comparison.
const N: usize = 36;
/// Step.
const H: f64 = 1e-3;
const GAMMA: f64 = 1.0;
const MU: f64 = 1.0;
const K: f64 = 0.2;

fn omega(i: usize) -> f64 {
    2.0 * std::f64::consts::PI * (1.0 + 0.01 * i as f64)
}

fn init(i: usize, n: usize) -> (f64, f64) {
    let phi = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
    (0.5 * libm::cos(phi), 0.5 * libm::sin(phi))
}

fn var(v: VarId) -> Expr {
    Expr::Var(v)
}

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, a, b)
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

/// The Hopf ring of `n` oscillators as a network, with the (x, y) ids of every oscillator.
fn network(n: usize) -> (Network, Vec<(VarId, VarId)>) {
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
    for i in 0..n {
        net.nodes.push(Node { path: format!("osc{i}"), parent: Some(NodeId(0)), span: Span::DUMMY, doc: Vec::new() });
        let node = NodeId(net.nodes.len() as u32 - 1);
        let (x0, y0) = init(i, n);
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
    for i in 0..n {
        let (xp, _) = xy[(i + n - 1) % n];
        let (x, _) = xy[i];
        let e = bin(BinOp::Mul, var(k), bin(BinOp::Sub, var(xp), var(x)));
        add_action(&mut net, x, e, format!("ring{i}"));
    }
    (net, xy)
}

/// The same equations by hand: `s` holds x0, y0, x1, y1, ...
fn deriv(s: &[f64], d: &mut [f64]) {
    let n = s.len() / 2;
    for i in 0..n {
        let (x, y) = (s[2 * i], s[2 * i + 1]);
        let xp = s[2 * ((i + n - 1) % n)];
        let w = omega(i);
        let r2 = x * x + y * y;
        let a = GAMMA * (MU - r2);
        d[2 * i] = (a * x - w * y) + K * (xp - x);
        d[2 * i + 1] = a * y + w * x;
    }
}

fn hand_run(osc: usize, steps: u64) -> Vec<f64> {
    let n = 2 * osc;
    let mut y = vec![0.0; n];
    for i in 0..osc {
        (y[2 * i], y[2 * i + 1]) = init(i, osc);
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

/// One engine's run of a compiled ring.
struct EngineRun {
    /// Final (x, y) of every oscillator.
    states: Vec<f64>,
    /// Seconds stepping (preparing and begin excluded).
    secs: f64,
    /// Seconds preparing the blocks for the engine (the JIT's compile time).
    prepare: f64,
}

fn compile_ring(net: &Network) -> Result<Arc<Program>, String> {
    let program = compile(net).map_err(|e| format!("compile failed: {:?}", e.first().map(|d| &d.message)))?;
    if std::env::var_os("TENSILE_BENCH_LISTING").is_some() {
        eprintln!("{program}");
    }
    Ok(Arc::new(program))
}

fn engine_run(program: &Arc<Program>, xy: &[(VarId, VarId)], steps: u64, engine: Engine) -> Result<EngineRun, String> {
    let t = Instant::now();
    let exec = Arc::new(Executable::new(program, engine));
    let prepare = t.elapsed().as_secs_f64();
    if let Some(why) = exec.fallback() {
        return Err(why.to_string());
    }
    let mut r = Runner::with_executable(Arc::clone(program), Method::RungeKutta, 1, exec);
    r.begin(0.0).map_err(|d| d.message)?;
    let h = std::hint::black_box(H);
    let t = Instant::now();
    for _ in 0..steps {
        r.step(h).map_err(|d| d.message)?;
    }
    let secs = t.elapsed().as_secs_f64();
    Ok(EngineRun { states: xy.iter().flat_map(|&(x, y)| [r.value(x), r.value(y)]).collect(), secs, prepare })
}

/// The fastest of `rounds` interleaved runs of each: (VM, JIT or why not, hand seconds, hand
/// final states).
type Best = (EngineRun, Result<EngineRun, String>, f64, Vec<f64>);

fn best_of(osc: usize, steps: u64, rounds: usize) -> Result<Best, String> {
    let (net, xy) = network(osc);
    let program = compile_ring(&net)?;
    let keep = |best: Option<EngineRun>, new: EngineRun| match best {
        Some(b) if b.secs <= new.secs => EngineRun { prepare: b.prepare.min(new.prepare), ..b },
        Some(b) => EngineRun { prepare: b.prepare.min(new.prepare), ..new },
        None => new,
    };
    let (mut vm, mut jit, mut jit_err) = (None, None, None);
    let (mut t_hand, mut hand) = (f64::INFINITY, Vec::new());
    for _ in 0..rounds {
        vm = Some(keep(vm, engine_run(&program, &xy, steps, Engine::Vm)?));
        match engine_run(&program, &xy, steps, Engine::Jit) {
            Ok(j) => jit = Some(keep(jit, j)),
            Err(e) => jit_err = Some(e),
        }
        let t = Instant::now();
        hand = hand_run(osc, steps);
        t_hand = t_hand.min(t.elapsed().as_secs_f64());
    }
    let vm = vm.ok_or("no round ran")?;
    let jit = jit.ok_or_else(|| jit_err.unwrap_or_default());
    Ok((vm, jit, t_hand, hand))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs the language benchmark and returns its printable report.
pub fn lang_bench(quick: bool) -> String {
    let steps: u64 = if quick { 10_000 } else { 100_000 };
    let rounds = if quick { 1 } else { 5 };
    let mut out = String::new();
    let (vm, jit, t_hand, hand) = match best_of(N, steps, rounds) {
        Ok(b) => b,
        Err(e) => return format!("language benchmark failed: {e}\n"),
    };
    let ns = |s: f64| s * 1e9 / steps as f64;
    let _ = writeln!(
        out,
        "language benchmark: Hopf ring, {N} oscillators ({} states), RK4, h = {H}, {steps} steps, best of {rounds} interleaved",
        2 * N
    );
    let _ = writeln!(out, "  compiled, interpreter (vm): {:8.3} s  {:9.1} ns/step", vm.secs, ns(vm.secs));
    if let Ok(j) = &jit {
        let _ = writeln!(out, "  compiled, native (jit):     {:8.3} s  {:9.1} ns/step", j.secs, ns(j.secs));
    }
    let _ = writeln!(out, "  hand-written Rust:          {:8.3} s  {:9.1} ns/step", t_hand, ns(t_hand));
    let _ = writeln!(out, "  ratio vm/hand:              {:8.2}x", vm.secs / t_hand);
    match &jit {
        Ok(j) => {
            let goal = if j.secs / t_hand <= 1.5 { "goal <= 1.5x met" } else { "goal <= 1.5x MISSED" };
            let _ = writeln!(out, "  ratio jit/hand:             {:8.2}x   ({goal})", j.secs / t_hand);
            let _ = writeln!(out, "  ratio vm/jit:               {:8.2}x", vm.secs / j.secs);
            out += &payback(&vm, j, steps);
            let same = if bits(&vm.states) == bits(&j.states) { "bit-identical" } else { "DIFFER" };
            let _ = writeln!(out, "  final states, vm against jit: {same}");
        }
        Err(e) => {
            let _ = writeln!(out, "  jit: not available ({e})");
        }
    }
    let diff = vm.states.iter().zip(&hand).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let verdict = if diff <= 1e-9 { "agree" } else { "DISAGREE" };
    let _ = writeln!(out, "  max |difference| of final states, vm against hand: {diff:.3e} ({verdict})");
    out += &scaling(quick);
    out
}

/// The JIT's compile time against the time it saves per step.
fn payback(vm: &EngineRun, jit: &EngineRun, steps: u64) -> String {
    let saved = (vm.secs - jit.secs) / steps as f64;
    let after = if saved > 0.0 { format!("{:.0} steps", jit.prepare / saved) } else { "never".into() };
    format!(
        "  jit compile:                {:8.2} ms (vm preparation {:.2} ms); pays for itself after {after}\n",
        jit.prepare * 1e3,
        vm.prepare * 1e3
    )
}

/// Time per step of rings of 36, 360 and 3 600 oscillators on each engine and by hand.
fn scaling(quick: bool) -> String {
    let mut out = String::from("  scaling (ns per step, and per oscillator-step):\n");
    for osc in [36usize, 360, 3600] {
        let steps = (if quick { 360_000 } else { 3_600_000 } / osc as u64).max(10);
        let rounds = if quick { 1 } else { 3 };
        let Ok((vm, jit, hand, _)) = best_of(osc, steps, rounds) else {
            let _ = writeln!(out, "    {osc:5} oscillators: failed");
            continue;
        };
        let per = |s: f64| s * 1e9 / steps as f64;
        let cell = |s: f64| format!("{:10.0} ({:5.1})", per(s), per(s) / osc as f64);
        let jit_cell = jit.as_ref().map_or_else(|_| "n/a".to_string(), |j| cell(j.secs));
        let compile_ms = jit.as_ref().map_or(f64::NAN, |j| j.prepare * 1e3);
        let _ = writeln!(
            out,
            "    {osc:5} oscillators: vm {}  jit {}  hand {}  jit compile {compile_ms:.1} ms",
            cell(vm.secs),
            jit_cell,
            cell(hand)
        );
    }
    out
}
