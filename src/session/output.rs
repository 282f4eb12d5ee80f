//! session/output: an output folder of a run, whose tensile files are replaced whole.
//!
//! Owns: the names of every file a run may leave in its folder ([`OutputDir::FILES`]), and
//! replacing them so that no failure destroys data: the new files are first written beside
//! the old ones as temporary files, and only when all of them are complete are they renamed
//! into place; the earlier run's files that this run does not replace are removed then, but
//! only those the earlier run's `manifest.json` lists as written by tensile (`outputs`), so a
//! file the user put in the folder is never touched. Anything at an output name that is not a
//! regular file (a symlink, a FIFO, a device) is refused before the run (E716), and the folder
//! is checked writable before the run (E713). A complete run writes `trace.csv` and
//! `summary.json`, one that stopped early or was interrupted `trace.partial.csv` and
//! `summary.partial.json`, both `manifest.json` and `scene.json`.

use super::{Failed, Manifest, Outcome};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::trace::view::Scene;
use crate::trace::{check_replaceable, write_atomic};
use std::path::{Path, PathBuf};

/// A file that could not be written or removed (E716).
#[derive(Debug, thiserror::Error)]
#[error("cannot {what} `{}`: {error}", path.display())]
pub struct OutputError {
    /// `write` or `remove the old`.
    pub what: &'static str,
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub error: std::io::Error,
}

impl OutputError {
    /// Its code.
    pub const CODE: &'static str = "E716";
}

fn usage(code: &'static str, message: String) -> Failed {
    Failed::usage(Diagnostic::error(code, message, Span::DUMMY))
}

/// A run's output folder (created when missing).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDir {
    path: PathBuf,
}

impl OutputDir {
    /// Every file a run may leave in its output folder.
    pub const FILES: &'static [&'static str] = &[
        "trace.csv",
        "trace.partial.csv",
        "summary.json",
        "summary.partial.json",
        "manifest.json",
        "scene.json",
        "trajectory.svg",
        "outputs.svg",
        "view.html",
    ];

    /// The folder at `path`, created when missing, checked before a run: it must be a folder
    /// (E713) that can be written in (E713), and no output name in it may be a symlink, a
    /// FIFO or a device (E716).
    pub fn new(path: impl Into<PathBuf>) -> Result<OutputDir, Failed> {
        let path = path.into();
        if !path.exists() {
            std::fs::create_dir_all(&path)
                .map_err(|e| usage("E713", format!("cannot create the output folder `{}`: {e}", path.display())))?;
        }
        if !path.is_dir() {
            let msg = format!(
                "the output folder `{}` is not a folder; give -o a folder (it is created when missing)",
                path.display()
            );
            return Err(usage("E713", msg));
        }
        let probe = path.join(format!(".tensile-probe.{}.tmp", std::process::id()));
        std::fs::File::create(&probe)
            .and_then(|_| std::fs::remove_file(&probe))
            .map_err(|e| usage("E713", format!("cannot write in the output folder `{}`: {e}", path.display())))?;
        for name in Self::FILES {
            let p = path.join(name);
            check_replaceable(&p).map_err(|e| usage("E716", format!("will not replace `{}`: {e}", p.display())))?;
        }
        Ok(OutputDir { path })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `DIR/name`.
    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// The files of [`OutputDir::FILES`] that the folder's `manifest.json` lists as
    /// written by tensile (none when there is no manifest or it lists none).
    pub fn written_before(&self) -> Vec<&'static str> {
        let text = crate::source::read_text(&self.path.join("manifest.json"), crate::source::MAX_SOURCE_BYTES);
        let listed: Vec<String> = text
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| serde_json::from_value(v.get("outputs")?.clone()).ok())
            .unwrap_or_default();
        Self::FILES.iter().copied().filter(|f| listed.iter().any(|l| l == f)).collect()
    }

    /// Removes the files an earlier run wrote (as its manifest lists them) that are not in
    /// `keep`; never a file tensile did not write.
    pub fn clear_except(&self, keep: &[&str]) -> Result<(), OutputError> {
        for name in self.written_before() {
            let path = self.path.join(name);
            if !keep.contains(&name) && std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
                std::fs::remove_file(&path).map_err(|error| OutputError { what: "remove the old", path, error })?;
            }
        }
        Ok(())
    }

    /// Writes `DIR/name` atomically; returns its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        let path = self.path.join(name);
        write_atomic(&path, bytes).map_err(|error| OutputError { what: "write", path: path.clone(), error })?;
        Ok(path)
    }

    /// A new temporary file in the folder for a trace to stream into while the run goes
    /// (`Session::stream_to`); [`OutputDir::write_run`] moves it into place.
    pub fn trace_stream(&self) -> Result<(std::fs::File, PathBuf), OutputError> {
        let path = self.path.join(format!(".trace.{}.stream.tmp", std::process::id()));
        let file =
            std::fs::File::create(&path).map_err(|error| OutputError { what: "write", path: path.clone(), error })?;
        Ok((file, path))
    }

    /// Writes a run's trace and summary (as `.partial` when it stopped early or was
    /// interrupted), its manifest (listing `extra` among its outputs too: the plots or page
    /// written next) and its scene; returns the trace's path. Every file is written as a
    /// temporary file first; only when all are complete are the earlier run's files removed
    /// and the new ones renamed into place, so a failure leaves the earlier results whole. A
    /// trace that streamed into `streamed` (from [`OutputDir::trace_stream`]) is moved into
    /// place; one the run records as no columns (`--record none`) writes no trace file.
    pub fn write_run(
        &self,
        outcome: &Outcome,
        manifest: &Manifest,
        scene: &Scene,
        streamed: Option<&Path>,
        extra: &[&str],
    ) -> Result<PathBuf, OutputError> {
        let partial = outcome.failure.is_some() || outcome.interrupted.is_some();
        let (t, s) =
            if partial { ("trace.partial.csv", "summary.partial.json") } else { ("trace.csv", "summary.json") };
        let mut staged = Staged { dir: self, files: Vec::new() };
        if let (Some(tmp), Some(e)) = (streamed, &outcome.trace_error) {
            let _ = std::fs::remove_file(tmp);
            let error = std::io::Error::other(e.clone());
            return Err(OutputError { what: "write", path: self.path.join(t), error });
        }
        match streamed {
            Some(tmp) => staged.adopt(t, tmp)?,
            None if outcome.trace.columns.is_empty() => {}
            None => staged.add(t, &outcome.trace.to_csv())?,
        }
        staged.add(s, summary_json(&outcome.summary, outcome.interrupted).as_bytes())?;
        staged.add("scene.json", (serde_json::to_string(scene).unwrap_or_default() + "\n").as_bytes())?;
        let mut outputs: Vec<&str> = staged.files.iter().map(|(n, _)| *n).chain(["manifest.json"]).collect();
        outputs.extend(extra.iter().filter(|e| Self::FILES.contains(e)));
        let mut manifest = manifest.clone();
        manifest.outputs = outputs.iter().map(|s| s.to_string()).collect();
        manifest.finished(outcome);
        staged.add("manifest.json", manifest.to_json().as_bytes())?;
        self.clear_except(&outputs)?;
        staged.commit()?;
        Ok(self.path.join(t))
    }
}

