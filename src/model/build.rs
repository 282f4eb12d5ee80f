//! The builder: replays AST statements into the object tree.
//!
//! Owns: the define stack (with command-line defines that the file cannot override), the
//! expansion-group stack behind `@1`/`@@2`, multi-value indices, node/edge creation from
//! generated names and selectors, `include`/`require` with cycle detection, and the integrator
//! block. Templates are registered and replayed by `template.rs`.

use super::expand::{self, Expansion, Scope};
use super::tree::{Target, Tree, ValueText};
use crate::diagnostic::Diagnostic;
use crate::ir::Method;
use crate::source::{SourceMap, Span};
use crate::syntax::ast::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Longest variable or node name accepted, in bytes (a longer one is E216: it would be
/// copied into every instance of its template).
pub const MAX_NAME_BYTES: usize = 1024;

/// A name for a message: at most 60 characters, then `…`.
pub fn shown(name: &str) -> String {
    match name.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &name[..i]),
        None => name.to_string(),
    }
}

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

/// Where a part of a template was declared: Codyn expands a template's body once, in the
/// template group, so its `@` references, defines and multi-value index are those of the
/// declaration, not of each instance (codyn-selectors.md 5).
#[derive(Debug)]
pub struct TemplateCtx {
    /// The expansion groups, the template's own name expansion last (`@1` in its body).
    pub groups: Vec<Expansion>,
    /// Every define visible at the declaration, oldest first.
    pub defines: std::rc::Rc<Vec<(String, String)>>,
    /// The template's position among the names its declaration generated.
    pub index: usize,
    /// A number of its own (the key of `Builder::counted`).
    pub id: usize,
}

/// The replay state.
pub struct Builder<'m> {
    pub(super) map: &'m mut SourceMap,
    pub(super) tree: Tree,
    pub(super) templates: BTreeMap<String, (TemplateDef, Span)>,
    pub(super) template_stack: Vec<String>,
    pub(super) frames: Vec<Vec<(String, String)>>,
    pub(super) locked: Vec<(String, String)>,
    pub(super) groups: Vec<Expansion>,
    /// `@x[+]` counters: the value a define was bumped to (read before the define itself).
    pub(super) counters: std::cell::RefCell<BTreeMap<String, i64>>,
    /// The node a template is being applied to and the children it had before (1.2: a
    /// template's selectors see the template's own children only).
    pub(super) template_scope: Vec<(usize, std::collections::BTreeSet<super::tree::Obj>)>,
    /// The `from` set while a `to` selector runs (`from-set`).
    pub(super) from_set: Vec<super::select::Elem>,

    pub(super) multi: Vec<usize>,
    pub(super) includes: Vec<PathBuf>,
    pub(super) include_names: Vec<String>,
    pub(super) required: Vec<PathBuf>,
    pub(super) errors: super::errors::Errors,
    pub(super) method: Option<Method>,
    pub(super) net_doc: Vec<String>,
    pub(super) inputs: Vec<crate::model::network::FileInput>,
    /// States given on the headers of the edges being replayed (`edge ... state "s"`).
    pub(super) edge_states: Vec<Vec<String>>,
    /// The last value given to each define (command-line defines included), by name.
    pub(super) resolved: BTreeMap<String, String>,
    /// Names the files declare in `defines` blocks.
    pub(super) declared: std::collections::BTreeSet<String>,
    /// Names looked up by `@name` references and generators.
    pub(super) used: std::cell::RefCell<std::collections::BTreeSet<String>>,
    /// Library folders searched last for includes (see `LoadOptions::library`).
    pub(super) library: Vec<PathBuf>,
    /// Where a `templates {}` block registers: `lib` while the file of a top-level
    /// `import ... as "lib"` is replayed (Codyn 5: its templates go to `lib` in the group).
    pub(super) template_prefix: Vec<String>,
    /// The loading budgets (see `LoadOptions::limits`).
    pub limits: super::limits::Limits,
    /// Template applications so far (the `instances` budget) and include pastes (`includes`).
    pub(super) instances: u64,
    /// Statements replayed so far (the `statements` budget).
    pub(super) statements: u64,
    pub(super) pastes: u64,
    /// The template application in progress (a number per template applied to an object),
    /// None while a body is replayed.
    pub(super) application: Option<u64>,
    pub(super) applications: u64,
    /// Build-time warnings (W2xx), each place once.
    pub(super) warnings: std::cell::RefCell<Vec<crate::diagnostic::Diagnostic>>,
    /// Templates applied so far (inherited ones included), by full name.
    pub(super) used_templates: std::collections::BTreeSet<String>,
    /// A template was reopened after it had been applied: its instances must see the edit
    /// (Codyn 5: later template edits propagate), so the file is replayed again.
    pub(super) rebuild: bool,
    /// The second replay: the template group is complete and registration does nothing.
    pub(super) frozen: bool,
    /// Every template's full name, in registration order (what `Obj::Template` indexes).
    pub(super) template_names: Vec<String>,
    /// Per template, where each declared part of its body starts and its context.
    pub(super) template_ctx: BTreeMap<String, Vec<(usize, std::rc::Rc<TemplateCtx>)>>,
    /// The defines of the template declaration being replayed (under the body's frames).
    pub(super) template_defines: Option<std::rc::Rc<Vec<(String, String)>>>,
    /// The template part being replayed (`TemplateCtx::id`) and how often each text was
    /// expanded in this replay so far.
    pub(super) template_part: Option<(usize, std::collections::HashMap<Span, usize>)>,
    /// Expansions of texts with a counter (`@c[+]`) in a template part, in the order the
    /// first replay made them: Codyn counts once, where the template is declared, so later
    /// instances take the same values.
    pub(super) counted: std::collections::HashMap<(usize, Span), Vec<Vec<Expansion>>>,
    /// Template declaration contexts made so far.
    pub(super) template_parts: usize,
}

