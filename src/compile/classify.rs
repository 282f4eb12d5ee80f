//! Classification of variables and actions (reference section 3.1), and validation of ids.
//!
//! Owns: deciding for every variable whether it is time, step, a state, a `once` or `in`
//! variable, a direct variable (target of `+=`/`<=`) or a plain algebraic one, and grouping
//! the actions per target in declaration order. Also rejects malformed input before any
//! later stage indexes with it.

use super::error;
use crate::diagnostic::Diagnostic;
use crate::expr::{Expr, Func};
use crate::model::network::{ActionKind, Network, VarId};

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
    validate(net)?;
    let n = net.variables.len();
    let mut is_state: Vec<bool> = net.variables.iter().map(|v| v.flags.integrated).collect();
    for a in &net.actions {
        if a.kind == ActionKind::Derivative {
            is_state[a.target.0 as usize] = true;
        }
    }
    let mut errs = Vec::new();
    let mut kind = Vec::with_capacity(n);
    let mut states = Vec::new();
    for (i, v) in net.variables.iter().enumerate() {
        let k = match i {
            0 => Kind::Time,
            1 => Kind::Step,
            _ if is_state[i] => {
                states.push(VarId(i as u32));
                if v.flags.once {
                    errs.push(error::once_state(&v.path, v.span));
                }
                Kind::State(states.len() as u32 - 1)
            }
            _ if v.flags.once => Kind::Once,
            _ if v.flags.input => Kind::Input,
            _ => Kind::Algebraic,
        };
        if v.flags.discrete {
            errs.push(error::discrete(&v.path, v.span));
        }
        kind.push(k);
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
    let classes = Classes { kind, states, deriv_actions, direct_actions };
    check_derivs(net, &classes, &mut errs);
    if errs.is_empty() {
        Ok(classes)
    } else {
        Err(errs)
    }
}

/// E304 for every `x'` with x not a state.
fn check_derivs(net: &Network, c: &Classes, errs: &mut Vec<Diagnostic>) {
    let exprs = net.variables.iter().map(|v| (&v.expr, v.span));
    let actions = net.actions.iter().map(|a| (&a.expr, a.span));
    for (e, span) in exprs.chain(actions) {
        e.visit_vars(&mut |v, deriv| {
            if deriv && c.state_index(v).is_none() {
                errs.push(error::deriv_of_non_state(&net.var(v).path, span));
            }
        });
    }
}

/// E307 for out-of-range ids, draw indices and argument counts.
fn validate(net: &Network) -> Result<(), Vec<Diagnostic>> {
    let n = net.variables.len();
    let mut errs = Vec::new();
    if n < 2 {
        errs.push(error::malformed("the network lacks `t` and `dt`".into(), crate::source::Span::DUMMY));
        return Err(errs);
    }
    let exprs = net.variables.iter().map(|v| (&v.expr, v.span));
    let actions = net.actions.iter().map(|a| (&a.expr, a.span));
    for (e, span) in exprs.chain(actions) {
        check_expr(e, n, net.rand_count, &mut |what| errs.push(error::malformed(what, span)));
    }
    for a in &net.actions {
        if a.target.0 as usize >= n {
            errs.push(error::malformed(format!("action target {} out of range", a.target.0), a.span));
        }
    }
    if errs.is_empty() {
        Ok(())
    } else {
        Err(errs)
    }
}

fn check_expr(e: &Expr, n: usize, rands: u32, err: &mut impl FnMut(String)) {
    match e {
        Expr::Const(_) => {}
        Expr::Var(v) | Expr::Deriv(v) => {
            if v.0 as usize >= n {
                err(format!("variable id {} out of range", v.0))
            }
        }
        Expr::Rand(k) => {
            if *k >= rands {
                err(format!("draw {k} out of range (rand_count {rands})"))
            }
        }
        Expr::Unary(_, a) => check_expr(a, n, rands, err),
        Expr::Binary(_, a, b) => {
            check_expr(a, n, rands, err);
            check_expr(b, n, rands, err);
        }
        Expr::Cond(c, a, b) => {
            check_expr(c, n, rands, err);
            check_expr(a, n, rands, err);
            check_expr(b, n, rands, err);
        }
        Expr::Call(f, args) => {
            if !arity_ok(*f, args.len()) {
                err(format!("{f:?} called with {} arguments", args.len()))
            }
            args.iter().for_each(|a| check_expr(a, n, rands, err));
        }
    }
}

fn arity_ok(f: Func, n: usize) -> bool {
    use Func::*;
    match f {
        Atan2 | Pow | Csign => n == 2,
        Hypot | Min | Max => n == 1 || n == 2,
        Clip | Cycle | Lerp => n == 3,
        _ => n == 1,
    }
}
