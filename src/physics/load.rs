//! physics/load: reading a model file into a validated [`ModelFile`], with overrides.
//!
//! Owns: the E50x diagnostics of model files (syntax, unknown or missing keys, wrong types,
//! bad overrides) and the `-p key=value` / `--terrain SPEC` override mechanism. Every error
//! names the file, line and column of the offending value (an override is its own source).

use super::model_file::ModelFile;
use super::spans::{is_prefix, SpanIndex};
use super::terrain_arg;
use super::validate::{validate, Issue};
use crate::diagnostic::{did_you_mean, Diagnostic, Diagnostics};
use crate::source::{FileId, SourceMap, Span};
use std::path::Path;

/// Reads, overrides and validates the model file at `path`.
///
/// `overrides` are `key=value` strings (`strings.k=800`, `nodes.positions[3][1]=0.2`);
/// `terrain` is a `--terrain` spec (`flat`, `slope:8`, `bumps`, `random:SEED`, joined by `+`).
pub fn load_model(
    map: &mut SourceMap,
    path: &Path,
    overrides: &[String],
    terrain: Option<&str>,
) -> Result<ModelFile, Diagnostics> {
    let name = path.display().to_string();
    let text = crate::source::read_text(path, crate::source::MAX_SOURCE_BYTES).map_err(|e| match e {
        crate::source::ReadError::Io { error, .. } => {
            Diagnostic::error("E511", format!("cannot read model file `{name}`: {error}"), Span::DUMMY)
                .hint("give an existing file, e.g. --model models/icosahedron.toml")
        }
        e => Diagnostic::read(&e, Span::DUMMY),
    })?;
    load_model_str(map, &name, text, overrides, terrain)
}

/// Like [`load_model`] for a text already in memory, registered under `name`.
pub fn load_model_str(
    map: &mut SourceMap,
    name: &str,
    text: String,
    overrides: &[String],
    terrain: Option<&str>,
) -> Result<ModelFile, Diagnostics> {
    let file = map.add(name, name, text.clone());
    let mut model = parse(file, &text)?;
    let index = SpanIndex::build(file, &text);
    let mut applied: Vec<(String, Span)> = Vec::new();
    if !overrides.is_empty() || terrain.is_some() {
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| toml_error(file, &e))?;
        let mut all = Vec::new();
        if let Some(spec) = terrain {
            let id = map.add("--terrain", "--terrain", spec.to_string());
            let pairs = terrain_arg::overrides(spec).map_err(|m| terrain_error(id, spec, m))?;
            all.extend(pairs.into_iter().map(|(k, v)| (k, v, Span::new(id, 0, spec.len()))));
        }
        for o in overrides {
            let id = map.add("-p", "-p", o.clone());
            let (k, v) = split_override(id, o)?;
            all.push((k, toml_value(&v), Span::new(id, 0, o.len())));
        }
        for (key, value, span) in all {
            set_path(&mut table, &key, value).map_err(|m| override_error(span, &m))?;
            model = toml::Value::Table(table.clone())
                .try_into()
                .map_err(|e: toml::de::Error| override_error(span, &friendly(e.message())))?;
            applied.push((key, span));
        }
    }
    let issues = validate(&model);
    if issues.is_empty() {
        return Ok(model);
    }
    Err(Diagnostics(issues.into_iter().map(|i| issue_diag(&index, &applied, i)).collect()))
}

fn parse(file: FileId, text: &str) -> Result<ModelFile, Diagnostics> {
    toml::from_str::<ModelFile>(text).map_err(|e| toml_error(file, &e).into())
}

fn toml_error(file: FileId, e: &toml::de::Error) -> Diagnostic {
    let r = e.span().unwrap_or(0..0);
    let span = Span::new(file, r.start, r.end);
    let msg = friendly(e.message());
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or("");
        let expected = backticked(rest.split_once("expected").map(|x| x.1).unwrap_or(""));
        let d = Diagnostic::error("E502", format!("unknown key `{field}`"), span).label("not a key of this table");
        let hint = did_you_mean(field, expected.iter().map(|s| s.as_str()))
            .unwrap_or_else(|| format!("the keys here are {}", list(&expected)));
        return d.hint(hint);
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let field = rest.split('`').next().unwrap_or("");
        return Diagnostic::error("E503", format!("missing key `{field}`"), span)
            .label("in this table")
            .hint(format!("add `{field} = ...` (see models/icosahedron.toml for its meaning and unit)"));
    }
    if msg.starts_with("unknown variant") {
        let expected = backticked(msg.split_once("expected").map(|x| x.1).unwrap_or(""));
        return Diagnostic::error("E503", msg.clone(), span)
            .label("not an allowed value")
            .hint(format!("use one of {}", list(&expected)));
    }
    if ["invalid type", "invalid value", "invalid length"].iter().any(|p| msg.starts_with(p)) {
        return Diagnostic::error("E503", format!("wrong value: {msg}"), span)
            .label("here")
            .hint("check the type and the number of elements");
    }
    Diagnostic::error("E501", format!("TOML syntax error: {msg}"), span)
        .label("here")
        .hint("model files are TOML: `key = value` lines under `[table]` headers")
}

