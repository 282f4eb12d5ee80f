//! session/scenario: scenario files (`cdn/scenarios/NAME.toml`), one run described as data.
//!
//! Owns: reading a scenario (controller or `passive`, model, terrain, duration, seed,
//! monitor, `[defines]`, `[params]`, `[outputs]`, and for `tensile experiments` an
//! `[experiment]` table with the thesis' figure), its located E7xx diagnostics, and the
//! [`SimSpec`] it stands for (explicit values are laid over it with `SimSpec::overlay`).
//! Paths inside a scenario are taken beside the scenario file when they exist there, else
//! relative to the repository root, found on the data search path like the shipped defaults.
//!
//! E701 TOML syntax, E702 unknown key, E703 a value of the wrong type or a missing key,
//! E704 a named file does not exist, E705 a value out of range, E706 a controller together
//! with `passive = true`, E707 a model override or terrain the model rejects, E708 an
//! `[outputs] dir` that is absolute or climbs out of the working folder. Session-level
//! problems with a run's values: E709 a malformed `-p`, E710 a duration out of range, E711
//! controller overrides for the passive robot, E712 a `-m` that selects nothing, E713 an
//! output folder that is a file, cannot be made or cannot be written, E714 (library) a run of
//! a loaded controller asked for overrides it was not loaded with, E715 a manifest input that
//! cannot be read, E716 an output file that cannot be written or is not a regular file (a
//! symlink, FIFO, device), E717 a bad `-t` time range, E718 a `## from:step:to` test range
//! of a file under `tensile test` that is malformed or not the network's annotation
//! (`session/annotations.rs`).

use super::data::{locate as shipped, DEFAULT_MODEL};
use super::spec::{split_params, Outputs, SimSpec, DEFAULT_DURATION, MAX_DURATION};
use super::Failed;
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::source::{FileId, SourceMap, Span};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scenario, read and checked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scenario {
    /// The scenario file.
    pub path: PathBuf,
    /// Its name: the file stem (also an experiment's output folder).
    pub name: String,
    /// A one-line title.
    pub title: Option<String>,
    /// The controller, as written (relative to the repository root).
    pub controller: Option<String>,
    /// Run the passive robot.
    pub passive: bool,
    /// The model file, as written.
    pub model: Option<String>,
    /// `--terrain` spec.
    pub terrain: Option<String>,
    /// Simulated seconds.
    pub duration: Option<f64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Extra recorded variables (`-m`).
    pub monitor: Vec<String>,
    /// Defines as `NAME=VALUE` (sorted by name).
    pub defines: Vec<String>,
    /// Model and controller overrides as `KEY=VALUE` (sorted by key).
    pub params: Vec<String>,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Write the plots.
    pub plot: bool,
    /// Write the replay page.
    pub view: bool,
    /// The `[experiment]` table, when `tensile experiments` runs this scenario.
    pub experiment: Option<ExperimentInfo>,
}

/// What `tensile experiments` needs beyond the run itself.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExperimentInfo {
    /// Position in RESULTS.md (ascending, then by name).
    pub order: i64,
    /// The thesis' figure to compare with.
    pub thesis: String,
    /// When learning hands over to the CPG: the "after the switch" distance is measured from it.
    pub switch: Option<f64>,
    /// For an optimised scenario: the hand-tuned experiment it is compared with.
    pub hand_tuned: Option<String>,
    /// For an optimised scenario: the study that found it.
    pub study: Option<String>,
    /// For an optimised scenario: the summary field compared (`distance`, `mean_speed`, `climb`, ...).
    pub measure: Option<String>,
}

// Unknown top-level keys are reported by `unknown_keys` before serde sees the text (all of
// them, located), so `Raw` lets through the extra tables of a study file.
#[derive(Deserialize)]
struct Raw {
    title: Option<String>,
    controller: Option<Spanned<String>>,
    passive: Option<Spanned<bool>>,
    model: Option<Spanned<String>>,
    terrain: Option<String>,
    duration: Option<Spanned<f64>>,
    seed: Option<u64>,
    monitor: Option<Vec<String>>,
    defines: Option<Spanned<toml::Table>>,
    params: Option<Spanned<toml::Table>>,
    outputs: Option<RawOutputs>,
    experiment: Option<RawExperiment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutputs {
    dir: Option<Spanned<String>>,
    plot: Option<bool>,
    view: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    order: i64,
    thesis: String,
    switch: Option<f64>,
    hand_tuned: Option<String>,
    study: Option<String>,
    measure: Option<String>,
}

/// The keys of a scenario's top level, of its `[outputs]` and of its `[experiment]` table.
const KEYS: &[&str] = &[
    "title",
    "controller",
    "passive",
    "model",
    "terrain",
    "duration",
    "seed",
    "monitor",
    "defines",
    "params",
    "outputs",
    "experiment",
];
const OUTPUT_KEYS: &[&str] = &["dir", "plot", "view"];
const EXPERIMENT_KEYS: &[&str] = &["order", "thesis", "switch", "hand_tuned", "study", "measure"];

/// A path written in the scenario at `scenario`: beside the scenario when it exists there,
/// else relative to the repository (the current folder, then tensile's source tree).
pub fn locate(scenario: &Path, p: &str) -> PathBuf {
    let beside = scenario.parent().unwrap_or(Path::new("")).join(p);
    if Path::new(p).is_relative() && beside.is_file() {
        beside
    } else {
        shipped(Path::new(p))
    }
}

/// Whether a path names a scenario file (by its `.toml` extension).
pub fn is_scenario(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "toml")
}

