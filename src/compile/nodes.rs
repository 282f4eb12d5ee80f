//! The code of one graph node: an algebraic value, a direct `+=`/`<=` sequence (with state
//! gates and the fallback to the variable's own expression), a derivative sum, a constraint
//! projection, a delay's initial value or a matrix operation's argument gathering.
//!
//! Owns the instruction patterns of gated actions: a gated term is computed, then kept by a
//! `Select` on its gate slot, so an inactive action contributes nothing (not even a NaN).
//! Ungated networks get exactly the code they had before gates existed.

use super::classify::Classes;
use super::emit::{self, Emitter};
use super::graph::{group_of, has_ungated, member_node, Node};
use crate::ir::program::{Block, Instr, Slot, SpanEntry, Target};
use crate::ir::{Expr, VarId};
use crate::model::network::{ActionKind, Network};
use crate::source::Span;

/// What node code needs besides the emitter.
pub struct Ctx<'a> {
    /// The network.
    pub net: &'a Network,
    /// Its classification.
    pub c: &'a Classes,
    /// The gate slot of every action (None: always active).
    pub gate: Vec<Option<Slot>>,
    /// First argument slot of every argument of every matrix operation.
    pub mat_args: Vec<Vec<Slot>>,
    /// Slot of each delay's value.
    pub delay_slot: Vec<Slot>,
    /// First derivative-sum slot.
    pub derivs: Slot,
}

/// The span reported for a node: its first action, else the variable (or the delay, the
/// matrix operation).
pub fn node_span(net: &Network, c: &Classes, n: Node) -> Span {
    let (acts, v) = match n {
        Node::Val(v) => (&c.direct_actions[v.0 as usize], v),
        Node::DSum(i) => (&c.deriv_actions[i as usize], c.states[i as usize]),
        Node::Proj(i) => return net.var(c.states[i as usize]).span,
        Node::Delay(k) => return net.delays[k as usize].span,
        Node::Mat(b) => return net.blocks[b as usize].span,
    };
    acts.first().map(|&a| net.actions[a].span).unwrap_or(net.var(v).span)
}

/// Appends the code of node `n` to `b`.
pub fn emit_node(em: &mut Emitter, cx: &Ctx, n: Node, b: &mut Block) {
    let start = b.code.len() as u32;
    let (net, c) = (cx.net, cx.c);
    let target = match (n, group_of(c, n)) {
        (Node::Val(_) | Node::Proj(_), Some(group)) => {
            emit_group(em, cx, n, group, b);
            Target::Value(group.0)
        }
        (Node::Val(v), None) => {
            emit_raw(em, cx, v, &mut b.code);
            if let Some(k) = &net.var(v).constraint {
                em.expr_into(k, em.var_slot(v), &mut b.code);
            }
            Target::Value(v)
        }
        (Node::DSum(i), _) => {
            emit_sum(em, cx, &c.deriv_actions[i as usize], cx.derivs + i, &mut b.code);
            Target::Derivative(c.states[i as usize])
        }
        (Node::Proj(i), _) => {
            let v = c.states[i as usize];
            if let Some(k) = &net.var(v).constraint {
                em.expr_into(k, em.var_slot(v), &mut b.code);
            }
            Target::Value(v)
        }
        (Node::Delay(k), _) => {
            em.expr_into(&net.delays[k as usize].initial, cx.delay_slot[k as usize], &mut b.code);
            Target::Delay(k)
        }
        (Node::Mat(m), _) => {
            for (arg, &base) in net.blocks[m as usize].args.iter().zip(&cx.mat_args[m as usize]) {
                for (j, e) in arg.elems.iter().enumerate() {
                    em.expr_into(e, base + j as u32, &mut b.code);
                    em.reset_temps();
                }
            }
            b.calls.push((b.code.len() as u32, m));
            Target::Mat(m)
        }
    };
    em.reset_temps();
    let span = node_span(net, c, n);
    b.spans.push(SpanEntry { start, end: b.code.len() as u32, target, span });
}

/// The unconstrained value of `v` into its slot: its expression, or its direct actions.
fn emit_raw(em: &mut Emitter, cx: &Ctx, v: VarId, code: &mut Vec<Instr>) {
    let slot = em.var_slot(v);
    let acts = &cx.c.direct_actions[v.0 as usize];
    if acts.is_empty() {
        em.expr_into(&cx.net.var(v).expr, slot, code);
    } else {
        emit_direct(em, cx, acts, &cx.net.var(v).expr, slot, code);
    }
    em.reset_temps();
}

