//! study/objective: what a study maximises or minimises, and its constraints.
//!
//! Owns: the objective and constraint expressions (the `.cdn` expression language, parsed
//! once, names checked against the fields a run has), the fields of one run (every number
//! of `summary.json`, the centre of mass split into `com_end_x`.., the derived `progress`
//! (distance along the heading) and `climb` (rise of the centre of mass), the searched
//! values and the condition's numeric defines and parameters), a constraint's violation
//! (`a <= b` is violated by `a - b` when positive) and its penalty, and the aggregation of a
//! candidate's runs over the conditions (mean or worst).

use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::builtins::Func;
use crate::ir::{scalar, BinOp};
use crate::sim::summary::Summary;
use crate::source::Span;
use crate::syntax::ast::{ExprAst, ExprKind};
use std::collections::BTreeMap;

/// The summary fields an objective may name (besides the searched values).
pub use crate::sim::summary::FIELDS as SUMMARY_FIELDS;

/// The named numbers of one run.
pub type Fields = BTreeMap<String, f64>;

/// The fields of a run's summary.
pub fn summary_fields(s: &Summary) -> Fields {
    s.fields().into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// An expression over a run's fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Expression {
    /// As written.
    pub text: String,
    /// Where it is written.
    pub span: Span,
    ast: ExprAst,
}

/// Whether the objective is maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    /// Larger is better.
    Maximize,
    /// Smaller is better.
    Minimize,
}

/// How a candidate's runs over the conditions make one score.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Over {
    /// The mean.
    Mean,
    /// The worst (the minimum when maximising).
    Worst,
}

/// A constraint `lhs <= rhs` (or `>=`) with its penalty weight.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// The comparison.
    pub expr: Expression,
    /// Penalty per unit of violation.
    pub weight: f64,
}

/// The objective of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    /// The expression.
    pub expr: Expression,
    /// Maximise or minimise.
    pub goal: Goal,
    /// Mean or worst over the conditions.
    pub over: Over,
    /// The value a failed run (diverged, bad value) scores.
    pub failed: f64,
    /// Penalties.
    pub constraints: Vec<Constraint>,
}

impl Expression {
    /// Parses `text`, written at `span` of a study file (the text of a TOML string: spans
    /// inside it are exact when it has no escapes), and checks that it names only `known`
    /// fields (E724).
    pub fn parse(text: &str, span: Span, exact: bool, known: &[String]) -> Result<Expression, Diagnostic> {
        let base = exact.then_some(span.start as usize);
        let ast = crate::syntax::parse_expr(text, base, span).map_err(|mut d| {
            d.code = "E724".into();
            d.message = format!("in the expression `{text}`: {}", d.message);
            d
        })?;
        check(&ast, known)?;
        Ok(Expression { text: text.to_string(), span, ast })
    }

    /// The value over `fields` (a name missing there is NaN).
    pub fn eval(&self, fields: &Fields) -> f64 {
        eval(&self.ast, fields)
    }

    /// For a comparison `a <= b` / `a < b`: `a - b`; for `>=` / `>`: `b - a` (a positive
    /// value is the amount of violation); None for any other expression.
    pub fn violation(&self, fields: &Fields) -> Option<f64> {
        let ExprKind::Binary(op, a, b) = &self.ast.kind else { return None };
        let (a, b) = (eval(a, fields), eval(b, fields));
        match op {
            BinOp::Le | BinOp::Lt => Some(a - b),
            BinOp::Ge | BinOp::Gt => Some(b - a),
            _ => None,
        }
    }

    /// Whether it is a comparison usable as a constraint.
    pub fn is_comparison(&self) -> bool {
        matches!(&self.ast.kind, ExprKind::Binary(BinOp::Le | BinOp::Lt | BinOp::Ge | BinOp::Gt, ..))
    }
}

impl Objective {
    /// The score of one run, penalties included, in the objective's own sense; the
    /// `failed` value when the run failed or scored NaN.
    pub fn score(&self, fields: Option<&Fields>) -> f64 {
        let Some(fields) = fields else { return self.failed };
        let mut v = self.expr.eval(fields);
        for c in &self.constraints {
            let over = c.expr.violation(fields).unwrap_or(0.0);
            if over > 0.0 {
                let p = c.weight * over;
                v = if self.goal == Goal::Maximize { v - p } else { v + p };
            }
        }
        if v.is_nan() {
            self.failed
        } else {
            v
        }
    }

