//! The builder: replays AST statements into the object tree.
//!
//! Owns: the define stack (with command-line defines that the file cannot override), the
//! expansion-group stack behind `@1`/`@@2`, multi-value indices, node/edge creation from
//! generated names and selectors, `include`/`require` with cycle detection, and the integrator
//! block. Templates are registered and replayed by `template.rs`.

use super::expand::{self, Expansion, Scope};
use super::tree::{find_var, TAction, TEdge, TVar, Target, Tree, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::model::network::{ActionKind, Flags, Method};
use crate::source::{SourceMap, Span};
use crate::syntax::ast::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Deepest include nesting accepted.
pub const MAX_INCLUDE_DEPTH: usize = 32;

/// A registered template.
#[derive(Clone, Debug)]
pub enum TemplateDef {
    /// A node template.
    Node(NodeDecl, Vec<String>),
    /// An edge template.
    Edge(EdgeDecl),
}

/// The replay state.
pub struct Builder<'m> {
    pub(super) map: &'m mut SourceMap,
    pub(super) tree: Tree,
    pub(super) templates: BTreeMap<String, (TemplateDef, Span)>,
    pub(super) template_stack: Vec<String>,
    frames: Vec<Vec<(String, String)>>,
    locked: Vec<(String, String)>,
    groups: Vec<Vec<String>>,
    multi: Vec<usize>,
    includes: Vec<PathBuf>,
    include_names: Vec<String>,
    required: Vec<PathBuf>,
    pub(super) errors: Vec<Diagnostic>,
    pub(super) method: Option<Method>,
    pub(super) net_doc: Vec<String>,
}

impl Scope for Builder<'_> {
    fn define(&self, name: &str) -> Option<String> {
        if let Some((_, v)) = self.locked.iter().find(|(n, _)| n == name) {
            return Some(v.clone());
        }
        self.frames.iter().rev().find_map(|f| f.iter().rev().find(|(n, _)| n == name).map(|(_, v)| v.clone()))
    }

    fn define_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.locked.iter().map(|(n, _)| n.clone()).collect();
        v.extend(self.frames.iter().flatten().map(|(n, _)| n.clone()));
        v
    }

    fn groups(&self, up: usize) -> Option<&[String]> {
        self.groups.len().checked_sub(up + 1).map(|i| self.groups[i].as_slice())
    }
}

impl<'m> Builder<'m> {
    /// A builder with command-line defines (they win over the file's).
    pub fn new(map: &'m mut SourceMap, locked: Vec<(String, String)>) -> Self {
        Builder {
            map,
            tree: Tree::new(),
            templates: BTreeMap::new(),
            template_stack: Vec::new(),
            frames: vec![Vec::new()],
            locked,
            groups: Vec::new(),
            multi: Vec::new(),
            includes: Vec::new(),
            include_names: Vec::new(),
            required: Vec::new(),
            errors: Vec::new(),
            method: None,
            net_doc: Vec::new(),
        }
    }

    /// Replays a whole file at the network level.
    pub fn file(&mut self, file: &File, path: &Path) {
        self.includes.push(canonical(path));
        self.include_names.push(path.display().to_string());
        self.net_doc.extend(file.doc.iter().cloned());
        self.items(&file.items, Target::Node(0));
        self.includes.pop();
    }

    pub(super) fn expand(&mut self, t: &Text) -> Option<Vec<Expansion>> {
        match expand::expand(t, self) {
            Ok(v) => Some(v),
            Err(d) => {
                self.errors.push(d);
                None
            }
        }
    }

    fn value_text(&mut self, t: &Text) -> Option<ValueText> {
        match expand::expand_one(t, self) {
            Ok(e) => Some(ValueText { base: e.verbatim.then_some(t.span.start as usize), text: e.text, span: t.span }),
            Err(d) => {
                self.errors.push(d);
                None
            }
        }
    }

    pub(super) fn with_context<R>(&mut self, groups: Vec<String>, index: usize, f: impl FnOnce(&mut Self) -> R) -> R {
        self.groups.push(groups);
        self.multi.push(index);
        let r = f(self);
        self.multi.pop();
        self.groups.pop();
        r
    }

