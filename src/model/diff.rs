//! The time derivative of an expression, `expr'` (reference 1.4): the chain rule through
//! algebraic variables and user functions down to states, whose derivative is their sum of
//! derivative actions (`Expr::Deriv`), and to `t` (derivative 1).
//!
//! This is what the arbitrary-waveform oscillator of thesis equation 6.10 needs:
//! `g(φ)'` with `g(φ) = A sin(φ)` becomes `A cos(φ) φ'`. Error: E223 for a function or a
//! value (random draws, delays, blocks, file inputs) that has no derivative here.

use super::matrix::Mat;
use super::resolve::Resolver;
use crate::diagnostic::Diagnostic;
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, Func, Term, UnOp};
use crate::source::Span;

/// Deepest chain of algebraic variables followed.
const MAX_DEPTH: usize = 64;

fn c(v: f64) -> Expr {
    Expr::Const(v)
}

fn is(e: &Expr, v: f64) -> bool {
    e.as_const() == Some(v)
}

fn add(a: Expr, b: Expr) -> Expr {
    if is(&a, 0.0) {
        b
    } else if is(&b, 0.0) {
        a
    } else {
        Expr::Binary(BinOp::Add, a, b)
    }
}

fn sub(a: Expr, b: Expr) -> Expr {
    if is(&b, 0.0) {
        a
    } else {
        Expr::Binary(BinOp::Sub, a, b)
    }
}

fn mul(a: Expr, b: Expr) -> Expr {
    if is(&a, 0.0) || is(&b, 0.0) {
        c(0.0)
    } else if is(&a, 1.0) {
        b
    } else if is(&b, 1.0) {
        a
    } else {
        Expr::Binary(BinOp::Mul, a, b)
    }
}

fn div(a: Expr, b: Expr) -> Expr {
    if is(&a, 0.0) {
        c(0.0)
    } else {
        Expr::Binary(BinOp::Div, a, b)
    }
}

fn call(f: Func, args: Vec<Expr>) -> Expr {
    Expr::Call(f, args)
}

fn neg(a: Expr) -> Expr {
    if is(&a, 0.0) {
        a
    } else {
        Expr::Unary(UnOp::Neg, a)
    }
}

