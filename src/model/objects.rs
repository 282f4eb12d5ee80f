//! Object statements of the full language: interfaces, user functions, polynomials, `set`,
//! and regular expression selectors.
//!
//! Owns: `interface { alias = var in child }` (the parent reads and acts on the child's
//! variable through the alias; `?=` skips a missing one), `polynomial` (a piecewise
//! polynomial becomes a user function of one argument, pieces evaluated in the local
//! coordinate x - from, Horner form; below the first piece the first is used, above the last
//! the last, and where pieces overlap the first listed wins, where Codyn averages),
//! `set SELECTOR = value | flags`, and `/regex/` selectors (anchored, over names; capture
//! groups become @1, @2 ...), `initial-state` and `event` declarations (kept on their node),
//! user functions `f(x, k = 2) = "body"` (E217 outside a node), and the integrator block.
//! Errors: E218 interface, E219 polynomial, E229 bad regex,
//! E250/E251 integrator settings.

use super::build::{valid_name, Builder};
use super::tree::{TFunc, TInterface, Target, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::Method;
use crate::source::Span;
use crate::syntax::ast::*;

/// Whether a selector text is a `/regex/`.
pub fn is_regex(t: &Text) -> bool {
    !t.quoted && t.raw.len() >= 2 && t.raw.starts_with('/') && t.raw.ends_with('/')
}

impl Builder<'_> {
    /// Compiles a `/regex/` selector (anchored at both ends).
    pub(super) fn regex(&mut self, t: &Text) -> Option<regex::Regex> {
        let body = codyn_regex(&t.raw[1..t.raw.len() - 1]);
        match regex::Regex::new(&format!("^(?:{body})$")) {
            Ok(r) => Some(r),
            Err(e) => {
                self.errors.push(
                    Diagnostic::error("E229", "invalid regular expression", t.span)
                        .label("does not compile")
                        .note(e.to_string()),
                );
                None
            }
        }
    }

    /// Children of `scope` whose names match a regex, with capture groups.
    pub(super) fn regex_children(&mut self, t: &Text, scope: usize) -> Vec<(usize, super::expand::Expansion)> {
        let Some(re) = self.regex(t) else { return vec![] };
        let mut out = Vec::new();
        for &c in &self.tree.nodes[scope].children {
            let name = &self.tree.nodes[c].name;
            if let Some(caps) = re.captures(name) {
                let groups: Vec<String> =
                    caps.iter().map(|m| m.map(|m| m.as_str().to_string()).unwrap_or_default()).collect();
                let index = vec![out.len(); groups.len()];
                let text = groups[0].clone();
                out.push((c, super::expand::Expansion { text, groups, verbatim: false, index }));
            }
        }
        out
    }

    pub(super) fn interface(&mut self, items: &[InterfaceItem], t: Target) {
        let Target::Node(n) = t else { return };
        for it in items {
            let (Some(alias), Some(var), Some(child)) = (self.one(&it.alias), self.one(&it.var), self.one(&it.child))
            else {
                continue;
            };
            let Some(c) = self.tree.find_node(n, &child) else {
                if !it.optional {
                    self.errors.push(
                        Diagnostic::error("E218", format!("interface: no child node `{child}`"), it.child.span)
                            .label("unknown child")
                            .hint("interfaces expose variables of child nodes declared before the interface"),
                    );
                }
                continue;
            };
            let exists =
                self.tree.nodes[c].vars.has(&var) || self.tree.nodes[c].interfaces.iter().any(|i| i.alias == var);
            if !exists {
                if !it.optional {
                    self.errors.push(
                        Diagnostic::error("E218", format!("interface: `{child}` has no variable `{var}`"), it.var.span)
                            .label("unknown variable")
                            .hint("use `?=` for an alias that is optional"),
                    );
                }
                continue;
            }
            let iface = TInterface { alias, child: c, var, span: it.alias.span };
            let list = &mut self.tree.nodes[n].interfaces;
            match list.iter_mut().find(|i| i.alias == iface.alias) {
                Some(old) if !it.optional => *old = iface,
                Some(_) => {}
                None => list.push(iface),
            }
        }
    }

    fn one(&mut self, t: &Text) -> Option<String> {
        super::expand::expand_one(t, self).map(|e| e.text).map_err(|d| self.errors.push(d)).ok()
    }

    /// `polynomial "name" { piece from a to b = c_n, ..., c_0 }` as a function `name(x)`.
    pub(super) fn polynomial(&mut self, name: &Text, pieces: &[Piece], t: Target, span: Span) {
        let Target::Node(n) = t else { return };
        let Some(fname) = self.one(name) else { return };
        if pieces.is_empty() {
            self.errors.push(
                Diagnostic::error("E219", format!("polynomial `{fname}` has no pieces"), span)
                    .label("empty polynomial"),
            );
            return;
        }
        let mut parts = Vec::new();
        for p in pieces {
            let (Some(a), Some(b)) = (self.value_text(&p.from), self.value_text(&p.to)) else { return };
            let mut horner = String::from("0");
            for c in &p.coeffs {
                let Some(cv) = self.value_text(c) else { return };
                horner = format!("({horner}) * (_x - ({})) + ({})", a.text, cv.text);
            }
            parts.push((b.text, horner));
        }
        let mut body = parts.last().expect("non-empty").1.clone();
        for (to, poly) in parts.iter().rev().skip(1) {
            body = format!("_x < ({to}) ? ({poly}) : ({body})");
        }
        let f = TFunc {
            name: fname,
            params: vec![("_x".into(), None)],
            implicit: vec![],
            body: ValueText { text: body, base: None, span },
            span,
        };
        let fs = &mut self.tree.nodes[n].functions;
        fs.retain(|g| g.name != f.name);
        fs.push(f);
    }

    /// `set SELECTOR [= value] [| flags]` over the variables of this node and its descendants.
    pub(super) fn set_stmt(
        &mut self,
        selector: &MultiSel,
        value: Option<&Value>,
        flags: &[FlagChange],
        t: Target,
        span: Span,
    ) {
        let Target::Node(n) = t else { return };
        // No match is never an error in Codyn (1.2): the statement does nothing.
        let targets = self.select_vars(selector, n);
        // Values pair with the targets when the counts match, else the first is used (as
        // an event's `set`, Codyn 7): `set "{a,b}" = "{7,8}"`.
        let values = value.map(|v| self.set_values(v)).unwrap_or_default();
        let paired = values.len() == targets.len();
        for (k, (node, var)) in targets.into_iter().enumerate() {
            if value.is_some() {
                let Some(vt) = values.get(if paired { k } else { 0 }).cloned() else { return };
                if let Some(x) = self.tree.nodes[node].vars.find_mut(&var) {
                    x.value = Some(vt);
                }
            }
            if !flags.is_empty() {
                let stmt = VarStmt {
                    target: Text { raw: var.clone(), quoted: true, span },
                    index: None,
                    params: vec![],
                    constraint: None,
                    state: None,
                    order: 0,
                    assign: None,
                    flags: flags.to_vec(),
                };
                self.flags_only(&var, &stmt, Target::Node(node));
            }
        }
    }

    /// Every value of a `set` (each item of a multi-value, each generated text), in order.
    fn set_values(&mut self, value: &Value) -> Vec<ValueText> {
        let items: Vec<&Text> = match value {
            Value::Single(t) => vec![t],
            Value::Multi(m) => m.iter().collect(),
        };
        let mut out = Vec::new();
        for item in items {
            for e in self.expand(item).unwrap_or_default() {
                let base = e.verbatim.then_some(item.span.start as usize);
                out.push(ValueText { text: e.text, base, span: item.span });
            }
        }
        out
    }

    /// The variables a `set` selects from node `n`, as (node, variable name).
    fn select_vars(&mut self, selector: &MultiSel, n: usize) -> Vec<(usize, String)> {
        let mut targets = Vec::new();
        for sel in &selector.items {
            // A plain name or a lone regex is matched against dotted variable paths (so
            // `set "a.x"` and `set /leg_.*\.k/` reach into child nodes).
            let single = match sel.steps.as_slice() {
                [SelStep { capture: None, kind: StepKind::Regex(t), .. }] => Some(t),
                _ => sel.plain_name(),
            };
            match single {
                Some(name) => targets.extend(self.set_targets(name, n)),
                None => {
                    for e in self.run_selector(sel, super::tree::Obj::Node(n)) {
                        if let super::tree::Obj::Var(Target::Node(node), k) = e.obj {
                            targets.push((node, self.tree.nodes[node].vars[k].name.clone()));
                        }
                    }
                }
            }
        }
        targets
    }

    fn set_targets(&mut self, selector: &Text, n: usize) -> Vec<(usize, String)> {
        let mut all = Vec::new();
        let mut stack = vec![(n, String::new())];
        while let Some((node, prefix)) = stack.pop() {
            for v in &self.tree.nodes[node].vars {
                all.push((node, v.name.clone(), format!("{prefix}{}", v.name)));
            }
            for &c in self.tree.nodes[node].children.iter().rev() {
                stack.push((c, format!("{prefix}{}.", self.tree.nodes[c].name)));
            }
        }
        if is_regex(selector) {
            let Some(re) = self.regex(selector) else { return vec![] };
            return all.into_iter().filter(|(_, _, p)| re.is_match(p)).map(|(n, v, _)| (n, v)).collect();
        }
        let Some(names) = self.expand(selector) else { return vec![] };
        if names.iter().any(|e| e.text.contains(['*', '?'])) {
            // A glob over dotted paths: `*` any run of characters but `.`, `?` one of them.
            let pats: Vec<regex::Regex> = names.iter().filter_map(|e| glob(&e.text)).collect();
            return all
                .into_iter()
                .filter(|(_, _, p)| pats.iter().any(|r| r.is_match(p)))
                .map(|(n, v, _)| (n, v))
                .collect();
        }
        all.into_iter().filter(|(_, _, p)| names.iter().any(|e| e.text == *p)).map(|(n, v, _)| (n, v)).collect()
    }

    pub(super) fn initial_state(&mut self, st: &Text, n: usize) {
        let Some(e) = self.expand(st).and_then(|mut v| (!v.is_empty()).then(|| v.remove(0))) else { return };
        let node = &mut self.tree.nodes[n];
        node.states.retain(|s| *s != e.text);
        node.states.insert(0, e.text);
        node.has_initial = true;
    }

    /// An event; a condition that generates gives one event per expansion, each with its
    /// expansion as the context of its body (Codyn 7).
    pub(super) fn event(&mut self, ev: &EventDecl, n: usize, span: Span) {
        let Some(whens) = self.expand(&ev.when) else { return };
        for (k, w) in whens.into_iter().enumerate() {
            let base = w.verbatim.then_some(ev.when.span.start as usize);
            let when = ValueText { base, text: w.text.clone(), span: ev.when.span };
            self.with_context(w, k, |b| b.event_one(ev, n, span, when));
        }
    }

    fn event_one(&mut self, ev: &EventDecl, n: usize, span: Span, when: ValueText) {
        let from = match &ev.from {
            Some(f) => {
                Some(self.expand(f).map(|v| v.into_iter().map(|e| e.text).collect::<Vec<_>>()).unwrap_or_default())
            }
            None => None,
        };
        let to = match &ev.to {
            EventTo::Stay => None,
            EventTo::Terminate => Some(None),
            EventTo::State(t) => Some(self.expand(t).and_then(|mut v| v.pop()).map(|e| e.text)),
        };
        let within = ev.within.as_ref().and_then(|w| self.value_text(w));
        let mut sets = Vec::new();
        for (sel, value) in &ev.sets {
            // A plain name (generated or not) is looked up when the network is assembled, so
            // it may name a variable defined after the event; other selectors run here, from
            // the event's node (Codyn 1.5).
            let names: Vec<String> = match (sel.list, sel.items.as_slice()) {
                (false, [one]) if one.plain_name().is_some_and(|t| !t.raw.contains(['*', '?'])) => {
                    let t = one.plain_name().expect("checked");
                    let Some(v) = self.expand(t) else { continue };
                    v.into_iter().map(|e| e.text).collect()
                }
                _ => self.select_vars(sel, n).into_iter().map(|(node, var)| self.relative(n, node, &var)).collect(),
            };
            // Values pair with targets when the counts match, else the first is used (Codyn 7).
            let values = self.set_values(value);
            let paired = values.len() == names.len();
            for (k, name) in names.into_iter().enumerate() {
                let Some(v) = values.get(if paired { k } else { 0 }) else { continue };
                sets.push((name, v.clone(), sel.span));
            }
        }
        let node = &mut self.tree.nodes[n];
        for s in from.iter().flatten().chain(to.iter().flatten()) {
            node.state_id(s);
        }
        node.events.push(super::tree::TEvent { from, to, when, within, sets, span });
    }

    /// The dotted path of variable `var` of `node` seen from its ancestor `from`.
    fn relative(&self, from: usize, node: usize, var: &str) -> String {
        let mut parts = vec![var.to_string()];
        let mut cur = node;
        while cur != from {
            parts.push(self.tree.nodes[cur].name.clone());
            match self.tree.nodes[cur].parent {
                Some(p) => cur = p,
                None => break,
            }
        }
        parts.reverse();
        parts.join(".")
    }

    /// `f(x, k = 2)(implicit) = "body"`: a user function of the node (a redefinition replaces).
    pub(super) fn function(&mut self, s: &VarStmt, name: &str, body: Option<ValueText>, t: Target, span: Span) {
        let (Target::Node(n), Some(body), 0) = (t, body, s.order) else {
            self.errors.push(
                Diagnostic::error("E217", format!("`{name}(...)` must be defined with `=` in a node"), span)
                    .label("not a function definition")
                    .hint("write `f(x, k = 2) = \"k * x\"` inside a node or at the top level"),
            );
            return;
        };
        let mut params = Vec::new();
        for p in split_params(&s.params[0].raw) {
            match p.split_once('=') {
                Some((a, b)) => {
                    let v = b.trim().trim_matches('"').to_string();
                    params
                        .push((a.trim().to_string(), Some(ValueText { text: v, base: None, span: s.params[0].span })));
                }
                None => params.push((p.trim().to_string(), None)),
            }
        }
        let implicit: Vec<String> = s
            .params
            .get(1)
            .map(|p| split_params(&p.raw).into_iter().map(|x| x.trim().to_string()).collect())
            .unwrap_or_default();
        let bad = params.iter().map(|(p, _)| p).chain(implicit.iter()).find(|p| !valid_name(p)).cloned();
        if let Some(p) = bad {
            self.errors.push(
                Diagnostic::error("E216", format!("invalid parameter name `{p}`"), s.params[0].span)
                    .label("not a valid name"),
            );
            return;
        }
        let f = TFunc { name: name.to_string(), params, implicit, body, span };
        let fs = &mut self.tree.nodes[n].functions;
        match fs.iter_mut().find(|g| g.name == f.name) {
            Some(old) => *old = f,
            None => fs.push(f),
        }
    }

    pub(super) fn integrator(&mut self, settings: &[(Text, Value)]) {
        for (key, value) in settings {
            let v = value.pick(0);
            match key.raw.as_str() {
                "method" => match v.raw.to_ascii_lowercase().as_str() {
                    "runge-kutta" | "rk4" | "runge_kutta" => self.method = Some(Method::RungeKutta),
                    "euler" => self.method = Some(Method::Euler),
                    m @ ("leap-frog" | "predict-correct" | "stub") => self.errors.push(
                        Diagnostic::error("E250", format!("the Codyn integrator `{m}` is not supported"), v.span)
                            .label("not supported")
                            .hint("tensile has `runge-kutta` (RK4, the default) and `euler`"),
                    ),
                    other => {
                        let mut d = Diagnostic::error("E250", format!("unknown integrator method `{other}`"), v.span)
                            .label("unknown method");
                        d.hint = did_you_mean(other, ["runge-kutta", "euler"])
                            .or_else(|| Some("tensile has `runge-kutta` (RK4, the default) and `euler`".into()));
                        self.errors.push(d);
                    }
                },
                "default-timestep" | "minimum-timestep" | "real-time" => {}
                other => {
                    let mut d = Diagnostic::error("E251", format!("unknown integrator setting `{other}`"), key.span)
                        .label("unknown setting");
                    d.hint = did_you_mean(other, ["method", "default-timestep", "minimum-timestep", "real-time"]);
                    self.errors.push(d);
                }
            }
        }
    }
}

