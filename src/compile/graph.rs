//! Dependency graphs and their evaluation order.
//!
//! Owns: the graph whose nodes are "value of variable v", "derivative sum of state i",
//! "projection of state i through its constraint", "initial value of delay k" and "matrix
//! operation b" ([`Node`]), with an edge from each node to every node it reads, and a
//! non-recursive Tarjan SCC pass that yields the nodes dependencies-first and exposes cycles.
//! Two graphs are built: the stage graph (states, `t`, `dt`, once and in variables, delays,
//! inputs and gates are given; a read of a constrained state goes through its projection)
//! and the init graph (only `t`, `dt`, inputs and gates are given).

use super::classify::{Classes, Kind};
use crate::ir::dag::post_order;
use crate::ir::{Expr, Term, VarId};
use crate::model::network::Network;

/// A node of a dependency graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    /// The value of a variable (for a state in the init graph: its constrained initial value).
    Val(VarId),
    /// The derivative sum of the state with this index.
    DSum(u32),
    /// The projection of a constrained state through its constraint (stage graph only).
    Proj(u32),
    /// The `initial` value of a delay buffer (init graph only).
    Delay(u32),
    /// A whole-matrix operation.
    Mat(u32),
}

/// What an expression reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Read {
    /// A variable's value.
    Var(VarId),
    /// A state's derivative.
    Deriv(VarId),
    /// A delay buffer's value.
    Delayed(u32),
    /// An element of a matrix operation's result.
    Block(u32),
    /// A draw.
    Rand,
    /// A file-input column.
    Input,
}

/// Calls `f` on every read of `e`, in order of first appearance (a shared node once).
pub fn visit_reads(e: &Expr, f: &mut impl FnMut(Read)) {
    post_order(std::slice::from_ref(e), |n| match n.term() {
        Term::Var(v) => f(Read::Var(*v)),
        Term::Deriv(v) => f(Read::Deriv(*v)),
        Term::Rand(_) => f(Read::Rand),
        Term::Delayed(k) => f(Read::Delayed(*k)),
        Term::BlockOut(b, _) => f(Read::Block(*b)),
        Term::Input(..) => f(Read::Input),
        _ => {}
    })
}

/// A dependency graph over node ids: variables, then derivative sums, projections, delays
/// and matrix operations.
pub struct Graph {
    /// Number of variables (offset of derivative-sum nodes).
    pub n_vars: usize,
    /// Number of states.
    pub n_states: usize,
    /// Number of delays.
    pub n_delays: usize,
    /// Whether this is the init graph.
    pub init: bool,
    /// Whether a node is computed in this graph (else it is given).
    pub present: Vec<bool>,
    /// The nodes each node reads, in order of appearance, without duplicates.
    pub deps: Vec<Vec<u32>>,
}

impl Graph {
    /// Node id to node.
    pub fn node(&self, id: u32) -> Node {
        let i = id as usize;
        let (nv, ns, nd) = (self.n_vars, self.n_states, self.n_delays);
        if i < nv {
            Node::Val(VarId(id))
        } else if i < nv + ns {
            Node::DSum((i - nv) as u32)
        } else if i < nv + 2 * ns {
            Node::Proj((i - nv - ns) as u32)
        } else if i < nv + 2 * ns + nd {
            Node::Delay((i - nv - 2 * ns) as u32)
        } else {
            Node::Mat((i - nv - 2 * ns - nd) as u32)
        }
    }

    /// Node to node id.
    pub fn id(&self, n: Node) -> u32 {
        let (nv, ns, nd) = (self.n_vars as u32, self.n_states as u32, self.n_delays as u32);
        match n {
            Node::Val(v) => v.0,
            Node::DSum(i) => nv + i,
            Node::Proj(i) => nv + ns + i,
            Node::Delay(k) => nv + 2 * ns + k,
            Node::Mat(b) => nv + 2 * ns + nd + b,
        }
    }

