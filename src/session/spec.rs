//! session/spec: [`SimSpec`], everything one robot run needs, as plain data.
//!
//! Owns: the run's inputs (controller file and defines, model file, `-p` overrides, terrain,
//! seed, duration, extra recorded variables, the scenario it came from, the outputs it
//! asks for and the engine), their defaults, the overlay of explicit values on a scenario's (the CLI only
//! overlays the flags the user gave), and splitting the `-p` overrides between the model file
//! (keys under one of the model's own top-level tables, such as `strings.k`) and the
//! controller (`node.var`).

use std::path::{Path, PathBuf};

/// Longest duration in s (the trace is kept in memory: ~0.5 MB per simulated second).
pub const MAX_DURATION: f64 = 3600.0;

/// Simulated seconds when none is given.
pub const DEFAULT_DURATION: f64 = 60.0;

/// The seed when none is given (deterministic by default).
pub const DEFAULT_SEED: u64 = 1;

/// One robot run: the controller (None: the passive robot), the model and the world.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSpec {
    /// The controller network; None runs the passive robot (the motors hold their rest lengths).
    pub controller: Option<PathBuf>,
    /// The controller's define overrides, `(name, value)` in the order given.
    pub defines: Vec<(String, String)>,
    /// The robot and world model file.
    pub model: PathBuf,
    /// `KEY=VALUE` overrides, of the model file or of controller variables (see [`SimSpec::split_params`]).
    pub params: Vec<String>,
    /// The terrain spec (`flat`, `slope:8`, ...); None: the model file's.
    pub terrain: Option<String>,
    /// Seed of the random terrain and of the controller's `rand()`; None: [`DEFAULT_SEED`]
    /// for the controller, the model's terrain seed.
    pub seed: Option<u64>,
    /// Seed of the controller's `rand()` alone (wins over `seed` for it; the terrain keeps
    /// its own), e.g. to vary the controller's draws on one random terrain.
    pub rand_seed: Option<u64>,
    /// Simulated seconds.
    pub duration: f64,
    /// Controller variables recorded beyond the commands (`-m` selectors).
    pub monitor: Vec<String>,
    /// The scenario file the spec was read from.
    pub scenario: Option<PathBuf>,
    /// What the scenario asks to be written.
    pub outputs: Outputs,
    /// A one-line title.
    pub title: Option<String>,
    /// What the session records, and how often (the figures are measured either way).
    pub record: super::record::Record,
    /// Which engine runs the controller (the same bits either way).
    pub engine: crate::integrate::Engine,
    /// Whether the controller's `requires` define is checked against the model (E606). Only
    /// golden traces, which pin a controller's run on the reference model whatever it needs,
    /// turn it off.
    pub check_requires: bool,
    /// The loading budgets of the controller network (`--limit NAME=VALUE`).
    pub limits: crate::model::Limits,
}

/// The files a run asks for beyond the trace, summary and manifest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    /// The output folder.
    pub dir: Option<PathBuf>,
    /// The standard plots.
    pub plot: bool,
    /// The replay page.
    pub view: bool,
}

impl Default for SimSpec {
    fn default() -> Self {
        SimSpec {
            controller: Some(PathBuf::from(super::data::DEFAULT_CONTROLLER)),
            defines: Vec::new(),
            model: PathBuf::from(super::data::DEFAULT_MODEL),
            params: Vec::new(),
            terrain: None,
            seed: None,
            rand_seed: None,
            duration: DEFAULT_DURATION,
            monitor: Vec::new(),
            scenario: None,
            outputs: Outputs::default(),
            title: None,
            record: super::record::Record::default(),
            engine: crate::integrate::Engine::default(),
            check_requires: true,
            limits: crate::model::Limits::default(),
        }
    }
}

/// Values given explicitly (on a command line, by a caller) that replace a spec's own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    /// Run the passive robot.
    pub passive: bool,
    /// Replaces the model file.
    pub model: Option<PathBuf>,
    /// Replaces the terrain.
    pub terrain: Option<String>,
    /// Replaces the seed.
    pub seed: Option<u64>,
    /// Replaces the duration.
    pub duration: Option<f64>,
    /// Define overrides: replace the spec's of the same name, the others are added.
    pub defines: Vec<(String, String)>,
    /// `-p` overrides: replace the spec's of the same key, the others are added.
    pub params: Vec<String>,
    /// Added to the spec's recorded variables.
    pub monitor: Vec<String>,
    /// Replaces the output folder.
    pub out: Option<PathBuf>,
    /// Also write the plots.
    pub plot: bool,
    /// Also write the replay page.
    pub view: bool,
    /// Replaces the recorded column sets (empty list: no trace).
    pub record: Option<Vec<super::record::ColumnSet>>,
    /// Replaces the sampling: a row every this many steps.
    pub record_every: Option<u32>,
    /// Replaces the engine.
    pub engine: Option<crate::integrate::Engine>,
    /// Replaces the loading budgets.
    pub limits: Option<crate::model::Limits>,
}

