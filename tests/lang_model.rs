//! Parsing and model building: generators, templates, defines, lookup, equations.

use tensile::model::network::{ActionKind, Network};
use tensile::model::{load_str, LoadOptions};
use tensile::source::SourceMap;

pub fn net_with(src: &str, opts: &LoadOptions) -> Network {
    let mut map = SourceMap::new();
    match load_str(&mut map, "test.cdn", src, opts) {
        Ok(n) => n,
        Err(ds) => panic!("unexpected errors:\n{}", tensile::diagnostic::render(&map, &ds, false)),
    }
}

pub fn net(src: &str) -> Network {
    net_with(src, &LoadOptions::default())
}

/// The rendered diagnostics of a source that must fail, checked to contain `code`.
pub fn fails(src: &str, code: &str) -> String {
    let mut map = SourceMap::new();
    match load_str(&mut map, "test.cdn", src, &LoadOptions::default()) {
        Ok(_) => panic!("expected {code}, but the network built"),
        Err(ds) => {
            let text = tensile::diagnostic::render(&map, &ds, false);
            assert!(ds.iter().any(|d| d.code == code), "expected {code}, got:\n{text}");
            text
        }
    }
}

fn paths(n: &Network) -> Vec<String> {
    n.variables.iter().skip(2).map(|v| v.path.clone()).collect()
}

fn expr_of(n: &Network, path: &str) -> String {
    let v = n.find(path).unwrap_or_else(|| panic!("no {path}"));
    n.var(v).expr.display(&|id| n.var(id).path.clone())
}

fn actions_on(n: &Network, path: &str) -> Vec<(ActionKind, String)> {
    let v = n.find(path).expect("target");
    n.actions.iter().filter(|a| a.target == v).map(|a| (a.kind, a.expr.display(&|id| n.var(id).path.clone()))).collect()
}

