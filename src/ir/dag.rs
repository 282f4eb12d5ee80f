//! Walks over the expression DAG, each distinct node once and without recursion.
//!
//! Owns: [`post_order`] (every interior node reachable from some roots once, children
//! first; leaves once per use, as they cost nothing to visit again),
//! [`Memo`] and [`rewrite`] (a bottom-up rebuild memoised by node identity, so a node shared
//! k times is rebuilt once and its result shared k times), [`count`] (distinct nodes) and the
//! structural comparison behind `Expr == Expr`. The walks keep an explicit stack, so a chain
//! of any length (a 700 000-term sum) costs heap, not call stack.

use super::expr::Expr;
use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// A hasher for node identities (addresses): one multiply per word, the well-mixed high
/// bits rotated down (addresses are aligned, so their low bits carry nothing).
#[derive(Clone, Copy, Default)]
pub struct IdHasher(u64);

impl Hasher for IdHasher {
    fn write(&mut self, bytes: &[u8]) {
        bytes.iter().for_each(|&b| self.write_u64(b as u64));
    }
    #[inline]
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0 ^ n).wrapping_mul(0xf135_7aea_2e62_a9c5);
    }
    #[inline]
    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64)
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0.rotate_left(26)
    }
}

/// A map keyed by node identity.
pub type IdMap<V> = HashMap<usize, V, BuildHasherDefault<IdHasher>>;
/// A set of node identities.
pub type IdSet = HashSet<usize, BuildHasherDefault<IdHasher>>;

/// Calls `f` on every interior node reachable from `roots` once and on every leaf once per
/// use, children before parents, in the order of a left-to-right depth-first walk.
pub fn post_order(roots: &[Expr], mut f: impl FnMut(&Expr)) {
    let mut seen = IdSet::default();
    let mut stack: Vec<(&Expr, usize)> = Vec::new();
    for r in roots {
        if r.arity() == 0 {
            f(r);
            continue;
        }
        if !seen.insert(r.id()) {
            continue;
        }
        stack.push((r, 0));
        while let Some((e, i)) = stack.last_mut() {
            let e: &Expr = e;
            if let Some(c) = e.child(*i) {
                *i += 1;
                if c.arity() == 0 {
                    f(c);
                } else if !c.is_shared() || seen.insert(c.id()) {
                    stack.push((c, 0));
                }
                continue;
            }
            stack.pop();
            f(e);
        }
    }
}

/// The number of distinct nodes reachable from `roots`.
pub fn count(roots: &[Expr]) -> usize {
    let mut seen = IdSet::default();
    post_order(roots, |e| {
        seen.insert(e.id());
    });
    seen.len()
}

/// The number of distinct interior nodes reachable from `e` (what its code costs).
pub fn interior(e: &Expr) -> usize {
    let mut n = 0;
    post_order(std::slice::from_ref(e), |x| n += usize::from(x.arity() > 0));
    n
}

/// Results of a [`rewrite`] by node identity. Each entry keeps its original node alive, so
/// an identity is never reused by another node while the memo lives and one memo can serve
/// many rewrites with the same rule.
#[derive(Default)]
pub struct Memo {
    done: IdMap<(Expr, Expr)>,
}

impl Memo {
    /// An empty memo.
    pub fn new() -> Memo {
        Memo::default()
    }

    /// The result recorded for `e`.
    pub fn get(&self, e: &Expr) -> Option<&Expr> {
        self.done.get(&e.id()).map(|(_, r)| r)
    }

    /// Records `r` as the result for `e`.
    pub fn put(&mut self, e: &Expr, r: Expr) {
        self.done.insert(e.id(), (e.clone(), r));
    }
}