impl SimSpec {
    /// A run of `controller` with every other value at its default.
    pub fn controller(path: impl Into<PathBuf>) -> SimSpec {
        SimSpec { controller: Some(path.into()), ..SimSpec::default() }
    }

    /// The passive robot with every other value at its default.
    pub fn passive() -> SimSpec {
        SimSpec { controller: None, ..SimSpec::default() }
    }

    /// The spec with the explicit values of `o` laid over its own.
    pub fn overlay(mut self, o: &Overlay) -> SimSpec {
        if let Some(m) = &o.model {
            self.model = m.clone();
        }
        if o.passive {
            // The passive robot: the spec's world without its controller and what it set.
            self.controller = None;
            self.params = self.split_params().0;
            self.defines.clear();
            self.monitor.clear();
        }
        self.terrain = o.terrain.clone().or(self.terrain);
        self.seed = o.seed.or(self.seed);
        self.duration = o.duration.unwrap_or(self.duration);
        let given: Vec<&str> = o.defines.iter().map(|(k, _)| k.as_str()).collect();
        self.defines.retain(|(k, _)| !given.contains(&k.as_str()));
        self.defines.extend(o.defines.iter().cloned());
        self.params = merge(&self.params, &o.params);
        self.monitor.extend(o.monitor.iter().cloned());
        self.outputs.dir = o.out.clone().or(self.outputs.dir);
        self.outputs.plot |= o.plot;
        self.outputs.view |= o.view;
        if let Some(sets) = &o.record {
            self.record.sets = sets.clone();
        }
        if let Some(every) = o.record_every {
            self.record.every = every.max(1);
        }
        self.engine = o.engine.unwrap_or(self.engine);
        self.limits = o.limits.unwrap_or(self.limits);
        self
    }

    /// The `-p` overrides split into (model, controller) by the model file's top-level tables.
    pub fn split_params(&self) -> (Vec<String>, Vec<String>) {
        split_params(&super::data::locate(&self.model), &self.params)
    }

    /// The seed of the controller's `rand()`.
    pub fn controller_seed(&self) -> u64 {
        self.rand_seed.or(self.seed).unwrap_or(DEFAULT_SEED)
    }

    /// Whether the duration is one a run accepts (finite, 0 to [`MAX_DURATION`] s).
    pub fn duration_ok(&self) -> bool {
        self.duration.is_finite() && (0.0..=MAX_DURATION).contains(&self.duration)
    }
}

/// Splits `-p` values into (model, controller) overrides by the model's top-level tables.
pub fn split_params(model_path: &Path, params: &[String]) -> (Vec<String>, Vec<String>) {
    let tables: Vec<String> = crate::source::read_text(model_path, crate::source::MAX_SOURCE_BYTES)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    params.iter().cloned().partition(|p| {
        let key = p.split('=').next().unwrap_or("");
        tables.iter().any(|t| key == t || key.starts_with(&format!("{t}.")))
    })
}

/// A `NAME=VALUE` argument as `(NAME, VALUE)` (the name trimmed); None without a name or `=`.
pub fn key_value(s: &str) -> Option<(String, String)> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Some((k.trim().to_string(), v.to_string())),
        _ => None,
    }
}

/// `NAME=VALUE` lists merged by name: the first list's, those of the second replacing any of
/// the same name, then the second's others.
pub fn merge(base: &[String], over: &[String]) -> Vec<String> {
    let name = |s: &String| s.split('=').next().unwrap_or("").trim().to_string();
    let given: Vec<String> = over.iter().map(name).collect();
    base.iter().filter(|s| !given.contains(&name(s))).chain(over).cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn explicit_values_win_and_lists_merge_by_name() {
        let base = SimSpec {
            params: vec!["strings.k=800".into(), "reactive.w=4".into()],
            defines: vec![("hx".into(), "1".into())],
            monitor: vec!["a.x".into()],
            duration: 90.0,
            ..SimSpec::default()
        };
        let o = Overlay {
            params: vec!["strings.k=900".into()],
            defines: vec![("hz".into(), "1".into()), ("hx".into(), "0".into())],
            monitor: vec!["b.x".into()],
            ..Overlay::default()
        };
        let s = base.overlay(&o);
        assert_eq!(s.params, ["reactive.w=4", "strings.k=900"]);
        assert_eq!(s.defines, [("hz".to_string(), "1".to_string()), ("hx".to_string(), "0".to_string())]);
        assert_eq!(s.monitor, ["a.x", "b.x"]);
        assert_eq!(s.duration, 90.0, "no explicit duration keeps the spec's");
        assert_eq!(s.clone().overlay(&Overlay { duration: Some(5.0), ..Overlay::default() }).duration, 5.0);
    }
}
