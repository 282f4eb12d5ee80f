//! Regressions of what the fuzzer (`examples/fuzz/`) found in syntax, trace and physics: each
//! input once made tensile panic, mislocate an error, reject a valid file, write NaN into a
//! plot or fail without a code.

use crate::common::{scratch, stderr, tensile};
use std::process::Command;

fn tensile_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .env("TENSILE_PATH", env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run tensile")
}

#[test]
fn a_random_terrain_smaller_than_one_cell_is_e505_not_a_panic() {
    let dir = scratch("fuzz-fix-terrain");
    let out = dir.join("out");
    let o = tensile(&[
        "sim",
        "--passive",
        "--terrain",
        "random:3",
        "-p",
        "terrain.size=0.1",
        "--duration",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains("[E505]") && e.contains("terrain.size") && e.contains("smaller than one cell"), "{e}");
}

#[test]
fn a_polynomial_of_200_pieces_loads() {
    let dir = scratch("fuzz-fix-polynomial");
    let mut src = String::from("polynomial \"p\" {\n");
    for k in 0..200 {
        src.push_str(&format!("  piece from {k} to {} = 1, {k}\n", k + 1));
    }
    src.push_str("}\ny = \"p(150.5)\" | out\n");
    std::fs::write(dir.join("poly.cdn"), src).unwrap();
    let o = tensile_in(&dir, &["run", "poly.cdn", "-t", "0:1:1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8_lossy(&o.stdout);
    // Piece 150 on [150, 151): (x - 150) + 150.
    assert!(csv.lines().nth(1).is_some_and(|l| l.ends_with(",150.5")), "{csv}");
}

#[test]
fn a_plot_of_huge_values_has_finite_coordinates() {
    let dir = scratch("fuzz-fix-plot-huge");
    std::fs::write(dir.join("t.csv"), "time,x\n0,1e308\n1,-1e308\n2,5e-324\n").unwrap();
    let o = tensile_in(&dir, &["plot", "t.csv", "-o", "t.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("t.svg")).unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
    let points = svg.split("points=\"").nth(1).and_then(|p| p.split('"').next()).expect("a polyline");
    assert_eq!(points.split(' ').count(), 3, "{points}");
}

#[test]
fn plot_errors_carry_codes() {
    let dir = scratch("fuzz-fix-plot-codes");
    std::fs::write(dir.join("bad.csv"), "time,x\n0,1\n1,abc\n").unwrap();
    std::fs::write(dir.join("ragged.csv"), "time,x\n0,1\n1\n2,3,4\n").unwrap();
    std::fs::write(dir.join("empty.csv"), "time,x\n").unwrap();
    for (file, code) in [("bad.csv", "E805"), ("ragged.csv", "E804"), ("empty.csv", "E803")] {
        let o = tensile_in(&dir, &["plot", file, "-o", "x.svg"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{file}: {e}");
        assert!(e.contains(&format!("{code}: ")), "{file}: {e}");
    }
    let o = tensile_in(&dir, &["plot", "bad.csv", "--y", "nope", "-o", "x.svg"]);
    assert!(stderr(&o).contains("E805") || stderr(&o).contains("E806"), "{}", stderr(&o));
}

#[test]
fn a_trace_that_is_not_utf8_is_located() {
    let dir = scratch("fuzz-fix-trace-utf8");
    let path = dir.join("t.csv");
    std::fs::write(&path, b"time,x\n0,1\n1,\xff\n").unwrap();
    let e = tensile::trace::csv::read_file(&path).unwrap_err();
    assert_eq!(e.code(), "E801");
    assert!(e.to_string().contains("line 3, column 3"), "{e}");
}
