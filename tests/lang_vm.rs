//! Tests of compile, vm and integrate: integrator order, analytic solutions, direct-action
//! semantics, per-stage `t`/`dt`, draws, once/in variables, compile and runtime errors, and a
//! property test of the compiled expressions against a reference evaluator written here.

use proptest::prelude::*;
use std::sync::Arc;
use tensile::compile::compile;
use tensile::integrate::Runner;
use tensile::ir::{BinOp, Expr, Func, Term, UnOp};
use tensile::model::network::{Action, ActionKind, Flags, Method, Network, Node, NodeId, VarId, Variable};
use tensile::source::{FileId, Span};

/// A network under construction; every variable and action gets its own span.
pub(crate) struct B {
    pub(crate) net: Network,
    pos: usize,
}

impl B {
    pub(crate) fn new() -> B {
        let root = Node { path: String::new(), parent: None, span: Span::DUMMY, doc: vec![] };
        let net = Network {
            nodes: vec![root],
            variables: vec![],
            actions: vec![],
            method: Method::RungeKutta,
            method_declared: true,
            rand_count: 0,
            doc: vec![],
            ..Network::default()
        };
        let mut b = B { net, pos: 0 };
        b.flagged("t", c(0.0), Flags::default());
        b.flagged("dt", c(0.0), Flags::default());
        b
    }
    pub(crate) fn span(&mut self) -> Span {
        self.pos += 10;
        Span::new(FileId(0), self.pos, self.pos + 5)
    }
    pub(crate) fn flagged(&mut self, name: &str, expr: Expr, flags: Flags) -> VarId {
        let span = self.span();
        let v = Variable {
            name: name.into(),
            path: name.into(),
            node: NodeId(0),
            expr,
            flags,
            span,
            doc: vec![],
            element: None,
            constraint: None,
        };
        self.net.variables.push(v);
        VarId(self.net.variables.len() as u32 - 1)
    }
    pub(crate) fn var(&mut self, name: &str, expr: Expr) -> VarId {
        self.flagged(name, expr, Flags::default())
    }
    pub(crate) fn state(&mut self, name: &str, init: Expr) -> VarId {
        self.flagged(name, init, Flags { integrated: true, ..Flags::default() })
    }
    pub(crate) fn act(&mut self, target: VarId, kind: ActionKind, expr: Expr) -> Span {
        let span = self.span();
        self.net.actions.push(Action { target, kind, expr, span, origin: "test".into(), gate: None });
        span
    }
    pub(crate) fn deriv(&mut self, target: VarId, expr: Expr) -> Span {
        self.act(target, ActionKind::Derivative, expr)
    }
    pub(crate) fn rand(&mut self) -> Expr {
        self.net.rand_count += 1;
        Expr::Rand(self.net.rand_count - 1)
    }
    pub(crate) fn run(&self, method: Method, seed: u64) -> Runner {
        let p = compile(&self.net).unwrap_or_else(|e| panic!("compile failed: {e:?}"));
        let mut r = Runner::new(Arc::new(p), method, seed);
        r.begin(0.0).expect("begin");
        r
    }
}

pub(crate) fn c(x: f64) -> Expr {
    Expr::Const(x)
}
pub(crate) fn v(id: VarId) -> Expr {
    Expr::Var(id)
}
pub(crate) fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, a, b)
}
pub(crate) fn mul(a: Expr, b: Expr) -> Expr {
    bin(BinOp::Mul, a, b)
}
pub(crate) fn add(a: Expr, b: Expr) -> Expr {
    bin(BinOp::Add, a, b)
}
pub(crate) fn sub(a: Expr, b: Expr) -> Expr {
    bin(BinOp::Sub, a, b)
}
pub(crate) fn neg(a: Expr) -> Expr {
    Expr::Unary(UnOp::Neg, a)
}

/// x' = -x from 1, integrated to t = 1 with step h: |x(1) - e^-1|.
fn decay_error(method: Method, h: f64) -> f64 {
    let mut b = B::new();
    let x = b.state("x", c(1.0));
    b.deriv(x, neg(v(x)));
    let mut r = b.run(method, 0);
    let n = (1.0 / h).round() as u64;
    (0..n).for_each(|_| r.step(h).unwrap());
    assert_eq!(r.time(), 1.0, "t_n = n*h without drift");
    (r.value(x) - libm::exp(-1.0)).abs()
}