    /// Replays statements into a node body or an edge body.
    pub fn items(&mut self, items: &[Item], t: Target) {
        self.frames.push(Vec::new());
        for item in items {
            self.item(item, t);
        }
        self.frames.pop();
    }

    fn item(&mut self, item: &Item, t: Target) {
        match (&item.kind, t) {
            (ItemKind::Node(d), Target::Node(n)) => self.node(d, n, &item.doc),
            (ItemKind::Edge(d), Target::Node(n)) => self.edge(d, n, item.span),
            (ItemKind::Templates(items), _) => self.register_templates(items, ""),
            (ItemKind::Defines(defs), _) => defs.iter().for_each(|d| self.define_item(d)),
            (ItemKind::Include { path, once }, _) => self.include(path, *once, t),
            (ItemKind::Integrator(settings), _) => self.integrator(settings),
            (ItemKind::Var(v), _) => self.var_stmt(v, t, &item.doc, item.span),
            (ItemKind::Doc, Target::Node(n)) => self.tree.nodes[n].doc.extend(item.doc.iter().cloned()),
            (ItemKind::Node(_) | ItemKind::Edge(_), Target::Edge(_)) => self.errors.push(
                Diagnostic::error("E215", "nodes and edges cannot be declared inside an edge", item.span)
                    .label("inside an edge body")
                    .hint("an edge body holds actions (`x' += ...`, `x <= ...`) and edge-local variables"),
            ),
            _ => {}
        }
    }

    fn node(&mut self, d: &NodeDecl, parent: usize, doc: &[String]) {
        let Some(names) = self.expand(&d.name) else { return };
        for (k, e) in names.into_iter().enumerate() {
            if e.text.is_empty() || e.text.contains(['.', ' ']) {
                self.errors.push(Diagnostic::error("E216", format!("invalid node name `{}`", e.text), d.name.span).label("not a valid name"));
                continue;
            }
            let child = self.tree.child_or_new(parent, &e.text, d.name.span);
            self.tree.nodes[child].doc.extend(doc.iter().cloned());
            self.with_context(e.groups, k, |b| {
                b.apply_templates(&d.templates, Target::Node(child));
                b.items(&d.body, Target::Node(child));
            });
        }
    }

    /// Nodes a selector names, relative to `scope`, with their expansion groups. A plain name
    /// that matches nothing is an error; a generated one is skipped (chain ends).
    fn select(&mut self, sel: &Text, scope: usize) -> Vec<(usize, Vec<String>)> {
        let Some(exps) = self.expand(sel) else { return vec![] };
        let mut out = Vec::new();
        for e in exps {
            match self.tree.find_node(scope, &e.text) {
                Some(n) => out.push((n, e.groups)),
                None if e.verbatim => {
                    let names: Vec<String> = self.tree.nodes[scope].children.iter().map(|&c| self.tree.nodes[c].name.clone()).collect();
                    let mut d = Diagnostic::error("E210", format!("no node `{}` here", e.text), sel.span).label("unknown node");
                    d.hint = did_you_mean(&e.text, names.iter().map(|s| s.as_str()));
                    self.errors.push(d);
                }
                None => {}
            }
        }
        out
    }

    fn edge(&mut self, d: &EdgeDecl, scope: usize, span: Span) {
        match &d.head {
            EdgeHead::SelfEdge => {
                self.apply_templates(&d.templates, Target::Node(scope));
                self.items(&d.body, Target::Node(scope));
            }
            EdgeHead::On(sel) => {
                for (k, (n, groups)) in self.select(sel, scope).into_iter().enumerate() {
                    self.with_context(groups, k, |b| b.make_edge(d, None, scope, (n, n), k, span));
                }
            }
            EdgeHead::FromTo { name, from, to } => {
                let bidirectional = d.attrs.iter().any(|(a, _)| a == "bidirectional");
                for (fi, (f, fg)) in self.select(from, scope).into_iter().enumerate() {
                    self.with_context(fg, fi, |b| {
                        for (ti, (t, tg)) in b.select(to, scope).into_iter().enumerate() {
                            b.with_context(tg, if bidirectional { 0 } else { ti }, |b| {
                                b.make_edge(d, name.as_ref(), scope, (f, t), 0, span);
                                if bidirectional {
                                    *b.multi.last_mut().expect("context pushed") = 1;
                                    b.make_edge(d, name.as_ref(), scope, (t, f), 1, span);
                                }
                            });
                        }
                    });
                }
            }
            EdgeHead::Named(_) => self.errors.push(
                Diagnostic::error("E211", "this edge has no ends", span)
                    .label("missing `from ... to ...`")
                    .hint("write `edge from \"a\" to \"b\" { ... }`, `edge on \"a\" { ... }` or `edge self { ... }`; a named edge without ends is only allowed inside `templates {}`"),
            ),
        }
    }

