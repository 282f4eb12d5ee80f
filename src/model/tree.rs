//! The mutable object tree the builder fills while it replays statements.
//!
//! Owns: nodes with their variables, self-edge actions and children; edges with their local
//! variables and actions; replacement rules (a redefined variable keeps its flags, a redefined
//! equation with the same target and kind replaces the earlier one).

use crate::model::network::{ActionKind, Flags};
use crate::source::Span;
use std::collections::HashMap;

/// A value after the macro layer, ready to be parsed as an expression.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueText {
    /// The expression text.
    pub text: String,
    /// Byte offset of `text` in its file when it is the source unchanged.
    pub base: Option<usize>,
    /// Where the value was written.
    pub span: Span,
}

/// A variable while building.
#[derive(Clone, Debug)]
pub struct TVar {
    /// Name.
    pub name: String,
    /// Value (None: declared by flags or equations only, value 0).
    pub value: Option<ValueText>,
    /// Flags.
    pub flags: Flags,
    /// Where it was (last) defined.
    pub span: Span,
    /// Its doc lines.
    pub doc: Vec<String>,
    /// Its constraint, values already macro-expanded: (kind, a, b).
    pub constraint: Option<(crate::syntax::ast::ConstraintKind, ValueText, Option<ValueText>)>,
    /// A value made by the builder rather than written (a file input column).
    pub fixed: Option<crate::ir::Expr>,
    /// The template application that last gave it its value (None: the body). A later
    /// template's `?=` replaces a value an earlier template gave (Codyn 5: templates are
    /// objects, and a copy replaces one that came unmodified from an earlier template).
    pub applied: Option<u64>,
}

/// `alias = var in child`: the parent reads and acts on the child's variable as `alias`.
#[derive(Clone, Debug)]
pub struct TInterface {
    /// The name on the parent.
    pub alias: String,
    /// The child node's index.
    pub child: usize,
    /// The child's variable.
    pub var: String,
    /// Where (no diagnostic reads it yet).
    #[allow(dead_code)]
    pub span: Span,
}

/// An action while building.
#[derive(Clone, Debug)]
pub struct TAction {
    /// The target variable's name on the output node.
    pub target: String,
    /// What it does.
    pub kind: ActionKind,
    /// Its expression.
    pub value: ValueText,
    /// Where.
    pub span: Span,
    /// Replaced by a later action of the same target and kind (node equations, template
    /// overrides), or added beside it (`x' += ...` written twice in a node body).
    pub replaceable: bool,
    /// Target indices, raw inside the brackets (`x'[0, 2]`), macro-expanded.
    pub index: Option<ValueText>,
    /// The states it is active in (names, already expanded).
    pub states: Vec<String>,
}

/// A user function `f(x, k = 2)(implicit) = "body"` while building.
#[derive(Clone, Debug)]
pub struct TFunc {
    /// Name.
    pub name: String,
    /// Parameters with optional default values.
    pub params: Vec<(String, Option<ValueText>)>,
    /// Implicit arguments: looked up by name at the call site.
    pub implicit: Vec<String>,
    /// The body.
    pub body: ValueText,
    /// Where.
    pub span: Span,
}

/// An object a selector can select (codyn-selectors.md 1.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Obj {
    /// A node (0 is the network).
    Node(usize),
    /// An edge.
    Edge(usize),
    /// Variable k of a node or an edge.
    Var(Target, usize),
    /// Action k of a node's self-edge or of an edge.
    Action(Target, usize),
    /// Function k of a node.
    Func(usize, usize),
    /// Event k of a node.
    Event(usize, usize),
    /// Interface entry k of a node.
    Iface(usize, usize),
    /// The template group (`templates-root`).
    TemplateGroup,
    /// Template k, in registration order (`Builder::template_names`).
    Template(usize),
}

/// A node while building.
#[derive(Clone, Debug)]
pub struct TNode {
    /// Own name.
    pub name: String,
    /// Parent index (None for the network).
    pub parent: Option<usize>,
    /// Children indices in creation order.
    pub children: Vec<usize>,
    /// Child nodes and the edges declared in it, in creation order (selectors' children).
    pub objs: Vec<Obj>,
    /// Templates applied to it, in application order (inherited ones included).
    pub templates: Vec<String>,
    /// The templates applied to it directly (its own `: T` lists), each applied once.
    pub direct: Vec<String>,
    /// `layout` position.
    pub layout: Option<(i64, i64)>,
    /// Variables in definition order.
    pub vars: Vars,
    /// Actions of its self-edge.
    pub actions: Vec<TAction>,
    /// User functions declared in it (a redefinition replaces: templates can be overridden).
    pub functions: Vec<TFunc>,
    /// Its discrete states: `initial-state` first, then the states its events and gates name.
    pub states: Vec<String>,
    /// Whether `initial-state` was given.
    pub has_initial: bool,
    /// Events declared in it.
    pub events: Vec<TEvent>,
    /// Interface aliases.
    pub interfaces: Vec<TInterface>,
    /// First declaration.
    pub span: Span,
    /// Doc lines.
    pub doc: Vec<String>,
    /// Made by `import "file" as "name"` (Codyn's Import class: `imports` keeps it, `nodes`
    /// does not).
    pub import: bool,
}

