//! build.rs: records the git revision tensile is built from as `TENSILE_GIT_REVISION` (for
//! manifest.json): `git rev-parse HEAD`, with `-dirty` when tracked files have changes, or
//! `unknown` when git or the repository is absent. It never fails the build.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).current_dir(root).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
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
