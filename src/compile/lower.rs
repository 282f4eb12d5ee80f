//! Lowering a classified, ordered network into a [`Program`].
//!
//! Owns: the slot layout, the per-node code (algebraic value, direct `+=`/`<=` sequence,
//! derivative sum), the selection of nodes per block (init, stage, post), hoisting of
//! invariant algebraic variables into init, and relocation of temporaries and constants.

use super::classify::{Classes, Kind};
use super::emit::{self, Emitter, CONST_TAG, INDEX_MASK, TEMP_TAG};
use super::graph::{node_exprs, Graph, Node};
use super::program::{Block, Instr, Layout, Program, Slot, SpanEntry, StateInfo, Target, DT_SLOT};
use crate::expr::Expr;
use crate::model::network::{ActionKind, Network, VarId};
use crate::source::Span;

/// Node orders (dependencies first) of the two graphs.
pub struct Orders {
    /// The stage graph's order.
    pub stage: Vec<Node>,
    /// The init graph's order.
    pub init: Vec<Node>,
}

/// Builds the program.
pub fn lower(net: &Network, c: &Classes, g: &Graph, orders: &Orders) -> Program {
    let (var_slot, base) = var_slots(net, c);
    let ns = c.states.len() as u32;
    let mut state_of = vec![u32::MAX; net.variables.len()];
    for (i, v) in c.states.iter().enumerate() {
        state_of[v.0 as usize] = i as u32;
    }
    let rands = base;
    let mut em = Emitter::new(&var_slot, &state_of, 2 + ns, rands);
    let varying = varying(net, c, &orders.stage);
    let needed = needed(g);
    let mut init = Block::default();
    let mut stage = Block::default();
    let mut post = Block::default();
    for &n in &orders.init {
        emit_node(&mut em, net, c, n, &mut init);
    }
    for &n in &orders.stage {
        let id = g.id(n) as usize;
        if varying[id] {
            emit_node(&mut em, net, c, n, &mut post);
            if needed[id] {
                emit_node(&mut em, net, c, n, &mut stage);
            }
        }
    }
    let temps = rands + net.rand_count;
    let consts = temps + em.max_temps;
    for b in [&mut init, &mut stage, &mut post] {
        relocate(b, temps, consts);
    }
    let const_values = em.const_values.clone();
    let n_temps = em.max_temps;
    let n_slots = consts + const_values.len() as u32;
    let mut layout = Layout {
        var_slot,
        states: 2,
        n_states: ns,
        derivs: 2 + ns,
        rands,
        n_rands: net.rand_count,
        consts,
        const_values,
        temps,
        n_temps,
        n_slots,
        slot_names: Vec::new(),
    };
    layout.slot_names = slot_names(net, c, &layout);
    let mut stage_reads_dt = false;
    stage.code.iter().for_each(|i| i.for_each_operand(&mut |s| stage_reads_dt |= s == DT_SLOT));
    let states = c.states.iter().map(|&v| state_info(net, c, v)).collect();
    Program { layout, states, init, stage, post, stage_reads_dt, method: net.method }
}

/// Variable slots: t, dt, the states, (their derivative sums), then every other variable in
/// id order. Returns the slots and the first slot after the variables.
fn var_slots(net: &Network, c: &Classes) -> (Vec<Slot>, Slot) {
    let ns = c.states.len() as u32;
    let mut slots = vec![0; net.variables.len()];
    let mut next = 2 + 2 * ns;
    for (i, k) in c.kind.iter().enumerate() {
        slots[i] = match k {
            Kind::Time => 0,
            Kind::Step => 1,
            Kind::State(s) => 2 + s,
            _ => {
                next += 1;
                next - 1
            }
        };
    }
    (slots, next)
}

fn state_info(net: &Network, c: &Classes, v: VarId) -> StateInfo {
    let var = net.var(v);
    StateInfo { var: v, path: var.path.clone(), span: node_span(net, c, Node::DSum(c.state_index(v).unwrap_or(0))) }
}

/// The span reported for a node: its first action, else the variable.
pub fn node_span(net: &Network, c: &Classes, n: Node) -> Span {
    let (acts, v) = match n {
        Node::Val(v) => (&c.direct_actions[v.0 as usize], v),
        Node::DSum(i) => (&c.deriv_actions[i as usize], c.states[i as usize]),
    };
    acts.first().map(|&a| net.actions[a].span).unwrap_or(net.var(v).span)
}

/// Which stage-graph nodes change during a run (read `t`, `dt`, a state, an input, a draw,
/// a derivative, or a changing node). Derivative sums always count as changing.
fn varying(net: &Network, c: &Classes, order: &[Node]) -> Vec<bool> {
    let nv = net.variables.len();
    let mut var = vec![false; nv + c.states.len()];
    for &n in order {
        let id = match n {
            Node::Val(v) => v.0 as usize,
            Node::DSum(i) => {
                var[nv + i as usize] = true;
                continue;
            }
        };
        let mut changes = false;
        for e in node_exprs(net, c, n) {
            changes |= reads_rand(e);
            e.visit_vars(&mut |u, deriv| {
                changes |= deriv
                    || match c.kind[u.0 as usize] {
                        Kind::Time | Kind::Step | Kind::State(_) | Kind::Input => true,
                        Kind::Once => false,
                        Kind::Algebraic => var[u.0 as usize],
                    };
            });
        }
        var[id] = changes;
    }
    var
}

