//! Classification of variables and actions (reference section 3.1).
//!
//! Owns: deciding for every variable whether it is time, step, a state, a `once` or `in`
//! variable, a direct variable (target of `+=`/`<=`) or a plain algebraic one, ordering the
//! states (integrated ones first, then the `discrete` ones) and grouping the actions per
//! target in declaration order. Validation of ids comes first ([`super::validate`]).

use super::error;
use crate::diagnostic::Diagnostic;
use crate::ir::VarId;
use crate::model::network::{ActionKind, Network};

/// The role of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `t` (slot 0).
    Time,
    /// `dt` (slot 1).
    Step,
    /// A state, with its state index.
    State(u32),
    /// Evaluated once at begin, then frozen.
    Once,
    /// Evaluated once at begin, then set by the host.
    Input,
    /// Re-evaluated at every stage (from its expression, or from its direct actions).
    Algebraic,
}

/// The classification of a whole network.
pub struct Classes {
    /// The kind of each variable.
    pub kind: Vec<Kind>,
    /// The states, in state order.
    pub states: Vec<VarId>,
    /// Derivative actions (indices into `Network::actions`) per state index.
    pub deriv_actions: Vec<Vec<usize>>,
    /// Direct `+=`/`<=` actions per variable; non-empty makes the variable direct.
    pub direct_actions: Vec<Vec<usize>>,
    /// Number of discrete states (the last ones of `states`).
    pub n_discrete: u32,
    /// Variables some event sets (their readers can change between steps).
    pub set_target: Vec<bool>,
    /// For each element of a matrix variable whose constraint reads other elements of it:
    /// the group's first element and size. The group is computed as one node (every
    /// element's unconstrained value, then every constraint, then the assignments), so each
    /// constraint reads the whole matrix unconstrained, as Codyn does.
    pub group: Vec<Option<(VarId, u32)>>,
}

impl Classes {
    /// The state index of `v`, if it is a state.
    pub fn state_index(&self, v: VarId) -> Option<u32> {
        match self.kind.get(v.0 as usize) {
            Some(Kind::State(i)) => Some(*i),
            _ => None,
        }
    }
}

/// Validates ids and arities; classifies. Errors are collected, not short-circuited.
pub fn classify(net: &Network) -> Result<Classes, Vec<Diagnostic>> {
    super::validate::validate(net)?;
    let n = net.variables.len();
    let mut is_state: Vec<bool> = net.variables.iter().map(|v| v.flags.integrated || v.flags.discrete).collect();
    for a in &net.actions {
        if a.kind == ActionKind::Derivative {
            is_state[a.target.0 as usize] = true;
        }
    }
    is_state[0] = false;
    is_state[1] = false;
    // Integrated states first, then the discrete ones.
    let discrete = |i: usize| net.variables[i].flags.discrete;
    let states: Vec<VarId> = (0..n)
        .filter(|&i| is_state[i] && !discrete(i))
        .chain((0..n).filter(|&i| is_state[i] && discrete(i)))
        .map(|i| VarId(i as u32))
        .collect();
    let n_discrete = states.iter().filter(|v| discrete(v.0 as usize)).count() as u32;
    let mut errs = Vec::new();
    let mut kind: Vec<Kind> = net
        .variables
        .iter()
        .map(|v| {
            if v.flags.once {
                Kind::Once
            } else if v.flags.input {
                Kind::Input
            } else {
                Kind::Algebraic
            }
        })
        .collect();
    (kind[0], kind[1]) = (Kind::Time, Kind::Step);
    // A state's value is computed once anyway: `x = 0 | integrated once` is a plain state,
    // as in Codyn (its tests/network.c).
    for (i, v) in states.iter().enumerate() {
        kind[v.0 as usize] = Kind::State(i as u32);
    }
    let mut deriv_actions = vec![Vec::new(); states.len()];
    let mut direct_actions = vec![Vec::new(); n];
    for (ai, a) in net.actions.iter().enumerate() {
        let t = a.target.0 as usize;
        let tv = &net.variables[t];
        match (kind[t], a.kind) {
            (Kind::Time | Kind::Step, _) => errs.push(error::sets_time(&tv.path, a.span)),
            (Kind::State(s), ActionKind::Derivative) => deriv_actions[s as usize].push(ai),
            (Kind::State(_), _) => errs.push(error::state_with_direct_action(&tv.path, tv.span, a.span)),
            (_, _) => direct_actions[t].push(ai),
        }
    }
    let mut set_target = vec![false; n];
    net.events.iter().flat_map(|e| e.sets.iter()).for_each(|(v, _)| set_target[v.0 as usize] = true);
    let group = constraint_groups(net, &kind);
    let classes = Classes { kind, states, n_discrete, deriv_actions, direct_actions, set_target, group };
    check_derivs(net, &classes, &mut errs);
    if errs.is_empty() {
        Ok(classes)
    } else {
        Err(errs)
    }
}

/// The constrained matrix variables whose constraints read other elements of the matrix
/// (elements are consecutive variables of one node, name and kind).
fn constraint_groups(net: &Network, kind: &[Kind]) -> Vec<Option<(VarId, u32)>> {
    let vars = &net.variables;
    let mut group = vec![None; vars.len()];
    let mut i = 0;
    while i < vars.len() {
        let v = &vars[i];
        let len = v.element.map_or(1, |e| (e.rows * e.cols) as usize);
        let same = |j: usize| {
            let (w, k) = (&vars[j], j - i);
            w.node == v.node
                && w.name == v.name
                && w.element.is_some_and(|e| (e.col * e.rows + e.row) as usize == k)
                && std::mem::discriminant(&kind[j]) == std::mem::discriminant(&kind[i])
                && w.constraint.is_some()
        };
        if len < 2 || i + len > vars.len() || !(i..i + len).all(same) {
            i += 1;
            continue;
        }
        let range = i as u32..(i + len) as u32;
        let mut reads_other = false;
        for j in i..i + len {
            if let Some(c) = &vars[j].constraint {
                c.visit_vars(&mut |u, d| reads_other |= !d && u.0 != j as u32 && range.contains(&u.0));
            }
        }
        if reads_other {
            (i..i + len).for_each(|j| group[j] = Some((VarId(i as u32), len as u32)));
        }
        i += len;
    }
    group
}

/// E304 for every `x'` with x not a state.
fn check_derivs(net: &Network, c: &Classes, errs: &mut Vec<Diagnostic>) {
    for (e, span) in super::validate::all_exprs(net) {
        e.visit_vars(&mut |v, deriv| {
            if deriv && c.state_index(v).is_none() {
                errs.push(error::deriv_of_non_state(&net.var(v).path, span));
            }
        });
    }
}
