//! Helpers shared by the test modules: running the built binary and scratch folders.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `tensile` binary of this build with `args`, from the repository root.
pub fn tensile(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tensile")).args(args).output().expect("run tensile")
}

/// The process' stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The process' stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh (emptied) scratch folder under target/.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Compares rendered diagnostics with their golden file, or rewrites it when blessing; a
/// difference is recorded in `failed` under the name `shown`.
pub fn compare_golden(golden: &Path, got: &str, bless: bool, shown: &Path, failed: &mut Vec<String>) {
    if bless {
        std::fs::write(golden, got).unwrap();
    } else if std::fs::read_to_string(golden).ok().as_deref() != Some(got) {
        failed.push(format!("{}:\n{got}", shown.display()));
    }
}

/// Fails with every recorded golden difference.
pub fn assert_goldens_match(failed: &[String]) {
    assert!(
        failed.is_empty(),
        "diagnostics differ from the goldens (TENSILE_BLESS=1 regenerates):\n{}",
        failed.join("\n")
    );
}