/// An event while building (texts already macro-expanded).
#[derive(Clone, Debug)]
pub struct TEvent {
    /// Armed states (None: any).
    pub from: Option<Vec<String>>,
    /// None: stay; Some(None): terminate; Some(Some(s)): switch to s.
    pub to: Option<Option<String>>,
    /// The condition.
    pub when: ValueText,
    /// The tolerance.
    pub within: Option<ValueText>,
    /// Assignments: variable name (resolved from the node) and value.
    pub sets: Vec<(String, ValueText, Span)>,
    /// Where.
    pub span: Span,
}

/// An edge while building.
#[derive(Clone, Debug)]
pub struct TEdge {
    /// Name (unique within its scope after building).
    pub name: String,
    /// The scope node the edge was declared in.
    pub scope: usize,
    /// Input node.
    pub from: usize,
    /// Output node.
    pub to: usize,
    /// Edge-local variables.
    pub vars: Vars,
    /// Actions on variables of the output node.
    pub actions: Vec<TAction>,
    /// Templates applied to it.
    pub templates: Vec<String>,
    /// The templates applied to it directly, each applied once.
    pub direct: Vec<String>,
    /// Where (no diagnostic reads it yet).
    #[allow(dead_code)]
    pub span: Span,
}

impl TNode {
    /// An empty node.
    pub fn new(name: String, parent: Option<usize>, span: Span) -> TNode {
        TNode {
            name,
            parent,
            children: vec![],
            objs: vec![],
            templates: vec![],
            direct: vec![],
            layout: None,
            vars: Vars::default(),
            actions: vec![],
            functions: vec![],
            states: vec![],
            has_initial: false,
            events: vec![],
            interfaces: vec![],
            span,
            doc: vec![],
            import: false,
        }
    }

    /// The id of a state name, added when new.
    pub fn state_id(&mut self, name: &str) -> u32 {
        match self.states.iter().position(|s| s == name) {
            Some(i) => i as u32,
            None => {
                self.states.push(name.to_string());
                (self.states.len() - 1) as u32
            }
        }
    }
}

/// The whole tree.
#[derive(Clone, Debug, Default)]
pub struct Tree {
    /// Nodes; 0 is the network.
    pub nodes: Vec<TNode>,
    /// Edges in creation order.
    pub edges: Vec<TEdge>,
    /// (parent, child name) to child index, for lookups (iteration order never reaches output).
    pub index: std::collections::BTreeMap<(usize, String), usize>,
    /// (scope, edge name) of every edge, so a new edge's unique name is found at once.
    pub edge_names: std::collections::HashSet<(usize, String)>,
    /// Per scope and edge id, the `_k` suffix to try next for a taken id.
    pub edge_suffix: HashMap<(usize, String), usize>,
    /// Per body and target name, where its actions are in the body's list (so a
    /// replacement is found without a scan).
    pub action_index: HashMap<(Target, String), Vec<usize>>,
}

/// Where statements land: a node body or an edge body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Target {
    /// A node (its variables and self-edge).
    Node(usize),
    /// An edge.
    Edge(usize),
}

impl Tree {
    /// A tree holding only the network node.
    pub fn new() -> Self {
        let root = TNode::new(String::new(), None, Span::DUMMY);
        Tree {
            nodes: vec![root],
            edges: vec![],
            index: Default::default(),
            edge_names: Default::default(),
            edge_suffix: Default::default(),
            action_index: Default::default(),
        }
    }

    /// Full dotted path of a node.
    pub fn path(&self, n: usize) -> String {
        let mut parts = Vec::new();
        let mut cur = Some(n);
        while let Some(i) = cur {
            if self.nodes[i].parent.is_some() {
                parts.push(self.nodes[i].name.as_str());
            }
            cur = self.nodes[i].parent;
        }
        parts.reverse();
        parts.join(".")
    }

    /// The child of `parent` called `name`.
    pub fn child(&self, parent: usize, name: &str) -> Option<usize> {
        self.index.get(&(parent, name.to_string())).copied()
    }

    /// Unlinks child `c` (called `name`) from `parent` (`delete`): no lookup, selector or
    /// walk from the network reaches it afterwards.
    pub fn unlink_child(&mut self, parent: usize, c: usize, name: &str) {
        let p = &mut self.nodes[parent];
        p.children.retain(|&x| x != c);
        p.objs.retain(|o| *o != Obj::Node(c));
        if self.index.get(&(parent, name.to_string())) == Some(&c) {
            self.index.remove(&(parent, name.to_string()));
        }
    }

    /// The child called `name`, created when missing.
    pub fn child_or_new(&mut self, parent: usize, name: &str, span: Span) -> usize {
        if let Some(c) = self.child(parent, name) {
            return c;
        }
        let id = self.nodes.len();
        self.nodes.push(TNode::new(name.to_string(), Some(parent), span));
        self.index.insert((parent, name.to_string()), id);
        self.nodes[parent].children.push(id);
        self.nodes[parent].objs.push(Obj::Node(id));
        id
    }