    /// The node a read depends on, if it is computed in this graph. `own` is the range of
    /// variables whose constraint is being read (their raw values are not dependencies).
    fn read_node(&self, c: &Classes, r: Read, own: Option<Own>) -> Option<u32> {
        let id = match r {
            Read::Var(u) if own.is_some_and(|(first, len)| (first.0..first.0 + len).contains(&u.0)) => return None,
            Read::Var(u) => match c.state_index(u) {
                Some(s) if !self.init => self.id(Node::Proj(s)),
                _ => u.0,
            },
            Read::Deriv(u) => self.id(Node::DSum(c.state_index(u)?)),
            Read::Delayed(k) => self.id(Node::Delay(k)),
            Read::Block(b) => self.id(Node::Mat(b)),
            Read::Rand | Read::Input => return None,
        };
        Some(id).filter(|&i| self.present[i as usize])
    }
}

/// The variables a constraint may read unconstrained: its own, or its whole matrix group.
pub type Own = (VarId, u32);

/// The group of a value or projection node: (first element, size), if it is one.
pub fn group_of(c: &Classes, n: Node) -> Option<(VarId, u32)> {
    match n {
        Node::Val(v) => c.group[v.0 as usize],
        Node::Proj(i) => c.group[c.states[i as usize].0 as usize],
        _ => None,
    }
}

/// The same kind of node for another variable of a group.
pub fn member_node(c: &Classes, n: Node, v: VarId) -> Node {
    match (n, c.state_index(v)) {
        (Node::Proj(_), Some(i)) => Node::Proj(i),
        _ => Node::Val(v),
    }
}

/// Whether a direct variable has an action that is always active.
pub fn has_ungated(net: &Network, acts: &[usize]) -> bool {
    acts.iter().any(|&a| net.actions[a].gate.is_none())
}

/// The expressions a node is computed from, each with the variables whose raw values it may
/// read without depending on them (a constraint's own variable, or its matrix group). The
/// first element of a group is computed from every element's expressions; the others from
/// none (they depend on the first, see [`build`]).
pub fn node_exprs<'a>(net: &'a Network, c: &Classes, n: Node) -> Vec<(&'a Expr, Option<Own>)> {
    match group_of(c, n) {
        Some((first, len)) if member_node(c, n, first) == n => (first.0..first.0 + len)
            .flat_map(|v| own_exprs(net, c, member_node(c, n, VarId(v)), (first, len)))
            .collect(),
        Some(_) => Vec::new(),
        None => match n {
            Node::Val(v) => own_exprs(net, c, n, (v, 1)),
            Node::Proj(i) => own_exprs(net, c, n, (c.states[i as usize], 1)),
            _ => plain_exprs(net, c, n),
        },
    }
}

fn own_exprs<'a>(net: &'a Network, c: &Classes, n: Node, own: Own) -> Vec<(&'a Expr, Option<Own>)> {
    let mut out = Vec::new();
    let v = match n {
        Node::Val(v) => {
            let direct = &c.direct_actions[v.0 as usize];
            out.extend(direct.iter().map(|&a| (&net.actions[a].expr, None)));
            if !has_ungated(net, direct) {
                out.push((&net.var(v).expr, None));
            }
            v
        }
        Node::Proj(i) => c.states[i as usize],
        _ => return plain_exprs(net, c, n),
    };
    out.extend(net.var(v).constraint.iter().map(|e| (e, Some(own))));
    out
}

fn plain_exprs<'a>(net: &'a Network, c: &Classes, n: Node) -> Vec<(&'a Expr, Option<Own>)> {
    match n {
        Node::DSum(i) => c.deriv_actions[i as usize].iter().map(|&a| (&net.actions[a].expr, None)).collect(),
        Node::Delay(k) => vec![(&net.delays[k as usize].initial, None)],
        Node::Mat(b) => net.blocks[b as usize].args.iter().flat_map(|a| a.elems.iter()).map(|e| (e, None)).collect(),
        Node::Val(_) | Node::Proj(_) => Vec::new(),
    }
}

