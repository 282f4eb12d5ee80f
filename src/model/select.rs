//! The selector engine (codyn-selectors.md 1): a selector's steps run over a list of objects of
//! the tree being built, each carrying its expansion context.
//!
//! Owns: the selection element ([`Elem`]: an object, its expansion stack and `<name>:`
//! captures), the implicit-children rule of top-level selectors, children and names of every
//! object kind, name steps (expanded per element, input order kept), regex steps (anchored;
//! `@0` indexed by result position, each group by first appearance of its distinct strings),
//! and running a body in an element's context. The pseudo-selectors are in `pseudo.rs`.

use super::build::Builder;
use super::expand::Expansion;
use super::tree::{Obj, Target};
use crate::syntax::ast::{SelArg, SelStep, Selector, StepKind, Text};

/// One selected object with its expansion context.
#[derive(Clone, Debug)]
pub(crate) struct Elem {
    /// The object.
    pub obj: Obj,
    /// Its expansions, oldest first (the newest is `@1`, the one before `@@1`).
    pub ctx: Vec<Expansion>,
    /// Defines stored by `<name>:` captures.
    pub defs: Vec<(String, String)>,
}

impl Elem {
    /// An element without context.
    pub fn bare(obj: Obj) -> Elem {
        Elem { obj, ctx: Vec::new(), defs: Vec::new() }
    }

    /// The element with one more expansion.
    pub fn pushed(&self, items: Vec<String>, index: Vec<usize>) -> Elem {
        let mut e = self.clone();
        let text = items.first().cloned().unwrap_or_default();
        e.ctx.push(Expansion { text, groups: items, verbatim: false, index });
        e
    }
}

