//! Calls: user functions (inlined), `rand`, matrix built-ins, linear-algebra blocks and the
//! elementwise scalar built-ins.
//!
//! User functions `f(x, k = 2)(implicit) = "body"` are found in the calling scope's node and
//! its ancestors (a template instance's redefinition replaces the template's), and inlined:
//! the body is lowered in the defining node with the arguments bound to the parameters and
//! implicit arguments looked up by name at the call site. Inlining keeps the evaluation as
//! fast as writing the body out. Errors: E221 arity, E222 unknown function, E225 recursion.

use super::matrix::{self, Mat};
use super::resolve::{Resolver, Scope};
use super::tree::TFunc;
use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::{BinOp, BlockOp, Expr, Func, Term};
use crate::model::network::{Block, BlockArg};
use crate::source::Span;
use crate::syntax::ast::ExprAst;

/// Deepest nesting of user-function calls (a recursive function stops here).
pub const MAX_CALL_DEPTH: usize = 32;

/// Built-ins that work on whole matrices (reference 2.3).
pub const MATRIX_NAMES: &[&str] = &[
    "zeros",
    "eye",
    "diag",
    "tril",
    "triu",
    "transpose",
    "vcat",
    "length",
    "size",
    "sum",
    "product",
    "sqsum",
    "csum",
    "rsum",
    "inv",
    "pinv",
    "linsolve",
    "qr",
];