/// Rebuilds `root` bottom-up: `f` gets each node with its children's results and gives the
/// node's result (or stops the walk with `None`). A shared node (see [`Expr::is_shared`]) is
/// rebuilt once and its result recorded in `memo`; an unshared one has one parent, so it is
/// reached once anyway; leaves are given to `f` once per use.
pub fn rewrite(root: &Expr, memo: &mut Memo, mut f: impl FnMut(&Expr, Vec<Expr>) -> Option<Expr>) -> Option<Expr> {
    if root.arity() == 0 {
        return f(root, Vec::new());
    }
    if let Some(r) = memo.get(root) {
        return Some(r.clone());
    }
    // The results of the children visited so far, in order: each parent takes its own off
    // the top.
    let mut results: Vec<Expr> = Vec::new();
    let mut stack: Vec<(&Expr, usize)> = vec![(root, 0)];
    while let Some((e, i)) = stack.last_mut() {
        let e: &Expr = e;
        if let Some(c) = e.child(*i) {
            *i += 1;
            if c.arity() == 0 {
                results.push(f(c, Vec::new())?);
            } else if let Some(r) = c.is_shared().then(|| memo.get(c)).flatten() {
                results.push(r.clone());
            } else {
                stack.push((c, 0));
            }
            continue;
        }
        stack.pop();
        let kids = results.split_off(results.len() - e.arity());
        let r = f(e, kids)?;
        if e.is_shared() {
            memo.put(e, r.clone());
        }
        results.push(r);
    }
    results.pop()
}

