//! Name resolution and scalarization: the object tree to the flat [`Network`].
//!
//! Owns: slots (one per tree variable, plus `t` and `dt`), their static shapes (inferred from
//! their expressions, on demand, in dependency order), lookup rules (a node looks at its own
//! variables, then each ancestor, then `t` and `dt`, then constants; an edge at its own
//! variables, its input node, then its enclosing scopes; `input.x`/`output.x` and `child.x`
//! explicitly), and the final id layout: t = 0, dt = 1, then every variable's elements in
//! column-major order, variables depth-first in creation order, then edge-local variables.
//! Expressions are lowered by `lower.rs`; actions, constraints and events by `assemble.rs`.

use super::limits::{self, Limits};
use super::matrix::Mat;
use super::tree::{TVar, Tree, ValueText};
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::dag::Memo;
use crate::ir::Expr;
use crate::model::network::*;
use crate::source::Span;
use std::collections::HashMap;

/// Unknown-name errors that get a "did you mean" hint (the rest are listed without).
const HINTED_ERRORS: usize = 20;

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

/// Where an expression is resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// In a node.
    Node(usize),
    /// In an edge.
    Edge(usize),
}

/// Resolution progress of a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Status {
    Todo,
    Busy,
    Done,
}

/// One variable (all its elements) while resolving.
pub(super) struct Slot<'t> {
    pub scope: Scope,
    pub var: Option<&'t TVar>,
    pub path: String,
    pub node: NodeId,
    pub status: Status,
    pub value: Option<Mat>,
}

impl Slot<'_> {
    pub fn shape(&self) -> (usize, usize) {
        self.value.as_ref().map(|m| (m.rows, m.cols)).unwrap_or((1, 1))
    }
}

/// The resolver's state.
pub(super) struct Resolver<'t> {
    pub tree: &'t Tree,
    pub slots: Vec<Slot<'t>>,
    pub node_vars: Vec<Vec<(String, usize)>>,
    pub edge_vars: Vec<Vec<(String, usize)>>,
    /// Each edge by its scope and id.
    pub edge_ids: HashMap<(usize, &'t str), usize>,
    /// Provisional element references: `Expr::Var(VarId(i))` means element `refs[i].1` of
    /// slot `refs[i].0` until [`Resolver::remap`] gives final ids.
    pub refs: Vec<(usize, usize)>,
    pub rand_count: u32,
    pub errors: super::errors::Errors,
    pub blocks: Vec<Block>,
    pub delays: Vec<Delay>,
    /// Parameters of the user functions being inlined, innermost last.
    pub locals: Vec<Vec<(String, Mat)>>,
    pub node_id: Vec<NodeId>,
    /// Each node's variables by name (index into `node_vars`, first declaration).
    pub var_index: Vec<HashMap<String, usize>>,
    /// The loading budgets.
    pub limits: Limits,
    /// Expression nodes built so far (the `expr_nodes` budget).
    pub built: u64,
    /// Scalar variables resolved so far (the `variables` budget).
    pub variables: u64,
    /// Whether a budget error was reported (the rest of the build stops short).
    pub over: bool,
    /// Time derivatives of slot elements already taken (None: it had none).
    pub derivs: HashMap<(usize, usize), Option<Expr>>,
    /// Derivatives of expression nodes already taken.
    pub dmemo: Memo,
    /// Nodes already given final ids (`assemble`'s remapping).
    pub remapped: std::cell::RefCell<Memo>,
}

