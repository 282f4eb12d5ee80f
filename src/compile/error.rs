//! Compile error constructors, and the table of their codes.
//!
//! Owns the wording of every diagnostic compile reports (the runtime's E4xx are
//! `integrate::error`; integrate also reports E307 for an inconsistent program):
//!
//! - `E301` algebraic loop: a cycle among algebraic/direct variables and derivative sums
//!   that does not pass through a state's value. Every member is named and labelled.
//! - `E302` cycle among initial values (a state's initial value, a `once` or `in` variable
//!   depending on itself through other variables at begin).
//! - `E303` a state (integrated, or target of `x' +=`) is also the target of a direct
//!   `+=`/`<=` action.
//! - `E304` `x'` read where `x` is not a state.
//! - `E305` (retired: `discrete` variables are supported now).
//! - `E306` (retired: a state may be flagged `once`, as in Codyn; it changes nothing).
//! - `E307` malformed network (a variable id, draw index or argument count out of range);
//!   this points at a bug in the model phase, not in the user's file.
//! - `E308` an action targets `t` or `dt`, which only the integrator sets.
//! - `E309` a matrix operation (`inv`, `pinv`, `linsolve`, `qr`) with arguments of the wrong
//!   shape.
//! - `E310` a `delayed[...]` whose delay is not a positive finite number.
//! - `E311` a file input whose table is empty, whose times are not strictly increasing, or
//!   whose columns do not have one value per time.
//! - `E312` an event whose `within` tolerance is not a finite number >= 0.
//! - `E320` the program has more instructions than the `instructions` budget
//!   (`--limit instructions=N`; the budgets are `model::limits`).

use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// A member of a dependency cycle, for [`algebraic_loop`] and [`init_cycle`].
pub struct Member {
    /// Printable name (`a`, `h1.x'`).
    pub name: String,
    /// Where it is defined.
    pub span: Span,
    /// The name of a member it depends on.
    pub needs: String,
}

fn cycle(code: &'static str, what: &str, members: &[Member], hint: &str) -> Diagnostic {
    let names: Vec<String> = members.iter().map(|m| format!("`{}`", m.name)).collect();
    let first = &members[0];
    let mut d = Diagnostic::error(code, format!("{what} between {}", names.join(", ")), first.span)
        .label(format!("`{}` depends on `{}`", first.name, first.needs));
    for m in &members[1..] {
        d = d.with_label(m.span, format!("`{}` depends on `{}`", m.name, m.needs));
    }
    d.hint(hint)
}

/// E301.
pub fn algebraic_loop(members: &[Member]) -> Diagnostic {
    cycle(
        "E301",
        "algebraic loop",
        members,
        "break the loop by making one of these variables a state (give it a derivative) or by using a value from the previous step",
    )
}

/// E302.
pub fn init_cycle(members: &[Member]) -> Diagnostic {
    cycle(
        "E302",
        "cycle among initial values",
        members,
        "give one of these initial values a value that does not depend on the others",
    )
}

/// E303.
pub fn state_with_direct_action(path: &str, var_span: Span, action_span: Span) -> Diagnostic {
    Diagnostic::error("E303", format!("state `{path}` is also the target of a `+=`/`<=` action"), action_span)
        .label("this action sets the state directly")
        .with_label(var_span, format!("`{path}` is a state (integrated, or it has a derivative)"))
        .hint("a state is changed only through its derivative `x' += ...`; use another variable for the direct value")
}

/// E304.
pub fn deriv_of_non_state(path: &str, use_span: Span) -> Diagnostic {
    Diagnostic::error("E304", format!("`{path}'` is used, but `{path}` is not a state"), use_span)
        .label(format!("`{path}` has no derivative"))
        .hint("only integrated variables (with `x' = ...` or `| integrated`) have a derivative")
}

/// E307.
pub fn malformed(what: String, span: Span) -> Diagnostic {
    Diagnostic::error("E307", format!("malformed network: {what}"), span)
        .note("this is a bug in tensile's model phase, please report it")
}

/// E308.
pub fn sets_time(path: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E308", format!("an action sets `{path}`, which only the integrator sets"), span)
        .label("this action")
}

/// E309.
pub fn block_shape(what: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E309", format!("matrix operation with the wrong shape: {what}"), span)
        .label("this matrix operation")
}

/// E310.
pub fn bad_delay(delay: f64, span: Span) -> Diagnostic {
    Diagnostic::error("E310", format!("the delay of `delayed` must be a positive number, not {delay}"), span)
        .label("this delay")
        .hint("a delay is a constant number of seconds greater than 0")
}

/// E311.
pub fn bad_input(what: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E311", format!("unusable file input: {what}"), span).label("this input")
}

/// E312.
pub fn bad_within(eps: f64, span: Span) -> Diagnostic {
    Diagnostic::error(
        "E312",
        format!("the `within` tolerance of an event must be a finite number >= 0, not {eps}"),
        span,
    )
    .label("this event")
}

/// E320: the instruction budget is reached while compiling the node at `span`.
pub fn budget(reached: u64, limit: u64, span: Span) -> Diagnostic {
    crate::model::limits::exceeded("instructions", "instructions", reached, limit, span)
}
