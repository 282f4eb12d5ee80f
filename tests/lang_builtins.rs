//! Every built-in of the reference's list (section 2.3), called from `.cdn` text, against
//! values computed here with Rust's std, libm's documented meaning or nalgebra directly.

use std::sync::Arc;
use tensile::integrate::Runner;
use tensile::model::{load_str, LoadOptions};
use tensile::source::SourceMap;

/// Evaluates each `name = "expr"` of `src` at t = 0 and returns the elements of `name`.
fn eval(src: &str, name: &str) -> Vec<f64> {
    let mut map = SourceMap::new();
    let net = load_str(&mut map, "b.cdn", src, &LoadOptions::default())
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)));
    let p = tensile::compile::compile(&net)
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)));
    let mut r = Runner::new(Arc::new(p), net.method, 3);
    r.begin(0.0).expect("begin");
    let prefix = format!("{name}[");
    net.variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.path == name || v.path.starts_with(&prefix))
        .map(|(i, _)| r.value(tensile::model::network::VarId(i as u32)))
        .collect()
}

fn one(expr: &str) -> f64 {
    eval(&format!("v = \"{expr}\""), "v")[0]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-14 * (1.0 + b.abs())
}

#[test]
fn unary_math() {
    let x: f64 = 0.3;
    let cases: &[(&str, f64)] = &[
        ("sin(0.3)", x.sin()),
        ("cos(0.3)", x.cos()),
        ("tan(0.3)", x.tan()),
        ("asin(0.3)", x.asin()),
        ("acos(0.3)", x.acos()),
        ("atan(0.3)", x.atan()),
        ("sinh(0.3)", x.sinh()),
        ("cosh(0.3)", x.cosh()),
        ("tanh(0.3)", x.tanh()),
        ("exp(0.3)", x.exp()),
        ("exp2(0.3)", x.exp2()),
        ("ln(0.3)", x.ln()),
        ("log10(0.3)", x.log10()),
        ("sqrt(0.3)", x.sqrt()),
        ("√(0.3)", x.sqrt()),
        ("invsqrt(0.3)", 1.0 / x.sqrt()),
        ("abs(-0.3)", 0.3),
        ("floor(-0.3)", -1.0),
        ("ceil(-0.3)", 0.0),
        ("round(-0.5)", -1.0),
        ("round(0.5)", 1.0),
        ("round(2.4)", 2.0),
        ("sign(0)", 1.0),
        ("sign(-0.0)", -1.0),
        ("sign(-2)", -1.0),
    ];
    for (e, want) in cases {
        let got = one(e);
        assert!(close(got, *want), "{e} = {got}, want {want}");
    }
    // erf: the Abramowitz-Stegun table value erf(0.5) = 0.5204998778130465.
    assert!(close(one("erf(0.5)"), 0.520_499_877_813_046_5));
}

#[test]
fn binary_and_ranges() {
    let cases: &[(&str, f64)] = &[
        ("atan2(1, -1)", 1f64.atan2(-1.0)),
        ("pow(2, 10)", 1024.0),
        ("csign(3, -0.0)", -3.0),
        ("hypot(3, 4)", 5.0),
        ("min(2, -1)", -1.0),
        ("max(2, -1)", 2.0),
        ("clip(5, 0, 2)", 2.0),
        ("clip(-5, 0, 2)", 0.0),
        ("cycle(7, 0, 5)", 2.0),
        ("cycle(-1, 0, 5)", 4.0),
        ("lerp(0.25, 10, 20)", 12.5),
        ("7 % 3", 1.0),
        ("-7 % 3", 2.0),
        ("sum(2, 3)", 5.0),
        ("product(2, 3)", 6.0),
        ("sqsum(3, 4)", 25.0),
    ];
    for (e, want) in cases {
        let got = one(e);
        assert!(close(got, *want), "{e} = {got}, want {want}");
    }
}

#[test]
fn constants() {
    assert_eq!(one("pi"), std::f64::consts::PI);
    assert_eq!(one("π"), std::f64::consts::PI);
    assert_eq!(one("e"), std::f64::consts::E);
    assert!(one("nan").is_nan());
    assert_eq!(one("inf"), f64::INFINITY);
    assert_eq!(one("∞"), f64::INFINITY);
    assert_eq!(eval("e = 2\nv = \"e\"", "v")[0], 2.0, "variables shadow constants");
}

#[test]
fn rand_draws_in_their_ranges() {
    let src = "a = \"rand()\"\nb = \"rand(5)\"\nc = \"rand(-2, -1)\"\nd = \"rand([0, 10], [1, 11])\"";
    let a = eval(src, "a")[0];
    let b = eval(src, "b")[0];
    let c = eval(src, "c")[0];
    let d = eval(src, "d");
    assert!((0.0..=1.0).contains(&a) && (0.0..=5.0).contains(&b) && (-2.0..=-1.0).contains(&c));
    assert!(
        (0.0..=1.0).contains(&d[0]) && (10.0..=11.0).contains(&d[1]) && (d[0] - (d[1] - 10.0)).abs() > 0.0,
        "one draw per element"
    );
}

#[test]
fn linear_algebra_against_nalgebra() {
    let a = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
    let b = nalgebra::Vector3::new(1.0, -2.0, 0.5);
    let src = "A = \"[4, 1, 0.5; 1, 3, 0.2; 0.5, 0.2, 2]\"\nb = \"[1; -2; 0.5]\"\nAi = \"inv(A)\"\nx = \"linsolve(A, b)\"\nJ = \"[1, 2, 3; 4, 5, 6]\"\nJp = \"pinv(J)\"\nQR = \"qr(A)\"";
    let ai = eval(src, "Ai");
    for (g, w) in ai.iter().zip(a.try_inverse().unwrap().as_slice()) {
        assert!((g - w).abs() < 1e-12, "inv: {g} vs {w}");
    }
    let x = eval(src, "x");
    for (g, w) in x.iter().zip(a.lu().solve(&b).unwrap().as_slice()) {
        assert!((g - w).abs() < 1e-12, "linsolve: {g} vs {w}");
    }
    let j = nalgebra::Matrix2x3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    let jp = eval(src, "Jp");
    let want = j.pseudo_inverse(1e-12).unwrap();
    for (g, w) in jp.iter().zip(want.as_slice()) {
        assert!((g - w).abs() < 1e-12, "pinv: {g} vs {w}");
    }
    // [Q, R]: Q R = A with Q orthogonal and R upper triangular.
    let qr = eval(src, "QR");
    let q = nalgebra::Matrix3::from_column_slice(&qr[0..9]);
    let r = nalgebra::Matrix3::from_column_slice(&qr[9..18]);
    assert!((q * r - a).norm() < 1e-12 && (q.transpose() * q - nalgebra::Matrix3::identity()).norm() < 1e-12);
    assert!(r[(1, 0)].abs() < 1e-15 && r[(2, 0)].abs() < 1e-15 && r[(2, 1)].abs() < 1e-15);
}
