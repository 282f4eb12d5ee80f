//! Pest pairs of an expression to [`ExprAst`], one function per precedence level.

use super::ast::{BinOp, ExprAst, ExprKind, UnOp};
use super::Rule;
use crate::diagnostic::Diagnostic;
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

fn ternary(p: Pair<Rule>, pos: &Pos) -> Res {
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
        let (op, rhs) = match fixed {
            Some(op) => (op, q),
            None => (bin_op(q.as_str()), it.next().expect("rhs")),
        };
        let r = binary_level(rhs, pos)?;
        let span = acc.span.to(r.span);
        acc = ExprAst { kind: ExprKind::Binary(op, Box::new(acc), Box::new(r)), span };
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

fn power(p: Pair<Rule>, pos: &Pos) -> Res {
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
            _ => return Err(unsupported(span, "the transpose `ᵀ`")),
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
        Rule::e_path => Ok(ExprAst { kind: ExprKind::Name(q.into_inner().map(|n| n.as_str().to_string()).collect()), span }),
        Rule::call => {
            let mut it = q.into_inner();
            let f = it.next().expect("callee").as_str().to_string();
            let args = it.map(|a| ternary(a, pos)).collect::<Result<Vec<_>, _>>()?;
            Ok(ExprAst { kind: ExprKind::Call(f, args), span })
        }
        Rule::e_matrix => Err(unsupported(span, "matrix literals")),
        _ => ternary(q, pos),
    }
}

fn unsupported(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error("E104", format!("{what} are not supported by this version of tensile yet"), span)
        .label("not supported yet")
        .note("vectors and matrices come with the full language; write scalar equations for now")
}
