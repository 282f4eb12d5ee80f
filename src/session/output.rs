//! session/output: an output folder of a run, whose tensile files are replaced whole.
//!
//! Owns: the names of every file a run may leave in its folder ([`OutputDir::FILES`]), clearing
//! only those (never a file tensile did not write) once the new results are ready, so the
//! folder never mixes two runs, and writing each file atomically (`trace::write_atomic`): a
//! complete run writes `trace.csv` and `summary.json`, one that stopped early
//! `trace.partial.csv` and `summary.partial.json`, both `manifest.json` and `scene.json`.

use super::{Failed, Manifest, Outcome};
use crate::trace::view::Scene;
use crate::trace::write_atomic;
use std::path::{Path, PathBuf};

/// A file that could not be written or removed.
#[derive(Debug, thiserror::Error)]
#[error("cannot {what} {}: {error}", path.display())]
pub struct OutputError {
    /// `write` or `remove the old`.
    pub what: &'static str,
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub error: std::io::Error,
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

    /// The folder at `path`, created when missing (so a folder that cannot be made fails
    /// before a run rather than after it); a usage failure when `path` is a file.
    pub fn new(path: impl Into<PathBuf>) -> Result<OutputDir, Failed> {
        let path = path.into();
        if !path.exists() {
            std::fs::create_dir_all(&path).map_err(|e| {
                Failed::usage(crate::diagnostic::Diagnostic::error(
                    "E713",
                    format!("cannot create the output folder `{}`: {e}", path.display()),
                    crate::source::Span::DUMMY,
                ))
            })?;
        }
        if path.exists() && !path.is_dir() {
            return Err(Failed::usage(crate::diagnostic::Diagnostic::error(
                "E713",
                format!(
                    "the output folder `{}` is a file; give -o a folder (it is created when missing)",
                    path.display()
                ),
                crate::source::Span::DUMMY,
            )));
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

    /// Removes the files an earlier run left (only those of [`OutputDir::FILES`]).
    pub fn clear(&self) -> Result<(), OutputError> {
        for name in Self::FILES {
            let path = self.path.join(name);
            if path.is_file() {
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

    /// Clears the folder, then writes a run's trace and summary (as `.partial` when it
    /// stopped early), its manifest and its scene; returns the trace's path. A trace that
    /// streamed into `streamed` (from [`OutputDir::trace_stream`]) is moved into place; one
    /// the run records as no columns (`--record none`) writes no trace file.
    pub fn write_run(
        &self,
        outcome: &Outcome,
        manifest: &Manifest,
        scene: &Scene,
        streamed: Option<&Path>,
    ) -> Result<PathBuf, OutputError> {
        let partial = outcome.failure.is_some();
        let (t, s) =
            if partial { ("trace.partial.csv", "summary.partial.json") } else { ("trace.csv", "summary.json") };
        let trace = self.path.join(t);
        if let (Some(tmp), Some(e)) = (streamed, &outcome.trace_error) {
            let _ = std::fs::remove_file(tmp);
            let error = std::io::Error::other(e.clone());
            return Err(OutputError { what: "write", path: trace, error });
        }
        let placed = match streamed {
            Some(tmp) => self.place(tmp, &trace),
            None => self.clear().and_then(|_| match outcome.trace.columns.is_empty() {
                true => Ok(()),
                false => self.write(t, &outcome.trace.to_csv()).map(drop),
            }),
        };
        if let (Err(_), Some(tmp)) = (&placed, streamed) {
            let _ = std::fs::remove_file(tmp);
        }
        placed?;
        self.write(s, summary_json(&outcome.summary).as_bytes())?;
        self.write("manifest.json", manifest.to_json().as_bytes())?;
        self.write("scene.json", (serde_json::to_string(scene).unwrap_or_default() + "\n").as_bytes())?;
        Ok(trace)
    }
}

impl OutputDir {
    /// Syncs a streamed trace, clears the folder and moves the trace to `to`.
    fn place(&self, tmp: &Path, to: &Path) -> Result<(), OutputError> {
        let failed = |error| OutputError { what: "write", path: to.to_path_buf(), error };
        std::fs::File::open(tmp).and_then(|f| f.sync_all()).map_err(failed)?;
        self.clear()?;
        std::fs::rename(tmp, to).map_err(failed)
    }
}

/// A run's figures as pretty JSON (a final newline).
pub fn summary_json(summary: &crate::sim::summary::Summary) -> String {
    serde_json::to_string_pretty(summary).unwrap_or_default() + "\n"
}