/// Reads and checks the scenario at `path` (registered in `map` for diagnostics).
pub fn load(map: &mut SourceMap, path: &Path) -> Result<Scenario, Vec<Diagnostic>> {
    load_with(map, path, &[]).map(|(s, _, _)| s)
}

/// Reads and checks a scenario that may have the `extra` top-level tables too (a study
/// file is a scenario extended); also gives its text and file id for the caller's own checks.
pub fn load_with(
    map: &mut SourceMap,
    path: &Path,
    extra: &[&str],
) -> Result<(Scenario, String, FileId), Vec<Diagnostic>> {
    let text = crate::source::read_text(path, crate::source::MAX_SOURCE_BYTES).map_err(|e| match e {
        crate::source::ReadError::Io { error, .. } => {
            vec![Diagnostic::error("E704", format!("cannot read scenario `{}`: {error}", path.display()), Span::DUMMY)
                .hint("scenarios live in cdn/scenarios/, e.g. `tensile sim cdn/scenarios/reactive-flat.toml`")]
        }
        e => vec![Diagnostic::read(&e, Span::DUMMY)],
    })?;
    let file = map.add(path.display().to_string(), path, text.clone());
    let unknown = unknown_keys(file, &text, extra);
    if !unknown.is_empty() {
        return Err(unknown);
    }
    let raw: Raw = toml::from_str(&text).map_err(|e| vec![toml_error(file, &e)])?;
    let mut errors = Vec::new();
    let s = resolve(file, path, raw, &mut errors);
    if errors.is_empty() {
        check_model_overrides(file, &text, &s, &mut errors);
        errors.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    }
    if errors.is_empty() {
        Ok((s, text, file))
    } else {
        Err(errors)
    }
}

/// Whether a relative path stays below the folder it is resolved from (no root, no prefix,
/// never more `..` than folders before it).
fn contained(p: &Path) -> bool {
    use std::path::Component;
    let mut depth = 0i64;
    for c in p.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return false;
                }
            }
            Component::RootDir | Component::Prefix(_) => return false,
        }
    }
    true
}

fn resolve(file: FileId, path: &Path, raw: Raw, errors: &mut Vec<Diagnostic>) -> Scenario {
    let span = |r: std::ops::Range<usize>| Span::new(file, r.start, r.end);
    let mut exists = |v: &Spanned<String>, what: &str| {
        if !locate(path, v.get_ref()).is_file() {
            errors.push(
                Diagnostic::error("E704", format!("{what} `{}` does not exist", v.get_ref()), span(v.span()))
                    .label("no such file")
                    .hint(
                        "paths in a scenario are relative to its own folder or to the repository root, e.g. `cdn/controllers/reactive.cdn`",
                    ),
            );
        }
    };
    if let Some(c) = &raw.controller {
        exists(c, "the controller");
    }
    if let Some(m) = &raw.model {
        exists(m, "the model file");
    }
    if let (Some(c), Some(p)) = (&raw.controller, &raw.passive) {
        if *p.get_ref() {
            errors.push(
                Diagnostic::error(
                    "E706",
                    "a scenario cannot have both a controller and `passive = true`",
                    span(p.span()),
                )
                .label("the passive robot")
                .with_label(span(c.span()), "the controller")
                .hint("remove one of the two"),
            );
        }
    }
    if let Some(d) = &raw.duration {
        if !(d.get_ref().is_finite() && (0.0..=MAX_DURATION).contains(d.get_ref())) {
            errors.push(
                Diagnostic::error("E705", format!("duration must be between 0 and {MAX_DURATION} s"), span(d.span()))
                    .label("out of range"),
            );
        }
    }
    let defines = raw.defines.map(|t| flatten(file, t, errors)).unwrap_or_default();
    let params = raw.params.map(|t| flatten(file, t, errors)).unwrap_or_default();
    let outputs = raw.outputs.unwrap_or(RawOutputs { dir: None, plot: None, view: None });
    if let Some(d) = outputs.dir.as_ref().filter(|d| !contained(Path::new(d.get_ref()))) {
        errors.push(
            Diagnostic::error("E708", format!("the output folder `{}` leaves the working folder", d.get_ref()), span(d.span()))
                .label("absolute, or climbing out with `..`")
                .hint("a scenario writes only below the folder it is run from; give `-o DIR` on the command line to write elsewhere"),
        );
    }
    Scenario {
        path: path.to_path_buf(),
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        title: raw.title,
        controller: raw.controller.map(Spanned::into_inner),
        passive: raw.passive.is_some_and(|p| p.into_inner()),
        model: raw.model.map(Spanned::into_inner),
        terrain: raw.terrain,
        duration: raw.duration.map(Spanned::into_inner),
        seed: raw.seed,
        monitor: raw.monitor.unwrap_or_default(),
        defines,
        params,
        out: outputs.dir.map(|d| PathBuf::from(d.into_inner())),
        plot: outputs.plot.unwrap_or(false),
        view: outputs.view.unwrap_or(false),
        experiment: raw.experiment.map(|e| ExperimentInfo {
            order: e.order,
            thesis: e.thesis,
            switch: e.switch,
            hand_tuned: e.hand_tuned,
            study: e.study,
            measure: e.measure,
        }),
    }
}

