//! Assembly: resolved slots, actions, constraints, state machines and events into the flat
//! [`Network`], with final variable ids.
//!
//! Owns: per-element actions (an indexed target `x'[0, 2]` names linear, column-major
//! elements, as Codyn does; a scalar value is broadcast to every target element; elements of
//! a direct matrix that no action touches read 0), state gating (a node's own actions are
//! gated by its machine, an edge's by its input node's or the nearest ancestor's), events,
//! constraints (`(lo, hi)` clip, `(lo : hi)` cycle, `(expr)` with the variable's own name as
//! its raw value), and the remapping of provisional references to final ids.
//! Errors: E224 unknown action target, E227 bad event, E228 unknown state, E271 shapes.

use super::matrix::{self, Mat};
use super::resolve::{Resolver, Scope};
use super::tree::{TAction, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::dag::rewrite;
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, Func, Term};
use crate::model::network::*;
use crate::syntax::ast::ConstraintKind;

struct Pending {
    slot: usize,
    elem: usize,
    kind: ActionKind,
    expr: Expr,
    span: crate::source::Span,
    origin: String,
    gate: Option<Gate>,
}

impl Resolver<'_> {
    /// Builds the network's variables, actions, machines and events.
    pub fn assemble(&mut self, order: &[usize], net: &mut Network) {
        let mut machines = self.machines(order);
        let mut pending = Vec::new();
        let tree = self.tree;
        for &n in order {
            for a in &tree.nodes[n].actions {
                let origin = join(&tree.path(n), &a.target);
                self.action(a, n, Scope::Node(n), origin, n, &mut machines, &mut pending);
            }
        }
        for (e, edge) in tree.edges.iter().enumerate() {
            let origin = join(&tree.path(edge.scope), &edge.name);
            for a in &edge.actions {
                self.action(a, edge.to, Scope::Edge(e), origin.clone(), edge.from, &mut machines, &mut pending);
            }
        }
        self.fill_direct_zeros(&mut pending);
        let constraints = self.constraints();
        let events = self.events(order, &mut machines);
        let base = self.bases();
        self.variables(net, &pending, &constraints, &base);
        for p in pending {
            let target = VarId(base[p.slot] + p.elem as u32);
            let mut expr = p.expr;
            self.remap(&mut expr, &base);
            net.actions.push(Action { target, kind: p.kind, expr, span: p.span, origin: p.origin, gate: p.gate });
        }
        net.machines = machines.into_iter().map(|(_, m)| m).collect();
        net.events = events;
        for ev in &mut net.events {
            self.remap(&mut ev.condition, &base);
            for (v, e) in &mut ev.sets {
                *v = self.final_id(v.0, &base);
                self.remap(e, &base);
            }
        }
        net.delays = std::mem::take(&mut self.delays);
        for d in &mut net.delays {
            self.remap(&mut d.expr, &base);
            self.remap(&mut d.initial, &base);
        }
        net.blocks = std::mem::take(&mut self.blocks);
        for b in &mut net.blocks {
            for a in &mut b.args {
                a.elems.iter_mut().for_each(|e| self.remap(e, &base));
            }
        }
        net.rand_count = self.rand_count;
    }

    /// One machine per node that has states or events.
    fn machines(&self, order: &[usize]) -> Vec<(usize, StateMachine)> {
        let mut out = Vec::new();
        for &n in order {
            let t = &self.tree.nodes[n];
            if t.states.is_empty() && t.events.is_empty() {
                continue;
            }
            // Without `initial-state` the node starts in no state, so every gated term is
            // inactive until an event switches it (Codyn 7: an unset state is inactive).
            let mut states = t.states.clone();
            if !t.has_initial {
                states.insert(0, UNSET.to_string());
            }
            out.push((n, StateMachine { node: self.node_id[n], states, initial: 0 }));
        }
        out
    }

    /// The machine gating `node`: its own or its nearest ancestor's.
    fn machine_for(&self, node: usize, machines: &[(usize, StateMachine)]) -> Option<usize> {
        let mut cur = Some(node);
        while let Some(n) = cur {
            if let Some(i) = machines.iter().position(|(m, _)| *m == n) {
                return Some(i);
            }
            cur = self.tree.nodes[n].parent;
        }
        None
    }

    fn gate(&mut self, a: &TAction, owner: usize, machines: &mut Vec<(usize, StateMachine)>) -> Option<Option<Gate>> {
        if a.states.is_empty() {
            return Some(None);
        }
        let m = match self.machine_for(owner, machines) {
            Some(m) => m,
            None => {
                let states = vec![UNSET.to_string()];
                machines.push((owner, StateMachine { node: self.node_id[owner], states, initial: 0 }));
                machines.len() - 1
            }
        };
        let states = a.states.iter().map(|s| state_id(&mut machines[m].1, s)).collect();
        Some(Some(Gate { machine: m as u32, states }))
    }

    #[allow(clippy::too_many_arguments)]
    fn action(
        &mut self,
        a: &TAction,
        out_node: usize,
        scope: Scope,
        origin: String,
        owner: usize,
        machines: &mut Vec<(usize, StateMachine)>,
        pending: &mut Vec<Pending>,
    ) {
        let Some(slot) = self.var_in(out_node, &a.target) else {
            let names: Vec<&str> = self.node_vars[out_node].iter().map(|(n, _)| n.as_str()).collect();
            let node = self.tree.path(out_node);
            let node = if node.is_empty() { "the network".to_string() } else { format!("node `{node}`") };
            let mut d = Diagnostic::error("E224", format!("`{}` is not a variable of {node}", a.target), a.span)
                .label("unknown action target");
            d.hint =
                did_you_mean(&a.target, names).or(Some(format!("define `{} = 0` in the output node first", a.target)));
            self.errors.push(d);
            return;
        };
        let Some(gate) = self.gate(a, owner, machines) else { return };
        let Some(value) = self.lower_text(&a.value, scope) else { return };
        let target = self.slot_mat(slot, false);
        let elems: Vec<usize> = match &a.index {
            None => (0..target.e.len()).collect(),
            Some(ix) => match self.target_indices(ix, target.e.len(), target.rows) {
                Some(v) => v,
                None => return,
            },
        };
        if !value.is_scalar() && value.e.len() != elems.len() {
            let t = Mat { rows: elems.len(), cols: 1, e: vec![Expr::Const(0.0); elems.len()] };
            let tspan = a.index.as_ref().map(|i| i.span).unwrap_or(a.span);
            let mut d_target = t;
            if a.index.is_none() {
                d_target = Mat { rows: target.rows, cols: target.cols, e: target.e.clone() };
            }
            self.mismatch(
                &format!("the value of an action on `{}` must match its target (or be a scalar)", a.target),
                (&value, a.value.span),
                (&d_target, tspan),
            );
            return;
        }
        for (i, &k) in elems.iter().enumerate() {
            let expr = if value.is_scalar() { value.e[0].clone() } else { value.e[i].clone() };
            pending.push(Pending {
                slot,
                elem: k,
                kind: a.kind,
                expr,
                span: a.span,
                origin: origin.clone(),
                gate: gate.clone(),
            });
        }
    }

    /// `x'[0, 2]`: a list of constant linear indices (column-major), each possibly a matrix;
    /// `x[[r0, r1], [c0, c1]]`: pairwise (row, column) picks.
    fn target_indices(&mut self, ix: &ValueText, n: usize, rows: usize) -> Option<Vec<usize>> {
        if let Some((r, c)) = pairwise(&ix.text) {
            let lin = |t: &str, this: &mut Self| {
                this.target_indices(&ValueText { text: t.to_string(), ..ix.clone() }, usize::MAX, 1)
            };
            let (r, c) = (lin(r, self)?, lin(c, self)?);
            let picks: Vec<usize> = r.iter().zip(&c).map(|(&r, &c)| r.saturating_add(c.saturating_mul(rows))).collect();
            if r.len() == c.len() && r.iter().all(|&r| r < rows.max(1)) && picks.iter().all(|&p| p < n) {
                return Some(picks);
            }
            self.errors.push(
                Diagnostic::error(
                    "E270",
                    format!("pairwise target index out of range or uneven (the target is {rows} rows, {n} elements)"),
                    ix.span,
                )
                .label("bad index")
                .hint("`x[[r0, r1], [c0, c1]]` picks (r0, c0) and (r1, c1): two lists of the same length"),
            );
            return None;
        }
        let text = format!("[{}]", ix.text);
        let m = self.lower_text(&ValueText { text, base: None, span: ix.span }, Scope::Node(0))?;
        let mut out = Vec::new();
        for x in &m.e {
            match self.constant_of(x) {
                Some(v) if v >= 0.0 && v.fract() == 0.0 && (v as usize) < n => out.push(v as usize),
                _ => {
                    self.errors.push(
                        Diagnostic::error(
                            "E270",
                            format!("target index out of range or not constant (the target has {n} elements)"),
                            ix.span,
                        )
                        .label("bad index")
                        .hint("target indices are constant linear (column-major) element numbers, from 0"),
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    /// A direct matrix whose actions cover only some elements reads 0 in the others.
    fn fill_direct_zeros(&mut self, pending: &mut Vec<Pending>) {
        let mut covered: Vec<(usize, usize)> =
            pending.iter().filter(|p| p.kind != ActionKind::Derivative).map(|p| (p.slot, p.elem)).collect();
        covered.sort();
        covered.dedup();
        let mut slots: Vec<usize> = covered.iter().map(|c| c.0).collect();
        slots.dedup();
        for s in slots {
            let n = self.slots[s].shape().0 * self.slots[s].shape().1;
            for k in 0..n {
                if covered.binary_search(&(s, k)).is_err() {
                    pending.push(Pending {
                        slot: s,
                        elem: k,
                        kind: ActionKind::Add,
                        expr: Expr::Const(0.0),
                        span: self.slots[s].var.map(|v| v.span).unwrap_or_default(),
                        origin: self.slots[s].path.clone(),
                        gate: None,
                    });
                }
            }
        }
    }

    fn constraints(&mut self) -> Vec<Option<Mat>> {
        let mut out = Vec::with_capacity(self.slots.len());
        for s in 0..self.slots.len() {
            let Some((kind, a, b)) = self.slots[s].var.and_then(|v| v.constraint.clone()) else {
                out.push(None);
                continue;
            };
            let scope = self.slots[s].scope;
            let raw = self.slot_mat(s, false);
            let lowered_a = self.lower_text(&a, scope);
            let lowered_b = match &b {
                Some(b) => self.lower_text(b, scope),
                None => None,
            };
            let m = match (kind, lowered_a, lowered_b) {
                (ConstraintKind::Expr, Some(m), _) => self.same_shape(m, &raw, &a),
                (ConstraintKind::Clip, Some(lo), Some(hi)) => {
                    matrix::zip(&[&raw, &lo, &hi], |v| Expr::Call(Func::Clip, v))
                }
                (ConstraintKind::Cycle, Some(lo), Some(hi)) => {
                    matrix::zip(&[&raw, &lo, &hi], |v| Expr::Call(Func::Cycle, v))
                }
                _ => None,
            };
            out.push(m.filter(|m| m.rows == raw.rows && m.cols == raw.cols));
        }
        out
    }

    fn same_shape(&mut self, m: Mat, raw: &Mat, at: &ValueText) -> Option<Mat> {
        if m.is_scalar() && !raw.is_scalar() {
            return Some(Mat { rows: raw.rows, cols: raw.cols, e: vec![m.e[0].clone(); raw.e.len()] });
        }
        if m.rows != raw.rows || m.cols != raw.cols {
            self.mismatch("a constraint must have the shape of its variable", (&m, at.span), (raw, at.span));
            return None;
        }
        Some(m)
    }

    fn events(&mut self, order: &[usize], machines: &mut Vec<(usize, StateMachine)>) -> Vec<Event> {
        let mut out = Vec::new();
        let tree = self.tree;
        for &n in order {
            for ev in &tree.nodes[n].events {
                let m = machines.iter().position(|(node, _)| *node == n).expect("a node with events has a machine");
                if let Some(e) = self.event(ev, n, m, &mut machines[m].1) {
                    out.push(e);
                }
            }
        }
        out
    }

    fn event(&mut self, ev: &super::tree::TEvent, n: usize, m: usize, machine: &mut StateMachine) -> Option<Event> {
        let scope = Scope::Node(n);
        let cond = self.lower_text(&ev.when, scope)?;
        if let Ok(ast) = crate::syntax::parse_expr(&ev.when.text, None, ev.when.span) {
            if !comparisons(&ast) {
                self.errors.push(
                    Diagnostic::error("E227", "an event condition is made of comparisons", ev.when.span)
                        .label("not a comparison")
                        .hint(
                            "Codyn's conditions compare with < <= > >= == and join with && ||: write e.g. `x > 0.25`",
                        ),
                );
                return None;
            }
        }
        if !cond.is_scalar() {
            self.errors.push(
                Diagnostic::error(
                    "E227",
                    format!("an event condition must be a scalar, not {}", cond.shape()),
                    ev.when.span,
                )
                .label("not a scalar"),
            );
            return None;
        }
        let within = match &ev.within {
            Some(w) => {
                let v = self.lower_text(w, scope)?;
                // 0 is Codyn's strictest tolerance: the step is shortened down to the
                // minimum step before the event fires.
                match self.constant_of(&v.e[0]).filter(|x| *x >= 0.0) {
                    Some(x) => Some(x),
                    None => {
                        self.errors.push(
                            Diagnostic::error("E227", "`within` needs a constant that is not negative", w.span)
                                .label("not a constant >= 0"),
                        );
                        return None;
                    }
                }
            }
            None => None,
        };
        let mut sets = Vec::new();
        for (name, value, span) in &ev.sets {
            // A dotted target (`set b.y`, `set "a"."x"`) is a path from the event's node.
            let path: Vec<String> = name.split('.').map(str::to_string).collect();
            let Some(slot) = self.lookup(&path, scope) else {
                self.unknown_name(name, *span, scope);
                continue;
            };
            let target = self.slot_mat(slot, false);
            let v = self.lower_text(value, scope)?;
            if !v.is_scalar() && v.e.len() != target.e.len() {
                self.mismatch("a `set` value must match its variable", (&v, value.span), (&target, *span));
                continue;
            }
            for (k, t) in target.e.iter().enumerate() {
                let Term::Var(id) = t.term() else { unreachable!("slot_mat gives references") };
                sets.push((*id, if v.is_scalar() { v.e[0].clone() } else { v.e[k].clone() }));
            }
        }
        let from = ev.from.as_ref().map(|f| f.iter().map(|s| state_id(machine, s)).collect());
        let to = match &ev.to {
            None => EventTarget::Stay,
            Some(None) => EventTarget::Terminate,
            Some(Some(s)) => EventTarget::State(state_id(machine, s)),
        };
        let condition = codyn_eq(&cond.e[0], within);
        Some(Event { machine: m as u32, from, to, condition, within, sets, span: ev.span })
    }

    /// Final id of each slot's first element.
    fn bases(&self) -> Vec<u32> {
        let mut base = Vec::with_capacity(self.slots.len());
        let mut next = 0u32;
        for s in &self.slots {
            base.push(next);
            let (r, c) = s.shape();
            next += (r * c) as u32;
        }
        base
    }

    fn final_id(&self, provisional: u32, base: &[u32]) -> VarId {
        let (s, k) = self.refs[provisional as usize];
        VarId(base[s] + k as u32)
    }

    /// Replaces provisional references by final ids (each shared node once over the whole
    /// network, so the result shares what the input shared).
    pub fn remap(&self, e: &mut Expr, base: &[u32]) {
        let mut memo = self.remapped.borrow_mut();
        let r = rewrite(e, &mut memo, |n, kids| {
            Some(match n.term() {
                Term::Var(v) => Expr::Var(self.final_id(v.0, base)),
                Term::Deriv(v) => Expr::Deriv(self.final_id(v.0, base)),
                _ => n.with_children(kids),
            })
        });
        *e = r.expect("remapping never stops");
    }

    fn variables(&self, net: &mut Network, pending: &[Pending], constraints: &[Option<Mat>], base: &[u32]) {
        let mut derived = vec![false; self.slots.len()];
        pending.iter().filter(|p| p.kind == ActionKind::Derivative).for_each(|p| derived[p.slot] = true);
        for (s, slot) in self.slots.iter().enumerate() {
            let value = slot.value.clone().unwrap_or_else(|| Mat::scalar(Expr::Const(0.0)));
            let has_deriv = derived[s];
            for (k, expr) in value.e.iter().enumerate() {
                let (r, c) = (k % value.rows, k / value.rows);
                let single = value.is_scalar();
                let path = if single { slot.path.clone() } else { format!("{}[{r},{c}]", slot.path) };
                let element = (!single).then_some(Element {
                    row: r as u32,
                    col: c as u32,
                    rows: value.rows as u32,
                    cols: value.cols as u32,
                });
                let mut expr = expr.clone();
                self.remap(&mut expr, base);
                let mut constraint = constraints[s].as_ref().map(|m| m.e[k].clone());
                if let Some(c) = &mut constraint {
                    self.remap(c, base);
                }
                // The doc lines go to the first element only (a 1000 x 1000 matrix would
                // otherwise copy them a million times).
                let (name, mut flags, span, doc) = match slot.var {
                    Some(v) => (v.name.clone(), v.flags, v.span, if k == 0 { v.doc.clone() } else { Vec::new() }),
                    None => (slot.path.clone(), Flags::default(), crate::source::Span::DUMMY, vec![]),
                };
                flags.integrated |= has_deriv && !flags.discrete;
                net.variables.push(Variable {
                    name,
                    path,
                    node: slot.node,
                    expr,
                    flags,
                    span,
                    doc,
                    element,
                    constraint,
                });
            }
        }
    }
}

/// Whether a condition is comparisons joined by `&&` / `||` (Codyn 7; `!=` accepted too).
fn comparisons(e: &crate::syntax::ast::ExprAst) -> bool {
    use crate::ir::BinOp::*;
    use crate::syntax::ast::ExprKind;
    crate::ir::stack::deep(|| match &e.kind {
        ExprKind::Binary(And | Or, a, b) => comparisons(a) && comparisons(b),
        ExprKind::Binary(Lt | Gt | Le | Ge | Eq | Ne, _, _) => true,
        _ => false,
    })
}

/// The state a machine is in when its node has no `initial-state`.
pub const UNSET: &str = "(unset)";

fn state_id(m: &mut StateMachine, name: &str) -> u32 {
    match m.states.iter().position(|s| s == name) {
        Some(i) => i as u32,
        None => {
            m.states.push(name.to_string());
            (m.states.len() - 1) as u32
        }
    }
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

/// An event's `a == b` as Codyn reads it (codyn-selectors.md 7): it holds when
/// `|a - b| <= within`, and the default tolerance is the largest double, so without `within`
/// it always holds and never turns from false to true (such an event never fires). Rewritten
/// through `&&` and `||` only, where Codyn's condition grammar has it.
fn codyn_eq(e: &Expr, within: Option<f64>) -> Expr {
    deep(|| match e.term() {
        Term::Binary(op @ (BinOp::And | BinOp::Or), a, b) => {
            Expr::Binary(*op, codyn_eq(a, within), codyn_eq(b, within))
        }
        Term::Binary(BinOp::Eq, a, b) => match within {
            None => Expr::Const(1.0),
            Some(eps) => Expr::Binary(
                BinOp::Le,
                Expr::Call(Func::Abs, vec![Expr::Binary(BinOp::Sub, a.clone(), b.clone())]),
                Expr::Const(eps),
            ),
        },
        _ => e.clone(),
    })
}

/// `[r...], [c...]`: the row and column lists of a pairwise target index.
fn pairwise(text: &str) -> Option<(&str, &str)> {
    let t = text.trim();
    let mut depth = 0i32;
    for (i, ch) in t.char_indices() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                let (a, b) = (t[..i].trim(), t[i + 1..].trim());
                let list = |s: &str| s.starts_with('[') && s.ends_with(']');
                return (list(a) && list(b)).then(|| (&a[1..a.len() - 1], &b[1..b.len() - 1]));
            }
            _ => {}
        }
    }
    None
}