impl Builder<'_> {
    /// Runs a top-level selector in `this`: its input is `this`'s children.
    pub(crate) fn run_selector(&mut self, sel: &Selector, this: Obj) -> Vec<Elem> {
        let mut children = self.children_of(this);
        if let Some((n, before)) = self.template_scope.last() {
            if this == Obj::Node(*n) {
                children.retain(|o| !before.contains(o));
            }
        }
        let input = children.into_iter().map(Elem::bare).collect();
        self.run_steps(&sel.steps, input, this)
    }

    /// Runs a pseudo-selector argument: it starts on the element itself.
    pub(super) fn run_arg(&mut self, sel: &Selector, start: &Elem, this: Obj) -> Vec<Elem> {
        self.run_steps(&sel.steps, vec![start.clone()], this)
    }

    pub(super) fn run_steps(&mut self, steps: &[SelStep], mut list: Vec<Elem>, this: Obj) -> Vec<Elem> {
        for step in steps {
            list = match &step.kind {
                StepKind::Name(t) => self.name_step(t, list),
                StepKind::Regex(t) => self.regex_step(t, list),
                StepKind::Pseudo(name, args) => self.pseudo(name, args, list, this, step.span),
            };
            if let Some(name) = &step.capture {
                for e in &mut list {
                    if let Some(x) = e.ctx.last() {
                        e.defs.push((name.clone(), x.text.clone()));
                        for (k, g) in x.groups.iter().enumerate() {
                            e.defs.push((format!("{name}[{k}]"), g.clone()));
                        }
                    }
                }
            }
        }
        list
    }

    /// Expands a text in an element's context (its expansions and captures on top of the
    /// builder's).
    pub(super) fn expand_in(&mut self, t: &Text, e: &Elem) -> Vec<Expansion> {
        self.with_elem(e, 0, |b| b.expand(t)).unwrap_or_default()
    }

    /// Runs `f` with an element's expansions and captures visible (`@1`, `@name`).
    pub(crate) fn with_elem<R>(&mut self, e: &Elem, index: usize, f: impl FnOnce(&mut Self) -> R) -> R {
        let depth = self.groups.len();
        self.groups.extend(e.ctx.iter().cloned());
        self.frames.push(e.defs.clone());
        self.multi.push(index);
        let r = f(self);
        self.multi.pop();
        self.frames.pop();
        self.groups.truncate(depth);
        r
    }

    fn name_step(&mut self, t: &Text, list: Vec<Elem>) -> Vec<Elem> {
        let mut out = Vec::new();
        for e in list {
            let name = self.obj_name(e.obj);
            let exps = self.expand_in(t, &e);
            if let Some(x) = exps.into_iter().find(|x| x.text == name) {
                let mut k = e.clone();
                k.ctx.push(x);
                out.push(k);
            }
        }
        out
    }

    fn regex_step(&mut self, t: &Text, list: Vec<Elem>) -> Vec<Elem> {
        let first = list.first().cloned().unwrap_or_else(|| Elem::bare(Obj::Node(0)));
        let t2 = if t.raw.contains(['@', '$']) {
            let expanded = self.expand_in(t, &first).pop().map(|x| x.text).unwrap_or_else(|| t.raw.clone());
            Text { raw: expanded, ..t.clone() }
        } else {
            t.clone()
        };
        let Some(re) = self.regex(&t2) else { return vec![] };
        let mut seen: Vec<Vec<String>> = Vec::new();
        let mut out = Vec::new();
        for e in list {
            let name = self.obj_name(e.obj);
            let Some(caps) = re.captures(&name) else { continue };
            if name.is_empty() {
                continue;
            }
            let items: Vec<String> =
                caps.iter().map(|m| m.map(|m| m.as_str().to_string()).unwrap_or_default()).collect();
            let mut index = vec![out.len()];
            for (g, item) in items.iter().enumerate().skip(1) {
                if seen.len() < g {
                    seen.resize(g, Vec::new());
                }
                let pos = match seen[g - 1].iter().position(|s| s == item) {
                    Some(p) => p,
                    None => {
                        seen[g - 1].push(item.clone());
                        seen[g - 1].len() - 1
                    }
                };
                index.push(pos);
            }
            out.push(e.pushed(items, index));
        }
        out
    }

    /// Children of an object, in Codyn's order (1.2): a node's child objects in creation
    /// order, its functions and events, then its variables, then its interface entries; an
    /// edge's variables, then its actions.
    pub(crate) fn children_of(&self, o: Obj) -> Vec<Obj> {
        match o {
            Obj::Node(n) => {
                let node = &self.tree.nodes[n];
                let mut v = node.objs.clone();
                v.extend((0..node.functions.len()).map(|k| Obj::Func(n, k)));
                v.extend((0..node.events.len()).map(|k| Obj::Event(n, k)));
                v.extend((0..node.vars.len()).map(|k| Obj::Var(Target::Node(n), k)));
                v.extend((0..node.interfaces.len()).map(|k| Obj::Iface(n, k)));
                v
            }
            Obj::Edge(e) => {
                let edge = &self.tree.edges[e];
                let mut v: Vec<Obj> = (0..edge.vars.len()).map(|k| Obj::Var(Target::Edge(e), k)).collect();
                v.extend((0..edge.actions.len()).map(|k| Obj::Action(Target::Edge(e), k)));
                v
            }
            Obj::TemplateGroup => self.template_children(""),
            Obj::Template(i) => self.template_children(&self.template_names[i]),
            _ => Vec::new(),
        }
    }

    /// The name a name or regex step matches: object id, variable name, action target,
    /// interface name.
    pub(crate) fn obj_name(&self, o: Obj) -> String {
        match o {
            Obj::Node(n) => self.tree.nodes[n].name.clone(),
            Obj::Edge(e) => self.tree.edges[e].name.clone(),
            Obj::Var(t, k) => match t {
                Target::Node(n) => self.tree.nodes[n].vars[k].name.clone(),
                Target::Edge(e) => self.tree.edges[e].vars[k].name.clone(),
            },
            Obj::Action(t, k) => match t {
                Target::Node(n) => self.tree.nodes[n].actions[k].target.clone(),
                Target::Edge(e) => self.tree.edges[e].actions[k].target.clone(),
            },
            Obj::Func(n, k) => self.tree.nodes[n].functions[k].name.clone(),
            Obj::Event(n, k) => event_id(&self.tree.nodes[n].events, k),
            Obj::Iface(n, k) => self.tree.nodes[n].interfaces[k].alias.clone(),
            Obj::TemplateGroup => "templates".to_string(),
            Obj::Template(i) => super::template::last_part(&self.template_names[i]).to_string(),
        }
    }

    /// The parent of an object (the network has none).
    pub(crate) fn parent_of(&self, o: Obj) -> Option<Obj> {
        match o {
            Obj::Node(n) => self.tree.nodes[n].parent.map(Obj::Node),
            Obj::Edge(e) => Some(Obj::Node(self.tree.edges[e].scope)),
            Obj::Var(t, _) | Obj::Action(t, _) => Some(match t {
                Target::Node(n) => Obj::Node(n),
                Target::Edge(e) => Obj::Edge(e),
            }),
            Obj::Func(n, _) | Obj::Event(n, _) | Obj::Iface(n, _) => Some(Obj::Node(n)),
            // The template group hangs off the network (`root` of a template is the network).
            Obj::TemplateGroup => Some(Obj::Node(0)),
            Obj::Template(i) => Some(match self.template_names[i].rsplit_once('.') {
                Some((p, _)) => {
                    self.template_names.iter().position(|n| n == p).map_or(Obj::TemplateGroup, Obj::Template)
                }
                None => Obj::TemplateGroup,
            }),
        }
    }

    /// The text of a pseudo argument written as a name, string or number (`has-flag(out)`,
    /// `subset(odd)`).
    pub(super) fn arg_text(&mut self, a: &SelArg, e: &Elem) -> Option<Vec<String>> {
        match a {
            SelArg::Number(t) => Some(vec![t.raw.clone()]),
            SelArg::Sel(s) => match s.plain_name() {
                Some(t) => Some(self.expand_in(t, e).into_iter().map(|x| x.text).collect()),
                None => match s.steps.as_slice() {
                    [SelStep { kind: StepKind::Pseudo(p, args), .. }] if args.is_empty() => Some(vec![p.clone()]),
                    _ => None,
                },
            },
        }
    }

    /// The selected names as a define value: one name, or a generator of all of them.
    pub(super) fn names_value(&self, list: &[Elem]) -> String {
        let names: Vec<String> = list
            .iter()
            .map(|e| self.obj_name(e.obj).replace('\\', "\\\\").replace(',', "\\,").replace(['{', '}'], ""))
            .collect();
        match names.len() {
            0 => String::new(),
            1 => names[0].clone(),
            _ => format!("{{{}}}", names.join(",")),
        }
    }
}

/// Codyn's id of event `k` of a node (codyn-selectors.md 7): `from_<states>_to_<state>`
/// (`any` for any state or no switch, `terminal` for `terminate`), with `_1`, `_2`, ... for
/// the events of the same id before it.
fn event_id(events: &[super::tree::TEvent], k: usize) -> String {
    let base = |e: &super::tree::TEvent| {
        let from = e.from.as_ref().map_or("any".to_string(), |s| s.join("_"));
        let to = match &e.to {
            None => "any".to_string(),
            Some(None) => "terminal".to_string(),
            Some(Some(s)) => s.clone(),
        };
        format!("from_{from}_to_{to}")
    };
    let me = base(&events[k]);
    match events[..k].iter().filter(|e| base(e) == me).count() {
        0 => me,
        n => format!("{me}_{n}"),
    }
}