    /// Resolves a dotted node path relative to `scope` (`a.b` is child b of child a).
    pub fn find_node(&self, scope: usize, path: &str) -> Option<usize> {
        let mut cur = scope;
        for part in path.split('.') {
            cur = self.child(cur, part.trim())?;
        }
        Some(cur)
    }

    /// Variables of a statement target.
    pub fn vars_mut(&mut self, t: Target) -> &mut Vars {
        match t {
            Target::Node(n) => &mut self.nodes[n].vars,
            Target::Edge(e) => &mut self.edges[e].vars,
        }
    }

    /// Actions of a statement target.
    pub fn actions_mut(&mut self, t: Target) -> &mut Vec<TAction> {
        match t {
            Target::Node(n) => &mut self.nodes[n].actions,
            Target::Edge(e) => &mut self.edges[e].actions,
        }
    }

    /// Adds an action, replacing a replaceable one with the same target and kind.
    pub fn put_action(&mut self, t: Target, a: TAction) {
        let same = |o: &TAction| {
            o.replaceable && o.target == a.target && o.kind == a.kind && o.index == a.index && o.states == a.states
        };
        if a.replaceable {
            if let Some(i) = self.action_at(t, &a.target, same) {
                self.actions_mut(t)[i] = a;
                return;
            }
        }
        let key = (t, a.target.clone());
        let list = self.actions_mut(t);
        list.push(a);
        let i = list.len() - 1;
        self.action_index.entry(key).or_default().push(i);
    }

    /// Replaces an earlier copy of the same statement (same place, target, index and states);
    /// false when there is none.
    pub fn replace_copy(&mut self, t: Target, a: &TAction) -> bool {
        let same = |o: &TAction| {
            o.span == a.span && o.target == a.target && o.kind == a.kind && o.index == a.index && o.states == a.states
        };
        match self.action_at(t, &a.target, same) {
            Some(i) => {
                self.actions_mut(t)[i] = a.clone();
                true
            }
            None => false,
        }
    }

    /// The first action of body `t` on `target` that `f` accepts.
    fn action_at(&mut self, t: Target, target: &str, f: impl Fn(&TAction) -> bool) -> Option<usize> {
        let at = self.action_index.get(&(t, target.to_string()))?.clone();
        let list = self.actions_mut(t);
        at.into_iter().find(|&i| list.get(i).is_some_and(&f))
    }

    /// Rebuilds the action index of body `t` (after actions were removed from its list).
    pub fn reindex_actions(&mut self, t: Target) {
        self.action_index.retain(|(b, _), _| *b != t);
        let names: Vec<String> = self.actions_mut(t).iter().map(|a| a.target.clone()).collect();
        for (i, n) in names.into_iter().enumerate() {
            self.action_index.entry((t, n)).or_default().push(i);
        }
    }

    /// The node that owns the variables an action of `t` targets.
    pub fn output_node(&self, t: Target) -> usize {
        match t {
            Target::Node(n) => n,
            Target::Edge(e) => self.edges[e].to,
        }
    }
}

/// Finds a variable by name in a list.
pub fn find_var<'a>(vars: &'a mut Vars, name: &str) -> Option<&'a mut TVar> {
    vars.find_mut(name)
}

/// The variables of a node or an edge in definition order, indexed by name (a lookup costs
/// the same in a node of 100 000 variables as in one of ten). Names never change once
/// pushed; the index is never iterated, so no hash order reaches output.
#[derive(Clone, Debug, Default)]
pub struct Vars {
    list: Vec<TVar>,
    index: HashMap<String, usize>,
}

impl Vars {
    /// Adds a variable (the first of a name is the one found).
    pub fn push(&mut self, v: TVar) {
        self.index.entry(v.name.clone()).or_insert(self.list.len());
        self.list.push(v);
    }

    /// The variable called `name`.
    pub fn find(&self, name: &str) -> Option<&TVar> {
        self.index.get(name).map(|&k| &self.list[k])
    }

    /// The variable called `name`, to change it.
    pub fn find_mut(&mut self, name: &str) -> Option<&mut TVar> {
        self.index.get(name).map(|&k| &mut self.list[k])
    }

    /// Whether a variable is called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.index.contains_key(name)
    }

    /// Removes variable `k` (`delete`); out of range does nothing.
    pub fn remove(&mut self, k: usize) {
        if k >= self.list.len() {
            return;
        }
        self.list.remove(k);
        self.index.clear();
        for (i, v) in self.list.iter().enumerate() {
            self.index.entry(v.name.clone()).or_insert(i);
        }
    }
}

impl std::ops::Deref for Vars {
    type Target = [TVar];
    fn deref(&self) -> &[TVar] {
        &self.list
    }
}

impl std::ops::DerefMut for Vars {
    /// Elements may change in place, but not their names (the index keeps them).
    fn deref_mut(&mut self) -> &mut [TVar] {
        &mut self.list
    }
}

impl<'a> IntoIterator for &'a Vars {
    type Item = &'a TVar;
    type IntoIter = std::slice::Iter<'a, TVar>;
    fn into_iter(self) -> Self::IntoIter {
        self.list.iter()
    }
}