    /// A candidate's score from its runs' scores.
    pub fn aggregate(&self, scores: &[f64]) -> f64 {
        if scores.is_empty() {
            return self.failed;
        }
        match (self.over, self.goal) {
            (Over::Mean, _) => scores.iter().sum::<f64>() / scores.len() as f64,
            (Over::Worst, Goal::Maximize) => scores.iter().copied().fold(f64::INFINITY, f64::min),
            (Over::Worst, Goal::Minimize) => scores.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// The score as a loss (smaller is better), what the optimiser minimises.
    pub fn loss(&self, score: f64) -> f64 {
        if self.goal == Goal::Maximize {
            -score
        } else {
            score
        }
    }

    /// Whether `a` is a better score than `b`.
    pub fn better(&self, a: f64, b: f64) -> bool {
        self.loss(a) < self.loss(b)
    }
}

fn check(e: &ExprAst, known: &[String]) -> Result<(), Diagnostic> {
    crate::ir::stack::deep(|| check_one(e, known))
}

fn check_one(e: &ExprAst, known: &[String]) -> Result<(), Diagnostic> {
    let sub = |xs: &[&ExprAst]| xs.iter().try_for_each(|x| check(x, known));
    match &e.kind {
        ExprKind::Num(_) => Ok(()),
        ExprKind::Name(p) => {
            let name = p.join(".");
            if known.contains(&name) || (p.len() == 1 && crate::model::resolve::constant(&name).is_some()) {
                return Ok(());
            }
            let mut d =
                Diagnostic::error("E724", format!("`{name}` is not a field of a run"), e.span).label("unknown name");
            d.hint = did_you_mean(&name, known.iter().map(String::as_str)).or_else(|| {
                Some(format!(
                    "the fields are the numbers of summary.json ({}) and the searched values",
                    SUMMARY_FIELDS.join(", ")
                ))
            });
            Err(d)
        }
        ExprKind::Unary(_, a) | ExprKind::Square(a) => sub(&[a]),
        ExprKind::Binary(_, a, b) => sub(&[a, b]),
        ExprKind::Cond(c, a, b) => sub(&[c, a, b]),
        ExprKind::Call(f, args) => match Func::lookup(f) {
            Some((_, lo, hi)) if (lo..=hi).contains(&args.len()) => sub(&args.iter().collect::<Vec<_>>()),
            Some((_, lo, hi)) => Err(Diagnostic::error(
                "E724",
                format!("`{f}` takes {lo} to {hi} arguments, not {}", args.len()),
                e.span,
            )
            .label("wrong number of arguments")),
            None => Err(Diagnostic::error("E724", format!("`{f}` is not a function an objective may call"), e.span)
                .label("unknown function")
                .hint(
                    did_you_mean(f, Func::names())
                        .unwrap_or_else(|| "use the math functions of the .cdn language".into()),
                )),
        },
        _ => Err(Diagnostic::error("E724", "an objective is a scalar expression over a run's fields", e.span)
            .label("not allowed here")
            .hint("use numbers, field names, operators, `c ? a : b` and math functions")),
    }
}

fn eval(e: &ExprAst, f: &Fields) -> f64 {
    crate::ir::stack::deep(|| eval_one(e, f))
}

fn eval_one(e: &ExprAst, f: &Fields) -> f64 {
    match &e.kind {
        ExprKind::Num(v) => *v,
        ExprKind::Name(p) => {
            let name = p.join(".");
            f.get(&name).copied().or_else(|| crate::model::resolve::constant(&name)).unwrap_or(f64::NAN)
        }
        ExprKind::Unary(op, a) => scalar::unop(*op, eval(a, f)),
        ExprKind::Square(a) => {
            let a = eval(a, f);
            a * a
        }
        ExprKind::Binary(op, a, b) => scalar::binop(*op, eval(a, f), eval(b, f)),
        ExprKind::Cond(c, a, b) => {
            if scalar::truth(eval(c, f)) {
                eval(a, f)
            } else {
                eval(b, f)
            }
        }
        ExprKind::Call(name, args) => {
            let vals: Vec<f64> = args.iter().map(|a| eval(a, f)).collect();
            Func::lookup(name).map_or(f64::NAN, |(func, _, _)| crate::ir::builtins::call(func, &vals))
        }
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::FileId;

    fn expr(text: &str, known: &[&str]) -> Result<Expression, Diagnostic> {
        let known: Vec<String> = known.iter().map(|s| s.to_string()).collect();
        Expression::parse(text, Span::new(FileId(0), 0, text.len()), true, &known)
    }

    #[test]
    fn evaluates_over_fields() {
        let e =
            expr("distance - 0.001 * motor_energy_j + max(a.b, 2)^2", &["distance", "motor_energy_j", "a.b"]).unwrap();
        let f: Fields = [("distance".into(), 50.0), ("motor_energy_j".into(), 1000.0), ("a.b".into(), 3.0)].into();
        assert_eq!(e.eval(&f), 50.0 - 1.0 + 9.0);
        let c = expr("a.b <= 2", &["a.b"]).unwrap();
        assert_eq!(c.violation(&f), Some(1.0));
        assert!(expr("x + 1", &["distance"]).unwrap_err().message.contains("`x`"));
        assert_eq!(expr("nosuch(1)", &[]).unwrap_err().code, "E724");
    }

    #[test]
    fn worst_and_mean_over_conditions() {
        let known = vec!["distance".to_string()];
        let e = Expression::parse("distance", Span::new(FileId(0), 0, 8), true, &known).unwrap();
        let mut o = Objective { expr: e, goal: Goal::Maximize, over: Over::Worst, failed: -1e6, constraints: vec![] };
        assert_eq!(o.aggregate(&[3.0, 1.0, 2.0]), 1.0);
        o.over = Over::Mean;
        assert_eq!(o.aggregate(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(o.score(None), -1e6);
        assert!(o.better(2.0, 1.0));
    }
}
