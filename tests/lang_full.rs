//! The full language: matrices, indexing, built-ins, functions, derivatives of expressions,
//! vector states and indexed actions, each checked against hand computation or nalgebra.

use std::sync::Arc;
use tensile::integrate::Runner;
use tensile::model::network::Network;
use tensile::model::{load_str, LoadOptions};
use tensile::source::SourceMap;

fn build(src: &str) -> Network {
    let mut map = SourceMap::new();
    load_str(&mut map, "full.cdn", src, &LoadOptions::default())
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)))
}

fn runner(net: &Network) -> Runner {
    let p = tensile::compile::compile(net)
        .unwrap_or_else(|ds| panic!("{:?}", ds.iter().map(|d| &d.message).collect::<Vec<_>>()));
    let mut r = Runner::new(Arc::new(p), net.method, 1);
    r.begin(0.0).expect("begin");
    r
}

/// The elements of a (matrix) variable in column-major order, at t = 0.
fn elems(src: &str, name: &str) -> Vec<f64> {
    let net = build(src);
    let r = runner(&net);
    values_of(&net, &r, name)
}

fn values_of(net: &Network, r: &Runner, name: &str) -> Vec<f64> {
    let prefix = format!("{name}[");
    let ids: Vec<usize> = (0..net.variables.len())
        .filter(|&i| net.variables[i].path == name || net.variables[i].path.starts_with(&prefix))
        .collect();
    assert!(!ids.is_empty(), "no variable {name}");
    ids.iter().map(|&i| r.value(tensile::model::network::VarId(i as u32))).collect()
}

fn shape(src: &str, name: &str) -> (u32, u32) {
    let net = build(src);
    let v = net.variables.iter().find(|v| v.path.starts_with(&format!("{name}["))).expect("a matrix element");
    let e = v.element.expect("element info");
    (e.rows, e.cols)
}

