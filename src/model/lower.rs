//! Lowering expressions: [`ExprAst`] (names, matrices) to [`Mat`] of scalar [`Expr`]s.
//!
//! Owns: operators with broadcasting and the matrix product, matrix literals and
//! concatenation, static indexing (`m[i, j]`, `m[k]`, half-open `a:b` slices, gathers by
//! index matrices, pairwise picks), transpose, `x'` of states, `delayed[...]`, and shape
//! errors (E270 index out of range, E271 shape mismatch showing both shapes and both places,
//! E272 non-constant index, E226 bad delay). Calls are in `calls.rs`.

use super::matrix::{self, const_value, Mat};
use super::resolve::{Resolver, Scope};
use crate::diagnostic::Diagnostic;
use crate::ir::dag::{rewrite, Memo};
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, Term};
use crate::model::network::Delay;
use crate::source::Span;
use crate::syntax::ast::{ExprAst, ExprKind, IndexArg};

impl Resolver<'_> {
    /// Lowers an expression; None when an error was reported.
    pub fn lower(&mut self, e: &ExprAst, scope: Scope) -> Option<Mat> {
        if self.over {
            return None;
        }
        let m = deep(|| self.lower_here(e, scope))?;
        self.charge(m.e.len() as u64, e.span)?;
        Some(m)
    }

    fn lower_here(&mut self, e: &ExprAst, scope: Scope) -> Option<Mat> {
        Some(match &e.kind {
            ExprKind::Num(v) => Mat::scalar(Expr::Const(*v)),
            ExprKind::Name(path) => self.name(path, e.span, scope)?,
            ExprKind::Unary(op, a) => {
                let op = *op;
                self.lower(a, scope)?.map(|x| Expr::Unary(op, x))
            }
            ExprKind::Binary(..) => self.left_chain(e, scope)?,
            ExprKind::ElemMul(a, b) => {
                let (ma, mb) = (self.lower(a, scope)?, self.lower(b, scope)?);
                self.elementwise(BinOp::Mul, (&ma, a.span), (&mb, b.span))?
            }
            ExprKind::Cond(c, a, b) => {
                let (mc, ma, mb) = (self.lower(c, scope)?, self.lower(a, scope)?, self.lower(b, scope)?);
                self.fits_zip(&[&mc, &ma, &mb], e.span)?;
                let zipped = matrix::zip(&[&mc, &ma, &mb], |v| {
                    let mut it = v.into_iter();
                    let (c, a, b) = (it.next().expect("3"), it.next().expect("3"), it.next().expect("3"));
                    Expr::Cond(c, a, b)
                });
                self.shaped(zipped, (&ma, a.span), (&mb, b.span), "the branches of `?:`")?
            }
            ExprKind::Square(a) => self.lower(a, scope)?.map(|x| matrix::bin(BinOp::Mul, x.clone(), x)),
            ExprKind::Transpose(a) => self.lower(a, scope)?.transpose(),
            ExprKind::Matrix(rows) => self.literal(rows, e.span, scope)?,
            ExprKind::Index(base, args) => {
                let m = self.lower(base, scope)?;
                self.index(&m, args, e.span, scope)?
            }
            ExprKind::Prime(inner) => self.prime(inner, e.span, scope)?,
            ExprKind::Call(f, args) => self.call(f, args, e.span, scope)?,
            ExprKind::Delayed { expr, initial, delay } => {
                self.delayed(expr, initial.as_deref(), delay, e.span, scope)?
            }
        })
    }

    fn name(&mut self, path: &[String], span: Span, scope: Scope) -> Option<Mat> {
        if path.len() == 1 {
            if let Some(m) =
                self.locals.last().and_then(|l| l.iter().rev().find(|(n, _)| *n == path[0])).map(|(_, m)| m.clone())
            {
                return Some(m);
            }
        }
        if let Some(s) = self.lookup(path, scope) {
            return Some(self.slot_mat(s, false));
        }
        if path.len() == 1 {
            if let Some(c) = super::resolve::constant(&path[0]) {
                return Some(Mat::scalar(Expr::Const(c)));
            }
        }
        self.unknown_name(&path.join("."), span, scope);
        None
    }

    fn prime(&mut self, inner: &ExprAst, span: Span, scope: Scope) -> Option<Mat> {
        if let ExprKind::Name(path) = &inner.kind {
            if let Some(s) = self.lookup(path, scope) {
                // A state's derivative is its sum of actions; any other variable's is the
                // time derivative of its expression (reference 1.4).
                let is_state = self.slots[s].var.is_some_and(|v| v.flags.integrated);
                if is_state {
                    return Some(self.slot_mat(s, true));
                }
                let m = self.slot_mat(s, false);
                return self.time_derivative(m, span);
            }
        }
        let m = self.lower(inner, scope)?;
        self.time_derivative(m, span)
    }

    /// A binary operation, its left-deep chain (`a + b + c + ...`, as a long sum is parsed)
    /// lowered in a loop rather than one recursion per term, in the written order.
    fn left_chain(&mut self, e: &ExprAst, scope: Scope) -> Option<Mat> {
        let mut spine = Vec::new();
        let mut left = e;
        while let ExprKind::Binary(op, a, b) = &left.kind {
            spine.push((*op, &**a, &**b));
            left = a;
        }
        let mut m = self.lower(left, scope)?;
        for (op, a, b) in spine.into_iter().rev() {
            m = self.binary(op, (m, a.span), b, scope)?;
            self.charge(m.e.len() as u64, b.span)?;
        }
        Some(m)
    }

    fn binary(&mut self, op: BinOp, (ma, sa): (Mat, Span), b: &ExprAst, scope: Scope) -> Option<Mat> {
        let mb = self.lower(b, scope)?;
        if op == BinOp::Mul && !ma.is_scalar() && !mb.is_scalar() {
            if ma.cols == mb.rows {
                let span = sa.to(b.span);
                self.fits(ma.rows, mb.cols, span)?;
                if (ma.rows * ma.cols).saturating_mul(mb.cols) >= BLOCK_PRODUCT {
                    // Computed whole at run time: its operands once, not once per element.
                    self.charge((ma.e.len() + mb.e.len() + ma.rows * mb.cols) as u64, span)?;
                    return self.block(crate::ir::BlockOp::MatMul, &[(ma, sa), (mb, b.span)], span);
                }
                self.charge(product_cost(&ma, &mb), span)?;
            }
            return match matrix::matmul(&ma, &mb) {
                Some(m) => Some(m),
                None => {
                    self.mismatch(
                        "the matrix product needs the left columns to equal the right rows",
                        (&ma, sa),
                        (&mb, b.span),
                    );
                    None
                }
            };
        }
        self.elementwise(op, (&ma, sa), (&mb, b.span))
    }

    /// `a op b` elementwise with broadcasting.
    pub fn elementwise(&mut self, op: BinOp, a: (&Mat, Span), b: (&Mat, Span)) -> Option<Mat> {
        if let Some((r, c)) = matrix::broadcast_shape(a.0, b.0) {
            self.fits(r, c, a.1.to(b.1))?;
        }
        let zipped = matrix::zip(&[a.0, b.0], |v| {
            let mut it = v.into_iter();
            matrix::bin(op, it.next().expect("2"), it.next().expect("2"))
        });
        self.shaped(zipped, a, b, &format!("`{}` works elementwise", op.symbol()))
    }

    /// Checks the shape operands broadcast to against the `matrix_elements` budget (a
    /// mismatch is left to the caller).
    pub fn fits_zip(&mut self, args: &[&Mat], span: Span) -> Option<()> {
        let mut shape = Mat { rows: 1, cols: 1, e: vec![] };
        for a in args {
            let Some((rows, cols)) = matrix::broadcast_shape(&shape, a) else { return Some(()) };
            shape = Mat { rows, cols, e: vec![] };
        }
        self.fits(shape.rows, shape.cols, span)
    }

    /// Reports a broadcast failure.
    pub fn shaped(&mut self, m: Option<Mat>, a: (&Mat, Span), b: (&Mat, Span), what: &str) -> Option<Mat> {
        if m.is_none() {
            self.mismatch(&format!("{what}: the shapes do not broadcast"), a, b);
        }
        m
    }

    /// E271 with both shapes and both places.
    pub fn mismatch(&mut self, what: &str, a: (&Mat, Span), b: (&Mat, Span)) {
        let mut d = Diagnostic::error("E271", format!("shape mismatch: {} and {}", a.0.shape(), b.0.shape()), a.1)
            .label(format!("this is {}", a.0.shape()))
            .with_label(b.1, format!("this is {}", b.0.shape()))
            .note(what.to_string());
        if what.contains("matrix product") {
            d = d.hint("`*` of two matrices is the matrix product; use `.*` for the elementwise product, or transpose a side with `ᵀ`");
        } else if what.contains("broadcast") || what.contains("elementwise") {
            d = d.hint(
                "elementwise operations take equal shapes, a scalar, or a row/column vector matching the other side",
            );
        }
        self.errors.push(d);
    }

    fn literal(&mut self, rows: &[Vec<ExprAst>], span: Span, scope: Scope) -> Option<Mat> {
        if rows.is_empty() {
            return Some(Mat { rows: 0, cols: 0, e: vec![] });
        }
        let mut lowered_rows = Vec::new();
        for row in rows {
            let mut parts = Vec::new();
            for x in row {
                parts.push((self.lower(x, scope)?, x.span));
            }
            let mats: Vec<Mat> = parts.iter().map(|p| p.0.clone()).collect();
            match matrix::hcat(&mats) {
                Some(m) => lowered_rows.push((m, parts[0].1.to(parts[parts.len() - 1].1))),
                None => {
                    let bad = parts.iter().find(|p| p.0.rows != parts[0].0.rows).expect("a mismatch");
                    self.mismatch(
                        "the blocks of a matrix row need the same number of rows",
                        (&parts[0].0, parts[0].1),
                        (&bad.0, bad.1),
                    );
                    return None;
                }
            }
        }
        let mats: Vec<Mat> = lowered_rows.iter().map(|p| p.0.clone()).collect();
        match matrix::vcat(&mats) {
            Some(m) => Some(m),
            None => {
                let bad = lowered_rows.iter().find(|p| p.0.cols != lowered_rows[0].0.cols).expect("a mismatch");
                self.mismatch(
                    "the rows of a matrix need the same number of columns",
                    (&lowered_rows[0].0, lowered_rows[0].1),
                    (&bad.0, bad.1),
                );
                let _ = span;
                None
            }
        }
    }

    /// Constant integer indices of an index argument.
    fn indices(&mut self, e: &ExprAst, scope: Scope) -> Option<Mat> {
        let m = self.lower(e, scope)?;
        for x in &m.e {
            match self.constant_of(x) {
                Some(v) if v >= 0.0 && v.fract() == 0.0 => {}
                _ => {
                    self.errors.push(Diagnostic::error("E272", "indices must be non-negative integer constants", e.span)
                        .label("not a constant index")
                        .hint("shapes are static in tensile, as in Codyn: index with numbers, defines or constant variables"));
                    return None;
                }
            }
        }
        Some(m)
    }

    /// The constant value of an element, following constant variables.
    pub fn constant_of(&mut self, e: &Expr) -> Option<f64> {
        deep(|| self.constant_of_here(e))
    }

    fn constant_of_here(&mut self, e: &Expr) -> Option<f64> {
        match e.term() {
            Term::Var(id) => {
                let (s, k) = self.refs[id.0 as usize];
                let is_plain = self.slots[s].var.map(|v| !v.flags.integrated && !v.flags.input).unwrap_or(false);
                let x = self.slots[s].value.as_ref()?.e.get(k)?.clone();
                if is_plain {
                    self.constant_of(&x)
                } else {
                    None
                }
            }
            _ => const_value(e),
        }
    }

    /// The list of positions an index argument selects along a dimension of length `n`.
    fn positions(&mut self, a: &IndexArg, n: usize, span: Span, scope: Scope) -> Option<(Vec<usize>, Option<Mat>)> {
        match a {
            IndexArg::Range(lo, hi) => {
                let lo = match lo {
                    Some(e) => self.scalar_index(e, scope)?,
                    None => 0,
                };
                let hi = match hi {
                    Some(e) => self.scalar_index(e, scope)?,
                    None => n,
                };
                if lo > hi || hi > n {
                    self.out_of_range(&format!("{lo}:{hi}"), n, span);
                    return None;
                }
                Some(((lo..hi).collect(), None))
            }
            IndexArg::At(e) => {
                let m = self.indices(e, scope)?;
                let pos: Vec<usize> = m.e.iter().map(|x| self.constant_of(x).expect("checked") as usize).collect();
                if let Some(bad) = pos.iter().find(|&&p| p >= n) {
                    self.out_of_range(&bad.to_string(), n, span);
                    return None;
                }
                Some((pos, Some(m)))
            }
        }
    }

    fn scalar_index(&mut self, e: &ExprAst, scope: Scope) -> Option<usize> {
        let m = self.indices(e, scope)?;
        let v = self.constant_of(&m.e[0])?;
        Some(v as usize)
    }

    fn out_of_range(&mut self, what: &str, n: usize, span: Span) {
        self.errors.push(
            Diagnostic::error("E270", format!("index {what} is out of range (the dimension has {n} elements)"), span)
                .label("out of range")
                .hint("indices are 0-based and ranges a:b are half-open"),
        );
    }

    fn index(&mut self, m: &Mat, args: &[IndexArg], span: Span, scope: Scope) -> Option<Mat> {
        match args {
            [one] => {
                let (pos, shape) = self.positions(one, m.e.len(), span, scope)?;
                let pick = |k: usize| m.e[pos[k]].clone();
                Some(match shape {
                    Some(s) => Mat { rows: s.rows, cols: s.cols, e: (0..pos.len()).map(pick).collect() },
                    None if m.rows == 1 => Mat { rows: 1, cols: pos.len(), e: (0..pos.len()).map(pick).collect() },
                    None => Mat { rows: pos.len(), cols: 1, e: (0..pos.len()).map(pick).collect() },
                })
            }
            [r, c] => {
                let (rows, rs) = self.positions(r, m.rows, span, scope)?;
                let (cols, cs) = self.positions(c, m.cols, span, scope)?;
                let pairwise =
                    rs.as_ref().is_some_and(|x| !x.is_scalar()) && cs.as_ref().is_some_and(|x| !x.is_scalar());
                if pairwise {
                    if rows.len() != cols.len() {
                        self.errors.push(
                            Diagnostic::error("E271", "pairwise picks need as many rows as columns", span)
                                .label("different lengths"),
                        );
                        return None;
                    }
                    let s = rs.expect("pairwise");
                    return Some(Mat {
                        rows: s.rows,
                        cols: s.cols,
                        e: rows.iter().zip(&cols).map(|(&r, &c)| m.at(r, c).clone()).collect(),
                    });
                }
                Some(Mat::from_fn(rows.len(), cols.len(), |i, j| m.at(rows[i], cols[j]).clone()))
            }
            _ => {
                self.errors.push(
                    Diagnostic::error("E270", "an index takes one or two arguments", span).label("too many indices"),
                );
                None
            }
        }
    }

    fn delayed(
        &mut self,
        expr: &ExprAst,
        initial: Option<&ExprAst>,
        delay: &ExprAst,
        span: Span,
        scope: Scope,
    ) -> Option<Mat> {
        let m = self.lower(expr, scope)?;
        let init = match initial {
            Some(i) => self.lower(i, scope)?,
            None => Mat::scalar(Expr::Const(0.0)),
        };
        let d = self.lower(delay, scope)?;
        let value = if d.is_scalar() { self.constant_of(&d.e[0]) } else { None };
        // `delayed[x](dt)`, `(2 * dt)`: a whole multiple of the step, known once the run starts.
        let (value, per_step) = match value {
            Some(v) => (Some(v), false),
            None if d.is_scalar() => (self.dt_multiple(&d.e[0]), true),
            None => (None, false),
        };
        let Some(dv) = value.filter(|v| *v > 0.0 && v.is_finite()) else {
            self.errors.push(
                Diagnostic::error(
                    "E226",
                    "the delay of `delayed[...]` must be a positive build-time constant",
                    delay.span,
                )
                .label("not a positive constant")
                .hint("write the delay in seconds, e.g. `delayed[x](0.1)`, or in steps, e.g. `delayed[x](dt)`"),
            );
            return None;
        };
        let mut out = Vec::with_capacity(m.e.len());
        for (k, x) in m.e.iter().enumerate() {
            let initial =
                if init.is_scalar() { init.e[0].clone() } else { init.e.get(k).cloned().unwrap_or(Expr::Const(0.0)) };
            out.push(Expr::Delayed(self.delays.len() as u32));
            self.delays.push(Delay { expr: x.clone(), delay: dv, per_step, initial, span });
        }
        Some(Mat { rows: m.rows, cols: m.cols, e: out })
    }

    /// k when `e` is `k * dt` for a constant k (dt only, linearly): tried with dt = 1 and 2.
    fn dt_multiple(&mut self, e: &Expr) -> Option<f64> {
        let dt: Vec<bool> = self.refs.iter().map(|&(s, k)| s == 1 && k == 0).collect();
        let at = |x: f64| const_value(&with_dt(e, &dt, x)?);
        let (one, two) = (at(1.0)?, at(2.0)?);
        ((two - 2.0 * one).abs() <= 1e-12 * one.abs()).then_some(one)
    }
}

