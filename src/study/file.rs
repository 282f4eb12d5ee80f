//! study/file: reading a study file (`cdn/studies/NAME.toml`) into a [`Study`].
//!
//! A study file is a scenario file (the base run: controller, model, terrain, duration,
//! `[defines]`, `[params]`) with these tables besides:
//!
//! ```toml
//! [space.params]                 # searched -p values: ranges (log, step, levels) or choices
//! "reactive.w" = { min = 1, max = 8, levels = 4 }
//! [space.defines]                # searched -D values
//! height_feedback = { choices = [0, 1] }
//! [objective]
//! expr = "distance"              # over summary.json's numbers and the searched values
//! goal = "maximize"              # or "minimize"
//! over = "mean"                  # or "worst": over the conditions
//! failed = -100                  # the score of a run that fails (default: -1e6 / 1e6)
//! [[constraint]]                 # a penalty weight × violation per run
//! expr = "motor_energy_j <= 20000"
//! weight = 0.01
//! [[condition]]                  # every candidate runs under each (default: the base alone)
//! name = "east"
//! defines = { hx = 1, hz = 0 }   # also: params, seed, terrain, duration
//! [[holdout]]                    # conditions the optimiser never sees, to judge its best
//! [sweep]                        # design = "grid" | "random" | "lhs", samples, seed
//! [optimize]                     # budget, population, sigma, seed, start
//! ```
//!
//! Owns: those tables' types, defaults and checks, each mistake a located E7xx diagnostic:
//! E720 a study table's unknown key or wrong type, E721 a bad dimension (empty or reversed
//! range, log scale through 0, a step or levels out of range, no choices), E722 a bad
//! condition, E723 bad sweep or optimiser settings, E724 a bad objective or constraint
//! expression, E725 a study with nothing to search.

use super::objective::{Constraint, Expression, Goal, Objective, Over, SUMMARY_FIELDS};
use super::space::{Dimension, Domain, Target, DEFAULT_LEVELS};
use crate::diagnostic::Diagnostic;
use crate::session::scenario::{self, Scenario};
use crate::session::Failed;
use crate::source::{FileId, SourceMap, Span};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The tables a study adds to a scenario.
pub const STUDY_KEYS: &[&str] = &["space", "objective", "constraint", "condition", "holdout", "sweep", "optimize"];

/// One condition a candidate runs under.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Condition {
    /// A name for results.csv (default `c1`, `c2`, ...).
    pub name: String,
    /// Define overrides.
    pub defines: Vec<(String, String)>,
    /// `-p` overrides, `KEY=VALUE`.
    pub params: Vec<String>,
    /// Seed.
    pub seed: Option<u64>,
    /// Terrain spec.
    pub terrain: Option<String>,
    /// Duration, s.
    pub duration: Option<f64>,
}

/// The designs of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Every combination of the dimensions' levels.
    Grid,
    /// Uniform random points.
    Random,
    /// A Latin hypercube.
    Lhs,
}

/// `[sweep]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSettings {
    /// The design.
    pub design: Design,
    /// Points of a random or Latin-hypercube design.
    pub samples: usize,
    /// Seed of the design.
    pub seed: u64,
}

/// Where the optimiser starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// The middle of the space.
    Center,
    /// A random point (drawn from the seed).
    Random,
    /// Unit coordinates given as values.
    Point(Vec<f64>),
}

/// `[optimize]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSettings {
    /// Candidates to evaluate at most.
    pub budget: usize,
    /// Candidates per generation (None: CMA-ES's 4 + 3 ln n).
    pub population: Option<usize>,
    /// Initial step size in unit coordinates.
    pub sigma: f64,
    /// Seed of the optimiser.
    pub seed: u64,
    /// The start point.
    pub start: Start,
}

/// A study, read and checked.
#[derive(Clone, Debug)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// Its name (the file stem).
    pub name: String,
    /// The base run.
    pub base: Scenario,
    /// The searched values, `[space.params]` then `[space.defines]`, each sorted by name.
    pub dims: Vec<Dimension>,
    /// What is scored.
    pub objective: Objective,
    /// The conditions every candidate runs under.
    pub conditions: Vec<Condition>,
    /// Held-out conditions.
    pub holdout: Vec<Condition>,
    /// `[sweep]`.
    pub sweep: SweepSettings,
    /// `[optimize]`.
    pub optimize: OptimizeSettings,
    /// SHA-256 of the file's text (a resumed study must be the same study).
    pub hash: String,
}

