//! fuzz/exec: running one case as a child process and judging how it ended.
//!
//! The child is the release `tensile` binary, run in the case's scratch folder with stdin from
//! /dev/null, `NO_COLOR=1`, `RUST_BACKTRACE=0`, no core dumps, an address-space cap
//! (`RLIMIT_AS`, 2 GB by default) and a wall-clock timeout (10 s by default; the child is
//! killed). `TENSILE_PATH` lists the repository's folders, so a case's `include "reactive.cdn"`,
//! `../lib/robot.cdn` and `models/icosahedron.toml` resolve as they do in the repository.
//!
//! A case fails when the child panics (`panicked at` on stderr, or exit code 101), dies by a
//! signal (SIGSEGV, SIGABRT: `memory allocation ... failed` is `oom`, `has overflowed its
//! stack` is `stack-overflow`), runs out of time, or ends with an uncoded error: an exit code
//! other than 0 and 2 without a diagnostic code on stderr. A code is `[E123]` (ariadne's
//! `[E123] Error:`), `error[E123]` (a diagnostic without a source), or `E123:` / `E123]` on a
//! line starting with `error:`. Exit code 2 is a usage error (clap's `error: unexpected
//! argument ...`, tensile's own `UsageError`s) and is fine: the user gave a bad command line
//! and was told so. `tensile test` exiting 1 with `FAIL  FILE` lines is a failed golden test,
//! not an error. `tensile plot` exiting 0 must not write `NaN` or `inf` into the SVG.

use super::cases::Case;
use std::io::Read;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Where and how cases run.
#[derive(Clone, Debug)]
pub struct Runner {
    /// The `tensile` binary.
    pub bin: PathBuf,
    /// The repository root (for `TENSILE_PATH`).
    pub repo: PathBuf,
    /// A folder for the unpacked shipped files (`TENSILE_DATA_DIR`).
    pub data_dir: PathBuf,
    /// Wall-clock limit per case.
    pub timeout: Duration,
    /// Address-space limit in bytes.
    pub memory: u64,
}

/// How a case ended.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The exit code, if it exited.
    pub code: Option<i32>,
    /// The signal that ended it, if any.
    pub signal: Option<i32>,
    /// Whether it was killed for running out of time.
    pub timed_out: bool,
    /// Its stderr (the first 256 KB).
    pub stderr: String,
    /// Wall time.
    pub elapsed: Duration,
    /// `None` when the case passed, else the failure's kind (`panic`, `signal`, `oom`,
    /// `stack-overflow`, `timeout`, `uncoded`, `nan-plot`).
    pub failure: Option<&'static str>,
}

impl Outcome {
    /// A short description: exit status and the stderr line that matters.
    pub fn symptom(&self) -> String {
        let status = match (self.timed_out, self.signal, self.code) {
            (true, _, _) => format!("killed after {:.1} s", self.elapsed.as_secs_f64()),
            (_, Some(s), _) => format!("signal {s} ({})", signal_name(s)),
            (_, _, Some(c)) => format!("exit {c}"),
            _ => "?".into(),
        };
        let line = key_line(&self.stderr);
        if line.is_empty() {
            status
        } else {
            format!("{status}: {line}")
        }
    }
}

/// The stderr line that says the most: the panic message, else the first `error` line, else
/// the first line.
pub fn key_line(stderr: &str) -> String {
    let lines: Vec<&str> = stderr.lines().collect();
    if let Some(i) = lines.iter().position(|l| l.contains("panicked at")) {
        let msg = lines.get(i + 1).copied().unwrap_or("");
        return format!("{} {}", lines[i].trim(), msg.trim()).chars().take(300).collect();
    }
    let l = lines
        .iter()
        .find(|l| l.contains("rror") || l.contains("memory allocation") || l.contains("overflow"))
        .or(lines.first())
        .copied()
        .unwrap_or("");
    l.trim().chars().take(300).collect()
}

fn signal_name(s: i32) -> &'static str {
    match s {
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        _ => "signal",
    }
}

/// Writes a case's files into `dir` (emptied first).
pub fn lay_out(dir: &Path, files: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir)?;
    for (name, bytes) in files {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(p, bytes)?;
    }
    Ok(())
}

impl Runner {
    fn tensile_path(&self) -> String {
        let r = &self.repo;
        let dirs =
            [r.join("cdn/controllers"), r.join("cdn/lib"), r.join("cdn/examples"), r.join("tests/codyn"), r.clone()];
        dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(":")
    }

