//! Hardening ([robust]): inputs that are not regular files, outputs that never destroy data,
//! interrupted runs, and run-time checks of the coupling.

use crate::common::{scratch, stderr, tensile};
use std::path::Path;
use std::process::Command;

fn mkfifo(p: &Path) {
    let ok = Command::new("mkfifo").arg(p).status().expect("mkfifo").success();
    assert!(ok, "mkfifo {}", p.display());
}

/// Every reader refuses a FIFO, a device and a folder at once with E002 naming the path (a
/// FIFO would block forever, `/dev/zero` would be read until memory runs out).
#[test]
fn only_regular_files_are_read() {
    let dir = scratch("robust-inputs");
    let fifo = dir.join("pipe.cdn");
    mkfifo(&fifo);
    let f = fifo.to_str().unwrap();
    let main = dir.join("main.cdn");
    std::fs::write(&main, format!("include \"{f}\"\nnode \"a\" {{ x = 1 }}\n")).unwrap();
    let m = main.to_str().unwrap();
    let out = dir.join("o");
    let cases: Vec<Vec<&str>> = vec![
        vec!["check", f],
        vec!["check", "/dev/zero"],
        vec!["check", "/tmp"],
        vec!["check", m],
        vec!["run", "/dev/zero", "-t", "0:0.1:1"],
        vec!["sim", "--passive", "--model", f, "--duration", "0.1", "-o", out.to_str().unwrap()],
        vec!["sim", "/dev/zero", "--duration", "0.1"],
    ];
    for args in cases {
        let o = tensile(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains("E002"), "{args:?}: {err}");
        assert!(
            err.contains("not a regular file")
                && (err.contains(f) || err.contains("/dev/zero") || err.contains("/tmp")),
            "{err}"
        );
    }
}

/// Bad UTF-8 is located at its first invalid byte (line 2, column 5 here).
#[test]
fn invalid_utf8_is_located() {
    let dir = scratch("robust-utf8");
    let p = dir.join("bad.cdn");
    std::fs::write(&p, b"node \"a\" {\n  x\xc3\xa9 = \xff1\n}\n").unwrap();
    let o = tensile(&["check", p.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(err.contains("E004") && err.contains("bad.cdn:2:8"), "{err}");
}