#[derive(Deserialize, Default)]
struct Raw {
    space: Option<RawSpace>,
    objective: Option<Spanned<RawObjective>>,
    constraint: Option<Vec<RawConstraint>>,
    condition: Option<Vec<Spanned<RawCondition>>>,
    holdout: Option<Vec<Spanned<RawCondition>>>,
    sweep: Option<RawSweep>,
    optimize: Option<RawOptimize>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSpace {
    params: Option<BTreeMap<String, Spanned<toml::Value>>>,
    defines: Option<BTreeMap<String, Spanned<toml::Value>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObjective {
    expr: Spanned<String>,
    goal: Option<Spanned<String>>,
    over: Option<Spanned<String>>,
    failed: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraint {
    expr: Spanned<String>,
    weight: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCondition {
    name: Option<String>,
    defines: Option<Spanned<toml::Table>>,
    params: Option<Spanned<toml::Table>>,
    seed: Option<u64>,
    terrain: Option<String>,
    duration: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    design: Option<Spanned<String>>,
    samples: Option<Spanned<i64>>,
    seed: Option<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimize {
    budget: Option<Spanned<i64>>,
    population: Option<Spanned<i64>>,
    sigma: Option<Spanned<f64>>,
    seed: Option<u64>,
    start: Option<Spanned<toml::Value>>,
}

/// Most candidates of a sweep or an optimisation.
pub const MAX_CANDIDATES: usize = 1_000_000;

/// Most conditions.
pub const MAX_CONDITIONS: usize = 1000;

struct Ctx<'a> {
    file: FileId,
    text: &'a str,
    errors: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn span(&self, r: std::ops::Range<usize>) -> Span {
        Span::new(self.file, r.start, r.end)
    }

    fn err(&mut self, code: &'static str, msg: impl Into<String>, r: std::ops::Range<usize>, label: &str, hint: &str) {
        let d = Diagnostic::error(code, msg, self.span(r)).label(label);
        self.errors.push(if hint.is_empty() { d } else { d.hint(hint) });
    }
}

impl Study {
    /// Reads and checks the study at `path`.
    pub fn load(path: &Path) -> Result<Study, Failed> {
        let mut map = SourceMap::new();
        let path = crate::session::data::locate(path);
        let (base, text, file) =
            scenario::load_with(&mut map, &path, STUDY_KEYS).map_err(|ds| Failed::new(map.clone(), ds))?;
        let raw: Raw = toml::from_str(&text).map_err(|e| Failed::new(map.clone(), vec![study_toml_error(file, &e)]))?;
        let mut cx = Ctx { file, text: &text, errors: Vec::new() };
        let study = build(&mut cx, &path, base, raw);
        let mut errors = cx.errors;
        if errors.is_empty() {
            if let Some(s) = &study {
                if s.dims.is_empty() {
                    errors.push(
                        Diagnostic::error("E725", "the study searches nothing", Span::new(file, 0, 0))
                            .label("no [space.params] or [space.defines]")
                            .hint("add e.g. `[space.params]` with `\"reactive.w\" = { min = 1, max = 8 }`"),
                    );
                }
            }
        }
        errors.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
        match study {
            Some(s) if errors.is_empty() => Ok(s),
            _ => Err(Failed::new(map, errors)),
        }
    }
}

fn build(cx: &mut Ctx, path: &Path, base: Scenario, raw: Raw) -> Option<Study> {
    let space = raw.space.unwrap_or_default();
    let mut dims = Vec::new();
    for (key, v) in space.params.unwrap_or_default() {
        dims.extend(dimension(cx, Target::Param(key), v));
    }
    for (key, v) in space.defines.unwrap_or_default() {
        dims.extend(dimension(cx, Target::Define(key), v));
    }
    // Params then defines, each in natural order (φ2 before φ10).
    dims.sort_by(|a, b| {
        let kind = |t: &Target| matches!(t, Target::Define(_));
        kind(&a.target).cmp(&kind(&b.target)).then_with(|| super::space::natural(a.target.name(), b.target.name()))
    });
    let conditions = conditions(cx, raw.condition.unwrap_or_default(), "c");
    let holdout = conditions_or_none(cx, raw.holdout.unwrap_or_default());
    let mut known: Vec<String> = SUMMARY_FIELDS.iter().map(|s| s.to_string()).collect();
    known.extend(dims.iter().map(|d| d.target.name().to_string()));
    for c in conditions.iter().chain(&holdout) {
        known.extend(c.defines.iter().map(|(k, _)| k.clone()));
        known.extend(c.params.iter().filter_map(|p| p.split('=').next()).map(str::to_string));
    }
    known.sort();
    known.dedup();
    let objective = objective(cx, raw.objective, raw.constraint.unwrap_or_default(), &known)?;
    let sweep = sweep(cx, raw.sweep);
    let optimize = optimize(cx, raw.optimize, &dims);
    Some(Study {
        path: path.to_path_buf(),
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        base,
        dims,
        objective,
        conditions,
        holdout,
        sweep,
        optimize,
        hash: crate::session::manifest::sha256_hex(cx.text.as_bytes()),
    })
}

fn dimension(cx: &mut Ctx, target: Target, v: Spanned<toml::Value>) -> Option<Dimension> {
    let r = v.span();
    let name = target.name().to_string();
    let hint = "write e.g. `{ min = 0.5, max = 2, log = true }`, `{ min = 1, max = 9, step = 2 }` or `{ choices = [1, 2, 3] }`";
    let Some(t) = v.get_ref().as_table() else {
        cx.err("E721", format!("`{name}` must be a table of its range or choices"), r, "not a table", hint);
        return None;
    };
    if let Some(bad) = t.keys().find(|k| !["min", "max", "log", "step", "levels", "choices"].contains(&k.as_str())) {
        cx.err(
            "E720",
            format!("unknown key `{bad}` in the dimension `{name}`"),
            r,
            "here",
            "the keys are min, max, log, step, levels, choices",
        );
        return None;
    }
    let num = |k: &str| t.get(k).map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
    let levels = match t.get("levels").map(toml::Value::as_integer) {
        None => DEFAULT_LEVELS,
        Some(Some(n)) if (1..=1000).contains(&n) => n as usize,
        Some(_) => {
            cx.err("E721", format!("`levels` of `{name}` must be a whole number from 1 to 1000"), r, "here", "");
            return None;
        }
    };
    if let Some(c) = t.get("choices") {
        let items: Option<Vec<String>> =
            c.as_array().map(|a| a.iter().map(choice_text).collect::<Option<Vec<_>>>()).flatten();
        return match items {
            Some(items) if !items.is_empty() => Some(Dimension { target, domain: Domain::Choices(items), levels }),
            _ => {
                cx.err(
                    "E721",
                    format!("`choices` of `{name}` must be a non-empty list of numbers or strings"),
                    r,
                    "here",
                    hint,
                );
                None
            }
        };
    }
    let (Some(Some(min)), Some(Some(max))) = (num("min"), num("max")) else {
        cx.err(
            "E721",
            format!("`{name}` needs `min` and `max` (numbers) or `choices`"),
            r,
            "incomplete dimension",
            hint,
        );
        return None;
    };
    let log = t.get("log").map(|v| v.as_bool());
    let step = num("step");
    let problem = if !(min.is_finite() && max.is_finite() && min < max) {
        Some("min must be below max, both finite")
    } else if log == Some(None) {
        Some("`log` must be true or false")
    } else if log == Some(Some(true)) && min <= 0.0 {
        Some("a log scale needs both bounds > 0")
    } else if matches!(step, Some(None))
        || step.flatten().is_some_and(|s| !(s.is_finite() && s > 0.0 && s <= max - min))
    {
        Some("`step` must be a number > 0 and at most max - min")
    } else if log == Some(Some(true)) && step.is_some() {
        Some("a log-scale range cannot have a step")
    } else {
        None
    };
    if let Some(p) = problem {
        cx.err("E721", format!("bad range for `{name}`: {p}"), r, "bad range", hint);
        return None;
    }
    Some(Dimension {
        target,
        domain: Domain::Range { min, max, log: log == Some(Some(true)), step: step.flatten() },
        levels,
    })
}

fn choice_text(v: &toml::Value) -> Option<String> {
    match v {
        toml::Value::String(s) => Some(s.clone()),
        toml::Value::Integer(i) => Some(i.to_string()),
        toml::Value::Float(x) => Some(crate::ir::number::format_number(*x)),
        toml::Value::Boolean(b) => Some(b.to_string()),
        _ => None,
    }
}

fn conditions(cx: &mut Ctx, raw: Vec<Spanned<RawCondition>>, prefix: &str) -> Vec<Condition> {
    if raw.is_empty() {
        return vec![Condition { name: "base".into(), ..Condition::default() }];
    }
    conditions_or_none_named(cx, raw, prefix)
}

fn conditions_or_none(cx: &mut Ctx, raw: Vec<Spanned<RawCondition>>) -> Vec<Condition> {
    conditions_or_none_named(cx, raw, "h")
}

fn conditions_or_none_named(cx: &mut Ctx, raw: Vec<Spanned<RawCondition>>, prefix: &str) -> Vec<Condition> {
    if raw.len() > MAX_CONDITIONS {
        let r = raw[MAX_CONDITIONS].span();
        cx.err("E722", format!("a study has at most {MAX_CONDITIONS} conditions"), r, "one too many", "");
    }
    let mut out = Vec::new();
    for (i, c) in raw.into_iter().enumerate().take(MAX_CONDITIONS) {
        let r = c.span();
        let c = c.into_inner();
        if let Some(d) = &c.duration {
            if !(d.get_ref().is_finite() && *d.get_ref() > 0.0 && *d.get_ref() <= crate::session::spec::MAX_DURATION) {
                cx.err("E722", "a condition's duration must be > 0 and at most 3600 s", d.span(), "out of range", "");
            }
        }
        let name = c.name.unwrap_or_else(|| format!("{prefix}{}", i + 1));
        if out.iter().any(|o: &Condition| o.name == name) {
            cx.err(
                "E722",
                format!("two conditions are named `{name}`"),
                r,
                "the second",
                "give each condition its own `name`",
            );
        }
        let defines = c.defines.map(|t| scenario::flatten(cx.file, t, &mut cx.errors)).unwrap_or_default();
        let params = c.params.map(|t| scenario::flatten(cx.file, t, &mut cx.errors)).unwrap_or_default();
        out.push(Condition {
            name,
            defines: defines.iter().filter_map(|d| crate::session::spec::key_value(d)).collect(),
            params,
            seed: c.seed,
            terrain: c.terrain,
            duration: c.duration.map(Spanned::into_inner),
        });
    }
    out
}

fn objective(
    cx: &mut Ctx,
    raw: Option<Spanned<RawObjective>>,
    constraints: Vec<RawConstraint>,
    known: &[String],
) -> Option<Objective> {
    let Some(raw) = raw else {
        cx.errors.push(
            Diagnostic::error("E724", "the study has no [objective]", Span::new(cx.file, 0, 0))
                .label("no objective")
                .hint("add `[objective]` with `expr = \"distance\"` and `goal = \"maximize\"`"),
        );
        return None;
    };
    let raw = raw.into_inner();
    let goal = match raw.goal.as_ref().map(|g| (g.get_ref().as_str(), g.span())) {
        None | Some(("maximize" | "maximise" | "max", _)) => Goal::Maximize,
        Some(("minimize" | "minimise" | "min", _)) => Goal::Minimize,
        Some((_, r)) => {
            cx.err("E724", "`goal` must be \"maximize\" or \"minimize\"", r, "unknown goal", "");
            Goal::Maximize
        }
    };
    let over = match raw.over.as_ref().map(|g| (g.get_ref().as_str(), g.span())) {
        None | Some(("mean", _)) => Over::Mean,
        Some(("worst", _)) => Over::Worst,
        Some((_, r)) => {
            cx.err("E724", "`over` must be \"mean\" or \"worst\"", r, "unknown aggregation", "");
            Over::Mean
        }
    };
    let expr = expression(cx, &raw.expr, known)?;
    let mut cs = Vec::new();
    for c in constraints {
        let Some(e) = expression(cx, &c.expr, known) else { continue };
        if !e.is_comparison() {
            cx.errors.push(
                Diagnostic::error("E724", "a constraint must be a comparison such as `a <= b`", e.span)
                    .label("not a comparison")
                    .hint("the violation a - b of `a <= b` is penalised when it is positive"),
            );
            continue;
        }
        let weight = c.weight.as_ref().map_or(1.0, |w| *w.get_ref());
        if !(weight.is_finite() && weight >= 0.0) {
            cx.err(
                "E724",
                "a constraint's `weight` must be a finite number >= 0",
                c.weight.map_or(0..0, |w| w.span()),
                "bad weight",
                "",
            );
        }
        cs.push(Constraint { expr: e, weight });
    }
    let failed = raw.failed.unwrap_or(if goal == Goal::Maximize { -1e6 } else { 1e6 });
    Some(Objective { expr, goal, over, failed, constraints: cs })
}

/// Parses the expression of a TOML string, exactly located when the string has no escapes.
fn expression(cx: &mut Ctx, s: &Spanned<String>, known: &[String]) -> Option<Expression> {
    let r = s.span();
    let inner = cx.text.get(r.start + 1..r.end.saturating_sub(1));
    let exact = inner == Some(s.get_ref().as_str());
    let span = if exact { cx.span(r.start + 1..r.end - 1) } else { cx.span(r) };
    match Expression::parse(s.get_ref(), span, exact, known) {
        Ok(e) => Some(e),
        Err(d) => {
            cx.errors.push(d);
            None
        }
    }
}

fn sweep(cx: &mut Ctx, raw: Option<RawSweep>) -> SweepSettings {
    let raw = raw.unwrap_or(RawSweep { design: None, samples: None, seed: None });
    let design = match raw.design.as_ref().map(|d| (d.get_ref().as_str(), d.span())) {
        None | Some(("grid", _)) => Design::Grid,
        Some(("random", _)) => Design::Random,
        Some(("lhs" | "latin", _)) => Design::Lhs,
        Some((_, r)) => {
            cx.err("E723", "`design` must be \"grid\", \"random\" or \"lhs\"", r, "unknown design", "");
            Design::Grid
        }
    };
    let samples = count(cx, raw.samples, 16, "samples");
    SweepSettings { design, samples, seed: raw.seed.unwrap_or(1) }
}

fn count(cx: &mut Ctx, v: Option<Spanned<i64>>, default: usize, what: &str) -> usize {
    match v {
        None => default,
        Some(n) if (1..=MAX_CANDIDATES as i64).contains(n.get_ref()) => *n.get_ref() as usize,
        Some(n) => {
            cx.err("E723", format!("`{what}` must be from 1 to {MAX_CANDIDATES}"), n.span(), "out of range", "");
            default
        }
    }
}

fn optimize(cx: &mut Ctx, raw: Option<RawOptimize>, dims: &[Dimension]) -> OptimizeSettings {
    let raw = raw.unwrap_or(RawOptimize { budget: None, population: None, sigma: None, seed: None, start: None });
    let budget = count(cx, raw.budget, 200, "budget");
    let population = raw.population.map(|p| {
        let n = count(cx, Some(p.clone()), 2, "population");
        if n < 2 {
            cx.err("E723", "`population` must be at least 2", p.span(), "too small", "");
        }
        n.max(2)
    });
    let sigma = match raw.sigma {
        None => 0.3,
        Some(s) if s.get_ref().is_finite() && (1e-6..=1.0).contains(s.get_ref()) => *s.get_ref(),
        Some(s) => {
            cx.err(
                "E723",
                "`sigma` (the initial step in unit coordinates) must be from 1e-6 to 1",
                s.span(),
                "out of range",
                "0.3 is a third of each range",
            );
            0.3
        }
    };
    let start = match raw.start {
        None => Start::Center,
        Some(s) => start(cx, s, dims),
    };
    OptimizeSettings { budget, population, sigma, seed: raw.seed.unwrap_or(1), start }
}

fn start(cx: &mut Ctx, s: Spanned<toml::Value>, dims: &[Dimension]) -> Start {
    let r = s.span();
    match s.get_ref() {
        toml::Value::String(k) if k == "center" || k == "centre" => Start::Center,
        toml::Value::String(k) if k == "random" => Start::Random,
        toml::Value::Table(t) => {
            let mut point: Vec<f64> = vec![0.5; dims.len()];
            for (k, v) in t {
                let Some(i) = dims.iter().position(|d| d.target.name() == k) else {
                    cx.err(
                        "E723",
                        format!("`start` names `{k}`, which the study does not search"),
                        r.clone(),
                        "unknown value",
                        "",
                    );
                    continue;
                };
                match choice_text(v).and_then(|text| dims[i].unit_of(&text)) {
                    Some(u) => point[i] = u,
                    None => cx.err(
                        "E723",
                        format!("the start value of `{k}` is outside its range or choices"),
                        r.clone(),
                        "out of range",
                        "",
                    ),
                }
            }
            Start::Point(point)
        }
        _ => {
            cx.err("E723", "`start` must be \"center\", \"random\" or a table of values", r, "bad start", "");
            Start::Center
        }
    }
}

/// A TOML error in a study's own tables.
fn study_toml_error(file: FileId, e: &toml::de::Error) -> Diagnostic {
    let msg = e.message().trim().lines().map(str::trim).collect::<Vec<_>>().join("; ");
    if msg.starts_with("unknown field") || msg.starts_with("missing field") || msg.starts_with("invalid type") {
        let r = e.span().unwrap_or(0..0);
        return Diagnostic::error("E720", format!("in a study table: {msg}"), Span::new(file, r.start, r.end))
            .label("here")
            .hint("cdn/studies/ has a study of every kind; the tables and keys are listed in docs/studies.md");
    }
    scenario::toml_error(file, e)
}
