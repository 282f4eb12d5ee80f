//! The tables beside the variables: gates, delays, file inputs, matrix operations and events.
//!
//! Owns: their slot layout (after the variable slots), the probe block (values recorded by
//! `delayed` buffers, every event's condition and signed distance), each event's fire block,
//! and the signed distance of a condition (positive when true; reference 1.13: every
//! comparison `a < b` becomes `b - a`, `&&` the minimum, `||` the maximum).

use super::emit::Emitter;
use crate::ir::program::{Block, DelayCode, EventCode, GateCode, InputCode, Logic, MatCode, Slot, SpanEntry, Target};
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, Func, Term, UnOp};
use crate::model::network::{Gate, Network};

/// The tables with their slots (event fire blocks are still empty).
pub struct Tables {
    /// Distinct gates.
    pub gates: Vec<GateCode>,
    /// The gate slot of every action.
    pub gate_of_action: Vec<Option<Slot>>,
    /// Delays.
    pub delays: Vec<DelayCode>,
    /// File inputs.
    pub inputs: Vec<InputCode>,
    /// Matrix operations.
    pub mats: Vec<MatCode>,
    /// First slot of every argument of every matrix operation.
    pub mat_args: Vec<Vec<Slot>>,
    /// Events.
    pub events: Vec<EventCode>,
}

fn take(next: &mut Slot, n: u32) -> Slot {
    *next += n;
    *next - n
}

/// Lays the tables out from slot `next` on (advancing it).
pub fn layout(net: &Network, var_slot: &[Slot], next: &mut Slot) -> Tables {
    let mut gates: Vec<GateCode> = Vec::new();
    let mut gate_of_action = Vec::with_capacity(net.actions.len());
    for a in &net.actions {
        gate_of_action.push(a.gate.as_ref().map(|g| gate_slot(&mut gates, g, next)));
    }
    let delays = net
        .delays
        .iter()
        .map(|d| DelayCode {
            delay: d.delay,
            per_step: d.per_step,
            value: take(next, 1),
            record: take(next, 1),
            span: d.span,
        })
        .collect();
    let inputs = net
        .inputs
        .iter()
        .map(|i| InputCode {
            times: i.times.clone(),
            columns: i.columns.clone(),
            interpolate: i.interpolate,
            repeat: i.repeat,
            base: take(next, i.columns.len() as u32),
        })
        .collect();
    let mut mats = Vec::new();
    let mut mat_args = Vec::new();
    for b in &net.blocks {
        let args: Vec<(Slot, u32, u32)> =
            b.args.iter().map(|a| (take(next, a.rows * a.cols), a.rows, a.cols)).collect();
        mat_args.push(args.iter().map(|a| a.0).collect());
        let out = take(next, b.rows * b.cols);
        mats.push(MatCode { op: b.op, args, out, rows: b.rows, cols: b.cols, span: b.span });
    }
    let events = net
        .events
        .iter()
        .map(|e| EventCode {
            machine: e.machine,
            from: e.from.clone(),
            to: e.to.clone(),
            within: e.within,
            strict: strict(&e.condition),
            cond: take(next, 1),
            dist: take(next, 1),
            logic: {
                let mut out = Vec::new();
                logic(&e.condition, &mut |_| take(next, 1), &mut out);
                out
            },
            fire: Block::default(),
            sets: e.sets.iter().map(|(v, _)| (take(next, 1), var_slot[v.0 as usize])).collect(),
            span: e.span,
        })
        .collect();
    Tables { gates, gate_of_action, delays, inputs, mats, mat_args, events }
}

fn gate_slot(gates: &mut Vec<GateCode>, g: &Gate, next: &mut Slot) -> Slot {
    let mut states = g.states.clone();
    states.sort_unstable();
    states.dedup();
    if let Some(x) = gates.iter().find(|x| x.machine == g.machine && x.states == states) {
        return x.slot;
    }
    let slot = take(next, 1);
    gates.push(GateCode { machine: g.machine, states, slot });
    slot
}

fn emit_one(em: &mut Emitter, e: &Expr, dst: Slot, target: Target, span: crate::source::Span, b: &mut Block) {
    let start = b.code.len() as u32;
    em.expr_into(e, dst, &mut b.code);
    em.reset_temps();
    b.spans.push(SpanEntry { start, end: b.code.len() as u32, target, span });
}

