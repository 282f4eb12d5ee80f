//! Name resolution: the object tree to the flat [`Network`].
//!
//! Owns: variable ids (t = 0, dt = 1, then nodes depth-first in creation order, then edge-local
//! variables), lookup rules (a node looks at its own variables, then each ancestor, then `t`
//! and `dt`, then constants; an edge at its own variables, its input node, then its enclosing
//! scopes; `input.x`/`output.x` and `child.x` explicitly), built-in calls with arity checks,
//! and `rand` draw numbering.

use super::tree::{TVar, Tree, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::expr::{BinOp, Expr, Func};
use crate::model::network::*;
use crate::source::Span;
use crate::syntax::ast::{ExprAst, ExprKind};

/// The value of a named constant (reference 2.2).
pub fn constant(name: &str) -> Option<f64> {
    Some(match name {
        "pi" | "PI" | "π" => std::f64::consts::PI,
        "e" | "E" => std::f64::consts::E,
        "nan" | "NaN" | "NAN" => f64::NAN,
        "inf" | "Inf" | "INF" | "∞" => f64::INFINITY,
        _ => return None,
    })
}

#[derive(Clone, Copy)]
enum Scope {
    Node(usize),
    Edge(usize),
}

struct Resolver<'t> {
    tree: &'t Tree,
    node_vars: Vec<Vec<(String, VarId)>>,
    edge_vars: Vec<Vec<(String, VarId)>>,
    rand_count: u32,
    errors: Vec<Diagnostic>,
}

/// Flattens the tree and resolves every expression.
pub fn network(tree: &Tree, method: Method, declared: bool, doc: Vec<String>) -> Result<Network, Vec<Diagnostic>> {
    let mut r = Resolver { tree, node_vars: vec![Vec::new(); tree.nodes.len()], edge_vars: vec![Vec::new(); tree.edges.len()], rand_count: 0, errors: vec![] };
    let order = dfs(tree);
    let mut nodes = Vec::new();
    let mut node_id = vec![NodeId(0); tree.nodes.len()];
    for &n in &order {
        node_id[n] = NodeId(nodes.len() as u32);
        let t = &tree.nodes[n];
        nodes.push(Node { path: tree.path(n), parent: t.parent.map(|p| node_id[p]), span: t.span, doc: t.doc.clone() });
    }
    let mut slots: Vec<(Scope, &TVar, String, NodeId)> = Vec::new();
    for &n in &order {
        for v in &tree.nodes[n].vars {
            let path = join(&tree.path(n), &v.name);
            slots.push((Scope::Node(n), v, path, node_id[n]));
        }
    }
    for (e, edge) in tree.edges.iter().enumerate() {
        for v in &edge.vars {
            let path = join(&join(&tree.path(edge.scope), &edge.name), &v.name);
            slots.push((Scope::Edge(e), v, path, node_id[edge.scope]));
        }
    }
    for (i, (scope, v, _, _)) in slots.iter().enumerate() {
        let id = VarId(i as u32 + 2);
        match scope {
            Scope::Node(n) => r.node_vars[*n].push((v.name.clone(), id)),
            Scope::Edge(e) => r.edge_vars[*e].push((v.name.clone(), id)),
        }
    }
    let mut variables = vec![builtin("t"), builtin("dt")];
    for (scope, v, path, node) in &slots {
        let expr = match &v.value {
            Some(vt) => r.expr(vt, *scope),
            None => Expr::Const(0.0),
        };
        variables.push(Variable { name: v.name.clone(), path: path.clone(), node: *node, expr, flags: v.flags, span: v.span, doc: v.doc.clone() });
    }
    let actions = r.actions(&order);
    if !r.errors.is_empty() {
        return Err(r.errors);
    }
    Ok(Network { nodes, variables, actions, method, method_declared: declared, rand_count: r.rand_count, doc })
}

fn builtin(name: &str) -> Variable {
    Variable { name: name.into(), path: name.into(), node: NodeId(0), expr: Expr::Const(0.0), flags: Flags::default(), span: Span::DUMMY, doc: vec![] }
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() { b.to_string() } else { format!("{a}.{b}") }
}

fn dfs(tree: &Tree) -> Vec<usize> {
    let mut out = Vec::new();
    let mut stack = vec![0usize];
    while let Some(n) = stack.pop() {
        out.push(n);
        stack.extend(tree.nodes[n].children.iter().rev());
    }
    out
}

