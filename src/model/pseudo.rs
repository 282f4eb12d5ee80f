//! The pseudo-selectors (codyn-selectors.md 1.4), each a map from a list of elements to a new
//! list; per element unless the reference says otherwise, duplicates kept.
//!
//! Owns: `children parent self root first last reverse unique sort name count type nodes edges
//! variables actions functions imports objects templates input(s) output(s) input-name
//! output-name if not has-flag has-template recurse xor reduce subset siblings from-set
//! append-context debug ifstr notstr templates-root applied-templates`. Templates are reached
//! as `Obj::Template` (their nested templates are their children; their variables are
//! statements, not objects). An unknown pseudo-selector cannot be written (it is a name), so it
//! never gets here.

use super::build::Builder;
use super::select::Elem;
use super::tree::{Obj, Target};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::syntax::ast::{SelArg, Selector};

impl Builder<'_> {
    pub(super) fn pseudo(&mut self, name: &str, args: &[SelArg], list: Vec<Elem>, this: Obj, span: Span) -> Vec<Elem> {
        let sels: Vec<&Selector> = args
            .iter()
            .filter_map(|a| match a {
                SelArg::Sel(s) => Some(s),
                SelArg::Number(_) => None,
            })
            .collect();
        match name {
            "children" => list
                .iter()
                .flat_map(|e| self.children_of(e.obj).into_iter().map(|c| Elem { obj: c, ..e.clone() }))
                .collect(),
            "parent" => {
                list.iter().filter_map(|e| self.parent_of(e.obj).map(|p| Elem { obj: p, ..e.clone() })).collect()
            }
            "self" if list.is_empty() => vec![Elem::bare(this)],
            "self" => list.iter().map(|e| Elem { obj: this, ..e.clone() }).collect(),
            "root" => vec![match list.first() {
                Some(e) => Elem { obj: Obj::Node(0), ..e.clone() },
                None => Elem::bare(Obj::Node(0)),
            }],
            "first" => list.into_iter().take(1).collect(),
            "last" => list.into_iter().last().into_iter().collect(),
            "reverse" => list.into_iter().rev().collect(),
            "debug" => list,
            "unique" => {
                let mut seen = std::collections::BTreeSet::new();
                list.into_iter().filter(|e| seen.insert(e.obj)).collect()
            }
            "sort" => {
                let mut v = list;
                v.sort_by_key(|e| e.ctx.last().map_or(usize::MAX, |x| x.index.first().copied().unwrap_or(0)));
                v
            }
            "name" => list.iter().map(|e| e.pushed(vec![self.obj_name(e.obj)], vec![0])).collect(),
            "count" if args.is_empty() => {
                let n = list.len().to_string();
                list.iter().map(|e| e.pushed(vec![n.clone()], vec![0])).collect()
            }
            "count" => {
                let mut out = Vec::new();
                for e in &list {
                    for a in args {
                        let k = match (a, self.arg_text(a, e)) {
                            (SelArg::Sel(s), _) if s.plain_name().is_none() => self.run_arg(s, e, this).len(),
                            (_, Some(v)) => v.len(),
                            _ => 0,
                        };
                        out.push(e.pushed(vec![k.to_string()], vec![0]));
                    }
                }
                out
            }
            "type" => {
                let names: Vec<&str> = list.iter().map(|e| self.type_name(e.obj)).collect();
                let mut order: Vec<&str> = Vec::new();
                let mut out = Vec::new();
                for (e, t) in list.iter().zip(&names) {
                    if !order.contains(t) {
                        order.push(t);
                    }
                    let count = names.iter().filter(|n| *n == t).count();
                    let idx = order.iter().position(|o| o == t).unwrap_or(0);
                    out.push(e.pushed(vec![t.to_string(), count.to_string()], vec![idx, idx]));
                }
                out
            }
            "nodes" => keep(list, |o| match o {
                Obj::Node(n) => n != 0 && !self.tree.nodes[n].import,
                Obj::Template(i) => !self.template_is_edge(i),
                _ => false,
            }),
            "imports" => keep(list, |o| matches!(o, Obj::Node(n) if self.tree.nodes[n].import)),
            "edges" => {
                keep(list, |o| matches!(o, Obj::Edge(_)) || matches!(o, Obj::Template(i) if self.template_is_edge(i)))
            }
            "variables" => keep(list, |o| matches!(o, Obj::Var(..))),
            "actions" => keep(list, |o| matches!(o, Obj::Action(..))),
            "functions" => keep(list, |o| matches!(o, Obj::Func(..))),
            "objects" => keep(list, |o| {
                matches!(o, Obj::Node(_) | Obj::Edge(_) | Obj::Func(..) | Obj::Event(..) | Obj::Template(_))
                    || o == Obj::TemplateGroup
            }),
            "templates" => keep(list, |o| matches!(o, Obj::Template(_))),
            "templates-root" => vec![Elem::bare(Obj::TemplateGroup)],
            "applied-templates" => self.applied_templates(list),
            // Broken in Codyn: parsed with selector arguments, evaluated as strings (empty).
            "ifstr" | "notstr" => Vec::new(),
            "input" | "output" => list
                .iter()
                .filter_map(|e| match e.obj {
                    Obj::Edge(x) => {
                        let ed = &self.tree.edges[x];
                        Some(Elem { obj: Obj::Node(if name == "input" { ed.from } else { ed.to }), ..e.clone() })
                    }
                    _ => None,
                })
                .collect(),
            "inputs" | "outputs" => {
                let mut out = Vec::new();
                for e in &list {
                    if let Obj::Node(n) = e.obj {
                        for (k, ed) in self.tree.edges.iter().enumerate() {
                            if (name == "inputs" && ed.to == n) || (name == "outputs" && ed.from == n) {
                                out.push(Elem { obj: Obj::Edge(k), ..e.clone() });
                            }
                        }
                    }
                }
                out
            }
            "input-name" | "output-name" => list
                .iter()
                .filter_map(|e| match e.obj {
                    Obj::Edge(x) => {
                        let ed = &self.tree.edges[x];
                        let node = if name == "input-name" { ed.from } else { ed.to };
                        Some(e.pushed(vec![self.tree.nodes[node].name.clone()], vec![0]))
                    }
                    _ => None,
                })
                .collect(),
            "if" => {
                let mut out = Vec::new();
                for e in &list {
                    if let Some(first) = sels.iter().find_map(|s| self.run_arg(s, e, this).into_iter().next()) {
                        out.push(Elem { obj: e.obj, ..first });
                    }
                }
                out
            }
            "not" => {
                let mut out = Vec::new();
                for e in list {
                    if sels.iter().any(|s| self.run_arg(s, &e, this).is_empty()) {
                        out.push(e);
                    }
                }
                out
            }
            "has-flag" => {
                let mut out = Vec::new();
                for e in list {
                    let Some(flags) = self.var_flags(e.obj) else { continue };
                    let ok = args.iter().all(|a| {
                        let words = self.arg_text(a, &e).unwrap_or_default();
                        words.iter().flat_map(|w| w.split([',', '|', ' '])).any(|w| flags.contains(&w.trim()))
                    });
                    if ok {
                        out.push(e);
                    }
                }
                out
            }
            "has-template" => {
                let mut out = Vec::new();
                for e in list {
                    let applied = match e.obj {
                        Obj::Node(n) => self.tree.nodes[n].templates.clone(),
                        Obj::Edge(x) => self.tree.edges[x].templates.clone(),
                        _ => Vec::new(),
                    };
                    let want: Vec<String> =
                        args.iter().flat_map(|a| self.arg_text(a, &e).unwrap_or_default()).collect();
                    if applied.iter().any(|t| want.iter().any(|w| t == w || t.ends_with(&format!(".{w}")))) {
                        out.push(e);
                    }
                }
                out
            }
            "recurse" => {
                let mut out = Vec::new();
                let mut seen = std::collections::BTreeSet::new();
                for e in list {
                    let mut stack = vec![e];
                    while let Some(x) = stack.pop() {
                        if !seen.insert(x.obj) {
                            continue;
                        }
                        let mut next: Vec<Elem> = sels.iter().flat_map(|s| self.run_arg(s, &x, this)).collect();
                        next.reverse();
                        out.push(x);
                        stack.extend(next);
                    }
                }
                out
            }
            "xor" => {
                let mut acc: Option<Vec<Elem>> = None;
                for s in &sels {
                    let r = self.run_steps_on(s, list.clone(), this);
                    acc = Some(match acc {
                        None => r,
                        Some(a) => {
                            let left: Vec<Elem> =
                                a.iter().filter(|x| !r.iter().any(|y| y.obj == x.obj)).cloned().collect();
                            let right = r.iter().filter(|y| !a.iter().any(|x| x.obj == y.obj)).cloned();
                            left.into_iter().chain(right).collect()
                        }
                    });
                }
                acc.unwrap_or_default()
            }
            "reduce" => self.reduce(args, list, this),
            "subset" => {
                let (b, max, step) = self.positions(args, list.first(), 0);
                let mut out = Vec::new();
                for (i, e) in list.into_iter().enumerate() {
                    let p = i as i64 + 1;
                    if p >= b && (p - b) % step == 0 && out.len() < max {
                        out.push(e);
                    }
                }
                out
            }
            "siblings" => {
                let mut out = Vec::new();
                for e in &list {
                    let (b, max, step) = self.positions(args, Some(e), 1);
                    let Some(parent) = self.parent_of(e.obj) else { continue };
                    let same: Vec<Obj> = self
                        .children_of(parent)
                        .into_iter()
                        .filter(|o| std::mem::discriminant(o) == std::mem::discriminant(&e.obj))
                        .collect();
                    let Some(me) = same.iter().position(|o| *o == e.obj) else { continue };
                    let mut n = 0;
                    for (i, o) in same.iter().enumerate() {
                        let p = i as i64 - me as i64;
                        if p >= b && (p - b) % step == 0 && n < max {
                            out.push(Elem { obj: *o, ..e.clone() });
                            n += 1;
                        }
                    }
                }
                out
            }
            "from-set" => self.from_set.clone(),
            "append-context" => list
                .iter()
                .map(|e| {
                    let mut x = e.clone();
                    for a in args {
                        let items = self.arg_text(a, e).unwrap_or_default();
                        let n = items.len();
                        x = x.pushed(items, (0..n).collect());
                    }
                    x
                })
                .collect(),
            _ => {
                self.errors.push(
                    Diagnostic::error("E207", format!("the pseudo-selector `{name}` is not supported"), span)
                        .label("not supported"),
                );
                Vec::new()
            }
        }
    }

    /// `applied-templates`: each object's templates in application order (inherited ones
    /// included). Codyn's quirk: a non-object (a variable, an action) discards the results
    /// so far.
    fn applied_templates(&self, list: Vec<Elem>) -> Vec<Elem> {
        let mut out = Vec::new();
        for e in list {
            let names = match e.obj {
                Obj::Node(n) => &self.tree.nodes[n].templates,
                Obj::Edge(x) => &self.tree.edges[x].templates,
                Obj::Var(..) | Obj::Action(..) | Obj::Iface(..) => {
                    out.clear();
                    continue;
                }
                _ => continue,
            };
            for t in names {
                if let Some(i) = self.template_names.iter().position(|n| n == t) {
                    out.push(Elem { obj: Obj::Template(i), ..e.clone() });
                }
            }
        }
        out
    }

    /// Runs an argument selector on the whole list at once (`xor`, codyn-selectors.md 1.4),
    /// without the implicit children: `xor(first, last)` sees the list's two ends.
    fn run_steps_on(&mut self, s: &Selector, list: Vec<Elem>, this: Obj) -> Vec<Elem> {
        self.run_steps(&s.steps, list, this)
    }

    /// `subset`/`siblings` arguments: (begin, max, step).
    fn positions(&mut self, args: &[SelArg], e: Option<&Elem>, default_b: i64) -> (i64, usize, i64) {
        let e = e.cloned().unwrap_or_else(|| Elem::bare(Obj::Node(0)));
        let vals: Vec<String> =
            args.iter().map(|a| self.arg_text(a, &e).and_then(|v| v.into_iter().next()).unwrap_or_default()).collect();
        let num = |s: &str| s.trim().parse::<f64>().ok().map(|v| v as i64);
        let (mut b, mut step) = (default_b, 1);
        match vals.first().map(|s| s.as_str()) {
            Some("odd") => (b, step) = (1, 2),
            Some("even") => (b, step) = (0, 2),
            Some(s) => b = num(s).unwrap_or(default_b),
            None => {}
        }
        let max = vals.get(1).and_then(|s| num(s)).map_or(usize::MAX, |m| m.max(0) as usize);
        if let Some(s) = vals.get(2).and_then(|s| num(s)) {
            step = s.max(1);
        }
        (b, max, step)
    }

    fn reduce(&mut self, args: &[SelArg], list: Vec<Elem>, this: Obj) -> Vec<Elem> {
        let Some(SelArg::Sel(s)) = args.first() else { return list };
        let text = match args.get(1) {
            Some(SelArg::Sel(t)) => t.plain_name().cloned(),
            _ => None,
        };
        let mut it = list.into_iter();
        let Some(mut acc) = it.next() else { return vec![] };
        for next in it {
            let pair = vec![acc.clone(), next.clone()];
            let mut r = Vec::new();
            for e in &pair {
                r.extend(self.run_arg(s, e, this));
            }
            let Some(mut first) = r.into_iter().next() else { return vec![] };
            if let Some(t) = &text {
                let mut cx = next.clone();
                if let Some(x) = acc.ctx.last() {
                    cx.ctx.push(x.clone());
                }
                let value = self.expand_in(t, &cx).pop().map(|x| x.text).unwrap_or_default();
                if let Some(x) = first.ctx.last_mut() {
                    x.groups.iter_mut().for_each(|g| *g = value.clone());
                    x.text = value;
                }
            }
            acc = first;
        }
        vec![acc]
    }

    /// The flag names of a variable (None for other objects).
    fn var_flags(&self, o: Obj) -> Option<Vec<&'static str>> {
        let Obj::Var(t, k) = o else { return None };
        let f = match t {
            Target::Node(n) => &self.tree.nodes[n].vars[k].flags,
            Target::Edge(e) => &self.tree.edges[e].vars[k].flags,
        };
        let mut v = Vec::new();
        for (on, name) in [
            (f.integrated, "integrated"),
            (f.input, "in"),
            (f.output, "out"),
            (f.once, "once"),
            (f.discrete, "discrete"),
        ] {
            if on {
                v.push(name);
            }
        }
        Some(v)
    }
}

fn keep(list: Vec<Elem>, f: impl Fn(Obj) -> bool) -> Vec<Elem> {
    list.into_iter().filter(|e| f(e.obj)).collect()
}

impl Builder<'_> {
    fn type_name(&self, o: Obj) -> &'static str {
        match o {
            Obj::Template(i) if self.template_is_edge(i) => "edge",
            Obj::Template(_) | Obj::TemplateGroup => "node",
            o => type_name(o),
        }
    }
}

fn type_name(o: Obj) -> &'static str {
    match o {
        Obj::Node(0) => "root",
        Obj::Node(_) => "node",
        Obj::Edge(_) => "edge",
        Obj::Var(..) => "variable",
        Obj::Action(..) => "action",
        Obj::Func(..) => "function",
        _ => "object",
    }
}