/// `[params]` / `[defines]` as `key=value` strings, nested tables joined with dots.
pub(crate) fn flatten(file: FileId, t: Spanned<toml::Table>, errors: &mut Vec<Diagnostic>) -> Vec<String> {
    let span = t.span();
    let mut out = Vec::new();
    let mut stack: Vec<(String, toml::Value)> = t.into_inner().into_iter().rev().collect::<Vec<_>>();
    while let Some((key, v)) = stack.pop() {
        match v {
            toml::Value::Table(sub) => stack.extend(sub.into_iter().rev().map(|(k, v)| (format!("{key}.{k}"), v))),
            toml::Value::String(s) => out.push(format!("{key}={s}")),
            toml::Value::Integer(i) => out.push(format!("{key}={i}")),
            toml::Value::Float(x) => out.push(format!("{key}={x}")),
            toml::Value::Boolean(b) => out.push(format!("{key}={b}")),
            other => errors.push(
                Diagnostic::error(
                    "E703",
                    format!("`{key}` must be a number, a string or a boolean"),
                    Span::new(file, span.start, span.end),
                )
                .label(format!("`{key}` is {}", other.type_str()))
                .hint("write e.g. `strings.k = 800` or `\"reactive.w\" = \"4\"`"),
            ),
        }
    }
    out
}

/// Tries each model override of `[params]` and the terrain on the scenario's model, so that
/// a rejected one is reported at its line in the scenario (E707) rather than on the command line.
fn check_model_overrides(file: FileId, text: &str, s: &Scenario, errors: &mut Vec<Diagnostic>) {
    let model = locate(&s.path, s.model.as_deref().unwrap_or(DEFAULT_MODEL));
    let (model_params, _) = split_params(&model, &s.params);
    let mut reject = |what: String, span: Span, override_: &[String], terrain: Option<&str>| {
        let mut map = SourceMap::new();
        if let Err(crate::diagnostic::Diagnostics(ds)) =
            crate::physics::load_model(&mut map, &model, override_, terrain)
        {
            let Some(first) = ds.first() else { return };
            let mut d =
                Diagnostic::error("E707", format!("{what}: {}", first.message), span).label("rejected by the model");
            d.hint = first.hint.clone();
            errors.push(d);
        }
    };
    for p in &model_params {
        let key = p.split('=').next().unwrap_or("");
        let span = key_span(file, text, Some("params"), key);
        reject(format!("the model override `{p}`"), span, std::slice::from_ref(p), None);
    }
    if let Some(t) = &s.terrain {
        reject(format!("the terrain `{t}`"), key_span(file, text, None, "terrain"), &[], Some(t));
    }
}

/// Every unknown key of a scenario at once (serde stops at the first), each located at its
/// first `key =` line (or `[key]` header) in the text; empty when the text is not TOML.
fn unknown_keys(file: FileId, text: &str, extra: &[&str]) -> Vec<Diagnostic> {
    let Ok(table) = text.parse::<toml::Table>() else { return Vec::new() };
    let tables: &[(&str, &[&str])] = &[("outputs", OUTPUT_KEYS), ("experiment", EXPERIMENT_KEYS)];
    let top: Vec<&str> = KEYS.iter().chain(extra).copied().collect();
    let mut bad: Vec<(Option<&str>, String, Vec<&str>)> = Vec::new();
    for (k, v) in &table {
        if !top.contains(&k.as_str()) {
            bad.push((None, k.clone(), top.to_vec()));
        } else if let (Some((name, keys)), Some(t)) = (tables.iter().find(|(n, _)| n == k), v.as_table()) {
            bad.extend(
                t.keys().filter(|x| !keys.contains(&x.as_str())).map(|x| (Some(*name), x.clone(), keys.to_vec())),
            );
        }
    }
    let mut found: Vec<Diagnostic> = bad
        .into_iter()
        .map(|(within, key, keys)| {
            let span = key_span(file, text, within, &key);
            let hint = did_you_mean(&key, keys.iter().copied()).unwrap_or_else(|| {
                format!("the keys here are {}", keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", "))
            });
            Diagnostic::error("E702", format!("unknown key `{key}`"), span).label("not a scenario key").hint(hint)
        })
        .collect();
    found.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    found
}

