//! Pest pairs of an expression to [`ExprAst`], one function per precedence level.

use super::ast::{BinOp, ExprAst, ExprKind, IndexArg, UnOp};
use super::Rule;
use crate::diagnostic::Diagnostic;
use crate::ir::stack::deep;
use crate::source::{FileId, Span};
use pest::iterators::{Pair, Pairs};

/// Where expression offsets point to.
pub(super) struct Pos {
    pub file: FileId,
    pub offset: usize,
    /// When set, every node gets this span (the text came out of the macro layer).
    pub whole: Option<Span>,
}

impl Pos {
    fn span(&self, p: &Pair<Rule>) -> Span {
        if let Some(w) = self.whole {
            return w;
        }
        let s = p.as_span();
        Span::new(self.file, self.offset + s.start(), self.offset + s.end())
    }
}

type Res = Result<ExprAst, Diagnostic>;

pub(super) fn expression(mut pairs: Pairs<Rule>, pos: &Pos) -> Res {
    let e = pairs.next().expect("expression rule");
    ternary(e.into_inner().next().expect("ternary"), pos)
}

/// Every nesting (`?:`, brackets, call arguments) passes through here: one [`deep`] step.
fn ternary(p: Pair<Rule>, pos: &Pos) -> Res {
    deep(|| ternary_here(p, pos))
}

fn ternary_here(p: Pair<Rule>, pos: &Pos) -> Res {
    let span = pos.span(&p);
    let mut it = p.into_inner();
    let c = binary_level(it.next().expect("condition"), pos)?;
    match (it.next(), it.next()) {
        (Some(a), Some(b)) => {
            let kind = ExprKind::Cond(Box::new(c), Box::new(ternary(a, pos)?), Box::new(ternary(b, pos)?));
            Ok(ExprAst { kind, span })
        }
        _ => Ok(c),
    }
}

/// Any left-associative binary level: operand (op operand)*.
fn binary_level(p: Pair<Rule>, pos: &Pos) -> Res {
    match p.as_rule() {
        Rule::unary => return unary(p, pos),
        Rule::ternary => return ternary(p, pos),
        _ => {}
    }
    let fixed = match p.as_rule() {
        Rule::or_expr => Some(BinOp::Or),
        Rule::and_expr => Some(BinOp::And),
        _ => None,
    };
    let mut it = p.into_inner();
    let mut acc = binary_level(it.next().expect("operand"), pos)?;
    while let Some(q) = it.next() {
        let (op, elementwise, rhs) = match fixed {
            Some(op) => (op, false, q),
            None => (bin_op(q.as_str()), q.as_str() == ".*", it.next().expect("rhs")),
        };
        let r = binary_level(rhs, pos)?;
        let span = acc.span.to(r.span);
        let kind = if elementwise {
            ExprKind::ElemMul(Box::new(acc), Box::new(r))
        } else {
            ExprKind::Binary(op, Box::new(acc), Box::new(r))
        };
        acc = ExprAst { kind, span };
    }
    Ok(acc)
}

fn bin_op(s: &str) -> BinOp {
    match s {
        "==" => BinOp::Eq,
        "!=" => BinOp::Ne,
        "<=" => BinOp::Le,
        ">=" => BinOp::Ge,
        "<" => BinOp::Lt,
        ">" => BinOp::Gt,
        "+" => BinOp::Add,
        "-" => BinOp::Sub,
        "/" => BinOp::Div,
        "%" => BinOp::Mod,
        _ => BinOp::Mul,
    }
}

fn unary(p: Pair<Rule>, pos: &Pos) -> Res {
    let span = pos.span(&p);
    let mut ops = Vec::new();
    let mut operand = None;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::unary_op => ops.push(match q.as_str() {
                "-" => UnOp::Neg,
                "+" => UnOp::Plus,
                _ => UnOp::Not,
            }),
            _ => operand = Some(power(q, pos)?),
        }
    }
    let mut e = operand.expect("unary operand");
    for op in ops.into_iter().rev() {
        e = ExprAst { kind: ExprKind::Unary(op, Box::new(e)), span };
    }
    Ok(e)
}

/// `a ^ b ^ ...` nests through here: one [`deep`] step.
fn power(p: Pair<Rule>, pos: &Pos) -> Res {
    deep(|| power_here(p, pos))
}

fn power_here(p: Pair<Rule>, pos: &Pos) -> Res {
    let span = pos.span(&p);
    let mut it = p.into_inner();
    let base = postfix(it.next().expect("base"), pos)?;
    match (it.next(), it.next()) {
        (Some(_op), Some(exp)) => {
            let e = unary(exp, pos)?;
            Ok(ExprAst { kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(e)), span })
        }
        _ => Ok(base),
    }
}

