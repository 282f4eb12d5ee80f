//! Variable statements: `name = value`, `x' = f`, `x += e`, `x <= e`, flags and constraints,
//! replayed into the tree.
//!
//! Owns: pairing generated names with values (one value each, several in order, `u1`,
//! `u2`, ... for one name; a `[v1, v2]` list by the scope object's index, Codyn 4.4), quoted
//! targets with primes or an index, constraints per constrained variable, actions (those
//! with the same target, index and states replace each other), equations of any order with
//! their `dx` chain, and interface aliases.

use super::build::{valid_name, Builder};
use super::expand::Expansion;
use super::tree::{find_var, TAction, TVar, Target, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::model::network::{ActionKind, Flags};
use crate::source::Span;
use crate::syntax::ast::*;

/// Index, state tags and constraint of one statement.
struct Extra {
    index: Option<ValueText>,
    states: Vec<String>,
    /// Per constrained variable (`x`, then `dx`, ... for a derivative line).
    constraints: Vec<(String, (ConstraintKind, ValueText, Option<ValueText>))>,
}

impl Builder<'_> {
    pub(super) fn var_stmt(&mut self, s: &VarStmt, t: Target, doc: &[String], span: Span) {
        // Checked before expanding: a template replays its statements into every instance.
        if s.target.raw.len() > super::build::MAX_NAME_BYTES {
            let shown = super::build::shown(&s.target.raw);
            self.errors.push(
                Diagnostic::error("E216", format!("invalid variable name `{shown}`"), s.target.span)
                    .label("longer than 1024 bytes")
                    .hint("names start with a letter or `_` and hold letters, digits and `_`, at most 1024 bytes"),
            );
            return;
        }
        let Some(names) = self.expand(&s.target) else { return };
        let count = names.len();
        // A `[v1, v2]` list cycles by the scope object's index, not by name (Codyn 4.4).
        let idx = self.multi.last().copied().unwrap_or(0);
        for (k, e) in names.into_iter().enumerate() {
            let split = split_target(s, &e.text);
            let (s, e) = match &split {
                Some((s2, base)) => (s2, Expansion { text: base.clone(), ..e }),
                None => (s, e),
            };
            // The name's expansion is pushed before its value is expanded (Codyn 4.4):
            // `"x_{1:3}" = "@1 * 2"`, `k = "@0"` is `k`, the scope's groups one `@` further
            // out (`@@1`); `@1` past a plain name's one element reads the scope's group.
            let pushed = true;
            if pushed {
                self.groups.push(e.clone());
            }
            let pairs = match &s.assign {
                Some((_, v)) if s.params.is_empty() => self.value_pairs(v.pick(idx), &e, k, count),
                Some((_, v)) => self.value_text(v.pick(idx)).map(|v| vec![(e.clone(), Some(v))]),
                None => Some(vec![(e.clone(), None)]),
            };
            let pairs: Vec<_> = pairs
                .unwrap_or_default()
                .into_iter()
                .map(|(e, value)| {
                    let extra = self.extra(s, &e, value.as_ref());
                    (e, value, extra)
                })
                .collect();
            if pushed {
                self.groups.pop();
            }
            for (e, value, extra) in pairs {
                let Some(extra) = extra else { continue };
                if !s.params.is_empty() {
                    self.function(s, &e.text, value, t, span);
                    continue;
                }
                self.one_var_stmt(s, &e.text, value, t, doc, span, &extra);
            }
        }
    }

    /// The value of name `k` of `count`: one value for every name; several values pair with
    /// the names when the counts match (`"{x,y}" = "{1,2}"`); one name with several values
    /// makes `u1`, `u2`, ... (Codyn 4.4; the `u` that Codyn fills with the unexpanded text is
    /// not made, that text is no expression).
    fn value_pairs(
        &mut self,
        t: &Text,
        name: &Expansion,
        k: usize,
        count: usize,
    ) -> Option<Vec<(Expansion, Option<ValueText>)>> {
        let values = self.expand(t)?;
        if t.raw.contains(['@', '$']) && values.iter().any(|v| v.text.trim().is_empty()) {
            self.errors.push(
                Diagnostic::error("E206", format!("the value `{}` expands to empty text", t.raw), t.span)
                    .label("nothing left after expansion")
                    .hint("a define or group it reads is empty here; give it a value (`?=` sets an empty define)"),
            );
            return None;
        }
        let text =
            |e: Expansion| ValueText { base: e.verbatim.then_some(t.span.start as usize), text: e.text, span: t.span };
        let m = values.len();
        if m == 1 || (m == count && m > 1) {
            let v = values.into_iter().nth(if m == 1 { 0 } else { k }).expect("in range");
            return Some(vec![(name.clone(), Some(text(v)))]);
        }
        if count == 1 && m > 1 {
            let named = |i: usize| {
                let mut n = name.clone();
                n.text = format!("{}{i}", name.text);
                n.groups[0] = n.text.clone();
                n
            };
            return Some(values.into_iter().enumerate().map(|(i, v)| (named(i + 1), Some(text(v)))).collect());
        }
        self.errors.push(
            Diagnostic::error("E205", format!("{count} names and {m} values: several values pair with the names only when the counts match"), t.span)
                .label(format!("expands to {m} values"))
                .hint("give one value, as many values as names, or a multi-value `[a, b]` (which cycles over the scope's objects)"),
        );
        None
    }

    /// Index, state tags and constraints of a statement, macro-expanded. A constraint is
    /// expanded once per variable it constrains (`x` for `x = ...` and `x' = ...`, `x` and
    /// `dx` for `x'' = ...`), with `@0` the statement's value and `@@0` that variable's name
    /// (Codyn 6).
    fn extra(&mut self, s: &VarStmt, name: &Expansion, value: Option<&ValueText>) -> Option<Extra> {
        let index = match &s.index {
            Some(i) => Some(self.value_text(i)?),
            None => None,
        };
        let states = match &s.state {
            Some(st) => self.expand(st)?.into_iter().map(|e| e.text).collect(),
            None => Vec::new(),
        };
        let mut constraints = Vec::new();
        if let Some(c) = &s.constraint {
            let value = value.map_or(String::new(), |v| v.text.clone());
            for k in 0..s.order.max(1) {
                let var = format!("{}{}", "d".repeat(k as usize), name.text);
                let mut own = name.clone();
                own.groups[0] = var.clone();
                own.text = var.clone();
                self.groups.push(own);
                self.groups.push(Expansion {
                    text: value.clone(),
                    groups: vec![value.clone()],
                    verbatim: false,
                    index: vec![0],
                });
                let a = self.value_text(&c.a);
                let b = c.b.as_ref().map(|b| self.value_text(b));
                self.groups.truncate(self.groups.len() - 2);
                let b = match b {
                    Some(b) => Some(b?),
                    None => None,
                };
                constraints.push((var, (c.kind, a?, b)));
            }
        }
        Some(Extra { index, states, constraints })
    }

    #[allow(clippy::too_many_arguments)]
    fn one_var_stmt(
        &mut self,
        s: &VarStmt,
        name: &str,
        value: Option<ValueText>,
        t: Target,
        doc: &[String],
        span: Span,
        x: &Extra,
    ) {
        if !valid_name(name) {
            self.errors.push(
                Diagnostic::error(
                    "E216",
                    format!("invalid variable name `{}`", super::build::shown(name)),
                    s.target.span,
                )
                .label("not a valid name")
                .hint("names start with a letter or `_` and hold letters, digits and `_`, at most 1024 bytes"),
            );
            return;
        }
        let op = s.assign.as_ref().map(|(op, _)| *op);
        let constrains = s.params.is_empty() && matches!(op, Some(AssignOp::Set | AssignOp::Default))
            || s.order > 0 && op == Some(AssignOp::AddAssign);
        if let (Some(c), false) = (&s.constraint, constrains) {
            // Never dropped silently: only a variable definition or a derivative carries one.
            self.errors.push(
                Diagnostic::error("E209", format!("a constraint cannot be given on `{name}` here"), c.a.span)
                    .label("constraint of an action or a flag change")
                    .hint("give the constraint where the variable is defined: `x = 0 (\"0\", \"1\")` or `x' = ... (\"0\", \"1\")`"),
            );
        }
        match (s.order, op, value) {
            (0, None, _) => self.flags_only(name, s, t),
            (0, Some(AssignOp::Set | AssignOp::Default), Some(v)) if x.index.is_none() => self.set_var(name, v, op == Some(AssignOp::Default), s, t, doc, x),
            (0, Some(AssignOp::AddAssign), Some(v)) => self.action(t, name, ActionKind::Add, v, span, true, x),
            (0, Some(AssignOp::Transmit), Some(v)) => self.action(t, name, ActionKind::Assign, v, span, true, x),
            (n, Some(AssignOp::Set | AssignOp::AddAssign), Some(v)) if n > 0 => {
                // Actions with the same target, index and states replace each other (Codyn 2).
                let replaceable = true;
                self.equation(name, n, v, t, span, replaceable, doc, x);
                if !s.flags.is_empty() {
                    self.flags_only(name, s, t);
                }
            }
            _ => self.errors.push(
                Diagnostic::error("E214", format!("`{name}{}` cannot take this operator", "'".repeat(s.order as usize)), span)
                    .label("invalid equation")
                    .hint("a derivative is written `x' = \"...\"` in a node or `x' += \"...\"` in an edge; an indexed target takes an action (`x[0] <= ...`)"),
            ),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn action(
        &mut self,
        t: Target,
        target: &str,
        kind: ActionKind,
        value: ValueText,
        span: Span,
        replaceable: bool,
        x: &Extra,
    ) {
        let mut states = x.states.clone();
        if states.is_empty() {
            states = self.edge_states.last().cloned().unwrap_or_default();
        }
        let a = TAction { target: target.to_string(), kind, value, span, replaceable, index: x.index.clone(), states };
        // A template applied again after one that inherits it replays the same statements:
        // each copy replaces the earlier one (Codyn 5).
        if !self.template_stack.is_empty() && self.tree.replace_copy(t, &a) {
            return;
        }
        self.tree.put_action(t, a);
    }

    /// `x' = f` (order 1), `x'' = f` (order 2, with `dx`), ... on the output node of `t`.
    #[allow(clippy::too_many_arguments)]
    fn equation(
        &mut self,
        name: &str,
        order: u8,
        value: ValueText,
        t: Target,
        span: Span,
        replaceable: bool,
        doc: &[String],
        x: &Extra,
    ) {
        let out = self.tree.output_node(t);
        let names: Vec<String> = (0..order).map(|i| format!("{}{name}", "d".repeat(i as usize))).collect();
        for n in &names {
            if let Some((node, var)) = self.through_interface(out, n) {
                if let Some(v) = find_var(&mut self.tree.nodes[node].vars, &var) {
                    v.flags.integrated = true;
                }
                continue;
            }
            let vars = &mut self.tree.nodes[out].vars;
            match find_var(vars, n) {
                Some(v) => v.flags.integrated = true,
                None => vars.push(TVar {
                    name: n.clone(),
                    value: None,
                    flags: Flags { integrated: true, ..Flags::default() },
                    span,
                    doc: vec![],
                    constraint: None,
                    fixed: None,
                    applied: None,
                }),
            }
        }
        if let Some(v) = find_var(&mut self.tree.nodes[out].vars, name) {
            if v.doc.is_empty() {
                v.doc = doc.to_vec();
            }
        }
        for (var, c) in &x.constraints {
            let (node, var) = self.through_interface(out, var).unwrap_or((out, var.clone()));
            if let Some(v) = find_var(&mut self.tree.nodes[node].vars, &var) {
                v.constraint = Some(c.clone());
            }
        }
        let plain = Extra { index: None, states: x.states.clone(), constraints: Vec::new() };
        for i in 0..names.len() - 1 {
            let chain = ValueText { text: names[i + 1].clone(), base: None, span };
            self.action(Target::Node(out), &names[i], ActionKind::Derivative, chain, span, true, &plain);
        }
        self.action(t, &names[names.len() - 1], ActionKind::Derivative, value, span, replaceable, x);
    }

    /// The child variable an interface alias of `node` stands for, when `name` is an alias
    /// and not a variable of the node itself.
    fn through_interface(&self, node: usize, name: &str) -> Option<(usize, String)> {
        if self.tree.nodes[node].vars.has(name) {
            return None;
        }
        let (mut n, mut v) = (node, name.to_string());
        for _ in 0..16 {
            match self.tree.nodes[n].interfaces.iter().find(|i| i.alias == v) {
                Some(i) => {
                    n = i.child;
                    v = i.var.clone();
                }
                None => break,
            }
        }
        (n != node).then_some((n, v))
    }

    fn set_var(&mut self, name: &str, v: ValueText, default: bool, s: &VarStmt, t: Target, doc: &[String], x: &Extra) {
        let app = self.application;
        let vars = self.tree.vars_mut(t);
        match find_var(vars, name) {
            Some(var) if default && !(app.is_some() && var.applied.is_some() && var.applied != app) => {}
            // A template never replaces a value the object's own body gave before the
            // template was applied (Codyn 5: a copy replaces only one that came unmodified
            // from an earlier template): `node "q" { k = 7 }` then `node "q" : "t" { }`.
            Some(var) if app.is_some() && var.applied.is_none() && var.value.is_some() => {}
            Some(var) => {
                var.span = v.span;
                var.value = Some(v);
                var.applied = app;
                if !doc.is_empty() {
                    var.doc = doc.to_vec();
                }
            }
            None => vars.push(TVar {
                name: name.to_string(),
                span: v.span,
                value: Some(v),
                flags: Flags::default(),
                doc: doc.to_vec(),
                constraint: None,
                fixed: None,
                applied: app,
            }),
        }
        if let Some((_, c)) = x.constraints.first() {
            if let Some(var) = find_var(self.tree.vars_mut(t), name) {
                var.constraint = Some(c.clone());
            }
        }
        if !s.flags.is_empty() {
            self.flags_only(name, s, t);
        }
    }

    pub(super) fn flags_only(&mut self, name: &str, s: &VarStmt, t: Target) {
        let mut errs = Vec::new();
        let vars = self.tree.vars_mut(t);
        let Some(var) = find_var(vars, name) else {
            self.errors.push(
                Diagnostic::error("E212", format!("no variable `{name}` to set flags on"), s.target.span)
                    .label("not defined here")
                    .hint(format!("define it first, e.g. `{name} = 0 | ...`")),
            );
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
                    let mut d =
                        Diagnostic::error("E213", format!("unknown flag `{other}`"), f.span).label("unknown flag");
                    d.hint = did_you_mean(other, ["in", "out", "once", "integrated", "discrete"])
                        .or(Some("flags are in, out, once, integrated, discrete".into()));
                    errs.push(d);
                    continue;
                }
            };
            *slot = f.on;
        }
        self.errors.append(&mut errs);
    }
}

/// A quoted target whose expansion ends in primes or an index (`"{a,a'}" = ...`,
/// `"d[[0, 1], [1, 0]]" <= ...`): the statement as if they had been written unquoted, and
/// the bare name. None for a plain name.
fn split_target(s: &VarStmt, name: &str) -> Option<(VarStmt, String)> {
    if !s.target.quoted || !(name.ends_with('\'') || name.ends_with(']')) {
        return None;
    }
    let (mut base, mut index) = (name, None);
    if let Some(open) = name.find('[').filter(|_| name.ends_with(']') && s.index.is_none()) {
        base = &name[..open];
        index = Some(name[open + 1..name.len() - 1].to_string());
    }
    let trimmed = base.trim_end_matches('\'');
    let primes = (base.len() - trimmed.len()) as u8;
    if trimmed.is_empty() || (primes == 0 && index.is_none()) {
        return None;
    }
    let mut s2 = s.clone();
    s2.order += primes;
    if let Some(i) = index {
        s2.index = Some(Text { raw: i, quoted: true, span: s.target.span });
    }
    Some((s2, trimmed.to_string()))
}