    fn make_edge(&mut self, d: &EdgeDecl, name: Option<&Text>, scope: usize, (from, to): (usize, usize), _dir: usize, span: Span) {
        let base = match name.and_then(|n| self.expand(n)).and_then(|mut v| (!v.is_empty()).then(|| v.remove(0).text)) {
            Some(n) => n,
            None => format!("{}_to_{}", self.tree.nodes[from].name, self.tree.nodes[to].name),
        };
        let mut unique = base.clone();
        let mut k = 2;
        while self.tree.edges.iter().any(|e| e.scope == scope && e.name == unique) {
            unique = format!("{base}_{k}");
            k += 1;
        }
        let id = self.tree.edges.len();
        self.tree.edges.push(TEdge { name: unique, scope, from, to, vars: vec![], actions: vec![], span });
        self.apply_edge_templates(&d.templates, id);
        self.items(&d.body, Target::Edge(id));
    }

    fn define_item(&mut self, d: &Define) {
        let Some(name) = self.expand(&d.name).and_then(|mut v| v.pop()) else { return };
        let idx = self.multi.last().copied().unwrap_or(0);
        let raw = d.value.pick(idx).clone();
        let value = match d.op {
            DefineOp::Env => std::env::var(&raw.raw).unwrap_or_default(),
            _ => match expand::substitute_keep(&raw, self) {
                Ok(v) => v,
                Err(e) => {
                    self.errors.push(e);
                    return;
                }
            },
        };
        let exists = self.define(&name.text).is_some();
        if self.locked.iter().any(|(n, _)| *n == name.text) || (d.op == DefineOp::Default && exists) {
            return;
        }
        self.frames.last_mut().expect("a frame").push((name.text, value));
    }

    fn include(&mut self, path: &Text, once: bool, t: Target) {
        let Some(names) = self.expand(path) else { return };
        for e in names {
            let Some(resolved) = self.find_include(&e.text, path.span) else { continue };
            let canon = canonical(&resolved);
            if self.includes.contains(&canon) {
                let chain = self.include_names.join(" -> ");
                self.errors.push(Diagnostic::error("E241", format!("include cycle: `{}` is already being included", e.text), path.span)
                    .label("included again here")
                    .note(format!("include chain: {chain} -> {}", resolved.display())));
                continue;
            }
            if once && self.required.contains(&canon) {
                continue;
            }
            if self.includes.len() >= MAX_INCLUDE_DEPTH {
                self.errors.push(Diagnostic::error("E242", format!("includes nested deeper than {MAX_INCLUDE_DEPTH}"), path.span).label("too deep"));
                return;
            }
            self.required.push(canon.clone());
            self.include_file(&resolved, canon, path.span, t);
        }
    }

    fn include_file(&mut self, resolved: &Path, canon: PathBuf, at: Span, t: Target) {
        let text = match std::fs::read_to_string(resolved) {
            Ok(s) => s,
            Err(err) => {
                self.errors.push(Diagnostic::error("E240", format!("cannot read `{}`: {err}", resolved.display()), at).label("included here"));
                return;
            }
        };
        let id = self.map.add(resolved.display().to_string(), resolved, text);
        match crate::syntax::parse_file(self.map, id) {
            Ok(file) => {
                self.includes.push(canon);
                self.include_names.push(resolved.display().to_string());
                if let Target::Node(n) = t {
                    self.tree.nodes[n].doc.extend(file.doc.iter().cloned());
                }
                // Included items land in the current scope (same define frame), as Codyn pastes them.
                for item in &file.items {
                    self.item(item, t);
                }
                self.includes.pop();
                self.include_names.pop();
            }
            Err(mut ds) => self.errors.append(&mut ds),
        }
    }