fn postfix(p: Pair<Rule>, pos: &Pos) -> Res {
    let mut it = p.into_inner();
    let mut e = primary(it.next().expect("primary"), pos)?;
    for op in it {
        let span = e.span.to(pos.span(&op));
        let inner = op.into_inner().next().expect("postfix kind");
        e = match inner.as_rule() {
            Rule::e_prime => ExprAst { kind: ExprKind::Prime(Box::new(e)), span },
            Rule::e_square => ExprAst { kind: ExprKind::Square(Box::new(e)), span },
            Rule::e_transpose => ExprAst { kind: ExprKind::Transpose(Box::new(e)), span },
            _ => {
                let args = inner.into_inner().map(|a| index_arg(a, pos)).collect::<Result<Vec<_>, _>>()?;
                ExprAst { kind: ExprKind::Index(Box::new(e), args), span }
            }
        };
    }
    Ok(e)
}

fn primary(p: Pair<Rule>, pos: &Pos) -> Res {
    let q = p.into_inner().next().expect("primary child");
    let span = pos.span(&q);
    match q.as_rule() {
        Rule::e_number => q
            .as_str()
            .parse::<f64>()
            .map(|v| ExprAst { kind: ExprKind::Num(v), span })
            .map_err(|_| Diagnostic::error("E103", format!("bad number `{}`", q.as_str()), span)),
        Rule::e_path => {
            Ok(ExprAst { kind: ExprKind::Name(q.into_inner().map(|n| n.as_str().to_string()).collect()), span })
        }
        Rule::call => {
            let mut it = q.into_inner();
            let f = it.next().expect("callee").as_str().to_string();
            let args = it.map(|a| ternary(a, pos)).collect::<Result<Vec<_>, _>>()?;
            Ok(ExprAst { kind: ExprKind::Call(f, args), span })
        }
        Rule::e_matrix => {
            let mut rows = Vec::new();
            for r in q.into_inner() {
                rows.push(r.into_inner().map(|x| ternary(x, pos)).collect::<Result<Vec<_>, _>>()?);
            }
            Ok(ExprAst { kind: ExprKind::Matrix(rows), span })
        }
        Rule::e_symbolic => {
            let mut it = q.into_inner();
            let op = it.next().expect("symbolic operator").as_str();
            let mut parts = it.map(|x| ternary(x, pos)).collect::<Result<Vec<_>, _>>()?;
            if op == "simplify" && parts.len() == 1 {
                return Ok(parts.pop().expect("one part"));
            }
            Err(Diagnostic::error("E105", format!("the symbolic operator `{op}[...]` is not supported"), span)
                .label("Codyn's symbolic operator")
                .hint("write the derivative out by hand (`expr'` and `dt[expr]` give time derivatives); `simplify[expr]` is expr"))
        }
        Rule::e_dt => {
            let mut it = q.into_inner();
            let mut e = ternary(it.next().expect("dt expression"), pos)?;
            let order = match it.next() {
                Some(n) => match n.as_str().parse::<u32>() {
                    Ok(k @ 1..=8) => k,
                    _ => {
                        let at = pos.span(&n);
                        return Err(Diagnostic::error("E103", format!("bad derivative order `{}`", n.as_str()), at)
                            .label("an order from 1 to 8")
                            .hint("`dt[x, 2]` is the second time derivative of x"));
                    }
                },
                None => 1,
            };
            for _ in 0..order {
                e = ExprAst { kind: ExprKind::Prime(Box::new(e)), span };
            }
            Ok(e)
        }
        Rule::e_delayed => {
            let parts = q.into_inner().map(|x| ternary(x, pos)).collect::<Result<Vec<_>, _>>()?;
            let mut it = parts.into_iter();
            let expr = Box::new(it.next().expect("delayed expression"));
            let (initial, delay) = match (it.next(), it.next()) {
                (Some(i), Some(d)) => (Some(Box::new(i)), Box::new(d)),
                (Some(d), None) => (None, Box::new(d)),
                _ => unreachable!("grammar gives 2 or 3 parts"),
            };
            Ok(ExprAst { kind: ExprKind::Delayed { expr, initial, delay }, span })
        }
        _ => ternary(q, pos),
    }
}

fn index_arg(p: Pair<Rule>, pos: &Pos) -> Result<IndexArg, Diagnostic> {
    let q = p.into_inner().next().expect("index argument");
    if q.as_rule() != Rule::index_range {
        return Ok(IndexArg::At(ternary(q, pos)?));
    }
    let colon = q.as_span().start() + q.as_str().find(':').expect("a range has a colon");
    let (mut lo, mut hi) = (None, None);
    for part in q.into_inner() {
        let before = part.as_span().start() < colon;
        let e = ternary(part, pos)?;
        if before {
            lo = Some(e)
        } else {
            hi = Some(e)
        }
    }
    Ok(IndexArg::Range(lo, hi))
}