/// `e` with `dt` replaced by `x`; None when it reads any other variable.
fn with_dt(e: &Expr, dt: &[bool], x: f64) -> Option<Expr> {
    rewrite(e, &mut Memo::new(), |n, kids| match n.term() {
        Term::Const(_) => Some(n.clone()),
        Term::Var(id) if dt.get(id.0 as usize).copied().unwrap_or(false) => Some(Expr::Const(x)),
        Term::Unary(..) | Term::Binary(..) | Term::Call(..) => Some(n.with_children(kids)),
        _ => None,
    })
}

/// Matrix products of at least this many multiply-adds (16 x 16 by 16 x 16) are whole-matrix
/// blocks (`BlockOp::MatMul`), computed at run time with the same bits; smaller ones are
/// scalarised, so each element is one expression the compiler can fold and fuse.
pub const BLOCK_PRODUCT: usize = 4096;

/// What the scalarised product `a * b` costs: its own products and sums, and, as each
/// element of a is read by every column of the result (each of b by every row) and every
/// element of the result is emitted on its own, the code of those elements again each time.
fn product_cost(a: &Mat, b: &Mat) -> u64 {
    let size = |m: &Mat| m.e.iter().map(|x| crate::ir::dag::interior(x) as u64).sum::<u64>();
    let own = 2 * (a.rows * b.cols) as u64 * a.cols as u64;
    own.saturating_add((b.cols as u64).saturating_mul(size(a))).saturating_add((a.rows as u64).saturating_mul(size(b)))
}
