//! session/data: where the shipped files (the robot model, `cdn/lib`, the controllers, the
//! scenarios) are found, from any folder and for an installed binary.
//!
//! Owns: the search path and the copy of the shipped files embedded in the binary. A relative
//! path such as `models/icosahedron.toml` is taken as given when it exists from the current
//! folder; else in each folder of `$TENSILE_PATH` (separated like `$PATH`); else in
//! `share/tensile` beside the binary's folder (`PREFIX/bin/tensile` finds
//! `PREFIX/share/tensile`); else, when it is one of the embedded files, in the data folder
//! the embedded files are unpacked into (`$TENSILE_DATA_DIR/VERSION-HASH`, else
//! `$XDG_DATA_HOME/tensile/VERSION-HASH`, else `~/.local/share/tensile/VERSION-HASH`, else the
//! temporary folder's), once per process, each file atomically, so `cargo install --path .`
//! then `tensile sim` works from an empty folder. No path of the build machine is used.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The default robot and world model.
pub const DEFAULT_MODEL: &str = "models/icosahedron.toml";

/// The controller `tensile sim` runs when none is given.
pub const DEFAULT_CONTROLLER: &str = "cdn/controllers/reactive.cdn";

/// The embedded shipped files: `(path relative to the repository, bytes)`, sorted by path.
pub static SHIPPED: &[(&str, &[u8])] = include!(concat!(env!("OUT_DIR"), "/shipped.rs"));

/// The folders searched for a relative path, in order (the current folder first).
pub fn search_path() -> Vec<PathBuf> {
    let mut roots = vec![PathBuf::new()];
    if let Some(p) = std::env::var_os("TENSILE_PATH") {
        roots.extend(std::env::split_paths(&p).filter(|p| !p.as_os_str().is_empty()));
    }
    if let Some(share) = std::env::current_exe().ok().and_then(|e| Some(e.parent()?.parent()?.join("share/tensile"))) {
        roots.push(share);
    }
    roots
}

/// A shipped or user file (or folder) named relative to the repository (`models/...`,
/// `cdn/...`): the first hit on the [`search_path`], else the unpacked embedded copy, else the
/// path as given (whose reading then fails with the usual located error).
pub fn locate(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    for root in search_path().iter().skip(1) {
        let p = root.join(path);
        if p.exists() {
            return p;
        }
    }
    let key = path.to_string_lossy().replace('\\', "/");
    let key = key.trim_start_matches("./");
    let folder = format!("{}/", key.trim_end_matches('/'));
    if SHIPPED.iter().any(|(name, _)| *name == key || name.starts_with(&folder)) {
        if let Some(dir) = unpacked() {
            return dir.join(key);
        }
    }
    path.to_path_buf()
}

/// The folders a displayed path is made relative to: the current folder, the search path and
/// the unpacked data folder (when it exists).
pub fn roots() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::env::current_dir().into_iter().collect();
    out.extend(search_path().into_iter().skip(1));
    let dir = data_dir();
    if dir.is_dir() {
        out.push(dir);
    }
    out
}

/// The folder the embedded files unpack into (see the module doc): always a `VERSION-HASH`
/// folder, so two versions never share their files.
pub fn data_dir() -> PathBuf {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    let tag = TAG.get_or_init(|| format!("{}-{}", env!("CARGO_PKG_VERSION"), &content_hash()[..12]));
    if let Some(d) = std::env::var_os("TENSILE_DATA_DIR") {
        return PathBuf::from(d).join(tag);
    }
    let base = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("tensile").join(tag)
}

/// sha256 over every embedded file's path and bytes, hex.
fn content_hash() -> String {
    let mut h = Sha256::new();
    for (name, bytes) in SHIPPED {
        h.update(name.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Unpacks the embedded files, once per process (a file already holding the same bytes is
/// left alone; each file is written atomically, so concurrent processes never see half a
/// file); the folder, or None when one of its files cannot be written.
fn unpacked() -> Option<PathBuf> {
    static DONE: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let dir = data_dir();
        for (name, bytes) in SHIPPED {
            let p = dir.join(name);
            if std::fs::read(&p).ok().as_deref() != Some(*bytes) {
                crate::trace::write_atomic(&p, bytes).ok()?;
            }
        }
        Some(dir)
    })
    .clone()
}

/// Whether `path` lies in the unpacked data folder (files there are rewritten from the
/// embedded copy, so tensile never writes results into it).
pub fn is_unpacked(path: &Path) -> bool {
    let dir = data_dir();
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    abs(path).starts_with(abs(&dir))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_files_are_embedded_byte_for_byte() {
        let names: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
        for must in [DEFAULT_MODEL, DEFAULT_CONTROLLER, "cdn/lib/robot.cdn"] {
            assert!(names.contains(&must), "{must} is not embedded: {names:?}");
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for (name, bytes) in SHIPPED {
            assert_eq!(std::fs::read(root.join(name)).unwrap(), *bytes, "{name}");
        }
    }

    #[test]
    fn an_existing_path_is_taken_as_given() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert_eq!(locate(&p), p);
    }
}