#[test]
fn literals_are_column_major() {
    assert_eq!(elems(r#"A = "[1, 2; 3, 4]""#, "A"), [1.0, 3.0, 2.0, 4.0]);
    assert_eq!(shape(r#"A = "[1, 2, 3; 4, 5, 6]""#, "A"), (2, 3));
    let net = build(r#"A = "[1, 2; 3, 4]""#);
    let paths: Vec<&str> = net.variables.iter().skip(2).map(|v| v.path.as_str()).collect();
    assert_eq!(paths, ["A[0,0]", "A[1,0]", "A[0,1]", "A[1,1]"]);
}

#[test]
fn concatenation_of_blocks() {
    let src = r#"A = "[1, 2; 3, 4]"  B = "[5; 6]"  H = "[A, B]"  V = "[A; [7, 8]]"  N = "[[A], [B]]""#;
    assert_eq!(elems(src, "H"), [1.0, 3.0, 2.0, 4.0, 5.0, 6.0]);
    assert_eq!(shape(src, "V"), (3, 2));
    assert_eq!(elems(src, "V"), [1.0, 3.0, 7.0, 2.0, 4.0, 8.0]);
    assert_eq!(elems(src, "N"), [1.0, 3.0, 2.0, 4.0, 5.0, 6.0]);
}

#[test]
fn indexing_forms() {
    let src = r#"A = "[1, 2, 3; 4, 5, 6]"
        e = "A[1, 0]"  l = "A[3]"  col = "A[:, 1]"  sl = "A[0:2, 1:3]"  g = "A[[0, 5; 1, 2]]"  p = "A[[0, 1], [2, 0]]"  k = 2  c = "A[0, k]""#;
    assert_eq!(elems(src, "e"), [4.0]);
    assert_eq!(elems(src, "l"), [5.0], "linear index, column-major");
    assert_eq!(elems(src, "col"), [2.0, 5.0]);
    assert_eq!(elems(src, "sl"), [2.0, 5.0, 3.0, 6.0]);
    assert_eq!(shape(src, "g"), (2, 2), "a gather has the index matrix's shape");
    assert_eq!(elems(src, "g"), [1.0, 4.0, 6.0, 2.0]);
    assert_eq!(elems(src, "p"), [3.0, 4.0], "pairwise (row, col) picks");
    assert_eq!(elems(src, "c"), [3.0], "a constant variable is a static index");
}

#[test]
fn matrix_product_matches_nalgebra() {
    let a = nalgebra::DMatrix::from_fn(3, 4, |r, c| (r as f64 + 1.0) * 0.5 - c as f64 * 0.25);
    let b = nalgebra::DMatrix::from_fn(4, 2, |r, c| (r * 2 + c) as f64 - 1.5);
    let lit = |m: &nalgebra::DMatrix<f64>| {
        let rows: Vec<String> = (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)].to_string()).collect::<Vec<_>>().join(", "))
            .collect();
        format!("[{}]", rows.join("; "))
    };
    let src =
        format!(r#"A = "{}"  B = "{}"  C = "A * B"  D = "Aᵀ"  E = "transpose(B) * transpose(A)""#, lit(&a), lit(&b));
    let c = &a * &b;
    assert_eq!(elems(&src, "C"), c.as_slice());
    assert_eq!(elems(&src, "D"), a.transpose().as_slice());
    let e = elems(&src, "E");
    for (x, y) in e.iter().zip(c.transpose().as_slice()) {
        assert!((x - y).abs() < 1e-12);
    }
}

#[test]
fn elementwise_and_broadcast() {
    let src = r#"A = "[1, 2; 3, 4]"  r = "[10, 20]"  c = "[100; 200]"
        s = "A + 1"  ra = "A + r"  ca = "A .* c"  q = "A / [2, 4; 6, 8]"  m = "A > 2"  w = "A²""#;
    assert_eq!(elems(src, "s"), [2.0, 4.0, 3.0, 5.0]);
    assert_eq!(elems(src, "ra"), [11.0, 13.0, 22.0, 24.0]);
    assert_eq!(elems(src, "ca"), [100.0, 600.0, 200.0, 800.0]);
    assert_eq!(elems(src, "q"), [0.5, 0.5, 0.5, 0.5]);
    assert_eq!(elems(src, "m"), [0.0, 1.0, 0.0, 1.0]);
    assert_eq!(elems(src, "w"), [1.0, 9.0, 4.0, 16.0]);
}

#[test]
fn built_ins_on_matrices() {
    let src = r#"M = "[1, 2, 3; 4, 5, 6; 7, 8, 9]"  v = "[3; 4]"
        cs = "csum(M)"  rs = "rsum(M)"  tl = "tril(M)"  tu = "triu(M)"  d = "diag(M)"  dv = "diag(v)"
        z = "zeros(2, 3)"  z2 = "zeros(size(v))"  i = "eye(2)"  n = "length(M)"  sz = "size(M)"  s0 = "size(v, 0)"
        su = "sum(M)"  pr = "product(v)"  sq = "sqsum(v)"  nr = "hypot(v)"  mn = "min(M)"  mx = "max(M)"  vc = "vcat(v, v)"
        e2 = "max(v, [5; 1])"  sn = "sin([0, pi / 2])""#;
    assert_eq!(elems(src, "cs"), [6.0, 15.0, 24.0], "csum gives row totals (Codyn's meaning)");
    assert_eq!(elems(src, "rs"), [12.0, 15.0, 18.0], "rsum gives column totals");
    assert_eq!(elems(src, "tl"), [1.0, 4.0, 7.0, 0.0, 5.0, 8.0, 0.0, 0.0, 9.0]);
    assert_eq!(elems(src, "tu"), [1.0, 0.0, 0.0, 2.0, 5.0, 0.0, 3.0, 6.0, 9.0]);
    assert_eq!(elems(src, "d"), [1.0, 5.0, 9.0]);
    assert_eq!(elems(src, "dv"), [3.0, 0.0, 0.0, 4.0]);
    assert_eq!(shape(src, "z"), (2, 3));
    assert_eq!(shape(src, "z2"), (2, 1));
    assert_eq!(elems(src, "i"), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(elems(src, "n"), [9.0]);
    assert_eq!(elems(src, "sz"), [3.0, 3.0]);
    assert_eq!(elems(src, "s0"), [2.0]);
    assert_eq!(elems(src, "su"), [45.0]);
    assert_eq!(elems(src, "pr"), [12.0]);
    assert_eq!(elems("v = \"[3; 4]\"\ns = \"∑(v)\"\np = \"∏(v)\"", "s"), [7.0], "∑ is sum");
    assert_eq!(elems("v = \"[3; 4]\"\np = \"∏(v)\"", "p"), [12.0], "∏ is product");
    assert_eq!(elems(src, "sq"), [25.0]);
    assert_eq!(elems(src, "nr"), [5.0], "hypot of a vector is its norm");
    assert_eq!(elems(src, "mn"), [1.0]);
    assert_eq!(elems(src, "mx"), [9.0]);
    assert_eq!(elems(src, "vc"), [3.0, 4.0, 3.0, 4.0]);
    assert_eq!(elems(src, "e2"), [5.0, 4.0]);
    assert_eq!(elems(src, "sn"), [0.0, 1.0]);
}

#[test]
fn vector_state_decays_elementwise() {
    let net = build(r#"integrator { method = "runge-kutta" } k = "[1; 2; 3]"  x = "[1; 1; 1]"  x' = "-k .* x""#);
    let mut r = runner(&net);
    for _ in 0..1000 {
        r.step(0.001).expect("step");
    }
    let x = values_of(&net, &r, "x");
    for (i, xi) in x.iter().enumerate() {
        let exact = (-(i as f64 + 1.0)).exp();
        assert!((xi - exact).abs() < 1e-12, "x[{i}] = {xi}, exact {exact}");
    }
}

#[test]
fn indexed_derivative_and_direct_actions() {
    // Codyn tests/test_indices: a'[0, 2] = [2, 3] writes derivative elements 0 and 2 only.
    let net = build(
        r#"integrator { method = "euler" } a = "[0, 0, 0]"  a'[0, 2] = "[2, 3]"
        node "s1" { v = 5 } node "s2" { v = 7 } node "sink" { d = "[9; 9; 9]" }
        edge from "s1" to "sink" { d[0] <= "input.v" }
        edge from "s2" to "sink" { d[2] <= "input.v" }"#,
    );
    let mut r = runner(&net);
    assert_eq!(values_of(&net, &r, "sink.d"), [5.0, 0.0, 7.0], "untouched elements of a direct matrix read 0");
    r.step(0.1).expect("step");
    let a = values_of(&net, &r, "a");
    assert!((a[0] - 0.2).abs() < 1e-15 && a[1] == 0.0 && (a[2] - 0.3).abs() < 1e-15, "{a:?}");
}

#[test]
fn vector_equation_and_generated_nodes_compile_to_the_same_work() {
    let vector = r#"defines { n = 36 } integrator { method = "runge-kutta" }
        node "cpg" { ω = "2 * pi * ones" ones = "zeros(@n, 1) + 1"  x = "zeros(@n, 1) + 1"  y = "zeros(@n, 1)"
          r2 = "x .* x + y .* y"  x' = "(1 - r2) .* x - ω .* y"  y' = "(1 - r2) .* y + ω .* x" }"#;
    let nodes = r#"integrator { method = "runge-kutta" }
        node "s{0:35}" { ω = "2 * pi * 1"  x = 1  y = 0  r2 = "x * x + y * y"  x' = "(1 - r2) * x - ω * y"  y' = "(1 - r2) * y + ω * x" }"#;
    let pv = tensile::compile::compile(&build(vector)).expect("vector form");
    let pn = tensile::compile::compile(&build(nodes)).expect("node form");
    assert_eq!(pv.stage.code.len(), pn.stage.code.len(), "same number of instructions per RK stage");
    let (nv, nn) = (build(vector), build(nodes));
    let (mut rv, mut rn) = (runner(&nv), runner(&nn));
    for _ in 0..100 {
        rv.step(0.01).unwrap();
        rn.step(0.01).unwrap();
    }
    assert_eq!(values_of(&nv, &rv, "cpg.x")[17], rn.value(nn.find("s17.x").unwrap()));
}

#[test]
fn user_functions_defaults_implicit_and_overrides() {
    let src = r#"f(x, k = 2) = "k * x"
        sq(v) = "v .* v"
        g(a) = "f(a) + f(a, 10)"
        node "n" { r = 3  polar(θ)(r) = "r * cos(θ)"  p = "polar(0)"  m = "sq([1, 2, 3])"  h = "g(1)" }
        templates { node "osc" { shape(φ) = "sin(φ)"  y = "shape(pi / 2)" } }
        node "a" : "osc" { }
        node "b" : "osc" { shape(φ) = "2 * cos(φ)" }"#;
    assert_eq!(elems(src, "n.p"), [3.0], "implicit argument r looked up at the call site");
    assert_eq!(elems(src, "n.m"), [1.0, 4.0, 9.0], "functions return matrices");
    assert_eq!(elems(src, "n.h"), [12.0], "functions call functions; defaults");
    assert_eq!(elems(src, "a.y"), [1.0]);
    let by = elems(src, "b.y")[0];
    assert!(by.abs() < 1e-15, "the instance overrides the template's function: {by}");
}

#[test]
fn derivative_of_an_expression_follows_the_chain_rule() {
    // AWO, thesis eq. 6.10: l' = γ(g(φ) - l) + dg/dφ φ', with g(φ) = A sin(φ).
    let src = r#"integrator { method = "runge-kutta" }
        node "awo" { A = 0.5  γ = 2  ω = 3  g(φ) = "A * sin(φ)"  φ' = "ω"  φ = 0.3  l' = "γ * (g(φ) - l) + g(φ)'"  l = 0
          gd = "g(φ)'"  h = "(φ * t)'"  }"#;
    let net = build(src);
    let mut r = runner(&net);
    let gd = r.value(net.find("awo.gd").unwrap());
    assert!((gd - 0.5 * 0.3f64.cos() * 3.0).abs() < 1e-15, "g(φ)' = A cos(φ) φ' = {gd}");
    let h = r.value(net.find("awo.h").unwrap());
    assert!((h - (3.0 * 0.0 + 0.3)).abs() < 1e-15, "(φ t)' = φ' t + φ = {h}");
    // With l(0) = g(φ(0)) the AWO output stays on g(φ(t)) exactly (the derivative term).
    let net2 = build(&src.replace("l = 0", "l = \"A * sin(0.3)\""));
    let mut r2 = runner(&net2);
    for _ in 0..1000 {
        r2.step(0.001).unwrap();
        r.step(0.001).unwrap();
    }
    let l = r2.value(net2.find("awo.l").unwrap());
    let want = 0.5 * (0.3f64 + 3.0).sin();
    assert!((l - want).abs() < 1e-9, "l(1) = {l}, g(φ(1)) = {want}");
}

#[test]
fn monitor_names_matrix_elements() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("full_monitor");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("m.cdn");
    std::fs::write(&f, "node \"n\" { A = \"[1, 2; 3, 4]\" }\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(["run", f.to_str().unwrap(), "-t", "0:1:1", "-m", "n.A"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    // Element names carry a comma, so the CSV header quotes them (pandas reads `n.A[1,0]`).
    assert_eq!(
        text.lines().next().unwrap(),
        r#"time,"n.A[0,0]","n.A[1,0]","n.A[0,1]","n.A[1,1]""#,
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(text.lines().nth(1).unwrap(), "0,1,3,2,4");
}
