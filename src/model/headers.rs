//! Node, edge and object headers, `apply`, and `layout` (codyn-selectors.md 2, 3, 5).
//!
//! Owns: `node NAME` (create or reopen, one node per generated name) and `node SEL` (reopen
//! only what a selector selects, a body per object in its expansion context); every edge
//! form: `edge from F to T` (`T` selected per from-object with its context pushed; a bracket
//! list `to [x, y]` cycles per from-object), `edge [ID] on S` (a self-loop per selected
//! node, so `edge on self` gives one per child of the scope, as Codyn), `edge [ID] all S`
//! (every ordered pair), `<bidirectional>` (the reverse right after each forward edge),
//! `<no-self>`, `edge SEL` (reopens edges; a node stands for its self-edge), generated edge
//! ids; `object SEL`; `apply T to SEL`; `layout` items kept as positions for display.

use super::build::Builder;
use super::expand::Expansion;
use super::select::Elem;
use super::tree::{Obj, Target};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::source::Span;
use crate::syntax::ast::*;

fn obj_of(t: Target) -> Obj {
    match t {
        Target::Node(n) => Obj::Node(n),
        Target::Edge(e) => Obj::Edge(e),
    }
}

impl Builder<'_> {
    pub(super) fn node(&mut self, d: &NodeDecl, parent: usize, doc: &[String]) {
        if let Some(sel) = &d.sel {
            // `node SEL { }` reopens every selected node; it never creates.
            let list = self.run_selector(sel, Obj::Node(parent));
            for (k, e) in list.into_iter().enumerate() {
                let Obj::Node(n) = e.obj else {
                    self.reopen_template(e.obj, (&d.templates, &d.body), d.name.span, Some(false));
                    continue;
                };
                self.with_elem(&e, k, |b| {
                    b.apply_templates(&d.templates, Target::Node(n));
                    b.items(&d.body, Target::Node(n));
                });
            }
            return;
        }
        let Some(mut names) = self.expand(&d.name) else { return };
        if d.name.raw.is_empty() && !d.name.quoted {
            names[0].text = self.anonymous_name(parent);
        }
        for (k, e) in names.into_iter().enumerate() {
            if e.text.is_empty() || e.text.contains(['.', ' ']) || e.text.len() > super::build::MAX_NAME_BYTES {
                self.errors.push(
                    Diagnostic::error(
                        "E216",
                        format!("invalid node name `{}`", super::build::shown(&e.text)),
                        d.name.span,
                    )
                    .label("not a valid name")
                    .hint("a node name holds no `.` or space and is at most 1024 bytes"),
                );
                continue;
            }
            let child = self.tree.child_or_new(parent, &e.text, d.name.span);
            self.tree.nodes[child].doc.extend(doc.iter().cloned());
            self.with_context(e, k, |b| {
                b.apply_templates(&d.templates, Target::Node(child));
                b.items(&d.body, Target::Node(child));
            });
        }
    }

    /// `edge "id" { }` without ends reopens the edges of the scope with that id (Codyn 2);
    /// false when there is none (an unattached edge, which tensile does not make).
    fn reopen_edges(&mut self, d: &EdgeDecl, name: &Text, scope: usize) -> bool {
        let Some(ids) = self.expand(name) else { return true };
        let found: Vec<usize> = ids
            .iter()
            .flat_map(|e| {
                let tree = &self.tree;
                tree.nodes[scope].objs.iter().filter_map(move |o| match o {
                    Obj::Edge(x) if tree.edges[*x].name == e.text => Some(*x),
                    _ => None,
                })
            })
            .collect();
        for (k, x) in found.iter().enumerate() {
            self.with_context(ids[k.min(ids.len() - 1)].clone(), k, |b| {
                b.apply_edge_templates(&d.templates, *x);
                b.items(&d.body, Target::Edge(*x));
            });
        }
        !found.is_empty()
    }

    /// The states an edge header's `state "s"` gates its actions to (none: always active).
    fn header_states(&mut self, d: &EdgeDecl) -> Vec<String> {
        match &d.state {
            Some(st) => self.expand(st).map(|v| v.into_iter().map(|e| e.text).collect()).unwrap_or_default(),
            None => Vec::new(),
        }
    }

    /// The name of an anonymous `node { }`: `object`, then `object_1`, `object_2`, ...
    fn anonymous_name(&self, parent: usize) -> String {
        let taken = |n: &str| self.tree.nodes[parent].children.iter().any(|&c| self.tree.nodes[c].name == n);
        let mut name = "object".to_string();
        let mut k = 1;
        while taken(&name) {
            name = format!("object_{k}");
            k += 1;
        }
        name
    }

    /// `object SEL { }`: a body for every selected node or edge.
    pub(super) fn object(&mut self, d: &NodeDecl, t: Target) {
        let list = match &d.sel {
            Some(sel) => self.run_selector(sel, obj_of(t)),
            None => self.select(&d.name, self.tree.output_node(t)).into_iter().map(|(n, x)| elem(n, x)).collect(),
        };
        for (k, e) in list.into_iter().enumerate() {
            let target = match e.obj {
                Obj::Node(n) => Target::Node(n),
                Obj::Edge(x) => Target::Edge(x),
                o => {
                    self.reopen_template(o, (&d.templates, &d.body), d.name.span, None);
                    continue;
                }
            };
            self.with_elem(&e, k, |b| {
                match target {
                    Target::Node(_) => b.apply_templates(&d.templates, target),
                    Target::Edge(x) => b.apply_edge_templates(&d.templates, x),
                }
                b.items(&d.body, target);
            });
        }
    }

    /// `apply T, ... [to SEL]`.
    pub(super) fn apply(&mut self, templates: &[TemplateRef], to: Option<&Selector>, t: Target) {
        let list = match to {
            Some(sel) => self.run_selector(sel, obj_of(t)),
            None => vec![Elem::bare(obj_of(t))],
        };
        for (k, e) in list.into_iter().enumerate() {
            self.with_elem(&e, k, |b| match e.obj {
                Obj::Node(n) => b.apply_templates(templates, Target::Node(n)),
                Obj::Edge(x) => b.apply_edge_templates(templates, x),
                _ => {}
            });
        }
    }

    /// Nodes a selector names, relative to `scope`, with their expansion groups. A plain name
    /// that matches nothing is an error; a generated one is skipped (chain ends).
    pub(super) fn select(&mut self, sel: &Text, scope: usize) -> Vec<(usize, Expansion)> {
        if super::objects::is_regex(sel) {
            return self.regex_children(sel, scope);
        }
        let Some(exps) = self.expand(sel) else { return vec![] };
        let mut out = Vec::new();
        for e in exps {
            match self.tree.find_node(scope, &e.text) {
                Some(n) => out.push((n, e)),
                None if e.verbatim => {
                    let names: Vec<String> =
                        self.tree.nodes[scope].children.iter().map(|&c| self.tree.nodes[c].name.clone()).collect();
                    let mut d =
                        Diagnostic::error("E210", format!("no node `{}` here", e.text), sel.span).label("unknown node");
                    d.hint = did_you_mean(&e.text, names.iter().map(|s| s.as_str()));
                    self.errors.push(d);
                }
                None => {}
            }
        }
        out
    }

    /// The nodes of selector `k` of a multi-selector (plain names as `select`, selectors
    /// through the selector engine).
    fn pick_nodes(&mut self, m: &MultiSel, k: usize, scope: usize) -> (Vec<Elem>, bool) {
        self.pick(m, k, scope, false)
    }

    /// [`Self::pick_nodes`]; with `root`, the network itself may be selected (`edge on self`
    /// at the top level makes a self-loop on the network, Codyn 2).
    fn pick(&mut self, m: &MultiSel, k: usize, scope: usize, root: bool) -> (Vec<Elem>, bool) {
        let sel = &m.items[k % m.items.len()];
        match sel.plain_name() {
            Some(t) => (self.select(t, scope).into_iter().map(|(n, x)| elem(n, x)).collect(), true),
            None => {
                let list = self.run_selector(sel, Obj::Node(scope));
                (list.into_iter().filter(|e| matches!(e.obj, Obj::Node(n) if n != 0 || root)).collect(), false)
            }
        }
    }

    pub(super) fn edge(&mut self, d: &EdgeDecl, scope: usize, span: Span) {
        let bidirectional = d.attrs.iter().any(|(a, _)| a == "bidirectional");
        let no_self = d.attrs.iter().any(|(a, _)| a == "no-self");
        for (a, sp) in &d.attrs {
            if !matches!(a.as_str(), "bidirectional" | "no-self") {
                self.errors.push(
                    Diagnostic::error("E208", format!("edge attribute `{a}` is not supported"), *sp)
                        .label("not supported")
                        .hint("tensile knows <bidirectional> and <no-self>; <probability(p)> wires at random, which a reproducible build does not do"),
                );
            }
        }
        match &d.head {
            EdgeHead::SelfEdge => {
                // `edge self state "s" { }` gates every action of the body (Codyn 7).
                let states = self.header_states(d);
                self.edge_states.push(states);
                self.apply_templates(&d.templates, Target::Node(scope));
                self.items(&d.body, Target::Node(scope));
                self.edge_states.pop();
            }
            EdgeHead::Select(sel) => {
                let list = self.run_selector(sel, Obj::Node(scope));
                for (k, e) in list.into_iter().enumerate() {
                    let target = match e.obj {
                        Obj::Edge(x) => Target::Edge(x),
                        Obj::Node(n) => Target::Node(n),
                        o => {
                            self.reopen_template(o, (&d.templates, &d.body), span, Some(true));
                            continue;
                        }
                    };
                    self.with_elem(&e, k, |b| {
                        if let Target::Edge(x) = target {
                            b.apply_edge_templates(&d.templates, x);
                        }
                        b.items(&d.body, target);
                    });
                }
            }
            EdgeHead::On(name, m) => {
                for (id, ki, idx) in self.edge_ids(name.as_ref()) {
                    let first = self.tree.edges.len();
                    let (nodes, _) = self.pick(m, ki, scope, true);
                    for (k, e) in nodes.into_iter().enumerate() {
                        let Obj::Node(n) = e.obj else { continue };
                        // A self-loop is a from = to edge: the node is both the from-match
                        // (`@@`) and the to-match (`@`), as in a `from ... to ...` body.
                        self.in_id(idx.clone(), ki, |b| {
                            b.with_elem(&e, k, |b| {
                                b.with_elem(&e, k, |b| {
                                    b.make_edge(d, name.as_ref(), id.as_deref(), scope, (n, n), span)
                                })
                            })
                        });
                    }
                    self.name_edges(first);
                }
            }
            EdgeHead::All(name, m) => {
                for (id, ki, idx) in self.edge_ids(name.as_ref()) {
                    let first = self.tree.edges.len();
                    let (nodes, _) = self.pick_nodes(m, ki, scope);
                    if !self.edge_budget(nodes.len().saturating_mul(nodes.len()), span) {
                        break;
                    }
                    let mut k = 0;
                    for (i, f) in nodes.iter().enumerate() {
                        for (j, t) in nodes.iter().enumerate() {
                            if (bidirectional && j < i) || (no_self && f.obj == t.obj) {
                                continue;
                            }
                            let (Obj::Node(a), Obj::Node(z)) = (f.obj, t.obj) else { continue };
                            let mut cx = f.clone();
                            cx.ctx.extend(t.ctx.iter().cloned());
                            self.in_id(idx.clone(), ki, |b| {
                                b.with_elem(&cx, k, |b| {
                                    b.make_edge(d, name.as_ref(), id.as_deref(), scope, (a, z), span);
                                    if bidirectional {
                                        *b.multi.last_mut().expect("context pushed") = k + 1;
                                        b.make_edge(d, name.as_ref(), id.as_deref(), scope, (z, a), span);
                                    }
                                })
                            });
                            k += 1 + usize::from(bidirectional);
                        }
                    }
                    self.name_edges(first);
                }
            }
            EdgeHead::FromTo { name, from, to } => {
                for (id, ki, idx) in self.edge_ids(name.as_ref()) {
                    let first = self.tree.edges.len();
                    let (froms, plain_from) = self.pick_nodes(from, ki, scope);
                    let saved = std::mem::replace(&mut self.from_set, froms.clone());
                    let mut made = 0usize;
                    let made = &mut made;
                    for (fi, f) in froms.iter().enumerate() {
                        let Obj::Node(fnode) = f.obj else { continue };
                        let mut within = true;
                        self.in_id(idx.clone(), ki, |b| {
                            b.with_elem(f, fi, |b| {
                                let (tos, plain_to) = b.pick_nodes(to, fi, scope);
                                within = fi > 0 || b.edge_budget(froms.len().saturating_mul(tos.len()), span);
                                if !within {
                                    return;
                                }
                                for t in tos.iter() {
                                    let Obj::Node(tnode) = t.obj else { continue };
                                    let same = b.tree.nodes[fnode].parent == b.tree.nodes[tnode].parent;
                                    if (!(plain_from && plain_to) && !same) || (no_self && fnode == tnode) {
                                        continue;
                                    }
                                    // Multi-values cycle over the edges made, reverse edges
                                    // included (Codyn 2: forward, reverse, next forward, ...).
                                    b.with_elem(t, *made, |b| {
                                        b.make_edge(d, name.as_ref(), id.as_deref(), scope, (fnode, tnode), span);
                                        if bidirectional {
                                            *b.multi.last_mut().expect("context pushed") = *made + 1;
                                            b.make_edge(d, name.as_ref(), id.as_deref(), scope, (tnode, fnode), span);
                                        }
                                    });
                                    *made += 1 + usize::from(bidirectional);
                                }
                            })
                        });
                        if !within {
                            break;
                        }
                    }
                    self.from_set = saved;
                    self.name_edges(first);
                }
            }
            EdgeHead::Named(Some(name)) if self.reopen_edges(d, name, scope) => {}
            // Codyn makes an unattached edge: no node reads or is acted on by it, so nothing
            // it holds reaches the simulation (W211).
            EdgeHead::Named(Some(_)) => {
                let mut d = Diagnostic::error("W211", "this edge has no ends: it acts on nothing", span)
                    .label("no `from ... to ...` and no edge of this id to reopen")
                    .hint("an unattached edge changes nothing (as in Codyn); write `edge from \"a\" to \"b\" { ... }`, `edge on \"a\" { ... }` or `edge self { ... }` to act on nodes");
                d.severity = crate::diagnostic::Severity::Warning;
                crate::model::expand::Scope::warn(self, d);
            }
            EdgeHead::Named(None) => self.errors.push(
                Diagnostic::error("E211", "this edge has no ends", span)
                    .label("missing `from ... to ...`")
                    .hint("write `edge from \"a\" to \"b\" { ... }`, `edge on \"a\" { ... }` or `edge self { ... }`"),
            ),
        }
    }

    /// Gives the edges one statement made (from `first` on) Codyn's ids (codyn-selectors.md
    /// 2): the id (default `edge`) when it names one edge, `id_1`, `id_2`, ... when it names
    /// several (reverse edges included, in the order made); a name already taken in the
    /// scope gets `_1`, `_2`, ... appended.
    fn name_edges(&mut self, first: usize) {
        let mut count: std::collections::HashMap<(usize, String), usize> = Default::default();
        for e in &self.tree.edges[first..] {
            *count.entry((e.scope, e.name.clone())).or_default() += 1;
        }
        let mut seen: std::collections::HashMap<(usize, String), usize> = Default::default();
        for i in first..self.tree.edges.len() {
            let (scope, base) = (self.tree.edges[i].scope, self.tree.edges[i].name.clone());
            let key = (scope, base.clone());
            let want = if count[&key] > 1 {
                let k = seen.entry(key).or_default();
                *k += 1;
                format!("{base}_{k}")
            } else {
                base
            };
            // The suffix tried next for `want` is remembered, so n edges of one id take
            // linear time.
            let mut unique = want.clone();
            let next = self.tree.edge_suffix.entry((scope, want.clone())).or_insert(1);
            let mut k = *next;
            while self.tree.edge_names.contains(&(scope, unique.clone())) || self.tree.child(scope, &unique).is_some() {
                unique = format!("{want}_{k}");
                k += 1;
            }
            self.tree.edge_suffix.insert((scope, want), k);
            self.tree.edge_names.insert((scope, unique.clone()));
            self.tree.edges[i].name = unique;
        }
    }

    /// Whether `n` edges (a statement's from × to) fit the `edges` budget; E283 when not.
    fn edge_budget(&mut self, n: usize, span: Span) -> bool {
        let limit = self.limits.edges;
        if n as u64 <= limit {
            return true;
        }
        let what = "edges of this statement (from × to)";
        self.errors.push(super::limits::exceeded("edges", what, n as u64, limit, span));
        false
    }

    /// A generated edge id (`edge "d{1:3}" on "s"`) gives one edge per id, each with its own
    /// index into a `from [a, b]` list; a single id is expanded per edge, in its context.
    /// The id's expansion, when known up front, is the context `@@@` reads in the edge body
    /// (under the from and to matches, Codyn 2).
    fn edge_ids(&mut self, name: Option<&Text>) -> Vec<(Option<String>, usize, Option<Expansion>)> {
        let Some(n) = name else { return vec![(None, 0, None)] };
        match self.expand(n) {
            Some(v) if v.len() > 1 => {
                v.into_iter().enumerate().map(|(k, e)| (Some(e.text.clone()), k, Some(e))).collect()
            }
            Some(mut v) if v.len() == 1 && !n.raw.contains('@') => vec![(None, 0, Some(v.remove(0)))],
            _ => vec![(None, 0, None)],
        }
    }

    /// Runs `f` with an edge id's expansion pushed, when there is one.
    fn in_id<R>(&mut self, x: Option<Expansion>, k: usize, f: impl FnOnce(&mut Self) -> R) -> R {
        match x {
            Some(e) => self.with_context(e, k, f),
            None => f(self),
        }
    }

    fn make_edge(
        &mut self,
        d: &EdgeDecl,
        name: Option<&Text>,
        id: Option<&str>,
        scope: usize,
        (from, to): (usize, usize),
        span: Span,
    ) {
        let named = match id {
            Some(i) => Some(i.to_string()),
            None => name.and_then(|n| self.expand(n)).and_then(|mut v| (!v.is_empty()).then(|| v.remove(0).text)),
        };
        // Named for good by `name_edges` when the statement is done (Codyn's ids).
        let id = self.tree.edges.len();
        self.tree.edges.push(super::tree::TEdge {
            name: named.unwrap_or_else(|| "edge".to_string()),
            scope,
            from,
            to,
            vars: Default::default(),
            actions: vec![],
            templates: vec![],
            direct: vec![],
            span,
        });
        self.tree.nodes[scope].objs.push(Obj::Edge(id));
        let states = self.header_states(d);
        self.edge_states.push(states);
        self.apply_edge_templates(&d.templates, id);
        self.items(&d.body, Target::Edge(id));
        self.edge_states.pop();
    }

    /// `layout { ... }`: its items, defines and includes in a scope of their own.
    pub(super) fn layout(&mut self, items: &[Item], t: Target) {
        self.frames.push(Vec::new());
        for it in items {
            self.item(it, t);
        }
        self.frames.pop();
    }

    /// `layout [SEL] at X, Y [of SEL]`: positions (truncated to integers, as Codyn) for display
    /// only. A layout never fails a load: a value that does not expand places nothing.
    pub(super) fn layout_at(&mut self, l: &LayoutItem, t: Target) {
        let errors = self.errors.len();
        let this = obj_of(t);
        let targets = match &l.sel {
            Some(s) => self.run_selector(s, this),
            None => vec![Elem::bare(this)],
        };
        let base = match &l.of {
            Some(s) => {
                let of = self.run_selector(s, this);
                let pos: Vec<(i64, i64)> = of
                    .iter()
                    .filter_map(|e| match e.obj {
                        Obj::Node(n) => self.tree.nodes[n].layout,
                        _ => None,
                    })
                    .collect();
                let n = pos.len().max(1) as i64;
                (pos.iter().map(|p| p.0).sum::<i64>() / n, pos.iter().map(|p| p.1).sum::<i64>() / n)
            }
            None => (0, 0),
        };
        for (k, e) in targets.iter().enumerate() {
            let Obj::Node(n) = e.obj else { continue };
            let num = |b: &mut Self, v: &Value| {
                let t = v.pick(k).clone();
                b.with_elem(e, k, |b| b.expand(&t)).and_then(|mut v| v.pop()).map_or(0.0, |x| strtod(&x.text))
            };
            let (x, y) = (num(self, &l.x), num(self, &l.y));
            let (x, y) = if l.polar { (x * libm::cos(y), x * libm::sin(y)) } else { (x, y) };
            self.tree.nodes[n].layout = Some((base.0 + x as i64, base.1 + y as i64));
        }
        self.errors.truncate(errors);
    }
}

fn elem(n: usize, x: Expansion) -> Elem {
    Elem { obj: Obj::Node(n), ctx: vec![x], defs: Vec::new() }
}

/// The number at the start of a text (C's strtod: 0 when there is none).
fn strtod(s: &str) -> f64 {
    let s = s.trim_start();
    let mut end = 0;
    for i in (1..=s.len()).rev() {
        if s.is_char_boundary(i) && s[..i].parse::<f64>().is_ok() {
            end = i;
            break;
        }
    }
    s[..end].parse().unwrap_or(0.0)
}
