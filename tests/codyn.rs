//! The Codyn-construct networks of `tests/codyn/` (one construct each, hand-computed `##`
//! expectations) pass under `tensile test`; the library path; `check --display layout`.
use crate::common::{stderr, stdout, tensile};

#[test]
fn every_codyn_construct_network_passes() {
    let o = tensile(&["test", "tests/codyn"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(", 0 failed"), "{}", stderr(&o));
}

#[test]
fn layout_positions_are_displayed() {
    let o = tensile(&["check", "tests/codyn/layout_block_of.cdn", "--display", "layout"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("a at 1, 0") && stdout(&o).contains("b at 2, 0"), "{}", stdout(&o));
}

#[test]
fn includes_are_found_on_codyn_import_path() {
    let dir = crate::common::scratch("codyn_path");
    let f = dir.join("net.cdn");
    std::fs::write(&f, "include \"oscillators/all.cdn\"\nnode \"h\" : \"hopf\" { }\n").unwrap();
    let lib = std::fs::canonicalize("tests/codyn/lib").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tensile"))
        .args(["check", f.to_str().unwrap()])
        .env("CODYN_IMPORT_PATH", lib)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
