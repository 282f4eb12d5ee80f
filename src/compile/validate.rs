//! Validation of a network before classification: ids, arities and the shapes of tables.
//!
//! Owns: rejecting every out-of-range id (variables, draws, delays, blocks, inputs, state
//! machines and their states) as E307 (a model-phase bug), and the user-facing table checks:
//! matrix-operation shapes (E309), delays (E310), file-input tables (E311) and event
//! tolerances (E312). Later compile stages index with these ids without further checks.

use super::error;
use crate::diagnostic::Diagnostic;
use crate::ir::dag::post_order;
use crate::ir::{BlockOp, EventTarget, Expr, Func, Term};
use crate::model::network::Network;
use crate::source::Span;

/// Every expression of the network with the span it is reported at.
pub fn all_exprs(net: &Network) -> Vec<(&Expr, Span)> {
    let mut out: Vec<(&Expr, Span)> = Vec::new();
    for v in &net.variables {
        out.push((&v.expr, v.span));
        if let Some(c) = &v.constraint {
            out.push((c, v.span));
        }
    }
    out.extend(net.actions.iter().map(|a| (&a.expr, a.span)));
    for e in &net.events {
        out.push((&e.condition, e.span));
        out.extend(e.sets.iter().map(|(_, x)| (x, e.span)));
    }
    for d in &net.delays {
        out.push((&d.expr, d.span));
        out.push((&d.initial, d.span));
    }
    for b in &net.blocks {
        out.extend(b.args.iter().flat_map(|a| a.elems.iter()).map(|x| (x, b.span)));
    }
    out
}

/// All checks; errors are collected.
pub fn validate(net: &Network) -> Result<(), Vec<Diagnostic>> {
    let n = net.variables.len();
    let mut errs = Vec::new();
    if n < 2 {
        errs.push(error::malformed("the network lacks `t` and `dt`".into(), Span::DUMMY));
        return Err(errs);
    }
    for (e, span) in all_exprs(net) {
        check_expr(net, e, &mut |what| errs.push(error::malformed(what, span)));
    }
    for a in &net.actions {
        if a.target.0 as usize >= n {
            errs.push(error::malformed(format!("action target {} out of range", a.target.0), a.span));
        }
        if let Some(g) = &a.gate {
            check_states(net, g.machine, &g.states, a.span, &mut errs);
        }
    }
    check_machines(net, &mut errs);
    check_events(net, &mut errs);
    check_delays(net, &mut errs);
    check_blocks(net, &mut errs);
    check_inputs(net, &mut errs);
    if errs.is_empty() {
        Ok(())
    } else {
        Err(errs)
    }
}

fn check_states(net: &Network, m: u32, states: &[u32], span: Span, errs: &mut Vec<Diagnostic>) {
    match net.machines.get(m as usize) {
        None => errs.push(error::malformed(format!("state machine {m} out of range"), span)),
        Some(mc) => {
            if let Some(s) = states.iter().find(|&&s| s as usize >= mc.states.len()) {
                errs.push(error::malformed(format!("state {s} out of range for state machine {m}"), span));
            }
        }
    }
}

fn check_machines(net: &Network, errs: &mut Vec<Diagnostic>) {
    for (i, m) in net.machines.iter().enumerate() {
        if m.initial as usize >= m.states.len() {
            let span = net.nodes.get(m.node.0 as usize).map(|n| n.span).unwrap_or(Span::DUMMY);
            errs.push(error::malformed(
                format!("initial state {} out of range for state machine {i}", m.initial),
                span,
            ));
        }
    }
}

fn check_events(net: &Network, errs: &mut Vec<Diagnostic>) {
    let n = net.variables.len();
    for e in &net.events {
        let mut states: Vec<u32> = e.from.clone().unwrap_or_default();
        if let EventTarget::State(s) = e.to {
            states.push(s);
        }
        check_states(net, e.machine, &states, e.span, errs);
        for (v, _) in &e.sets {
            match v.0 as usize {
                i if i >= n => errs.push(error::malformed(format!("event set target {i} out of range"), e.span)),
                0 | 1 => errs.push(error::sets_time(&net.variables[v.0 as usize].path, e.span)),
                _ => {}
            }
        }
        if let Some(eps) = e.within {
            if !(eps >= 0.0 && eps.is_finite()) {
                errs.push(error::bad_within(eps, e.span));
            }
        }
    }
}

