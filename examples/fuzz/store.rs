//! fuzz/store: kept cases in `tests/fuzz/`, their one-line `.cmd` files, and `known.txt`.
//!
//! A kept case is `KIND_HASH.EXT` (plus any other files it needs: `KIND_HASH.cdn` beside a
//! mutated `KIND_HASH.golden.csv`, or the folder `KIND_HASH/` of a `tensile view` case) and
//! `KIND_HASH.cmd`, the command line it ran from inside `tests/fuzz/` (shell quoting, a
//! trailing `# ...` comment naming the seed file, the run seed and the case number). HASH is
//! the hash of the failure's signature, so the same bug found again gets the same name.
//!
//! `known.txt` lists cases of bugs in modules owned by someone else: one `FILE REASON` per
//! line (`#` comments). Replaying skips their failures (and says when one passes again).

use super::cases::Case;
use std::path::{Path, PathBuf};

/// Whether an argument needs quotes in a shell.
fn plain(a: &str) -> bool {
    !a.is_empty() && a.bytes().all(|c| c.is_ascii_alphanumeric() || b"_./:=,+-@%".contains(&c))
}

/// An argument as a shell word.
pub fn quote(a: &str) -> String {
    if plain(a) {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

/// Splits a `.cmd` line into words (single quotes, backslash escapes, `#` comments), dropping
/// a leading `tensile`.
pub fn split(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur: Option<String> = None;
    let mut chars = line.trim_end_matches(['\n', '\r']).chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                let w = cur.get_or_insert_with(String::new);
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    w.push(q);
                }
            }
            '\\' => {
                if let Some(n) = chars.next() {
                    cur.get_or_insert_with(String::new).push(n);
                }
            }
            '#' if cur.is_none() => break,
            c if c == ' ' || c == '\t' => {
                if let Some(w) = cur.take() {
                    words.push(w);
                }
            }
            c => cur.get_or_insert_with(String::new).push(c),
        }
    }
    if let Some(w) = cur {
        words.push(w);
    }
    if words.first().map(String::as_str) == Some("tensile") {
        words.remove(0);
    }
    words
}

/// `case...` renamed to `stem...` (a file name or an argument naming a case file).
fn rename(s: &str, stem: &str) -> String {
    if s == "case" {
        stem.to_string()
    } else if let Some(rest) = s.strip_prefix("case.").or_else(|| s.strip_prefix("case/")) {
        format!("{stem}{}{rest}", &s[4..5])
    } else {
        s.to_string()
    }
}

/// Writes a case into `dir` as `stem.*` and `stem.cmd`; returns the main file's path.
pub fn save(dir: &Path, stem: &str, case: &Case, comment: &str) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let mut main = dir.join(format!("{stem}.cmd"));
    for (i, (name, bytes)) in case.files.iter().enumerate() {
        let p = dir.join(rename(name, stem));
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&p, bytes)?;
        if i == 0 {
            main = p;
        }
    }
    let args: Vec<String> = case.args.iter().map(|a| quote(&rename(a, stem))).collect();
    let comment = comment.replace(['\n', '\r'], " ");
    std::fs::write(dir.join(format!("{stem}.cmd")), format!("tensile {}  # {comment}\n", args.join(" ")))?;
    Ok(main)
}

/// A kept case read back: its stem, files (relative to the case folder) and arguments.
pub struct Kept {
    /// `KIND_HASH`.
    pub stem: String,
    /// The case.
    pub case: Case,
}

fn collect(dir: &Path, rel: &str, out: &mut Vec<(String, Vec<u8>)>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        let name = format!("{rel}/{}", p.file_name().unwrap_or_default().to_string_lossy());
        if p.is_dir() {
            collect(&p, &name, out);
        } else if let Ok(b) = std::fs::read(&p) {
            out.push((name, b));
        }
    }
}

/// Every kept case of `dir`, sorted by stem.
pub fn load(dir: &Path) -> Vec<Kept> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let names: Vec<String> = rd.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    let mut stems: Vec<String> = names.iter().filter_map(|n| n.strip_suffix(".cmd").map(str::to_string)).collect();
    stems.sort();
    let mut out = Vec::new();
    for stem in stems {
        let line = std::fs::read_to_string(dir.join(format!("{stem}.cmd"))).unwrap_or_default();
        let mut files = Vec::new();
        for n in &names {
            let p = dir.join(n);
            if n.starts_with(&format!("{stem}.")) && !n.ends_with(".cmd") && p.is_file() {
                files.push((n.clone(), std::fs::read(&p).unwrap_or_default()));
            } else if *n == stem && p.is_dir() {
                collect(&p, n, &mut files);
            }
        }
        files.sort();
        let case = Case { files, args: split(&line), main: None, origin: format!("tests/fuzz/{stem}.cmd") };
        out.push(Kept { stem, case });
    }
    out
}

/// The known cases: file name (or stem) to reason.
pub fn known(dir: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir.join("known.txt")).unwrap_or_default();
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (f, why) = l.split_once(char::is_whitespace).unwrap_or((l, ""));
            (f.to_string(), why.trim().to_string())
        })
        .collect()
}

/// Whether `stem` is listed in `known` (by stem or by any of its file names).
pub fn is_known(known: &[(String, String)], stem: &str) -> bool {
    known.iter().any(|(f, _)| f == stem || f.strip_prefix(stem).is_some_and(|r| r.starts_with('.')))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_round_trip() {
        let args = ["check", "a b.cdn", "it's", "", "--y", "com.*", "φ"];
        let line = format!("tensile {}  # seed 1", args.iter().map(|a| quote(a)).collect::<Vec<_>>().join(" "));
        assert_eq!(split(&line), args);
        assert_eq!(rename("case.golden.csv", "panic_1"), "panic_1.golden.csv");
        assert_eq!(rename("case/trace.csv", "panic_1"), "panic_1/trace.csv");
        assert_eq!(rename("case", "panic_1"), "panic_1");
        assert_eq!(rename("cases", "panic_1"), "cases");
    }
}
