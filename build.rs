//! build.rs: records the git revision tensile is built from as `TENSILE_GIT_REVISION` (for
//! manifest.json): `git rev-parse HEAD`, with `-dirty` when tracked files have changes, or
//! `unknown` when git or the repository is absent. It never fails the build.
//!
//! It also lists the shipped data (`models/` and `cdn/`: every `.cdn`, `.toml`, `.csv` and
//! `.txt` file, goldens included) into `OUT_DIR/shipped.rs`, which the library embeds
//! (`session::data`), so an installed binary finds them without the source tree.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).current_dir(root).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// The folders whose data files are shipped inside the binary (searched recursively).
const SHIPPED: [&str; 2] = ["models", "cdn"];

/// The extensions of shipped data files: networks, models and scenarios, goldens, tables.
const DATA: [&str; 4] = ["cdn", "toml", "csv", "txt"];

fn collect(root: &Path, rel: &str, out: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(root.join(rel)) else { return };
    for e in entries.flatten() {
        let p = e.path();
        let name = format!("{rel}/{}", e.file_name().to_string_lossy());
        if p.is_dir() {
            collect(root, &name, out);
        } else if p.extension().is_some_and(|x| DATA.iter().any(|d| x == *d)) {
            out.push(name);
        }
    }
}

/// Writes `OUT_DIR/shipped.rs`: a slice of `(relative path, bytes)`, sorted by path.
fn write_shipped(root: &Path) {
    let mut files: Vec<String> = Vec::new();
    for dir in SHIPPED {
        collect(root, dir, &mut files);
    }
    files.sort();
    let mut out = String::from("&[\n");
    for f in &files {
        out.push_str(&format!("    ({f:?}, include_bytes!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/{f}\"))),\n"));
    }
    out.push_str("]\n");
    let dest = PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into())).join("shipped.rs");
    let _ = std::fs::write(dest, out);
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    write_shipped(&root);
    let revision = match git(&root, &["rev-parse", "HEAD"]) {
        Some(h) if h.len() >= 40 && h.bytes().all(|b| b.is_ascii_hexdigit()) => {
            let dirty = git(&root, &["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{h}-dirty")
            } else {
                h
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=TENSILE_GIT_REVISION={revision}");
    // Re-run when HEAD moves, a ref or the index changes, or a tracked source changes.
    let abs = |p: String| if Path::new(&p).is_absolute() { PathBuf::from(p) } else { root.join(p) };
    if let Some(dir) = git(&root, &["rev-parse", "--git-dir"]).map(abs) {
        for f in ["HEAD", "index"] {
            println!("cargo:rerun-if-changed={}", dir.join(f).display());
        }
    }
    if let Some(dir) = git(&root, &["rev-parse", "--git-common-dir"]).map(abs) {
        for f in ["refs", "packed-refs"] {
            if dir.join(f).exists() {
                println!("cargo:rerun-if-changed={}", dir.join(f).display());
            }
        }
    }
    for p in ["build.rs", "Cargo.toml", "Cargo.lock", "src", "grammar", "cdn", "models"] {
        if root.join(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