impl Scope for Builder<'_> {
    fn define(&self, name: &str) -> Option<String> {
        self.used.borrow_mut().insert(name.to_string());
        if let Some(v) = self.counters.borrow().get(name) {
            return Some(v.to_string());
        }
        if let Some((_, v)) = self.locked.iter().find(|(n, _)| n == name) {
            return Some(v.clone());
        }
        let found = |f: &Vec<(String, String)>| f.iter().rev().find(|(n, _)| n == name).map(|(_, v)| v.clone());
        self.frames.iter().rev().find_map(found).or_else(|| self.template_defines.as_deref().and_then(found))
    }

    fn define_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.locked.iter().map(|(n, _)| n.clone()).collect();
        v.extend(self.frames.iter().flatten().map(|(n, _)| n.clone()));
        v.extend(self.template_defines.iter().flat_map(|d| d.iter()).map(|(n, _)| n.clone()));
        v
    }

    fn groups(&self, up: usize) -> Option<&[String]> {
        self.groups.len().checked_sub(up + 1).map(|i| self.groups[i].groups.as_slice())
    }

    fn group_index(&self, up: usize, k: usize) -> Option<usize> {
        let g = &self.groups[self.groups.len().checked_sub(up + 1)?];
        (k < g.groups.len()).then(|| g.index.get(k).copied().unwrap_or(0))
    }

    fn bump(&self, name: &str, k: i64) -> Option<i64> {
        let now = self.define(name).and_then(|v| v.trim().parse::<f64>().ok()).map_or(0, |v| v as i64);
        self.counters.borrow_mut().insert(name.to_string(), now + k);
        Some(now)
    }

    fn warn(&self, d: crate::diagnostic::Diagnostic) {
        let mut w = self.warnings.borrow_mut();
        if w.len() < 100 && !w.iter().any(|o| o.code == d.code && o.span() == d.span() && o.message == d.message) {
            w.push(d);
        }
    }
}