/// New files written beside the old ones, renamed into place together by [`Staged::commit`]
/// and removed if dropped before.
struct Staged<'a> {
    dir: &'a OutputDir,
    files: Vec<(&'static str, PathBuf)>,
}

impl Staged<'_> {
    fn tmp(&self, name: &str) -> PathBuf {
        self.dir.path.join(format!(".{name}.{}.staged.tmp", std::process::id()))
    }

    fn add(&mut self, name: &'static str, bytes: &[u8]) -> Result<(), OutputError> {
        use std::io::Write;
        let tmp = self.tmp(name);
        let failed = |error| OutputError { what: "write", path: self.dir.path.join(name), error };
        let written = std::fs::File::create(&tmp).and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        });
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(failed(e));
        }
        self.files.push((name, tmp));
        Ok(())
    }

    fn adopt(&mut self, name: &'static str, streamed: &Path) -> Result<(), OutputError> {
        let synced = std::fs::File::open(streamed).and_then(|f| f.sync_all());
        if let Err(error) = synced {
            let _ = std::fs::remove_file(streamed);
            return Err(OutputError { what: "write", path: self.dir.path.join(name), error });
        }
        self.files.push((name, streamed.to_path_buf()));
        Ok(())
    }

    fn commit(mut self) -> Result<(), OutputError> {
        for (name, tmp) in std::mem::take(&mut self.files) {
            let to = self.dir.path.join(name);
            check_replaceable(&to).and_then(|_| std::fs::rename(&tmp, &to)).map_err(|error| OutputError {
                what: "write",
                path: to,
                error,
            })?;
        }
        Ok(())
    }
}

impl Drop for Staged<'_> {
    fn drop(&mut self) {
        for (_, tmp) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// A run's figures as pretty JSON (a final newline); an interrupted run adds
/// `"interrupted": true` and the simulated time it reached.
pub fn summary_json(summary: &crate::sim::summary::Summary, interrupted: Option<f64>) -> String {
    let Some(t) = interrupted else { return serde_json::to_string_pretty(summary).unwrap_or_default() + "\n" };
    #[derive(serde::Serialize)]
    struct Interrupted<'a> {
        #[serde(flatten)]
        summary: &'a crate::sim::summary::Summary,
        interrupted: bool,
        time_reached: f64,
    }
    let v = Interrupted { summary, interrupted: true, time_reached: t };
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}