    /// The including file's directory, then `TENSILE_PATH`, then `CODYN_IMPORT_PATH`
    /// (colon-separated lists of directories).
    fn find_include(&mut self, name: &str, at: Span) -> Option<PathBuf> {
        let here = self.map.file(at.file).map(|f| f.path.parent().unwrap_or(Path::new("")).to_path_buf()).unwrap_or_default();
        let mut dirs = vec![here];
        for var in ["TENSILE_PATH", "CODYN_IMPORT_PATH"] {
            if let Ok(v) = std::env::var(var) {
                dirs.extend(v.split(':').filter(|s| !s.is_empty()).map(PathBuf::from));
            }
        }
        let found = dirs.iter().map(|d| d.join(name)).find(|p| p.is_file());
        if found.is_none() {
            self.errors.push(
                Diagnostic::error("E240", format!("cannot find include `{name}`"), at)
                    .label("not found")
                    .hint("includes are looked up next to the including file, then in the directories of TENSILE_PATH and CODYN_IMPORT_PATH (colon-separated)"),
            );
        }
        found
    }

    fn integrator(&mut self, settings: &[(Text, Value)]) {
        for (key, value) in settings {
            let v = value.pick(0);
            match key.raw.as_str() {
                "method" => match v.raw.to_ascii_lowercase().as_str() {
                    "runge-kutta" | "rk4" | "runge_kutta" => self.method = Some(Method::RungeKutta),
                    "euler" => self.method = Some(Method::Euler),
                    other => self.errors.push(
                        Diagnostic::error("E250", format!("unknown integrator method `{other}`"), v.span)
                            .label("unknown method")
                            .hint("tensile has `runge-kutta` (RK4, the default) and `euler`"),
                    ),
                },
                "default-timestep" | "minimum-timestep" | "real-time" => {}
                other => {
                    let mut d = Diagnostic::error("E251", format!("unknown integrator setting `{other}`"), key.span).label("unknown setting");
                    d.hint = did_you_mean(other, ["method", "default-timestep", "minimum-timestep", "real-time"]);
                    self.errors.push(d);
                }
            }
        }
    }

    fn var_stmt(&mut self, s: &VarStmt, t: Target, doc: &[String], span: Span) {
        let Some(names) = self.expand(&s.target) else { return };
        let generated = names.len() > 1;
        for (k, e) in names.into_iter().enumerate() {
            let idx = if generated { k } else { self.multi.last().copied().unwrap_or(0) };
            let value = match &s.assign {
                Some((_, v)) => match self.value_text(v.pick(idx)) {
                    Some(vt) => Some(vt),
                    None => continue,
                },
                None => None,
            };
            self.one_var_stmt(s, &e.text, value, t, doc, span);
        }
    }

    fn one_var_stmt(&mut self, s: &VarStmt, name: &str, value: Option<ValueText>, t: Target, doc: &[String], span: Span) {
        if !valid_name(name) {
            self.errors.push(Diagnostic::error("E216", format!("invalid variable name `{name}`"), s.target.span)
                .label("not a valid name")
                .hint("names start with a letter or `_` and hold letters, digits and `_`"));
            return;
        }
        let op = s.assign.as_ref().map(|(op, _)| *op);
        match (s.order, op, value) {
            (0, None, _) => self.flags_only(name, s, t),
            (0, Some(AssignOp::Set | AssignOp::Default), Some(v)) => self.set_var(name, v, op == Some(AssignOp::Default), s, t, doc),
            (0, Some(AssignOp::AddAssign), Some(v)) => self.action(t, name, ActionKind::Add, v, span, false),
            (0, Some(AssignOp::Transmit), Some(v)) => self.action(t, name, ActionKind::Assign, v, span, true),
            (n, Some(AssignOp::Set | AssignOp::AddAssign), Some(v)) if n > 0 => {
                let replaceable = matches!(t, Target::Edge(_)) || op == Some(AssignOp::Set);
                self.equation(name, n, v, t, span, replaceable, doc);
                if !s.flags.is_empty() {
                    self.flags_only(name, s, t);
                }
            }
            _ => self.errors.push(
                Diagnostic::error("E214", format!("`{name}{}` cannot take this operator", "'".repeat(s.order as usize)), span)
                    .label("invalid equation")
                    .hint("a derivative is written `x' = \"...\"` in a node or `x' += \"...\"` in an edge"),
            ),
        }
    }