impl Resolver<'_> {
    fn actions(&mut self, order: &[usize]) -> Vec<Action> {
        let mut out = Vec::new();
        for &n in order {
            let origin = |t: &str| join(&self.tree.path(n), t);
            for a in &self.tree.nodes[n].actions {
                let o = origin(&a.target);
                if let Some(act) = self.action(a, n, Scope::Node(n), o) {
                    out.push(act);
                }
            }
        }
        for (e, edge) in self.tree.edges.iter().enumerate() {
            let origin = join(&self.tree.path(edge.scope), &edge.name);
            for a in &edge.actions {
                if let Some(act) = self.action(a, edge.to, Scope::Edge(e), origin.clone()) {
                    out.push(act);
                }
            }
        }
        out
    }

    fn action(&mut self, a: &super::tree::TAction, out_node: usize, scope: Scope, origin: String) -> Option<Action> {
        let target = self.node_vars[out_node].iter().find(|(n, _)| *n == a.target).map(|(_, id)| *id);
        let Some(target) = target else {
            let names: Vec<&str> = self.node_vars[out_node].iter().map(|(n, _)| n.as_str()).collect();
            let node = self.tree.path(out_node);
            let node = if node.is_empty() { "the network".to_string() } else { format!("node `{node}`") };
            let mut d = Diagnostic::error("E224", format!("`{}` is not a variable of {node}", a.target), a.span).label("unknown action target");
            d.hint = did_you_mean(&a.target, names).or(Some(format!("define `{} = 0` in the output node first", a.target)));
            self.errors.push(d);
            return None;
        };
        let expr = self.expr(&a.value, scope);
        Some(Action { target, kind: a.kind, expr, span: a.span, origin })
    }

    fn expr(&mut self, vt: &ValueText, scope: Scope) -> Expr {
        match crate::syntax::parse_expr(&vt.text, vt.base, vt.span) {
            Ok(ast) => self.lower(&ast, scope),
            Err(d) => {
                self.errors.push(d);
                Expr::Const(0.0)
            }
        }
    }

    fn lower(&mut self, e: &ExprAst, scope: Scope) -> Expr {
        match &e.kind {
            ExprKind::Num(v) => Expr::Const(*v),
            ExprKind::Name(path) => self.name(path, e.span, scope),
            ExprKind::Unary(op, a) => Expr::Unary(*op, Box::new(self.lower(a, scope))),
            ExprKind::Binary(op, a, b) => Expr::Binary(*op, Box::new(self.lower(a, scope)), Box::new(self.lower(b, scope))),
            ExprKind::Cond(c, a, b) => Expr::Cond(Box::new(self.lower(c, scope)), Box::new(self.lower(a, scope)), Box::new(self.lower(b, scope))),
            ExprKind::Square(a) => {
                let a = self.lower(a, scope);
                Expr::Binary(BinOp::Mul, Box::new(a.clone()), Box::new(a))
            }
            ExprKind::Prime(inner) => match &inner.kind {
                ExprKind::Name(path) => match self.lookup(path, scope) {
                    Some(v) => Expr::Deriv(v),
                    None => self.name(path, inner.span, scope),
                },
                _ => {
                    self.errors.push(Diagnostic::error("E223", "the time derivative of an expression is not supported yet", e.span)
                        .label("derivative of an expression")
                        .hint("only a state's derivative `x'` can be read in this version"));
                    Expr::Const(0.0)
                }
            },
            ExprKind::Call(f, args) => self.call(f, args, e.span, scope),
        }
    }

    fn call(&mut self, f: &str, args: &[ExprAst], span: Span, scope: Scope) -> Expr {
        let lowered: Vec<Expr> = args.iter().map(|a| self.lower(a, scope)).collect();
        if f == "rand" {
            if lowered.len() > 2 {
                self.arity(f, 0, 2, args.len(), span);
                return Expr::Const(0.0);
            }
            let draw = Expr::Rand(self.rand_count);
            self.rand_count += 1;
            let mut it = lowered.into_iter();
            return match (it.next(), it.next()) {
                (None, _) => draw,
                (Some(b), None) => Expr::Call(Func::Lerp, vec![draw, Expr::Const(0.0), b]),
                (Some(a), Some(b)) => Expr::Call(Func::Lerp, vec![draw, a, b]),
            };
        }
        let Some((func, lo, hi)) = Func::lookup(f) else {
            let mut d = Diagnostic::error("E222", format!("unknown function `{f}`"), span).label("not a built-in function");
            d.hint = match f {
                "log" => Some("Codyn has `ln` (natural logarithm) and `log10`".into()),
                "mod" => Some("use the `%` operator (floored modulo)".into()),
                _ => did_you_mean(f, Func::NAMES.iter().copied()),
            };
            self.errors.push(d);
            return Expr::Const(0.0);
        };
        if lowered.len() < lo || lowered.len() > hi {
            self.arity(f, lo, hi, lowered.len(), span);
            return Expr::Const(0.0);
        }
        Expr::Call(func, lowered)
    }

    fn arity(&mut self, f: &str, lo: usize, hi: usize, got: usize, span: Span) {
        let want = if lo == hi { format!("{lo}") } else { format!("{lo} to {hi}") };
        let mut d = Diagnostic::error("E221", format!("`{f}` takes {want} argument(s), {got} given"), span).label("wrong number of arguments");
        if matches!(f, "min" | "max" | "hypot") && got > 2 {
            d = d.hint(format!("as in Codyn, nest the calls: `{f}(a, {f}(b, c))`"));
        }
        self.errors.push(d);
    }

    fn name(&mut self, path: &[String], span: Span, scope: Scope) -> Expr {
        if let Some(v) = self.lookup(path, scope) {
            return Expr::Var(v);
        }
        if path.len() == 1 {
            if let Some(c) = constant(&path[0]) {
                return Expr::Const(c);
            }
        }
        let written = path.join(".");
        let visible = self.visible(scope);
        let mut d = Diagnostic::error("E220", format!("unknown name `{written}`"), span).label("not defined in this scope");
        d.hint = did_you_mean(&written, visible.iter().map(|s| s.as_str()));
        if d.hint.is_none() && path.len() == 1 && Func::lookup(&written).is_some() {
            d.hint = Some(format!("`{written}` is a function: call it as `{written}(...)`"));
        }
        self.errors.push(d);
        Expr::Const(0.0)
    }

    fn chain(&self, n: usize) -> Vec<usize> {
        let mut out = vec![n];
        let mut cur = self.tree.nodes[n].parent;
        while let Some(p) = cur {
            out.push(p);
            cur = self.tree.nodes[p].parent;
        }
        out
    }

    fn var_in(&self, n: usize, name: &str) -> Option<VarId> {
        self.node_vars[n].iter().find(|(v, _)| v == name).map(|(_, id)| *id)
    }

    fn lookup(&self, path: &[String], scope: Scope) -> Option<VarId> {
        let (chain, first): (Vec<usize>, Option<VarId>) = match scope {
            Scope::Node(n) => (self.chain(n), None),
            Scope::Edge(e) => {
                let edge = &self.tree.edges[e];
                if path.len() >= 2 && (path[0] == "input" || path[0] == "output") {
                    let n = if path[0] == "input" { edge.from } else { edge.to };
                    return self.down(n, &path[1..]);
                }
                let local = (path.len() == 1).then(|| self.edge_vars[e].iter().find(|(v, _)| *v == path[0]).map(|(_, id)| *id)).flatten();
                let from = (path.len() == 1).then(|| self.var_in(edge.from, &path[0])).flatten();
                (self.chain(edge.scope), local.or(from))
            }
        };
        if first.is_some() {
            return first;
        }
        for n in chain {
            if let Some(v) = self.down(n, path) {
                return Some(v);
            }
        }
        match path {
            [one] if one == "t" => Some(Network::TIME),
            [one] if one == "dt" => Some(Network::DT),
            _ => None,
        }
    }

    /// `a.b.x` from node `n`: child a, its child b, variable x.
    fn down(&self, n: usize, path: &[String]) -> Option<VarId> {
        let (last, nodes) = path.split_last()?;
        let mut cur = n;
        for p in nodes {
            cur = self.tree.child(cur, p)?;
        }
        self.var_in(cur, last)
    }

    fn visible(&self, scope: Scope) -> Vec<String> {
        let mut names = vec!["t".to_string(), "dt".to_string()];
        let n = match scope {
            Scope::Node(n) => n,
            Scope::Edge(e) => {
                names.extend(self.edge_vars[e].iter().map(|(v, _)| v.clone()));
                let edge = &self.tree.edges[e];
                names.extend(self.node_vars[edge.from].iter().map(|(v, _)| v.clone()));
                names.extend(self.node_vars[edge.from].iter().map(|(v, _)| format!("input.{v}")));
                names.extend(self.node_vars[edge.to].iter().map(|(v, _)| format!("output.{v}")));
                edge.scope
            }
        };
        for c in self.chain(n) {
            names.extend(self.node_vars[c].iter().map(|(v, _)| v.clone()));
            for &ch in &self.tree.nodes[c].children {
                names.extend(self.node_vars[ch].iter().map(|(v, _)| format!("{}.{v}", self.tree.nodes[ch].name)));
            }
        }
        names
    }
}