fn check_delays(net: &Network, errs: &mut Vec<Diagnostic>) {
    for d in &net.delays {
        if !(d.delay > 0.0 && d.delay.is_finite()) {
            errs.push(error::bad_delay(d.delay, d.span));
        }
    }
}

/// The expected result shape of a block, or what is wrong with its arguments.
fn block_shape(b: &crate::model::network::Block) -> Result<(u32, u32), String> {
    let shapes: Vec<(u32, u32)> = b.args.iter().map(|a| (a.rows, a.cols)).collect();
    for a in &b.args {
        if a.elems.len() != (a.rows as usize) * (a.cols as usize) || a.rows == 0 || a.cols == 0 {
            return Err(format!("an argument has {} elements for {}x{}", a.elems.len(), a.rows, a.cols));
        }
    }
    match (b.op, shapes.as_slice()) {
        (BlockOp::Inv, [(r, c)]) if r == c => Ok((*r, *c)),
        (BlockOp::Inv, [(r, c)]) => Err(format!("`inv` needs a square matrix, not {r}x{c}")),
        (BlockOp::Pinv, [(r, c)]) => Ok((*c, *r)),
        (BlockOp::Qr, [(r, c)]) => Ok((*r, r + c)),
        (BlockOp::MatMul, [(r, k), (kb, c)]) if k == kb => Ok((*r, *c)),
        (BlockOp::MatMul, [(r, k), (kb, c)]) => Err(format!("a product of {r}x{k} and {kb}x{c}")),
        (BlockOp::Linsolve, [(r, c), (br, bc)]) if r == c && r == br => Ok((*r, *bc)),
        (BlockOp::Linsolve, [(r, c), (br, bc)]) => {
            Err(format!("`linsolve(A, B)` needs A square and B with as many rows, not {r}x{c} and {br}x{bc}"))
        }
        (op, s) => Err(format!("`{op:?}` called with {} matrix arguments", s.len())),
    }
}

fn check_blocks(net: &Network, errs: &mut Vec<Diagnostic>) {
    for b in &net.blocks {
        match block_shape(b) {
            Ok(s) if s == (b.rows, b.cols) => {}
            Ok((r, c)) => errs.push(error::block_shape(
                &format!("the result is declared {}x{} but is {r}x{c}", b.rows, b.cols),
                b.span,
            )),
            Err(what) => errs.push(error::block_shape(&what, b.span)),
        }
    }
}

fn check_inputs(net: &Network, errs: &mut Vec<Diagnostic>) {
    for inp in &net.inputs {
        let n = inp.times.len();
        let what = if n == 0 {
            Some("it has no rows".to_string())
        } else if inp.times.iter().any(|t| !t.is_finite()) || inp.times.windows(2).any(|w| w[1] <= w[0]) {
            Some("its times are not finite and strictly increasing".to_string())
        } else {
            inp.columns
                .iter()
                .position(|c| c.len() != n)
                .map(|i| format!("column {i} has {} values for {n} times", inp.columns[i].len()))
        };
        if let Some(w) = what {
            errs.push(error::bad_input(&w, inp.span));
        }
    }
}

fn check_expr(net: &Network, e: &Expr, err: &mut impl FnMut(String)) {
    post_order(std::slice::from_ref(e), |e| check_node(net, e, err))
}

fn check_node(net: &Network, e: &Expr, err: &mut impl FnMut(String)) {
    let n = net.variables.len();
    match e.term() {
        Term::Var(v) | Term::Deriv(v) => {
            if v.0 as usize >= n {
                err(format!("variable id {} out of range", v.0))
            }
        }
        Term::Rand(k) => {
            if *k >= net.rand_count {
                err(format!("draw {k} out of range (rand_count {})", net.rand_count))
            }
        }
        Term::Delayed(k) => {
            if *k as usize >= net.delays.len() {
                err(format!("delay {k} out of range"))
            }
        }
        Term::BlockOut(b, k) => match net.blocks.get(*b as usize) {
            Some(bl) if (*k as usize) < (bl.rows as usize) * (bl.cols as usize) => {}
            _ => err(format!("block output {b}[{k}] out of range")),
        },
        Term::Input(k, c) => match net.inputs.get(*k as usize) {
            Some(inp) if (*c as usize) < inp.columns.len() => {}
            _ => err(format!("file input {k} column {c} out of range")),
        },
        Term::Call(f, args) => {
            if !arity_ok(*f, args.len()) {
                err(format!("{f:?} called with {} arguments", args.len()))
            }
        }
        _ => {}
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
