//! `delete SEL` and `delete { SEL ... }` (codyn-selectors.md 1.5): removes what each selector
//! selects from the scope object.
//!
//! Owns: removal from the tree being built. A node goes with its subtree and every edge that
//! touches it; an edge, a variable, an action, a function, an event or an interface entry is
//! taken out of its owner. Later statements no longer see what was removed (a later
//! `node "n"` makes a new node). Removed edges are emptied (no variables, no actions) and
//! unlisted, so nothing downstream sees them; removed nodes are unlinked from their parent,
//! so the walk from the network does not reach them.

use super::build::Builder;
use super::tree::{Obj, Target};
use crate::syntax::ast::MultiSel;
use std::collections::BTreeSet;

impl Builder<'_> {
    pub(super) fn delete(&mut self, sels: &[MultiSel], t: Target) {
        let this = match t {
            Target::Node(n) => Obj::Node(n),
            Target::Edge(e) => Obj::Edge(e),
        };
        let mut chosen: BTreeSet<Obj> = BTreeSet::new();
        for m in sels {
            for sel in &m.items {
                chosen.extend(self.run_selector(sel, this).into_iter().map(|e| e.obj));
            }
        }
        // Parts of objects first, each owner's from the last index down (indices shift).
        for o in chosen.iter().rev() {
            self.remove_part(*o);
        }
        let nodes: Vec<usize> =
            chosen.iter().filter_map(|o| if let Obj::Node(n) = o { Some(*n) } else { None }).collect();
        let edges: Vec<usize> =
            chosen.iter().filter_map(|o| if let Obj::Edge(e) = o { Some(*e) } else { None }).collect();
        self.remove_nodes(&nodes);
        for e in edges {
            self.remove_edge(e);
        }
    }

    fn remove_part(&mut self, o: Obj) {
        match o {
            Obj::Var(t, k) => self.tree.vars_mut(t).remove(k),
            Obj::Action(t, k) => {
                if k < self.tree.actions_mut(t).len() {
                    self.tree.actions_mut(t).remove(k);
                    self.tree.reindex_actions(t);
                }
            }
            Obj::Func(n, k) => drop(self.tree.nodes[n].functions.remove(k)),
            Obj::Event(n, k) => drop(self.tree.nodes[n].events.remove(k)),
            Obj::Iface(n, k) => drop(self.tree.nodes[n].interfaces.remove(k)),
            _ => {}
        }
    }

    /// Unlinks nodes (never the network) with their subtrees, and empties their edges.
    fn remove_nodes(&mut self, nodes: &[usize]) {
        let mut gone: BTreeSet<usize> = BTreeSet::new();
        let mut stack: Vec<usize> = nodes.iter().copied().filter(|&n| n != 0).collect();
        while let Some(n) = stack.pop() {
            if gone.insert(n) {
                stack.extend(self.tree.nodes[n].children.iter().copied());
            }
        }
        if gone.is_empty() {
            return;
        }
        for &n in nodes.iter().filter(|&&n| n != 0) {
            let Some(p) = self.tree.nodes[n].parent else { continue };
            let name = self.tree.nodes[n].name.clone();
            self.tree.unlink_child(p, n, &name);
        }
        let touching: Vec<usize> = (0..self.tree.edges.len())
            .filter(|&e| {
                let x = &self.tree.edges[e];
                gone.contains(&x.from) || gone.contains(&x.to) || gone.contains(&x.scope)
            })
            .collect();
        for e in touching {
            self.remove_edge(e);
        }
    }

    fn remove_edge(&mut self, e: usize) {
        let (scope, name) = (self.tree.edges[e].scope, self.tree.edges[e].name.clone());
        let x = &mut self.tree.edges[e];
        x.vars = Default::default();
        x.actions.clear();
        self.tree.reindex_actions(Target::Edge(e));
        self.tree.nodes[scope].objs.retain(|o| *o != Obj::Edge(e));
        self.tree.edge_names.remove(&(scope, name));
    }
}
