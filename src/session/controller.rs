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
        Controller::load_within(path, defines, params, crate::model::Limits::default())
    }

    /// [`Controller::load`] under the loading budgets `limits`.
    pub fn load_within(
        path: &Path,
        defines: &[(String, String)],
        params: &[String],
        limits: crate::model::Limits,
    ) -> Result<Controller, Failed> {
        let path = super::data::locate(path);
        let mut sources = SourceMap::new();
        let mut opts = load_options(defines, params).map_err(|d| Failed::usage(d))?;
        opts.limits = limits;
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

/// The load's build-time warnings (W2xx), then a warning for each `-D` that the network
/// neither declares nor uses (a likely typo that would silently run the defaults),
/// suggesting the nearest define.
pub fn unused_defines(net: &Network) -> Vec<Diagnostic> {
    let mut out = net.warnings.clone();
    out.extend(net.unused_defines.iter().map(|name| {
        let known = net.defines.iter().map(|(n, _)| n.as_str()).filter(|n| !net.unused_defines.iter().any(|u| u == n));
        let mut d = Diagnostic::error(
            "W201",
            format!("-D {name} is not a define of this network (nothing declares or uses it)"),
            Span::DUMMY,
        );
        d.severity = Severity::Warning;
        d.hint = did_you_mean(name, known);
        d
    }));
    out
}

/// The define in which a controller states the model settings it needs (`;`-separated
/// conditions `KEY OP NUMBER` on the model's keys, OP one of `>`, `>=`, `<`, `<=`, `==`, `!=`),
/// e.g. `defines { requires = "payload.anchor_radius > 0" }`.
pub const REQUIRES: &str = "requires";

impl Controller {
    /// E606 for each condition of the controller's `requires` define that `model` (with its
    /// overrides) does not meet, located at the condition in the controller's sources; E606
    /// too for a condition that does not parse or names no model key.
    pub fn check_requires(&self, model: &crate::physics::ModelFile) -> Result<(), Failed> {
        let Some((_, text)) = self.network.defines.iter().find(|(n, _)| n == REQUIRES) else { return Ok(()) };
        let table = toml::Value::try_from(model).ok();
        let errors: Vec<Diagnostic> = text
            .split(';')
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .filter_map(|cond| {
                let span = self.find_span(cond);
                let d = |msg: String| Diagnostic::error("E606", msg, span);
                let Some((key, op, want)) = parse_condition(cond) else {
                    return Some(d(format!("cannot read the requirement `{cond}`")).hint("write KEY OP NUMBER, e.g. `payload.anchor_radius > 0`"));
                };
                let have = table.as_ref().and_then(|t| key.split('.').try_fold(t, |v, k| v.get(k))).and_then(|v| {
                    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
                });
                match have {
                    None => Some(d(format!("the requirement `{cond}` names no numeric model key `{key}`"))),
                    Some(x) if holds(x, op, want) => None,
                    Some(x) => Some(
                        d(format!("this controller requires {key} {op} {want}; the model has {key} = {x}"))
                            .label("required here")
                            .hint(format!("run it with a model that meets it, e.g. `-p {key}=...` or its scenario in cdn/scenarios/")),
                    ),
                }
            })
            .collect();
        match errors.is_empty() {
            true => Ok(()),
            false => Err(Failed::new(self.sources.clone(), errors)),
        }
    }

    /// The first place a condition's text appears in the controller's sources.
    fn find_span(&self, text: &str) -> Span {
        self.sources
            .files()
            .iter()
            .enumerate()
            .find_map(|(i, f)| {
                f.text.find(text).map(|at| Span::new(crate::source::FileId(i as u32), at, at + text.len()))
            })
            .unwrap_or(Span::DUMMY)
    }
}

/// `KEY OP NUMBER`.
fn parse_condition(c: &str) -> Option<(&str, &str, f64)> {
    let ops = [">=", "<=", "==", "!=", ">", "<"];
    let (at, op) = ops.iter().filter_map(|op| c.find(op).map(|i| (i, *op))).min_by_key(|(i, op)| (*i, 2 - op.len()))?;
    let key = c[..at].trim();
    let value = c[at + op.len()..].trim().parse().ok()?;
    (!key.is_empty()).then_some((key, op, value))
}

fn holds(x: f64, op: &str, want: f64) -> bool {
    match op {
        ">" => x > want,
        ">=" => x >= want,
        "<" => x < want,
        "<=" => x <= want,
        "==" => x == want,
        _ => x != want,
    }
}
