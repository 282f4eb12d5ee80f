//! Loading budgets: how big a network may grow while it is built, so a tiny file cannot
//! exhaust memory or time (`zeros(1e6, 65536)`, a generator product of millions of edges, a
//! derivative that doubles per prime).
//!
//! Owns [`Limits`] (one field per budget, generous defaults no shipped file comes near), the
//! `NAME=VALUE` override syntax of `--limit` ([`Limits::set`]) and the wording of the budget
//! diagnostics ([`exceeded`]): each names the budget, the value reached, the limit and the
//! flag that raises it, at the source span that reached it. The codes:
//!
//! - `E280` `matrix_elements`: elements of one matrix (checked before the matrix is made).
//! - `E281` `variables`: scalar variables of the whole network.
//! - `E282` `expr_nodes`: expression nodes built while lowering (shared nodes count once
//!   where they are made; a derivative or an inlined call counts what it adds; a matrix
//!   product of fewer than `lower::BLOCK_PRODUCT` multiply-adds also counts its operands'
//!   code once per use, as it is scalarised and each element of the result is compiled on
//!   its own; a larger product is a whole-matrix block and counts its operands once).
//! - `E283` `edges`: edges one edge statement generates (its from × to product).
//! - `E284` `instances`: template instances of the whole network.
//! - `E285` `includes`: files pasted by `include` (each paste counts).
//! - `E286` `statements`: statements replayed while building (a template's body counts once
//!   per instance, a generated header's once per name), so a long body in many instances
//!   cannot run for hours.
//! - `E320` `instructions`: instructions of the compiled program (reported by compile).

use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// The loading budgets (see the module doc for the codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Elements of one matrix.
    pub matrix_elements: u64,
    /// Scalar variables of the network.
    pub variables: u64,
    /// Expression nodes built.
    pub expr_nodes: u64,
    /// Instructions of the compiled program.
    pub instructions: u64,
    /// Edges of one edge statement (from × to).
    pub edges: u64,
    /// Template instances.
    pub instances: u64,
    /// Include pastes.
    pub includes: u64,
    /// Statements replayed.
    pub statements: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            matrix_elements: 1_000_000,
            variables: 2_000_000,
            expr_nodes: 5_000_000,
            instructions: 10_000_000,
            edges: 1_000_000,
            instances: 100_000,
            includes: 10_000,
            statements: 2_000_000,
        }
    }
}

/// The budget names, as `--limit` takes them, with their codes.
pub const NAMES: [(&str, &str); 8] = [
    ("matrix_elements", "E280"),
    ("variables", "E281"),
    ("expr_nodes", "E282"),
    ("edges", "E283"),
    ("instances", "E284"),
    ("includes", "E285"),
    ("statements", "E286"),
    ("instructions", "E320"),
];

impl Limits {
    /// The budget called `name`.
    pub fn get(&self, name: &str) -> Option<u64> {
        Some(match name {
            "matrix_elements" => self.matrix_elements,
            "variables" => self.variables,
            "expr_nodes" => self.expr_nodes,
            "instructions" => self.instructions,
            "edges" => self.edges,
            "instances" => self.instances,
            "includes" => self.includes,
            "statements" => self.statements,
            _ => return None,
        })
    }

    /// Applies one `NAME=VALUE` override (VALUE a positive integer, `_` separators and
    /// `1e6`-style powers of ten allowed); the error says what is wrong.
    pub fn set(&mut self, spec: &str) -> Result<(), String> {
        let Some((name, value)) = spec.split_once('=') else {
            return Err(format!("`{spec}` is not NAME=VALUE"));
        };
        let (name, value) = (name.trim(), value.trim());
        let slot = match name {
            "matrix_elements" => &mut self.matrix_elements,
            "variables" => &mut self.variables,
            "expr_nodes" => &mut self.expr_nodes,
            "instructions" => &mut self.instructions,
            "edges" => &mut self.edges,
            "instances" => &mut self.instances,
            "includes" => &mut self.includes,
            "statements" => &mut self.statements,
            _ => {
                let names: Vec<&str> = NAMES.iter().map(|n| n.0).collect();
                return Err(format!("unknown limit `{name}` (the limits: {})", names.join(", ")));
            }
        };
        *slot = parse_count(value).ok_or_else(|| format!("`{value}` is not a positive integer (for `{name}`)"))?;
        Ok(())
    }
}

/// `1000`, `1_000`, `1e6`.
fn parse_count(s: &str) -> Option<u64> {
    let s = s.replace('_', "");
    if let Ok(n) = s.parse::<u64>() {
        return (n > 0).then_some(n);
    }
    let (m, e) = s.split_once(['e', 'E'])?;
    let (m, e) = (m.parse::<u64>().ok()?, e.parse::<u32>().ok()?);
    m.checked_mul(10u64.checked_pow(e)?).filter(|&n| n > 0)
}

/// The diagnostic of budget `name` (code from [`NAMES`]) reached at `span`.
pub fn exceeded(name: &str, what: &str, reached: u64, limit: u64, span: Span) -> Diagnostic {
    let code = NAMES.iter().find(|n| n.0 == name).map_or("E282", |n| n.1);
    Diagnostic::error(code, format!("{what}: {reached} exceeds the `{name}` budget of {limit}"), span)
        .label(format!("this reaches {reached}"))
        .hint(format!("raise the budget with `--limit {name}=N` if this is intended"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_bad_ones_say_why() {
        let mut l = Limits::default();
        l.set("edges=2_000").unwrap();
        l.set("matrix_elements=1e7").unwrap();
        assert_eq!((l.edges, l.matrix_elements), (2_000, 10_000_000));
        assert!(l.set("edges").unwrap_err().contains("NAME=VALUE"));
        assert!(l.set("edge=3").unwrap_err().contains("unknown limit `edge`"));
        assert!(l.set("edges=0").unwrap_err().contains("positive"));
        assert!(l.set("edges=1e40").is_err());
        for (name, _) in NAMES {
            assert!(l.get(name).is_some(), "{name}");
        }
    }
}
