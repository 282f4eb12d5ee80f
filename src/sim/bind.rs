//! sim/bind: binding a controller network's `robot` variables to the plant's ports, once.
//!
//! The naming rule: every variable under the controller's `robot` node stands for the plant
//! port of the same dotted name. `robot.strings.tension = "zeros(36, 1)" | in` reads the
//! output port `strings.tension`; `robot.strings.target = "..." | out` drives the input port
//! `strings.target`. A matrix variable binds to a port of the same shape (rows x cols) element
//! by element (the controller stores column-major, the plant row-major; the binding maps
//! one onto the other). Variables outside `robot` are the controller's own.
//! Errors: E601 unknown port (with the nearest names), E602 shape mismatch (both shapes),
//! E603 a `robot` variable that is neither `| in` nor `| out`, E604 a direction mismatch;
//! at run time (sim/couple) E605 a command that is NaN or infinite.

use crate::diagnostic::Diagnostic;
use crate::model::network::{Network, VarId};
use crate::physics::{Direction, PortId, PortInfo};

/// The node whose variables are the plant's ports.
pub const ROBOT: &str = "robot";

/// One bound port: the controller's element variables in the port's value order.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The port's name.
    pub port: String,
    /// Its place in the plant's buffers.
    pub id: PortId,
    /// The controller variables, one per port value (row-major port order).
    pub vars: Vec<VarId>,
    /// Where the controller declares it.
    pub span: crate::source::Span,
    /// The port's columns (to name an element `[row, col]`).
    pub cols: usize,
}

/// All bindings of a controller.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bindings {
    /// Plant outputs read into `| in` variables before each controller step.
    pub reads: Vec<Binding>,
    /// `| out` variables written to plant inputs after each controller refresh.
    pub writes: Vec<Binding>,
}

struct Group {
    name: String,
    rows: usize,
    cols: usize,
    /// (row, col, var) of every element.
    elems: Vec<(usize, usize, VarId)>,
    first: VarId,
}

/// The `robot.*` variables grouped per matrix, in network order.
fn groups(net: &Network) -> Vec<Group> {
    let prefix = format!("{ROBOT}.");
    let mut out: Vec<Group> = Vec::new();
    for (i, v) in net.variables.iter().enumerate() {
        let Some(rest) = v.path.strip_prefix(&prefix) else { continue };
        let name = rest.split('[').next().unwrap_or(rest).to_string();
        let (r, c, rows, cols) = match v.element {
            Some(e) => (e.row as usize, e.col as usize, e.rows as usize, e.cols as usize),
            None => (0, 0, 1, 1),
        };
        let id = VarId(i as u32);
        match out.iter_mut().find(|g| g.name == name) {
            Some(g) => g.elems.push((r, c, id)),
            None => out.push(Group { name, rows, cols, elems: vec![(r, c, id)], first: id }),
        }
    }
    out
}

/// Binds every `robot` variable of `net` to a port of `ports`.
pub fn bind(net: &Network, ports: &[PortInfo]) -> Result<Bindings, Vec<Diagnostic>> {
    let mut b = Bindings::default();
    let mut errors = Vec::new();
    for g in groups(net) {
        let v = net.var(g.first);
        let path = format!("{ROBOT}.{}", g.name);
        let dir = match (v.flags.input, v.flags.output) {
            (true, false) => Direction::Output,
            (false, true) => Direction::Input,
            _ => {
                errors.push(Diagnostic::error("E603", format!("`{path}` must be `| in` (a sensor) or `| out` (a command)"), v.span)
                    .label("neither in nor out")
                    .hint("variables under `robot` are plant ports: mark sensors `| in` and commands `| out`, or move the variable out of `robot`"));
                continue;
            }
        };
        match bind_one(&g, dir, ports, &path, v.span) {
            Ok(binding) if dir == Direction::Output => b.reads.push(binding),
            Ok(binding) => b.writes.push(binding),
            Err(d) => errors.push(d),
        }
    }
    if errors.is_empty() {
        Ok(b)
    } else {
        Err(errors)
    }
}

fn bind_one(
    g: &Group,
    dir: Direction,
    ports: &[PortInfo],
    path: &str,
    span: crate::source::Span,
) -> Result<Binding, Diagnostic> {
    let side = |d: Direction| if d == Direction::Output { "an output (sensor)" } else { "an input (command)" };
    let Some(p) = ports.iter().find(|p| p.name == g.name && p.dir == dir) else {
        if let Some(other) = ports.iter().find(|p| p.name == g.name) {
            let flag = if other.dir == Direction::Output { "| in" } else { "| out" };
            return Err(Diagnostic::error(
                "E604",
                format!("`{path}` is bound to port `{}`, which is {} of the plant", g.name, side(other.dir)),
                span,
            )
            .label(if dir == Direction::Input { "marked `| out`: a command" } else { "marked `| in`: a sensor" })
            .hint(format!("mark it `{flag}`")));
        }
        let names: Vec<&str> = ports.iter().filter(|p| p.dir == dir).map(|p| p.name.as_str()).collect();
        let mut d = Diagnostic::error(
            "E601",
            format!(
                "`{path}`: the plant has no {} port `{}`",
                if dir == Direction::Output { "output" } else { "input" },
                g.name
            ),
            span,
        )
        .label("no such port")
        .note("`tensile ports` lists every port with its shape, unit and meaning");
        let near = crate::diagnostic::nearest(&g.name, names);
        if !near.is_empty() {
            let list: Vec<String> = near.iter().map(|n| format!("`{ROBOT}.{n}`")).collect();
            d.hint = Some(format!("did you mean {}?", list.join(", ")));
        }
        return Err(d);
    };
    if (p.rows, p.cols) != (g.rows, g.cols) {
        return Err(Diagnostic::error(
            "E602",
            format!("`{path}` is {}x{} but the port `{}` is {}x{}", g.rows, g.cols, p.name, p.rows, p.cols),
            span,
        )
        .label(format!("this is {}x{}", g.rows, g.cols))
        .hint(format!("give it the port's shape, e.g. `zeros({}, {})`", p.rows, p.cols)));
    }
    let mut vars = vec![VarId(0); p.len()];
    for &(r, c, id) in &g.elems {
        vars[r * p.cols + c] = id;
    }
    Ok(Binding { port: p.name.clone(), id: p.id(), vars, span, cols: p.cols })
}