/// The probe block: delay records, then each event's condition and distance.
pub fn probe(em: &mut Emitter, net: &Network, t: &Tables) -> Block {
    let mut b = Block::default();
    for (k, (d, dc)) in net.delays.iter().zip(&t.delays).enumerate() {
        emit_one(em, &d.expr, dc.record, Target::Delay(k as u32), d.span, &mut b);
    }
    for (k, (e, ec)) in net.events.iter().zip(&t.events).enumerate() {
        emit_one(em, &e.condition, ec.cond, Target::Event(k as u32), e.span, &mut b);
        emit_one(em, &distance(&e.condition), ec.dist, Target::Event(k as u32), e.span, &mut b);
        let mut leaves = Vec::new();
        logic(
            &e.condition,
            &mut |x| {
                leaves.push(x.clone());
                0
            },
            &mut Vec::new(),
        );
        let slots = ec.logic.iter().filter_map(|l| if let Logic::Leaf(s) = l { Some(*s) } else { None });
        for (x, slot) in leaves.iter().zip(slots) {
            emit_one(em, x, slot, Target::Event(k as u32), e.span, &mut b);
        }
    }
    b
}

/// The postfix `&&` / `||` structure of a condition; `leaf` is called on every other part,
/// left to right, and gives its slot.
fn logic(e: &Expr, leaf: &mut dyn FnMut(&Expr) -> Slot, out: &mut Vec<Logic>) {
    deep(|| match e.term() {
        Term::Binary(op @ (BinOp::And | BinOp::Or), a, b) => {
            logic(a, leaf, out);
            logic(b, leaf, out);
            out.push(if *op == BinOp::And { Logic::And } else { Logic::Or });
        }
        _ => out.push(Logic::Leaf(leaf(e))),
    })
}

/// Fills every event's fire block: each set value into its source slot.
pub fn fire_blocks(em: &mut Emitter, net: &Network, t: &mut Tables) {
    for (k, (e, ec)) in net.events.iter().zip(t.events.iter_mut()).enumerate() {
        for ((_, x), &(src, _)) in e.sets.iter().zip(&ec.sets) {
            emit_one(em, x, src, Target::Event(k as u32), e.span, &mut ec.fire);
        }
    }
}

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, a, b)
}

/// Whether a condition has a strict comparison (`<`, `>`), at its top or under `&&`/`||`.
fn strict(e: &Expr) -> bool {
    match e.term() {
        Term::Binary(BinOp::Lt | BinOp::Gt, ..) => true,
        Term::Binary(BinOp::And | BinOp::Or, a, b) => strict(a) || strict(b),
        _ => false,
    }
}

/// The signed distance of a condition: positive when it holds, crossing 0 where it changes.
pub fn distance(e: &Expr) -> Expr {
    deep(|| distance_here(e))
}

fn distance_here(e: &Expr) -> Expr {
    let abs = |x: Expr| Expr::Call(Func::Abs, vec![x]);
    match e.term() {
        Term::Binary(BinOp::Lt | BinOp::Le, a, b) => bin(BinOp::Sub, b.clone(), a.clone()),
        Term::Binary(BinOp::Gt | BinOp::Ge, a, b) => bin(BinOp::Sub, a.clone(), b.clone()),
        Term::Binary(BinOp::Eq, a, b) => Expr::Unary(UnOp::Neg, abs(bin(BinOp::Sub, a.clone(), b.clone()))),
        Term::Binary(BinOp::Ne, a, b) => abs(bin(BinOp::Sub, a.clone(), b.clone())),
        Term::Binary(BinOp::And, a, b) => Expr::Call(Func::Min, vec![distance(a), distance(b)]),
        Term::Binary(BinOp::Or, a, b) => Expr::Call(Func::Max, vec![distance(a), distance(b)]),
        Term::Unary(UnOp::Not, a) => Expr::Unary(UnOp::Neg, distance(a)),
        _ => Expr::Cond(e.clone(), Expr::Const(1.0), Expr::Const(-1.0)),
    }
}