/// Flattens the tree and resolves every expression.
pub fn network(
    tree: &Tree,
    method: Method,
    declared: bool,
    doc: Vec<String>,
    limits: Limits,
) -> Result<Network, Vec<Diagnostic>> {
    let order = dfs(tree);
    let mut nodes = Vec::new();
    let mut node_id = vec![NodeId(0); tree.nodes.len()];
    for &n in &order {
        node_id[n] = NodeId(nodes.len() as u32);
        let t = &tree.nodes[n];
        nodes.push(Node { path: tree.path(n), parent: t.parent.map(|p| node_id[p]), span: t.span, doc: t.doc.clone() });
    }
    let mut r = Resolver {
        tree,
        slots: Vec::new(),
        node_vars: vec![Vec::new(); tree.nodes.len()],
        edge_vars: vec![Vec::new(); tree.edges.len()],
        edge_ids: tree.edges.iter().enumerate().map(|(i, e)| ((e.scope, e.name.as_str()), i)).collect(),
        refs: Vec::new(),
        rand_count: 0,
        errors: Default::default(),
        blocks: vec![],
        delays: vec![],
        locals: vec![],
        node_id,
        var_index: vec![HashMap::new(); tree.nodes.len()],
        limits,
        built: 0,
        variables: 0,
        over: false,
        derivs: HashMap::new(),
        dmemo: Memo::new(),
        remapped: Default::default(),
    };
    r.collect_slots(&order);
    for s in 0..r.slots.len() {
        if r.over {
            break;
        }
        r.resolve_slot(s);
    }
    if !r.errors.is_empty() {
        return Err(std::mem::take(&mut r.errors).into_diagnostics(|t| super::errors::place(tree, t)));
    }
    let mut net = Network { nodes, method, method_declared: declared, doc, limits, ..Network::default() };
    r.assemble(&order, &mut net);
    if !r.errors.is_empty() {
        return Err(std::mem::take(&mut r.errors).into_diagnostics(|t| super::errors::place(tree, t)));
    }
    Ok(net)
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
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

impl<'t> Resolver<'t> {
    fn collect_slots(&mut self, order: &[usize]) {
        for name in ["t", "dt"] {
            let value = Some(Mat::scalar(Expr::Const(0.0)));
            self.slots.push(Slot {
                scope: Scope::Node(0),
                var: None,
                path: name.into(),
                node: NodeId(0),
                status: Status::Done,
                value,
            });
        }
        let tree = self.tree;
        for &n in order {
            for v in &tree.nodes[n].vars {
                let id = self.slots.len();
                let k = self.node_vars[n].len();
                self.var_index[n].entry(v.name.clone()).or_insert(k);
                self.node_vars[n].push((v.name.clone(), id));
                let path = join(&tree.path(n), &v.name);
                self.slots.push(Slot {
                    scope: Scope::Node(n),
                    var: Some(v),
                    path,
                    node: self.node_id[n],
                    status: Status::Todo,
                    value: None,
                });
            }
        }
        for (e, edge) in tree.edges.iter().enumerate() {
            for v in &edge.vars {
                let id = self.slots.len();
                self.edge_vars[e].push((v.name.clone(), id));
                let path = join(&join(&tree.path(edge.scope), &edge.name), &v.name);
                self.slots.push(Slot {
                    scope: Scope::Edge(e),
                    var: Some(v),
                    path,
                    node: self.node_id[edge.scope],
                    status: Status::Todo,
                    value: None,
                });
            }
        }
    }

    /// Lowers a slot's expression (once), which fixes its shape. A slot met again while it is
    /// being lowered is part of a loop: it is read as a scalar, and compile reports the loop.
    pub fn resolve_slot(&mut self, s: usize) {
        if self.slots[s].status != Status::Todo {
            return;
        }
        self.slots[s].status = Status::Busy;
        let (scope, var) = (self.slots[s].scope, self.slots[s].var);
        self.errors.enter(match scope {
            Scope::Node(n) => super::tree::Target::Node(n),
            Scope::Edge(e) => super::tree::Target::Edge(e),
        });
        let saved = std::mem::take(&mut self.locals);
        let value = match (var.and_then(|v| v.fixed.clone()), var.and_then(|v| v.value.as_ref())) {
            (Some(fixed), _) => Mat::scalar(fixed),
            (None, Some(vt)) => self.lower_text(vt, scope).unwrap_or_else(|| Mat::scalar(Expr::Const(0.0))),
            (None, None) => Mat::scalar(Expr::Const(0.0)),
        };
        self.locals = saved;
        self.slots[s].value = Some(value);
        self.slots[s].status = Status::Done;
        self.count_variables(s);
        self.errors.leave();
    }

    /// Charges `n` expression nodes about to be built at `span`; None (with E282, once) when
    /// that goes over the `expr_nodes` budget.
    pub fn charge(&mut self, n: u64, span: Span) -> Option<()> {
        self.built = self.built.saturating_add(n);
        if self.built <= self.limits.expr_nodes {
            return Some(());
        }
        if !self.over {
            let d = limits::exceeded("expr_nodes", "expression nodes", self.built, self.limits.expr_nodes, span);
            self.errors.push(d);
            self.over = true;
        }
        None
    }

    /// Checks that a `rows` x `cols` matrix fits the `matrix_elements` budget, before it is
    /// made; None (with E280) when it does not.
    pub fn fits(&mut self, rows: usize, cols: usize, span: Span) -> Option<()> {
        let n = (rows as u64).saturating_mul(cols as u64);
        if n <= self.limits.matrix_elements {
            return Some(());
        }
        let what = format!("elements of a {rows}x{cols} matrix");
        let d = limits::exceeded("matrix_elements", &what, n, self.limits.matrix_elements, span);
        self.errors.push(d);
        None
    }

    /// Counts a resolved slot's elements against the `variables` budget (E281 at the first
    /// variable past it).
    fn count_variables(&mut self, s: usize) {
        let (r, c) = self.slots[s].shape();
        self.variables = self.variables.saturating_add((r * c) as u64);
        if self.variables > self.limits.variables && !self.over {
            let span = self.slots[s].var.map_or(Span::DUMMY, |v| v.span);
            let d = limits::exceeded("variables", "scalar variables", self.variables, self.limits.variables, span);
            self.errors.push(d);
            self.over = true;
        }
    }

    /// Parses and lowers a value.
    pub fn lower_text(&mut self, vt: &ValueText, scope: Scope) -> Option<Mat> {
        match crate::syntax::parse_expr(&vt.text, vt.base, vt.span) {
            Ok(ast) => self.lower(&ast, scope),
            Err(d) => {
                self.errors.push(d);
                None
            }
        }
    }

    /// The elements of a slot as a matrix of provisional references.
    pub fn slot_mat(&mut self, s: usize, deriv: bool) -> Mat {
        self.resolve_slot(s);
        let (rows, cols) = if self.slots[s].status == Status::Busy { (1, 1) } else { self.slots[s].shape() };
        let mut e = Vec::with_capacity(rows * cols);
        for k in 0..rows * cols {
            let id = VarId(self.refs.len() as u32);
            self.refs.push((s, k));
            e.push(if deriv { Expr::Deriv(id) } else { Expr::Var(id) });
        }
        Mat { rows, cols, e }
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

    /// The node chain a scope looks through (innermost first).
    pub fn scope_chain(&self, scope: Scope) -> Vec<usize> {
        match scope {
            Scope::Node(n) => self.chain(n),
            Scope::Edge(e) => self.chain(self.tree.edges[e].scope),
        }
    }

    /// A node's variable by name, following interface aliases to children.
    pub fn var_in(&self, n: usize, name: &str) -> Option<usize> {
        self.var_in_depth(n, name, 0)
    }

    fn var_in_depth(&self, n: usize, name: &str, depth: usize) -> Option<usize> {
        if let Some(&k) = self.var_index[n].get(name) {
            return Some(self.node_vars[n][k].1);
        }
        let iface = self.tree.nodes[n].interfaces.iter().find(|i| i.alias == name)?;
        (depth < 16).then(|| self.var_in_depth(iface.child, &iface.var, depth + 1)).flatten()
    }

    /// The slot a (dotted) name refers to in a scope.
    pub fn lookup(&self, path: &[String], scope: Scope) -> Option<usize> {
        if let Scope::Edge(e) = scope {
            let edge = &self.tree.edges[e];
            if path.len() >= 2 && (path[0] == "input" || path[0] == "output") {
                let n = if path[0] == "input" { edge.from } else { edge.to };
                return self.down(n, &path[1..]);
            }
            if path.len() == 1 {
                let local = self.edge_vars[e].iter().find(|(v, _)| *v == path[0]).map(|(_, id)| *id);
                if let Some(s) = local.or_else(|| self.var_in(edge.from, &path[0])) {
                    return Some(s);
                }
            } else if let Some(s) = self.down(edge.from, path) {
                // A dotted name is looked up from the input node first (`h1.x` is the input
                // node's child h1), as a bare one is (reference 1.2).
                return Some(s);
            }
        }
        for n in self.scope_chain(scope) {
            if let Some(v) = self.down(n, path) {
                return Some(v);
            }
        }
        match path {
            [one] if one == "t" => Some(0),
            [one] if one == "dt" => Some(1),
            _ => None,
        }
    }

    /// `a.b.x` from node `n`: child a, its child b, variable x; the last step may be an
    /// edge of that node, by its id (`edge_1.w`: an edge is a child object, reference 1.2).
    fn down(&self, n: usize, path: &[String]) -> Option<usize> {
        let (last, nodes) = path.split_last()?;
        let mut cur = n;
        for (i, p) in nodes.iter().enumerate() {
            match self.tree.child(cur, p) {
                Some(c) => cur = c,
                None if i + 1 == nodes.len() => {
                    let e = *self.edge_ids.get(&(cur, p.as_str()))?;
                    return self.edge_vars[e].iter().find(|(v, _)| v == last).map(|(_, id)| *id);
                }
                None => return None,
            }
        }
        self.var_in(cur, last)
    }

    /// Names visible in a scope, for "did you mean" hints.
    pub fn visible(&self, scope: Scope) -> Vec<String> {
        let mut names = vec!["t".to_string(), "dt".to_string()];
        for l in self.locals.iter().flatten() {
            names.push(l.0.clone());
        }
        if let Scope::Edge(e) = scope {
            names.extend(self.edge_vars[e].iter().map(|(v, _)| v.clone()));
            let edge = &self.tree.edges[e];
            names.extend(self.node_vars[edge.from].iter().map(|(v, _)| v.clone()));
            names.extend(self.node_vars[edge.from].iter().map(|(v, _)| format!("input.{v}")));
            names.extend(self.node_vars[edge.to].iter().map(|(v, _)| format!("output.{v}")));
        }
        for c in self.scope_chain(scope) {
            names.extend(self.node_vars[c].iter().map(|(v, _)| v.clone()));
            for &ch in &self.tree.nodes[c].children {
                names.extend(self.node_vars[ch].iter().map(|(v, _)| format!("{}.{v}", self.tree.nodes[ch].name)));
            }
        }
        names
    }

    /// An "unknown name" error with hints (a "did you mean" for the first errors only: each
    /// looks at every visible name).
    pub fn unknown_name(&mut self, written: &str, span: Span, scope: Scope) {
        let mut errors = std::mem::take(&mut self.errors);
        let hinted = errors.len() < HINTED_ERRORS;
        errors.push_new("E220", format!("unknown name `{written}`"), span, |message| {
            let mut d = Diagnostic::error("E220", message, span).label("not defined in this scope");
            if hinted {
                let visible = self.visible(scope);
                d.hint = did_you_mean(written, visible.iter().map(|s| s.as_str()));
            }
            if d.hint.is_none() && crate::ir::Func::lookup(written).is_some() {
                d.hint = Some(format!("`{written}` is a function: call it as `{written}(...)`"));
            }
            d
        });
        self.errors = errors;
    }
}