impl<'m> Builder<'m> {
    /// A builder with command-line defines (they win over the file's).
    pub fn new(map: &'m mut SourceMap, locked: Vec<(String, String)>) -> Self {
        // The first `-D` of a name is the one that counts (see `define`).
        let resolved = locked.iter().rev().cloned().collect();
        Builder {
            map,
            tree: Tree::new(),
            templates: BTreeMap::new(),
            template_stack: Vec::new(),
            frames: vec![Vec::new()],
            locked,
            groups: Vec::new(),
            counters: Default::default(),
            from_set: Vec::new(),
            template_scope: Vec::new(),
            multi: Vec::new(),
            includes: Vec::new(),
            include_names: Vec::new(),
            required: Vec::new(),
            errors: super::errors::Errors::default(),
            method: None,
            net_doc: Vec::new(),
            inputs: Vec::new(),
            edge_states: Vec::new(),
            resolved,
            declared: Default::default(),
            used: Default::default(),
            library: Vec::new(),
            template_prefix: Vec::new(),
            warnings: Default::default(),
            application: None,
            applications: 0,
            limits: Default::default(),
            instances: 0,
            statements: 0,
            pastes: 0,
            used_templates: Default::default(),
            rebuild: false,
            frozen: false,
            template_names: Vec::new(),
            template_ctx: BTreeMap::new(),
            template_defines: None,
            template_part: None,
            counted: Default::default(),
            template_parts: 0,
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
        self.counted_once(t, |b| expand::expand(t, b))
    }

    pub(super) fn value_text(&mut self, t: &Text) -> Option<ValueText> {
        let e = self.counted_once(t, |b| expand::expand_one(t, b).map(|e| vec![e]))?.pop()?;
        Some(ValueText { base: e.verbatim.then_some(t.span.start as usize), text: e.text, span: t.span })
    }

    /// Expands `t` with `f`; in a template part, a text with a counter (`@c[+]`, `@c[-]`)
    /// gives, at its k-th expansion in a replay, what the first replay gave (Codyn expands
    /// a template once, so its counters count once).
    fn counted_once(
        &mut self,
        t: &Text,
        f: impl FnOnce(&mut Self) -> Result<Vec<Expansion>, Diagnostic>,
    ) -> Option<Vec<Expansion>> {
        let counter = t.raw.contains("[+") || t.raw.contains("[-");
        let key = match &mut self.template_part {
            Some((part, seen)) if counter => {
                let k = seen.entry(t.span).or_default();
                *k += 1;
                Some(((*part, t.span), *k - 1))
            }
            _ => None,
        };
        if let Some(v) = key.as_ref().and_then(|(key, k)| self.counted.get(key)?.get(*k)) {
            return Some(v.clone());
        }
        match f(self) {
            Ok(v) => {
                if let Some((key, _)) = key {
                    self.counted.entry(key).or_default().push(v.clone());
                }
                Some(v)
            }
            Err(d) => {
                self.errors.push(d);
                None
            }
        }
    }

    pub(super) fn with_context<R>(&mut self, groups: Expansion, index: usize, f: impl FnOnce(&mut Self) -> R) -> R {
        self.groups.push(groups);
        self.multi.push(index);
        let r = f(self);
        self.multi.pop();
        self.groups.pop();
        r
    }

    /// Replays statements into a node body or an edge body. Counters (`@c[+]`) moved in the
    /// body are its own: a nested object works on its own copy (codyn-selectors.md 4.1).
    pub fn items(&mut self, items: &[Item], t: Target) {
        self.frames.push(Vec::new());
        let counters = self.counters.borrow().clone();
        self.errors.enter(t);
        for item in items {
            self.item(item, t);
        }
        self.errors.leave();
        *self.counters.borrow_mut() = counters;
        self.frames.pop();
    }

    /// Counts one statement against the `statements` budget; E286 (once) when over.
    fn statement_budget(&mut self, span: crate::source::Span) -> bool {
        self.statements += 1;
        let limit = self.limits.statements;
        if self.statements == limit + 1 {
            let d = super::limits::exceeded("statements", "statements replayed", self.statements, limit, span);
            self.errors.push(d);
        }
        self.statements <= limit
    }

    pub(super) fn item(&mut self, item: &Item, t: Target) {
        if !self.statement_budget(item.span) {
            return;
        }
        match (&item.kind, t) {
            (ItemKind::Node(d), Target::Node(n)) => self.node(d, n, &item.doc),
            (ItemKind::Object(d), _) => self.object(d, t),
            (ItemKind::Layout(items), _) => self.layout(items, t),
            (ItemKind::LayoutAt(l), _) => self.layout_at(l, t),
            (ItemKind::Apply { templates, to }, _) => self.apply(templates, to.as_ref(), t),
            (ItemKind::Edge(d), Target::Node(n)) => self.edge(d, n, item.span),
            (ItemKind::Templates(items), _) => {
                let prefix = self.template_prefix.last().cloned().unwrap_or_default();
                self.register_templates(items, &prefix)
            }
            (ItemKind::Defines(defs), _) => defs.iter().for_each(|d| self.define_item(d, t)),
            (ItemKind::Include { path, once }, _) => self.include(path, *once, t),
            (ItemKind::Integrator(settings), _) => self.integrator(settings),
            (ItemKind::Var(v), _) => self.var_stmt(v, t, &item.doc, item.span),
            (ItemKind::Doc, Target::Node(n)) => self.tree.nodes[n].doc.extend(item.doc.iter().cloned()),
            (ItemKind::InitialState(st), Target::Node(n)) => self.initial_state(st, n),
            (ItemKind::Event(ev), Target::Node(n)) => self.event(ev, n, item.span),
            (ItemKind::Interface(items), _) => self.interface(items, t),
            (ItemKind::Import { path, name }, _) => self.import(path, name, t),
            (ItemKind::Polynomial { name, pieces }, _) => self.polynomial(name, pieces, t, item.span),
            (ItemKind::Input { name, kind, settings }, _) => self.file_input(name, kind, settings, t, item.span),
            (ItemKind::Delete(sels), _) => self.delete(sels, t),
            (ItemKind::Set { selector, value, flags }, _) => {
                self.set_stmt(selector, value.as_ref(), flags, t, item.span)
            }
            (ItemKind::Node(_) | ItemKind::Edge(_), Target::Edge(_)) => self.errors.push(
                Diagnostic::error("E215", "nodes and edges cannot be declared inside an edge", item.span)
                    .label("inside an edge body")
                    .hint("an edge body holds actions (`x' += ...`, `x <= ...`) and edge-local variables"),
            ),
            _ => {}
        }
    }

    pub(super) fn define_item(&mut self, d: &Define, t: Target) {
        let Some(name) = self.expand(&d.name).and_then(|mut v| v.pop()) else { return };
        let idx = self.multi.last().copied().unwrap_or(0);
        let raw = d.value.pick(idx).clone();
        let value = match (d.op, &d.sel) {
            (_, Some(sel)) => {
                let this = match t {
                    Target::Node(n) => super::tree::Obj::Node(n),
                    Target::Edge(e) => super::tree::Obj::Edge(e),
                };
                let list = self.run_selector(sel, this);
                self.names_value(&list)
            }
            // `$=` skips an unset variable; `?$=` also keeps a define already set.
            (DefineOp::Env | DefineOp::EnvDefault, _) => match std::env::var(&raw.raw) {
                Ok(v) => v,
                Err(_) => return,
            },
            _ => match expand::substitute_keep(&raw, self) {
                Ok(v) => v,
                Err(e) => {
                    self.errors.push(e);
                    return;
                }
            },
        };
        self.declared.insert(name.text.clone());
        let exists = self.define(&name.text).is_some_and(|v| !v.is_empty());
        let default = matches!(d.op, DefineOp::Default | DefineOp::EnvDefault);
        if self.locked.iter().any(|(n, _)| *n == name.text) || (default && exists) {
            return;
        }
        self.resolved.insert(name.text.clone(), value.clone());
        self.frames.last_mut().expect("a frame").push((name.text, value));
    }
}

pub(super) fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Whether a name is a valid expression identifier (no leading digit, no `-`, no spaces).
pub fn valid_name(n: &str) -> bool {
    if n.len() > MAX_NAME_BYTES {
        return false;
    }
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
