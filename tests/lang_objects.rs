//! The full language's object statements: interfaces, imports, polynomials, `set`, regex
//! selectors, file inputs and events, checked against hand-computed values.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use tensile::integrate::Runner;
use tensile::model::network::Network;
use tensile::model::{load_file, load_str, LoadOptions};
use tensile::source::SourceMap;

fn build(src: &str) -> Network {
    let mut map = SourceMap::new();
    load_str(&mut map, "objects.cdn", src, &LoadOptions::default())
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)))
}

fn build_file(path: &Path) -> Network {
    let mut map = SourceMap::new();
    load_file(&mut map, path, &LoadOptions::default())
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)))
}

fn fails(src: &str, code: &str) {
    let mut map = SourceMap::new();
    let ds = load_str(&mut map, "objects.cdn", src, &LoadOptions::default()).expect_err("must fail");
    assert!(ds.iter().any(|d| d.code == code), "{}", tensile::diagnostic::render(&map, &ds, false));
}

fn runner(net: &Network) -> Runner {
    let p = tensile::compile::compile(net)
        .unwrap_or_else(|ds| panic!("{:?}", ds.iter().map(|d| &d.message).collect::<Vec<_>>()));
    let mut r = Runner::new(Arc::new(p), net.method, 1);
    r.begin(0.0).expect("begin");
    r
}

