//! `-m` and `--display` with Codyn selectors (regex steps, the `|` pipeline, pseudo-selectors,
//! element picks) over a small network whose column lists are known by hand; plain paths and
//! globs alongside; the errors of unknown pseudo-selectors, bad regexes and empty selections.
use crate::common::{scratch, stderr, stdout, tensile};
use std::path::{Path, PathBuf};

/// Top level, in creation order: nodes state_a, state_b, segment_1 (with node inner),
/// segment_2; then variables g and the 2x2 matrix M.
const NET: &str = r#"
node "state_a" { x = 1 | out
  y = 2
  z = 3 }
node "state_b" { x = 4
  y = 5 }
node "segment_1" { left = 6  right = 7  mid = 8
  node "inner" { left = 9 }
}
node "segment_2" { left = 10  right = 11 }
g = 12
M = "[1, 2; 3, 4]"
"#;

/// The network in a scratch folder of its own per test (tests run in parallel).
fn net(test: &str) -> PathBuf {
    let f = scratch(&format!("select_{test}")).join("net.cdn");
    std::fs::write(&f, NET).unwrap();
    f
}

/// The header of `tensile run -m SEL...` without `time`, or the failure's stderr.
fn columns(f: &Path, sels: &[&str]) -> Result<Vec<String>, String> {
    let mut args = vec!["run", f.to_str().unwrap(), "-t", "0:1:1"];
    for s in sels {
        args.extend(["-m", s]);
    }
    let o = tensile(&args);
    if !o.status.success() {
        assert_eq!(o.status.code(), Some(2), "a -m error is a usage error: {}", stderr(&o));
        return Err(stderr(&o));
    }
    let out = stdout(&o);
    let header = out.lines().next().unwrap_or("");
    Ok(csv_fields(header).into_iter().skip(1).collect())
}

/// The fields of a CSV line (a name with a comma, `M[1,0]`, is quoted).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