/// A matrix whose constraint reads other elements, computed whole by its first element's
/// node (the other elements' nodes emit nothing): every element's unconstrained value (for a
/// value node; a projection starts from the states), then every element's constraint into a
/// temporary, then the assignments, so each constraint reads the matrix unconstrained.
fn emit_group(em: &mut Emitter, cx: &Ctx, n: Node, (first, len): (VarId, u32), b: &mut Block) {
    if member_node(cx.c, n, first) != n {
        return;
    }
    let members = (first.0..first.0 + len).map(VarId);
    if matches!(n, Node::Val(_)) {
        members.clone().for_each(|v| emit_raw(em, cx, v, &mut b.code));
    }
    let temps: Vec<(Slot, Slot)> = members.clone().map(|v| (em.var_slot(v), em.temp())).collect();
    for (v, &(_, t)) in members.zip(&temps) {
        if let Some(k) = &cx.net.var(v).constraint {
            em.expr_into(k, t, &mut b.code);
        }
    }
    b.code.extend(temps.into_iter().map(|(slot, t)| Instr::Copy { dst: slot, a: t }));
}

/// A direct variable: 0, then each active `+=` adds and each active `<=` overwrites, in
/// order. Actions before the last ungated `<=` cannot affect the result (expressions have no
/// effects) and are skipped. Without any ungated action, the variable's own expression
/// applies while no action is active (reference 3.2).
fn emit_direct(em: &mut Emitter, cx: &Ctx, acts: &[usize], own: &Expr, slot: Slot, code: &mut Vec<Instr>) {
    let net = cx.net;
    let last_assign = acts.iter().rposition(|&a| net.actions[a].kind == ActionKind::Assign && cx.gate[a].is_none());
    let rest = match last_assign {
        Some(j) => {
            em.expr_into(&net.actions[acts[j]].expr, slot, code);
            &acts[j + 1..]
        }
        None => {
            let zero = em.konst(0.0);
            code.push(Instr::Copy { dst: slot, a: zero });
            acts
        }
    };
    for &a in rest {
        let e = &net.actions[a].expr;
        match (cx.gate[a], net.actions[a].kind) {
            (None, _) => accumulate(em, e, slot, code),
            (Some(g), ActionKind::Assign) => {
                let x = em.operand(e, code);
                code.push(Instr::Select { dst: slot, c: g, a: x, b: slot });
            }
            (Some(g), _) => gated_add(em, g, e, slot, code),
        }
        em.reset_temps();
    }
    if !has_ungated(net, acts) {
        let any = em.temp();
        let mut gates = acts.iter().filter_map(|&a| cx.gate[a]);
        let first = gates.next().unwrap_or(slot);
        code.push(Instr::Copy { dst: any, a: first });
        for g in gates {
            code.push(Instr::Or { dst: any, a: any, b: g });
        }
        let f = em.operand(own, code);
        code.push(Instr::Select { dst: slot, c: any, a: slot, b: f });
        em.reset_temps();
    }
}

/// `slot = gate ? slot + e : slot`.
fn gated_add(em: &mut Emitter, g: Slot, e: &Expr, slot: Slot, code: &mut Vec<Instr>) {
    let x = em.operand(e, code);
    let sum = em.temp();
    code.push(Instr::Add { dst: sum, a: slot, b: x });
    code.push(Instr::Select { dst: slot, c: g, a: sum, b: slot });
}

/// A derivative sum: the first action, then `+` each further one; 0 without actions.
/// Gated actions add only while active.
fn emit_sum(em: &mut Emitter, cx: &Ctx, acts: &[usize], slot: Slot, code: &mut Vec<Instr>) {
    let net = cx.net;
    let rest = match acts.split_first() {
        Some((&first, rest)) if cx.gate[first].is_none() => {
            em.expr_into(&net.actions[first].expr, slot, code);
            em.reset_temps();
            rest
        }
        _ => {
            let zero = em.konst(0.0);
            code.push(Instr::Copy { dst: slot, a: zero });
            acts
        }
    };
    for &a in rest {
        match cx.gate[a] {
            None => accumulate(em, &net.actions[a].expr, slot, code),
            Some(g) => gated_add(em, g, &net.actions[a].expr, slot, code),
        }
        em.reset_temps();
    }
}

/// `slot = slot + e` (as `MulAdd` when e is a product).
fn accumulate(em: &mut Emitter, e: &Expr, slot: Slot, code: &mut Vec<Instr>) {
    let e = em.fold(e);
    if let Some((x, y)) = emit::as_mul(&e) {
        let a = em.operand(x, code);
        let b = em.operand(y, code);
        code.push(Instr::MulAdd { dst: slot, a, b, c: slot });
    } else {
        let x = em.operand(&e, code);
        code.push(Instr::Add { dst: slot, a: slot, b: x });
    }
}
