//! session/controller: a controller network loaded once, for one run or a thousand.
//!
//! Owns: loading a controller file with its defines and variable overrides (the library
//! folders found on the data search path), the warnings of that load (a `-D` that the
//! network neither declares nor uses, a controller that drives no plant input) as
//! diagnostics, the files it read (for the manifest) and its resolved defines; and its
//! compiled [`Program`] for a plant, made on first use and reused by every later run on a
//! plant with the same ports (the `| in` variables take each run's plant values at begin).

use super::Failed;
use crate::diagnostic::{did_you_mean, Diagnostic, Severity};
use crate::model::network::Network;
use crate::model::LoadOptions;
use crate::sim::couple::Compiled;
use crate::source::{SourceMap, Span};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A loaded controller network.
pub struct Controller {
    /// The controller file.
    pub path: PathBuf,
    /// The network, as built.
    pub network: Arc<Network>,
    /// The sources read (for rendering diagnostics of later phases).
    pub sources: SourceMap,
    /// The controller file then every file it included or imported.
    pub files: Vec<PathBuf>,
    /// Warnings of the load.
    pub warnings: Vec<Diagnostic>,
    /// The define overrides it was loaded with, as given.
    pub define_overrides: Vec<(String, String)>,
    /// The variable overrides (`node.var=value`) it was loaded with, as given.
    pub params: Vec<String>,
    /// The program compiled for the last plant ports it ran on.
    pub(crate) compiled: std::sync::Mutex<Option<Compiled>>,
}

impl Controller {
    /// Loads `path` (located on the data search path) with `defines` and the controller's
    /// `params` overrides (`node.var=value`).
    pub fn load(path: &Path, defines: &[(String, String)], params: &[String]) -> Result<Controller, Failed> {
        let path = super::data::locate(path);
        let mut sources = SourceMap::new();
        let opts = load_options(defines, params).map_err(|d| Failed::usage(d))?;
        let net = match crate::model::load_file(&mut sources, &path, &opts) {
            Ok(n) => n,
            Err(ds) => return Err(Failed::new(sources, ds)),
        };
        let files = super::manifest::loaded_files(&sources);
        let warnings = unused_defines(&net);
        Ok(Controller {
            path,
            network: Arc::new(net),
            sources,
            files,
            warnings,
            define_overrides: defines.to_vec(),
            params: params.to_vec(),
            compiled: std::sync::Mutex::new(None),
        })
    }

    /// The controller's resolved defines, sorted by name.
    pub fn defines(&self) -> &[(String, String)] {
        &self.network.defines
    }

    /// The file name, for progress labels and titles.
    pub fn file_name(&self) -> String {
        self.path.file_name().map_or_else(|| self.path.display().to_string(), |n| n.to_string_lossy().into_owned())
    }
}

/// The load options of a controller: the defines, the `KEY=VALUE` overrides split, and the
/// shipped library folder.
pub fn load_options(defines: &[(String, String)], params: &[String]) -> Result<LoadOptions, Diagnostic> {
    let params = params
        .iter()
        .map(|s| {
            super::spec::key_value(s)
                .ok_or_else(|| Diagnostic::error("E709", format!("-p expects NAME=VALUE, got `{s}`"), Span::DUMMY))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(LoadOptions { defines: defines.to_vec(), params, library: library_dirs(), ..Default::default() })
}

/// The library folders includes fall back to: the shipped `cdn/lib`.
pub fn library_dirs() -> Vec<PathBuf> {
    let robot = super::data::locate(Path::new("cdn/lib/robot.cdn"));
    robot.parent().filter(|_| robot.is_file()).map(|p| vec![p.to_path_buf()]).unwrap_or_default()
}

/// A warning for each `-D` that the network neither declares nor uses (a likely typo that
/// would silently run the defaults), suggesting the nearest define.
pub fn unused_defines(net: &Network) -> Vec<Diagnostic> {
    net.unused_defines
        .iter()
        .map(|name| {
            let known =
                net.defines.iter().map(|(n, _)| n.as_str()).filter(|n| !net.unused_defines.iter().any(|u| u == n));
            let mut d = Diagnostic::error(
                "W201",
                format!("-D {name} is not a define of this network (nothing declares or uses it)"),
                Span::DUMMY,
            );
            d.severity = Severity::Warning;
            d.hint = did_you_mean(name, known);
            d
        })
        .collect()
}