#[test]
fn codyn_selectors_give_the_hand_known_columns() {
    let f = net("codyn_selectors");
    let cases: &[(&str, &[&str])] = &[
        (r#"/state_.*/."{x,y}""#, &["state_a.x", "state_a.y", "state_b.x", "state_b.y"]),
        // A name step keeps the input order (x before y), not the generator's.
        (r#"/state_.*/."{y,x}""#, &["state_a.x", "state_a.y", "state_b.x", "state_b.y"]),
        // The network's children: the nodes are no columns; t and dt are the integrator's.
        ("/.*/", &["g", "M[0,0]", "M[1,0]", "M[0,1]", "M[1,1]"]),
        ("segment_1./l.*/", &["segment_1.left"]),
        (r#"/segment_.*/."{left,right}""#, &["segment_1.left", "segment_1.right", "segment_2.left", "segment_2.right"]),
        (r#"| nodes . "x""#, &["state_a.x", "state_b.x"]),
        ("| nodes . x", &["state_a.x", "state_b.x"]),
        (r#""state_{a,b}" | last | children"#, &["state_b.x", "state_b.y"]),
        ("| nodes | first | children", &["state_a.x", "state_a.y", "state_a.z"]),
        // Selection order: reversed nodes give reversed columns.
        ("| nodes | reverse . left", &["segment_2.left", "segment_1.left"]),
        // Pre-order: segment_1's child node (and its variable) before segment_1's variables.
        ("| recurse(children) | variables | subset(\"2\", \"3\")", &["state_a.y", "state_a.z", "state_b.x"]),
        // Positions 1, 1 + 3: the 1st and 4th variable.
        ("| recurse(children) | variables | subset(\"1\", \"2\", \"3\")", &["state_a.x", "state_b.x"]),
        // Nodes 1 and 3 (state_a, segment_1); only state_a has an x.
        ("| nodes | subset(odd) . x", &["state_a.x"]),
        ("| nodes | subset(even) . left", &["segment_2.left"]),
        (r#"| nodes | if(children | "x") . y"#, &["state_a.y", "state_b.y"]),
        (r#"| nodes | not(children | "x") . left"#, &["segment_1.left", "segment_2.left"]),
        ("| recurse(children) | has-flag(out)", &["state_a.x"]),
        ("segment_1 . inner | parent . mid", &["segment_1.mid"]),
        ("segment_1 . inner . left | parent | parent . right", &["segment_1.right"]),
        ("| nodes . left | unique | first", &["segment_1.left"]),
        // A matrix is one object; `[r,c]` picks one element.
        ("/M/", &["M[0,0]", "M[1,0]", "M[0,1]", "M[1,1]"]),
        ("/M/[1,0]", &["M[1,0]"]),
        ("| variables | last[0,1]", &["M[0,1]"]),
        // Nothing among the network's children: the integrator's `t`.
        ("/t/", &["t"]),
        // Spaces are dropped.
        ("  |  nodes  |  first  .  x ", &["state_a.x"]),
    ];
    let mut bad = Vec::new();
    for (sel, want) in cases {
        match columns(&f, &[sel]) {
            Ok(got) if got == *want => {}
            other => bad.push(format!("-m '{sel}': expected {want:?}, got {other:?}")),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn a_bare_number_is_dropped_from_a_selector_string() {
    // As Codyn reads `-m`: `subset(2)` is `subset()`, which keeps all 16 variables.
    let f = net("a_bare");
    let all = columns(&f, &["| recurse(children) | variables"]).unwrap();
    assert_eq!(all.len(), 3 + 2 + 1 + 3 + 2 + 1 + 4, "{all:?}");
    assert_eq!(columns(&f, &["| recurse(children) | variables | subset(2)"]).unwrap(), all);
    let from2 = columns(&f, &["| recurse(children) | variables | subset(\"2\")"]).unwrap();
    assert_eq!(from2, all[1..].to_vec());
}

#[test]
fn plain_paths_and_globs_are_unchanged_beside_selectors() {
    let f = net("plain_paths");
    assert_eq!(columns(&f, &["state_*.x"]).unwrap(), ["state_a.x", "state_b.x"]);
    assert_eq!(columns(&f, &["M"]).unwrap(), ["M[0,0]", "M[1,0]", "M[0,1]", "M[1,1]"]);
    assert_eq!(columns(&f, &["M[1,0]", "t"]).unwrap(), ["M[1,0]", "t"]);
    assert_eq!(columns(&f, &["\"state_{a,b}\".y"]).unwrap(), ["state_a.y", "state_b.y"]);
    // Each variable once, in the order first selected.
    assert_eq!(columns(&f, &["| nodes | reverse . x", "state_a.x", "g"]).unwrap(), ["state_b.x", "state_a.x", "g"]);
    let all = columns(&f, &["*"]).unwrap();
    assert_eq!(all.len(), 2 + 16, "t, dt and the 16 variables: {all:?}");
}

#[test]
fn display_takes_selectors_too() {
    let f = net("display_takes");
    let o = tensile(&["check", f.to_str().unwrap(), "--display", "| nodes | last . right"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), "segment_2.right = 11    # algebraic, value at t=0: 11\n");
    let o = tensile(&["check", f.to_str().unwrap(), "--display", "| nodes | frist"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("error: --display: unknown pseudo-selector `frist`"), "{}", stderr(&o));
}

#[test]
fn selector_errors_name_what_is_wrong() {
    let f = net("selector_errors");
    let cases = [
        ("| nodes | frist", "error: -m: unknown pseudo-selector `frist` (did you mean `first`?)"),
        ("| bogus(\"a\")", "error: -m: unknown pseudo-selector `bogus`"),
        ("| edges", "error: -m: pseudo-selector `edges` is not supported in -m"),
        ("/(/", "error: -m: bad regular expression `/(/`"),
        ("/state_.*", "error: -m: unterminated regex"),
        ("| nodes |", "error: -m: a selector ends where"),
        ("/M/[x]", "error: -m: bad element pick `[x]`"),
        ("/M/[2,0]", "error: -m: `M` is 2x2: no element [2,0]"),
        ("/g/[0,1]", "error: -m: `g` is a scalar: no element [0,1]"),
        // Empty selections: what emptied them.
        ("/stat_.*/.x", "error: -m: `/stat_.*/.x` matches no variable (/stat_.*/ matches none of the 6 name(s) there)"),
        ("/segment_.*/.rigth", "matches no variable (no `rigth` among the 6 element(s) there; did you mean `right`"),
        ("\"state_{a,b}\" | first", "matches no variable (it selects 1 node(s);"),
    ];
    let mut bad = Vec::new();
    for (sel, want) in cases {
        match columns(&f, &[sel]) {
            Err(e) if e.contains(want) => {}
            other => bad.push(format!("-m '{sel}': expected an error with `{want}`, got {other:?}")),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // A plain path that matches nothing still says so, with its did-you-mean.
    let e = columns(&f, &["state_a.q"]).unwrap_err();
    assert!(e.contains("error: -m: `state_a.q` matches no variable (did you mean"), "{e}");
}