#[test]
fn rk4_is_fourth_order() {
    let (e1, e2, e3) = (
        decay_error(Method::RungeKutta, 0.1),
        decay_error(Method::RungeKutta, 0.05),
        decay_error(Method::RungeKutta, 0.025),
    );
    assert!(e1 < 1e-5, "{e1}");
    for ratio in [e1 / e2, e2 / e3] {
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}

#[test]
fn euler_is_first_order() {
    let (e1, e2) = (decay_error(Method::Euler, 0.01), decay_error(Method::Euler, 0.005));
    let ratio = e1 / e2;
    assert!((1.9..2.1).contains(&ratio), "ratio {ratio}");
    // Hand computation: (1 - h)^n for Euler.
    assert!((e1 - (libm::exp(-1.0) - libm::pow(0.99, 100.0)).abs()).abs() < 1e-14);
}

#[test]
fn harmonic_oscillator_follows_cos() {
    let mut b = B::new();
    let x = b.state("x", c(1.0));
    let vv = b.state("v", c(0.0));
    b.deriv(x, v(vv));
    b.deriv(vv, neg(v(x)));
    let mut r = b.run(Method::RungeKutta, 0);
    for n in 1..=1000 {
        r.step(0.01).unwrap();
        let t = n as f64 * 0.01;
        assert!((r.value(x) - libm::cos(t)).abs() < 1e-8, "x at {t}");
        assert!((r.value(vv) + libm::sin(t)).abs() < 1e-8, "v at {t}");
    }
}

#[test]
fn hopf_oscillator_settles_on_its_limit_cycle() {
    let mut b = B::new();
    let w = 2.0 * std::f64::consts::PI;
    let x = b.state("x", c(0.1));
    let y = b.state("y", c(0.0));
    let r2 = b.var("r2", add(mul(v(x), v(x)), mul(v(y), v(y))));
    let a = b.var("a", mul(c(1.0), sub(c(1.0), v(r2))));
    b.deriv(x, sub(mul(v(a), v(x)), mul(c(w), v(y))));
    b.deriv(y, add(mul(v(a), v(y)), mul(c(w), v(x))));
    let mut r = b.run(Method::RungeKutta, 0);
    let h = 1e-3;
    let mut ups = Vec::new();
    let mut last = r.value(x);
    for _ in 0..20_000 {
        r.step(h).unwrap();
        let now = r.value(x);
        if last < 0.0 && now >= 0.0 {
            ups.push(r.time() - h * now / (now - last));
        }
        last = now;
    }
    let radius = libm::hypot(r.value(x), r.value(y));
    assert!((radius - 1.0).abs() < 1e-6, "radius {radius}");
    assert!((r.value(r2) - radius * radius).abs() < 1e-12, "r2 is consistent after the step");
    let late: Vec<f64> = ups.iter().copied().filter(|&t| t > 10.0).collect();
    let period = (late[late.len() - 1] - late[0]) / (late.len() - 1) as f64;
    assert!((period - 1.0).abs() < 1e-4, "period {period}");
}

#[test]
fn direct_actions_add_and_overwrite_in_order() {
    let mut b = B::new();
    let x = b.state("x", c(2.0));
    b.deriv(x, c(1.0));
    let sum = b.var("sum", c(99.0));
    b.act(sum, ActionKind::Add, c(2.0));
    b.act(sum, ActionKind::Add, mul(c(3.0), v(x)));
    let mixed = b.var("mixed", c(99.0));
    // Reads `chain`, declared later: order comes from dependencies, not declaration.
    let chain = b.var("chain", c(99.0));
    b.act(mixed, ActionKind::Add, c(1.0));
    b.act(mixed, ActionKind::Assign, add(v(chain), c(10.0)));
    b.act(mixed, ActionKind::Add, v(x));
    b.act(chain, ActionKind::Assign, c(5.0));
    b.act(chain, ActionKind::Assign, c(7.0));
    let mut r = b.run(Method::RungeKutta, 0);
    // At begin: x = 2.
    assert_eq!(r.value(sum), 2.0 + 3.0 * 2.0);
    assert_eq!(r.value(chain), 7.0);
    assert_eq!(r.value(mixed), 7.0 + 10.0 + 2.0);
    r.step(0.5).unwrap();
    // x' = 1: x = 2.5 after the step, values consistent with it.
    assert_eq!(r.value(x), 2.5);
    assert_eq!(r.value(sum), 2.0 + 3.0 * 2.5);
    assert_eq!(r.value(mixed), 17.0 + 2.5);
}

#[test]
fn t_and_dt_per_stage() {
    let mut b = B::new();
    let xdt = b.state("xdt", c(0.0));
    b.deriv(xdt, v(VarId(1)));
    let xt = b.state("xt", c(0.0));
    b.deriv(xt, mul(v(VarId(0)), v(VarId(0))));
    let dtv = b.var("dtv", v(VarId(1)));
    let tv = b.var("tv", v(VarId(0)));
    let h = 0.1;
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!((r.value(dtv), r.value(tv)), (0.0, 0.0));
    r.step(h).unwrap();
    // k1 = h, k2 = k3 = h/2, k4 = h: h/6 (h + h + h + h).
    assert!((r.value(xdt) - 4.0 * h * h / 6.0).abs() < 1e-16);
    assert_eq!((r.value(dtv), r.value(tv)), (h, h));
    // x' = t^2 is integrated exactly by Simpson's rule (stage times tn, tn+h/2, tn+h).
    for _ in 1..10 {
        r.step(h).unwrap();
    }
    assert!((r.value(xt) - 1.0 / 3.0).abs() < 1e-14);
    let mut e = b.run(Method::Euler, 0);
    e.step(h).unwrap();
    e.step(h).unwrap();
    // Euler: dt = h at its single stage; x' = t^2 uses t = tn: 0 then h^2.
    assert!((e.value(xdt) - 2.0 * h * h).abs() < 1e-16);
    assert!((e.value(xt) - h * h * h).abs() < 1e-16);
}

fn rand_net() -> (B, VarId, VarId) {
    let mut b = B::new();
    let d = b.rand();
    let rv = b.var("r", d.clone());
    let s = b.state("s", c(0.0));
    b.deriv(s, d);
    (b, rv, s)
}

#[test]
fn draws_are_seeded_and_constant_within_a_step() {
    let (b, rv, s) = rand_net();
    let seq = |seed| {
        let mut r = b.run(Method::RungeKutta, seed);
        let mut out = vec![r.value(rv)];
        for _ in 0..5 {
            let before = r.value(rv);
            let s0 = r.value(s);
            r.step(0.1).unwrap();
            // s' = rand: every stage saw the draw made before the step.
            assert!((r.value(s) - s0 - 0.1 * before).abs() < 1e-15);
            out.push(r.value(rv));
        }
        out
    };
    let (a, a2, other) = (seq(7), seq(7), seq(8));
    assert_eq!(a, a2);
    assert_ne!(a, other);
    assert!(a.iter().all(|x| (0.0..=1.0).contains(x)));
    assert!(a.windows(2).all(|w| w[0] != w[1]), "a new draw after every step");
}

#[test]
fn once_frozen_and_input_persists() {
    let mut b = B::new();
    let once = b.flagged("o", add(v(VarId(0)), c(1.0)), Flags { once: true, ..Flags::default() });
    let u = b.flagged("u", c(3.0), Flags { input: true, ..Flags::default() });
    let x = b.state("x", c(0.0));
    b.deriv(x, v(u));
    let twice = b.var("twice", mul(c(2.0), v(u)));
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!(r.value(u), 3.0);
    r.step(0.5).unwrap();
    assert_eq!(r.value(x), 1.5);
    r.set_value(u, 5.0);
    r.step(0.5).unwrap();
    r.step(0.5).unwrap();
    assert_eq!(r.value(u), 5.0);
    assert_eq!(r.value(x), 1.5 + 5.0);
    assert_eq!(r.value(twice), 10.0);
    assert_eq!(r.value(once), 1.0, "once: t + 1 at begin");
}

#[test]
fn initial_values_in_dependency_order_and_derivative_reads() {
    let mut b = B::new();
    let x = b.state("x", c(0.0));
    let p = b.var("p", mul(c(2.0), c(0.0)));
    let q = b.var("q", c(3.0));
    b.net.variables[x.0 as usize].expr = v(p);
    b.net.variables[p.0 as usize].expr = mul(c(2.0), v(q));
    b.deriv(x, neg(v(x)));
    let slope = b.var("slope", Expr::Deriv(x));
    let mut r = b.run(Method::RungeKutta, 0);
    assert_eq!(r.value(x), 6.0);
    assert_eq!(r.value(slope), -6.0);
    r.step(0.1).unwrap();
    assert_eq!(r.value(slope), -r.value(x));
}

pub(crate) fn compile_err(b: &B) -> Vec<tensile::diagnostic::Diagnostic> {
    match compile(&b.net) {
        Ok(_) => panic!("expected a compile error"),
        Err(e) => e,
    }
}

#[test]
fn algebraic_loop_names_both_variables() {
    let mut b = B::new();
    let a = b.var("alpha", c(0.0));
    let bb = b.var("beta", mul(v(a), c(2.0)));
    b.net.variables[a.0 as usize].expr = add(v(bb), c(1.0));
    let x = b.state("x", c(0.0));
    b.deriv(x, v(a));
    let errs = compile_err(&b);
    assert_eq!(errs.len(), 1);
    let d = &errs[0];
    assert_eq!(d.code, "E301");
    assert!(d.message.contains("alpha") && d.message.contains("beta"), "{}", d.message);
    let spans: Vec<Span> = d.labels.iter().map(|l| l.span).collect();
    assert!(spans.contains(&b.net.var(a).span) && spans.contains(&b.net.var(bb).span));
}

#[test]
fn other_compile_errors() {
    let mut b = B::new();
    let x = b.state("x", c(0.0));
    let a = b.var("a", c(1.0));
    b.act(x, ActionKind::Add, c(1.0));
    b.var("bad", Expr::Deriv(a));
    let codes: Vec<&str> = compile_err(&b).iter().map(|d| d.code).collect();
    assert_eq!(codes, vec!["E303", "E304"]);
}

#[test]
fn blow_up_reports_e401_with_path_and_equation() {
    let mut b = B::new();
    let x = b.state("x", c(1.0));
    let eq = b.deriv(x, mul(v(x), v(x)));
    let mut r = b.run(Method::RungeKutta, 0);
    let err = (0..1000).find_map(|_| r.step(0.01).err()).expect("x = 1/(1-t) blows up at t = 1");
    assert_eq!(err.code, "E401");
    assert!(err.message.contains("`x`"), "{}", err.message);
    assert_eq!(err.span(), eq);
    assert!(r.time() > 0.9 && r.time() < 1.2, "{}", r.time());
    assert_eq!(r.step(0.01).unwrap_err().code, "E401");

    let mut b = B::new();
    let y = b.state("y", c(0.0));
    b.deriv(y, bin(BinOp::Div, c(1.0), c(0.0)));
    let mut r = b.run(Method::Euler, 0);
    let err = r.step(0.1).unwrap_err();
    assert!(err.message.contains("`y`") && err.message.contains("0.1"), "{}", err.message);
}

#[test]
fn listing_shows_each_block() {
    let mut b = B::new();
    let x = b.state("x", c(1.0));
    let k = b.flagged("k", c(0.5), Flags { input: true, ..Flags::default() });
    b.deriv(x, neg(mul(v(k), v(x))));
    let p = compile(&b.net).unwrap();
    let text = p.to_string();
    // Hand-written expectation: stage = one product into a temporary, then its negation.
    assert!(text.contains("stage: 2 instructions"), "{text}");
    assert!(text.contains("tmp0 = mul k, x") && text.contains("x' = neg tmp0"), "{text}");
    assert_eq!(p.states.len(), 1);
    assert_eq!(p.stage.spans.len(), 1);
}

#[test]
fn language_benchmark_agrees() {
    let o = crate::common::tensile(&["bench", "lang", "--quick"]);
    let report = crate::common::stdout(&o);
    assert!(report.contains("(agree)"), "{report}");
}

#[test]
#[ignore]
fn language_benchmark_full() {
    println!("{}", crate::common::stdout(&crate::common::tensile(&["bench", "lang"])));
}

// ---- property test: compiled expressions against a reference evaluator ----

const FUNCS: &[(Func, usize)] = &[
    (Func::Sin, 1),
    (Func::Cos, 1),
    (Func::Tan, 1),
    (Func::Asin, 1),
    (Func::Acos, 1),
    (Func::Atan, 1),
    (Func::Sinh, 1),
    (Func::Cosh, 1),
    (Func::Tanh, 1),
    (Func::Exp, 1),
    (Func::Exp2, 1),
    (Func::Ln, 1),
    (Func::Log10, 1),
    (Func::Sqrt, 1),
    (Func::Invsqrt, 1),
    (Func::Abs, 1),
    (Func::Floor, 1),
    (Func::Ceil, 1),
    (Func::Round, 1),
    (Func::Erf, 1),
    (Func::Sign, 1),
    (Func::Atan2, 2),
    (Func::Pow, 2),
    (Func::Csign, 2),
    (Func::Hypot, 1),
    (Func::Hypot, 2),
    (Func::Min, 1),
    (Func::Min, 2),
    (Func::Max, 1),
    (Func::Max, 2),
    (Func::Clip, 3),
    (Func::Cycle, 3),
    (Func::Lerp, 3),
];
const BINS: &[BinOp] = &[
    BinOp::Pow,
    BinOp::Mul,
    BinOp::Div,
    BinOp::Mod,
    BinOp::Add,
    BinOp::Sub,
    BinOp::Lt,
    BinOp::Gt,
    BinOp::Le,
    BinOp::Ge,
    BinOp::Eq,
    BinOp::Ne,
    BinOp::And,
    BinOp::Or,
];
const VALUES: &[f64] = &[0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.5, -2.5, 3.0, 1e-12, 7.25, -13.0, f64::INFINITY];

fn truth(x: f64) -> bool {
    !(x.abs() < 1e-11)
}
fn f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// The reference semantics (reference sections 2.1 and 2.3), straight from the text.
fn eval(e: &Expr, vars: &[f64]) -> f64 {
    match e.term() {
        Term::Const(x) => *x,
        Term::Var(id) => vars[id.0 as usize],
        Term::Unary(UnOp::Neg, a) => -eval(a, vars),
        Term::Unary(UnOp::Plus, a) => eval(a, vars),
        Term::Unary(UnOp::Not, a) => f(!truth(eval(a, vars))),
        Term::Binary(op, a, b) => {
            let (a, b) = (eval(a, vars), eval(b, vars));
            match op {
                BinOp::Pow => libm::pow(a, b),
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                // codyn-language.md 2.1: fmod, then + y if negative.
                BinOp::Mod => {
                    let r = libm::fmod(a, b);
                    if r < 0.0 {
                        r + b
                    } else {
                        r
                    }
                }
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Lt => f(a < b),
                BinOp::Gt => f(a > b),
                BinOp::Le => f(a <= b),
                BinOp::Ge => f(a >= b),
                BinOp::Eq => f((a - b).abs() < 1e-11),
                BinOp::Ne => f(!((a - b).abs() < 1e-11)),
                BinOp::And => f(truth(a) && truth(b)),
                BinOp::Or => f(truth(a) || truth(b)),
            }
        }
        Term::Cond(c, a, b) => {
            if truth(eval(c, vars)) {
                eval(a, vars)
            } else {
                eval(b, vars)
            }
        }
        Term::Call(func, args) => call(*func, &args.iter().map(|a| eval(a, vars)).collect::<Vec<_>>()),
        Term::Deriv(_) | Term::Rand(_) | Term::Delayed(_) | Term::BlockOut(..) | Term::Input(..) => unreachable!(),
    }
}

fn call(func: Func, a: &[f64]) -> f64 {
    use Func::*;
    match (func, a) {
        (Sin, [x]) => libm::sin(*x),
        (Cos, [x]) => libm::cos(*x),
        (Tan, [x]) => libm::tan(*x),
        (Asin, [x]) => libm::asin(*x),
        (Acos, [x]) => libm::acos(*x),
        (Atan, [x]) => libm::atan(*x),
        (Sinh, [x]) => libm::sinh(*x),
        (Cosh, [x]) => libm::cosh(*x),
        (Tanh, [x]) => libm::tanh(*x),
        (Exp, [x]) => libm::exp(*x),
        (Exp2, [x]) => libm::exp2(*x),
        (Ln, [x]) => libm::log(*x),
        (Log10, [x]) => libm::log10(*x),
        (Sqrt, [x]) => libm::sqrt(*x),
        (Invsqrt, [x]) => 1.0 / libm::sqrt(*x),
        (Abs, [x]) | (Hypot, [x]) => x.abs(),
        (Floor, [x]) => libm::floor(*x),
        (Ceil, [x]) => libm::ceil(*x),
        (Round, [x]) => libm::round(*x),
        (Erf, [x]) => libm::erf(*x),
        (Sign, [x]) => {
            if x.is_sign_negative() {
                -1.0
            } else {
                1.0
            }
        }
        (Min, [x]) | (Max, [x]) => *x,
        (Atan2, [y, x]) => libm::atan2(*y, *x),
        (Pow, [x, y]) => libm::pow(*x, *y),
        (Csign, [x, y]) => libm::copysign(*x, *y),
        (Hypot, [x, y]) => libm::hypot(*x, *y),
        (Min, [x, y]) => {
            if x < y {
                *x
            } else {
                *y
            }
        }
        (Max, [x, y]) => {
            if x > y {
                *x
            } else {
                *y
            }
        }
        (Clip, [x, lo, hi]) => {
            if x < lo {
                *lo
            } else if x > hi {
                *hi
            } else {
                *x
            }
        }
        (Cycle, [x, lo, hi]) => {
            if x > hi {
                lo + libm::fmod(x - lo, hi - lo)
            } else if x < lo {
                hi - libm::fmod(lo - x, hi - lo)
            } else {
                *x
            }
        }
        (Lerp, [a, lo, hi]) => lo + (hi - lo) * a,
        _ => unreachable!(),
    }
}

/// Variables 2, 3, 4 are the inputs a, b, c.
fn arb_expr() -> impl Strategy<Value = Expr> {
    let leaf =
        prop_oneof![prop::sample::select(VALUES).prop_map(Expr::Const), (2u32..5).prop_map(|i| Expr::Var(VarId(i))),];
    leaf.prop_recursive(5, 40, 3, |inner| {
        prop_oneof![
            (prop::sample::select(&[UnOp::Neg, UnOp::Plus, UnOp::Not][..]), inner.clone())
                .prop_map(|(op, a)| Expr::Unary(op, a)),
            (prop::sample::select(BINS), inner.clone(), inner.clone()).prop_map(|(op, a, b)| bin(op, a, b)),
            (inner.clone(), inner.clone(), inner.clone()).prop_map(|(c, a, b)| Expr::Cond(c, a, b)),
            (prop::sample::select(FUNCS), prop::collection::vec(inner, 3)).prop_map(|((func, n), mut args)| {
                args.truncate(n);
                Expr::Call(func, args)
            }),
        ]
    })
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]
    #[test]
    fn compiled_expressions_match_the_reference(e in arb_expr(), ins in prop::collection::vec(prop::sample::select(VALUES), 6)) {
        let mut b = B::new();
        let input = Flags { input: true, ..Flags::default() };
        let ids: Vec<VarId> = ["a", "b", "c"].iter().zip(&ins).map(|(n, x)| b.flagged(n, c(*x), input)).collect();
        let out = b.var("out", e.clone());
        let mut r = b.run(Method::RungeKutta, 0);
        let mut vars = vec![0.0, 0.0, ins[0], ins[1], ins[2]];
        prop_assert!(same(r.value(out), eval(&e, &vars)), "init: {} vs {}", r.value(out), eval(&e, &vars));
        for (k, id) in ids.iter().enumerate() {
            r.set_value(*id, ins[3 + k]);
            vars[2 + k] = ins[3 + k];
        }
        r.refresh();
        prop_assert!(same(r.value(out), eval(&e, &vars)), "post: {} vs {}", r.value(out), eval(&e, &vars));
    }
}

#[test]
fn host_writes_to_inputs_reach_dependents_after_refresh() {
    let mut map = tensile::source::SourceMap::new();
    let net =
        tensile::model::load_str(&mut map, "h.cdn", "x = 1 | in\ny = \"2 * x\"\nz = \"y + 1\"\n", &Default::default())
            .unwrap();
    let p = tensile::compile::compile(&net).unwrap();
    let mut r = tensile::integrate::Runner::new(std::sync::Arc::new(p), net.method, 1);
    r.begin(0.0).unwrap();
    r.set_value(net.find("x").unwrap(), 5.0);
    r.refresh();
    assert_eq!(r.value(net.find("y").unwrap()), 10.0);
    assert_eq!(r.value(net.find("z").unwrap()), 11.0);
    r.step(0.1).unwrap();
    assert_eq!(r.value(net.find("z").unwrap()), 11.0, "the host value persists across steps");
}