    /// Runs `case` in `dir` and judges it.
    pub fn run(&self, dir: &Path, case: &Case) -> Outcome {
        if let Err(e) = lay_out(dir, &case.files) {
            return Outcome {
                code: None,
                signal: None,
                timed_out: false,
                stderr: format!("fuzz: cannot write the case into {}: {e}", dir.display()),
                elapsed: Duration::ZERO,
                failure: None,
            };
        }
        let mut cmd = Command::new(&self.bin);
        cmd.args(&case.args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .env("NO_COLOR", "1")
            .env("RUST_BACKTRACE", "0")
            .env("TENSILE_PATH", self.tensile_path())
            .env("TENSILE_DATA_DIR", &self.data_dir)
            .env_remove("TENSILE_BLESS")
            .env_remove("CODYN_IMPORT_PATH");
        let memory = self.memory;
        // SAFETY: only async-signal-safe calls (setrlimit) between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                let cap = libc::rlimit { rlim_cur: memory as libc::rlim_t, rlim_max: memory as libc::rlim_t };
                let none = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
                if libc::setrlimit(libc::RLIMIT_AS, &cap) != 0 || libc::setrlimit(libc::RLIMIT_CORE, &none) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let start = Instant::now();
        let mut child = match cmd.spawn() {
            Ok(c) => c,
            Err(e) => {
                return Outcome {
                    code: None,
                    signal: None,
                    timed_out: false,
                    stderr: format!("fuzz: cannot start {}: {e}", self.bin.display()),
                    elapsed: Duration::ZERO,
                    failure: None,
                }
            }
        };
        let mut pipe = child.stderr.take().expect("piped stderr");
        let reader = std::thread::spawn(move || {
            let mut kept = Vec::new();
            let mut buf = [0u8; 8192];
            while let Ok(n) = pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                if kept.len() < 256 << 10 {
                    kept.extend_from_slice(&buf[..n]);
                }
            }
            kept
        });
        let mut timed_out = false;
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break Some(s),
                Ok(None) if start.elapsed() > self.timeout => {
                    timed_out = true;
                    let _ = child.kill();
                    break child.wait().ok();
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(3)),
                Err(_) => break None,
            }
        };
        let elapsed = start.elapsed();
        let stderr = String::from_utf8_lossy(&reader.join().unwrap_or_default()).into_owned();
        let (code, signal) = match status {
            Some(s) => (s.code(), s.signal()),
            None => (None, None),
        };
        let mut o = Outcome { code, signal, timed_out, stderr, elapsed, failure: None };
        o.failure = judge(&case.args, &o, dir);
        o
    }
}

/// Whether stderr carries a diagnostic code (see the module doc).
pub fn has_code(stderr: &str) -> bool {
    let code_at = |l: &[u8], i: usize| {
        i + 4 <= l.len()
            && (l[i] == b'E')
            && l[i + 1..i + 4].iter().all(u8::is_ascii_digit)
            && l.get(i + 4).is_none_or(|c| !c.is_ascii_alphanumeric())
    };
    stderr.lines().any(|line| {
        let l = line.as_bytes();
        let error_line = line.trim_start().starts_with("error");
        (0..l.len()).any(|i| {
            code_at(l, i)
                && ((i > 0 && l[i - 1] == b'[') || (error_line && matches!(l.get(i + 4), Some(b':') | Some(b']'))))
        })
    })
}

/// The kind of failure, or None when the case passed.
pub fn judge(args: &[String], o: &Outcome, dir: &Path) -> Option<&'static str> {
    let e = &o.stderr;
    if o.timed_out {
        return Some("timeout");
    }
    if e.contains("memory allocation of") && e.contains("failed") {
        return Some("oom");
    }
    if e.contains("has overflowed its stack") {
        return Some("stack-overflow");
    }
    if e.contains("panicked at") || o.code == Some(101) {
        return Some("panic");
    }
    if o.signal.is_some() || o.code.is_none() {
        return Some("signal");
    }
    match o.code {
        Some(0) => {
            if args.first().map(String::as_str) == Some("plot") {
                let out = args.iter().position(|a| a == "-o").and_then(|i| args.get(i + 1));
                if let Some(svg) = out.and_then(|f| std::fs::read_to_string(dir.join(f)).ok()) {
                    if non_finite_number(&svg) {
                        return Some("nan-plot");
                    }
                }
            }
            None
        }
        Some(2) => None,
        Some(1) if has_code(e) => None,
        Some(1) if args.first().map(String::as_str) == Some("test") && e.lines().any(|l| l.starts_with("FAIL  ")) => {
            None
        }
        _ => Some("uncoded"),
    }
}

/// Whether an SVG holds `NaN` or `inf` as a number (in an attribute or a path, not as text
/// between tags).
pub fn non_finite_number(svg: &str) -> bool {
    let b = svg.as_bytes();
    ["NaN", "inf"].iter().any(|w| {
        svg.match_indices(w).any(|(i, _)| {
            let before = if i == 0 { b' ' } else { b[i - 1] };
            let after = b.get(i + w.len()).copied().unwrap_or(b' ');
            matches!(before, b'"' | b' ' | b',' | b'-' | b'(' | b'M' | b'L' | b'=') && !after.is_ascii_alphabetic()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::has_code;

    #[test]
    fn codes() {
        assert!(has_code("[E101] Error: syntax error"));
        assert!(has_code("error[E501]: bad"));
        assert!(has_code("error: trace.csv: E802: line 3"));
        assert!(!has_code("error: cannot read"));
        assert!(!has_code("error: E1011 x"));
        assert!(!has_code("note: E101: x"));
    }
}