fn value(net: &Network, r: &Runner, path: &str) -> f64 {
    r.value(net.find(path).unwrap_or_else(|| panic!("no {path}")))
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn interface_reads_and_actions_reach_the_child() {
    // Codyn tests/test_node_integrate_multiple_euler: one edge on the child, one through the
    // parent's interface, both add to the same state: one Euler step of 0.1 gives 0.2.
    let net = build(
        r#"integrator { method = "euler" }
        node "src" { one = 1 }
        node "node" {
          node "child" { x = 0 | integrated }
          interface { x = x in child  missing ?= nothing in child }
        }
        edge from "src" to "node.child" { x' += "one" }
        edge from "src" to "node" { x' += "one" }
        probe = "node.x * 10""#,
    );
    let mut r = runner(&net);
    r.step(0.1).unwrap();
    let x = value(&net, &r, "node.child.x");
    assert!((x - 0.2).abs() < 1e-15, "x = {x}");
    assert!((value(&net, &r, "probe") - 2.0).abs() < 1e-14, "reads through the alias");
    fails(r#"node "p" { node "c" { y = 1 } interface { a = z in c } }"#, "E218");
}

#[test]
fn import_as_node_and_as_templates() {
    let dir = scratch("objects_import");
    std::fs::write(dir.join("osc.cdn"), "node \"phase\" { ω = 2  φ' = \"ω\" }\nk = 5\n").unwrap();
    std::fs::write(dir.join("main.cdn"), "import \"osc.cdn\" as \"lib\"\ntemplates { import \"osc.cdn\" as \"osc\" }\nnode \"a\" : osc.phase { ω = 3 }\n").unwrap();
    let net = build_file(&dir.join("main.cdn"));
    assert!(net.find("lib.phase.ω").is_some() && net.find("lib.k").is_some(), "the file lands in a namespace node");
    let r = runner(&net);
    assert_eq!(value(&net, &r, "a.ω"), 3.0, "imported templates instantiate with dotted names");
    std::fs::write(dir.join("loop.cdn"), "import \"loop.cdn\" as \"again\"\n").unwrap();
    let mut map = SourceMap::new();
    let ds = load_file(&mut map, &dir.join("loop.cdn"), &LoadOptions::default()).expect_err("cycle");
    assert!(ds.iter().any(|d| d.code == "E241"));
}

#[test]
fn polynomial_pieces_in_local_coordinates() {
    // piece 1 on [0, 1): 2 (x - 0) + 1; piece 2 on [1, 3): (x - 1)² - 1 written as 1, 0, -1.
    let net = build(
        r#"polynomial "p" { piece from 0 to 1 = 2, 1  piece from 1 to 3 = 1, 0, -1 }
        a = "p(0.5)"  b = "p(2)"  c = "p(-1)"  d = "p(10)""#,
    );
    let r = runner(&net);
    assert_eq!(value(&net, &r, "a"), 2.0);
    assert_eq!(value(&net, &r, "b"), 0.0);
    assert_eq!(value(&net, &r, "c"), -1.0, "below the first piece the first is used");
    assert_eq!(value(&net, &r, "d"), 80.0, "above the last piece the last is used");
}

#[test]
fn set_with_regex_and_regex_node_selectors() {
    let net = build(
        r#"node "leg_left" { k = 1  q = 2 } node "leg_right" { k = 1  q = 2 } node "arm" { k = 1 }
        set /leg_.*\.k/ = 7 | out"#,
    );
    assert_eq!(net.var(net.find("leg_left.k").unwrap()).expr, tensile::ir::Expr::Const(7.0));
    assert!(net.var(net.find("leg_right.k").unwrap()).flags.output);
    assert!(!net.var(net.find("arm.k").unwrap()).flags.output);
}

#[test]
fn regex_selector_groups_name_things() {
    let net = build(
        r#"node "leg_left" { } node "leg_right" { }
        node /leg_(.*)/ { "is_@1" = 1 }
        node "hub" { n = 0 }
        edge from /leg_(l.*)/ to "hub" { n += 1 }"#,
    );
    assert!(net.find("leg_left.is_left").is_some() && net.find("leg_right.is_right").is_some());
    let r = runner(&net);
    assert_eq!(value(&net, &r, "hub.n"), 1.0, "only leg_left matches the edge's regex");
    fails(r#"node /(/ { }"#, "E229");
}

#[test]
fn events_and_states_are_built() {
    let net = build(
        r#"node "ball" {
          initial-state "air"
          y = 1  dy = 0
          y' = "dy"
          dy' = "-9.81" state "air"
          event "air" to "ground" when "y < 0" within 0.0001 { set dy = "-0.8 * dy" }
          event "ground" to "air" when "dy > 0" { }
          event any to terminate when "t > 5"
        }"#,
    );
    assert_eq!(net.machines.len(), 1);
    assert_eq!(net.machines[0].states, ["air", "ground"]);
    assert_eq!(net.events.len(), 3);
    assert_eq!(net.events[0].within, Some(0.0001));
    assert_eq!(net.events[0].sets.len(), 1);
    let gated: Vec<_> = net.actions.iter().filter(|a| a.gate.is_some()).collect();
    assert_eq!(gated.len(), 1, "only the gravity action is gated");
    assert_eq!(gated[0].gate.as_ref().unwrap().states, [0]);
    assert!(matches!(net.events[2].to, tensile::model::network::EventTarget::Terminate));
}

#[test]
fn file_input_columns_become_variables() {
    let dir = scratch("objects_input");
    std::fs::write(dir.join("data.txt"), "t,x,y\n0,0,10\n1,2,20\n2,4,0\n").unwrap();
    std::fs::write(
        dir.join("in.cdn"),
        "input \"rec\" type \"file\" { settings { path = \"data.txt\"  interpolate = \"false\" } }\n",
    )
    .unwrap();
    let net = build_file(&dir.join("in.cdn"));
    assert_eq!(net.inputs.len(), 1);
    assert_eq!(net.inputs[0].times, [0.0, 1.0, 2.0]);
    assert_eq!(net.inputs[0].columns, [vec![0.0, 2.0, 4.0], vec![10.0, 20.0, 0.0]]);
    assert!(!net.inputs[0].interpolate);
    assert!(net.find("rec.x").is_some() && net.find("rec.y").is_some());
    std::fs::write(dir.join("bad.txt"), "x,y\n1,2\n").unwrap();
    std::fs::write(dir.join("bad.cdn"), "input \"rec\" type \"file\" { settings { path = \"bad.txt\" } }\n").unwrap();
    let mut map = SourceMap::new();
    let ds = load_file(&mut map, &dir.join("bad.cdn"), &LoadOptions::default()).expect_err("no time column");
    assert!(ds.iter().any(|d| d.code == "E247"));
}