/// A glob (`*`, `?`) as an anchored regex over dotted paths.
fn glob(g: &str) -> Option<regex::Regex> {
    let mut re = String::from("^");
    for c in g.chars() {
        match c {
            '*' => re.push_str("[^.]*"),
            '?' => re.push_str("[^.]"),
            c => re.push_str(&regex::escape(&c.to_string())),
        }
    }
    re.push('$');
    regex::Regex::new(&re).ok()
}

/// Codyn's regex escapes: `\\` is `\`, `\/ \@ \$` are the characters themselves, any other
/// backslash is dropped (so `/n\\d/` is PCRE `n\d`), a bare `$` is dropped.
pub(crate) fn codyn_regex(body: &str) -> String {
    let mut out = String::new();
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.next() {
                Some(n @ ('/' | '@' | '$')) => out.push_str(&regex::escape(&n.to_string())),
                Some('\\') => out.push('\\'),
                Some(n) => out.push(n),
                None => {}
            },
            '$' => {}
            c => out.push(c),
        }
    }
    out
}

/// Splits `a, b = "x, y", c` at top-level commas (not inside quotes or brackets).
fn split_params(s: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let (mut depth, mut quoted) = (0i32, false);
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '(' | '[' if !quoted => depth += 1,
            ')' | ']' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(String::new());
                continue;
            }
            _ => {}
        }
        out.last_mut().expect("non-empty").push(c);
    }
    out.into_iter().filter(|p| !p.trim().is_empty()).collect()
}