#[test]
fn generators_multiply_out_in_order() {
    let n = net(r#"node "n_{a,b}_{1:3}" { x = 1 }"#);
    let want: Vec<String> = ["a_1", "a_2", "a_3", "b_1", "b_2", "b_3"].iter().map(|s| format!("n_{s}.x")).collect();
    assert_eq!(paths(&n), want);
}

#[test]
fn ranges_with_steps_and_relative_ends() {
    // Codyn reads the step without its first character: `{0:2:10}` is empty, `{0:+2:10}` steps by 2.
    let n = net(r#"node "s{0:+2:10}" { x = 1 }  node "r{3:+2}" { y = 1 }  node "e{0:2:10}" { z = 1 }"#);
    let p = paths(&n);
    assert_eq!(p.len(), 6 + 3);
    assert_eq!(p[0], "s0.x");
    assert_eq!(p[5], "s10.x");
    assert_eq!(&p[6..], ["r3.y", "r4.y", "r5.y"]);
}

#[test]
fn defines_refs_and_calc() {
    let n = net(r#"defines { n = 4  m ?= 8  m ?= 9 }
        node "h{1:@n}" { k = "$(@1 * 2)"  total = "@m" }"#);
    assert_eq!(n.nodes.len(), 5);
    assert_eq!(expr_of(&n, "h3.k"), "6");
    assert_eq!(expr_of(&n, "h1.total"), "8");
}

#[test]
fn command_line_defines_win() {
    let opts = LoadOptions { defines: vec![("n".into(), "2".into())], ..Default::default() };
    let n = net_with(r#"defines { n = 5 } node "h{1:@n}" { x = 1 }"#, &opts);
    assert_eq!(paths(&n), ["h1.x", "h2.x"]);
}

#[test]
fn params_override_values() {
    let opts = LoadOptions { params: vec![("a.k".into(), "2 * 3".into())], ..Default::default() };
    let n = net_with(r#"node "a" { k = 1 }"#, &opts);
    assert_eq!(expr_of(&n, "a.k"), "2 * 3");
}

#[test]
fn lookup_goes_outward_then_time() {
    let n = net(r#"g = 9.81  node "a" { node "b" { y = "g * t + dt" } }"#);
    assert_eq!(expr_of(&n, "a.b.y"), "g * t + dt");
}

#[test]
fn second_order_creates_dx() {
    let n = net(r#"node "v" { x'' = "-x"  x = 1  dx = 0 }"#);
    assert_eq!(paths(&n), ["v.x", "v.dx"]);
    assert_eq!(actions_on(&n, "v.x"), [(ActionKind::Derivative, "v.dx".to_string())]);
    assert_eq!(actions_on(&n, "v.dx"), [(ActionKind::Derivative, "-v.x".to_string())]);
    assert!(n.var(n.find("v.dx").unwrap()).flags.integrated);
}

#[test]
fn dotted_derivative_is_a_prime() {
    let n = net("node \"a\" { x\u{307} = \"-x\"  ẏ = \"x\" }");
    assert_eq!(actions_on(&n, "a.x").len(), 1);
    assert_eq!(actions_on(&n, "a.y").len(), 1);
}

#[test]
fn redefinition_keeps_flags_and_replaces_equation() {
    let n = net(r#"node "a" { x = 1 | out  x = 2  y' = "1"  y' = "2" }"#);
    let x = n.var(n.find("a.x").unwrap());
    assert!(x.flags.output);
    assert_eq!(expr_of(&n, "a.x"), "2");
    assert_eq!(actions_on(&n, "a.y"), [(ActionKind::Derivative, "2".to_string())]);
}

#[test]
fn templates_override_order() {
    let n = net(r#"templates {
            node "base" { a = 1  b = 1  c = 1 }
            node "osc" : "base" { b = 2 }
            node "other" { c = 3 }
        }
        node "n{1:2}" : "osc", "other" { a = 4 }"#);
    assert_eq!(expr_of(&n, "n1.a"), "4");
    assert_eq!(expr_of(&n, "n2.b"), "2");
    assert_eq!(expr_of(&n, "n2.c"), "3");
}

#[test]
fn edges_chain_with_groups_and_bidirectional_multivalues() {
    let src = |body: &str, inst: &str| {
        format!(
            r#"defines {{ n = 3 }}
            templates {{ edge "coupling" {{ {body} p' += "sin(input.p - output.p - bias)" }} }}
            node "h{{1:@n}}" {{ p = 0 }}
            <bidirectional> edge from "h{{1:@n}}" to "h$(@1 + 1)" : "coupling" {{ {inst} }}"#
        )
    };
    let biases = |n: &Network| -> Vec<String> {
        n.variables.iter().filter(|v| v.name == "bias").map(|v| v.expr.display(&|_| String::new())).collect()
    };
    // In the instance's body the multi-value alternates over the edges made (forward, reverse).
    let n = net(&src("bias = 0", r#"bias = ["1", "-1"]"#));
    // 2 links, both directions: 4 edges, 4 derivative actions.
    assert_eq!(n.actions.len(), 4);
    assert_eq!(biases(&n), ["1", "-1", "1", "-1"]);
    assert_eq!(actions_on(&n, "h2.p").len(), 2);
    assert_eq!(actions_on(&n, "h1.p").len(), 1);
    // In the template it is expanded once, where the template is declared (Codyn 5): the first.
    let n = net(&src(r#"bias = ["1", "-1"]"#, ""));
    assert_eq!(biases(&n), ["1", "1", "1", "1"]);
}

#[test]
fn edge_actions_kinds() {
    let n = net(r#"node "a" { x = 1 } node "b" { s = 0  d = 0  q = 0 }
        edge from "a" to "b" { s += "x"  d <= "2 * x"  q' += "input.x" }"#);
    assert_eq!(actions_on(&n, "b.s"), [(ActionKind::Add, "a.x".to_string())]);
    assert_eq!(actions_on(&n, "b.d"), [(ActionKind::Assign, "2 * a.x".to_string())]);
    assert_eq!(actions_on(&n, "b.q"), [(ActionKind::Derivative, "a.x".to_string())]);
}

#[test]
fn doc_comments_attach_to_next_object_and_network() {
    let n = net("## 0:0.1:1\n\n## the x\n## second line\nx = 1\n");
    assert_eq!(n.doc, ["0:0.1:1"]);
    assert_eq!(n.var(n.find("x").unwrap()).doc, ["the x", "second line"]);
}

#[test]
fn keywords_are_case_insensitive_and_semicolons_separate() {
    let n = net(r#"NODE "a" { x = 1; y = 2 } Integrator { METHOD = "euler" }"#);
    assert_eq!(paths(&n), ["a.x", "a.y"]);
    assert_eq!(n.method, tensile::model::network::Method::Euler);
}

#[test]
fn reopening_a_node_extends_it() {
    let n = net(r#"node "a" { x = 1 } node "a" { y = 2  x = 3 }"#);
    assert_eq!(paths(&n), ["a.x", "a.y"]);
    assert_eq!(expr_of(&n, "a.x"), "3");
}

fn values(src: &str, names: &[&str]) -> Vec<f64> {
    let n = net(src);
    let p = tensile::compile::compile(&n).expect("compiles");
    let mut r = tensile::integrate::Runner::new(std::sync::Arc::new(p), n.method, 1);
    r.begin(0.0).expect("begins");
    names.iter().map(|x| r.value(n.find(x).expect("var"))).collect()
}

#[test]
fn operator_precedence_and_associativity() {
    let v = values(
        r#"a = "-2^2"  b = "2^3^2"  c = "1 + 2 * 3 < 7 == 0 ? 4 : 5"  d = "x²"  x = 3
           e = "10 - 4 - 3"  f = "2 * 3 % 4"  g = "-7 % 3"  h = "1 || 0 && 0"  i = "0.1 + 0.2 == 0.3"
           j = "-3 * (-2 < 0)"  k = "2 ** -1""#,
        &["a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k"],
    );
    // -(2^2); 2^(3^2); ((7 < 7) == 0) ? 4 : 5; x*x; (10-4)-3; (2*3)%4; floored modulo;
    // && binds tighter than ||; tolerant ==; comparisons are numbers; power of a negated exponent.
    assert_eq!(v, [-4.0, 512.0, 4.0, 9.0, 3.0, 2.0, 2.0, 1.0, 1.0, -3.0, 0.5]);
}

#[test]
fn display_keeps_meaning_with_few_parentheses() {
    let n = net(r#"a = "(1 - 2) - (3 - 4)"  b = "2 ^ (3 ^ 2)"  c = "(2 ^ 3) ^ 2"  d = "-(x + 1) * 2"  x = 1"#);
    assert_eq!(expr_of(&n, "a"), "1 - 2 - (3 - 4)");
    assert_eq!(expr_of(&n, "b"), "2 ^ 3 ^ 2");
    assert_eq!(expr_of(&n, "c"), "(2 ^ 3) ^ 2");
    assert_eq!(expr_of(&n, "d"), "-(x + 1) * 2");
}

#[test]
fn unknown_name_suggests() {
    let text = fails(r#"node "a" { alpha = 1  y = "alpah * 2" }"#, "E220");
    assert!(text.contains("alpha"), "{text}");
}

#[test]
fn template_cycle_is_reported() {
    fails(r#"templates { node "a" : "b" { } node "b" : "a" { } } node "x" : "a" { }"#, "E232");
}

#[test]
fn runaway_generator_stops() {
    fails(r#"node "n{1:1000000}" { }"#, "E204");
}

#[test]
fn deep_nesting_stops() {
    let src = format!("x = \"{}1{}\"", "(".repeat(500), ")".repeat(500));
    fails(&src, "E102");
}

/// Expressions thousands of levels deep load, compile, run and print through the library on
/// an ordinary thread (the test harness' threads have 2 MB of stack; the binary runs on its
/// 8 MB main thread): a long sum is a left-deep chain, `?:` and `^` chains and repeated
/// signs nest to the right, and the sum also goes through `s'`, a function, `delayed`, a
/// constraint, an event condition and `$(...)`.
#[test]
fn deep_expressions_work_on_an_ordinary_thread() {
    let terms = 2000;
    let sum = vec!["t"; terms].join(" + ");
    let ternary = (1..500).map(|i| format!("t < {i} ? {i}")).collect::<Vec<_>>().join(" : ") + " : 0";
    let power = vec!["1"; 500].join(" ^ ");
    let signs = "- ".repeat(1000) + "x";
    let all = vec!["t >= 0"; 500].join(" && ");
    let calc = vec!["1"; terms].join(" + ");
    let src = format!(
        r#"f(a) = "a * ({sum})"
        node "n" {{ x = 1  s = "{sum}"  c = "{ternary}"  p = "{power}"  m = "{signs}"  d = "s'"
            g = "f(2)"  l = "delayed[{sum}](1)"  q = "{sum}" ("0", "{sum} - t")  k = "$({calc})"  hits = 0
            x' = "s + c + p + m + d + g + l + q + k"
            event when "{all}" {{ set hits = "hits + {sum} - {sum}" }} }}"#
    );
    let n = net(&src);
    assert_eq!(expr_of(&n, "n.s").len(), sum.len());
    let p = tensile::compile::compile(&n).expect("compiles");
    assert!(p.to_string().contains("stage:"));
    let mut r = tensile::integrate::Runner::new(std::sync::Arc::new(p), n.method, 1);
    r.begin(0.0).expect("begin");
    r.step(0.5).expect("step");
    let value = |path: &str| r.value(n.find(path).expect(path));
    let total = terms as f64 * 0.5;
    assert_eq!([value("n.s"), value("n.g"), value("n.q")], [total, 2.0 * total, total - 0.5]);
    assert_eq!([value("n.c"), value("n.p"), value("n.d"), value("n.k")], [1.0, 1.0, terms as f64, terms as f64]);
    assert_eq!([value("n.m"), value("n.l"), value("n.hits")], [value("n.x"), 0.0, 0.0]);
}

/// The binary runs on its ordinary main thread too: 50 000 signs and a 5 000-level `^` chain.
#[test]
fn binary_runs_deep_expressions() {
    let file = crate::common::scratch("deep_binary").join("deep.cdn");
    let power = vec!["1"; 5000].join(" ^ ");
    std::fs::write(&file, format!("x = 1\ny = \"{}x + {power}\"\nx' = \"y\"\n", "-".repeat(50_000))).unwrap();
    let o = crate::common::tensile(&["run", file.to_str().unwrap(), "-t", "0:0.5:0.5", "-m", "y", "-q"]);
    assert!(o.status.success(), "{}", crate::common::stderr(&o));
    assert!(crate::common::stdout(&o).starts_with("time,y\n0,2\n0.5,"), "{}", crate::common::stdout(&o));
}

#[test]
fn groups_inside_edges_see_both_ends() {
    // In a body value the name's expansion is newest (Codyn 4.4): @@1 is the `to` side's
    // group, @@@1 the `from` side's.
    let n = net(r#"node "a{1:2}" { x = 0 } node "b{3:4}" { y = 0 }
        edge from "a{1:2}" to "b{$(@1 + 2),9}" { tag = "@@@1 * 10 + @@1"  y <= "input.x" }"#);
    let tags: Vec<String> =
        n.variables.iter().filter(|v| v.name == "tag").map(|v| v.expr.display(&|_| String::new())).collect();
    assert_eq!(tags, ["1 * 10 + 3", "2 * 10 + 4"]);
}

#[test]
fn several_errors_are_reported_together() {
    let mut map = SourceMap::new();
    let src = r#"node "a" { x = "y1 + 1"  z = "max(1, 2, 3)"  w = "foo(1)" }"#;
    let ds = load_str(&mut map, "t.cdn", src, &LoadOptions::default()).expect_err("broken");
    let codes: Vec<&str> = ds.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E220", "E221", "E222"]);
    let src = r#"node "b" : "nope" { v = 1 | outt } node "c{1:x:2}" { }"#;
    let ds = load_str(&mut map, "u.cdn", src, &LoadOptions::default()).expect_err("broken");
    let codes: Vec<&str> = ds.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E231", "E213", "E204"]);
}

#[test]
fn generated_variable_names_and_multi_values() {
    let n = net(r#"node "p{1:3}" { m = ["0.6", "0.3", "0.4"] } node "q" { "γ_{x,y}" = ["1", "2"] }"#);
    assert_eq!(expr_of(&n, "p1.m"), "0.6");
    assert_eq!(expr_of(&n, "p3.m"), "0.4");
    // A multi-value cycles by the scope object, not by the generated name (Codyn 4.4).
    assert_eq!(expr_of(&n, "q.γ_x"), "1");
    assert_eq!(expr_of(&n, "q.γ_y"), "1");
}

#[test]
fn escaped_braces_and_at_signs_stay_literal() {
    let n = net(r#"defines { k = 3 } node "n\{1\}" { v = "@k" }"#);
    assert!(n.find("n{1}.v").is_some(), "{:?}", n.variables.iter().map(|v| &v.path).collect::<Vec<_>>());
}

mod never_panics {
    use proptest::prelude::*;
    use tensile::model::{load_str, LoadOptions};
    use tensile::source::SourceMap;

    const PIECES: &[&str] = &[
        "node",
        "edge",
        "from",
        "to",
        "templates",
        "defines",
        "include",
        "integrator",
        "\"a\"",
        "\"b{1:3}\"",
        "{",
        "}",
        "(",
        ")",
        "[",
        "]",
        "=",
        "?=",
        "+=",
        "<=",
        "'",
        "|",
        "out",
        "in",
        "x",
        "y",
        "1",
        "-2.5",
        "\"x + 1\"",
        "\"sin(x\"",
        "@n",
        "@1",
        "$(1+",
        "<bidirectional>",
        ":",
        ",",
        ";",
        "##",
        "#",
        "\n",
        "\"{1:1000000}\"",
        "\"@@2\"",
        "\"\\{\"",
        "ẋ",
        "self",
        "on",
    ];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
        #[test]
        fn random_token_soup_gives_a_result_not_a_panic(idx in proptest::collection::vec(0..PIECES.len(), 0..40)) {
            let src: Vec<&str> = idx.iter().map(|&i| PIECES[i]).collect();
            let src = src.join(" ");
            let mut map = SourceMap::new();
            match load_str(&mut map, "fuzz.cdn", &src, &LoadOptions::default()) {
                Ok(net) => { let _ = tensile::compile::compile(&net); }
                Err(ds) => {
                    prop_assert!(!ds.is_empty());
                    let _ = tensile::diagnostic::render(&map, &ds, false);
                }
            }
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let src = String::from_utf8_lossy(&bytes).into_owned();
            let mut map = SourceMap::new();
            if let Err(ds) = load_str(&mut map, "bytes.cdn", &src, &LoadOptions::default()) {
                let _ = tensile::diagnostic::render(&map, &ds, false);
            }
        }
    }
}

#[test]
fn repetition_opens_the_same_name_n_times() {
    // `{2*x}` is Codyn's repeat: the node `ax` is opened twice; the second `y' += 1` on its
    // self-edge replaces the first (same target, index and states), so one action is left.
    let n = net("node \"a{2*x}\" {\n y = 0\n y' += 1\n}\nnode \"b{3*{p,q}}\" { z = 1 }");
    assert_eq!(actions_on(&n, "ax.y").len(), 1);
    assert_eq!(paths(&n), ["ax.y", "bp.z", "bq.z"]);
    fails(r#"node "c{100001*x}" { z = 1 }"#, "E204");
}