fn reads_rand(e: &Expr) -> bool {
    match e {
        Expr::Rand(_) => true,
        Expr::Const(_) | Expr::Var(_) | Expr::Deriv(_) => false,
        Expr::Unary(_, a) => reads_rand(a),
        Expr::Binary(_, a, b) => reads_rand(a) || reads_rand(b),
        Expr::Cond(x, a, b) => reads_rand(x) || reads_rand(a) || reads_rand(b),
        Expr::Call(_, args) => args.iter().any(reads_rand),
    }
}

/// Nodes the derivative sums depend on (transitively), themselves included.
fn needed(g: &Graph) -> Vec<bool> {
    let mut seen = vec![false; g.deps.len()];
    let mut todo: Vec<u32> = (g.n_vars as u32..g.deps.len() as u32).collect();
    while let Some(n) = todo.pop() {
        if !std::mem::replace(&mut seen[n as usize], true) {
            todo.extend(g.deps[n as usize].iter().copied());
        }
    }
    seen
}

fn emit_node(em: &mut Emitter, net: &Network, c: &Classes, n: Node, b: &mut Block) {
    let start = b.code.len() as u32;
    let target = match n {
        Node::Val(v) => {
            let slot = em.var_slot(v);
            let acts = &c.direct_actions[v.0 as usize];
            if acts.is_empty() {
                em.expr_into(&emit::fold(&net.var(v).expr), slot, &mut b.code);
            } else {
                emit_direct(em, net, acts, slot, &mut b.code);
            }
            Target::Value(v)
        }
        Node::DSum(i) => {
            emit_sum(em, net, &c.deriv_actions[i as usize], 2 + c.states.len() as u32 + i, &mut b.code);
            Target::Derivative(c.states[i as usize])
        }
    };
    em.reset_temps();
    let span = node_span(net, c, n);
    b.spans.push(SpanEntry { start, end: b.code.len() as u32, target, span });
}

/// A direct variable: 0, then each `+=` adds and each `<=` overwrites, in order. Actions
/// before the last `<=` cannot affect the result (expressions have no effects) and are
/// skipped.
fn emit_direct(em: &mut Emitter, net: &Network, acts: &[usize], slot: Slot, code: &mut Vec<Instr>) {
    let last_assign = acts.iter().rposition(|&a| net.actions[a].kind == ActionKind::Assign);
    let rest = match last_assign {
        Some(j) => {
            em.expr_into(&emit::fold(&net.actions[acts[j]].expr), slot, code);
            &acts[j + 1..]
        }
        None => {
            let zero = em.konst(0.0);
            code.push(Instr::Copy { dst: slot, a: zero });
            acts
        }
    };
    for &a in rest {
        accumulate(em, &net.actions[a].expr, slot, code);
        em.reset_temps();
    }
}

/// A derivative sum: the first action, then `+` each further one; 0 without actions.
fn emit_sum(em: &mut Emitter, net: &Network, acts: &[usize], slot: Slot, code: &mut Vec<Instr>) {
    let Some((&first, rest)) = acts.split_first() else {
        let zero = em.konst(0.0);
        code.push(Instr::Copy { dst: slot, a: zero });
        return;
    };
    em.expr_into(&emit::fold(&net.actions[first].expr), slot, code);
    em.reset_temps();
    for &a in rest {
        accumulate(em, &net.actions[a].expr, slot, code);
        em.reset_temps();
    }
}

/// `slot = slot + e` (as `MulAdd` when e is a product).
fn accumulate(em: &mut Emitter, e: &Expr, slot: Slot, code: &mut Vec<Instr>) {
    let e = emit::fold(e);
    if let Some((x, y)) = emit::as_mul(&e) {
        let a = em.operand(x, code);
        let b = em.operand(y, code);
        code.push(Instr::MulAdd { dst: slot, a, b, c: slot });
    } else {
        let x = em.operand(&e, code);
        code.push(Instr::Add { dst: slot, a: slot, b: x });
    }
}

fn relocate(b: &mut Block, temps: Slot, consts: Slot) {
    for ins in &mut b.code {
        ins.map_slots(&mut |s| {
            if s & TEMP_TAG != 0 {
                temps + (s & INDEX_MASK)
            } else if s & CONST_TAG != 0 {
                consts + (s & INDEX_MASK)
            } else {
                s
            }
        });
    }
}

fn slot_names(net: &Network, c: &Classes, l: &Layout) -> Vec<String> {
    let mut names = vec![String::new(); l.n_slots as usize];
    for (i, v) in net.variables.iter().enumerate() {
        names[l.var_slot[i] as usize] = v.path.clone();
    }
    for (i, v) in c.states.iter().enumerate() {
        names[(l.derivs as usize) + i] = format!("{}'", net.var(*v).path);
    }
    for k in 0..l.n_rands {
        names[(l.rands + k) as usize] = format!("rand[{k}]");
    }
    for k in 0..l.n_temps {
        names[(l.temps + k) as usize] = format!("tmp{k}");
    }
    for (k, x) in l.const_values.iter().enumerate() {
        names[l.consts as usize + k] = format!("{x:?}");
    }
    names
}
