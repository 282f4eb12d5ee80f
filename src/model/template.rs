//! Templates: registration, lookup by dotted name, and replay with Codyn's override order.
//!
//! Owns: the template namespace (`templates { node "osc" {...} edge "coupling" {...} }`, nested
//! template nodes reachable as `a.b`), inheritance (a template applies its own templates before
//! its body), the override order of an instance (templates left to right, then the instance
//! body: later definitions replace earlier ones, flags are kept), template cycle detection,
//! each declared part's context ([`TemplateCtx`]: Codyn expands a template once, where it is
//! declared, so its body is replayed with that context, not the instance's), templates as
//! selectable objects (`Obj::Template`: children, names, reopening through a selector) and
//! the note that a template was edited after it was applied (`Builder::rebuild`).

use super::build::{Builder, TemplateCtx, TemplateDef};
use super::expand::Expansion;
use super::tree::{Obj, Target};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::source::Span;
use crate::syntax::ast::*;
use std::rc::Rc;

/// Deepest template inheritance accepted.
pub const MAX_TEMPLATE_DEPTH: usize = 64;

impl Builder<'_> {
    /// Registers the nodes and edges of a `templates {}` block under `prefix`.
    pub(super) fn register_templates(&mut self, items: &[Item], prefix: &str) {
        for item in items {
            match &item.kind {
                ItemKind::Node(d) => {
                    let Some(names) = self.expand(&d.name) else { continue };
                    let defines = self.visible_defines();
                    for (k, e) in names.into_iter().enumerate() {
                        let full = if prefix.is_empty() { e.text.clone() } else { format!("{prefix}.{}", e.text) };
                        let ctx = self.declaration(&defines, e.clone(), k);
                        self.register(full.clone(), TemplateDef::Node(d.clone(), item.doc.clone()), item.span, ctx);
                        self.check_bases(&full, &d.templates, false);
                        let nested: Vec<Item> =
                            d.body.iter().filter(|i| matches!(i.kind, ItemKind::Node(_))).cloned().collect();
                        self.register_templates(&nested, &full);
                    }
                }
                ItemKind::Edge(d) => {
                    let name = match &d.head {
                        EdgeHead::Named(Some(n)) | EdgeHead::FromTo { name: Some(n), .. } => n.clone(),
                        _ => {
                            self.errors.push(Diagnostic::error("E233", "a template edge needs a name", item.span)
                                .label("unnamed template edge")
                                .hint("write `edge \"coupling\" { ... }` and use it as `edge from \"a\" to \"b\" : \"coupling\" {}`"));
                            continue;
                        }
                    };
                    let Some(names) = self.expand(&name) else { continue };
                    let defines = self.visible_defines();
                    for (k, e) in names.into_iter().enumerate() {
                        let full = if prefix.is_empty() { e.text.clone() } else { format!("{prefix}.{}", e.text) };
                        let ctx = self.declaration(&defines, e, k);
                        self.register(full.clone(), TemplateDef::Edge(d.clone()), item.span, ctx);
                        self.check_bases(&full, &d.templates, true);
                    }
                }
                ItemKind::Templates(inner) => self.register_templates(inner, prefix),
                ItemKind::Import { path, name } => self.import_templates(path, name, prefix),
                // An included file is parsed with the grammar of the templates block: its
                // nodes and edges become templates.
                ItemKind::Include { path, once } => self.include_templates(path, *once, prefix),
                ItemKind::Defines(defs) => defs.iter().for_each(|d| self.define_item(d, Target::Node(0))),
                ItemKind::Layout(_)
                | ItemKind::LayoutAt(_)
                | ItemKind::Apply { .. }
                | ItemKind::Ignored
                | ItemKind::Doc => {}
                _ => {
                    self.errors.push(
                        Diagnostic::error(
                            "E234",
                            "only nodes, edges, imports, includes and defines can be declared inside `templates {}`",
                            item.span,
                        )
                        .label("not a template")
                        .hint("variables, `set`, interfaces, functions and events go inside a template node: `templates { node \"t\" { x = 1 } }`"),
                    );
                }
            }
        }
    }

    /// Registers a template; a second `node "t"` (or `edge "t"`) reopens it, as a header
    /// reopens an existing object in Codyn (2): its templates and body are added after the
    /// first ones. A node and an edge of the same name are E230 (Codyn: "Cannot extend type").
    fn register(&mut self, name: String, def: TemplateDef, span: Span, ctx: Rc<TemplateCtx>) {
        if self.frozen {
            return;
        }
        self.rebuild |= self.used_templates.contains(&name);
        let Some((old, first)) = self.templates.get_mut(&name) else {
            self.template_names.push(name.clone());
            self.template_ctx.insert(name.clone(), vec![(0, ctx)]);
            self.templates.insert(name, (def, span));
            return;
        };
        let parts = self.template_ctx.entry(name.clone()).or_default();
        match (old, def) {
            (TemplateDef::Node(a, doc), TemplateDef::Node(b, more)) => {
                parts.push((a.body.len(), ctx));
                a.templates.extend(b.templates);
                a.body.extend(b.body);
                doc.extend(more);
            }
            (TemplateDef::Edge(a), TemplateDef::Edge(b)) => {
                parts.push((a.body.len(), ctx));
                a.templates.extend(b.templates);
                a.body.extend(b.body);
            }
            (old, _) => {
                let (is, new) = match old {
                    TemplateDef::Node(..) => ("a node", "an edge"),
                    TemplateDef::Edge(_) => ("an edge", "a node"),
                };
                let first = *first;
                self.errors.push(
                    Diagnostic::error(
                        "E230",
                        format!("template `{name}` is {is} template and cannot be reopened as {new}"),
                        span,
                    )
                    .label("reopened as another kind")
                    .with_label(first, "first defined here")
                    .hint("give one of them another name"),
                );
            }
        }
    }

    /// A header's body for a template that a selector reached (`templates-root`,
    /// `applied-templates`): added to the template as a second `templates { node "t" { } }`
    /// would add it (so instances made before see it too); on the template group, its nodes
    /// and edges become templates. `edges` says which kinds the header keeps (`node`: nodes,
    /// `edge`: edges, `object`: both).
    pub(super) fn reopen_template(&mut self, o: Obj, head: (&[TemplateRef], &[Item]), span: Span, edges: Option<bool>) {
        let (templates, body) = (head.0.to_vec(), head.1.to_vec());
        let name = match o {
            // The group is a node: what is not a template there (a variable) changes nothing.
            Obj::TemplateGroup if edges != Some(true) => {
                let kept: Vec<Item> = body.into_iter().filter(|i| !is_node_content(&i.kind)).collect();
                return self.register_templates(&kept, "");
            }
            Obj::Template(i) => self.template_names[i].clone(),
            _ => return,
        };
        match self.templates.get(&name) {
            Some((TemplateDef::Node(..), _)) if edges != Some(true) => {}
            Some((TemplateDef::Edge(d), _)) if edges != Some(false) => {
                let head = d.head.clone();
                let def = TemplateDef::Edge(EdgeDecl { attrs: Vec::new(), head, state: None, templates, body });
                let defines = self.visible_defines();
                let me = Expansion {
                    text: last_part(&name).to_string(),
                    groups: vec![last_part(&name).to_string()],
                    verbatim: true,
                    index: vec![0],
                };
                let ctx = self.declaration(&defines, me, 0);
                return self.register(name, def, span, ctx);
            }
            _ => return,
        }
        // A nested template is also a child node of its template's body: the edit goes in
        // as `node "child" { ... }` inside every enclosing template, so instances of the
        // outer one get it too.
        let node = |name: &str, templates, body| Item {
            kind: ItemKind::Node(NodeDecl { name: literal(name, span), sel: None, templates, body }),
            span,
            doc: Vec::new(),
        };
        let (mut full, mut item) = (name.clone(), node(last_part(&name), templates, body));
        while let Some((outer, _)) = full.rsplit_once('.') {
            if !matches!(self.templates.get(outer), Some((TemplateDef::Node(..), _))) {
                break;
            }
            item = node(last_part(outer), Vec::new(), vec![item]);
            full = outer.to_string();
        }
        let prefix = full.rsplit_once('.').map_or("", |(p, _)| p).to_string();
        self.register_templates(&[item], &prefix);
    }

    /// A template's own templates must exist where it is declared (Codyn applies them there):
    /// one declared later is E231, as in Codyn ("Could not find template").
    fn check_bases(&mut self, name: &str, list: &[TemplateRef], want_edge: bool) {
        if self.frozen || list.is_empty() {
            return;
        }
        self.template_stack.push(name.to_string());
        for parts in list.iter().flat_map(|r| r.0.iter()) {
            self.lookup(parts, want_edge);
        }
        self.template_stack.pop();
    }

    /// Every define visible now, oldest first (a template declaration's defines).
    fn visible_defines(&self) -> Rc<Vec<(String, String)>> {
        let mut v: Vec<(String, String)> = self.template_defines.iter().flat_map(|d| d.iter().cloned()).collect();
        v.extend(self.frames.iter().flatten().cloned());
        Rc::new(v)
    }

    /// The context of a template declared now under the name expansion `me` (k-th of its
    /// declaration's names).
    fn declaration(&mut self, defines: &Rc<Vec<(String, String)>>, me: Expansion, k: usize) -> Rc<TemplateCtx> {
        let mut groups = self.groups.clone();
        groups.push(me);
        self.template_parts += 1;
        Rc::new(TemplateCtx { groups, defines: Rc::clone(defines), index: k, id: self.template_parts })
    }

    /// Replays template `name`'s body into `t`, each declared part in its declaration's
    /// context (Codyn expands a template once, where it is declared).
    fn template_items(&mut self, name: &str, body: &[Item], t: Target) {
        let parts = self.template_ctx.get(name).cloned().unwrap_or_default();
        if parts.is_empty() {
            return self.items(body, t);
        }
        for (i, (start, ctx)) in parts.iter().enumerate() {
            let end = parts.get(i + 1).map_or(body.len(), |p| p.0).min(body.len());
            let (groups, frames) =
                (std::mem::replace(&mut self.groups, ctx.groups.clone()), std::mem::take(&mut self.frames));
            let defines = self.template_defines.replace(Rc::clone(&ctx.defines));
            let part = self.template_part.replace((ctx.id, Default::default()));
            self.frames.push(Vec::new());
            self.multi.push(ctx.index);
            self.items(&body[(*start).min(end)..end], t);
            self.multi.pop();
            (self.groups, self.frames, self.template_defines, self.template_part) = (groups, frames, defines, part);
        }
    }

    /// Whether template `i` is an edge template.
    pub(super) fn template_is_edge(&self, i: usize) -> bool {
        matches!(self.templates.get(&self.template_names[i]), Some((TemplateDef::Edge(_), _)))
    }

    /// The templates directly inside `prefix` (the group: ""), in registration order.
    pub(super) fn template_children(&self, prefix: &str) -> Vec<Obj> {
        let inside = |n: &str| n.rsplit_once('.').map_or("", |(p, _)| p) == prefix;
        self.template_names.iter().enumerate().filter(|(_, n)| inside(n)).map(|(i, _)| Obj::Template(i)).collect()
    }

    fn template_name(&mut self, parts: &[Text]) -> Option<String> {
        let mut out = Vec::new();
        for p in parts {
            let mut e = self.expand(p)?;
            out.push(e.remove(0).text);
        }
        Some(out.join("."))
    }

    fn lookup(&mut self, parts: &[Text], want_edge: bool) -> Option<(String, TemplateDef)> {
        let written = self.template_name(parts)?;
        let span = parts[0].span.to(parts[parts.len() - 1].span);
        // Codyn 5: looked up in the container being filled first, then outwards to the
        // template group, so `node "b" : "a"` inside an imported `lib` finds `lib.a`.
        let name = self
            .lookup_prefixes()
            .into_iter()
            .map(|p| format!("{p}.{written}"))
            .find(|n| self.templates.contains_key(n))
            .unwrap_or(written);
        match self.templates.get(&name) {
            Some((def @ TemplateDef::Node(..), _)) if !want_edge => return Some((name, def.clone())),
            Some((def @ TemplateDef::Edge(_), _)) if want_edge => return Some((name, def.clone())),
            Some(_) => {
                let (is, want) = if want_edge { ("a node", "an edge") } else { ("an edge", "a node") };
                self.errors.push(
                    Diagnostic::error(
                        "E231",
                        format!("template `{name}` is {is} template, used where {want} template is needed"),
                        span,
                    )
                    .label("wrong kind of template"),
                );
                return None;
            }
            None => {}
        }
        let templates = &self.templates;
        self.errors.push_new("E231", format!("unknown template `{name}`"), span, |message| {
            let mut d = Diagnostic::error("E231", message, span).label("no such template");
            d.hint = did_you_mean(&name, templates.keys().map(|s| s.as_str()))
                .or(Some("templates are declared in a `templates { ... }` block before use".into()));
            d
        });
        None
    }

    /// The containers a template name is looked up in before the template group, innermost
    /// first: those of the template being applied, else of the import being replayed.
    fn lookup_prefixes(&self) -> Vec<String> {
        let within = match self.template_stack.last() {
            Some(t) => t.rsplit_once('.').map(|(p, _)| p.to_string()),
            None => self.template_prefix.last().cloned(),
        };
        let mut out = Vec::new();
        let mut p = within;
        while let Some(q) = p {
            p = q.rsplit_once('.').map(|(a, _)| a.to_string());
            out.push(q);
        }
        out
    }

    fn enter(&mut self, name: &str, parts: &[Text]) -> bool {
        let span = parts[0].span;
        if self.template_stack.iter().any(|n| n == name) {
            let chain = format!("{} -> {name}", self.template_stack.join(" -> "));
            self.errors.push(
                Diagnostic::error("E232", format!("template cycle: `{name}` inherits from itself"), span)
                    .label("cycle closes here")
                    .note(format!("inheritance chain: {chain}")),
            );
            return false;
        }
        if self.template_stack.len() >= MAX_TEMPLATE_DEPTH {
            self.errors.push(
                Diagnostic::error("E232", format!("templates nested deeper than {MAX_TEMPLATE_DEPTH}"), span)
                    .label("too deep"),
            );
            return false;
        }
        self.template_stack.push(name.to_string());
        if !self.used_templates.contains(name) {
            self.used_templates.insert(name.to_string());
        }
        true
    }

    /// Applies node templates, left to right, to a node.
    pub(super) fn apply_templates(&mut self, list: &[TemplateRef], t: Target) {
        self.apply_node_list(list, t, true);
    }

    /// A template already applied is skipped: one of the node's own (`direct`), or one of the
    /// same inheritance list (`"t2" : "t1", "t1"` applies t1 once). A template inherited by
    /// an earlier one is applied again, so `"d" : "t2", "t1"` with `"t2" : "t1"` ends with
    /// t1's values, as in Codyn (5), where a template is an object already holding its own
    /// templates' values.
    fn apply_node_list(&mut self, list: &[TemplateRef], t: Target, direct: bool) {
        let mut here: Vec<String> = Vec::new();
        let index = self.multi.last().copied().unwrap_or(0);
        for r in list {
            let parts = r.pick(index);
            let Some((name, TemplateDef::Node(decl, doc))) = self.lookup(parts, false) else { continue };
            if !self.instance_budget(parts) {
                return;
            }
            if !self.enter(&name, parts) {
                continue;
            }
            if let Target::Node(n) = t {
                let node = &mut self.tree.nodes[n];
                let seen = if direct { &mut node.direct } else { &mut here };
                if seen.contains(&name) {
                    self.template_stack.pop();
                    continue;
                }
                seen.push(name.clone());
            }
            let mut scoped = false;
            if let Target::Node(n) = t {
                let node = &mut self.tree.nodes[n];
                if !node.templates.contains(&name) {
                    node.doc.extend(doc);
                    node.templates.push(name.clone());
                }
                // Codyn runs a template's selectors in the template node itself: what the
                // instance held before does not count as the template's children.
                if self.template_stack.len() == 1 {
                    let before = self.children_of(super::tree::Obj::Node(n)).into_iter().collect();
                    self.template_scope.push((n, before));
                    scoped = true;
                    self.applications += 1;
                    self.application = Some(self.applications);
                }
            }
            self.apply_node_list(&decl.templates, t, false);
            self.template_items(&name, &decl.body, t);
            if scoped {
                self.template_scope.pop();
                self.application = None;
            }
            self.template_stack.pop();
        }
    }

    /// Counts one template application against the `instances` budget; E284 (once) when
    /// over.
    fn instance_budget(&mut self, parts: &[Text]) -> bool {
        self.instances += 1;
        let limit = self.limits.instances;
        if self.instances <= limit {
            return true;
        }
        if self.instances == limit + 1 {
            let span = parts.first().map_or(crate::source::Span::DUMMY, |p| p.span);
            let what = "template instances";
            self.errors.push(super::limits::exceeded("instances", what, self.instances, limit, span));
        }
        false
    }

    /// Applies edge templates, left to right, to an edge (the same rule as for nodes).
    pub(super) fn apply_edge_templates(&mut self, list: &[TemplateRef], edge: usize) {
        self.apply_edge_list(list, edge, true);
    }

    fn apply_edge_list(&mut self, list: &[TemplateRef], edge: usize, direct: bool) {
        let mut here: Vec<String> = Vec::new();
        let index = self.multi.last().copied().unwrap_or(0);
        for r in list {
            let parts = r.pick(index);
            let Some((name, TemplateDef::Edge(decl))) = self.lookup(parts, true) else { continue };
            if !self.instance_budget(parts) {
                return;
            }
            if !self.enter(&name, parts) {
                continue;
            }
            let e = &mut self.tree.edges[edge];
            let seen = if direct { &mut e.direct } else { &mut here };
            if seen.contains(&name) {
                self.template_stack.pop();
                continue;
            }
            seen.push(name.clone());
            if !e.templates.contains(&name) {
                e.templates.push(name.clone());
            }
            self.apply_edge_list(&decl.templates, edge, false);
            self.template_items(&name, &decl.body, Target::Edge(edge));
            self.template_stack.pop();
        }
    }
}

/// Statements that only a node body holds (they are E234 at the top of `templates {}`).
fn is_node_content(k: &ItemKind) -> bool {
    !matches!(
        k,
        ItemKind::Node(_)
            | ItemKind::Edge(_)
            | ItemKind::Templates(_)
            | ItemKind::Import { .. }
            | ItemKind::Include { .. }
            | ItemKind::Defines(_)
            | ItemKind::Layout(_)
            | ItemKind::LayoutAt(_)
            | ItemKind::Apply { .. }
            | ItemKind::Ignored
            | ItemKind::Doc
    )
}

/// The last part of a dotted template name.
pub(super) fn last_part(name: &str) -> &str {
    name.rsplit_once('.').map_or(name, |(_, last)| last)
}

/// A quoted name that expands to exactly `name`.
fn literal(name: &str, span: Span) -> Text {
    let mut raw = String::with_capacity(name.len());
    for c in name.chars() {
        if matches!(c, '"' | '@' | '$' | '\\' | '|' | '{' | '}') {
            raw.push('\\');
        }
        raw.push(c);
    }
    Text { raw, quoted: true, span }
}