/// Builds the stage graph (`init == false`) or the init graph.
pub fn build(net: &Network, c: &Classes, init: bool) -> Graph {
    let (n_vars, n_states, n_delays) = (net.variables.len(), c.states.len(), net.delays.len());
    let total = n_vars + 2 * n_states + n_delays + net.blocks.len();
    let mut g = Graph { n_vars, n_states, n_delays, init, present: vec![false; total], deps: vec![Vec::new(); total] };
    for id in 0..total as u32 {
        g.present[id as usize] = match g.node(id) {
            Node::Val(v) => match c.kind[v.0 as usize] {
                Kind::Time | Kind::Step => false,
                Kind::Algebraic => true,
                Kind::State(_) | Kind::Once | Kind::Input => init,
            },
            Node::DSum(_) | Node::Mat(_) => true,
            Node::Proj(i) => !init && net.var(c.states[i as usize]).constraint.is_some(),
            Node::Delay(_) => init,
        };
    }
    for id in 0..total as u32 {
        if !g.present[id as usize] {
            continue;
        }
        let mut deps = Vec::new();
        let n = g.node(id);
        if let Some((first, _)) = group_of(c, n) {
            let head = g.id(member_node(c, n, first));
            if head != id {
                deps.push(head);
            }
        }
        for (e, own) in node_exprs(net, c, n) {
            visit_reads(e, &mut |r| {
                if let Some(d) = g.read_node(c, r, own) {
                    if !deps.contains(&d) {
                        deps.push(d);
                    }
                }
            });
        }
        g.deps[id as usize] = deps;
    }
    g
}

/// Strongly connected components of the present nodes, dependencies first (every node comes
/// after all nodes it reads, except within its own component).
pub fn sccs(g: &Graph) -> Vec<Vec<u32>> {
    let n = g.deps.len();
    let mut t =
        Tarjan { index: vec![u32::MAX; n], low: vec![0; n], on_stack: vec![false; n], stack: Vec::new(), counter: 0 };
    let mut out = Vec::new();
    for root in 0..n as u32 {
        if g.present[root as usize] && t.index[root as usize] == u32::MAX {
            t.run(g, root, &mut out);
        }
    }
    out
}

struct Tarjan {
    index: Vec<u32>,
    low: Vec<u32>,
    on_stack: Vec<bool>,
    stack: Vec<u32>,
    counter: u32,
}

impl Tarjan {
    fn visit(&mut self, v: u32) {
        self.index[v as usize] = self.counter;
        self.low[v as usize] = self.counter;
        self.counter += 1;
        self.stack.push(v);
        self.on_stack[v as usize] = true;
    }

    fn run(&mut self, g: &Graph, root: u32, out: &mut Vec<Vec<u32>>) {
        self.visit(root);
        let mut call: Vec<(u32, usize)> = vec![(root, 0)];
        while let Some(top) = call.last_mut() {
            let (v, ei) = *top;
            let vu = v as usize;
            if let Some(&w) = g.deps[vu].get(ei) {
                top.1 += 1;
                let wu = w as usize;
                if self.index[wu] == u32::MAX {
                    self.visit(w);
                    call.push((w, 0));
                } else if self.on_stack[wu] {
                    self.low[vu] = self.low[vu].min(self.index[wu]);
                }
                continue;
            }
            call.pop();
            if let Some(&(p, _)) = call.last() {
                self.low[p as usize] = self.low[p as usize].min(self.low[vu]);
            }
            if self.low[vu] == self.index[vu] {
                out.push(self.pop_component(v));
            }
        }
    }

    fn pop_component(&mut self, v: u32) -> Vec<u32> {
        let mut comp = Vec::new();
        while let Some(w) = self.stack.pop() {
            self.on_stack[w as usize] = false;
            comp.push(w);
            if w == v {
                break;
            }
        }
        comp.sort_unstable();
        comp
    }
}

/// Whether a component is a cycle (several nodes, or one node reading itself).
pub fn is_cycle(g: &Graph, comp: &[u32]) -> bool {
    comp.len() > 1 || g.deps[comp[0] as usize].contains(&comp[0])
}