/// One line, with serde's Rust type names in words.
fn friendly(msg: &str) -> String {
    let one = msg.trim().lines().map(str::trim).collect::<Vec<_>>().join("; ");
    one.replace("expected u32", "expected a whole number")
        .replace("expected u64", "expected a whole number")
        .replace("expected i64", "expected a whole number")
        .replace("expected f64", "expected a number")
}

fn backticked(s: &str) -> Vec<String> {
    s.split('`').skip(1).step_by(2).map(|x| x.to_string()).collect()
}

fn list(names: &[String]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

fn split_override(id: FileId, o: &str) -> Result<(String, String), Diagnostic> {
    match o.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(Diagnostic::error("E507", format!("bad override `{o}`"), Span::new(id, 0, o.len()))
            .label("expected key=value")
            .hint("write e.g. -p strings.k=800 or -p start.pose=symmetric")),
    }
}

/// Parses an override value as a TOML value, or takes it as a bare string.
fn toml_value(v: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {v}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()))
}

/// One step of a key path: a table key or an array index.
enum Seg {
    Key(String),
    Index(usize),
}

fn segments(path: &str) -> Result<Vec<Seg>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.is_empty() {
            return Err(format!("empty key in `{path}`"));
        }
        out.push(Seg::Key(key.to_string()));
        while let Some(r) = rest.strip_prefix('[') {
            let (num, tail) = r.split_once(']').ok_or(format!("unclosed `[` in `{path}`"))?;
            out.push(Seg::Index(num.parse().map_err(|_| format!("bad index `{num}` in `{path}`"))?));
            rest = tail;
        }
        if !rest.is_empty() {
            return Err(format!("unexpected `{rest}` in `{path}`"));
        }
    }
    Ok(out)
}

/// Sets `path` in `table` to `value`, creating missing tables on the way.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let segs = segments(path)?;
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set_in(&mut root, &segs, value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set_in(v: &mut toml::Value, segs: &[Seg], value: toml::Value) -> Result<(), String> {
    let Some((first, rest)) = segs.split_first() else {
        *v = value;
        return Ok(());
    };
    let next = match (v, first) {
        (toml::Value::Table(t), Seg::Key(k)) => {
            t.entry(k.clone()).or_insert_with(|| toml::Value::Table(toml::Table::new()))
        }
        (toml::Value::Array(a), Seg::Index(j)) => {
            let n = a.len();
            a.get_mut(*j).ok_or(format!("index {j} out of range (the array has {n} elements)"))?
        }
        (_, Seg::Index(j)) => return Err(format!("`[{j}]` applied to something that is not an array")),
        (_, Seg::Key(k)) => return Err(format!("`{k}` applied to something that is not a table")),
    };
    set_in(next, rest, value)
}

fn override_error(span: Span, msg: &str) -> Diagnostic {
    let msg = msg.trim();
    let mut d = Diagnostic::error("E507", format!("override rejected: {msg}"), span).label("this override");
    if msg.contains("unknown field") {
        let expected = backticked(msg.split_once("expected").map(|x| x.1).unwrap_or(""));
        let field = backticked(msg).into_iter().next().unwrap_or_default();
        if let Some(h) = did_you_mean(&field, expected.iter().map(|s| s.as_str())) {
            d = d.hint(h);
        }
    }
    if d.hint.is_none() {
        d = d.hint("keys are dotted paths into the model file, e.g. strings.k=800, terrain.bumps.height=0.1");
    }
    d
}

fn terrain_error(id: FileId, spec: &str, msg: String) -> Diagnostic {
    Diagnostic::error("E508", format!("bad terrain `{spec}`: {msg}"), Span::new(id, 0, spec.len()))
        .label("this terrain")
        .hint("use flat, slope:DEG, bumps[:H[:WAVELENGTH]], random:SEED[:AMPLITUDE[:CORRELATION]], joined by +")
}

fn issue_diag(index: &SpanIndex, applied: &[(String, Span)], i: Issue) -> Diagnostic {
    let over = applied.iter().rev().find(|(k, _)| is_prefix(k, &i.path) || is_prefix(&i.path, k));
    let span = match over {
        Some((_, s)) => *s,
        None => index.lookup(&i.path),
    };
    let mut d = Diagnostic::error(i.code, format!("{}: {}", i.path, i.message), span).label(i.label);
    if let Some(h) = i.hint {
        d = d.hint(h);
    }
    d
}
