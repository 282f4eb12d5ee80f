//! session/manifest: `manifest.json`, what an output folder was made from.
//!
//! Owns: the manifest's fields and their order (serde writes struct fields in declaration
//! order, maps sorted): the tensile version and git revision (from build.rs), the command
//! line, every input file with its sha256 (model, controller and each file it includes,
//! scenario), the controller's resolved defines, the `-p` overrides, terrain, seed, time
//! steps, duration, the rapier version and features, then the time reached, whether a
//! signal interrupted the run, and the files the run wrote into its folder. No timestamp: two identical runs
//! write identical manifests (apart from the command line when it differs). The command line
//! is passed in ([`Manifest::of`]), never read from the process.

use crate::physics::ModelFile;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

/// The git revision tensile was built from (`-dirty` with uncommitted changes), or `unknown`.
pub const GIT_REVISION: &str = env!("TENSILE_GIT_REVISION");

/// The manifest of one output folder.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Manifest {
    /// `CARGO_PKG_VERSION`.
    pub tensile_version: String,
    /// See [`GIT_REVISION`].
    pub git_revision: String,
    /// The program's arguments, the program first.
    pub command_line: Vec<String>,
    /// Every input file, in load order.
    pub files: Vec<FileEntry>,
    /// The controller's defines, name to final value (empty for the passive robot).
    pub defines: BTreeMap<String, String>,
    /// The `-p` overrides as given.
    pub params: Params,
    /// The terrain's description.
    pub terrain: String,
    /// The seed of the controller's `rand()` (none for the passive robot without `--seed`).
    pub seed: Option<u64>,
    /// Step sizes.
    pub time_steps: TimeSteps,
    /// Simulated duration asked for, s.
    pub duration: f64,
    /// The physics engine.
    pub rapier: Rapier,
    /// The simulated time the run reached (set when the folder is written).
    pub time_reached: Option<f64>,
    /// Whether the run was interrupted by a signal before its duration.
    pub interrupted: bool,
    /// The files of the folder this run wrote: the next run into the folder removes only
    /// these (see `OutputDir`).
    pub outputs: Vec<String>,
}

/// An input file and the sha256 of its bytes.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct FileEntry {
    /// `model`, `controller`, `include` or `scenario`.
    pub role: String,
    /// The path, relative to the repository or the current folder where it lies inside one.
    pub path: String,
    /// Lower-case hex sha256.
    pub sha256: String,
}

/// Overrides, split between the model file and the controller.
#[derive(Serialize, Debug, Clone, PartialEq, Default)]
pub struct Params {
    /// Model keys (`strings.k=800`).
    pub model: Vec<String>,
    /// Controller variables (`reactive.w=4`).
    pub controller: Vec<String>,
}

/// Step sizes of the run.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct TimeSteps {
    /// Controller step (ports exchanged, network integrated), s.
    pub controller_dt: f64,
    /// Physics step, s (controller_dt / substeps).
    pub physics_dt: f64,
    /// Physics steps per controller step.
    pub substeps: u32,
}

/// The rapier build.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Rapier {
    /// Crate version.
    pub version: String,
    /// Enabled features.
    pub features: Vec<String>,
}

/// Why a manifest cannot be made: an input file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("cannot read {}: {error}", path.display())]
pub struct ManifestError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub error: std::io::Error,
}

/// What a run was made from.
pub struct RunInfo<'a> {
    /// The model file (as given; resolved like the defaults).
    pub model_path: &'a Path,
    /// The loaded model.
    pub model: &'a ModelFile,
    /// The controller file then every file it loaded (empty for the passive robot).
    pub controller_files: &'a [PathBuf],
    /// The scenario file, when one was run.
    pub scenario: Option<&'a Path>,
    /// Resolved defines.
    pub defines: &'a [(String, String)],
    /// Overrides.
    pub params: Params,
    /// Seed.
    pub seed: Option<u64>,
    /// Duration, s.
    pub duration: f64,
}

impl Manifest {
    /// Records how the run ended: the time it reached and whether it was interrupted.
    pub fn finished(&mut self, outcome: &super::Outcome) {
        self.time_reached = Some(outcome.end.time);
        self.interrupted = outcome.interrupted.is_some();
    }

    /// The manifest of a run made by `command_line` (reads and hashes the files).
    pub fn of(info: &RunInfo, command_line: Vec<String>) -> Result<Manifest, ManifestError> {
        let mut files = Vec::new();
        let mut add = |role: &str, p: &Path| -> Result<(), ManifestError> {
            let path = display_path(p);
            if !files.iter().any(|f: &FileEntry| f.path == path) {
                let bytes = std::fs::read(p).map_err(|error| ManifestError { path: p.to_path_buf(), error })?;
                files.push(FileEntry { role: role.into(), path, sha256: sha256_hex(&bytes) });
            }
            Ok(())
        };
        if let Some(s) = info.scenario {
            add("scenario", s)?;
        }
        add("model", &super::data::locate(info.model_path))?;
        for (k, p) in info.controller_files.iter().enumerate() {
            add(if k == 0 { "controller" } else { "include" }, p)?;
        }
        let w = &info.model.world;
        Ok(Manifest {
            tensile_version: env!("CARGO_PKG_VERSION").into(),
            git_revision: GIT_REVISION.into(),
            command_line,
            files,
            defines: info.defines.iter().cloned().collect(),
            params: info.params.clone(),
            terrain: describe_terrain(info.model),
            seed: info.seed,
            time_steps: TimeSteps {
                controller_dt: w.controller_dt,
                physics_dt: w.controller_dt / w.substeps as f64,
                substeps: w.substeps,
            },
            duration: info.duration,
            rapier: Rapier {
                version: crate::physics::RAPIER_VERSION.into(),
                features: crate::physics::RAPIER_FEATURES.iter().map(|s| s.to_string()).collect(),
            },
            time_reached: None,
            interrupted: false,
            outputs: Vec::new(),
        })
    }

    /// The manifest as pretty JSON (a final newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }
}

/// The terrain's short description (`flat`, `slope 8°`, ...), as the manifest states it.
pub fn describe_terrain(model: &ModelFile) -> String {
    crate::physics::terrain::Terrain::new(&model.terrain, [0.0, 0.0]).describe()
}

/// Lower-case hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The files a controller's load read: every source-map entry that is a file on disk, once.
pub fn loaded_files(map: &crate::source::SourceMap) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    for f in map.files() {
        let p = normalise(&f.path);
        if p.is_file() && !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

/// `a/b/../c` → `a/c` (lexically; `..` at the start is kept).
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// A path as the manifest shows it: relative to the current folder or a folder of the data
/// search path when inside one, so manifests do not depend on where the repository lies.
pub fn display_path(p: &Path) -> String {
    let p = normalise(p);
    for root in super::data::roots() {
        if let Ok(rel) = p.strip_prefix(&root) {
            return rel.display().to_string();
        }
    }
    p.display().to_string()
}