impl Resolver<'_> {
    /// `m'` elementwise.
    pub fn time_derivative(&mut self, m: Mat, span: Span) -> Option<Mat> {
        let mut out = Vec::with_capacity(m.e.len());
        for e in &m.e {
            out.push(self.d(e, span, 0)?);
        }
        Some(Mat { rows: m.rows, cols: m.cols, e: out })
    }

    fn unsupported(&mut self, what: &str, span: Span) -> Option<Expr> {
        self.errors.push(Diagnostic::error("E223", format!("cannot take the time derivative of {what}"), span)
            .label("no derivative")
            .hint("derivatives follow algebraic variables and user functions down to states and `t`; write the derivative out by hand here"));
        None
    }

    /// The derivative of `e`, memoised by node (a shared node is differentiated once and
    /// its derivative shared), each new node charged to the `expr_nodes` budget.
    fn d(&mut self, e: &Expr, span: Span, depth: usize) -> Option<Expr> {
        if let Some(r) = self.dmemo.get(e) {
            return Some(r.clone());
        }
        let r = deep(|| self.d_here(e, span, depth))?;
        self.charge(4, span)?;
        self.dmemo.put(e, r.clone());
        Some(r)
    }

    fn d_here(&mut self, e: &Expr, span: Span, depth: usize) -> Option<Expr> {
        if depth > MAX_DEPTH {
            return self.unsupported("a chain of variables this deep", span);
        }
        Some(match e.term() {
            Term::Const(_) => c(0.0),
            Term::Var(id) => return self.d_var(*id, span, depth),
            Term::Deriv(_) => return self.unsupported("a derivative (second derivatives of states)", span),
            Term::Rand(_) | Term::Delayed(_) | Term::BlockOut(..) | Term::Input(..) => {
                return self.unsupported("a random draw, delay, file input or whole-matrix operation (`inv`, `pinv`, `linsolve`, `qr`, a product of 4 096 or more multiply-adds)", span)
            }
            Term::Unary(UnOp::Neg, a) => neg(self.d(a, span, depth)?),
            Term::Unary(UnOp::Plus, a) => self.d(a, span, depth)?,
            Term::Unary(UnOp::Not, _) => c(0.0),
            Term::Binary(op, a, b) => self.d_binary(*op, a, b, span, depth)?,
            Term::Cond(k, a, b) => Expr::Cond(k.clone(), self.d(a, span, depth)?, self.d(b, span, depth)?),
            Term::Call(f, args) => self.d_call(*f, args, span, depth)?,
        })
    }

    fn d_var(&mut self, id: crate::ir::VarId, span: Span, depth: usize) -> Option<Expr> {
        let (s, k) = self.refs[id.0 as usize];
        match s {
            0 => return Some(c(1.0)),
            1 => return Some(c(0.0)),
            _ => {}
        }
        let var = self.slots[s].var.expect("slots past t and dt hold variables");
        if var.flags.integrated {
            return Some(Expr::Deriv(id));
        }
        if var.flags.input || var.flags.once {
            return Some(c(0.0));
        }
        if let Some(done) = self.derivs.get(&(s, k)) {
            return done.clone();
        }
        self.resolve_slot(s);
        let inner = self.slots[s].value.as_ref()?.e.get(k)?.clone();
        let r = self.d(&inner, span, depth + 1);
        if r.is_some() || !self.over {
            self.derivs.insert((s, k), r.clone());
        }
        r
    }

    fn d_binary(&mut self, op: BinOp, a: &Expr, b: &Expr, span: Span, depth: usize) -> Option<Expr> {
        let (da, db) = (self.d(a, span, depth)?, self.d(b, span, depth)?);
        let (a, b) = (a.clone(), b.clone());
        Some(match op {
            BinOp::Add => add(da, db),
            BinOp::Sub => sub(da, db),
            BinOp::Mul => add(mul(da, b), mul(a, db)),
            BinOp::Div => div(sub(mul(da, b.clone()), mul(a, db)), mul(b.clone(), b)),
            BinOp::Pow => match b.as_const() {
                Some(n) => mul(mul(c(n), Expr::Binary(BinOp::Pow, a, c(n - 1.0))), da),
                None => {
                    let pow = Expr::Binary(BinOp::Pow, a.clone(), b.clone());
                    mul(pow, add(mul(db, call(Func::Ln, vec![a.clone()])), div(mul(b, da), a)))
                }
            },
            BinOp::Mod => da,
            _ => c(0.0),
        })
    }

    fn d_call(&mut self, f: Func, args: &[Expr], span: Span, depth: usize) -> Option<Expr> {
        let x = args[0].clone();
        let dx = self.d(&x, span, depth)?;
        let one = |f: Func, x: Expr| call(f, vec![x]);
        Some(match f {
            Func::Sin => mul(one(Func::Cos, x), dx),
            Func::Cos => neg(mul(one(Func::Sin, x), dx)),
            Func::Tan => div(dx, mul(one(Func::Cos, x.clone()), one(Func::Cos, x))),
            Func::Exp => mul(one(Func::Exp, x), dx),
            Func::Ln => div(dx, x),
            Func::Sqrt => div(dx, mul(c(2.0), one(Func::Sqrt, x))),
            Func::Sinh => mul(one(Func::Cosh, x), dx),
            Func::Cosh => mul(one(Func::Sinh, x), dx),
            Func::Tanh => mul(sub(c(1.0), mul(one(Func::Tanh, x.clone()), one(Func::Tanh, x))), dx),
            Func::Asin => div(dx, one(Func::Sqrt, sub(c(1.0), mul(x.clone(), x)))),
            Func::Acos => neg(div(dx, one(Func::Sqrt, sub(c(1.0), mul(x.clone(), x))))),
            Func::Atan => div(dx, add(c(1.0), mul(x.clone(), x))),
            Func::Abs => mul(one(Func::Sign, x), dx),
            Func::Atan2 => {
                let (y, xx) = (args[0].clone(), args[1].clone());
                let dxx = self.d(&xx, span, depth)?;
                div(sub(mul(xx.clone(), dx), mul(y.clone(), dxx)), add(mul(xx.clone(), xx), mul(y.clone(), y)))
            }
            Func::Hypot if args.len() == 2 => {
                let y = args[1].clone();
                let dy = self.d(&y, span, depth)?;
                div(add(mul(x.clone(), dx), mul(y.clone(), dy)), call(Func::Hypot, vec![x, y]))
            }
            Func::Floor | Func::Ceil | Func::Round | Func::Sign => c(0.0),
            _ => return self.unsupported(&format!("`{}(...)`", f.name()), span),
        })
    }
}
