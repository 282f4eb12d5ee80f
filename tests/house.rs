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
