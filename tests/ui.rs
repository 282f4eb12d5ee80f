//! The corpus of broken inputs: every `tests/ui/*.cdn` must fail with a coded, located
//! diagnostic, rendered exactly as its golden `tests/ui/*.stderr` (review changes by eye;
//! regenerate with `TENSILE_BLESS=1 cargo test --release ui`). A line `# --limit NAME=VALUE`
//! in an input lowers a loading budget for it, as the flag does, so a budget's error is met
//! with a small input.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use tensile::diagnostic::{render, Diagnostic};
use tensile::integrate::Runner;
use tensile::source::SourceMap;

fn diagnose(path: &Path) -> (SourceMap, Vec<Diagnostic>) {
    let mut map = SourceMap::new();
    let mut opts = tensile::model::LoadOptions::default();
    let text = std::fs::read_to_string(path).expect("readable");
    for spec in text.lines().filter_map(|l| l.strip_prefix("# --limit ")) {
        opts.limits.set(spec.trim()).expect("a valid --limit line");
    }
    let net = match tensile::model::load_file(&mut map, path, &opts) {
        Ok(n) => n,
        Err(ds) => return (map, ds),
    };
    let program = match tensile::compile::compile(&net) {
        Ok(p) => p,
        Err(ds) => return (map, ds),
    };
    let mut r = Runner::new(Arc::new(program), net.method, 1);
    let steps = 200;
    let result = r.begin(0.0).and_then(|_| (0..steps).try_for_each(|_| r.step(0.01)));
    (map, result.err().into_iter().collect())
}

fn corpus() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir("tests/ui")
        .expect("tests/ui exists")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "cdn"))
        .collect();
    files.sort();
    files
}

#[test]
fn corpus_is_large_enough() {
    assert!(corpus().len() >= 25, "the ui corpus needs at least 25 broken inputs");
}

#[test]
fn every_broken_input_matches_its_golden_diagnostic() {
    let bless = std::env::var_os("TENSILE_BLESS").is_some();
    let mut mismatches = Vec::new();
    for f in corpus() {
        let (map, diags) = diagnose(&f);
        assert!(!diags.is_empty(), "{} produced no error", f.display());
        for d in &diags {
            assert!(d.code.starts_with('E') && d.code.len() == 4, "{}: bad code {}", f.display(), d.code);
            assert!(!d.span().is_dummy(), "{}: diagnostic {} has no source place", f.display(), d.code);
        }
        let text = render(&map, &diags, false);
        let golden = f.with_extension("stderr");
        if bless {
            std::fs::write(&golden, &text).expect("write golden");
            continue;
        }
        let want = std::fs::read_to_string(&golden).unwrap_or_default();
        if want != text {
            mismatches.push(format!("--- {}\n{}\n+++ got\n{}", golden.display(), want, text));
        }
    }
    assert!(mismatches.is_empty(), "golden diagnostics differ:\n{}", mismatches.join("\n"));
}
