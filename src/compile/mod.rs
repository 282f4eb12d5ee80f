//! compile: the flat [`Network`] to a register-machine [`Program`].
//!
//! Owns the pipeline phase between model and vm: classification of variables (states,
//! direct, algebraic, once, in), dependency analysis with algebraic-loop detection, the
//! evaluation order, and lowering to instruction lists. Error codes are listed in [`error`].
//! The result is data only; `vm` executes it and `integrate` drives it.
//!
//! Submodules: [`validate`] (ids, table shapes), [`classify`] (roles), [`graph`]
//! (dependencies, SCCs), [`emit`] (expressions to instructions), [`nodes`] (the code of one
//! graph node), [`tables`] (gates, delays, inputs, matrix operations, events), [`lower`]
//! (layout and blocks), [`disasm`] (the listing). The data types are `ir::program`.

pub(crate) mod classify;
pub(crate) mod disasm;
pub(crate) mod emit;
pub(crate) mod error;
pub(crate) mod graph;
pub(crate) mod lower;
pub(crate) mod nodes;
pub(crate) mod tables;
pub(crate) mod validate;

use crate::diagnostic::Diagnostic;
pub use crate::ir::Program;
use crate::model::network::Network;
use classify::{Classes, Kind};
use graph::{Graph, Node};

/// Compiles a network, reporting every error found.
pub fn compile(net: &Network) -> Result<Program, Vec<Diagnostic>> {
    let c = classify::classify(net)?;
    if net.variables.len() + 2 * c.states.len() + net.rand_count as usize + table_slots(net) >= (1 << 29) {
        return Err(vec![error::malformed("too many variables".into(), crate::source::Span::DUMMY)]);
    }
    let stage_g = graph::build(net, &c, false);
    let stage = graph::sccs(&stage_g);
    let mut errs = Vec::new();
    for comp in stage.iter().filter(|comp| graph::is_cycle(&stage_g, comp)) {
        errs.push(error::algebraic_loop(&members(net, &c, &stage_g, comp)));
    }
    let init_g = graph::build(net, &c, true);
    let init = graph::sccs(&init_g);
    for comp in init.iter().filter(|comp| graph::is_cycle(&init_g, comp)) {
        if comp.iter().any(|&n| is_init_only(&c, init_g.node(n))) {
            errs.push(error::init_cycle(&members(net, &c, &init_g, comp)));
        }
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let flat = |g: &Graph, v: Vec<Vec<u32>>| v.into_iter().flatten().map(|n| g.node(n)).collect();
    let orders = lower::Orders { stage: flat(&stage_g, stage), init: flat(&init_g, init) };
    lower::lower(net, &c, &stage_g, &orders).map_err(|d| vec![d])
}

/// Whether a node is computed only at begin (a state's initial value, once, in).
fn is_init_only(c: &Classes, n: Node) -> bool {
    match n {
        Node::Val(v) => matches!(c.kind[v.0 as usize], Kind::State(_) | Kind::Once | Kind::Input),
        Node::Delay(_) => true,
        Node::DSum(_) | Node::Proj(_) | Node::Mat(_) => false,
    }
}

fn node_name(net: &Network, c: &Classes, n: Node) -> String {
    if let Some((first, _)) = graph::group_of(c, n) {
        let path = &net.var(first).path;
        let whole = path.split_once('[').map_or(path.as_str(), |(p, _)| p);
        return format!("{whole} (all its elements: its constraint reads the whole matrix)");
    }
    match n {
        Node::Val(v) => net.var(v).path.clone(),
        Node::DSum(i) => format!("{}'", net.var(c.states[i as usize]).path),
        Node::Proj(i) => format!("the constraint of {}", net.var(c.states[i as usize]).path),
        Node::Delay(k) => format!("the initial value of delayed#{k}"),
        Node::Mat(b) => format!("{:?}#{b}", net.blocks[b as usize].op).to_lowercase(),
    }
}

/// The members of a cycle, each with one member it depends on.
fn members(net: &Network, c: &Classes, g: &Graph, comp: &[u32]) -> Vec<error::Member> {
    comp.iter()
        .map(|&id| {
            let n = g.node(id);
            let dep = g.deps[id as usize].iter().copied().find(|d| comp.contains(d)).unwrap_or(id);
            error::Member {
                name: node_name(net, c, n),
                span: lower::node_span(net, c, n),
                needs: node_name(net, c, g.node(dep)),
            }
        })
        .collect()
}

/// Slots the tables beside the variables take (an upper bound, for the size check).
fn table_slots(net: &Network) -> usize {
    let mats: usize = net
        .blocks
        .iter()
        .map(|b| (b.rows as usize) * (b.cols as usize) + b.args.iter().map(|a| a.elems.len()).sum::<usize>())
        .sum();
    let inputs: usize = net.inputs.iter().map(|i| i.columns.len()).sum();
    let events: usize = net.events.iter().map(|e| 2 + e.sets.len()).sum();
    mats + inputs + events + 2 * net.delays.len() + net.actions.len()
}
