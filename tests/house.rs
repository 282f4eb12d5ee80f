//! House rules that can be checked mechanically.

use std::path::Path;

#[test]
fn architecture_map_names_only_existing_paths() {
    let text = std::fs::read_to_string("ARCHITECTURE.md").expect("ARCHITECTURE.md");
    let mut checked = 0;
    for piece in text.split('`').skip(1).step_by(2) {
        let looks_like_path = (piece.starts_with("src/")
            || piece.starts_with("cdn/")
            || piece.starts_with("models/")
            || piece.starts_with("tests/")
            || piece.starts_with("grammar/"))
            && !piece.contains(' ')
            && !piece.contains('*');
        if looks_like_path {
            assert!(Path::new(piece).exists(), "ARCHITECTURE.md names `{piece}`, which does not exist");
            checked += 1;
        }
    }
    assert!(checked >= 10, "expected the code map to name at least 10 paths, found {checked}");
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("readable dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn only_physics_imports_rapier() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    assert!(files.len() > 10);
    for f in files {
        if f.starts_with("src/physics") {
            continue;
        }
        let text = std::fs::read_to_string(&f).expect("source");
        assert!(!text.contains("rapier3d::"), "{} uses rapier3d outside src/physics", f.display());
    }
}

#[test]
fn library_never_uses_anyhow() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    for f in files {
        if f.starts_with("src/cli") || f.ends_with("main.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&f).expect("source");
        assert!(!text.contains("anyhow"), "{} uses anyhow outside the CLI", f.display());
    }
}

/// The top-level module a source file belongs to (`src/model/build.rs` → `model`).
fn module_of(f: &Path) -> Option<String> {
    let rel = f.strip_prefix("src").ok()?;
    let first = rel.components().next()?.as_os_str().to_string_lossy().into_owned();
    Some(first.trim_end_matches(".rs").to_string())
}

/// The modules a file names through `crate::NAME` (in `use` lines and paths), comments skipped.
fn crate_imports(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().last();
            let after = &rest[i + "crate::".len()..];
            let name: String = after.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            if !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') && !name.is_empty() {
                out.push(name);
            }
            rest = after;
        }
    }
    out
}

/// The documented order of the top-level modules, bottom to top: ARCHITECTURE.md's line
/// `Order (bottom to top): `a` → `b` → ...`.
fn documented_order() -> Vec<String> {
    let text = std::fs::read_to_string("ARCHITECTURE.md").expect("ARCHITECTURE.md");
    let line =
        text.lines().find(|l| l.starts_with("Order (bottom to top):")).expect("ARCHITECTURE.md states the order");
    line.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

#[test]
fn imports_follow_the_documented_module_order() {
    let order = documented_order();
    assert!(order.len() >= 10, "{order:?}");
    let rank = |m: &str| order.iter().position(|o| o == m);
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut against = Vec::new();
    for f in &files {
        let Some(m) = module_of(f).filter(|m| m != "main" && m != "lib") else { continue };
        let Some(mine) = rank(&m) else { panic!("`{m}` ({}) is not in ARCHITECTURE.md's order", f.display()) };
        let text = std::fs::read_to_string(f).expect("source");
        for used in crate_imports(&text) {
            match rank(&used) {
                Some(r) if r > mine => against.push(format!("{}: {m} uses {used}", f.display())),
                Some(_) => {}
                None => panic!("{}: `crate::{used}` is not a module in ARCHITECTURE.md's order", f.display()),
            }
        }
    }
    against.sort();
    against.dedup();
    assert!(against.is_empty(), "imports against the documented order:\n{}", against.join("\n"));
}

#[test]
fn the_import_scan_sees_an_edge_against_the_order() {
    // The scan must be able to fail: a `use crate::cli` line and a path are both seen.
    let found = crate_imports("use crate::cli::Reporter;\nlet x = crate::session::data::locate(p); // crate::vm\n");
    assert_eq!(found, ["cli", "session"]);
}
