//! Loading budgets and the former build-time blow-ups. Each legitimate former blow-up loads
//! quickly (expressions are a shared DAG) and its value is checked against a computation
//! done here: the same f64 operations in the same order, or the analytic derivative. The
//! broken ones stop with their budget's coded error (their golden diagnostics are in
//! `tests/ui/budget_*`); here the `--limit` overrides and their boundaries.

use std::sync::Arc;
use std::time::Instant;
use tensile::ir::{Instr, Program};
use tensile::model::network::Network;
use tensile::model::{load_str, LoadOptions};
use tensile::source::SourceMap;

fn load(src: &str, opts: &LoadOptions) -> Result<Network, String> {
    let mut map = SourceMap::new();
    load_str(&mut map, "test.cdn", src, opts).map_err(|ds| tensile::diagnostic::render(&map, &ds, false))
}

/// Loads and compiles `src` and gives `path`'s value at `t0` with the program, the time taken
/// checked against `secs` (generous: the machine may be loaded).
fn value_at(src: &str, path: &str, t0: f64, secs: f64) -> (f64, Program) {
    let start = Instant::now();
    let net = load(src, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let p = tensile::compile::compile(&net).expect("compiles");
    let mut r = tensile::integrate::Runner::new(Arc::new(p.clone()), net.method, 1);
    r.begin(t0).expect("begins");
    let took = start.elapsed().as_secs_f64();
    assert!(took < secs, "took {took} s");
    (r.value(net.find(path).expect(path)), p)
}

fn instructions(p: &Program) -> usize {
    p.init.code.len() + p.stage.code.len() + p.post.code.len()
}

#[test]
fn twenty_four_squares_are_twenty_four_products() {
    let (x, p) = value_at(&format!("x = \"1.0001{}\"\n", "²".repeat(24)), "x", 0.0, 5.0);
    let mut want = 1.0001f64;
    for _ in 0..24 {
        want *= want;
    }
    assert_eq!(x, want);
    assert!(instructions(&p) < 40, "{}", p);
}

#[test]
fn a_function_nested_sixteen_deep_is_inlined_once_per_level() {
    let mut call = "t".to_string();
    for _ in 0..16 {
        call = format!("f({call})");
    }
    let src = format!("f(x) = \"x * x + x\"\ny = \"{call}\"\n");
    let (y, p) = value_at(&src, "y", 0.001, 5.0);
    let mut want = 0.001f64;
    for _ in 0..16 {
        want = want * want + want;
    }
    assert_eq!(y, want);
    assert!(instructions(&p) <= 2 * 16 + 4, "{}", p);
}

/// a0 = sin t, a_k = a_{k-1}²: a5 = sin^32 t, so a5' = 32 sin^31 t cos t.
#[test]
fn a_derivative_through_an_algebraic_chain_grows_linearly() {
    let chain = |n: usize| {
        let mut s = "a0 = \"sin(t)\"\n".to_string();
        (1..=n).for_each(|k| s += &format!("a{k} = \"a{} * a{}\"\n", k - 1, k - 1));
        s + &format!("y = \"a{n}'\"\n")
    };
    let (y, _) = value_at(&chain(5), "y", 1.0, 5.0);
    let want = 32.0 * 1f64.sin().powi(31) * 1f64.cos();
    assert!((y - want).abs() <= 1e-12 * want.abs(), "{y} against {want}");
    // Forty levels: 2^40 terms written out, a few hundred instructions as a DAG.
    let (_, p) = value_at(&chain(39), "y", 1.0, 5.0);
    assert!(instructions(&p) < 1000, "{} instructions", instructions(&p));
}

/// sin t cos t = sin(2t) / 2, whose tenth derivative is 2^9 sin(2t + 5π) = -512 sin 2t.
#[test]
fn ten_primes_of_a_product() {
    let src = format!("a = \"sin(t) * cos(t)\"\nx = \"a{}\"\n", "'".repeat(10));
    let (x, _) = value_at(&src, "x", 0.3, 5.0);
    let want = -512.0 * 0.6f64.sin();
    assert!((x - want).abs() <= 1e-9 * want.abs(), "{x} against {want}");
}

#[test]
fn a_sum_of_700_000_terms_loads_without_a_deep_stack() {
    let src = format!("s = \"{}\"\n", vec!["t"; 700_000].join(" + "));
    let (s, _) = value_at(&src, "s", 0.5, 60.0);
    assert_eq!(s, 350_000.0);
}

#[test]
fn a_shared_argument_is_computed_once() {
    // The argument is lowered once and read four times: one sin, one cos, one product.
    let src = "g(u) = \"u + u + u + u\"\ny = \"g(sin(t) * cos(t))\"\n";
    let (y, p) = value_at(src, "y", 0.7, 5.0);
    let u = 0.7f64.sin() * 0.7f64.cos();
    assert_eq!(y, u + u + u + u);
    // `y` is computed in each block that needs it (init and post); within a block once.
    let mut computed = 0;
    for code in [&p.init.code, &p.stage.code, &p.post.code] {
        let calls = code.iter().filter(|i| matches!(i, Instr::Call1 { .. })).count();
        assert!(calls == 0 || calls == 2, "{calls} calls in a block: {p}");
        assert!(calls == 0 || code.len() <= 6, "{p}");
        computed += usize::from(calls == 2);
    }
    assert!(computed >= 1, "{p}");
}

#[test]
fn limits_are_overridable_at_their_boundary() {
    let src = "node \"n{1:10}\" { }\nedge from \"n{1:10}\" to \"n{1:10}\" { }\n";
    let mut opts = LoadOptions::default();
    opts.limits.set("edges=100").unwrap();
    assert!(load(src, &opts).is_ok());
    opts.limits.set("edges=99").unwrap();
    let e = load(src, &opts).unwrap_err();
    assert!(e.contains("[E283]") && e.contains("100 exceeds the `edges` budget of 99"), "{e}");
    assert!(e.contains("--limit edges=N"), "{e}");
    let m = "x = \"zeros(10, 10)\"\n";
    opts.limits.set("matrix_elements=100").unwrap();
    assert!(load(m, &opts).is_ok());
    opts.limits.set("matrix_elements=99").unwrap();
    assert!(load(m, &opts).unwrap_err().contains("[E280]"));
    opts.limits.set("variables=99").unwrap();
    opts.limits.set("matrix_elements=100").unwrap();
    assert!(load(m, &opts).unwrap_err().contains("[E281]"));
}

#[test]
fn the_instruction_budget_stops_compile() {
    let src = "x = 1\nx' = \"-x\"\ny = \"sin(x) + cos(x)\"\n";
    let mut opts = LoadOptions::default();
    opts.limits.set("instructions=2").unwrap();
    let net = load(src, &opts).unwrap();
    let e = tensile::compile::compile(&net).err().expect("over budget");
    assert_eq!(e[0].code, "E320");
    opts.limits.set("instructions=1000").unwrap();
    assert!(tensile::compile::compile(&load(src, &opts).unwrap()).is_ok());
}

#[test]
fn the_limit_flag_reaches_the_load() {
    let dir = crate::common::scratch("budget_flag");
    let file = dir.join("e.cdn");
    std::fs::write(&file, "node \"n{1:10}\" { }\nedge from \"n{1:10}\" to \"n{1:10}\" { }\n").unwrap();
    let f = file.to_str().unwrap();
    let ok = crate::common::tensile(&["check", "--limit", "edges=100", f]);
    assert!(ok.status.success(), "{}", crate::common::stderr(&ok));
    let over = crate::common::tensile(&["check", "--limit", "edges=99", f]);
    assert_eq!(over.status.code(), Some(1));
    assert!(crate::common::stderr(&over).contains("E283"));
    let bad = crate::common::tensile(&["check", "--limit", "edge=3", f]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(crate::common::stderr(&bad).contains("unknown limit `edge`"), "{}", crate::common::stderr(&bad));
}
