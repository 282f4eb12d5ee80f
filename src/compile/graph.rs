//! Dependency graphs and their evaluation order.
//!
//! Owns: the graph whose nodes are "value of variable v" (node `v`) and "derivative sum of
//! state i" (node `n_vars + i`), with an edge from each node to every node it reads, and a
//! non-recursive Tarjan SCC pass that yields the nodes dependencies-first and exposes cycles.
//! Two graphs are built: the stage graph (states, `t`, `dt`, once and in variables are given)
//! and the init graph (only `t` and `dt` are given).

use super::classify::{Classes, Kind};
use crate::expr::Expr;
use crate::model::network::{Network, VarId};

/// A node of a dependency graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    /// The value of a variable.
    Val(VarId),
    /// The derivative sum of the state with this index.
    DSum(u32),
}

/// A dependency graph over `n_vars + n_states` node ids.
pub struct Graph {
    /// Number of variables (offset of derivative-sum nodes).
    pub n_vars: usize,
    /// Whether a node is computed in this graph (else it is given).
    pub present: Vec<bool>,
    /// The nodes each node reads, in order of appearance, without duplicates.
    pub deps: Vec<Vec<u32>>,
}

impl Graph {
    /// Node id to node.
    pub fn node(&self, id: u32) -> Node {
        let i = id as usize;
        if i < self.n_vars {
            Node::Val(VarId(id))
        } else {
            Node::DSum((i - self.n_vars) as u32)
        }
    }

    /// Node to node id.
    pub fn id(&self, n: Node) -> u32 {
        match n {
            Node::Val(v) => v.0,
            Node::DSum(i) => (self.n_vars as u32) + i,
        }
    }
}

/// The expressions a node is computed from.
pub fn node_exprs<'a>(net: &'a Network, c: &Classes, n: Node) -> Vec<&'a Expr> {
    match n {
        Node::Val(v) => {
            let acts = &c.direct_actions[v.0 as usize];
            if acts.is_empty() {
                vec![&net.var(v).expr]
            } else {
                acts.iter().map(|&a| &net.actions[a].expr).collect()
            }
        }
        Node::DSum(i) => c.deriv_actions[i as usize].iter().map(|&a| &net.actions[a].expr).collect(),
    }
}

/// Builds the stage graph (`init == false`) or the init graph.
pub fn build(net: &Network, c: &Classes, init: bool) -> Graph {
    let n_vars = net.variables.len();
    let total = n_vars + c.states.len();
    let mut present = vec![false; total];
    for (i, k) in c.kind.iter().enumerate() {
        present[i] = match k {
            Kind::Time | Kind::Step => false,
            Kind::Algebraic => true,
            Kind::State(_) | Kind::Once | Kind::Input => init,
        };
    }
    present[n_vars..].iter_mut().for_each(|p| *p = true);
    let mut g = Graph { n_vars, present, deps: vec![Vec::new(); total] };
    for id in 0..total as u32 {
        if !g.present[id as usize] {
            continue;
        }
        let mut deps = Vec::new();
        for e in node_exprs(net, c, g.node(id)) {
            e.visit_vars(&mut |v, deriv| {
                let d = if deriv {
                    c.state_index(v).map(|s| g.id(Node::DSum(s)))
                } else {
                    Some(v.0).filter(|&u| g.present[u as usize])
                };
                if let Some(d) = d {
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
    let mut t = Tarjan { index: vec![u32::MAX; n], low: vec![0; n], on_stack: vec![false; n], stack: Vec::new(), counter: 0 };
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