/// The place of `key` (a `key =` line, or a `[key]` header) in the table `within` (None: the
/// top level), found line by line.
pub(crate) fn key_span(file: FileId, text: &str, within: Option<&str>, key: &str) -> Span {
    let mut table: Option<String> = None;
    let mut at = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim();
        let indent = line.len() - line.trim_start().len();
        if let Some(h) = t.strip_prefix('[').and_then(|h| h.split(']').next()) {
            let h = h.trim().to_string();
            if within.is_none() && h == key {
                return Span::new(file, at + indent, at + indent + t.len());
            }
            table = Some(h);
        } else if table.as_deref() == within && t.split('=').next().is_some_and(|k| k.trim() == key) {
            return Span::new(file, at + indent, at + indent + key.len());
        }
        at += line.len();
    }
    Span::new(file, 0, 0)
}

pub(crate) fn toml_error(file: FileId, e: &toml::de::Error) -> Diagnostic {
    let r = e.span().unwrap_or(0..0);
    let span = Span::new(file, r.start, r.end);
    let msg = e.message().trim().lines().map(str::trim).collect::<Vec<_>>().join("; ");
    // Unknown keys never get here: `unknown_keys` reports them all first.
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let field = rest.split('`').next().unwrap_or("");
        return Diagnostic::error("E703", format!("missing key `{field}`"), span)
            .label("in this table")
            .hint(format!("add `{field} = ...`"));
    }
    if ["invalid type", "invalid value"].iter().any(|p| msg.starts_with(p)) {
        let msg = msg.replace("expected f64", "expected a number").replace("expected u64", "expected a whole number");
        return Diagnostic::error("E703", format!("wrong value: {msg}"), span)
            .label("here")
            .hint("cdn/scenarios/reactive-flat.toml shows every key with a value of its type");
    }
    Diagnostic::error("E701", format!("TOML syntax error: {msg}"), span)
        .label("here")
        .hint("scenario files are TOML: `key = value` lines under `[table]` headers")
}

impl Scenario {
    /// Reads and checks the scenario at `path`.
    pub fn load(path: &Path) -> Result<Scenario, Failed> {
        let mut map = SourceMap::new();
        load(&mut map, &shipped(path)).map_err(|ds| Failed::new(map, ds))
    }

    /// The run the scenario stands for (paths located beside it or on the data search path).
    pub fn spec(&self) -> SimSpec {
        SimSpec {
            controller: match (&self.controller, self.passive) {
                (_, true) => None,
                (Some(c), false) => Some(locate(&self.path, c)),
                (None, false) => Some(PathBuf::from(super::data::DEFAULT_CONTROLLER)),
            },
            // `flatten` wrote every define as `key=value`.
            defines: self.defines.iter().filter_map(|d| super::spec::key_value(d)).collect(),
            model: self.model.as_ref().map_or_else(|| PathBuf::from(DEFAULT_MODEL), |m| locate(&self.path, m)),
            params: self.params.clone(),
            terrain: self.terrain.clone(),
            seed: self.seed,
            rand_seed: None,
            engine: crate::integrate::Engine::default(),
            duration: self.duration.unwrap_or(DEFAULT_DURATION),
            monitor: self.monitor.clone(),
            scenario: Some(self.path.clone()),
            outputs: Outputs { dir: self.out.clone(), plot: self.plot, view: self.view },
            title: self.title.clone(),
            record: super::record::Record::default(),
            check_requires: true,
            limits: crate::model::Limits::default(),
        }
    }
}

/// Every scenario with an `[experiment]` table in `dir`, in RESULTS.md order.
pub fn experiments(dir: &Path) -> Result<Vec<Scenario>, Failed> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Failed::message("E704", format!("cannot read the scenarios in {}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_scenario(p))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for p in paths {
        let mut map = SourceMap::new();
        match load(&mut map, &p) {
            Ok(s) if s.experiment.is_some() => out.push(s),
            Ok(_) => {}
            Err(ds) => return Err(Failed::new(map, ds)),
        }
    }
    out.sort_by_key(|s| (s.experiment.as_ref().map_or(0, |e| e.order), s.name.clone()));
    Ok(out)
}
