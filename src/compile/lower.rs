//! Lowering a classified, ordered network into a [`Program`].
//!
//! Owns: the slot layout, the selection of nodes per block (init, stage, post), hoisting of
//! invariant nodes into init, and relocation of temporaries and constants. The code of one
//! node is in [`super::nodes`]; the tables beside the variables in [`super::tables`].

use super::classify::{Classes, Kind};
use super::emit::{Emitter, CONST_TAG, INDEX_MASK, PIN_TAG, TEMP_TAG};
use super::graph::{group_of, node_exprs, visit_reads, Graph, Node, Read};
use super::nodes::{emit_node, Ctx};
use super::tables;
use crate::diagnostic::Diagnostic;
use crate::ir::program::{Block, Layout, MachineInfo, Program, Slot, StateInfo, DT_SLOT};
use crate::ir::VarId;
use crate::model::network::Network;

pub use super::nodes::node_span;

/// Node orders (dependencies first) of the two graphs.
pub struct Orders {
    /// The stage graph's order.
    pub stage: Vec<Node>,
    /// The init graph's order.
    pub init: Vec<Node>,
}

/// Builds the program.
pub fn lower(net: &Network, c: &Classes, g: &Graph, orders: &Orders) -> Result<Program, Diagnostic> {
    let (var_slot, mut next) = var_slots(net, c);
    let mut tabs = tables::layout(net, &var_slot, &mut next);
    let ns = c.states.len() as u32;
    let mut state_of = vec![u32::MAX; net.variables.len()];
    for (i, v) in c.states.iter().enumerate() {
        state_of[v.0 as usize] = i as u32;
    }
    let rands = next;
    let mut em = Emitter::new(&var_slot, &state_of, 2 + ns, rands);
    em.delay_slot = tabs.delays.iter().map(|d| d.value).collect();
    em.mat_out = tabs.mats.iter().map(|m| m.out).collect();
    em.input_base = tabs.inputs.iter().map(|i| i.base).collect();
    let cx = Ctx {
        net,
        c,
        gate: tabs.gate_of_action.clone(),
        mat_args: tabs.mat_args.clone(),
        delay_slot: em.delay_slot.clone(),
        derivs: 2 + ns,
    };
    let varying = varying(net, c, g, &orders.stage);
    let needed = needed(g);
    let (mut init, mut stage, mut post) = (Block::default(), Block::default(), Block::default());
    let budget = |n: Node, blocks: [&Block; 3]| {
        let total = blocks.iter().map(|b| b.code.len() as u64).sum::<u64>();
        let limit = net.limits.instructions;
        (total <= limit).then_some(()).ok_or_else(|| super::error::budget(total, limit, node_span(net, c, n)))
    };
    for &n in &orders.init {
        emit_node(&mut em, &cx, n, &mut init);
        budget(n, [&init, &stage, &post])?;
    }
    for &n in &orders.stage {
        let id = g.id(n) as usize;
        if varying[id] {
            emit_node(&mut em, &cx, n, &mut post);
            if needed[id] {
                emit_node(&mut em, &cx, n, &mut stage);
            }
            budget(n, [&init, &stage, &post])?;
        }
    }
    let mut probe = tables::probe(&mut em, net, &tabs);
    tables::fire_blocks(&mut em, net, &mut tabs);
    let temps = rands + net.rand_count;
    let pins = temps + em.max_temps;
    let consts = pins + em.max_pins;
    for b in
        [&mut init, &mut stage, &mut post, &mut probe].into_iter().chain(tabs.events.iter_mut().map(|e| &mut e.fire))
    {
        relocate(b, temps, pins, consts);
    }
    let const_values = em.const_values.clone();
    let n_temps = em.max_temps + em.max_pins;
    let n_slots = consts + const_values.len() as u32;
    let mut layout = Layout {
        var_slot,
        states: 2,
        n_states: ns,
        n_discrete: c.n_discrete,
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
    layout.slot_names = slot_names(net, c, &layout, &tabs);
    let mut stage_reads_dt = false;
    stage.code.iter().for_each(|i| i.for_each_operand(&mut |s| stage_reads_dt |= s == DT_SLOT));
    let states = c.states.iter().map(|&v| state_info(net, c, v)).collect();
    let machines = net.machines.iter().map(|m| MachineInfo { states: m.states.clone(), initial: m.initial }).collect();
    Ok(Program {
        layout,
        states,
        init,
        stage,
        post,
        probe,
        machines,
        gates: tabs.gates,
        events: tabs.events,
        delays: tabs.delays,
        inputs: tabs.inputs,
        mats: tabs.mats,
        stage_reads_dt,
        method: net.method,
    })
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
    let span = node_span(net, c, Node::DSum(c.state_index(v).unwrap_or(0)));
    StateInfo { var: v, path: var.path.clone(), span, discrete: var.flags.discrete }
}

/// Which stage-graph nodes change during a run: they read `t`, `dt`, a state, an input, a
/// variable an event sets, a draw, a delay, a file input, a derivative, a changing node, or
/// have gated actions. Derivative sums and projections always count as changing.
fn varying(net: &Network, c: &Classes, g: &Graph, order: &[Node]) -> Vec<bool> {
    let mut var = vec![false; g.deps.len()];
    for &n in order {
        let id = g.id(n) as usize;
        let gated = |v: u32| c.direct_actions[v as usize].iter().any(|&a| net.actions[a].gate.is_some());
        let mut changes = match (n, group_of(c, n)) {
            (Node::DSum(_) | Node::Proj(_), _) => true,
            (Node::Val(v), None) => gated(v.0),
            // A matrix group: computed whole by its first element.
            (Node::Val(v), Some((first, _))) if v != first => var[first.0 as usize],
            (Node::Val(_), Some((first, len))) => (first.0..first.0 + len).any(gated),
            _ => false,
        };
        for (e, _) in node_exprs(net, c, n) {
            visit_reads(e, &mut |r| {
                changes |= match r {
                    Read::Var(u) if c.set_target[u.0 as usize] => true,
                    Read::Var(u) => match c.kind[u.0 as usize] {
                        Kind::Time | Kind::Step | Kind::State(_) | Kind::Input => true,
                        Kind::Once => false,
                        Kind::Algebraic => var[u.0 as usize],
                    },
                    Read::Block(b) => var[g.id(Node::Mat(b)) as usize],
                    Read::Deriv(_) | Read::Delayed(_) | Read::Rand | Read::Input => true,
                };
            });
        }
        var[id] = changes;
    }
    var
}

/// Nodes the derivative sums depend on (transitively), themselves included.
fn needed(g: &Graph) -> Vec<bool> {
    let mut seen = vec![false; g.deps.len()];
    let mut todo: Vec<u32> = (g.n_vars as u32..(g.n_vars + g.n_states) as u32).collect();
    while let Some(n) = todo.pop() {
        if !std::mem::replace(&mut seen[n as usize], true) {
            todo.extend(g.deps[n as usize].iter().copied());
        }
    }
    seen
}

fn relocate(b: &mut Block, temps: Slot, pins: Slot, consts: Slot) {
    for ins in &mut b.code {
        ins.map_slots(&mut |s| {
            if s & PIN_TAG == PIN_TAG {
                pins + (s & INDEX_MASK)
            } else if s & TEMP_TAG != 0 {
                temps + (s & INDEX_MASK)
            } else if s & CONST_TAG != 0 {
                consts + (s & INDEX_MASK)
            } else {
                s
            }
        });
    }
}

fn slot_names(net: &Network, c: &Classes, l: &Layout, t: &tables::Tables) -> Vec<String> {
    let mut names = vec![String::new(); l.n_slots as usize];
    let mut name = |s: Slot, n: String| names[s as usize] = n;
    for (i, v) in net.variables.iter().enumerate() {
        name(l.var_slot[i], v.path.clone());
    }
    for (i, v) in c.states.iter().enumerate() {
        name(l.derivs + i as u32, format!("{}'", net.var(*v).path));
    }
    for (k, gc) in t.gates.iter().enumerate() {
        name(gc.slot, format!("gate{k}"));
    }
    for (k, d) in t.delays.iter().enumerate() {
        name(d.value, format!("delayed{k}"));
        name(d.record, format!("delayed{k}.record"));
    }
    for (k, inp) in t.inputs.iter().enumerate() {
        (0..inp.columns.len() as u32).for_each(|j| name(inp.base + j, format!("input{k}[{j}]")));
    }
    for (k, m) in t.mats.iter().enumerate() {
        for (a, &(base, r, cc)) in m.args.iter().enumerate() {
            (0..r * cc).for_each(|j| name(base + j, format!("mat{k}.arg{a}[{j}]")));
        }
        (0..m.rows * m.cols).for_each(|j| name(m.out + j, format!("mat{k}[{j}]")));
    }
    for (k, e) in t.events.iter().enumerate() {
        name(e.cond, format!("event{k}.cond"));
        name(e.dist, format!("event{k}.dist"));
        for (j, &(src, _)) in e.sets.iter().enumerate() {
            name(src, format!("event{k}.set{j}"));
        }
    }
    for k in 0..l.n_rands {
        name(l.rands + k, format!("rand[{k}]"));
    }
    for k in 0..l.n_temps {
        name(l.temps + k, format!("tmp{k}"));
    }
    for (k, x) in l.const_values.iter().enumerate() {
        name(l.consts + k as u32, format!("{x:?}"));
    }
    names
}