impl Resolver<'_> {
    /// Lowers a call.
    pub fn call(&mut self, f: &str, args: &[ExprAst], span: Span, scope: Scope) -> Option<Mat> {
        // Codyn's symbol aliases.
        let f = match f {
            "∑" => "sum",
            "∏" => "product",
            other => other,
        };
        if let Some((def_node, func)) = self.find_function(f, scope) {
            return self.inline(&func, def_node, args, span, scope);
        }
        let mut lowered = Vec::with_capacity(args.len());
        for a in args {
            lowered.push((self.lower(a, scope)?, a.span));
        }
        if f == "rand" {
            return self.rand(&lowered, span);
        }
        if let Some(m) = self.matrix_call(f, &lowered, span) {
            return m;
        }
        self.scalar_call(f, &lowered, span)
    }

    fn find_function(&self, f: &str, scope: Scope) -> Option<(usize, TFunc)> {
        for n in self.scope_chain(scope) {
            if let Some(func) = self.tree.nodes[n].functions.iter().find(|g| g.name == f) {
                return Some((n, func.clone()));
            }
        }
        None
    }

    fn inline(&mut self, func: &TFunc, def_node: usize, args: &[ExprAst], span: Span, scope: Scope) -> Option<Mat> {
        if self.locals.len() >= MAX_CALL_DEPTH {
            self.errors.push(
                Diagnostic::error("E225", format!("calls of `{}` nest deeper than {MAX_CALL_DEPTH}", func.name), span)
                    .label("too deep")
                    .hint("user functions are inlined, so a function cannot call itself"),
            );
            return None;
        }
        let required = func.params.iter().filter(|(_, d)| d.is_none()).count();
        if args.len() < required || args.len() > func.params.len() {
            self.arity(&func.name, required, func.params.len(), args.len(), span);
            return None;
        }
        let mut bound = Vec::new();
        for (i, (p, default)) in func.params.iter().enumerate() {
            let m = match (args.get(i), default) {
                (Some(a), _) => self.lower(a, scope)?,
                (None, Some(d)) => self.lower_text(d, Scope::Node(def_node))?,
                (None, None) => unreachable!("arity checked"),
            };
            bound.push((p.clone(), m));
        }
        for name in &func.implicit {
            let Some(s) = self.lookup(std::slice::from_ref(name), scope) else {
                self.errors.push(
                    Diagnostic::error(
                        "E220",
                        format!("implicit argument `{name}` of `{}` is not defined where it is called", func.name),
                        span,
                    )
                    .label("called here")
                    .with_label(func.span, "declared here"),
                );
                return None;
            };
            bound.push((name.clone(), self.slot_mat(s, false)));
        }
        self.locals.push(bound);
        let out = self.lower_text(&func.body, Scope::Node(def_node));
        self.locals.pop();
        out
    }

    /// `rand()`, `rand(b)`, `rand(a, b)`: one draw per element, each drawn once per step.
    fn rand(&mut self, args: &[(Mat, Span)], span: Span) -> Option<Mat> {
        let lerp = |v: Vec<Expr>| Expr::Call(Func::Lerp, v);
        let mut m = match args {
            [] => Mat::scalar(Expr::Const(f64::NAN)),
            [(b, _)] => b.clone().map(|b| lerp(vec![Expr::Const(f64::NAN), Expr::Const(0.0), b])),
            [(a, sa), (b, sb)] => {
                let z = matrix::zip(&[a, b], |mut v| {
                    v.insert(0, Expr::Const(f64::NAN));
                    lerp(v)
                });
                self.shaped(z, (a, *sa), (b, *sb), "the bounds of `rand`")?
            }
            _ => {
                self.arity("rand", 0, 2, args.len(), span);
                return None;
            }
        };
        for x in &mut m.e {
            let draw = Expr::Rand(self.rand_count);
            self.rand_count += 1;
            *x = match x.term() {
                Term::Call(Func::Lerp, v) => {
                    Expr::Call(Func::Lerp, std::iter::once(draw).chain(v[1..].iter().cloned()).collect())
                }
                _ => draw,
            };
        }
        Some(m)
    }

    /// Matrix built-ins; None when `f` is not one (or not in this arity).
    fn matrix_call(&mut self, f: &str, args: &[(Mat, Span)], span: Span) -> Option<Option<Mat>> {
        let one = |args: &[(Mat, Span)]| if args.len() == 1 { Some(args[0].0.clone()) } else { None };
        let r = match (f, args.len()) {
            ("zeros", _) => self.dims(args, span).map(|(r, c)| matrix::zeros(r, c)),
            ("eye", 1) => self.dims(args, span).map(|(r, _)| matrix::eye(r)),
            ("diag", 1) => {
                let m = &args[0].0;
                let n = m.e.len();
                if (m.rows == 1 || m.cols == 1) && self.fits(n, n, span).is_none() {
                    return Some(None);
                }
                Some(matrix::diag(m))
            }
            ("tril", 1) => Some(matrix::triangle(&args[0].0, true)),
            ("triu", 1) => Some(matrix::triangle(&args[0].0, false)),
            ("transpose", 1) => Some(args[0].0.transpose()),
            ("vcat", _) => {
                let m = matrix::vcat(&args.iter().map(|a| a.0.clone()).collect::<Vec<_>>());
                if m.is_none() && args.len() >= 2 {
                    self.mismatch("vcat needs equal column counts", (&args[0].0, args[0].1), (&args[1].0, args[1].1));
                }
                m
            }
            ("length", 1) => Some(Mat::scalar(Expr::Const(args[0].0.e.len() as f64))),
            ("size", 1) => Some(Mat {
                rows: 1,
                cols: 2,
                e: vec![Expr::Const(args[0].0.rows as f64), Expr::Const(args[0].0.cols as f64)],
            }),
            ("size", 2) => {
                let dim = self.constant_of(&args[1].0.e[0]);
                let m = &args[0].0;
                Some(Mat::scalar(Expr::Const(if dim == Some(0.0) { m.rows as f64 } else { m.cols as f64 })))
            }
            ("sum" | "product" | "sqsum" | "hypot" | "min" | "max", 1) => {
                one(args).and_then(|m| matrix::reduce(f, &m)).map(Mat::scalar)
            }
            ("sum", 2) => return Some(self.elementwise(BinOp::Add, (&args[0].0, args[0].1), (&args[1].0, args[1].1))),
            ("product", 2) => {
                return Some(self.elementwise(BinOp::Mul, (&args[0].0, args[0].1), (&args[1].0, args[1].1)))
            }
            ("sqsum", 2) => {
                let sq = |m: &Mat| m.clone().map(|x| matrix::bin(BinOp::Mul, x.clone(), x));
                let (a, b) = (sq(&args[0].0), sq(&args[1].0));
                return Some(self.elementwise(BinOp::Add, (&a, args[0].1), (&b, args[1].1)));
            }
            ("csum", 1) => Some(matrix::csum(&args[0].0)),
            ("rsum", 1) => Some(matrix::rsum(&args[0].0)),
            ("inv", 1) => self.block(BlockOp::Inv, args, span),
            ("pinv", 1) => self.block(BlockOp::Pinv, args, span),
            ("linsolve", 2) => self.block(BlockOp::Linsolve, args, span),
            ("qr", 1) => self.block(BlockOp::Qr, args, span),
            _ if MATRIX_NAMES.contains(&f) => {
                self.errors.push(
                    Diagnostic::error("E221", format!("`{f}` does not take {} argument(s)", args.len()), span)
                        .label("wrong number of arguments"),
                );
                return Some(None);
            }
            _ => return None,
        };
        Some(r)
    }

    /// `zeros(r, c)`, `zeros([r, c])`, `zeros(size(x))`, `eye(n)`: constant dimensions.
    fn dims(&mut self, args: &[(Mat, Span)], span: Span) -> Option<(usize, usize)> {
        let flat: Vec<Expr> = args.iter().flat_map(|a| a.0.e.iter().cloned()).collect();
        let vals: Option<Vec<f64>> = flat.iter().map(|x| self.constant_of(x)).collect();
        let ok = |v: f64| v >= 0.0 && v.fract() == 0.0 && v <= 1e15;
        let (r, c) = match vals.as_deref() {
            Some([n]) if ok(*n) => (*n as usize, *n as usize),
            Some([r, c]) if ok(*r) && ok(*c) => (*r as usize, *c as usize),
            _ => {
                self.errors.push(
                    Diagnostic::error("E272", "matrix dimensions must be non-negative integer constants", span)
                        .label("not constant dimensions")
                        .hint("all shapes are static: write zeros(3, 1), zeros([3, 1]) or zeros(size(x))"),
                );
                return None;
            }
        };
        self.fits(r, c, span)?;
        Some((r, c))
    }

    pub(super) fn block(&mut self, op: BlockOp, args: &[(Mat, Span)], span: Span) -> Option<Mat> {
        let a = &args[0].0;
        let (rows, cols) = match op {
            BlockOp::Inv if a.rows == a.cols => (a.rows, a.cols),
            BlockOp::Pinv => (a.cols, a.rows),
            BlockOp::Linsolve if a.rows == a.cols && args[1].0.rows == a.rows => (a.rows, args[1].0.cols),
            BlockOp::Qr => (a.rows, a.rows + a.cols),
            BlockOp::MatMul if a.cols == args[1].0.rows => (a.rows, args[1].0.cols),
            BlockOp::Linsolve if a.rows == a.cols => {
                self.mismatch(
                    "linsolve(A, B) needs as many rows in B as in A",
                    (a, args[0].1),
                    (&args[1].0, args[1].1),
                );
                return None;
            }
            _ => {
                self.errors.push(
                    Diagnostic::error("E271", format!("this needs a square matrix, not {}", a.shape()), args[0].1)
                        .label(format!("this is {}", a.shape())),
                );
                return None;
            }
        };
        let b = self.blocks.len() as u32;
        let block_args = args
            .iter()
            .map(|(m, _)| BlockArg { elems: m.e.clone(), rows: m.rows as u32, cols: m.cols as u32 })
            .collect();
        self.blocks.push(Block { op, args: block_args, rows: rows as u32, cols: cols as u32, span });
        Some(Mat { rows, cols, e: (0..rows * cols).map(|k| Expr::BlockOut(b, k as u32)).collect() })
    }

    fn scalar_call(&mut self, f: &str, args: &[(Mat, Span)], span: Span) -> Option<Mat> {
        let Some((func, lo, hi)) = Func::lookup(f) else {
            let mut d = Diagnostic::error("E222", format!("unknown function `{f}`"), span)
                .label("not a built-in or user function");
            d.hint = match f {
                "log" => Some("Codyn has `ln` (natural logarithm) and `log10`".into()),
                "mod" => Some("use the `%` operator (floored modulo)".into()),
                _ => did_you_mean(f, Func::names().chain(MATRIX_NAMES.iter().copied())),
            };
            self.errors.push(d);
            return None;
        };
        if args.len() < lo || args.len() > hi {
            self.arity(f, lo, hi, args.len(), span);
            return None;
        }
        let mats: Vec<&Mat> = args.iter().map(|a| &a.0).collect();
        self.fits_zip(&mats, span)?;
        let m = matrix::zip(&mats, |v| Expr::Call(func, v));
        if m.is_none() {
            self.mismatch(
                &format!("the arguments of `{f}` work elementwise"),
                (&args[0].0, args[0].1),
                (&args[1].0, args[1].1),
            );
        }
        m
    }

    /// E221.
    pub fn arity(&mut self, f: &str, lo: usize, hi: usize, got: usize, span: Span) {
        let want = if lo == hi { format!("{lo}") } else { format!("{lo} to {hi}") };
        let mut d = Diagnostic::error("E221", format!("`{f}` takes {want} argument(s), {got} given"), span)
            .label("wrong number of arguments");
        if matches!(f, "min" | "max" | "hypot") && got > 2 {
            d = d.hint(format!("as in Codyn, nest the calls: `{f}(a, {f}(b, c))`"));
        }
        self.errors.push(d);
    }
}