/// Structural equality of two DAGs; each pair of nodes is compared once.
pub fn same_structure(a: &Expr, b: &Expr) -> bool {
    use super::expr::Term::*;
    let mut proven: HashSet<(usize, usize), BuildHasherDefault<IdHasher>> = HashSet::default();
    let mut todo = vec![(a.clone(), b.clone())];
    while let Some((x, y)) = todo.pop() {
        if x.same(&y) || !proven.insert((x.id(), y.id())) {
            continue;
        }
        let leaf_equal = match (x.term(), y.term()) {
            (Const(p), Const(q)) => p == q,
            (Var(p), Var(q)) | (Deriv(p), Deriv(q)) => p == q,
            (Unary(o, _), Unary(p, _)) => o == p,
            (Binary(o, ..), Binary(p, ..)) => o == p,
            (Cond(..), Cond(..)) => true,
            (Call(f, a), Call(g, b)) => f == g && a.len() == b.len(),
            (Rand(p), Rand(q)) | (Delayed(p), Delayed(q)) => p == q,
            (BlockOut(p, q), BlockOut(r, s)) | (Input(p, q), Input(r, s)) => p == r && q == s,
            _ => false,
        };
        if !leaf_equal {
            return false;
        }
        for k in 0..x.arity() {
            todo.push((x.child(k).expect("arity").clone(), y.child(k).expect("arity").clone()));
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{BinOp, VarId};

    /// `x²` squared `n` times: n + 1 distinct nodes for 2^n leaves of the written-out tree.
    fn squares(n: usize) -> Expr {
        let mut e = Expr::Var(VarId(0));
        for _ in 0..n {
            e = Expr::Binary(BinOp::Mul, e.clone(), e);
        }
        e
    }

    #[test]
    fn a_shared_node_is_walked_once() {
        let e = squares(60);
        assert_eq!(count(&[e.clone()]), 61);
        // 60 products once each, the leaf once per use (twice, by the innermost product).
        let mut visits = 0;
        post_order(&[e.clone(), e], |_| visits += 1);
        assert_eq!(visits, 62);
    }

    #[test]
    fn a_rewrite_rebuilds_a_shared_node_once_and_keeps_it_shared() {
        let e = squares(60);
        let mut calls = 0;
        let mut memo = Memo::new();
        let r = rewrite(&e, &mut memo, |n, kids| {
            calls += 1;
            Some(match n.term() {
                crate::ir::expr::Term::Var(_) => Expr::Var(VarId(1)),
                _ => n.with_children(kids),
            })
        })
        .unwrap();
        assert_eq!(calls, 62);
        assert_eq!(count(&[r.clone()]), 62);
        assert!(matches!(r.term(), crate::ir::expr::Term::Binary(_, a, b) if a.same(b)));
    }

    #[test]
    fn equal_structures_compare_equal_without_unfolding() {
        assert_eq!(squares(80), squares(80));
        assert_ne!(squares(80), squares(79));
    }

    #[test]
    fn a_long_chain_drops_without_a_deep_stack() {
        let mut e = Expr::Var(VarId(0));
        for k in 0..1_000_000 {
            e = Expr::Binary(BinOp::Add, e, Expr::Const(k as f64));
        }
        assert_eq!(count(&[e.clone()]), 2_000_001);
        drop(e);
    }
}

/// What makes two nodes the same: the operation and its children's identities.
#[derive(PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Var(u32),
    Deriv(u32),
    Rand(u32),
    Delayed(u32),
    Block(u32, u32),
    Input(u32, u32),
    Unary(super::expr::UnOp, usize),
    Binary(super::expr::BinOp, usize, usize),
    Cond(usize, usize, usize),
    Call(super::builtins::Func, Vec<usize>),
}

/// Hash-consing: `root` with structurally equal nodes merged into one node, so a
/// subexpression written twice (`sin(x) * 2 + sin(x) * 3`) is one shared node that is
/// computed once. Values do not change: the merged nodes are the same pure operations on the
/// same operands (a constant is matched by its bits, a draw by its number). Linear in the
/// distinct nodes of `root`.
pub fn hashcons(root: &Expr) -> Expr {
    use super::expr::Term;
    if root.arity() == 0 {
        return root.clone();
    }
    let mut table: HashMap<Key, Expr, BuildHasherDefault<IdHasher>> = HashMap::default();
    let mut memo = Memo::new();
    let r = rewrite(root, &mut memo, |e, kids| {
        let id = |i: usize| kids[i].id();
        let key = match e.term() {
            Term::Const(v) => Key::Const(v.to_bits()),
            Term::Var(v) => Key::Var(v.0),
            Term::Deriv(v) => Key::Deriv(v.0),
            Term::Rand(k) => Key::Rand(*k),
            Term::Delayed(k) => Key::Delayed(*k),
            Term::BlockOut(b, k) => Key::Block(*b, *k),
            Term::Input(k, c) => Key::Input(*k, *c),
            Term::Unary(op, _) => Key::Unary(*op, id(0)),
            Term::Binary(op, ..) => Key::Binary(*op, id(0), id(1)),
            Term::Cond(..) => Key::Cond(id(0), id(1), id(2)),
            Term::Call(f, _) => Key::Call(*f, kids.iter().map(Expr::id).collect()),
        };
        Some(
            table.entry(key).or_insert_with(|| if kids.is_empty() { e.clone() } else { e.with_children(kids) }).clone(),
        )
    });
    r.unwrap_or_else(|| root.clone())
}

#[cfg(test)]
mod hashcons_tests {
    use super::*;
    use crate::ir::expr::BinOp;
    use crate::ir::{Func, VarId};

    #[test]
    fn equal_subtrees_become_one_node() {
        let x = || Expr::Var(VarId(0));
        let s = || Expr::Call(Func::lookup("sin").unwrap().0, vec![x()]);
        let e = Expr::Binary(
            BinOp::Add,
            Expr::Binary(BinOp::Mul, s(), Expr::Const(2.0)),
            Expr::Binary(BinOp::Mul, s(), Expr::Const(3.0)),
        );
        assert_eq!(count(std::slice::from_ref(&e)), 9);
        let h = hashcons(&e);
        // x, sin(x), 2, 3, the two products and the sum: sin(x) and x once each.
        assert_eq!(count(std::slice::from_ref(&h)), 7);
        assert!(h == e, "the same structure");
        let (a, b) = (h.child(0).unwrap(), h.child(1).unwrap());
        assert!(a.child(0).unwrap().same(b.child(0).unwrap()));
        // Constants match by their bits: 0.0 and -0.0 stay apart.
        let z = Expr::Binary(BinOp::Add, Expr::Const(0.0), Expr::Const(-0.0));
        let hz = hashcons(&z);
        assert!(!hz.child(0).unwrap().same(hz.child(1).unwrap()));
    }
}