    fn action(&mut self, t: Target, target: &str, kind: ActionKind, value: ValueText, span: Span, replaceable: bool) {
        self.tree.put_action(t, TAction { target: target.to_string(), kind, value, span, replaceable });
    }

    /// `x' = f` (order 1), `x'' = f` (order 2, with `dx`), ... on the output node of `t`.
    #[allow(clippy::too_many_arguments)]
    fn equation(&mut self, name: &str, order: u8, value: ValueText, t: Target, span: Span, replaceable: bool, doc: &[String]) {
        let out = self.tree.output_node(t);
        let names: Vec<String> = (0..order).map(|i| format!("{}{name}", "d".repeat(i as usize))).collect();
        for n in &names {
            let vars = &mut self.tree.nodes[out].vars;
            match find_var(vars, n) {
                Some(v) => v.flags.integrated = true,
                None => vars.push(TVar { name: n.clone(), value: None, flags: Flags { integrated: true, ..Flags::default() }, span, doc: vec![] }),
            }
        }
        if let Some(v) = find_var(&mut self.tree.nodes[out].vars, name) {
            if v.doc.is_empty() {
                v.doc = doc.to_vec();
            }
        }
        for i in 0..names.len() - 1 {
            let chain = ValueText { text: names[i + 1].clone(), base: None, span };
            self.action(Target::Node(out), &names[i], ActionKind::Derivative, chain, span, true);
        }
        self.action(t, &names[names.len() - 1], ActionKind::Derivative, value, span, replaceable);
    }

    fn set_var(&mut self, name: &str, v: ValueText, default: bool, s: &VarStmt, t: Target, doc: &[String]) {
        let vars = self.tree.vars_mut(t);
        match find_var(vars, name) {
            Some(_) if default => {}
            Some(var) => {
                var.span = v.span;
                var.value = Some(v);
                if !doc.is_empty() {
                    var.doc = doc.to_vec();
                }
            }
            None => vars.push(TVar { name: name.to_string(), span: v.span, value: Some(v), flags: Flags::default(), doc: doc.to_vec() }),
        }
        if !s.flags.is_empty() {
            self.flags_only(name, s, t);
        }
    }

    fn flags_only(&mut self, name: &str, s: &VarStmt, t: Target) {
        let mut errs = Vec::new();
        let vars = self.tree.vars_mut(t);
        let Some(var) = find_var(vars, name) else {
            self.errors.push(Diagnostic::error("E212", format!("no variable `{name}` to set flags on"), s.target.span)
                .label("not defined here")
                .hint(format!("define it first, e.g. `{name} = 0 | ...`")));
            return;
        };
        for f in &s.flags {
            let slot = match f.name.as_str() {
                "in" => &mut var.flags.input,
                "out" => &mut var.flags.output,
                "once" => &mut var.flags.once,
                "integrated" => &mut var.flags.integrated,
                "discrete" => &mut var.flags.discrete,
                other => {
                    let mut d = Diagnostic::error("E213", format!("unknown flag `{other}`"), f.span).label("unknown flag");
                    d.hint = did_you_mean(other, ["in", "out", "once", "integrated", "discrete"]).or(Some("flags are in, out, once, integrated, discrete".into()));
                    errs.push(d);
                    continue;
                }
            };
            *slot = f.on;
        }
        self.errors.append(&mut errs);
    }
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Whether a name is a valid expression identifier (no leading digit, no `-`, no spaces).
pub fn valid_name(n: &str) -> bool {
    let mut chars = n.chars();
    match chars.next() {
        Some(c) if c.is_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_alphanumeric() || c == '_' || is_mark(c))
}

fn is_mark(c: char) -> bool {
    ('\u{0300}'..='\u{036F}').contains(&c)
}
